//! A silent port, a port that spews garbage, and a port that vanishes mid-mission: `isoc send`
//! ends with a clear error and a non-zero exit, within its timeouts, never hangs.

use std::io::Write;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use isoc_e2e::*;
use khepera_sim::FaultConfig;
use serialport::{SerialPort, TTYPort};

const SEND: &str = env!("CARGO_BIN_EXE_isoc-e2e-send");

fn small_plan(dir: &std::path::Path) -> (std::path::PathBuf, isoc_host::planfile::PlanFile) {
    let path = dir.join("plan.json");
    let plan = plan(&map_path("02_001__120x222.png"), "17px", 7.65, &path);
    (path, plan)
}

/// A sender that has not ended after this long hangs (its timeouts here end it in about a
/// second: 4 attempts of 200 ms); the watchdog kills it and fails the test. A hang detector,
/// not a timing: how long the timeouts take is the sender's unit tests' business.
const WATCHDOG: Duration = Duration::from_secs(60);

/// Run the sender on `port` and return (exit code, stderr); a sender that hangs fails the test.
fn send(plan: &std::path::Path, port: &str, extra: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(SEND)
        .arg(plan)
        .args(["--port", port, "--timeout-ms", "200", "--retries", "3"])
        .args(extra)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the sender");
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed() > WATCHDOG {
            let _ = child.kill();
            panic!("isoc send on {port} hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn silent_port_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, _) = small_plan(dir.path());
    // The master side is held open and never answers.
    let (master, slave) = TTYPort::pair().unwrap();
    cloexec(&master);
    cloexec(&slave);
    let path = slave.name().unwrap();
    let (code, err) = send(&plan, &path, &[]);
    eprintln!("{err}");
    assert_eq!(code, Some(1));
    assert!(
        err.contains(&format!("no reply from robot on {path} after 4 attempts of 200 ms each")),
        "{err}"
    );
}

#[test]
fn garbage_port_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, _) = small_plan(dir.path());
    let (mut master, slave) = TTYPort::pair().unwrap();
    cloexec(&master);
    cloexec(&slave);
    let path = slave.name().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let spew = std::thread::spawn({
        let stop = stop.clone();
        move || {
            // Line noise: random bytes, with line ends now and then, as from a wrong baud rate.
            let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
            let mut buf = [0u8; 64];
            while !stop.load(Ordering::Relaxed) {
                for b in buf.iter_mut() {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    *b = (x >> 24) as u8;
                }
                let _ = master.write(&buf);
                let mut sink = [0u8; 256];
                let _ = master.set_timeout(Duration::from_millis(1));
                let _ = std::io::Read::read(&mut master, &mut sink);
                std::thread::sleep(Duration::from_millis(2));
            }
        }
    });
    let (code, err) = send(&plan, &path, &[]);
    stop.store(true, Ordering::Relaxed);
    spew.join().unwrap();
    eprintln!("{err}");
    assert_eq!(code, Some(1));
    assert!(
        err.contains(&format!("the device on {path} does not speak the Khepera III protocol")),
        "{err}"
    );
}

#[test]
fn vanished_port_ends_with_an_error_and_a_resumable_journal() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = small_plan(dir.path());
    let journal = dir.path().join("journal.log");
    let sim =
        Sim::start(sim_config(&plan, &map_path("02_001__120x222.png"), FaultConfig::NONE, 100.0));
    let child = Command::new(SEND)
        .arg(&plan_path)
        .args(["--port", &sim.path, "--timeout-ms", "200", "--poll-ms", "2"])
        .arg("--journal")
        .arg(&journal)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count()) < 10 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    // The robot side goes away: the simulator stops and its pty master closes.
    drop(sim);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("lost the serial port"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let j = isoc_host::robot::journal::read(&journal).unwrap();
    assert!(!j.done && j.confirmed.len() >= 9);
}
