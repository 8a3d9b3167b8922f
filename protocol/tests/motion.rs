//! Motion compiler: conventions, merging, overflow, and that rounding does not accumulate.

use khepera_protocol::motion::{
    compile, mission_commands, mission_stats, odometry_step_mm, replay, rounding_error,
    speed_mm_s_to_units, speed_units_to_mm_s, wheel_travel_for_turn, wrap_angle, CompileError,
    DriveConfig, Move, MoveKind, Pose, TargetCommand,
};
use khepera_protocol::text::{encode_command, Command, MAX_COMMAND_LEN};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::f64::consts::{FRAC_PI_2, PI};

fn run(
    plan: &[(f64, f64)],
    h: Option<f64>,
    cfg: &DriveConfig,
) -> (Vec<Move>, khepera_protocol::motion::MissionStats) {
    let mut out = vec![Move::ZERO; plan.len() * 2 + 512];
    let stats = compile(plan, h, cfg, &mut out).unwrap();
    out.truncate(stats.moves);
    (out, stats)
}

/// The error bound the module documents: a pulse plus heading quantisation over the lever arm.
fn bound(cfg: &DriveConfig, longest_mm: f64) -> f64 {
    cfg.mm_per_pulse + longest_mm * cfg.mm_per_pulse / (2.0 * cfg.wheel_base_mm) + 1e-9
}

#[test]
fn defaults_are_khepera3_fw2() {
    let c = DriveConfig::default();
    assert!((c.mm_per_pulse - 0.046599).abs() < 1e-6);
    assert_eq!(c.wheel_base_mm, 88.0);
    assert_eq!(c.speed_units_per_mm_s, 144.01);
    assert_eq!(speed_mm_s_to_units(100.0, &c), 14401);
    assert!((speed_units_to_mm_s(43_000, &c) - 298.59).abs() < 0.01);
}

#[test]
fn positive_turn_drives_left_wheel_forward() {
    let cfg = DriveConfig::default();
    let (l, r) = wheel_travel_for_turn(FRAC_PI_2, &cfg);
    assert!(l > 0.0 && r < 0.0 && (l + r).abs() < 1e-12);
    // Odometry agrees: left forward, right back turns towards +y.
    let p = odometry_step_mm(Pose::default(), l, r, &cfg);
    assert!((p.heading_rad - FRAC_PI_2).abs() < 1e-12);
    assert!(p.x_mm.abs() < 1e-12 && p.y_mm.abs() < 1e-12);
    // Facing +x, turn to face +y (down on screen), then drive.
    let (moves, _) = run(&[(0.0, 0.0), (0.0, 100.0)], Some(0.0), &cfg);
    assert_eq!(moves.len(), 2);
    assert_eq!(moves[0].kind, MoveKind::Rotate);
    let expect = FRAC_PI_2 * 44.0 / cfg.mm_per_pulse;
    assert!((f64::from(moves[0].left) - expect).abs() <= 1.0);
    assert!((f64::from(moves[0].right) + expect).abs() <= 1.0);
    assert_eq!(moves[1].kind, MoveKind::Straight);
    let p = moves[1].pose_counts;
    assert!((p.y_mm - 100.0).abs() < cfg.mm_per_pulse && p.x_mm.abs() < cfg.mm_per_pulse);
}

#[test]
fn merges_collinear_and_drops_repeats() {
    let cfg = DriveConfig::default();
    let plan = [(0.0, 0.0), (0.0, 0.0), (10.0, 0.0), (20.0, 0.0), (20.0, 0.0), (30.0, 0.0)];
    let (moves, s) = run(&plan, None, &cfg);
    assert_eq!(moves.len(), 1);
    assert_eq!(s.corners, 1);
    assert_eq!(moves[0].left, (30.0 / cfg.mm_per_pulse).round() as i32);
    // Zero-length after rounding: nothing to do.
    let (moves, s) = run(&[(0.0, 0.0), (0.01, 0.0)], None, &cfg);
    assert!(moves.is_empty());
    assert_eq!(s.commands, 2); // just the prelude
                               // Going back is not collinear-forward: a U-turn.
    let (moves, _) = run(&[(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)], None, &cfg);
    assert_eq!(
        moves.iter().map(|m| m.kind).collect::<Vec<_>>(),
        [MoveKind::Straight, MoveKind::Rotate, MoveKind::Straight]
    );
    assert!((moves[2].pose_counts.heading_rad.abs() - PI).abs() < 1e-3);
}

