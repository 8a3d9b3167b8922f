//! `isoc send` never drives a wrong, shifted or rammed mission (issue 12), on `khepera-sim`'s
//! robot with contact tolerance 0, in process on simulated time (the plans refused before the
//! port is opened: the `isoc send` process over a pty, which must hear nothing):
//! - a journal cut at every byte offset of its last two lines (the robot standing at the end of
//!   its last move, or still driving the next) is resumed onto the plan: every move confirmed
//!   once, the mission ending within a pulse of the plan's end, no collision;
//! - a plan whose waypoints were edited (one into an obstacle, the millimetres doubled, one
//!   millimetre off) or whose map is not the one planned on is refused before a byte is sent,
//!   naming the first offending waypoint, exit 2;
//! - a wall the map does not show stops the robot at once, the sensors tell it is in front, the
//!   move is not sent again; cleared, the mission resumes;
//! - every error's hint, and `--resume --dry-run`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use isoc_e2e::simulated::{room, start_of, Report, Silent, SimRobot};
use isoc_e2e::virtual_robot::SimClock;
use isoc_e2e::*;
use isoc_host::cmd::send::{
    load_mission, send_on, JournalFate, Mission, RobotPort, SendArgs, SendError,
};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::journal::{self, Journal};
use isoc_host::robot::{obstacle_in_front, RobotError, Travel};
use khepera_sim::{FaultConfig, Pose};

const MAP: &str = "02_001__120x222.png";
/// The approach of the tests' plan (see `setup`).
const FIXTURE: [&str; 2] = ["--approach", "auto-quick"];
const SEND: &str = env!("CARGO_BIN_EXE_isoc-e2e-send");
const SPEEDUP: f64 = 100.0;

struct Setup {
    _dir: tempfile::TempDir,
    plan_path: PathBuf,
    plan: PlanFile,
    journal: PathBuf,
}

fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.json");
    // auto-quick (no border laps): main segments the length of the room, the long straights
    // the unmapped box is put on (`auto`'s border laps leave 02_001 none)
    let plan = plan_with(&map_path(MAP), "130mm", MISSION_MARGIN_MM, 7.65, &FIXTURE, &plan_path);
    let journal = dir.path().join("journal.log");
    Setup { _dir: dir, plan_path, plan, journal }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The sender's arguments for `setup`, with `extra`.
fn args(st: &Setup, extra: &[&str]) -> isoc_host::cmd::send::SendArgs {
    let mut a = vec![s(&st.plan_path), "--port", "sim", "--poll-ms", "2", "--journal"];
    a.push(s(&st.journal));
    a.extend(extra);
    send_args(&a)
}

fn sim_pose(p: khepera_protocol::motion::Pose) -> Pose {
    Pose { x_mm: p.x_mm, y_mm: p.y_mm, heading: p.heading_rad }
}

/// Every move confirmed exactly once, in order, and the mission marked done.
fn check_journal(path: &Path, moves: usize) -> String {
    let j = journal::read(path).unwrap();
    assert!(j.done, "journal not complete");
    let idx: Vec<usize> = j.confirmed.iter().map(|c| c.0).collect();
    assert_eq!(idx, (0..moves).collect::<Vec<_>>(), "each move confirmed exactly once");
    std::fs::read_to_string(path).unwrap()
}

/// The mission ended within a pulse-rounding distance of the plan's end (the largest distance
/// the motion compiler's integer targets leave between the robot and its plan in this mission),
/// with no collision.
fn check_end(report: &Report, plan: &PlanFile, mission: &Mission, label: &str) -> f64 {
    assert!(report.collisions.is_empty(), "{label}: collisions {:?}", report.collisions);
    let end = plan.waypoints_mm.last().unwrap();
    let fin = report.final_pose;
    let err = (fin.x_mm - end[0]).hypot(fin.y_mm - end[1]);
    let rounding = mission.stats.max_rounding_error_mm;
    assert!(
        err <= rounding,
        "{label}: ends {err:.4} mm from the plan's end (pulse rounding: {rounding:.4} mm)"
    );
    err
}

