//! How long the next piece of a leg may be: the room along it, and the drift a piece of a given
//! length is expected to pick up (the method's step 2, in [`super`]).

use std::io::{Read, Write};

use khepera_protocol::motion::DriveConfig;

use super::super::Estimate;
use super::Run;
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

/// A move's heading noise from a wheel slip of `slip` on its start ramp, rad: what a piece
/// starts with besides the estimate's own uncertainty.
fn slip_heading(drive: &DriveConfig, slip: f64) -> f64 {
    let v = drive.max_speed_mm_s();
    let ramp = v * v / drive.est_acc_mm_s2 / 2.0;
    std::f64::consts::SQRT_2 * slip * ramp / drive.wheel_base_mm
}