#[test]
fn empty_and_single_point_plans() {
    let cfg = DriveConfig::default();
    assert_eq!(mission_stats(&[], None, &cfg).unwrap().moves, 0);
    assert_eq!(mission_stats(&[(5.0, 5.0)], Some(1.0), &cfg).unwrap().moves, 0);
}

#[test]
fn errors() {
    let cfg = DriveConfig::default();
    assert_eq!(
        mission_stats(&[(0.0, 0.0), (f64::NAN, 0.0)], None, &cfg),
        Err(CompileError::NonFinite { index: 1 })
    );
    assert_eq!(
        mission_stats(&[(0.0, 0.0), (1.0, 0.0)], Some(f64::INFINITY), &cfg),
        Err(CompileError::NonFinite { index: usize::MAX })
    );
    let bad = DriveConfig { wheel_base_mm: 0.0, ..cfg };
    assert_eq!(mission_stats(&[(0.0, 0.0)], None, &bad), Err(CompileError::InvalidConfig));
    // 6e7 mm there and back: the second straight needs 2.57e9 counts.
    assert_eq!(
        mission_stats(&[(0.0, 0.0), (6e7, 0.0), (0.0, 0.0)], None, &cfg),
        Err(CompileError::CounterOverflow { move_index: 2 })
    );
    assert_eq!(
        mission_stats(&[(0.0, 0.0), (1e300, 0.0)], None, &cfg),
        Err(CompileError::CounterOverflow { move_index: 0 })
    );
    let mut out = [Move::ZERO; 1];
    assert_eq!(
        compile(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)], None, &cfg, &mut out),
        Err(CompileError::OutputFull { capacity: 1 })
    );
}

#[test]
fn stats_match_the_wire() {
    let cfg = DriveConfig::default();
    let plan = [(0.0, 0.0), (200.0, 0.0), (200.0, 100.0), (0.0, 100.0), (0.0, 0.0)];
    let (moves, s) = run(&plan, None, &cfg);
    assert_eq!(s.moves, 7);
    assert_eq!((s.rotations, s.straights), (3, 4));
    let cmds: Vec<Command> = mission_commands(&moves, &cfg).collect();
    assert_eq!(cmds.len(), s.commands);
    assert_eq!(cmds[0], Command::SetPosition { left: 0, right: 0 });
    assert_eq!(cmds[1], Command::SpeedProfile { max_speed: 15000, acc: 10 });
    let mut buf = [0u8; MAX_COMMAND_LEN];
    let bytes: usize = cmds.iter().map(|c| encode_command(c, &mut buf).unwrap()).sum();
    assert_eq!(bytes, s.wire_bytes);
    assert!((s.path_length_mm - 600.0).abs() < 0.1);
    assert!((s.total_rotation_rad - 3.0 * FRAC_PI_2).abs() < 1e-3);
    // Direct mode: P commands, no J.
    let direct = DriveConfig { target: TargetCommand::Direct, ..cfg };
    let (m2, s2) = run(&plan, None, &direct);
    assert_eq!(s2.commands, s.commands - 1);
    assert!(matches!(m2[0].command(&direct), Command::MoveToDirect { .. }));
}

#[test]
fn duration_estimate_is_trapezoidal() {
    let cfg = DriveConfig::default();
    let s = mission_stats(&[(0.0, 0.0), (200.0, 0.0)], None, &cfg).unwrap();
    let v = 15000.0 / 144.01;
    let want = 200.0 / v + v / 200.0;
    assert!((s.est_duration_s - want).abs() < 1e-3, "{} vs {want}", s.est_duration_s);
    // Short move: triangular.
    let s = mission_stats(&[(0.0, 0.0), (10.0, 0.0)], None, &cfg).unwrap();
    assert!((s.est_duration_s - 2.0 * (10.0f64 / 200.0).sqrt()).abs() < 1e-3);
}

