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
//! of that side ([`super::super::guard`]).
//!
//! # A turn off the wall first
//! At a lane's end beside a wall the heading is parallel to it, and a step along it gains no
//! room: the plan leaves the body its margin there, and 3σ of position and a whole turn's drift
//! may not fit in it. But the drift grows with the turn (its slip acts on the ramps, up to
//! `v²/a` of each wheel's travel: a turn of 20° travels 15 mm, a quarter turn 69 mm), so a
//! small turn fits where the whole one does not. The robot then turns first by the smallest
//! angle, in steps of [`TURN_OFF_STEP_DEG`] up to [`MAX_TURN_OFF_DEG`], either way, that has
//! its own room by the same rule and after which a step along the new heading (forwards or
//! backwards, the rule above) reaches where the rest of the turn has its room; then steps, then
//! turns the rest (the counts of the whole turn less those driven). The heading now crosses the
//! wall, so a step gains `t sin θ` from it, and a second step covers what the first one's own
//! uncertainty added. If none does the mission stops there, saying so
//! ([`LocalizedError::NoRoomToTurn`]).

use std::f64::consts::FRAC_1_SQRT_2;
use std::io::{Read, Write};

use khepera_protocol::motion::{
    turn_for_wheel_travel, wheel_factors, wheel_travel_mm, DriveConfig, Move, MoveKind, Pose,
};

use super::super::escape;
use super::super::filter::ramp_mm;
use super::super::guard::{self, Guarded};
use super::super::sensors::{phi, SensorModel};
use super::super::{Estimate, RangeMap};
use super::{LocalizedError, Run};
use crate::robot::Clock;

/// Steps off a wall before one turn (and again after a turn off it): the first gains the room
/// the estimate asks for; a second covers what the first step's own uncertainty added.
pub const MAX_STEP_OFFS: usize = 2;
/// The finest turn off a wall, degrees: the candidates are its multiples (module notes).
pub const TURN_OFF_STEP_DEG: f64 = 5.0;
/// The largest turn off a wall, degrees: beyond it the turn's drift is most of a whole turn's
/// (45° travels 35 mm of each wheel, two thirds of the default profile's 54 mm of ramps).
pub const MAX_TURN_OFF_DEG: f64 = 45.0;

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

/// The wheels' mean travel of a rotation of `(left, right)` counts, mm.
fn rotation_travel_mm(left: i32, right: i32, mm_per_pulse: f64) -> f64 {
    0.5 * (f64::from(left).abs() + f64::from(right).abs()) * mm_per_pulse
}

/// The counts of an in-place turn by `turn_rad` (positive towards +y) with `drive`'s wheels,
/// relative, and the heading change they give.
fn turn_counts(turn_rad: f64, drive: &DriveConfig) -> ((i32, i32), f64) {
    let (fl, fr) = wheel_factors(drive);
    let s = turn_rad * drive.wheel_base_mm / 2.0;
    let (l, r) =
        ((s / (drive.mm_per_pulse * fl)).round(), (-s / (drive.mm_per_pulse * fr)).round());
    let (l, r) = (l as i32, r as i32);
    let (sl, sr) = wheel_travel_mm(i64::from(l), i64::from(r), drive);
    ((l, r), turn_for_wheel_travel(sl, sr, drive))
}

/// A way to the room a turn asks for: a turn first (`counts` relative, `(0, 0)` for none, to
/// the heading `heading_rad`), then a straight step of `step_mm` along it (backwards if
/// negative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOff {
    /// The turn before the step, counts relative to where the robot stands.
    pub counts: (i32, i32),
    /// The heading after that turn, rad.
    pub heading_rad: f64,
    /// The step, mm.
    pub step_mm: f64,
}

/// Where a turn is judged (the module notes): the working map, the sensors' model, the last
/// stop's IR readings and the drive the turn is compiled with.
pub struct TurnSite<'a> {
    /// The working map (with the marks).
    pub map: &'a RangeMap,
    /// The sensors' model (the body's radius, the IR's).
    pub sensors: SensorModel,
    /// The last stop's IR readings.
    pub ir: Option<[u16; 9]>,
    /// The drive a turn is compiled with (the learnt geometry).
    pub drive: DriveConfig,
}

