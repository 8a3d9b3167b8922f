//! A client written from the Khepera III manual alone, against the firmware loop in-process with
//! a deterministic clock: every reply is the one the manual describes, and the robot keeps
//! serving after unknown, malformed and overlong lines.

mod common;

use common::{pair, Client};
use khepera_sim::{DriveParams, Firmware, FirmwareConfig, Pose};

fn robot() -> Client<'static> {
    Client::new(Firmware::new(FirmwareConfig::default(), None, Pose::default()).unwrap())
}

#[test]
fn manual_session() {
    let mut c = robot();
    assert_eq!(c.cmd("B"), "b,2,0");
    assert_eq!(c.cmd("D,l20000,l20000"), "d");
    c.wait(2_000_000);
    assert_eq!(c.cmd("E"), "e,20000,20000");
    let (l, r) = pair(&c.cmd("R"));
    assert!(l > 0 && l == r, "both wheels advanced equally: {l} {r}");
    assert_eq!(c.cmd("D,l0,l0"), "d");
    c.wait(2_000_000);
    assert_eq!(c.cmd("E"), "e,0,0");
    assert_eq!(c.cmd("I,l0,l0"), "i");
    assert_eq!(c.cmd("R"), "r,0,0");
    let before = c.fw.pose();
    assert_eq!(c.cmd("F,l2764,l2764"), "f");
    let took = c.wait_for_counts((2764, 2764), 10_000_000);
    let after = c.fw.pose();
    let moved = (after.x_mm - before.x_mm).hypot(after.y_mm - before.y_mm);
    let mpp = DriveParams::KHEPERA3.mm_per_pulse;
    assert!((moved - 128.8).abs() <= mpp, "one wheel turn: moved {moved} mm");
    assert!((after.heading - before.heading).abs() < 1e-9, "straight");
    assert!(took > 1_000_000, "a 129 mm trapezoid at 104 mm/s takes more than a second: {took}");

    // Unknown letter, garbage, overlong line, wrong argument count, missing prefix-free junk.
    assert_eq!(c.cmd("X"), "$");
    assert_eq!(c.cmd("Y,1,2"), "$");
    assert_eq!(c.send_raw(b"\x00\x01\xfe\xffgarbage\n", 1_000_000).unwrap(), "$");
    let long = "D".repeat(5_000);
    assert_eq!(c.cmd(&long), "$");
    assert_eq!(c.cmd("D,l1"), "$");
    assert_eq!(c.cmd("D,l1,l2,l3"), "$");
    assert_eq!(c.cmd("F,lxyz,l2"), "$");
    assert_eq!(c.cmd("DD"), "$");
    // Still serving, state intact.
    assert_eq!(c.cmd("R"), "r,2764,2764");
    assert_eq!(c.cmd("B"), "b,2,0");
}

#[test]
fn the_rest_of_the_table() {
    let mut c = robot();
    assert_eq!(c.cmd("A,2"), "a");
    assert_eq!(c.cmd("C,1,d5"), "c");
    assert_eq!(c.cmd("H,d0,d10,d1,d0"), "h");
    assert_eq!(c.cmd("J,l20000,l20"), "j");
    assert_eq!(c.cmd("K,0,1"), "k");
    assert_eq!(c.fw.leds() & 1, 1);
    assert_eq!(c.cmd("L,l1000,l1000"), "l");
    c.wait(10_000);
    assert_eq!(c.cmd("E"), "e,1000,1000", "open loop: no ramp");
    assert_eq!(c.cmd("M"), "m");
    assert_eq!(c.cmd("E"), "e,0,0");
    assert_eq!(c.cmd("R"), "r,0,0");
    let n = c.cmd("N");
    assert!(n.starts_with("n,") && n.split(',').count() == 13, "{n}");
    let o = c.cmd("O");
    assert!(o.starts_with("o,") && o.split(',').count() == 13, "{o}");
    for i in 0..=5 {
        assert!(c.cmd(&format!("V,{i}")).starts_with("v,"));
    }
    assert_eq!(c.cmd("V,6"), "$");
    let g = c.cmd("G,3");
    assert!(g.starts_with("g,") && g.split(',').count() == 18, "{g}");
    assert_eq!(c.cmd("G,9"), "$");
    assert_eq!(c.cmd("P,l-500,l-500"), "p");
    c.wait_for_counts((-500, -500), 5_000_000);
    // Timestamp: N's last field counts ms since Z.
    assert_eq!(c.cmd("Z"), "z");
    c.wait(250_000);
    let n = c.cmd("N");
    let ts: u32 = n.rsplit(',').next().unwrap().parse().unwrap();
    assert!((250..=260).contains(&ts), "{ts}");
}

