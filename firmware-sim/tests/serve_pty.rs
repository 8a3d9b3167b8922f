//! The library's `serve` on a thread over a pty pair (the way the host's end-to-end tests use
//! it): replies, a collision in the report, the trace file, and both ways of ending.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use khepera_sim::map::MapImage;
use khepera_sim::serve::EndReason;
use khepera_sim::{serve, Pose, SimConfig};
use serialport::{SerialPort, TTYPort};

const TIMEOUT: Duration = Duration::from_secs(10);

fn cmd(port: &mut TTYPort, line: &str) -> String {
    port.write_all(line.as_bytes()).unwrap();
    port.write_all(b"\n").unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 128];
    let start = Instant::now();
    while !got.ends_with(b"\r\n") {
        assert!(start.elapsed() < TIMEOUT, "no reply to {line:?}");
        match port.read(&mut buf) {
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("{e}"),
        }
    }
    String::from_utf8(got[..got.len() - 2].to_vec()).unwrap()
}

/// 1 m x 0.6 m at 5 mm/px, 10-px walls.
fn arena() -> Arc<MapImage> {
    let (w, h) = (200, 120);
    let mut g = vec![255u8; w * h];
    for y in 0..h {
        for x in 0..w {
            if x < 10 || y < 10 || x >= w - 10 || y >= h - 10 {
                g[y * w + x] = 0;
            }
        }
    }
    Arc::new(MapImage::from_grey(w, h, &g, 5.0).unwrap())
}

#[test]
fn serve_on_a_thread_collides_traces_and_stops() {
    let (master, mut slave) = TTYPort::pair().unwrap();
    slave.set_timeout(Duration::from_millis(50)).unwrap();
    let dir = std::env::temp_dir().join(format!("khepera-sim-serve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("trace.csv");
    let cfg = SimConfig {
        map: Some(arena()),
        start: SimConfig::start_px(100.0, 60.0, 0.0, 5.0),
        speedup: 100.0,
        trace_csv: Some(csv.clone()),
        log: false,
        ..SimConfig::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let sim = std::thread::spawn({
        let stop = stop.clone();
        move || serve(master, cfg, stop)
    });
    assert_eq!(cmd(&mut slave, "B"), "b,2,0");
    assert_eq!(cmd(&mut slave, "D,l30000,l30000"), "d");
    // 385 mm at ~208 mm/s: under 2 s simulated, 20 ms real; wait for the stop.
    let start = Instant::now();
    while cmd(&mut slave, "E") != "e,0,0" {
        assert!(start.elapsed() < TIMEOUT, "never stopped");
        std::thread::sleep(Duration::from_millis(5));
    }
    stop.store(true, Ordering::Relaxed);
    let report = sim.join().unwrap().unwrap();
    assert_eq!(report.end, EndReason::Stopped);
    assert_eq!(report.collisions.len(), 1, "{:?}", report.collisions);
    let at = report.collisions[0].at;
    assert!(at.x_mm > 884.0 && at.x_mm <= 885.0, "{at:?}");
    assert_eq!(report.final_pose.x_mm, at.x_mm);
    assert!(report.stats.commands >= 3);
    assert!(report.trace.len() > 10);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "t_s,x_mm,y_mm,heading_deg");
    assert_eq!(rows.len() - 1, report.trace.len(), "file and report agree");
    assert_eq!(rows[1], "0.000,500.000,300.000,0.000");
    let _ = std::fs::remove_dir_all(&dir);
    drop(slave);
}

#[test]
fn serve_ends_cleanly_when_the_peer_closes() {
    let (master, mut slave) = TTYPort::pair().unwrap();
    slave.set_timeout(Duration::from_millis(50)).unwrap();
    let cfg = SimConfig { speedup: 50.0, log: false, ..SimConfig::default() };
    let stop = Arc::new(AtomicBool::new(false));
    let sim = std::thread::spawn(move || serve(master, cfg, stop));
    assert_eq!(cmd(&mut slave, "R"), "r,0,0");
    drop(slave);
    let start = Instant::now();
    while !sim.is_finished() {
        assert!(start.elapsed() < TIMEOUT, "serve did not notice the hang-up");
        std::thread::sleep(Duration::from_millis(10));
    }
    let report = sim.join().unwrap().unwrap();
    assert_eq!(report.end, EndReason::PeerClosed);
    assert_eq!(report.stats.commands, 1);
    assert_eq!(report.final_pose, Pose::default());
}

#[test]
fn the_shared_maps_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    let mut n = 0;
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "png" || x == "pgm") {
            let m = MapImage::load(&p, 10.0).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(m.width() > 0 && m.height() > 0);
            n += 1;
        }
    }
    assert!(n > 0);
}
