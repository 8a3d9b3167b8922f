//! The `khepera-sim` binary over a real pseudo-terminal, talked to with the `serialport` crate as
//! a stock client would: the `pty:` line, the manual's replies, survival of bad lines, a clean
//! exit when the client hangs up, and the trace file.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(10);

struct Sim {
    child: Child,
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Start the binary and return it with the slave path it printed.
fn spawn(args: &[&str]) -> (Sim, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_khepera-sim"))
        .arg("--pty")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn khepera-sim");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(TIMEOUT).expect("the pty: line within 10 s");
    let path = line
        .trim_end()
        .strip_prefix("pty: ")
        .unwrap_or_else(|| panic!("first line {line:?}"))
        .to_string();
    (Sim { child }, path)
}

struct Port {
    port: Box<dyn serialport::SerialPort>,
    rx: Vec<u8>,
}

impl Port {
    fn open(path: &str) -> Self {
        let port = serialport::new(path, 115_200)
            .timeout(Duration::from_millis(100))
            .open()
            .expect("open the pty slave");
        Port { port, rx: Vec::new() }
    }

    fn cmd(&mut self, line: &[u8]) -> String {
        self.port.write_all(line).unwrap();
        self.port.write_all(b"\n").unwrap();
        self.port.flush().unwrap();
        self.read_line()
    }

