//! A silent port, a port that spews garbage, and a port that vanishes mid-mission: `isoc send`
//! ends with a clear error and a non-zero exit, within its timeouts, never hangs. The silent
//! and the garbage port are in-process ports on simulated time (what the link reads is all that
//! matters there); the vanished port is a real pty whose other side closes, in real time (the
//! operating system's errno of a hung-up device is what it tests).

use std::io::{self, Read, Write};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use isoc_e2e::simulated::Silent;
use isoc_e2e::virtual_robot::SimClock;
use isoc_e2e::*;
use isoc_host::cmd::send::{load_mission, send_on, RobotPort, SendError};
use isoc_host::robot::Clock;
use khepera_sim::FaultConfig;

const SEND: &str = env!("CARGO_BIN_EXE_isoc-e2e-send");

fn small_plan(dir: &std::path::Path) -> (std::path::PathBuf, isoc_host::planfile::PlanFile) {
    let path = dir.join("plan.json");
    let plan = plan(&map_path("02_001__120x222.png"), "17px", 7.65, &path);
    (path, plan)
}

/// A sender that has not ended after this long (simulated) hangs (its timeouts here end it in
/// about a second: 4 attempts of 200 ms). A hang detector, not a timing: how long the timeouts
/// take is the sender's unit tests' business.
const WATCHDOG: Duration = Duration::from_secs(60);

/// Run `isoc send`'s code on `port` (named `name`) on the simulated `clock`, with the reply
/// timeouts of the pty tests; returns (exit code, the error's message).
fn send<P: Read + Write>(
    plan: &std::path::Path,
    port: P,
    name: &str,
    clock: SimClock,
) -> (u8, String) {
    let args = send_args(&[
        plan.to_str().unwrap(),
        "--port",
        name,
        "--timeout-ms",
        "200",
        "--retries",
        "3",
    ]);
    let mission = load_mission(&args).unwrap();
    let stop = AtomicBool::new(false);
    let robot = RobotPort { port, name, clock: clock.clone() };
    let e: SendError = send_on(&args, &mission, robot, &stop, &mut (), true).unwrap_err();
    assert!(clock.now() < WATCHDOG, "isoc send on {name} hung ({:?} simulated)", clock.now());
    (e.exit_code(), e.to_string())
}

#[test]
fn silent_port_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, _) = small_plan(dir.path());
    let path = "silent";
    let (code, err) = send(&plan, Silent, path, SimClock::default());
    eprintln!("{err}");
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("no reply from robot on {path} after 4 attempts of 200 ms each")),
        "{err}"
    );
}

/// Line noise: random bytes, with line ends now and then, as from a wrong baud rate, 64 bytes
/// every 2 ms of simulated time; what is written to it is swallowed.
struct Garbage {
    clock: SimClock,
    next: Duration,
    x: u64,
}

impl Read for Garbage {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.clock.now() < self.next {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "no data"));
        }
        self.next = self.clock.now() + Duration::from_millis(2);
        let n = buf.len().min(64);
        for b in &mut buf[..n] {
            self.x ^= self.x << 13;
            self.x ^= self.x >> 7;
            self.x ^= self.x << 17;
            *b = (self.x >> 24) as u8;
        }
        Ok(n)
    }
}

impl Write for Garbage {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn garbage_port_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, _) = small_plan(dir.path());
    let path = "noisy";
    let clock = SimClock::default();
    let port = Garbage { clock: clock.clone(), next: Duration::ZERO, x: 0x9E37_79B9_7F4A_7C15 };
    let (code, err) = send(&plan, port, path, clock);
    eprintln!("{err}");
    assert_eq!(code, 1);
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