impl TurnSite<'_> {
    /// The room a turn leaves on the working map where the estimate `e` stands at `at`: the
    /// clearance less the body, 3σ of the position and the turn's drift for wheel travels of
    /// `s_mm`, mm (negative: the turn may touch).
    pub fn slack_mm(&self, e: &Estimate, at: (f64, f64), s_mm: f64) -> f64 {
        let r = self.sensors.body_radius_mm;
        let drift = turn_drift_mm(e, &self.drive, s_mm);
        self.map.exact_clearance_mm(at.0, at.1) - r - 3.0 * e.spread_mm - drift
    }

    /// Has a turn with wheel travels of `s_mm` room where the estimate `e` puts the robot at
    /// `at`: the working map keeps the body, 3σ and the drift clear, or the chance of touching
    /// given that the robot stands clear is within 3σ's (the module notes)?
    pub fn has_room(&self, e: &Estimate, at: (f64, f64), s_mm: f64) -> bool {
        if self.slack_mm(e, at, s_mm) >= 0.0 {
            return true;
        }
        let r = self.sensors.body_radius_mm;
        let m = self.map.exact_clearance_mm(at.0, at.1) - r;
        let drift = turn_drift_mm(e, &self.drive, s_mm);
        turn_touch_chance(m, e.spread_mm, drift) <= touch_chance_max()
    }

    /// Do the last stop's IR readings admit something within `drift_mm` of the rim? A flat
    /// obstacle that near is seen by the ray nearest its normal, at most half the widest gap
    /// between the rays (45°) off it, within `(r + drift) / cos 22.5° - r` of the rim; a reading
    /// whose nearest admitted distance ([`guard::nearest_mm`]) is below that may be it. No
    /// readings: it may.
    pub fn ir_admits_within(&self, drift_mm: f64) -> bool {
        let m = self.sensors;
        let r = m.body_radius_mm;
        let reach = (r + drift_mm) / (std::f64::consts::PI / 8.0).cos() - r;
        self.ir.is_none_or(|ir| {
            ir.iter().any(|&v| guard::nearest_mm(&m, v).is_some_and(|d| d <= reach))
        })
    }

    /// May a turn with wheel travels of `s_mm` be driven where `e` stands: it has room, or the
    /// readings admit nothing within its drift?
    pub fn may_turn(&self, e: &Estimate, s_mm: f64) -> bool {
        let here = (e.pose.x_mm, e.pose.y_mm);
        self.has_room(e, here, s_mm) || !self.ir_admits_within(turn_drift_mm(e, &self.drive, s_mm))
    }

    /// The shortest step from where `e` stands along `heading_rad`, either way (signed, mm),
    /// after which a turn with wheel travels of `s_mm` has its room, and on which no square of
    /// the working map ahead comes within the body and 3σ of it, leaving out those within
    /// `near_mm` (the ring the estimate cannot resolve: the way out's rule,
    /// [`escape::step_limit`]; that ring is the readings' word, and the guard reads them as it
    /// goes). At most a body's radius.
    pub fn step_along(
        &self,
        e: &Estimate,
        heading_rad: f64,
        s_mm: f64,
        near_mm: f64,
    ) -> Option<f64> {
        let r = self.sensors.body_radius_mm;
        let px = self.map.mm_per_px();
        let here = (e.pose.x_mm, e.pose.y_mm);
        let body = r + 3.0 * e.spread_mm;
        let step = |sign: f64| {
            let d = (sign * heading_rad.cos(), sign * heading_rad.sin());
            let free = escape::step_limit(self.map, here, d, body, near_mm, r);
            let mut t = 0.0;
            while t < free {
                t = (t + 0.5 * px).min(free);
                let p = (here.0 + t * d.0, here.1 + t * d.1);
                if self.has_room(e, p, s_mm) {
                    return Some(t);
                }
            }
            None
        };
        match (step(1.0), step(-1.0)) {
            (Some(f), Some(b)) => Some(if f <= b { f } else { -b }),
            (Some(f), None) => Some(f),
            (None, Some(b)) => Some(-b),
            (None, None) => None,
        }
    }

    /// Before the rotation of `rest` counts (relative), where no step along the heading gains
    /// its room: the smallest turn off the wall, either way, that may be driven itself and
    /// after which a step gains the room of the rest (the module notes). The rest keeps its
    /// direction (a turn off as large as the whole turn is the turn itself).
    pub fn turn_off(&self, e: &Estimate, rest: (i32, i32), near_mm: f64) -> Option<StepOff> {
        let mm = self.drive.mm_per_pulse;
        let n = (MAX_TURN_OFF_DEG / TURN_OFF_STEP_DEG).round() as usize;
        for k in 1..=n {
            let mut best: Option<StepOff> = None;
            for sign in [1.0, -1.0] {
                let turn = sign * (k as f64 * TURN_OFF_STEP_DEG).to_radians();
                let (counts, dh) = turn_counts(turn, &self.drive);
                let left = (rest.0 - counts.0, rest.1 - counts.1);
                if counts == (0, 0) || left.0 * rest.0 <= 0 || left.1 * rest.1 <= 0 {
                    continue;
                }
                if !self.may_turn(e, rotation_travel_mm(counts.0, counts.1, mm)) {
                    continue;
                }
                let heading = e.pose.heading_rad + dh;
                let s = rotation_travel_mm(left.0, left.1, mm);
                let Some(t) = self.step_along(e, heading, s, near_mm) else {
                    continue;
                };
                if best.is_none_or(|b| t.abs() < b.step_mm.abs()) {
                    best = Some(StepOff { counts, heading_rad: heading, step_mm: t });
                }
            }
            if best.is_some() {
                return best;
            }
        }
        None
    }
}

