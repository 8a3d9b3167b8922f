//! `isoc send --compact` and `isoc send --onboard` against the simulated robot: the mission
//! sent as frames (or the map, planned on the robot and checked by the host) is driven to the
//! end without a collision, every move confirmed to the observer; a stop brakes the robot's own
//! mission; a stock robot (no `Q` extension) is refused before anything moves.
//!
//! The missions run in process on simulated time (`onboard_link::send_on` against
//! [`SimRobot`]: the frames, the on-board plan's wait and the following of the robot's counters
//! on the robot's clock); one test drives the `isoc` program against khepera-sim over a pty in
//! real time, and tests/tests/mcu.rs drives the Cortex-M serve image over its UART.

use std::sync::atomic::{AtomicBool, Ordering};

use isoc_e2e::simulated::{room, start_of, Report, SimRobot};
use isoc_e2e::*;
use isoc_host::cmd::send::onboard_link::{self, OnBoardError};
use isoc_host::cmd::send::{load_mission, RobotPort, SendError, EXIT_ROBOT};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::{Flow, Observer, RobotError};
use khepera_protocol::motion::Move;
use khepera_sim::onboard::{OnBoardBuffers, OnBoardEvent};
use khepera_sim::{FaultConfig, Pose, SimConfig};

const MAP: &str = "02_001__120x222.png";
const RES: f64 = 7.65;
const SPEEDUP: f64 = 100.0;

struct Setup {
    _dir: tempfile::TempDir,
    plan: PlanFile,
    plan_path: String,
}

fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.json");
    let plan = plan(&map_path(MAP), "130mm", RES, &plan_path);
    Setup { plan, plan_path: plan_path.to_str().unwrap().to_string(), _dir: dir }
}

/// Where the robot stands: the plan's start, or the centre of the plan's start cell, where the
/// robot's on-board plan starts (the map header carries a cell).
fn start(s: &Setup, cell_centre: bool) -> Pose {
    if !cell_centre {
        return start_of(&s.plan);
    }
    let (x, y) = (s.plan.start_px[0].floor() + 0.5, s.plan.start_px[1].floor() + 0.5);
    SimConfig::start_px(x, y, s.plan.start_heading_deg, RES)
}

/// The pty simulator (real time) for `plan`, standing at [`start`].
fn sim(s: &Setup, onboard: bool, cell_centre: bool) -> SimConfig {
    let mut cfg = sim_config(&s.plan, &map_path(MAP), FaultConfig::NONE, SPEEDUP);
    cfg.start = start(s, cell_centre);
    cfg.onboard = onboard;
    cfg
}