/// A lawnmower over a 3 m field, ~4000 moves: the error never exceeds the one-move bound,
/// i.e. it does not accumulate.
#[test]
fn rounding_does_not_accumulate_over_thousands_of_moves() {
    let cfg = DriveConfig::default();
    let mut plan = Vec::new();
    let step = 7.3; // not a multiple of the pulse
    for i in 0..1000 {
        let y = i as f64 * step;
        let (a, b) = if i % 2 == 0 { (0.0, 3000.0) } else { (3000.0, 0.0) };
        plan.push((a, y));
        plan.push((b, y));
    }
    let (moves, s) = run(&plan, Some(0.3), &cfg);
    assert!(s.moves > 3900, "{}", s.moves);
    assert!(s.max_rounding_error_mm <= bound(&cfg, 3000.0), "{}", s.max_rounding_error_mm);
    // Independent replay of the integer targets reproduces the compiler's own poses.
    let start = Pose::new(0.0, 0.0, 0.3);
    for (p, m) in replay(&moves, start, &cfg).zip(&moves) {
        assert!(p.distance_mm(&m.pose_counts) < 1e-6);
        assert!(wrap_angle(p.heading_rad - m.pose_counts.heading_rad).abs() < 1e-9);
    }
    let (d, h) = rounding_error(&moves, start, &cfg);
    assert!(
        (d - s.max_rounding_error_mm).abs() < 1e-6 && (h - s.max_heading_error_rad).abs() < 1e-9
    );
    let last = moves.last().unwrap().pose_counts;
    let goal = plan.last().unwrap();
    assert!(libm_hypot(last.x_mm - goal.0, last.y_mm - goal.1) <= bound(&cfg, 3000.0));
    println!(
        "lawnmower: {} moves, {} bytes, {:.0} s, max error {:.4} mm, {:.2e} rad",
        s.moves, s.wire_bytes, s.est_duration_s, s.max_rounding_error_mm, s.max_heading_error_rad
    );
}

fn libm_hypot(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(1), ..ProptestConfig::default() })]

    /// Arbitrary plans: the per-move error bound holds and the counts replay to the same poses.
    #[test]
    fn error_bounded_for_random_plans(
        pts in proptest::collection::vec((-2000.0f64..2000.0, -2000.0f64..2000.0), 2..200),
        h in proptest::option::of(-PI..PI),
    ) {
        let cfg = DriveConfig::default();
        let longest = pts.windows(2)
            .map(|w| libm_hypot(w[1].0 - w[0].0, w[1].1 - w[0].1))
            .fold(0.0, f64::max);
        let (moves, s) = run(&pts, h, &cfg);
        prop_assert!(s.max_rounding_error_mm <= bound(&cfg, longest) + 2.0 * cfg.merge_tolerance_mm,
            "{} > {}", s.max_rounding_error_mm, bound(&cfg, longest));
        let start = Pose::new(pts[0].0, pts[0].1, s.start_heading_rad);
        for (p, m) in replay(&moves, start, &cfg).zip(&moves) {
            prop_assert!(p.distance_mm(&m.pose_counts) < 1e-6);
        }
        for w in moves.windows(2) {
            prop_assert!(w[0].left != w[1].left || w[0].right != w[1].right);
        }
        prop_assert_eq!(s.commands, s.moves + 2);
    }

    /// Short legs (shorter than the wheel base): the pose error stays below one pulse.
    #[test]
    fn below_one_pulse_for_short_legs(
        steps in proptest::collection::vec((-60.0f64..60.0, -60.0f64..60.0), 1..300),
    ) {
        let cfg = DriveConfig::default();
        let mut pts = vec![(0.0, 0.0)];
        for (dx, dy) in steps {
            let p = *pts.last().unwrap();
            pts.push((p.0 + dx, p.1 + dy));
        }
        let s = mission_stats(&pts, Some(0.0), &cfg).unwrap();
        // Heading quantum over ≤ 85 mm plus a pulse: ≤ 1.5 pulses.
        prop_assert!(s.max_rounding_error_mm <= 1.5 * cfg.mm_per_pulse, "{}", s.max_rounding_error_mm);
    }
}

