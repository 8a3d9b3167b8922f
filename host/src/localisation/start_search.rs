//! Finding the robot before the first move: where it was put down is searched around the
//! plan's start against the sensor readings, so that a placement a few centimetres and degrees
//! off is seen at the first stop instead of being driven on.
//!
//! # Method
//! The readings' log-likelihood ([`SensorModel::log_likelihood`]) on a grid over the window
//! ([`START_WINDOW_MM`], [`START_WINDOW_DEG`] either way) at [`COARSE_MM`] and
//! [`COARSE_DEG`], then on a finer grid ([`FINE_MM`], [`FINE_DEG`]) one coarse step around the
//! best pose. The start is the likelihood-weighted mean of the fine grid, and its uncertainty
//! their weighted spread, at least the fine step (a uniform over one cell: step / √12, taken
//! as a whole step to stay on the safe side). A likelihood surface with two good places gives
//! a wide spread, which the filter then carries honestly (and stops on if it stays so).

use khepera_protocol::motion::{wrap_angle, Pose};

use super::range_map::RangeMap;
use super::sensors::{Readings, SensorModel};

/// Half width of the searched window, mm (the issue's ±50 mm).
pub const START_WINDOW_MM: f64 = 50.0;
/// Half width of the searched headings, degrees (±10°).
pub const START_WINDOW_DEG: f64 = 10.0;
/// The coarse grid's steps.
pub const COARSE_MM: f64 = 10.0;
/// See [`COARSE_MM`].
pub const COARSE_DEG: f64 = 2.0;
/// The fine grid's steps.
pub const FINE_MM: f64 = 2.0;
/// See [`FINE_MM`].
pub const FINE_DEG: f64 = 0.5;

/// Where the search puts the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    /// The pose (the weighted mean of the fine grid).
    pub pose: Pose,
    /// Its uncertainty: standard deviation of each coordinate, mm.
    pub sigma_mm: f64,
    /// Of the heading, degrees.
    pub sigma_deg: f64,
}

fn grid(half: f64, step: f64) -> impl Iterator<Item = f64> + Clone {
    let n = (half / step).round() as i32;
    (-n..=n).map(move |k| f64::from(k) * step)
}

/// Search the pose of a robot put down near `start` from its readings `r` on `map`.
pub fn search_start(map: &RangeMap, model: &SensorModel, start: Pose, r: &Readings) -> Found {
    let map_sd = map.mm_per_px() / 12f64.sqrt();
    let ll = |p: &Pose| {
        if map.clearance_mm(p.x_mm, p.y_mm) < model.body_radius_mm {
            return f64::NEG_INFINITY; // the body cannot stand there
        }
        model.log_likelihood(map, p, r, map_sd).0
    };
    let at = |c: &Pose, dx: f64, dy: f64, dh: f64| {
        Pose::new(c.x_mm + dx, c.y_mm + dy, wrap_angle(c.heading_rad + dh.to_radians()))
    };
    let best_of = |c: &Pose, half_mm: f64, step_mm: f64, half_deg: f64, step_deg: f64| {
        let mut out = Vec::new();
        for dx in grid(half_mm, step_mm) {
            for dy in grid(half_mm, step_mm) {
                for dh in grid(half_deg, step_deg) {
                    let p = at(c, dx, dy, dh);
                    out.push((ll(&p), p));
                }
            }
        }
        out
    };
    let coarse = best_of(&start, START_WINDOW_MM, COARSE_MM, START_WINDOW_DEG, COARSE_DEG);
    let Some(&(best_ll, best)) = coarse.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return Found { pose: start, sigma_mm: START_WINDOW_MM, sigma_deg: START_WINDOW_DEG };
    };
    if !best_ll.is_finite() {
        return Found { pose: start, sigma_mm: START_WINDOW_MM, sigma_deg: START_WINDOW_DEG };
    }
    let fine = best_of(&best, COARSE_MM, FINE_MM, COARSE_DEG, FINE_DEG);
    let max = fine.iter().map(|f| f.0).fold(f64::NEG_INFINITY, f64::max);
    let (mut sw, mut mx, mut my, mut mh) = (0.0, 0.0, 0.0, 0.0);
    for (l, p) in &fine {
        let w = (l - max).exp();
        sw += w;
        mx += w * p.x_mm;
        my += w * p.y_mm;
        mh += w * wrap_angle(p.heading_rad - best.heading_rad);
    }
    let (mx, my, mh) = (mx / sw, my / sw, mh / sw);
    let (mut vx, mut vy, mut vh) = (0.0, 0.0, 0.0);
    for (l, p) in &fine {
        let w = (l - max).exp() / sw;
        vx += w * (p.x_mm - mx).powi(2);
        vy += w * (p.y_mm - my).powi(2);
        vh += w * (wrap_angle(p.heading_rad - best.heading_rad) - mh).powi(2);
    }
    Found {
        pose: Pose::new(mx, my, wrap_angle(best.heading_rad + mh)),
        sigma_mm: vx.max(vy).sqrt().max(FINE_MM),
        sigma_deg: vh.sqrt().to_degrees().max(FINE_DEG),
    }
}

#[cfg(test)]
mod tests {
    use super::super::range_map::test_room;
    use super::*;

    #[test]
    fn a_robot_put_down_off_the_start_is_found() {
        // In the corner of the test room, 30 mm and 5° from where the plan starts it.
        let m = test_room();
        let s = SensorModel::KHEPERA3;
        let truth = Pose::new(150.0, 130.0, 5f64.to_radians());
        let told = Pose::new(171.0, 151.0, 0.0);
        let ir = s.expected_ir(&m, &truth).map(|v| v.round() as u16);
        let mut us = [None; 5];
        for (i, u) in us.iter_mut().enumerate() {
            let d = s.us_range(&m, &truth, i).filter(|d| (s.us_min_mm..=s.us_max_mm).contains(d));
            *u = Some(d.map(|d| (d / 10.0).round() * 10.0));
        }
        let f = search_start(&m, &s, told, &Readings { ir: Some(ir), us });
        let err = f.pose.distance_mm(&truth);
        let dh = wrap_angle(f.pose.heading_rad - truth.heading_rad).to_degrees();
        assert!(err <= 3.0 * f.sigma_mm * std::f64::consts::SQRT_2, "{f:?}: off {err:.1} mm");
        assert!(dh.abs() <= 3.0 * f.sigma_deg, "{f:?}: off {dh:.2}°");
        assert!(err < 10.0, "{f:?}: off {err:.1} mm, where it was told 30 mm off");
    }
}
