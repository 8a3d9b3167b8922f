//! UMBmark: measure and correct the two systematic odometry errors of a differential-drive
//! robot (J. Borenstein and L. Feng, "Measurement and correction of systematic odometry errors
//! in mobile robots", IEEE Trans. Robotics and Automation 12(6), 1996).
//!
//! # Method
//! The robot drives a square of side `L` by dead reckoning, clockwise and counter-clockwise,
//! `n` times each, and the offset of each end position from the start is measured. Two errors
//! explain the offsets:
//! - *type A*, a wrong wheel base: every 90° corner turns by `a` too much (same sign for both
//!   directions of travel, relative to the turn);
//! - *type B*, unequal wheel diameters: every straight leg curves, its heading changing by `β`
//!   (same sign on screen whichever way the square is driven).
//!
//! To first order (Borenstein & Feng's derivation, redone here in this project's frame: the
//! offsets are measured *forward* and *to the right* of the start pose), the end offsets are
//! `cw = 2L (a + β) · (1, -1)` and `ccw = 2L (a - β) · (1, 1)`, so with the centres of gravity
//! of the runs, `a + β = (f_cw - r_cw) / 4L` and `a - β = (f_ccw + r_ccw) / 4L`
//! ([`first_order`]). The corrections follow: a corner turns `(π/2) · B_assumed / B_true`, so
//! `B_true = B_assumed · (π/2) / (π/2 + a)`; a leg driven with the counts for ratio `E_assumed`
//! turns by `β = L (f_l(E) / f_l(E_a) - f_r(E) / f_r(E_a)) / B`, which gives `E_true`.
//!
//! The first-order formulas drop terms of order `(3 (a + β))²`, a few percent of the offsets
//! for errors of 1 %. [`calibrate`] therefore refines them: it compiles the very square the robot
//! drove (the motion compiler, [`square`]) and fits the true wheel base and ratio so that
//! replaying those moves by exact odometry ([`khepera_protocol::motion::replay`]) ends at the
//! measured offsets (Gauss-Newton on the four coordinates of the two centres of gravity). What
//! remains is the non-systematic part: slip and the measurement itself, which averaging the
//! `n` runs of each direction reduces by `√n`.
//!
//! # Measured
//! On `khepera-sim` with the `typical` errors: `tests/tests/calibrate.rs` (1 m square, 5 runs a
//! direction); the calibrations behind the missions (500 mm squares, 20 runs a direction):
//! `docs/robot.md`, "Odometry errors, calibration and `--localize`".

use std::f64::consts::FRAC_PI_2;

use khepera_protocol::motion::{
    heading_from_counts, replay, wheel_factors, wrap_angle, Compiler, DriveConfig, Move, MoveKind,
    Pose,
};

/// Which way the square is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Clockwise on the floor seen from above: every corner a right turn.
    Clockwise,
    /// Counter-clockwise: every corner a left turn.
    CounterClockwise,
}

impl Direction {
    /// `cw` or `ccw`.
    pub fn label(self) -> &'static str {
        match self {
            Direction::Clockwise => "cw",
            Direction::CounterClockwise => "ccw",
        }
    }
}

/// Where a run ended, relative to its start pose: mm forward (along the start heading) and mm
/// to the left of it (the robot's own frame at the start, as a tape measure would give it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Offset {
    /// Along the start heading, mm.
    pub forward_mm: f64,
    /// To the left of the start heading, mm.
    pub left_mm: f64,
}

/// The measured runs of a UMBmark test.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Runs {
    /// Side of the square, mm.
    pub side_mm: f64,
    /// End offsets of the clockwise runs.
    pub cw: Vec<Offset>,
    /// End offsets of the counter-clockwise runs.
    pub ccw: Vec<Offset>,
}

/// Why the runs cannot be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UmbmarkError {
    /// No runs in one direction.
    #[error("UMBmark needs at least one clockwise and one counter-clockwise run")]
    MissingRuns,
    /// Side not positive.
    #[error("the side of the square must be a positive number of mm")]
    BadSide,
    /// An offset is not a finite number.
    #[error("an offset is not a number")]
    NotFinite,
    /// The offsets are too large for a systematic error (more than the side):
    /// the robot was not put back at the start, or the offsets are in another unit.
    #[error(
        "an end offset of {offset_mm:.0} mm is more than the {side_mm:.0} mm side: \
         not a systematic odometry error (measured from the start? in mm?)"
    )]
    TooLarge {
        /// The offending offset's length.
        offset_mm: f64,
        /// The side.
        side_mm: f64,
    },
    /// The compiler refused the drive settings.
    #[error("cannot compile the square: {0}")]
    Compile(String),
    /// The fit found no geometry that explains the offsets.
    #[error("no wheel base and diameter ratio explain these offsets (the fit diverged)")]
    NoFit,
}

