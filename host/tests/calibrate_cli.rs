//! `isoc calibrate` from typed offsets: the printed corrections and `isoc send` options, and
//! clear errors on bad measurements.

use std::process::{Command, Output};

use isoc_host::robot::umbmark::{end_offset, square, Direction};
use khepera_protocol::motion::DriveConfig;

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

#[test]
fn typed_offsets_of_a_known_robot_give_its_geometry_and_the_send_options() {
    // The offsets a robot with an 88.88 mm wheel base and a 1.01 ratio ends at (exact odometry).
    let truth = DriveConfig { wheel_base_mm: 88.88, wheel_ratio: 1.01, ..DriveConfig::default() };
    let nominal = DriveConfig::default();
    let cw = end_offset(&square(500.0, Direction::Clockwise, &nominal).unwrap(), &truth);
    let ccw = end_offset(&square(500.0, Direction::CounterClockwise, &nominal).unwrap(), &truth);
    let (a, b) = (
        format!("{:.2},{:.2}", cw.forward_mm, cw.left_mm),
        format!("{:.2},{:.2}", ccw.forward_mm, ccw.left_mm),
    );
    let o = isoc(&["calibrate", "--side-mm", "500", "--cw", &a, "--ccw", &b]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Offsets typed to 0.01 mm: the geometry comes back to a few thousandths.
    assert!(out.contains("--wheel-base-mm 88.88"), "{out}");
    assert!(out.contains("--wheel-ratio 1.0100"), "{out}");
    assert!(out.contains("E_max,syst"), "{out}");
}

#[test]
fn bad_measurements_are_refused_with_a_clear_message() {
    for (args, needle) in [
        (vec!["calibrate", "--cw", "10,5"], "both directions"),
        (vec!["calibrate", "--cw", "10,x", "--ccw", "1,1"], "not a number"),
        (vec!["calibrate", "--cw", "900,0", "--ccw", "1,1"], "more than the 500 mm side"),
        (vec!["calibrate", "--side-mm", "-3", "--cw", "1,1", "--ccw", "1,1"], "positive"),
    ] {
        let o = isoc(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
}
