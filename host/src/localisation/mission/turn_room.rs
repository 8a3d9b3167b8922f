//! Room to turn: a rotation in place is not quite in place. With wheels whose travels differ
//! from what the counters say (the diameter ratio the filter has not pinned down, the slip on
//! the ramps, the travel noise), the centre moves while the robot turns, and a robot that turns
//! again and again beside a wall (the scans before a way around, the ways out) walks towards it
//! a little with every turn. On 02_003 with a box the map lacks (seed 2, `match_user_map` and
//! `map_floor` on) some hundred and fifty turns at one spot took the body from 5 mm to contact
//! with a mapped wall: the collision of `docs/robot.md`.
//!
//! # The rule
//! A turn whose wheels travel `s` each moves the centre by half the difference of their
//! errors. Each wheel's error has two parts: the slip, which acts only where the wheel's speed
//! changes (the simulator's model, `khepera-sim`: a wheel rolls without slip at constant speed,
//! and the filter predicts with the same), so on the profile's two ramps `s_ramp = min(v²/a, s)`
//! (54 mm at the default `J,l15000,l10`, all of a short turn), and the travel noise over the
//! whole travel; the standard deviation is `hypot(slip · s_ramp, travel noise · s)`, both as
//! the filter has learnt them, and the half difference has `1/√2` of it. The ratio's
//! uncertainty `σ_E` adds `s σ_E / 2`. Three standard deviations of each:
//! `δ = 3/√2 · hypot(slip · s_ramp, travel noise · s) + 3/2 · s σ_E` ([`turn_drift_mm`]; 1.4 mm
//! and the ratio's part for a half turn at the default slip of 1.2 %).
//! It is driven where the working map (with the marks) keeps the body, three standard
//! deviations of the estimate's position and `δ` clear of the centre, or where the chance that
//! it touches is no more than that of three standard deviations (one-sided, 0.135 %) given
//! that the robot stands clear now: a round body turning about its centre sweeps nothing new,
//! so a turn touches only if the clearance `c` is below `δ`, and with the clearance the
//! estimate gives, `c ~ N(m, σ)` (`m` the working map's less the body, `σ` the position's
//! spread), cut at 0 (the robot stands where it does and has not touched), that is
//! `P(c < δ | c ≥ 0)` ([`turn_touch_chance`]; `m ≥ 3σ + δ` implies it, and it lets a robot
//! whose 3σ disc reaches a wall make a turn as short as its drift is), or where no IR reading
//! of the last stop admits an obstacle that near (a flat one within `δ` of the rim is always
//! seen saturated by the ray nearest its normal: [`Run::room_to_turn`]).
//! Elsewhere the robot first steps straight along its heading, forwards or backwards, whichever
//! gains that room sooner with nothing of the working map ahead within the body and 3σ (beyond
//! the ring the estimate cannot resolve, as a step of the way out), guarded by the IR sensors
//! of that side ([`super::super::guard`]). If neither does within a body's radius the
//! mission stops there, saying so ([`LocalizedError::NoRoomToTurn`]).

use std::f64::consts::FRAC_1_SQRT_2;
use std::io::{Read, Write};

use khepera_protocol::motion::{wheel_factors, DriveConfig, Move, MoveKind, Pose};

use super::super::escape;
use super::super::filter::ramp_mm;
use super::super::guard::{self, Guarded};
use super::super::sensors::phi;
use super::super::Estimate;
use super::{LocalizedError, Run};
use crate::robot::Clock;

/// Steps off a wall before one turn: the first gains the room the estimate asks for; a second
/// covers what the first step's own uncertainty added.
pub const MAX_STEP_OFFS: usize = 2;

/// How far the centre may move while the wheels travel `s_mm` each for a turn in place driven
/// with `drive` (three standard deviations, the module notes), mm.
pub fn turn_drift_mm(e: &Estimate, drive: &DriveConfig, s_mm: f64) -> f64 {
    let s = s_mm.abs();
    let wheel = (e.slip * ramp_mm(drive, s)).hypot(e.travel_noise * s);
    3.0 * FRAC_1_SQRT_2 * wheel + 1.5 * s * e.ratio_spread
}