/// The result of a UMBmark evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Centre of gravity of the clockwise end offsets.
    pub cg_cw: Offset,
    /// Centre of gravity of the counter-clockwise end offsets.
    pub cg_ccw: Offset,
    /// UMBmark's measure of the systematic error: the larger distance of the two centres of
    /// gravity from the start, mm.
    pub e_max_syst_mm: f64,
    /// Extra turn per 90° corner (type A), rad, to first order.
    pub alpha_rad: f64,
    /// Heading change per leg (type B), rad, to first order.
    pub beta_rad: f64,
    /// The wheel base to first order (Borenstein & Feng's closed form), mm.
    pub wheel_base_first_order_mm: f64,
    /// The diameter ratio to first order.
    pub wheel_ratio_first_order: f64,
    /// The wheel base that explains the offsets exactly, mm: use it.
    pub wheel_base_mm: f64,
    /// The diameter ratio (right / left) that explains the offsets exactly: use it.
    pub wheel_ratio: f64,
}

/// The waypoints of the UMBmark square from the origin, heading +x (image frame: a clockwise
/// square turns towards +y).
pub fn square_waypoints(side_mm: f64, dir: Direction) -> Vec<(f64, f64)> {
    let s = match dir {
        Direction::Clockwise => 1.0,
        Direction::CounterClockwise => -1.0,
    };
    vec![(0.0, 0.0), (side_mm, 0.0), (side_mm, s * side_mm), (0.0, s * side_mm), (0.0, 0.0)]
}

/// The moves the robot drives for the square (compiled with the drive settings it assumes,
/// starting with heading 0 at the origin), ending with the fourth corner's turn back to the
/// start heading (so that the robot ends facing the way it started, as the walls it measures
/// with its sensors expect).
pub fn square(
    side_mm: f64,
    dir: Direction,
    drive: &DriveConfig,
) -> Result<Vec<Move>, UmbmarkError> {
    let wp = square_waypoints(side_mm, dir);
    // (Unequal wheels: each side is driven as several arcs, see the motion compiler.)
    let mut c = Compiler::new(&wp, Some(0.0), drive);
    let mut out: Vec<Move> = c.by_ref().collect();
    if let Some(e) = c.error() {
        return Err(UmbmarkError::Compile(e.to_string()));
    }
    let last = *out.last().ok_or_else(|| UmbmarkError::Compile("an empty square".into()))?;
    // The turn from the last leg's heading back to 0, each wheel its exact travel in its pulses.
    let turn = wrap_angle(-last.pose_counts.heading_rad);
    let (fl, fr) = wheel_factors(drive);
    let s = turn * drive.wheel_base_mm / 2.0 / drive.mm_per_pulse;
    let (dl, dr) = ((s / fl).round() as i32, (-s / fr).round() as i32);
    let (left, right) = (last.left + dl, last.right + dr);
    // (Where the ideal robot stands: a rotation in place does not move it.)
    let heading = heading_from_counts(0.0, left.into(), right.into(), drive);
    out.push(Move {
        left,
        right,
        kind: MoveKind::Rotate,
        pose_after: Pose::new(0.0, 0.0, 0.0),
        pose_counts: Pose { heading_rad: heading, ..last.pose_counts },
    });
    Ok(out)
}

/// Where a robot whose true geometry is `truth` ends after `moves`, as an [`Offset`] from the
/// start (heading +x).
pub fn end_offset(moves: &[Move], truth: &DriveConfig) -> Offset {
    let end = replay(moves, Pose::new(0.0, 0.0, 0.0), truth).last().unwrap_or_default();
    // Image frame, heading 0: forward = +x, left = -y.
    Offset { forward_mm: end.x_mm, left_mm: -end.y_mm }
}

fn centre(offsets: &[Offset]) -> Offset {
    let n = offsets.len().max(1) as f64;
    Offset {
        forward_mm: offsets.iter().map(|o| o.forward_mm).sum::<f64>() / n,
        left_mm: offsets.iter().map(|o| o.left_mm).sum::<f64>() / n,
    }
}

