use super::*;

#[test]
fn each_firmware_has_its_documented_constants() {
    // The host's tables (khepera_protocol::motion) and the simulator's agree.
    for (major, host) in [
        (2, khepera_protocol::motion::DriveConfig::KHEPERA3_FW2),
        (3, khepera_protocol::motion::DriveConfig::KHEPERA3_FW3),
    ] {
        let d = DriveParams::for_firmware(major);
        assert_eq!(d.mm_per_pulse, host.mm_per_pulse, "firmware {major}");
        assert_eq!(d.units_per_mm_s, host.speed_units_per_mm_s, "firmware {major}");
    }
    assert_eq!(DriveParams::for_firmware(3).mm_per_pulse, 0.03068);
    assert_eq!(DriveParams::for_firmware(3).units_per_mm_s, 218.72);
}

fn run_until_idle(r: &mut Robot, max_s: f64) -> f64 {
    let dt = 0.001;
    let mut t = 0.0;
    while !r.is_idle() && t < max_s {
        r.step(dt);
        t += dt;
    }
    t
}

#[test]
fn one_wheel_turn_is_128_8_mm_straight() {
    let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
    r.move_to(2764, 2764, true);
    let t = run_until_idle(&mut r, 10.0);
    assert!(r.is_idle(), "still moving after {t} s");
    assert_eq!(r.counters(), (2764, 2764));
    assert!((r.pose.x_mm - 128.8).abs() < 0.05, "{:?}", r.pose);
    assert!(r.pose.y_mm.abs() < 1e-9 && r.pose.heading.abs() < 1e-9);
}

#[test]
fn opposite_counts_turn_in_place() {
    let p = DriveParams::KHEPERA3;
    let mut r = Robot::new(p, Pose::default());
    // Left forward, right backward: a right turn, heading grows (towards +y).
    r.move_to(500, -500, true);
    run_until_idle(&mut r, 10.0);
    let want = 2.0 * 500.0 * p.mm_per_pulse / p.wheel_base_mm;
    assert!((r.pose.heading - want).abs() < 1e-9, "{} vs {want}", r.pose.heading);
    assert!(r.pose.x_mm.hypot(r.pose.y_mm) < 1e-9);
}

#[test]
fn trapezoid_respects_profile() {
    let p = DriveParams::KHEPERA3;
    let mut r = Robot::new(p, Pose::default());
    r.set_profile(10_000, 10);
    r.move_to(20_000, 20_000, true);
    let acc = p.acc_to_pulses_s2(10);
    let vmax = p.units_to_pulses_s(10_000.0);
    let mut prev = 0.0;
    let mut peak: f64 = 0.0;
    for _ in 0..20_000 {
        r.step(0.001);
        let v = r.left.vel;
        assert!(v <= vmax + 1e-9);
        assert!(
            (v - prev).abs() <= acc * 0.001 * 1.001 + 1e-9 || v == 0.0,
            "dv {} > {} at v {v}, d {}",
            (v - prev).abs(),
            acc * 0.001,
            20_000.0 - r.left.pos
        );
        peak = peak.max(v);
        prev = v;
        if r.is_idle() {
            break;
        }
    }
    assert!(r.is_idle());
    assert_eq!(r.counters(), (20_000, 20_000));
    assert!((peak - vmax).abs() < 1e-6, "cruise speed reached");
}

#[test]
fn speed_ramps_and_is_reported_in_units() {
    let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
    r.set_speed(20_000, -20_000);
    r.step(0.1);
    let (l, _) = r.speeds();
    assert_eq!(l, 2_880, "0.1 s at 200 mm/s² = 20 mm/s");
    for _ in 0..1000 {
        r.step(0.001);
    }
    assert_eq!(r.speeds(), (20_000, -20_000), "0.69 s to reach 139 mm/s");
    r.set_speed(99_999, 0);
    for _ in 0..6000 {
        r.step(0.001);
    }
    assert_eq!(r.speeds().0, 43_000, "clamped to the regulated maximum");
}

#[test]
fn direct_move_runs_at_max_speed() {
    let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
    r.move_to(1000, 1000, false);
    r.step(0.001);
    assert_eq!(r.speeds(), (15_000, 15_000));
    run_until_idle(&mut r, 5.0);
    assert_eq!(r.counters(), (1000, 1000));
}

