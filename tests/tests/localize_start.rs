//! `isoc send --localize` on a robot put down off the plan's start (issue 24, item 5): the
//! start pose is searched (±50 mm, ±10°) against the readings before the first move, so the
//! first stop sees the placement error: the true pose lies within 3 times the reported spread
//! there, and the mission completes with no collision (typical odometry errors, 02_003).
//! CI drives the issue's own placement (30 mm and 5° off); the six placements, `#[ignore]`d,
//! are the slow job's.

mod localize_support;

use localize_support::{run, Case, Odometry, Outcome};

fn placed(shift: (f64, f64, f64), seed: u64) -> Outcome {
    let case = Case { shift, ..Case::new("02_003__300x300.png", Odometry::TYPICAL, seed) };
    let o = run(&case);
    eprintln!("placed {shift:?} off, seed {seed}: first stop {:?}; {}", o.first, o.line());
    o
}

fn assert_found(o: &Outcome) {
    let (err, spread) = o.first.expect("a first stop");
    assert!(err <= 3.0 * spread, "first stop: off {err:.1} mm, reported ±{spread:.1} mm");
    assert_eq!(o.collisions, 0, "{}", o.line());
    assert!(o.result.is_ok(), "{}", o.line());
    assert!(o.of_plan() >= 0.98, "{}", o.line());
}

#[test]
fn a_robot_put_down_30_mm_and_5_degrees_off_is_found_at_the_first_stop() {
    // 30 mm along the diagonal, turned 5° to the right.
    let d = 30.0 / std::f64::consts::SQRT_2;
    assert_found(&placed((d, d, -5.0), 1));
}

#[test]
#[ignore = "six placements: scripts/slow.sh"]
fn six_placements_within_the_window_are_found() {
    let d = 30.0 / std::f64::consts::SQRT_2;
    let placements = [
        (d, d, -5.0),
        (-d, d, 5.0),
        (d, -d, 8.0),
        (-d, -d, -8.0),
        (45.0, 0.0, 0.0),
        (0.0, -45.0, 9.0),
    ];
    for (k, &shift) in placements.iter().enumerate() {
        assert_found(&placed(shift, k as u64 + 1));
    }
}