impl<P: Read + Write, C: Clock> Run<'_, P, C> {
    /// Where the estimate `e` stands, the turn's judge (the module notes).
    fn turn_site(&self, e: &Estimate) -> TurnSite<'_> {
        TurnSite {
            map: self.loc.map(),
            sensors: self.cfg.localize.sensors,
            ir: self.last_ir,
            drive: self.drive_config(e),
        }
    }

    /// Before the rotation `mv` (counts relative to where the robot stands): step off what lies
    /// within the body, 3σ and the turn's drift, turning off a wall first where a step along
    /// the heading gains nothing (the module notes). The rotation left to drive, relative.
    pub(super) fn room_to_turn(&mut self, mv: &Move) -> Result<Move, LocalizedError> {
        let mm = self.cfg.mission.drive.mm_per_pulse;
        let mut rest = *mv;
        let mut steps = 0;
        let mut turned_off = false;
        loop {
            let e = self.loc.estimate();
            let s = rotation_travel_mm(rest.left, rest.right, mm);
            let near = self.unresolved_mm(&e);
            let site = self.turn_site(&e);
            if site.may_turn(&e, s) {
                return Ok(rest);
            }
            let step = if steps < MAX_STEP_OFFS {
                site.step_along(&e, e.pose.heading_rad, s, near)
            } else {
                None
            };
            if let Some(t) = step {
                steps += 1;
                if !self.step_straight(&e, t)? {
                    return Err(self.no_room(&e, s));
                }
                continue;
            }
            let off =
                if turned_off { None } else { site.turn_off(&e, (rest.left, rest.right), near) };
            let Some(off) = off else {
                return Err(self.no_room(&e, s));
            };
            self.turn_by(&e, &off)?;
            rest.left -= off.counts.0;
            rest.right -= off.counts.1;
            turned_off = true;
            steps = 0;
        }
    }

    fn no_room(&self, e: &Estimate, s_mm: f64) -> LocalizedError {
        let site = self.turn_site(e);
        LocalizedError::NoRoomToTurn {
            at: (e.pose.x_mm, e.pose.y_mm),
            short_mm: -site.slack_mm(e, (e.pose.x_mm, e.pose.y_mm), s_mm),
            drift_mm: turn_drift_mm(e, &site.drive, s_mm),
            moves: self.report.moves,
        }
    }

    /// Turn in place off a wall by the counts of `off` (relative) from where `e` stands, and
    /// tell the filter.
    fn turn_by(&mut self, e: &Estimate, off: &StepOff) -> Result<(), LocalizedError> {
        let index = self.report.moves;
        let after = Pose::new(e.pose.x_mm, e.pose.y_mm, off.heading_rad);
        let target = Move {
            left: self.counts.0.saturating_add(off.counts.0),
            right: self.counts.1.saturating_add(off.counts.1),
            kind: MoveKind::Rotate,
            pose_after: after,
            pose_counts: after,
        };
        self.drv.drive_move(index, &target, self.counts)?;
        self.drv.confirm(index, &target, None)?;
        self.predict_moved()?;
        self.report.rotations += 1;
        self.report.turns_off += 1;
        Ok(())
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
        let (from, stop) = (self.counts, self.stop);
        let end = guard::drive_straight(link, &cfg, &model, index, &target, from, None, stop)?;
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
    use std::f64::consts::FRAC_PI_2;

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

    /// A room of 196 × 196 px at 7.65 mm/px (1.5 m), walled by two pixels: its inner faces at
    /// 15.3 mm and 1 514.7 mm (two_rooms' rooms at the same scale).
    fn room() -> RangeMap {
        let map = crate::maps::Map::from_fn(200, 200, |x, y| {
            (2..198).contains(&x) && (2..198).contains(&y)
        });
        RangeMap::new(map, 7.65)
    }

    /// What the matrix's stops beside two_rooms' walls had: 5.5 mm of spread, 3 % slip, the
    /// estimate 2 mm nearer the wall than the plan's lane (20 mm of margin), well within 3σ.
    fn beside_the_wall(x: f64, heading: f64) -> Estimate {
        Estimate {
            pose: Pose::new(x, 15.3 + 65.0 + 18.0, heading),
            spread_mm: 5.5,
            spread_rad: 0.01,
            ..estimate(0.03, 0.001, 0.002)
        }
    }

    fn site(map: &RangeMap) -> TurnSite<'_> {
        TurnSite { map, sensors: SensorModel::KHEPERA3, ir: None, drive: DriveConfig::KHEPERA3_FW2 }
    }

    /// The ring the estimate cannot resolve (`Run::unresolved_mm`) for `e`.
    fn near(e: &Estimate, map: &RangeMap) -> f64 {
        let r = SensorModel::KHEPERA3.body_radius_mm;
        r + 2.0 * guard::GUARD_SIGMAS * e.spread_mm
            + guard::GUARD_SIGMAS * r * e.spread_rad
            + map.mm_per_px()
    }

    #[test]
    fn at_a_lanes_end_beside_a_wall_a_small_turn_first_lets_a_step_gain_the_room() {
        let map = room();
        let site = site(&map);
        let drive = site.drive;
        let mm = drive.mm_per_pulse;
        // A lane's end beside the wall (the plan's 20 mm margin), heading along it; the turn
        // to the next lane is a quarter turn away from the wall.
        let e = beside_the_wall(700.0, 0.0);
        let here = (e.pose.x_mm, e.pose.y_mm);
        let (whole, _) = turn_counts(FRAC_PI_2, &drive);
        let s = rotation_travel_mm(whole.0, whole.1, mm);
        assert!(!site.may_turn(&e, s), "the whole turn has no room");
        // A step along the heading gains nothing: the wall is as near all along it.
        assert_eq!(site.step_along(&e, 0.0, s, near(&e, &map)), None);
        let off = site.turn_off(&e, whole, near(&e, &map)).expect("a turn off the wall");
        let turn = (off.heading_rad - e.pose.heading_rad).abs();
        assert!(turn > 0.0 && turn <= MAX_TURN_OFF_DEG.to_radians() + 1e-9, "{turn}");
        // The small turn has its own room; its drift is a fraction of the whole turn's.
        let small = rotation_travel_mm(off.counts.0, off.counts.1, mm);
        assert!(site.has_room(&e, here, small));
        assert!(turn_drift_mm(&e, &drive, small) < 0.5 * turn_drift_mm(&e, &drive, s));
        // The step along the new heading leaves the wall and reaches the rest's room; the
        // rest and the small turn together are the whole turn.
        let p = (
            here.0 + off.step_mm * off.heading_rad.cos(),
            here.1 + off.step_mm * off.heading_rad.sin(),
        );
        assert!(p.1 > here.1, "{p:?}");
        assert!(off.step_mm.abs() <= SensorModel::KHEPERA3.body_radius_mm);
        let rest = (whole.0 - off.counts.0, whole.1 - off.counts.1);
        assert!(rest.0 * whole.0 > 0 && rest.1 * whole.1 > 0, "{rest:?}");
        assert!(site.has_room(&e, p, rotation_travel_mm(rest.0, rest.1, mm)));
        // (A multiple of the candidates' step, as driven in counts.)
        let k = (turn.to_degrees() / TURN_OFF_STEP_DEG).round();
        assert!((turn.to_degrees() - k * TURN_OFF_STEP_DEG).abs() < 0.1, "{turn}");
    }

    #[test]
    fn in_a_corner_the_step_off_the_wall_goes_back_from_the_end_wall() {
        let map = room();
        let site = site(&map);
        let drive = site.drive;
        // The lane's end is also 18 mm from the end wall ahead (x = 1 514.7 mm).
        let e = beside_the_wall(1514.7 - 83.0, 0.0);
        let here = (e.pose.x_mm, e.pose.y_mm);
        let (whole, _) = turn_counts(FRAC_PI_2, &drive);
        let off = site.turn_off(&e, whole, near(&e, &map)).expect("a turn off the wall");
        let p = (
            here.0 + off.step_mm * off.heading_rad.cos(),
            here.1 + off.step_mm * off.heading_rad.sin(),
        );
        assert!(p.0 < here.0 && p.1 > here.1, "away from both walls: {p:?}");
        assert!(map.exact_clearance_mm(p.0, p.1) > map.exact_clearance_mm(here.0, here.1));
    }

    #[test]
    fn a_turn_in_counts_is_the_turn_asked_for() {
        let drive = DriveConfig::KHEPERA3_FW2;
        for deg in [5.0f64, -20.0, 90.0] {
            let ((l, r), dh) = turn_counts(deg.to_radians(), &drive);
            // Opposite wheels, and the heading within a pulse's step of the one asked for.
            assert!(l * r < 0, "{l} {r}");
            assert!((dh - deg.to_radians()).abs() <= drive.mm_per_pulse / drive.wheel_base_mm);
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