    fn read_line(&mut self) -> String {
        let start = Instant::now();
        let mut buf = [0u8; 256];
        loop {
            if let Some(pos) = self.rx.windows(2).position(|w| w == b"\r\n") {
                let line = String::from_utf8_lossy(&self.rx[..pos]).into_owned();
                self.rx.drain(..pos + 2);
                return line;
            }
            assert!(start.elapsed() < TIMEOUT, "no reply within 10 s (got {:?})", self.rx);
            match self.port.read(&mut buf) {
                Ok(n) => self.rx.extend_from_slice(&buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) => panic!("read: {e}"),
            }
        }
    }
}

fn pair(reply: &str) -> (i32, i32) {
    let f: Vec<&str> = reply.split(',').collect();
    assert_eq!(f.len(), 3, "{reply:?}");
    (f[1].parse().unwrap(), f[2].parse().unwrap())
}

#[test]
fn manual_client_over_a_pty() {
    let dir = std::env::temp_dir().join(format!("khepera-sim-pty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("trace.csv");
    let (mut sim, path) = spawn(&["--speedup", "50", "--trace", trace.to_str().unwrap()]);
    let mut p = Port::open(&path);

    assert_eq!(p.cmd(b"B"), "b,2,0");
    assert_eq!(p.cmd(b"D,l20000,l20000"), "d");
    // 200 ms real = 10 s simulated: well past the ramp.
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(p.cmd(b"E"), "e,20000,20000");
    let (l, r) = pair(&p.cmd(b"R"));
    assert!(l > 0 && l == r, "{l} {r}");
    assert_eq!(p.cmd(b"D,l0,l0"), "d");
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(p.cmd(b"E"), "e,0,0");
    assert_eq!(p.cmd(b"I,l0,l0"), "i");
    assert_eq!(p.cmd(b"F,l2764,l2764"), "f");
    let start = Instant::now();
    loop {
        let r = p.cmd(b"R");
        if r == "r,2764,2764" && p.cmd(b"E") == "e,0,0" {
            break;
        }
        assert!(start.elapsed() < TIMEOUT, "F did not finish: {r}");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(p.cmd(b"X"), "$");
    assert_eq!(p.cmd(b"\x01\x02\xff garbage"), "$");
    assert_eq!(p.cmd(&[b'J'; 3000]), "$");
    assert_eq!(p.cmd(b"D,l1"), "$");
    assert_eq!(p.cmd(b"R"), "r,2764,2764", "still serving");

    // Hanging up ends the simulator cleanly.
    drop(p);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = sim.child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < TIMEOUT, "simulator still running after the client closed");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let mut err = String::new();
    sim.child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(err.contains("client closed the link"), "{err}");

    let csv = std::fs::read_to_string(&trace).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t_s,x_mm,y_mm,heading_deg"));
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(rows.len() > 10, "{} rows", rows.len());
    assert!(rows.windows(2).all(|w| w[0][0] <= w[1][0]), "time increases");
    let last = rows.last().unwrap();
    // D at 139 mm/s for a while, then one wheel turn: far ahead along +x, y and heading 0.
    assert!(last[1] > 128.8 && last[2].abs() < 1e-6 && last[3].abs() < 1e-6, "{last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_refused() {
    let out = Command::new(env!("CARGO_BIN_EXE_khepera-sim"))
        .args(["--drop-rate", "1.5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let out = Command::new(env!("CARGO_BIN_EXE_khepera-sim"))
        .args(["--map", "/nonexistent.png", "--resolution", "5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nonexistent"));
}

#[test]
fn device_mode_serves_an_existing_tty() {
    use serialport::{SerialPort, TTYPort};
    // The test owns a pty pair and hands the slave to the simulator as its "serial device".
    let (mut master, slave) = TTYPort::pair().unwrap();
    master.set_timeout(Duration::from_millis(100)).unwrap();
    let path = slave.name().unwrap();
    let mut sim = Sim {
        child: Command::new(env!("CARGO_BIN_EXE_khepera-sim"))
            .args(["--device", &path, "--speedup", "50", "--quiet"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    };
    // Keep asking until the simulator has opened the device and answers.
    let start = Instant::now();
    let mut got = Vec::new();
    let mut buf = [0u8; 64];
    while !got.ends_with(b"b,2,0\r\n") {
        assert!(start.elapsed() < TIMEOUT, "no answer on --device: {got:?}");
        master.write_all(b"B\n").unwrap();
        std::thread::sleep(Duration::from_millis(50));
        while let Ok(n) = master.read(&mut buf) {
            if n == 0 {
                break;
            }
            got.extend_from_slice(&buf[..n]);
            if got.ends_with(b"\r\n") {
                break;
            }
        }
    }
    assert!(sim.child.try_wait().unwrap().is_none(), "still serving");
    drop(slave);
}

#[test]
fn map_start_and_collision_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("khepera-sim-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A PGM arena, 100 x 60 px at 10 mm/px, 5-px walls: free inside [50, 950] x [50, 550] mm.
    let (w, h) = (100usize, 60usize);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            let wall = x < 5 || y < 5 || x >= w - 5 || y >= h - 5;
            pgm.push(if wall { 0 } else { 255 });
        }
    }
    let map = dir.join("arena.pgm");
    std::fs::write(&map, pgm).unwrap();
    let trace = dir.join("trace.csv");
    let (mut sim, path) = spawn(&[
        "--map",
        map.to_str().unwrap(),
        "--resolution",
        "10",
        "--start",
        "30,30,180",
        "--speedup",
        "100",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    let mut p = Port::open(&path);
    let n = p.cmd(b"N");
    assert!(n.starts_with("n,"), "{n}");
    // Heading 180°: forward is -x; the wall face is at x = 50 mm, 250 mm ahead.
    assert_eq!(p.cmd(b"D,l20000,l20000"), "d");
    let start = Instant::now();
    while p.cmd(b"E") != "e,0,0" {
        assert!(start.elapsed() < TIMEOUT, "never stopped at the wall");
        std::thread::sleep(Duration::from_millis(5));
    }
    let n = p.cmd(b"N");
    let front: Vec<u16> = n.split(',').skip(4).take(2).map(|v| v.parse().unwrap()).collect();
    assert!(front.iter().all(|&v| v > 1000), "front sensors at contact: {n}");
    drop(p);
    let start = Instant::now();
    while sim.child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < TIMEOUT, "simulator still running");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut err = String::new();
    sim.child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(err.contains("collision at"), "{err}");
    let csv = std::fs::read_to_string(&trace).unwrap();
    let last: Vec<f64> =
        csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert!((last[1] - 115.0).abs() < 1.0 && (last[2] - 300.0).abs() < 1e-6, "{last:?}");
    assert!((last[3].abs() - 180.0).abs() < 1e-6, "{last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mission_in_q_lines_over_the_pty() {
    use khepera_protocol::frame::{encode_q_line, Envelope, MissionFrames, MAX_Q_LINE};
    use khepera_protocol::motion::{compile, DriveConfig, Move, Pose};
    let (_sim, path) = spawn(&["--speedup", "100", "--quiet"]);
    let mut p = Port::open(&path);
    assert_eq!(p.cmd(b"Q"), "q,version,1");
    let cfg = DriveConfig::default();
    // 40 legs: enough moves for several chunks (20 moves each), long Q lines.
    let plan: Vec<(f64, f64)> =
        (0..=40).map(|i| (f64::from(i % 2) * 60.0, f64::from(i / 2) * 20.0)).collect();
    let mut moves = vec![Move::ZERO; 200];
    let stats = compile(&plan, Some(0.0), &cfg, &mut moves).unwrap();
    let moves = &moves[..stats.moves];
    let frames = MissionFrames::new(1, moves, &cfg, Pose::new(0.0, 0.0, 0.0)).unwrap();
    let n = frames.frame_count();
    assert!(n > 4);
    let mut buf = [0u8; MAX_Q_LINE + 1];
    for (i, body) in frames.enumerate() {
        let len = encode_q_line(&Envelope::new(i as u16, body), &mut buf).unwrap();
        let reply = p.cmd(&buf[..len - 1]);
        let want = if i + 1 == n { format!("q,done,{i}") } else { format!("q,ok,{i}") };
        assert_eq!(reply, want);
    }
    let last = moves.last().unwrap();
    let want = format!("r,{},{}", last.left, last.right);
    let start = Instant::now();
    loop {
        let r = p.cmd(b"R");
        if r == want && p.cmd(b"E") == "e,0,0" {
            break;
        }
        assert!(start.elapsed() < TIMEOUT, "mission not finished: {r}, want {want}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn ros_yaml_map_and_start_from_a_plan() {
    // A 60 x 40 px room at 5 mm/px (a ROS YAML map: 0.005 m/px) with a one-pixel wall all round
    // and, ahead of the robot, a strip of grey 150: "unknown" by ROS's rule (occupancy
    // p = 105/255 lies between free_thresh and occupied_thresh), an obstacle for isoc, though
    // brighter than the threshold of a plain image.
    let dir = std::env::temp_dir().join(format!("khepera-sim-yaml-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (60usize, 40usize);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            let wall = x == 0 || y == 0 || x == w - 1 || y == h - 1;
            pgm.push(if wall {
                0
            } else if (40..42).contains(&x) {
                150
            } else {
                255
            });
        }
    }
    std::fs::write(dir.join("room.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("room.yaml"),
        "image: room.pgm\nresolution: 0.005\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    // The plan's start: (20, 20) px, heading 0 (towards the strip).
    std::fs::write(
        dir.join("plan.json"),
        r#"{"version": 1, "approach": "auto", "angle_deg": 0.0, "robot_width_px": 26.0,
            "resolution_mm_per_px": 5.0, "map": {"path": "room.yaml", "width": 60, "height": 40},
            "start_px": [20.0, 20.0], "start_heading_deg": 0.0,
            "waypoints_px": [[20.0, 20.0], [25.0, 20.0]], "waypoints_mm": [[100.0, 100.0], [125.0, 100.0]],
            "legs": ["main"],
            "stats": {"length_px": 5.0, "length_mm": 25.0, "main_length_px": 5.0, "aux_length_px": 0.0,
                      "coverage_pct": 1.0, "coverable_px": 1, "covered_px": 1, "free_px": 1,
                      "unreachable_px": 0, "turns": 0, "turning_deg": 0.0, "main_segments": 1,
                      "regions": 1, "plan_ms": 1.0, "workspace_bytes": 1}}"#,
    )
    .unwrap();
    let trace = dir.join("trace.csv");
    let d = |f: &str| dir.join(f).to_str().unwrap().to_string();
    let (mut sim, path) = spawn(&[
        "--map",
        &d("room.yaml"),
        "--start-from",
        &d("plan.json"),
        "--trace",
        trace.to_str().unwrap(),
        "--speedup",
        "50",
        "--persist",
    ]);
    let mut p = Port::open(&path);
    assert_eq!(p.cmd(b"B"), "b,2,0");
    // Drive ahead until the body meets the strip: x = 40 px - 13 px, 35 mm on.
    assert_eq!(p.cmd(b"D,l10000,l10000"), "d");
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(p.cmd(b"E"), "e,0,0", "stopped by the collision");
    drop(p);
    // With --persist the hang-up does not end it; Ctrl-C does, with the summary.
    std::thread::sleep(Duration::from_millis(100));
    assert!(sim.child.try_wait().unwrap().is_none(), "still serving after the hang-up");
    let pid = sim.child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = sim.child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < TIMEOUT, "simulator still running after Ctrl-C");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let mut err = String::new();
    sim.child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(err.contains("stopped") && err.contains(" 1 collisions"), "{err}");
    let csv = std::fs::read_to_string(&trace).unwrap();
    let first: Vec<f64> =
        csv.lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(&first[1..], [100.0, 100.0, 0.0], "the plan's start, at the YAML's 5 mm/px");
    let last: Vec<f64> =
        csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    // The body's rim stops at the strip's face, x = 200 mm: the centre 65 mm before it.
    assert!((last[1] - 135.0).abs() < 0.5, "{last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
