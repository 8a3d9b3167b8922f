//! The robot at run time (issue 21, items 3, 7, 8, 9, 10), on `khepera-sim` at contact
//! tolerance 0: SIGINT, SIGTERM and SIGHUP brake it alike; a firmware 3.x robot is driven with
//! its own drive constants, and a flag that contradicts it is refused; resets in the middle of
//! a move never leave it driving on a guess; mission 2 of a plan of every region is driven from
//! its own start; the resume messages count moves from 1 and add up.

use std::cell::RefCell;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use isoc_e2e::virtual_robot::{connect, VirtualRobot};
use isoc_e2e::*;
use isoc_host::cmd::send::{
    complete_text, load_mission, mission_config, reset_allowance_mm, SendError,
};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::journal;
use isoc_host::robot::{run_mission, Event, Link, LinkConfig, Observer, RobotError};
use khepera_protocol::motion::{Move, MoveKind};
use khepera_sim::{DriveParams, FaultConfig, Firmware, FirmwareConfig, Pose};

const MAP: &str = "02_001__120x222.png";
/// The approach of the tests' plan (see `setup`).
const FIXTURE: [&str; 2] = ["--approach", "exhaustive"];
const SEND: &str = env!("CARGO_BIN_EXE_isoc-e2e-send");
const SIM: &str = env!("CARGO_BIN_EXE_isoc-e2e-sim");
const TIMEOUT: Duration = Duration::from_secs(120);

