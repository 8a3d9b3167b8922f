//! Missions interrupted and resumed from the journal: the sender killed in the middle of a move
//! (library hook) and the robot power-cycled between two runs, on the in-process simulated robot
//! on simulated time; and the `isoc send` process itself interrupted with Ctrl-C (SIGINT) and
//! killed (SIGKILL), over a pty in real time (a process and its signals: what the in-process
//! runs cannot be). Every run completes the mission with each move confirmed exactly once and
//! the track on the plan.

use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use isoc_e2e::simulated::{room, SimRobot};
use isoc_e2e::*;
use isoc_host::cmd::send::{load_mission, SendError};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::journal;
use isoc_host::robot::RobotError;
use khepera_protocol::text::Command;
use khepera_sim::FaultConfig;

const MAP: &str = "02_001__120x222.png";
const SEND: &str = env!("CARGO_BIN_EXE_isoc-e2e-send");

fn setup(dir: &Path) -> (PathBuf, PlanFile, PathBuf) {
    let plan_path = dir.join("plan.json");
    let plan = plan(&map_path(MAP), "17px", 7.65, &plan_path);
    (plan_path, plan, dir.join("journal.log"))
}

/// Every move confirmed exactly once, in order, and the mission marked done.
fn check_journal(path: &Path, moves: usize) {
    let j = journal::read(path).unwrap();
    assert!(j.done, "journal not complete");
    let idx: Vec<usize> = j.confirmed.iter().map(|c| c.0).collect();
    assert_eq!(idx, (0..moves).collect::<Vec<_>>(), "each move confirmed exactly once");
}

fn check_track(
    trace: &[khepera_sim::TracePoint],
    collisions: &[impl std::fmt::Debug],
    plan: &PlanFile,
    max_dev: f64,
) {
    let dev = max_deviation_mm(trace, &plan_mm(plan));
    let (ratio, _, _) = coverage_ratio(trace, plan, 65.0);
    eprintln!("max deviation {dev:.2} mm, coverage {:.3} %", ratio * 100.0);
    assert!(collisions.is_empty(), "{collisions:?}");
    assert!(dev <= max_dev, "track strays {dev:.2} mm");
    assert!(ratio >= 0.99, "coverage {ratio}");
}

#[test]
fn killed_mid_move_then_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan, journal) = setup(dir.path());
    let p = plan_path.to_str().unwrap();
    let j = journal.to_str().unwrap();
    let args = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--journal", j]);
    let mission = load_mission(&args).unwrap();
    let n = mission.moves.len();
    let room = room(&plan, &map_path(MAP));
    let sim = SimRobot::at_start(&room, &plan, FaultConfig::NONE);
    // Run 1 dies right after sending move 25 (confirmed: 0..=24).
    let mut hooks = AbandonAfter { moves: Some(25), send_next: true };
    let r1 = sim.send(&args, &mission, &mut hooks, quiet());
    assert!(
        matches!(
            r1,
            Err(SendError::Robot { error: RobotError::Interrupted { confirmed: 25 }, .. })
        ),
        "{r1:?}"
    );
    // The robot drives move 25 on its own meanwhile (3 s: what the 30 ms between the two runs
    // were to the pty simulator at 100 times real time).
    sim.wait(Duration::from_secs(3));
    let args2 = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--journal", j, "--resume"]);
    let out = sim.send(&args2, &mission, &mut (), quiet()).expect("resumed mission completes");
    assert_eq!(out.first_move, 25);
    // Move 26 driven on by the resumed run, or found done if the robot finished it meanwhile:
    // the counts add up either way.
    let r = &out.report;
    assert!(r.moves_found <= 1, "{r:?}");
    assert_eq!(out.first_move + r.moves_found + r.moves_driven, n, "{r:?}");
    assert_eq!(out.report.rebases, 0);
    let report = sim.report();
    check_journal(&journal, n);
    check_track(&report.trace, &report.collisions, &plan, 1.0);
    // Resuming a complete journal does nothing.
    let sim = SimRobot::at_start(&room, &plan, FaultConfig::NONE);
    let again = sim.send(&args2, &mission, &mut (), true).unwrap();
    assert_eq!(again.report.moves_driven, 0);
}

#[test]
fn robot_power_cycled_between_runs_is_rebased_from_the_journal() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan, journal) = setup(dir.path());
    let p = plan_path.to_str().unwrap();
    let j = journal.to_str().unwrap();
    let args = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--journal", j]);
    let mission = load_mission(&args).unwrap();
    let n = mission.moves.len();
    let room = room(&plan, &map_path(MAP));
    let sim = SimRobot::at_start(&room, &plan, FaultConfig::NONE);
    let mut hooks = AbandonAfter { moves: Some(40), send_next: false };
    let r1 = sim.send(&args, &mission, &mut hooks, quiet());
    assert!(r1.is_err());
    // Power cycle: `M` zeroes the counters and restores the power-on profile, as a reset does.
    {
        let mut link = sim.link();
        link.request(&Command::ResetMotors).unwrap();
        assert_eq!(link.read_counters().unwrap(), (0, 0));
    }
    let args2 = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--journal", j, "--resume"]);
    let out = sim.send(&args2, &mission, &mut (), quiet()).expect("resumed mission completes");
    assert_eq!(out.first_move, 40);
    assert_eq!(out.report.moves_driven, n - 40);
    let report = sim.report();
    check_journal(&journal, n);
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.contains("re-based to the journal's last confirmed move"), "{text}");
    check_track(&report.trace, &report.collisions, &plan, 1.0);
}

fn journal_lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().filter(|l| !l.starts_with('#')).count())
}

fn spawn(plan: &Path, port: &str, journal: &Path, resume: bool) -> std::process::Child {
    let mut c = Process::new(SEND);
    c.arg(plan)
        .args(["--port", port, "--poll-ms", "2", "--timeout-ms", "300"])
        .arg("--journal")
        .arg(journal);
    if resume {
        c.arg("--resume");
    }
    c.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
}

fn wait_for_lines(journal: &Path, n: usize, child: &mut std::process::Child) {
    let t0 = Instant::now();
    while journal_lines(journal) < n {
        assert!(child.try_wait().unwrap().is_none(), "sender ended early");
        assert!(t0.elapsed() < Duration::from_secs(60), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn sender_process_interrupted_and_killed_then_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan, journal) = setup(dir.path());
    let args = send_args(&[plan_path.to_str().unwrap(), "--port", "x"]);
    let n = load_mission(&args).unwrap().moves.len();
    let sim = Sim::start(sim_config(&plan, &map_path(MAP), FaultConfig::NONE, 100.0));

    // Ctrl-C after ~20 moves: the robot is stopped, exit 130, journal resumable.
    let mut child = spawn(&plan_path, &sim.path, &journal, false);
    wait_for_lines(&journal, 21, &mut child);
    let pid = child.id().to_string();
    assert!(Process::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after") && err.contains("--resume"), "{err}");

    // Resume, and SIGKILL it after ~30 more moves (mid-move: no chance to stop the robot).
    let done = journal_lines(&journal);
    let mut child = spawn(&plan_path, &sim.path, &journal, true);
    wait_for_lines(&journal, done + 30, &mut child);
    child.kill().unwrap();
    let _ = child.wait();

    // Resume to the end.
    let child = spawn(&plan_path, &sim.path, &journal, true);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("mission complete"), "{err}");
    let report = sim.finish();
    check_journal(&journal, n);
    // Ctrl-C stops the robot with `D,l0,l0` mid-move; the resumed run re-sends that move's
    // absolute target, so the track stays on the plan.
    check_track(&report.trace, &report.collisions, &plan, 1.0);
}