/// The chance that a turn whose centre may drift `drift_mm` touches, for a body whose clearance
/// is `N(m_mm, sigma_mm)` cut at 0 (it stands clear now): `P(c < δ | c ≥ 0)` (the module
/// notes). 1 where the estimate gives no chance of standing clear.
pub fn turn_touch_chance(m_mm: f64, sigma_mm: f64, drift_mm: f64) -> f64 {
    if sigma_mm <= 0.0 {
        return if m_mm >= drift_mm { 0.0 } else { 1.0 };
    }
    // P = (Φ((δ - m)/σ) - Φ(-m/σ)) / Φ(m/σ) = 1 - Φ((m - δ)/σ) / Φ(m/σ).
    let clear = phi(m_mm / sigma_mm);
    if clear <= 0.0 {
        return 1.0;
    }
    (1.0 - phi((m_mm - drift_mm) / sigma_mm) / clear).clamp(0.0, 1.0)
}

/// The chance of touching a turn may take: that of three standard deviations, one-sided, as
/// every other 3σ rule of the mission.
fn touch_chance_max() -> f64 {
    phi(-3.0)
}

impl<P: Read + Write, C: Clock> Run<'_, P, C> {
    /// Has a turn with wheel travels of `s_mm` room where the estimate `e` puts the robot at
    /// `at`: the working map keeps the body, 3σ and the drift clear, or the chance of touching
    /// given that the robot stands clear is within 3σ's (the module notes)?
    fn turn_has_room(&self, e: &Estimate, at: (f64, f64), s_mm: f64) -> bool {
        if self.turn_slack_mm(e, at, s_mm) >= 0.0 {
            return true;
        }
        let r = self.cfg.localize.sensors.body_radius_mm;
        let m = self.loc.map().clearance_mm(at.0, at.1) - r;
        let drift = turn_drift_mm(e, &self.drive_config(e), s_mm);
        turn_touch_chance(m, e.spread_mm, drift) <= touch_chance_max()
    }

    /// The room a turn leaves on the working map where the estimate `e` stands: the clearance
    /// less the body, 3σ of the position and the turn's drift for wheel travels of `s_mm`, mm
    /// (negative: the turn may touch).
    fn turn_slack_mm(&self, e: &Estimate, at: (f64, f64), s_mm: f64) -> f64 {
        let r = self.cfg.localize.sensors.body_radius_mm;
        let drift = turn_drift_mm(e, &self.drive_config(e), s_mm);
        self.loc.map().clearance_mm(at.0, at.1) - r - 3.0 * e.spread_mm - drift
    }

    /// Do the last stop's IR readings admit something within `drift_mm` of the rim? A flat
    /// obstacle that near is seen by the ray nearest its normal, at most half the widest gap
    /// between the rays (45°) off it, within `(r + drift) / cos 22.5° - r` of the rim; a reading
    /// whose nearest admitted distance ([`guard::nearest_mm`]) is below that may be it. No
    /// readings: it may.
    fn ir_admits_within(&self, drift_mm: f64) -> bool {
        let m = self.cfg.localize.sensors;
        let r = m.body_radius_mm;
        let reach = (r + drift_mm) / (std::f64::consts::PI / 8.0).cos() - r;
        self.last_ir.is_none_or(|ir| {
            ir.iter().any(|&v| guard::nearest_mm(&m, v).is_some_and(|d| d <= reach))
        })
    }

    /// Before the rotation `mv` (counts relative to where the robot stands): step off what lies
    /// within the body, 3σ and the turn's drift (the module notes).
    pub(super) fn room_to_turn(&mut self, mv: &Move) -> Result<(), LocalizedError> {
        let mm = self.cfg.mission.drive.mm_per_pulse;
        let s = 0.5 * (f64::from(mv.left).abs() + f64::from(mv.right).abs()) * mm;
        let r = self.cfg.localize.sensors.body_radius_mm;
        let px = self.loc.map().mm_per_px();
        for _ in 0..MAX_STEP_OFFS {
            let e = self.loc.estimate();
            let here = (e.pose.x_mm, e.pose.y_mm);
            let slack = self.turn_slack_mm(&e, here, s);
            let drift = turn_drift_mm(&e, &self.drive_config(&e), s);
            if self.turn_has_room(&e, here, s) || !self.ir_admits_within(drift) {
                return Ok(());
            }
            // The shortest step along the heading, either way, after which the turn has its
            // room, and on which no square of the working map ahead comes within the body and
            // 3σ of it, leaving out those within the ring the estimate cannot resolve (the way
            // out's rule, [`super::super::escape::step_limit`]: that ring is the readings'
            // word, and the guard reads them as it goes).
            let h = e.pose.heading_rad;
            let near = self.unresolved_mm(&e);
            let body = r + 3.0 * e.spread_mm;
            let step = |sign: f64| {
                let d = (sign * h.cos(), sign * h.sin());
                let free = escape::step_limit(self.loc.map(), here, d, body, near, r);
                let mut t = 0.0;
                while t < free {
                    t = (t + 0.5 * px).min(free);
                    let p = (here.0 + t * d.0, here.1 + t * d.1);
                    if self.turn_has_room(&e, p, s) {
                        return Some(t);
                    }
                }
                None
            };
            let best = match (step(1.0), step(-1.0)) {
                (Some(f), Some(b)) => Some(if f <= b { f } else { -b }),
                (Some(f), None) => Some(f),
                (None, Some(b)) => Some(-b),
                (None, None) => None,
            };
            let Some(t) = best else {
                return Err(self.no_room(&e, slack, s));
            };
            if !self.step_straight(&e, t)? {
                return Err(self.no_room(&e, slack, s));
            }
        }
        let e = self.loc.estimate();
        let here = (e.pose.x_mm, e.pose.y_mm);
        let slack = self.turn_slack_mm(&e, here, s);
        if self.turn_has_room(&e, here, s)
            || !self.ir_admits_within(turn_drift_mm(&e, &self.drive_config(&e), s))
        {
            Ok(())
        } else {
            Err(self.no_room(&e, slack, s))
        }
    }

    fn no_room(&self, e: &Estimate, slack: f64, s_mm: f64) -> LocalizedError {
        LocalizedError::NoRoomToTurn {
            at: (e.pose.x_mm, e.pose.y_mm),
            short_mm: -slack,
            drift_mm: turn_drift_mm(e, &self.drive_config(e), s_mm),
            moves: self.report.moves,
        }
    }

    /// Drive `t_mm` straight along the heading of `e` (backwards if negative), guarded by the
    /// IR sensors of that side, and tell the filter. `false` if the guard stopped it short.
    fn step_straight(&mut self, e: &Estimate, t_mm: f64) -> Result<bool, LocalizedError> {
        let drive = self.drive_config(e);
        let (fl, fr) = wheel_factors(&drive);
        let counts = |f: f64| (t_mm / (drive.mm_per_pulse * f)).round() as i32;
        let (dl, dr) = (counts(fl), counts(fr));
        if dl == 0 && dr == 0 {
            return Ok(true);
        }
        let p = e.pose;
        let after = Pose::new(
            p.x_mm + t_mm * p.heading_rad.cos(),
            p.y_mm + t_mm * p.heading_rad.sin(),
            p.heading_rad,
        );
        let target = Move {
            left: self.counts.0.saturating_add(dl),
            right: self.counts.1.saturating_add(dr),
            kind: MoveKind::Straight,
            pose_after: after,
            pose_counts: after,
        };
        let (cfg, model) = (self.cfg.mission, self.cfg.localize.sensors);
        let index = self.report.moves;
        let link = self.drv.link();
        let end =
            guard::drive_straight(link, &cfg, &model, index, &target, self.counts, self.stop)?;
        self.predict_moved()?;
        self.report.step_offs += 1;
        Ok(match end {
            Guarded::Reached => true,
            Guarded::Stopped { .. } => {
                self.report.guard_stops += 1;
                false
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(slip: f64, travel_noise: f64, ratio_spread: f64) -> Estimate {
        Estimate {
            pose: Pose::new(0.0, 0.0, 0.0),
            spread_mm: 0.0,
            spread_rad: 0.0,
            wheel_base_mm: 88.0,
            wheel_ratio: 1.0,
            ratio_spread,
            slip,
            travel_noise,
        }
    }

    #[test]
    fn a_turns_slip_counts_on_the_ramps_only() {
        let drive = DriveConfig::KHEPERA3_FW2;
        // `J,l15000,l10`: 15000 / 144.01 = 104.16 mm/s at 200 mm/s², so the two ramps (each
        // v² / 2a) take 54.24 mm of a wheel's travel.
        let v: f64 = 15_000.0 / 144.01;
        let ramps = v * v / 200.0;
        assert!((ramps - 54.24).abs() < 0.01, "{ramps}");
        let half_turn = std::f64::consts::PI * 88.0 / 2.0;
        let e = estimate(0.03, 0.0, 0.0);
        // A half turn's wheels travel 138 mm, 84 mm of it at constant speed, where no wheel
        // slips: 3/√2 · 3 % · 54.24 mm = 3.45 mm, not the 8.79 mm of the whole travel.
        let d = turn_drift_mm(&e, &drive, half_turn);
        assert!((d - 3.0 * FRAC_1_SQRT_2 * 0.03 * ramps).abs() < 1e-9, "{d}");
        assert!((d - 3.45).abs() < 0.01, "{d}");
        // Beyond the ramps a longer turn slips no more; a turn shorter than them slips on all
        // of its travel.
        assert_eq!(turn_drift_mm(&e, &drive, 2.0 * half_turn), d);
        let short = turn_drift_mm(&e, &drive, 20.0);
        assert!((short - 3.0 * FRAC_1_SQRT_2 * 0.03 * 20.0).abs() < 1e-9, "{short}");
        // Backwards is the same turn.
        assert_eq!(turn_drift_mm(&e, &drive, -half_turn), d);
    }

    #[test]
    fn a_turn_is_driven_when_its_chance_of_touching_is_within_three_sigma() {
        let max = touch_chance_max();
        assert!((max - 0.00135).abs() < 1e-5, "{max}");
        // Far from everything the 3σ rule implies it: at m = 3σ + δ the chance is below.
        assert!(turn_touch_chance(3.0 * 2.0 + 1.0, 2.0, 1.0) <= max);
        assert!(turn_touch_chance(20.0, 2.0, 1.0) < 1e-9);
        // A turn that does not move the centre cannot touch a body that stands clear.
        assert_eq!(turn_touch_chance(-1.0, 2.0, 0.0), 0.0);
        // The 3σ disc reaches 0.8 mm into a wall (m = 5.2 mm at σ = 2 mm): a short turn's
        // 0.04 mm of drift touches at 1 in 3570 (within 3σ), a half turn's 3.45 mm at 1 in 5.
        let short = turn_touch_chance(5.2, 2.0, 0.04);
        assert!(short < max && short > 2.5e-4, "{short}");
        let half = turn_touch_chance(5.2, 2.0, 3.45);
        assert!(half > 0.18, "{half}");
        // An estimate inside a wall by far gives no chance of standing clear: no turn.
        assert_eq!(turn_touch_chance(-200.0, 2.0, 0.01), 1.0);
        // No spread: the clearance as it is.
        assert_eq!(turn_touch_chance(1.0, 0.0, 0.5), 0.0);
        assert_eq!(turn_touch_chance(1.0, 0.0, 1.5), 1.0);
    }

    #[test]
    fn the_travel_noise_and_the_ratio_count_over_the_whole_travel() {
        let drive = DriveConfig::KHEPERA3_FW2;
        let half_turn = std::f64::consts::PI * 88.0 / 2.0;
        // Travel noise alone: 3/√2 of a wheel's relative error over all 138 mm.
        let d = turn_drift_mm(&estimate(0.0, 0.002, 0.0), &drive, half_turn);
        assert!((d - 3.0 * FRAC_1_SQRT_2 * 0.002 * half_turn).abs() < 1e-9, "{d}");
        // The ratio's uncertainty alone: half the difference of the wheels' travels, 3σ.
        let d = turn_drift_mm(&estimate(0.0, 0.0, 0.004), &drive, half_turn);
        assert!((d - 1.5 * 0.004 * half_turn).abs() < 1e-9, "{d}");
        // The two wheel errors are independent of each other: they add in quadrature, and the
        // ratio's (systematic) part adds to their sum.
        let e = estimate(0.012, 0.001, 0.004);
        let ramps = (15_000.0f64 / 144.01).powi(2) / 200.0;
        let wheel = (0.012 * ramps).hypot(0.001 * half_turn);
        let want = 3.0 * FRAC_1_SQRT_2 * wheel + 1.5 * 0.004 * half_turn;
        assert!((turn_drift_mm(&e, &drive, half_turn) - want).abs() < 1e-9);
    }
}