#[derive(Default)]
struct Confirmed {
    moves: Vec<usize>,
    stop_after: Option<(usize, &'static AtomicBool)>,
}

impl Observer for Confirmed {
    fn confirmed(&mut self, index: usize, _mv: &Move) -> Result<Flow, String> {
        self.moves.push(index);
        if let Some((k, flag)) = self.stop_after {
            if index + 1 == k {
                flag.store(true, Ordering::Relaxed);
            }
        }
        Ok(Flow::Continue)
    }
}

/// `isoc send <mode>` in process on simulated time, against a robot with the `Q` extension
/// (`onboard`) or a stock one, standing at [`start`].
fn drive(
    s: &Setup,
    mode: &str,
    onboard: bool,
    cell_centre: bool,
    stop: &AtomicBool,
    tap: &mut Confirmed,
) -> (Result<isoc_host::cmd::send::SendOutcome, SendError>, Report) {
    let args = send_args(&[&s.plan_path, mode, "--port", "sim", "--poll-ms", "2"]);
    let mission = load_mission(&args).expect("the plan compiles");
    let room = room(&s.plan, &map_path(MAP));
    let at = start(s, cell_centre);
    let mut buffers = OnBoardBuffers::new();
    let robot = match onboard {
        true => SimRobot::with_onboard(Some(&room), FaultConfig::NONE, at, buffers.memory()),
        false => SimRobot::new(Some(&room), FaultConfig::NONE, at),
    };
    let port = RobotPort { port: robot.port(), name: "sim", clock: robot.clock.clone() };
    let r = onboard_link::send_on(&args, &mission, port, stop, tap, quiet());
    (r, robot.report())
}

fn started_and_finished(events: &[(f64, OnBoardEvent)], moves: usize) {
    let last = events.last().map(|e| e.1);
    assert_eq!(last, Some(OnBoardEvent::Finished { moves }), "{events:?}");
}

#[test]
fn compact_drives_the_mission_sent_as_frames() {
    let s = setup();
    let stop = AtomicBool::new(false);
    let mut tap = Confirmed::default();
    let (r, report) = drive(&s, "--compact", true, false, &stop, &mut tap);
    let out = r.unwrap_or_else(|e| panic!("{e}"));
    assert!(report.collisions.is_empty(), "{:?}", report.collisions);
    assert!(
        matches!(report.onboard.first(), Some((_, OnBoardEvent::MissionStarted { moves })) if *moves == out.moves),
        "{:?}",
        report.onboard
    );
    started_and_finished(&report.onboard, out.moves);
    assert_eq!(tap.moves, (0..out.moves).collect::<Vec<_>>(), "every move confirmed, in order");
    assert_eq!(out.report.moves_driven, out.moves);
    // The robot drove the host's moves: it ends at the plan's last waypoint.
    let last = s.plan.waypoints_mm.last().unwrap();
    let fin = report.final_pose;
    let err = (fin.x_mm - last[0]).hypot(fin.y_mm - last[1]);
    assert!(err <= 3.0, "ends {err:.2} mm from the plan's last waypoint");
    // Far fewer lines than a streamed mission: one R poll per few ms, no F per move.
    eprintln!("compact: {} moves, {:?}", out.moves, out.report);
}

#[test]
fn onboard_plans_on_the_robot_checks_and_drives_it() {
    let s = setup();
    let stop = AtomicBool::new(false);
    let mut tap = Confirmed::default();
    let (r, report) = drive(&s, "--onboard", true, true, &stop, &mut tap);
    let out = r.unwrap_or_else(|e| panic!("{e}"));
    assert!(report.collisions.is_empty(), "{:?}", report.collisions);
    let kinds: Vec<_> = report.onboard.iter().map(|e| e.1).collect();
    let Some(OnBoardEvent::Planned { moves, .. }) = kinds.first().copied() else {
        panic!("not planned on board: {kinds:?}");
    };
    assert_eq!(moves, out.moves, "the host drove (and counted) the robot's own moves");
    assert!(matches!(kinds.get(1), Some(OnBoardEvent::PlanStarted { .. })), "{kinds:?}");
    started_and_finished(&report.onboard, out.moves);
    assert_eq!(tap.moves, (0..out.moves).collect::<Vec<_>>());
    // The robot's plan covers the room: its track reaches both ends of it.
    let xs = report.trace.iter().map(|p| p.x_mm);
    let ys = report.trace.iter().map(|p| p.y_mm);
    let span = |v: Vec<f64>| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let (w, h) = (span(xs.collect()), span(ys.collect()));
    let (mw, mh) = (f64::from(s.plan.map.width) * RES, f64::from(s.plan.map.height) * RES);
    assert!(
        w > 0.6 * mw && h > 0.6 * mh,
        "the track spans {w:.0} x {h:.0} mm of {mw:.0} x {mh:.0}"
    );
    eprintln!("onboard: {} moves, {:?}", out.moves, out.report);
}

#[test]
fn a_stop_brakes_the_robots_own_mission() {
    static STOP: AtomicBool = AtomicBool::new(false);
    let s = setup();
    let mut tap = Confirmed { stop_after: Some((4, &STOP)), ..Confirmed::default() };
    let (r, report) = drive(&s, "--compact", true, false, &STOP, &mut tap);
    let Err(SendError::Robot { error: RobotError::Interrupted { confirmed }, moved, .. }) = &r
    else {
        panic!("{:?}", r.map(|o| o.moves));
    };
    assert!(*moved);
    assert!(*confirmed >= 4, "{confirmed}");
    assert!(
        matches!(report.onboard.last(), Some((_, OnBoardEvent::Aborted { .. }))),
        "the robot's mission was stopped: {:?}",
        report.onboard
    );
    assert_eq!(report.stats.collisions, 0);
}

#[test]
fn a_stock_robot_is_refused_before_anything_moves() {
    let s = setup();
    for mode in ["--compact", "--onboard"] {
        let stop = AtomicBool::new(false);
        let (r, report) = drive(&s, mode, false, false, &stop, &mut Confirmed::default());
        let e = r.err().unwrap_or_else(|| panic!("{mode}: a stock robot drove it"));
        assert!(matches!(e, SendError::OnBoard(OnBoardError::Stock { .. })), "{mode}: {e}");
        assert_eq!(e.exit_code(), EXIT_ROBOT);
        let msg = e.to_string();
        assert!(msg.contains("stock Khepera III") && msg.contains("has not moved"), "{msg}");
        let (a, b) = (report.trace.first().unwrap(), report.final_pose);
        assert!((a.x_mm, a.y_mm) == (b.x_mm, b.y_mm), "{mode}: the robot moved");
        assert!(report.onboard.is_empty());
    }
}

/// The `isoc` program against khepera-sim over a pty, in real time (the system clock, the
/// serial device): `send --onboard` drives a mission to the end (exit 0), and `send --compact`
/// on a stock robot is refused with what to do instead (exit 1), the robot unmoved.
#[test]
fn the_isoc_program_sends_onboard_and_refuses_a_stock_robot() {
    use std::process::{Command, Stdio};
    const ISOC: &str = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
    let s = setup();
    let isoc = |mode: &str, port: &str| {
        let o = Command::new(ISOC)
            .args(["send", &s.plan_path, mode, "--port", port, "--poll-ms", "2"])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        eprintln!("isoc send {mode}:\n{err}");
        (o.status.code(), err)
    };
    let robot = Sim::start(sim(&s, true, true));
    let (code, err) = isoc("--onboard", &robot.path.clone());
    let report = robot.finish();
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("mission complete") && err.contains("the robot planned"), "{err}");
    assert!(report.collisions.is_empty(), "{:?}", report.collisions);

    let robot = Sim::start(sim(&s, false, false));
    let (code, err) = isoc("--compact", &robot.path.clone());
    let report = robot.finish();
    assert_eq!(code, Some(i32::from(EXIT_ROBOT)), "{err}");
    assert!(
        err.contains("stock Khepera III firmware") && err.contains("without --compact"),
        "{err}"
    );
    assert!(report.onboard.is_empty());
    assert_eq!(report.trace.first().map(|p| (p.x_mm, p.y_mm)), {
        let f = report.final_pose;
        Some((f.x_mm, f.y_mm))
    });
}