#[test]
fn corner_closer_than_a_pulse_costs_no_rotation() {
    let cfg = DriveConfig::default();
    // A corner 0.03 mm from the previous one (less than one pulse): no detour to it.
    let plan = [(0.0, 0.0), (100.0, 0.0), (100.0, 0.03), (100.0, 100.0)];
    let (moves, s) = run(&plan, None, &cfg);
    assert_eq!((s.rotations, s.straights), (1, 2), "{moves:?}");
    // A 0.02 mm jog over 10 mm: driving on misses by < half a pulse, so no 1-pulse rotation.
    let plan = [(0.0, 0.0), (100.0, 0.0), (110.0, 0.02)];
    let (moves, s) = run(&plan, None, &cfg);
    assert_eq!((s.rotations, s.straights), (0, 2), "{moves:?}");
    assert!(s.max_rounding_error_mm < cfg.mm_per_pulse);
}

#[test]
fn firmware3_constants() {
    let c = DriveConfig::KHEPERA3_FW3;
    assert_eq!(c.mm_per_pulse, 0.03068);
    assert_eq!(speed_mm_s_to_units(1.0, &c), 219);
    let s = mission_stats(&[(0.0, 0.0), (100.0, 0.0)], None, &c).unwrap();
    assert_eq!(s.final_counts, (3259, 3259)); // 100 / 0.03068 = 3259.4
}

/// A long last straight whose heading the encoders cannot represent exactly gets a last re-aim
/// one wheel base before its end: the robot ends within a pulse of the plan's last point.
#[test]
fn long_last_straight_ends_within_a_pulse() {
    let cfg = DriveConfig::default();
    let mut worst_without = 0.0f64;
    for i in 0..20 {
        let angle = 0.05 + 0.071 * i as f64;
        let end = (1500.0 * angle.cos(), 1500.0 * angle.sin());
        let plan = [(0.0, 0.0), (300.0, 0.0), (300.0 + end.0, end.1)];
        let (moves, s) = run(&plan, Some(0.0), &cfg);
        let last = moves.last().unwrap();
        assert!(
            last.rounding_error_mm() < cfg.mm_per_pulse,
            "angle {angle}: ends {:.3} mm off ({} moves)",
            last.rounding_error_mm(),
            s.moves
        );
        // without the re-aim: the error the straight to the end alone would leave
        let step = cfg.mm_per_pulse / cfg.wheel_base_mm;
        worst_without = worst_without.max(1500.0 * (angle - (angle / step).round() * step).abs());
    }
    assert!(worst_without > 3.0 * cfg.mm_per_pulse, "the test needs headings off the grid");
}

/// A plan with long straights and turns both ways.
fn zigzag() -> Vec<(f64, f64)> {
    vec![(0.0, 0.0), (1500.0, 0.0), (1500.0, 300.0), (0.0, 300.0), (0.0, 600.0), (1200.0, 900.0)]
}

/// The largest distance from the plan's polyline of the arcs `moves` drive (sampled every
/// millimetre of each straight), replayed with `cfg`.
fn arc_deviation(moves: &[Move], plan: &[(f64, f64)], cfg: &DriveConfig) -> f64 {
    use khepera_protocol::motion::odometry_step;
    let seg = |p: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
    };
    let near =
        |p: (f64, f64)| plan.windows(2).map(|w| seg(p, w[0], w[1])).fold(f64::INFINITY, f64::min);
    let mut pose = Pose::new(plan[0].0, plan[0].1, 0.0);
    let mut counts = (0i64, 0i64);
    let mut worst: f64 = 0.0;
    for m in moves {
        let (dl, dr) = (i64::from(m.left) - counts.0, i64::from(m.right) - counts.1);
        if m.kind == MoveKind::Straight {
            let n = dl.abs().max(1);
            for k in 1..=n {
                let q = odometry_step(pose, dl * k / n, dr * k / n, cfg);
                worst = worst.max(near((q.x_mm, q.y_mm)));
            }
        }
        pose = odometry_step(pose, dl, dr, cfg);
        counts = (m.left.into(), m.right.into());
    }
    worst
}

