//! Units and wheel kinematics of a Khepera III, shared with the host and the simulator: speed
//! units, pulses and millimetres, the wheel travel of a turn, and dead reckoning from counts
//! (the one convention of the module notes of [`crate::motion`]).

use core::f64::consts::PI;

use super::{DriveConfig, Pose};

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let r = libm::remainder(a, 2.0 * PI);
    if r <= -PI {
        r + 2.0 * PI
    } else {
        r
    }
}

/// mm/s → speed units (rounded, saturating at the `i32` range).
pub fn speed_mm_s_to_units(mm_s: f64, cfg: &DriveConfig) -> i32 {
    let u = libm::round(mm_s * cfg.speed_units_per_mm_s);
    if u.is_nan() {
        0
    } else {
        u.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }
}

/// Speed units → mm/s.
pub fn speed_units_to_mm_s(units: i32, cfg: &DriveConfig) -> f64 {
    f64::from(units) / cfg.speed_units_per_mm_s
}

/// Wheel travel in mm → encoder counts (exact, not rounded).
pub fn mm_to_counts(mm: f64, cfg: &DriveConfig) -> f64 {
    mm / cfg.mm_per_pulse
}

/// Encoder counts → wheel travel in mm, for a wheel of the nominal diameter.
pub fn counts_to_mm(counts: i64, cfg: &DriveConfig) -> f64 {
    counts as f64 * cfg.mm_per_pulse
}

/// What a pulse moves each wheel, as multiples of [`DriveConfig::mm_per_pulse`]:
/// `(2 / (E_d + 1), 2 E_d / (E_d + 1))` with `E_d` = [`DriveConfig::wheel_ratio`]; `(1, 1)`
/// for equal wheels.
pub fn wheel_factors(cfg: &DriveConfig) -> (f64, f64) {
    let e = cfg.wheel_ratio;
    (2.0 / (e + 1.0), 2.0 * e / (e + 1.0))
}

/// Counter changes of the two wheels → their travels in mm (with [`wheel_factors`]).
pub fn wheel_travel_mm(d_left: i64, d_right: i64, cfg: &DriveConfig) -> (f64, f64) {
    let (fl, fr) = wheel_factors(cfg);
    (counts_to_mm(d_left, cfg) * fl, counts_to_mm(d_right, cfg) * fr)
}

/// Exact wheel travels `(left, right)` in mm for an in-place turn by `dtheta_rad`
/// (positive = towards +y = clockwise on screen): `(+Δθ·B/2, −Δθ·B/2)`.
pub fn wheel_travel_for_turn(dtheta_rad: f64, cfg: &DriveConfig) -> (f64, f64) {
    let s = dtheta_rad * cfg.wheel_base_mm / 2.0;
    (s, -s)
}

/// Heading change (rad) produced by wheel travels `left_mm`, `right_mm`: `(sl − sr) / B`.
pub fn turn_for_wheel_travel(left_mm: f64, right_mm: f64, cfg: &DriveConfig) -> f64 {
    (left_mm - right_mm) / cfg.wheel_base_mm
}

/// Heading implied by absolute counters, given the heading `heading0_rad` the robot had when
/// its counters were `(0, 0)` (wrapped to (−π, π]).
pub fn heading_from_counts(heading0_rad: f64, left: i64, right: i64, cfg: &DriveConfig) -> f64 {
    let (fl, fr) = wheel_factors(cfg);
    let d = if fl == fr { (left - right) as f64 } else { left as f64 * fl - right as f64 * fr };
    wrap_angle(heading0_rad + d * cfg.mm_per_pulse / cfg.wheel_base_mm)
}

/// Dead reckoning for one step of `d_left`, `d_right` encoder counts, assuming both wheels run
/// at constant speed ratio during the step (an exact circular arc; exact for the compiler's
/// rotations and straights). Use small steps for general motion.
pub fn odometry_step(pose: Pose, d_left: i64, d_right: i64, cfg: &DriveConfig) -> Pose {
    let (sl, sr) = wheel_travel_mm(d_left, d_right, cfg);
    odometry_step_mm(pose, sl, sr, cfg)
}

/// [`odometry_step`] with wheel travels in mm.
pub fn odometry_step_mm(pose: Pose, left_mm: f64, right_mm: f64, cfg: &DriveConfig) -> Pose {
    let ds = (left_mm + right_mm) / 2.0;
    let dth = turn_for_wheel_travel(left_mm, right_mm, cfg);
    let th = pose.heading_rad;
    let (dx, dy) = if dth.abs() < 1e-9 {
        // Second-order expansion of the arc: exact to ~1e-18 relative here.
        let mid = th + dth / 2.0;
        (ds * libm::cos(mid), ds * libm::sin(mid))
    } else {
        let r = ds / dth;
        (r * (libm::sin(th + dth) - libm::sin(th)), r * (libm::cos(th) - libm::cos(th + dth)))
    };
    Pose { x_mm: pose.x_mm + dx, y_mm: pose.y_mm + dy, heading_rad: wrap_angle(th + dth) }
}

/// Inverse odometry between two absolute counter readings: the pose after going from counters
/// `from` to counters `to` (as one arc) starting at `pose`.
pub fn pose_from_counts(pose: Pose, from: (i32, i32), to: (i32, i32), cfg: &DriveConfig) -> Pose {
    odometry_step(
        pose,
        i64::from(to.0) - i64::from(from.0),
        i64::from(to.1) - i64::from(from.1),
        cfg,
    )
}

/// Time for one wheel to travel `distance_mm` with a trapezoidal profile (peak `v_mm_s`,
/// acceleration `a_mm_s2`); triangular when too short to reach the peak.
pub fn trapezoid_time_s(distance_mm: f64, v_mm_s: f64, a_mm_s2: f64) -> f64 {
    let d = distance_mm.abs();
    if d == 0.0 {
        return 0.0;
    }
    if d >= v_mm_s * v_mm_s / a_mm_s2 {
        d / v_mm_s + v_mm_s / a_mm_s2
    } else {
        2.0 * libm::sqrt(d / a_mm_s2)
    }
}