#[test]
fn unequal_wheels_drive_an_arc_on_equal_counts() {
    // Right wheel 1 % larger: equal counts turn the robot left (heading decreases) by
    // L (f_l - f_r) / B, while the counters report exactly the pulses the wheels turned.
    let p = DriveParams { wheel_ratio: 1.01, ..DriveParams::KHEPERA3 };
    let mut r = Robot::new(p, Pose::default());
    r.move_to(20_000, 20_000, true);
    run_until_idle(&mut r, 60.0);
    assert_eq!(r.counters(), (20_000, 20_000));
    let (fl, fr) = p.wheel_factors();
    assert!((fl + fr - 2.0).abs() < 1e-12, "the mean diameter is nominal");
    let l = 20_000.0 * p.mm_per_pulse;
    let want = l * (fl - fr) / p.wheel_base_mm;
    assert!(want < 0.0);
    assert!((r.pose.heading - want).abs() < 1e-9, "{} vs {want}", r.pose.heading);
    // The arc's chord: the robot ends short of L and off to the left (-y).
    let chord = 2.0 * l / want.abs() * (want.abs() / 2.0).sin();
    assert!((r.pose.x_mm.hypot(r.pose.y_mm) - chord).abs() < 1e-6);
    assert!(r.pose.y_mm < 0.0);
}

#[test]
fn the_true_wheel_base_decides_the_turn() {
    let p = DriveParams { wheel_base_mm: 88.88, ..DriveParams::KHEPERA3 };
    let mut r = Robot::new(p, Pose::default());
    r.move_to(1000, -1000, true);
    run_until_idle(&mut r, 10.0);
    let want = 2.0 * 1000.0 * p.mm_per_pulse / 88.88;
    assert!((r.pose.heading - want).abs() < 1e-9);
    assert_eq!(r.counters(), (1000, -1000));
}

/// Drive a 200 mm straight from rest and return the heading change.
fn straight_heading_change(r: &mut Robot) -> f64 {
    let h0 = r.pose.heading;
    let (l, rr) = r.counters();
    r.move_to(l + 4292, rr + 4292, true);
    run_until_idle(r, 10.0);
    wrap_angle(r.pose.heading - h0)
}

#[test]
fn slip_is_seeded_and_gives_the_stated_heading_noise() {
    let p = DriveParams { slip: 0.01, ..DriveParams::KHEPERA3 };
    let run = |seed| {
        let mut r = Robot::with_seed(p, Pose::default(), seed);
        (0..3).map(|_| straight_heading_change(&mut r)).collect::<std::vec::Vec<_>>()
    };
    assert_eq!(run(7), run(7), "same seed, same slip");
    assert_ne!(run(7), run(8));
    // Heading noise of one straight: sqrt(2) slip s_ramp / B, s_ramp the travel on the two
    // ramps: v^2 / a (104 mm/s, 200 mm/s²: 54 mm).
    let v = p.units_to_pulses_s(15_000.0) * p.mm_per_pulse;
    let a = 10.0 * p.acc_mm_s2_per_unit;
    let s_ramp = v * v / a;
    let want = std::f64::consts::SQRT_2 * 0.01 * s_ramp / p.wheel_base_mm;
    let mut r = Robot::with_seed(p, Pose::default(), 1);
    let n = 400;
    let dh: std::vec::Vec<f64> = (0..n).map(|_| straight_heading_change(&mut r)).collect();
    let sd = (dh.iter().map(|d| d * d).sum::<f64>() / n as f64).sqrt();
    // The cut at 3 sigma removes 1 % of the variance; the estimate's standard error is
    // sd / sqrt(2n) (3.5 %): allow four of them.
    assert!((sd - want).abs() < 4.0 * want / (2.0 * n as f64).sqrt(), "{sd} vs {want}");
    // Without slip, straights stay straight.
    let mut r = Robot::with_seed(DriveParams::KHEPERA3, Pose::default(), 1);
    assert_eq!(straight_heading_change(&mut r), 0.0);
}

#[test]
fn presets_apply_their_errors() {
    let t = OdometryError::Typical.apply(DriveParams::KHEPERA3);
    assert!((t.wheel_base_mm - 88.88).abs() < 1e-9);
    assert_eq!((t.wheel_ratio, t.slip), (1.01, 0.01));
    let c = OdometryError::Calibrated.apply(DriveParams::KHEPERA3);
    assert!(c.wheel_base_mm < t.wheel_base_mm && c.wheel_ratio < t.wheel_ratio);
    assert_eq!(t.mm_per_pulse, DriveParams::KHEPERA3.mm_per_pulse);
}

#[test]
fn counters_quantise_and_wrap() {
    let mut w = Wheel::REST;
    w.pos = 10.4;
    assert_eq!(w.counter(), 10);
    w.pos = -10.6;
    assert_eq!(w.counter(), -11);
    w.pos = i32::MAX as f64 + 1.0;
    assert_eq!(w.counter(), i32::MIN);
}

#[test]
fn wrap_angle_range() {
    for a in [-10.0, -PI, 0.0, PI, 7.0] {
        let w = wrap_angle(a);
        assert!(w > -PI - 1e-12 && w <= PI + 1e-12);
        assert!((libm::sin(w) - libm::sin(a)).abs() < 1e-9);
    }
}