#[test]
fn a_journal_cut_anywhere_in_its_last_two_lines_resumes_onto_the_plan() {
    let st = setup();
    let mission = load_mission(&args(&st, &[])).unwrap();
    let n = mission.moves.len();
    let moves = &mission.moves;
    // The run confirmed moves 0..=m - 1 and, standing, m too, or it had sent move m when it
    // died (the robot drives it on its own): the journal of what it confirmed, cut anywhere in
    // its last two lines.
    let m = n - 4;
    let resume = args(&st, &["--resume"]);
    let room = room(&st.plan, &map_path(MAP));
    let mut torn_seen = 0;
    let mut worst: f64 = 0.0;
    for moving in [false, true] {
        let last = if moving { m - 1 } else { m };
        let full_path = st.journal.with_extension("full");
        let _ = std::fs::remove_file(&full_path);
        let mut j = Journal::create(&full_path, moves).unwrap();
        for (i, mv) in moves.iter().enumerate().take(last + 1) {
            j.record(i, mv).unwrap();
        }
        drop(j);
        let full = std::fs::read(&full_path).unwrap();
        let ends: Vec<usize> =
            full.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i + 1).collect();
        for cut in ends[ends.len() - 3]..=full.len() {
            std::fs::write(&st.journal, &full[..cut]).unwrap();
            let label = format!("cut at byte {cut} of {}, robot moving: {moving}", full.len());
            // The robot stands at the end of the last confirmed move, its counters there.
            let at = &moves[last];
            let sim = SimRobot::at(&room, sim_pose(at.pose_counts), (at.left, at.right));
            if moving {
                sim.link().request(&moves[m].command(&mission.drive)).unwrap();
            }
            let out = sim
                .send(&resume, &mission, &mut (), quiet())
                .unwrap_or_else(|e| panic!("{label}: {e}"));
            assert_eq!(out.report.rebases, 0, "{label}");
            let report = sim.report();
            let text = check_journal(&st.journal, n);
            if !ends.contains(&cut) {
                torn_seen += 1;
                assert!(
                    text.contains("journal ends in a torn entry; robot found"),
                    "{label}: {text}"
                );
            }
            if !moving {
                assert!(
                    text.contains(&format!("robot found at the end of move {} ", m + 1)),
                    "{label}: {text}"
                );
            }
            worst = worst.max(check_end(&report, &st.plan, &mission, &label));
        }
    }
    eprintln!(
        "{torn_seen} torn tails resumed, worst end error {worst:.4} mm (pulse rounding {:.4} mm)",
        mission.stats.max_rounding_error_mm
    );
    assert!(torn_seen > 40);
}

#[test]
fn a_journal_cut_after_a_killed_run_resumes_onto_the_plan() {
    // The same on a robot that drove there itself: the run dies having sent move m, the journal
    // loses its last line and a half.
    let st = setup();
    let a = args(&st, &[]);
    let mission = load_mission(&a).unwrap();
    let n = mission.moves.len();
    let m = n / 2;
    let room = room(&st.plan, &map_path(MAP));
    let sim = SimRobot::at_start(&room, &st.plan, FaultConfig::NONE);
    let mut die = AbandonAfter { moves: Some(m), send_next: true };
    let r = sim.send(&a, &mission, &mut die, quiet());
    assert!(matches!(r, Err(SendError::Robot { error: RobotError::Interrupted { .. }, .. })));
    let bytes = std::fs::read(&st.journal).unwrap();
    let ends: Vec<usize> =
        bytes.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i + 1).collect();
    let cut = ends[ends.len() - 3] + 5;
    std::fs::write(&st.journal, &bytes[..cut]).unwrap();
    let out = sim.send(&args(&st, &["--resume"]), &mission, &mut (), quiet()).expect("resumed");
    assert_eq!(out.report.rebases, 0);
    let report = sim.report();
    let text = check_journal(&st.journal, n);
    assert!(text.contains("journal ends in a torn entry; robot found"), "{text}");
    check_end(&report, &st.plan, &mission, "killed run");
    let dev = max_deviation_mm(&report.trace, &plan_mm(&st.plan));
    assert!(dev <= 1.0, "the track strays {dev:.2} mm from the plan");
}