/// Borenstein & Feng's first-order estimate `(a, β)` from the two centres of gravity (see the
/// module notes; `r = -left`).
pub fn first_order(side_mm: f64, cg_cw: Offset, cg_ccw: Offset) -> (f64, f64) {
    let four_l = 4.0 * side_mm;
    let (f_cw, r_cw) = (cg_cw.forward_mm, -cg_cw.left_mm);
    let (f_ccw, r_ccw) = (cg_ccw.forward_mm, -cg_ccw.left_mm);
    let sum = (f_cw - r_cw) / four_l; // a + β
    let diff = (f_ccw + r_ccw) / four_l; // a - β
    (0.5 * (sum + diff), 0.5 * (sum - diff))
}

/// The true ratio `E` for which a straight of `side_mm`, driven with the counts for
/// `assumed.wheel_ratio`, turns by `beta` on a wheel base of `wheel_base_mm`.
fn ratio_from_beta(beta: f64, side_mm: f64, wheel_base_mm: f64, assumed: &DriveConfig) -> f64 {
    let (fl_a, fr_a) = wheel_factors(assumed);
    // β B / L = f_l(E) / f_l(E_a) - f_r(E) / f_r(E_a), f_l = 2 / (E + 1), f_r = 2 E / (E + 1).
    let c = beta * wheel_base_mm / side_mm;
    (2.0 / fl_a - c) / (2.0 / fr_a + c)
}

/// Evaluate the runs of a UMBmark test driven with the drive settings `assumed`.
pub fn calibrate(runs: &Runs, assumed: &DriveConfig) -> Result<Calibration, UmbmarkError> {
    let l = runs.side_mm;
    if !(l.is_finite() && l > 0.0) {
        return Err(UmbmarkError::BadSide);
    }
    if runs.cw.is_empty() || runs.ccw.is_empty() {
        return Err(UmbmarkError::MissingRuns);
    }
    for o in runs.cw.iter().chain(&runs.ccw) {
        if !(o.forward_mm.is_finite() && o.left_mm.is_finite()) {
            return Err(UmbmarkError::NotFinite);
        }
        let len = o.forward_mm.hypot(o.left_mm);
        if len > l {
            return Err(UmbmarkError::TooLarge { offset_mm: len, side_mm: l });
        }
    }
    let (cg_cw, cg_ccw) = (centre(&runs.cw), centre(&runs.ccw));
    let e_max_syst_mm =
        cg_cw.forward_mm.hypot(cg_cw.left_mm).max(cg_ccw.forward_mm.hypot(cg_ccw.left_mm));
    let (alpha, beta) = first_order(l, cg_cw, cg_ccw);
    let b0 = assumed.wheel_base_mm * FRAC_PI_2 / (FRAC_PI_2 + alpha);
    let e0 = ratio_from_beta(beta, l, b0, assumed);

    // Refine: the geometry whose exact replay of the driven squares lands on the measurements.
    let cw_moves = square(l, Direction::Clockwise, assumed)?;
    let ccw_moves = square(l, Direction::CounterClockwise, assumed)?;
    let want = [cg_cw.forward_mm, cg_cw.left_mm, cg_ccw.forward_mm, cg_ccw.left_mm];
    let model = |b: f64, e: f64| {
        let truth = DriveConfig { wheel_base_mm: b, wheel_ratio: e, ..*assumed };
        let (p, q) = (end_offset(&cw_moves, &truth), end_offset(&ccw_moves, &truth));
        [p.forward_mm, p.left_mm, q.forward_mm, q.left_mm]
    };
    let (mut b, mut e) = (b0, e0);
    for _ in 0..FIT_ITERATIONS {
        let m = model(b, e);
        let r: [f64; 4] = core::array::from_fn(|i| want[i] - m[i]);
        let (hb, he) = (1e-3, 1e-6);
        let mb = model(b + hb, e);
        let me = model(b, e + he);
        let jb: [f64; 4] = core::array::from_fn(|i| (mb[i] - m[i]) / hb);
        let je: [f64; 4] = core::array::from_fn(|i| (me[i] - m[i]) / he);
        // Normal equations of the 4 x 2 least-squares step.
        let dot = |u: &[f64; 4], v: &[f64; 4]| u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let (a11, a12, a22) = (dot(&jb, &jb), dot(&jb, &je), dot(&je, &je));
        let (g1, g2) = (dot(&jb, &r), dot(&je, &r));
        let det = a11 * a22 - a12 * a12;
        if !(det.is_finite() && det.abs() > 0.0) {
            return Err(UmbmarkError::NoFit);
        }
        let db = (a22 * g1 - a12 * g2) / det;
        let de = (a11 * g2 - a12 * g1) / det;
        b += db;
        e += de;
        if !(b.is_finite() && e.is_finite() && b > 0.0 && e > 0.0) {
            return Err(UmbmarkError::NoFit);
        }
        if db.abs() < 1e-9 && de.abs() < 1e-12 {
            break;
        }
    }
    Ok(Calibration {
        cg_cw,
        cg_ccw,
        e_max_syst_mm,
        alpha_rad: alpha,
        beta_rad: beta,
        wheel_base_first_order_mm: b0,
        wheel_ratio_first_order: e0,
        wheel_base_mm: b,
        wheel_ratio: e,
    })
}