fn setup(dir: &Path) -> (PathBuf, PlanFile) {
    let plan_path = dir.join("plan.json");
    // the paper's exhaustive approach: main segments the length of the room, the long
    // straights these tests stop the robot on (`auto`'s border laps leave 02_001 none)
    let plan = plan_with(&map_path(MAP), "130mm", MISSION_MARGIN_MM, 7.65, &FIXTURE, &plan_path);
    (plan_path, plan)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Item 3: a signal stops the robot as Ctrl-C does. The robot is driving a long straight at
/// cruise speed when the signal comes; from then on it may drive no further than it covers
/// until the sender sees the stop flag (one poll: the poll interval plus at most one reply
/// timeout) at top speed, plus its braking distance at the profile's deceleration.
#[test]
fn sigint_sigterm_and_sighup_brake_the_robot_and_note_the_stop() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = setup(dir.path());
    let mission = load_mission(&send_args(&[s(&plan_path), "--port", "x"])).unwrap();
    let (poll_ms, timeout_ms) = (2.0, 100.0);
    let v = mission.drive.max_speed_mm_s();
    let a = f64::from(mission.drive.acc) * DriveParams::KHEPERA3.acc_mm_s2_per_unit;
    let limit_mm = v * (poll_ms + timeout_ms) / 1000.0 + v * v / (2.0 * a);
    // The first straight long enough to be at cruise speed mid-way: 0.7 s into it.
    let into = Duration::from_millis(700);
    let k = (1..mission.moves.len())
        .find(|&i| {
            mission.moves[i].kind == MoveKind::Straight
                && mission.distance_mm[i] - mission.distance_mm[i - 1] >= 300.0
        })
        .expect("a long straight");
    for (sig, code, name) in
        [("INT", 130, "SIGINT"), ("TERM", 143, "SIGTERM"), ("HUP", 129, "SIGHUP")]
    {
        let journal = dir.path().join(format!("{name}.log"));
        let sim = Sim::start(sim_config(&plan, &map_path(MAP), FaultConfig::NONE, 1.0));
        let t0 = Instant::now();
        let mut child = Process::new(SEND)
            .arg(&plan_path)
            .args(["--port", &sim.path, "--poll-ms", "2", "--timeout-ms", "100", "--journal"])
            .arg(&journal)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        while journal::read(&journal).map_or(0, |j| j.confirmed.len()) < k {
            assert!(child.try_wait().unwrap().is_none(), "{name}: the sender ended early");
            assert!(t0.elapsed() < TIMEOUT, "{name}: no progress");
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(into);
        let t_signal = t0.elapsed().as_secs_f64();
        let pid = child.id().to_string();
        // A closed terminal may send SIGHUP twice (the kernel, then the shell): the second
        // must not cut the stop short.
        let times = if sig == "HUP" { 2 } else { 1 };
        for _ in 0..times {
            let kill = Process::new("kill").args([&format!("-{sig}"), &pid]).status().unwrap();
            assert!(kill.success());
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{name}: {err}");
        assert!(err.contains("interrupted after") && err.contains("--resume"), "{name}: {err}");
        let text = std::fs::read_to_string(&journal).unwrap();
        assert!(text.contains(&format!("stopped by {name}: interrupted after")), "{text}");
        let report = sim.finish();
        assert!(report.collisions.is_empty(), "{name}: {:?}", report.collisions);
        // Where it was when the signal came (the last trace sample before it: if anything,
        // earlier, which makes the distance after it larger), moving; and where it came to rest.
        let trace = &report.trace;
        let i = trace.iter().rposition(|p| p.t_s <= t_signal).expect("a trace before the signal");
        let at = &trace[i];
        let before = trace.iter().rev().find(|p| p.t_s <= at.t_s - 0.1).expect("a trace before");
        let speed = (at.x_mm - before.x_mm).hypot(at.y_mm - before.y_mm) / (at.t_s - before.t_s);
        assert!(speed > v / 2.0, "{name}: the robot was not driving when signalled ({speed} mm/s)");
        let rest = trace.last().unwrap();
        let after = (rest.x_mm - at.x_mm).hypot(rest.y_mm - at.y_mm);
        eprintln!("{name}: {after:.1} mm after the signal (limit {limit_mm:.1} mm)");
        assert!(after <= limit_mm, "{name}: drove {after:.1} mm on after the signal");
        let end = mission.moves[k].pose_counts;
        assert!(
            (rest.x_mm - end.x_mm).hypot(rest.y_mm - end.y_mm) > limit_mm,
            "{name}: the robot finished its move"
        );
    }
}

/// The `pty: PATH` line a `khepera-sim` process prints first.
fn pty_of(child: &mut std::process::Child) -> String {
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    line.trim().strip_prefix("pty: ").expect("pty line").to_string()
}

/// Ends a `khepera-sim` process with Ctrl-C and returns its stderr.
fn end_sim(sim: std::process::Child) -> String {
    let pid = sim.id().to_string();
    assert!(Process::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let out = sim.wait_with_output().unwrap();
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Item 10: `khepera-sim --firmware 3` counts 0.03068 mm a pulse; `isoc send` with its defaults
/// asks the robot and drives it with those constants, without contact. A pulse size that
/// contradicts the robot is refused before a move.
#[test]
fn a_firmware_3_robot_is_driven_with_its_own_constants() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = setup(dir.path());
    let map = map_path(MAP);
    let mut sim = Process::new(SIM)
        .args(["--pty", "--persist", "--firmware", "3", "--speedup", "50", "--map", s(&map)])
        .arg("--start-from")
        .arg(&plan_path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pty = pty_of(&mut sim);
    let send = |extra: &[&str]| {
        let out = Process::new(SEND)
            .arg(&plan_path)
            .args(["--port", &pty, "--poll-ms", "2"])
            .args(extra)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (code, err) = send(&["--mm-per-pulse", "0.0466"]);
    eprintln!("{err}");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--mm-per-pulse 0.0466 contradicts the robot, which reports firmware 3.0"));
    let (code, err) = send(&["--firmware", "2"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--force-drive-constants"), "{err}");
    let journal = dir.path().join("fw3.log");
    let (code, err) = send(&["--journal", s(&journal)]);
    eprintln!("{err}");
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("drive constants: 0.03068 mm per pulse, 218.72 speed units"), "{err}");
    assert!(err.contains("mission complete"), "{err}");
    // A dry run asks no robot: it assumes 2.x, and says how to read this 3.x journal.
    let (code, err) = send(&["--journal", s(&journal), "--resume", "--dry-run"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("as compiled for a firmware 3.x robot: add --firmware 3"), "{err}");
    let (code, err) = send(&["--journal", s(&journal), "--resume", "--dry-run", "--firmware", "3"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("records a complete mission"), "{err}");
    let log = end_sim(sim);
    eprintln!("{log}");
    let last = log.lines().last().unwrap_or_default();
    assert!(last.contains(" 0 collisions"), "{last}");
    // The robot ends at the plan's last waypoint, within the margin the plan keeps.
    let num = |key: &str| -> f64 {
        let at = last.find(key).unwrap() + key.len();
        last[at..].split(' ').next().unwrap().parse().unwrap()
    };
    let end = plan.waypoints_mm.last().unwrap();
    let off = (num("x=") - end[0]).hypot(num("y=") - end[1]);
    assert!(off <= MISSION_MARGIN_MM, "the robot ends {off:.1} mm from the plan's end");
}

/// Where the resets fell: the move and its kind, and what the runner did.
#[derive(Default)]
struct Resets {
    rebased: Vec<usize>,
}

impl Observer for Resets {
    fn confirmed(&mut self, _index: usize, _mv: &Move) -> Result<isoc_host::robot::Flow, String> {
        Ok(isoc_host::robot::Flow::Continue)
    }
    fn event(&mut self, e: &Event) {
        if let Event::Rebased { index, .. } = e {
            self.rebased.push(*index);
        }
    }
}

/// Item 9: resets in the middle of moves, during turns and during straights, with lost and
/// corrupted replies, over many seeds, on the in-process robot in simulated time: either the
/// runner bounds what the robot drove unseen within the plan's margin and drives on, with the
/// whole track within that margin of the plan, or it stops the robot (`ResetUnbounded`). Never
/// a collision. (`scripts/reset-matrix.sh` runs a longer matrix on the real programs.)
#[test]
fn resets_mid_move_never_leave_the_robot_driving_on_a_guess() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = setup(dir.path());
    let args = send_args(&[s(&plan_path), "--port", "sim"]);
    let mission = load_mission(&args).unwrap();
    let allowance = reset_allowance_mm(&plan);
    // The plan's margin, less what its 4-decimal pixel figure may add.
    assert!(allowance <= MISSION_MARGIN_MM && allowance > MISSION_MARGIN_MM - 0.001, "{allowance}");
    let cfg = isoc_host::robot::MissionConfig {
        reset_allowance_mm: allowance,
        ..mission_config(&args, mission.drive)
    };
    let res = plan.resolution_mm_per_px;
    let world = sim_world(&map_path(MAP), res);
    let start =
        Pose::from_degrees(plan.start_px[0] * res, plan.start_px[1] * res, plan.start_heading_deg);
    let wp = plan_mm(&plan);
    let (mut turns, mut straights, mut stopped, mut driven_on) = (0, 0, 0, 0);
    let seeds: u64 =
        std::env::var("ISOC_RESET_SEEDS").ok().and_then(|v| v.parse().ok()).unwrap_or(12);
    for seed in 1..=seeds {
        // At a position reading (what `tests/tests/mission.rs` drives), or after any line, as
        // `khepera-sim --reset-after` does: then also between two readings of a move.
        for (reset_after, at_reading) in
            [(150, true), (400, true), (900, true), (150, false), (400, false), (900, false)]
        {
            let faults = FaultConfig {
                seed,
                drop_rate: 0.05,
                corrupt_rate: 0.01,
                reset_after: Some(reset_after + seed as u32 * 7),
                reset_at_reading: at_reading,
                ..FaultConfig::NONE
            };
            let fw_cfg = FirmwareConfig {
                faults,
                noise_seed: seed,
                contact_tolerance_mm: 0.0,
                link_baud: 115_200,
                ..FirmwareConfig::default()
            };
            let fw = Firmware::new(fw_cfg, Some(world.world()), start).expect("start is free");
            let robot: Rc<RefCell<VirtualRobot>> = VirtualRobot::shared(fw);
            let (port, clock) = connect(&robot);
            let mut link = Link::new(port, "sim", clock, LinkConfig::default());
            let mut tap = Resets::default();
            let stop = AtomicBool::new(false);
            let r = run_mission(&mut link, &mission.moves, &cfg, None, &stop, &mut tap);
            let rb = robot.borrow();
            let label =
                format!("seed {seed}, reset after {reset_after} (at a reading: {at_reading})");
            assert!(rb.probe.collisions.is_empty(), "{label}: {:?} {r:?}", rb.probe.collisions);
            let index = match &r {
                Err(RobotError::ResetUnbounded { index, .. }) => {
                    stopped += 1;
                    Some(*index)
                }
                Err(e) => panic!("{label}: {e}"),
                Ok(_) => {
                    let dev = max_deviation_mm(&rb.probe.trace, &wp);
                    assert!(dev <= allowance, "{label}: the track strays {dev:.2} mm");
                    if !tap.rebased.is_empty() {
                        driven_on += 1;
                    }
                    tap.rebased.first().copied()
                }
            };
            match index.map(|i| mission.moves[i].kind) {
                Some(MoveKind::Rotate) => turns += 1,
                Some(MoveKind::Straight) => straights += 1,
                None => {}
            }
        }
    }
    eprintln!(
        "resets during turns {turns}, during straights {straights}: {stopped} stopped, {driven_on} re-based and completed"
    );
    assert!(turns > 0 && straights > 0, "the matrix has resets during turns and straights");
}

/// Item 9, the issue's own case on the real programs: 02_003 at 130 mm with a 10 mm margin,
/// `khepera-sim --seed S --drop-rate 0.05 --corrupt-rate 0.01 --reset-after 100` (contact
/// tolerance 0; seed 23 put the reset in a turn, and the robot into a wall). The reset is
/// either re-based within the margin or the robot is stopped, saying it was not driven on a
/// guess; driven on, it is stopped with Ctrl-C 10 moves later. No contact either way.
///
/// In real time (no `--speedup`), with `isoc send`'s defaults: the bound on what a reset hid
/// is the sender's time times the robot's top speed, so the robot's clock must run at the
/// sender's (at `--speedup 50` the simulated robot drives fifty times what the bound allows,
/// and half a second between two polls of the 10 ms default).
/// (`scripts/reset-matrix.sh` runs 10 seeds and four reset points to the mission's end.)
#[test]
fn the_issues_reset_is_rebased_within_the_margin_or_stops_the_robot() {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.json");
    let map = map_path("02_003__300x300.png");
    let isoc = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
    let out = Process::new(isoc)
        .args(["plan", s(&map), "-w", "130mm", "--margin", "10mm", "-o", s(&plan_path)])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // seed 23 is the issue's (the reset in a turn); 7 too under ISOC_FULL=1 (scripts/slow.sh)
    for seed in seeds(&["23", "7"], 1) {
        let journal = dir.path().join(format!("{seed}.log"));
        let mut sim = Process::new(SIM)
            .args(["--pty", "--map", s(&map), "--seed", seed])
            .args(["--drop-rate", "0.05", "--corrupt-rate", "0.01", "--reset-after", "100"])
            .arg("--start-from")
            .arg(&plan_path)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pty = pty_of(&mut sim);
        let mut send = Process::new(SEND)
            .arg(&plan_path)
            .args(["--port", &pty, "--journal"])
            .arg(&journal)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Until it stops by itself, or 10 moves after the reset was re-based.
        let t0 = Instant::now();
        let mut interrupted = false;
        while send.try_wait().unwrap().is_none() {
            assert!(t0.elapsed() < TIMEOUT, "seed {seed}: no end");
            let text = std::fs::read_to_string(&journal).unwrap_or_default();
            let rebased_at = text.find("robot reset detected during move");
            let after = rebased_at.map_or(0, |at| text[at..].lines().count());
            if after > 10 {
                let pid = send.id().to_string();
                assert!(Process::new("kill").args(["-INT", &pid]).status().unwrap().success());
                interrupted = true;
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let out = send.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let log = end_sim(sim);
        let last = log.lines().last().unwrap_or_default();
        eprintln!("seed {seed}: exit {:?}; {last}", out.status.code());
        eprintln!(
            "{}",
            err.lines().filter(|l| !l.contains(": move ")).collect::<Vec<_>>().join("\n")
        );
        assert!(last.contains(" 0 collisions") && last.contains(" 1 resets"), "{seed}: {log}");
        match out.status.code() {
            Some(0) => assert!(err.contains("mission complete"), "{err}"),
            Some(130) if interrupted => {
                assert!(err.contains("robot reset detected during move"), "{err}")
            }
            Some(1) => {
                assert!(err.contains("The robot was stopped: not driven on a guess"), "{err}");
                // Where to put it back, and how to go on.
                assert!(err.contains("the last confirmed move, move "), "{err}");
                assert!(err.contains("continue with --journal"), "{err}");
            }
            c => panic!("seed {seed}: exit {c:?}: {err}"),
        }
    }
}

/// Item 7: mission 2 of a plan of every region, driven the natural way: `khepera-sim
/// --start-from plan.json --mission 2` stands the robot at mission 2's start, and `isoc send
/// --mission 2` drives it without contact.
#[test]
fn mission_2_of_every_region_is_driven_from_its_own_start() {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("all.json");
    let map = map_path(MAP);
    let isoc = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
    let out = Process::new(isoc)
        .args(["plan", s(&map), "-w", "130mm", "--margin", "10mm", "--resolution", "4.2"])
        .args(["--all-regions", "-o", s(&plan_path)])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plan = PlanFile::load(&plan_path).unwrap();
    assert!(plan.mission_count() >= 2, "{} missions", plan.mission_count());
    let m2 = plan.mission(2).unwrap();
    let mut sim = Process::new(SIM)
        .args(["--pty", "--speedup", "50", "--map", s(&map), "--mission", "2"])
        .arg("--start-from")
        .arg(&plan_path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pty = pty_of(&mut sim);
    let out = Process::new(SEND)
        .arg(&plan_path)
        .args(["--mission", "2", "--port", &pty, "--poll-ms", "2"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    let log = end_sim(sim);
    eprintln!("{log}");
    let last = log.lines().last().unwrap_or_default();
    assert!(last.contains(" 0 collisions"), "{last}");
    let num = |key: &str| -> f64 {
        let at = last.find(key).unwrap() + key.len();
        last[at..].split(' ').next().unwrap().parse().unwrap()
    };
    let end = m2.waypoints_mm.last().unwrap();
    let off = (num("x=") - end[0]).hypot(num("y=") - end[1]);
    assert!(off <= MISSION_MARGIN_MM, "the robot ends {off:.1} mm from mission 2's end");
    // A mission the plan does not have is refused by the simulator too.
    let out = Process::new(SIM)
        .args(["--pty", "--mission", "9"])
        .arg("--start-from")
        .arg(&plan_path)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mission takes 1 to"));
}

/// Item 8: the resume messages count moves from 1, and the end line's counts add up to the
/// mission's moves.
#[test]
fn resume_messages_count_from_one_and_add_up() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = setup(dir.path());
    let journal = dir.path().join("j.log");
    let args =
        send_args(&[s(&plan_path), "--port", "sim", "--poll-ms", "2", "--journal", s(&journal)]);
    let mission = load_mission(&args).unwrap();
    let n = mission.moves.len();
    // (in process, on simulated time)
    let room = isoc_e2e::simulated::room(&plan, &map_path(MAP));
    let sim = isoc_e2e::simulated::SimRobot::at_start(&room, &plan, FaultConfig::NONE);
    // Dies with 25 moves confirmed (moves 1 to 25), having sent move 26, which the robot
    // drives to its end on its own (200 s, far more than a move).
    let mut die = AbandonAfter { moves: Some(25), send_next: true };
    let r = sim.send(&args, &mission, &mut die, true);
    assert!(matches!(r, Err(SendError::Robot { confirmed: 25, .. })), "{r:?}");
    sim.wait(Duration::from_secs(200));
    let mut resumed = args.clone();
    resumed.resume = true;
    #[derive(Default)]
    struct Said(Vec<String>);
    impl Observer for Said {
        fn confirmed(&mut self, _: usize, _: &Move) -> Result<isoc_host::robot::Flow, String> {
            Ok(isoc_host::robot::Flow::Continue)
        }
        fn event(&mut self, e: &Event) {
            self.0.push(e.to_string());
        }
    }
    let mut said = Said::default();
    let out = sim.send(&resumed, &mission, &mut said, true).unwrap();
    let resumed_line = said.0.iter().find(|l| l.starts_with("robot found")).expect("found");
    assert!(resumed_line.starts_with("robot found at the end of move 26 "), "{resumed_line}");
    assert!(
        resumed_line.ends_with("; move 26 recorded as done by its counters: resuming at move 27"),
        "{resumed_line}"
    );
    let r = &out.report;
    assert_eq!((out.first_move, r.moves_found, r.moves_driven), (25, 1, n - 26), "{r:?}");
    let text = complete_text(&out);
    assert!(
        text.starts_with(&format!(
            "mission complete: {n} moves: {} moves driven (moves 27 to {n}), 1 found done from the robot's counters (move 26), 25 confirmed before;",
            n - 26
        )),
        "{text}"
    );
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.contains("robot found at the end of move 26 "), "{text}");
}

/// Item 7, the other way: the robot left at mission 1's start (`--start-from` without
/// `--mission`) and sent mission 2. It runs into what it cannot know; what `isoc send` then says
/// is no more certain than its readings: the pose is "by its counters", from a start pose it
/// may not have stood at, and a stall is blamed on a wheel only if the sensors say so, never
/// guessed ("a blocked wheel?").
#[test]
fn mission_2_from_mission_1s_start_is_diagnosed_no_surer_than_the_readings() {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("all.json");
    let map = map_path(MAP);
    let isoc = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
    let out = Process::new(isoc)
        .args(["plan", s(&map), "-w", "130mm", "--margin", "10mm", "--resolution", "4.2"])
        .args(["--all-regions", "-o", s(&plan_path)])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut sim = Process::new(SIM)
        .args(["--pty", "--speedup", "50", "--map", s(&map)])
        .arg("--start-from")
        .arg(&plan_path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pty = pty_of(&mut sim);
    let out = Process::new(SEND)
        .arg(&plan_path)
        .args(["--mission", "2", "--port", &pty, "--poll-ms", "2"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    let log = end_sim(sim);
    eprintln!("{log}");
    assert!(!err.contains("a blocked wheel?"), "{err}");
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("stalled"), "{err}");
    assert!(err.contains("by its counters the robot stands at about"), "{err}");
    assert!(err.contains("elsewhere if it did not start there"), "{err}");
    // The diagnosis is what the front sensors read: above the threshold for "obstacle in
    // front", below it for "nothing seen in front".
    let reads = |after: &str| -> Vec<u16> {
        let at = err.find(after).unwrap() + after.len();
        let list = &err[at..at + err[at..].find(')').unwrap()];
        list.split(", ")
            .map(|w| w.trim_end_matches(" of 1023").rsplit(' ').next().unwrap().parse().unwrap())
            .collect()
    };
    let threshold = isoc_host::robot::OBSTACLE_THRESHOLD;
    if err.contains("obstacle in front (") {
        assert!(reads("obstacle in front (").iter().any(|&v| v > threshold), "{err}");
    } else {
        assert!(reads("nothing seen in front (").iter().all(|&v| v <= threshold), "{err}");
    }
    let collisions = log.lines().last().unwrap_or_default();
    // (it did run into what it could not know: the scenario is the one of the issue)
    assert!(!collisions.contains(" 0 collisions"), "{collisions}");
}