#[test]
fn opposite_counts_turn_in_place_by_the_wheel_base_angle() {
    let mut c = robot();
    let p = DriveParams::KHEPERA3;
    assert_eq!(c.cmd("F,l1483,l-1483"), "f");
    c.wait_for_counts((1483, -1483), 10_000_000);
    let pose = c.fw.pose();
    let want = 2.0 * 1483.0 * p.mm_per_pulse / p.wheel_base_mm; // ≈ 90°
    assert!((pose.heading - want).abs() < 1e-9, "{} vs {want}", pose.heading);
    assert!((pose.heading_deg() - 90.0).abs() < 0.1);
    assert!(pose.x_mm.hypot(pose.y_mm) < 1e-9, "in place");
    // Positive heading is towards +y (image frame): left wheel forward is a clockwise turn.
    assert_eq!(c.cmd("I,l0,l0"), "i");
    assert_eq!(c.cmd("F,l1000,l1000"), "f");
    c.wait_for_counts((1000, 1000), 10_000_000);
    let q = c.fw.pose();
    let d = 1000.0 * p.mm_per_pulse;
    assert!(
        (q.x_mm - d * want.cos()).abs() < 1e-6 && (q.y_mm - d * want.sin()).abs() < 1e-6,
        "{q:?}"
    );
    assert!(q.y_mm > 46.0, "went towards +y: {q:?}");
}

#[test]
fn the_model_agrees_with_the_shared_odometry() {
    use khepera_protocol::motion::{odometry_step, DriveConfig, Pose as MPose};
    let cfg = DriveConfig::default();
    let mut c = Client::new(
        Firmware::new(
            FirmwareConfig {
                drive: DriveParams::from_drive_config(&cfg),
                ..FirmwareConfig::default()
            },
            None,
            Pose::default(),
        )
        .unwrap(),
    );
    // Same distance per wheel but different speeds make no arc; use one arc at a time: both
    // wheels reach their targets at the same time only if equal. So chain straight + turn moves.
    let moves = [(3000, 3000), (3500, 2500), (6000, 5000), (5000, 6000)];
    let mut odo = MPose::new(0.0, 0.0, 0.0);
    let mut prev = (0i64, 0i64);
    for (l, r) in moves {
        assert_eq!(c.cmd(&format!("F,l{l},l{r}")), "f");
        c.wait_for_counts((l, r), 20_000_000);
        odo = odometry_step(odo, l as i64 - prev.0, r as i64 - prev.1, &cfg);
        prev = (l as i64, r as i64);
        let p = c.fw.pose();
        assert!((p.x_mm - odo.x_mm).hypot(p.y_mm - odo.y_mm) < 1e-6, "{p:?} vs {odo:?}");
        assert!((p.heading - odo.heading_rad).abs() < 1e-9);
    }
}

#[test]
fn random_bytes_are_survivable() {
    let mut c = robot();
    let mut rng = khepera_sim::faults::XorShift64::new(99);
    let mut noise = vec![0u8; 200_000];
    for b in noise.iter_mut() {
        *b = rng.next_u64() as u8;
    }
    let mut out = [0u8; 256];
    let mut input = &noise[..];
    let mut replies = 0usize;
    while !input.is_empty() {
        c.now += 1_000;
        let r = c.fw.poll(c.now, input, &mut out, &mut ());
        input = &input[r.consumed..];
        replies += out[..r.written].iter().filter(|&&b| b == b'\n').count();
    }
    assert!(replies > 100, "noise was answered ({replies} replies)");
    // Whatever state the noise left (speeds, targets), the robot still answers a clean line.
    c.send_raw(b"\n", 100_000);
    c.rx.clear();
    assert_eq!(c.cmd("B"), "b,2,0");
    assert_eq!(c.cmd("M"), "m");
    assert_eq!(c.cmd("R"), "r,0,0");
}