#[test]
fn unequal_wheels_drive_arcs_of_equal_counts_aimed_at_their_chords() {
    // Right wheel 2 % larger: the robot runs both wheels at one pulse rate, so a straight is
    // an arc; the compiler drives equal counts, aims each arc at its chord and cuts the leg
    // into arcs that bow at most max_sagitta_mm.
    let cfg = DriveConfig { wheel_ratio: 1.02, ..DriveConfig::default() };
    let plan = [(0.0, 0.0), (1000.0, 0.0)];
    let (m, _) = run(&plan, Some(0.0), &cfg);
    assert!(m.len() > 2, "cut into pieces: {}", m.len());
    for w in m.windows(2) {
        if w[1].kind == MoveKind::Straight {
            assert_eq!(w[1].left - w[0].left, w[1].right - w[0].right, "equal counts");
        }
    }
    let start = Pose::new(0.0, 0.0, 0.0);
    let end = replay(&m, start, &cfg).last().unwrap();
    assert!(end.distance_mm(&Pose::new(1000.0, 0.0, 0.0)) < 2.0 * cfg.mm_per_pulse, "{end:?}");
    // Between the corners the arcs stay within the sagitta (and the pulse rounding).
    let dev = arc_deviation(&m, &plan, &cfg);
    assert!(dev <= cfg.max_sagitta_mm + cfg.mm_per_pulse, "{dev}");
    // A whole plan: every move within the equal-wheel bound plus the sagitta.
    let plan = zigzag();
    let (moves, stats) = run(&plan, Some(0.0), &cfg);
    let (d, _) = rounding_error(&moves, Pose::new(0.0, 0.0, 0.0), &cfg);
    assert!((stats.max_rounding_error_mm - d).abs() < 1e-9);
    let dev = arc_deviation(&moves, &plan, &cfg);
    assert!(dev <= cfg.max_sagitta_mm + bound(&cfg, 1500.0), "{dev}");
}

#[test]
fn a_ratio_the_compiler_does_not_know_bends_every_straight() {
    // Compiled for equal wheels, driven by a robot whose right wheel is 1 % larger.
    let plan = zigzag();
    let (moves, _) = run(&plan, Some(0.0), &DriveConfig::default());
    let truth = DriveConfig { wheel_ratio: 1.01, ..DriveConfig::default() };
    let (d, _) = rounding_error(&moves, Pose::new(0.0, 0.0, 0.0), &truth);
    // The first 1.5 m straight alone curves by L² (f_r - f_l) / (2 B) = 127 mm.
    assert!(d > 100.0, "{d}");
    // Compiled for the right ratio it follows the plan within the sagitta.
    let (moves, _) = run(&plan, Some(0.0), &truth);
    let dev = arc_deviation(&moves, &plan, &truth);
    assert!(dev <= truth.max_sagitta_mm + bound(&truth, 1500.0), "{dev}");
}

#[test]
fn equal_wheels_compile_as_without_the_ratio() {
    // E_d = 1 keeps the old rule (the counts of a rotation differ by k, the extra pulse on the
    // left): a rotation of an odd number of heading steps.
    let cfg = DriveConfig::default();
    let (m, _) = run(&[(0.0, 0.0), (0.0, 100.0)], Some(0.0), &cfg);
    let k = (FRAC_PI_2 * cfg.wheel_base_mm / cfg.mm_per_pulse).round() as i32;
    assert_eq!(m[0].left - m[0].right, k);
    assert_eq!(m[0].left, (k + 1).div_euclid(2));
    let bad = DriveConfig { wheel_ratio: 0.0, ..cfg };
    assert_eq!(bad.validate(), Err(CompileError::InvalidConfig));
}