/// Run the sender binary on the simulator with the plan at `plan` and `extra` arguments.
fn send_binary(plan: &Path, port: &str, extra: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(SEND)
        .arg(plan)
        .args(["--port", port, "--timeout-ms", "200", "--retries", "2", "--poll-ms", "2"])
        .args(extra)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// A plan that must be refused: the sender exits 2 naming it, and the robot hears nothing.
fn refused(plan: &PlanFile, st: &Setup, extra: &[&str]) -> String {
    let edited = st.plan_path.with_file_name("edited.json");
    plan.save(&edited).unwrap();
    let sim = Sim::start(sim_config(&st.plan, &map_path(MAP), FaultConfig::NONE, SPEEDUP));
    let (code, err) = send_binary(&edited, &sim.path, extra);
    let report = sim.finish();
    eprintln!("{err}");
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(report.stats.commands, 0, "the robot heard nothing");
    let start = report.trace[0];
    assert_eq!((report.final_pose.x_mm, report.final_pose.y_mm), (start.x_mm, start.y_mm));
    assert!(!err.contains("--resume"), "no resume hint for a refused plan: {err}");
    // --dry-run refuses it too.
    let (code, _) = send_binary(&edited, "none", &[&["--dry-run"], extra].concat());
    assert_eq!(code, Some(2));
    err
}

/// An obstacle pixel of the map whose square a body at its centre would overlap, away from the
/// border, nearest to `p` (px).
fn obstacle_near(p: [f64; 2], plan: &PlanFile) -> [f64; 2] {
    let map = isoc_host::maps::load(&map_path(MAP)).unwrap();
    let r = plan.robot_width_px / 2.0;
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for y in 0..map.height() {
        for x in 0..map.width() {
            let c = [x as f64 + 0.5, y as f64 + 0.5];
            let inside = c[0] > r + 1.0
                && c[1] > r + 1.0
                && c[0] < map.width() as f64 - r - 1.0
                && c[1] < map.height() as f64 - r - 1.0;
            let d = (c[0] - p[0]).hypot(c[1] - p[1]);
            if inside && !map.is_free(x as i64, y as i64) && d < best.1 {
                best = (c, d);
            }
        }
    }
    assert!(best.1.is_finite(), "the map has an interior obstacle");
    best.0
}

#[test]
fn an_edited_plan_is_refused_before_a_byte_is_sent() {
    let st = setup();
    let res = st.plan.resolution_mm_per_px;
    // One waypoint moved into an obstacle, pixels, millimetres and metres alike.
    let k = st.plan.waypoints_px.len() / 2;
    let mut p = st.plan.clone();
    let o = obstacle_near(p.waypoints_px[k], &p);
    p.waypoints_px[k] = o;
    p.waypoints_mm[k] = [o[0] * res, o[1] * res];
    let (mx, my) = p.map_frame().to_map((o[0], o[1]));
    p.waypoints_m.as_mut().unwrap()[k] = [mx, my];
    let err = refused(&p, &st, &[]);
    assert!(err.contains(&format!("waypoint {k} (")) && err.contains("of an obstacle"), "{err}");
    // All millimetres doubled.
    let mut p = st.plan.clone();
    p.waypoints_mm.iter_mut().for_each(|w| w.iter_mut().for_each(|v| *v *= 2.0));
    let err = refused(&p, &st, &[]);
    assert!(err.contains("waypoint 0:") && err.contains("waypoints_mm says"), "{err}");
    // One millimetre off, in one waypoint's millimetres only: the pixels disagree.
    let mut p = st.plan.clone();
    p.waypoints_mm[k][1] += 1.0;
    let err = refused(&p, &st, &[]);
    assert!(err.contains(&format!("waypoint {k}:")) && err.contains("waypoints_mm says"), "{err}");
    // ... even without the map check.
    let err = refused(&p, &st, &["--no-map-check"]);
    assert!(err.contains(&format!("waypoint {k}:")), "{err}");
}

#[test]
fn a_plan_for_another_map_is_refused() {
    let st = setup();
    // The recorded hash edited.
    let mut p = st.plan.clone();
    p.map.content_sha256 = Some("0".repeat(64));
    let err = refused(&p, &st, &[]);
    assert!(err.contains("is not the one the plan was made for"), "{err}");
    // The right hash, the wrong map: the same room with one more obstacle pixel.
    let map = isoc_host::maps::load(&map_path(MAP)).unwrap();
    let other = st.plan_path.with_file_name("other.pgm");
    let k = map.free().iter().position(|&f| f).unwrap();
    let mut pgm = format!("P5\n{} {}\n255\n", map.width(), map.height()).into_bytes();
    pgm.extend(map.free().iter().enumerate().map(|(i, &f)| if f && i != k { 255 } else { 0 }));
    std::fs::write(&other, &pgm).unwrap();
    let p = st.plan.clone();
    let err = refused(&p, &st, &["--map", s(&other)]);
    assert!(err.contains("is not the one the plan was made for"), "{err}");
    // A map that cannot be read.
    let err = refused(&p, &st, &["--map", "/nonexistent/map.png"]);
    assert!(err.contains("cannot be checked") && err.contains("--no-map-check"), "{err}");
    // --no-map-check drives the edited-hash plan's dry run, with a warning.
    let mut p = st.plan.clone();
    p.map.content_sha256 = Some("0".repeat(64));
    let edited = st.plan_path.with_file_name("hash.json");
    p.save(&edited).unwrap();
    let (code, err) = send_binary(&edited, "none", &["--dry-run", "--no-map-check"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("warning: --no-map-check"), "{err}");
}

/// A straight move far enough into the mission whose middle no earlier move comes near: there a
/// box is put that the map does not show.
fn unmapped_box(mission: &Mission, plan: &PlanFile) -> (usize, [f64; 2], f64) {
    let res = plan.resolution_mm_per_px;
    let half = 3.0; // px: a 6 px (46 mm) box
    let reach = plan.robot_width_px / 2.0 + half * std::f64::consts::SQRT_2 + 2.0;
    let moves = &mission.moves;
    let poses: Vec<[f64; 2]> = std::iter::once(plan.waypoints_px[0])
        .chain(moves.iter().map(|m| [m.pose_counts.x_mm / res, m.pose_counts.y_mm / res]))
        .collect();
    let seg = |p: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 == 0.0 {
            0.0
        } else {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        };
        (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
    };
    for k in moves.len() / 3..moves.len() {
        let (a, b) = (poses[k], poses[k + 1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if moves[k].kind != khepera_protocol::motion::MoveKind::Straight || len < 40.0 {
            continue;
        }
        let c = [a[0] + 0.6 * (b[0] - a[0]), a[1] + 0.6 * (b[1] - a[1])];
        let clear = (0..k).all(|i| seg(c, poses[i], poses[i + 1]) > reach);
        if clear {
            return (k, c, half);
        }
    }
    panic!("no straight for the box");
}

#[test]
fn a_wall_in_front_of_a_move_stops_the_robot_which_resumes_once_it_is_cleared() {
    let st = setup();
    let a = args(&st, &[]);
    let mission = load_mission(&a).unwrap();
    let n = mission.moves.len();
    let (k, c, half) = unmapped_box(&mission, &st.plan);
    let res = st.plan.resolution_mm_per_px;
    // The simulator's room has the box; the plan's map (checked by the sender) does not.
    let map = isoc_host::maps::load(&map_path(MAP)).unwrap();
    let boxed: Vec<bool> = (0..map.width() * map.height())
        .map(|i| {
            let (x, y) = ((i % map.width()) as f64 + 0.5, (i / map.width()) as f64 + 0.5);
            map.free()[i] && !((x - c[0]).abs() < half && (y - c[1]).abs() < half)
        })
        .collect();
    let boxed_room =
        khepera_sim::map::MapImage::from_free(map.width(), map.height(), &boxed, res).unwrap();
    let sim = SimRobot::new(Some(&boxed_room), FaultConfig::NONE, start_of(&st.plan));
    let e = sim.send(&a, &mission, &mut (), quiet()).unwrap_err();
    // Let the stopped robot prove it stays stopped: no re-send drives it on (30 s: what 300 ms
    // were to the pty simulator at 100 times real time).
    sim.wait(Duration::from_secs(30));
    let report = sim.report();
    eprintln!("{e}");
    let SendError::Robot {
        error: RobotError::Stalled { index, counts, travel, proximity, threshold, .. },
        confirmed,
        journal,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    assert_eq!(*index, k, "stalled in the move the box stands in");
    assert_eq!(*confirmed, k);
    assert_eq!(*travel, Travel::Forward);
    assert_eq!(obstacle_in_front(*proximity, *travel, *threshold), Some(true), "{e}");
    assert!(e.to_string().contains("obstacle in front"), "{e}");
    assert_eq!(report.collisions.len(), 1, "one contact, never pushed again");
    let hint = e.hint().unwrap();
    assert!(hint.contains("clear what blocks the robot") && hint.contains("--resume"), "{hint}");
    assert_eq!(*journal, JournalFate::Kept(st.journal.clone()));
    // Where the sender says the robot stands (dead reckoning of its counters) is where it is.
    let said = isoc_host::cmd::send::pose_at(&mission, *index, *counts);
    let pose = report.final_pose;
    let off = (said.x_mm - pose.x_mm).hypot(said.y_mm - pose.y_mm);
    assert!(off <= mission.stats.max_rounding_error_mm, "{said:?} against {pose:?}");

    // Cleared: the same robot (where it stopped, its counters) on the room without the box.
    let room = room(&st.plan, &map_path(MAP));
    let sim = SimRobot::at(&room, pose, *counts);
    let out = sim.send(&args(&st, &["--resume"]), &mission, &mut (), quiet());
    out.expect("resumed once cleared");
    let report = sim.report();
    check_journal(&st.journal, n);
    check_end(&report, &st.plan, &mission, "cleared");
}

/// `isoc send`'s run of `args` on `port` on the simulated `clock`: what the process prints of a
/// failure (`error: ...`, then its hint), and its exit code.
fn failed<P: std::io::Read + std::io::Write>(
    args: &SendArgs,
    port: P,
    clock: SimClock,
) -> (u8, String) {
    let mission = load_mission(args).unwrap();
    let stop = AtomicBool::new(false);
    let robot = RobotPort { port, name: "sim", clock };
    let e = send_on(args, &mission, robot, &stop, &mut (), true).unwrap_err();
    let hint = e.hint().map_or(String::new(), |h| format!("\nisoc send: {h}"));
    (e.exit_code(), format!("error: {e}{hint}"))
}

#[test]
fn each_error_says_what_to_do() {
    let st = setup();
    let p = s(&st.plan_path);
    let j = s(&st.journal);
    let on = |extra: &[&str]| {
        let mut a = vec![p, "--port", "sim", "--timeout-ms", "200", "--retries", "2"];
        a.extend(["--poll-ms", "2"]);
        a.extend(extra);
        send_args(&a)
    };
    // A robot that never answers, with a journal: nothing moved, nothing recorded; the journal
    // this run created is removed and the same command suggested.
    let (code, err) = failed(&on(&["--journal", j]), Silent, SimClock::default());
    eprintln!("{err}");
    assert_eq!(code, 1);
    assert!(err.contains("the robot has not moved and nothing was recorded"), "{err}");
    assert!(err.contains("run the same command again") && !err.contains("--resume"), "{err}");
    assert!(!st.journal.exists(), "the empty journal was removed");
    // A journal folder that does not exist: no resume hint.
    let (code, err) =
        failed(&on(&["--journal", "/nonexistent/j.log"]), Silent, SimClock::default());
    assert_ne!(code, 0);
    assert!(err.contains("/nonexistent/j.log") && !err.contains("--resume"), "{err}");

    // A journal of another mission: refused, exit 2, no resume hint.
    let other = st.plan_path.with_file_name("other.log");
    Journal::create(&other, &[khepera_protocol::motion::Move::ZERO]).unwrap();
    let room = room(&st.plan, &map_path(MAP));
    let sim = SimRobot::at_start(&room, &st.plan, FaultConfig::NONE);
    let (code, err) =
        failed(&on(&["--journal", s(&other), "--resume"]), sim.port(), sim.clock.clone());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("belongs to another mission") && !err.contains("continue with"), "{err}");
    // --resume without a journal file.
    let (code, err) = failed(&on(&["--journal", j, "--resume"]), sim.port(), sim.clock.clone());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("does not exist (start the mission without --resume)"), "{err}");

    // Interrupted after some moves: the journal holds them, a resume continues.
    let a = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--journal", j]);
    let mission = load_mission(&a).unwrap();
    let sim = SimRobot::at_start(&room, &st.plan, FaultConfig::NONE);
    let mut die = AbandonAfter { moves: Some(30), send_next: false };
    let e = sim.send(&a, &mission, &mut die, true).unwrap_err();
    let hint = e.hint().unwrap();
    assert!(hint.starts_with(&format!("continue with --journal {j} --resume")), "{hint}");
    assert!(hint.contains("holds 30 confirmed moves"), "{hint}");

    // --resume --dry-run (the `isoc send` process; it asks no robot): the journal checked and
    // left as it is, only what remains printed.
    let before = std::fs::read(&st.journal).unwrap();
    let out =
        Command::new(SEND).args([p, "--journal", j, "--resume", "--dry-run"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert_eq!(std::fs::read(&st.journal).unwrap(), before, "the journal is not touched");
    let lines: Vec<String> =
        String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect();
    let mut want = vec![String::new(), "B".into(), "R".into(), "J,l15000,l10".into()];
    want.extend(mission.moves[30..].iter().map(|m| format!("F,l{},l{}", m.left, m.right)));
    assert_eq!(lines, want);
    assert!(err.contains("confirms 30 of") && err.contains("From the end of move 30"), "{err}");
    assert!(
        err.contains(&format!(
            "remaining: {} of {} moves (from move 31)",
            mission.moves.len() - 30,
            mission.moves.len()
        )),
        "{err}"
    );
    // A torn tail is reported by the dry run, and still not cut.
    let mut torn = before.clone();
    torn.extend(b"30 12");
    std::fs::write(&st.journal, &torn).unwrap();
    let out =
        Command::new(SEND).args([p, "--journal", j, "--resume", "--dry-run"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ends in a torn entry (5 bytes"), "{err}");
    assert_eq!(std::fs::read(&st.journal).unwrap(), torn);
    std::fs::write(&st.journal, &before).unwrap();

    // Without a journal, a run that moved the robot cannot be continued.
    let a = send_args(&[p, "--port", "sim", "--poll-ms", "2"]);
    let sim = SimRobot::at_start(&room, &st.plan, FaultConfig::NONE);
    let mut die = AbandonAfter { moves: Some(5), send_next: false };
    let e = sim.send(&a, &mission, &mut die, true).unwrap_err();
    let hint = e.hint().unwrap();
    assert!(
        hint.contains("start again from the plan's start pose") && !hint.contains("--resume"),
        "{hint}"
    );
}