/// Gauss-Newton iterations of [`calibrate`]'s refinement (it converges in three or four).
pub const FIT_ITERATIONS: usize = 20;

#[cfg(test)]
mod tests {
    use super::*;

    fn runs_for(truth: &DriveConfig, assumed: &DriveConfig, side: f64) -> Runs {
        let cw = end_offset(&square(side, Direction::Clockwise, assumed).unwrap(), truth);
        let ccw = end_offset(&square(side, Direction::CounterClockwise, assumed).unwrap(), truth);
        Runs { side_mm: side, cw: vec![cw], ccw: vec![ccw] }
    }

    #[test]
    fn the_first_order_signs_match_the_kinematics() {
        // Only a wheel base error: both squares end at (2 L a)·(1, -1) and (2 L a)·(1, 1).
        let assumed = DriveConfig::default();
        let truth = DriveConfig { wheel_base_mm: 88.88, ..assumed };
        let runs = runs_for(&truth, &assumed, 1000.0);
        let a = FRAC_PI_2 * (88.0 / 88.88 - 1.0);
        let (cw, ccw) = (runs.cw[0], runs.ccw[0]);
        // r = -left; cw: f = 2La, r = -2La -> left = +2La; ccw: f = 2La, r = 2La -> left = -2La.
        for (got, want) in [
            (cw.forward_mm, 2000.0 * a),
            (cw.left_mm, 2000.0 * a),
            (ccw.forward_mm, 2000.0 * a),
            (ccw.left_mm, -2000.0 * a),
        ] {
            // Second-order terms: (3a)² L.
            assert!((got - want).abs() < 2.0 + 9.0 * a * a * 1000.0, "{got} vs {want}");
        }
        let (fa, fb) = first_order(1000.0, cw, ccw);
        assert!((fa - a).abs() < 0.05 * a.abs(), "{fa} vs {a}");
        assert!(fb.abs() < 0.05 * a.abs(), "{fb}");
    }

    #[test]
    fn exact_offsets_give_the_true_geometry_back() {
        let assumed = DriveConfig::default();
        for (b, e) in [(88.88, 1.01), (87.12, 0.99), (88.44, 0.985), (89.76, 1.02)] {
            let truth = DriveConfig { wheel_base_mm: b, wheel_ratio: e, ..assumed };
            let c = calibrate(&runs_for(&truth, &assumed, 500.0), &assumed).unwrap();
            // Exact offsets: the fit's only error is numerical.
            assert!((c.wheel_base_mm - b).abs() < 1e-6, "{} vs {b}", c.wheel_base_mm);
            assert!((c.wheel_ratio - e).abs() < 1e-9, "{} vs {e}", c.wheel_ratio);
        }
    }

    #[test]
    fn a_second_round_from_calibrated_settings_changes_nothing() {
        let truth = DriveConfig { wheel_base_mm: 88.88, wheel_ratio: 1.01, ..Default::default() };
        let assumed = truth;
        let c = calibrate(&runs_for(&truth, &assumed, 1000.0), &assumed).unwrap();
        assert!(c.e_max_syst_mm < 0.5, "{}", c.e_max_syst_mm);
        assert!((c.wheel_base_mm - 88.88).abs() < 1e-6 && (c.wheel_ratio - 1.01).abs() < 1e-9);
    }

    #[test]
    fn bad_runs_are_refused() {
        let d = DriveConfig::default();
        let o = Offset { forward_mm: 10.0, left_mm: 5.0 };
        let runs = Runs { side_mm: 1000.0, cw: vec![o], ccw: vec![] };
        assert_eq!(calibrate(&runs, &d), Err(UmbmarkError::MissingRuns));
        let far = Offset { forward_mm: 1100.0, left_mm: 0.0 };
        let runs = Runs { side_mm: 1000.0, cw: vec![o], ccw: vec![far] };
        assert!(matches!(calibrate(&runs, &d), Err(UmbmarkError::TooLarge { .. })));
        let runs = Runs { side_mm: 0.0, cw: vec![o], ccw: vec![o] };
        assert_eq!(calibrate(&runs, &d), Err(UmbmarkError::BadSide));
    }
}
