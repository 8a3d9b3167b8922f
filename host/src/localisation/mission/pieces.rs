//! How long the next piece of a leg may be: the room along it, and the drift a piece of a given
//! length is expected to pick up (the method's step 2, in [`super`]); and where it ends: on
//! the leg's line, so that each piece steers back onto it.

use std::io::{Read, Write};

use khepera_protocol::motion::DriveConfig;

use super::super::guard;
use super::super::{Estimate, Localizer};
use super::{Run, MERGE_MM};
use crate::robot::Clock;

impl<P: Read + Write, C: Clock> Run<'_, P, C> {
    /// The room along the leg from `from` to `to`: the smallest clearance of the robot's centre,
    /// less the body, mm.
    pub(super) fn budget(&self, from: (f64, f64), to: (f64, f64)) -> f64 {
        let map = self.loc.map();
        let len = (to.0 - from.0).hypot(to.1 - from.1);
        let n = (len / 10.0).ceil().max(1.0) as usize;
        let r = self.cfg.localize.sensors.body_radius_mm;
        (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                map.clearance_mm(from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1))
            })
            .fold(f64::INFINITY, f64::min)
            - r
    }

    /// The length of the next piece of a leg: the longest whose sideways drift stays within
    /// [`LocalizedConfig::lateral_sigma_mm`] (one standard deviation) and, three of them plus
    /// the estimate's spread, within the room `budget_mm`. The drift of a piece of length `L`
    /// comes from the heading uncertainty `σ_h` (the estimate's spread and the slip of the
    /// move's start) and from the diameter ratio's uncertainty `σ_E`, which bends it:
    /// `σ(L) = hypot(L σ_h, L² σ_E / (2 B))`.
    pub(super) fn piece_mm(&self, e: &Estimate, drive: &DriveConfig, budget_mm: f64) -> f64 {
        let sigma_h = e.spread_rad.hypot(slip_heading(drive, e.slip));
        let sigma_e = e.ratio_spread;
        let b = drive.wheel_base_mm;
        let drift = |l: f64| (l * sigma_h).hypot(l * l * sigma_e / (2.0 * b));
        let room = ((budget_mm - 3.0 * e.spread_mm) / 3.0).min(self.cfg.lateral_sigma_mm);
        let (mut lo, mut hi) = (self.cfg.min_piece_mm, self.cfg.max_piece_mm);
        if drift(hi) <= room {
            return hi;
        }
        if drift(lo) >= room {
            return lo;
        }
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if drift(mid) <= room {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The plan's waypoints with repeats dropped and collinear runs merged (the corners where the
/// robot turns).
pub fn corners(waypoints_mm: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &p in waypoints_mm {
        if out.last() == Some(&p) {
            continue;
        }
        if out.len() >= 2 {
            let (a, b) = (out[out.len() - 2], out[out.len() - 1]);
            let (ux, uy) = (b.0 - a.0, b.1 - a.1);
            let len = ux.hypot(uy);
            let lateral = (ux * (p.1 - a.1) - uy * (p.0 - a.0)).abs() / len;
            let forward = ux * (p.0 - b.0) + uy * (p.1 - b.1) > 0.0;
            if forward && lateral <= MERGE_MM {
                *out.last_mut().expect("two points") = p;
                continue;
            }
        }
        out.push(p);
    }
    out
}

/// What the guard judges a reading by ([`guard::Belief`]): the user's map and the estimate `e`,
/// uncertain by 3σ of its position and of `drift_mm` (one standard deviation of what the move
/// may add sideways: a piece's [`super::LocalizedConfig::lateral_sigma_mm`]), and 3σ of its
/// heading.
pub(super) fn belief<'a>(loc: &'a Localizer, e: &Estimate, drift_mm: f64) -> guard::Belief<'a> {
    guard::Belief {
        map: loc.user_map(),
        pose: e.pose,
        pos_3sigma_mm: 3.0 * (e.spread_mm + drift_mm),
        heading_3sigma_rad: 3.0 * e.spread_rad,
    }
}

/// A move's heading noise from a wheel slip of `slip` on its start ramp, rad: what a piece
/// starts with besides the estimate's own uncertainty.
fn slip_heading(drive: &DriveConfig, slip: f64) -> f64 {
    let v = drive.max_speed_mm_s();
    let ramp = v * v / drive.est_acc_mm_s2 / 2.0;
    std::f64::consts::SQRT_2 * slip * ramp / drive.wheel_base_mm
}

/// Where the next piece from `here` ends on the leg `lane` (its start and end, mm): `piece_mm`
/// along the leg beyond the point of the leg nearest to `here`, or the leg's end if that is
/// nearer.
///
/// Why on the leg's line and not on the line from `here` to the leg's end: a piece aimed at the
/// end keeps the sideways offset it starts with, shrinking it only in proportion to what is
/// left of the leg, and each piece adds its own drift, so over a lane of 3 m the offset walks.
/// Neighbouring lanes of a plan overlap by a few mm only (03_001: 127 mm apart for a body of
/// 130 mm), and two lanes walking apart leave a stripe between them uncovered: on 03_001
/// (typical errors, seed 1) the estimate itself stood 8-20 mm beside a lane of 3.3 m for most of
/// it, with the truth within 2 mm of the estimate, and stripes like it were 96 % of the pixels
/// the plan covered and the track did not.
pub(super) fn goal_on(
    lane: ((f64, f64), (f64, f64)),
    here: (f64, f64),
    piece_mm: f64,
) -> (f64, f64) {
    let (a, b) = lane;
    let (ux, uy) = (b.0 - a.0, b.1 - a.1);
    let len = ux.hypot(uy);
    if len <= 0.0 {
        return b;
    }
    let (ux, uy) = (ux / len, uy / len);
    let along = ((here.0 - a.0) * ux + (here.1 - a.1) * uy).clamp(0.0, len);
    let s = along + piece_mm;
    if s >= len {
        return b;
    }
    (a.0 + s * ux, a.1 + s * uy)
}

#[cfg(test)]
mod tests {
    use super::goal_on;

    #[test]
    fn a_piece_beside_its_lane_steers_back_onto_it() {
        // A lane along x from (0, 0) to (3000, 0); the robot 15 mm beside it at x = 1000.
        let lane = ((0.0, 0.0), (3000.0, 0.0));
        let g = goal_on(lane, (1000.0, 15.0), 200.0);
        assert!((g.0 - 1200.0).abs() < 1e-9 && g.1.abs() < 1e-9, "{g:?}");
        // Behind the start it heads for the lane's start plus the piece; near the end, the end.
        assert_eq!(goal_on(lane, (-50.0, 5.0), 200.0), (200.0, 0.0));
        assert_eq!(goal_on(lane, (2900.0, -8.0), 200.0), (3000.0, 0.0));
        assert_eq!(goal_on(lane, (3100.0, 0.0), 200.0), (3000.0, 0.0));
        // A leg of no length: its end.
        assert_eq!(goal_on(((5.0, 5.0), (5.0, 5.0)), (0.0, 0.0), 200.0), (5.0, 5.0));
    }
}
