//! The safety layer: what the IR proximity sensors say about the way ahead, whatever the
//! estimate says. A straight is driven with the sensors read between the position polls, and
//! stopped as soon as something they see lies closer than the travel the move still has to go.
//!
//! # The rule
//! An IR reading `v` is turned into the *nearest* distance it admits: the distance the sensor
//! model's curve gives for `v + 3σ(v)` (its noise, [`GUARD_SIGMAS`]), 0 when that saturates
//! (the sensors cannot tell 0 from 2 cm). The point seen lies that far from the rim along the
//! sensor's axis. A circular body of radius `r` going straight touches a point `(x, y)` of its
//! own frame (x along the travel) after `x - √(r² - y²)` of travel if `|y| < r`, never if not.
//! The smallest such travel over the sensors that look the way of the travel is the
//! *free travel*; a move whose remaining travel exceeds it is stopped at once.
//!
//! # The map's word
//! Near saturation the reading alone says little: 3σ of the host's noise model above a reading
//! of 900 is saturation, which admits anything from the rim out, so a 45° sensor 28 mm from a
//! speck that lies beside the body's path (66 mm from the centre sideways) reads "contact
//! now". On 03_001 (typical errors, seed 1) that stopped 53 straights, each where the plan
//! turns beside a wall or a speck at its margin, with the estimate within a few mm. So a
//! reading that would stop the move is judged by the user's map from the estimate
//! ([`Belief`], [`free_travel_judged`]): when the distances the reading admits and those the
//! map admits from within 3σ of the estimate (and of the move's drift) overlap, the obstacle
//! is the mapped one and the point taken is the nearest distance both admit; when they do not
//! (something the map lacks, or an estimate that is wrong), the reading's own nearest distance
//! stands, as before. Marks are not the map's word here (their positions are earlier
//! estimates plus noisy readings): a reading of a marked obstacle keeps the reading's rule.
//!
//! A stopped robot still runs on for its *stopping distance*, `v t + v² / 2a` at the profile's
//! top speed `v` and deceleration `a`, `t` one guard cycle (a position and a proximity reading
//! on the wire and the poll interval): [`stopping_mm`]. The sensors see 20 cm from the rim,
//! more than ten times that; an obstacle they see only nearer than the stopping distance (one
//! that enters the sensors' rays sideways, between two of them) is the layer's limit, said in
//! `docs/robot.md`.
//!
//! Rotations in place are not guarded: the round body sweeps no new ground.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use khepera_protocol::motion::{DriveConfig, Move};
use khepera_protocol::text::{IR_SENSORS, IR_SENSOR_NAMES};

use super::range_map::RangeMap;
use super::sensors::{SensorModel, IR_DIRECTIONS_DEG};
use crate::robot::track::{MoveTrack, Verdict};
use crate::robot::{Clock, Link, MissionConfig, RobotError, Travel};
use khepera_protocol::motion::Pose;

/// Standard deviations of reading noise the guard allows for (a reading that much above its
/// value puts the obstacle nearer).
pub const GUARD_SIGMAS: f64 = 3.0;

/// Sensors that look where a forward straight goes (the `N` order): left 45, front-left,
/// front-right, right 45. Those at 90° and behind see no point the body can reach ahead.
pub const FORWARD_SENSORS: [usize; 4] = [2, 3, 4, 5];
/// Sensors that look where a backward straight goes: back-left, back-right, back.
pub const BACKWARD_SENSORS: [usize; 3] = [0, 7, 8];

/// Bytes of one guard cycle on the wire: `R` and its reply (`r,<l>,<r>`), `N` and its reply
/// (11 values up to 4 digits), with their line ends.
pub const GUARD_CYCLE_BYTES: f64 = 2.0 + 26.0 + 2.0 + 60.0;

/// The nearest distance from the rim an IR reading admits, mm (`None`: nothing within the
/// sensor's range even then).
pub fn nearest_mm(m: &SensorModel, value: u16) -> Option<f64> {
    let v = f64::from(value);
    let sd = m.ir_sigma + m.ir_sigma_rel * (v - m.ir_base).max(0.0);
    let hi = v + GUARD_SIGMAS * sd;
    if hi >= m.ir_max {
        return Some(0.0);
    }
    // The curve's inverse: v = base + (max - base) / (1 + u²), d = min + half · u.
    let q = (m.ir_max - m.ir_base) / (hi - m.ir_base) - 1.0;
    let d = m.ir_min_mm + m.ir_half_mm * q.max(0.0).sqrt();
    (d < m.ir_range_mm).then_some(d)
}

/// What limits the travel: the sensor, its reading, and the travel before the body may touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blocker {
    /// The sensor (`N` order).
    pub sensor: usize,
    /// Its reading.
    pub reading: u16,
    /// Travel before contact, mm (0: none left).
    pub travel_mm: f64,
}

impl Blocker {
    /// The sensor's name.
    pub fn sensor_name(&self) -> &'static str {
        IR_SENSOR_NAMES[self.sensor]
    }
}

/// The travel a straight (`forward` or back) may go before the body may touch what the nine
/// horizontal IR sensors `ir` see (the module notes); `None`: nothing they see is in the way.
pub fn free_travel(m: &SensorModel, ir: &[u16; 9], forward: bool) -> Option<Blocker> {
    let sensors: &[usize] = if forward { &FORWARD_SENSORS } else { &BACKWARD_SENSORS };
    sensors
        .iter()
        .filter_map(|&i| blocker_at(m, i, ir[i], nearest_mm(m, ir[i])?, forward))
        .min_by(|a, b| a.travel_mm.total_cmp(&b.travel_mm))
}

/// Where the robot is believed to stand, for judging a reading by the map
/// ([`free_travel_judged`]): the working map, the estimated pose, and three standard deviations
/// of its position (with the drift a move may add) and heading.
#[derive(Clone, Copy, Debug)]
pub struct Belief<'a> {
    /// The working map (the user's, with the marks).
    pub map: &'a RangeMap,
    /// The estimated pose.
    pub pose: Pose,
    /// Three standard deviations of the position, mm.
    pub pos_3sigma_mm: f64,
    /// Three standard deviations of the heading, rad.
    pub heading_3sigma_rad: f64,
}

impl Belief<'_> {
    /// The belief after `travel_mm` straight along the heading (negative: backwards); the
    /// uncertainty is the move's own bound, set by the caller.
    pub fn advanced(&self, travel_mm: f64) -> Self {
        let h = self.pose.heading_rad;
        let pose = Pose::new(
            self.pose.x_mm + travel_mm * h.cos(),
            self.pose.y_mm + travel_mm * h.sin(),
            h,
        );
        Self { pose, ..*self }
    }

    /// How far the body, grown by 3σ of position, goes straight (forward or back) before it
    /// comes to an obstacle of the map, mm, looked at up to `within_mm` (the centre's exact
    /// clearance, point to square as collisions are judged, sampled every half pixel; the last
    /// sample before it falls short; `within_mm` if nothing is nearer).
    pub fn map_travel(&self, m: &SensorModel, forward: bool, within_mm: f64) -> f64 {
        let need = m.body_radius_mm + self.pos_3sigma_mm;
        let h = self.pose.heading_rad;
        let sign = if forward { 1.0 } else { -1.0 };
        let step = 0.5 * self.map.mm_per_px();
        let mut t = 0.0;
        while t < within_mm {
            let (x, y) = (self.pose.x_mm + sign * t * h.cos(), self.pose.y_mm + sign * t * h.sin());
            // (The table's bound first; the exact distance only where that is short of it.)
            if self.map.clearance_mm(x, y) < need && self.map.exact_clearance_mm(x, y) < need {
                return (t - step).max(0.0);
            }
            t += step;
        }
        within_mm
    }

    /// The distances from the rim the map admits for sensor `i`'s obstacle, mm: the nearest and
    /// farthest hit of the rays from origins 3σ either side of the pose (across the ray) and
    /// headings 3σ either side, less and plus 3σ of position along the ray; `None` for the
    /// farthest when one of those rays meets nothing within the sensor's reach.
    fn admits(&self, m: &SensorModel, i: usize) -> (f64, Option<f64>) {
        let r = m.body_radius_mm;
        let a = self.pose.heading_rad - IR_DIRECTIONS_DEG[i].to_radians();
        let (s, dh) = (self.pos_3sigma_mm, self.heading_3sigma_rad);
        let reach = r + m.ir_range_mm + s;
        let (mut lo, mut hi) = (f64::INFINITY, Some(0.0f64));
        for o in [-s, 0.0, s] {
            let (x, y) = (self.pose.x_mm - o * a.sin(), self.pose.y_mm + o * a.cos());
            for k in [-dh, 0.0, dh] {
                match self.map.ray_mm(x, y, a + k, reach) {
                    Some(d) => {
                        lo = lo.min(d - r - s);
                        hi = hi.map(|h| h.max(d - r + s));
                    }
                    None => hi = None,
                }
            }
        }
        (lo.max(0.0), hi)
    }
}

/// [`free_travel`] within `within_mm` of travel, with each reading judged by the map from the
/// belief `b` (the module notes, "The map's word"): where the distances the reading admits
/// (within [`GUARD_SIGMAS`] of its noise) and those the map admits from within 3σ of the
/// estimate overlap, the obstacle is the mapped one, and the travel it allows is the map's:
/// how far the body, grown by 3σ of position, goes along the move before it comes to a mapped
/// obstacle ([`Belief::map_travel`]). Where they do not (something the map lacks, or an
/// estimate that is wrong), the reading's own nearest distance stands. `None`: nothing limits
/// the travel to less than `within_mm`.
pub fn free_travel_judged(
    m: &SensorModel,
    ir: &[u16; 9],
    forward: bool,
    b: &Belief<'_>,
    within_mm: f64,
) -> Option<Blocker> {
    let sensors: &[usize] = if forward { &FORWARD_SENSORS } else { &BACKWARD_SENSORS };
    let mut by_map: Option<f64> = None;
    sensors
        .iter()
        .filter_map(|&i| {
            let near = nearest_mm(m, ir[i])?;
            let alone = blocker_at(m, i, ir[i], near, forward)?;
            if alone.travel_mm >= within_mm {
                return None;
            }
            let far = m.ir_farthest_mm(ir[i], GUARD_SIGMAS);
            let (lo, hi) = b.admits(m, i);
            let explained = far.is_none_or(|f| f >= lo) && hi.is_none_or(|h| h >= near);
            if !explained {
                return Some(alone);
            }
            let travel = *by_map.get_or_insert_with(|| b.map_travel(m, forward, within_mm));
            (travel < within_mm).then_some(Blocker { travel_mm: travel, ..alone })
        })
        .min_by(|a, b| a.travel_mm.total_cmp(&b.travel_mm))
}

/// The travel before the body of radius `r` touches the point `d` mm from the rim on sensor
/// `i`'s axis, going forward or back; `None` when the point lies beside the body's path.
fn blocker_at(m: &SensorModel, i: usize, reading: u16, d: f64, forward: bool) -> Option<Blocker> {
    let r = m.body_radius_mm;
    let a = IR_DIRECTIONS_DEG[i].to_radians();
    let (mut x, y) = ((r + d) * a.cos(), (r + d) * a.sin());
    if !forward {
        x = -x;
    }
    (y.abs() < r && x > 0.0).then(|| Blocker {
        sensor: i,
        reading,
        travel_mm: (x - (r * r - y * y).sqrt()).max(0.0),
    })
}

/// How far a straight at the profile's top speed runs on after the guard's stop: one guard
/// cycle at top speed (the readings of `GUARD_CYCLE_BYTES` at `baud`, and the poll interval),
/// then the braking at the profile's deceleration, mm.
pub fn stopping_mm(drive: &DriveConfig, baud: u32, poll: Duration) -> f64 {
    let v = drive.max_speed_mm_s();
    let cycle = GUARD_CYCLE_BYTES * 10.0 / f64::from(baud.max(1)) + poll.as_secs_f64();
    v * cycle + v * v / (2.0 * drive.est_acc_mm_s2)
}

/// How a guarded straight ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guarded {
    /// It reached its targets.
    Reached,
    /// The guard stopped it; it stands at `counts`.
    Stopped {
        /// What the sensors saw.
        blocker: Blocker,
        /// The travel it still had to go, mm.
        remaining_mm: f64,
        /// Where it came to rest.
        counts: (i32, i32),
    },
}

/// Why a guarded straight failed.
#[derive(Debug, thiserror::Error)]
pub enum GuardError {
    /// The robot or the link.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// Two readings off the move's way: a reset (or the robot moved); it was stopped.
    #[error(
        "move {} read counters ({}, {}) off its way: the robot was reset or moved; it was stopped",
        index + 1, read.0, read.1
    )]
    OffTheWay {
        /// Move index (from 0).
        index: usize,
        /// The reading.
        read: (i32, i32),
    },
}

impl From<crate::robot::LinkError> for GuardError {
    fn from(e: crate::robot::LinkError) -> Self {
        GuardError::Robot(e.into())
    }
}

/// Drive the straight `mv` (absolute targets) from counters `from`, reading the proximity
/// sensors at every poll and stopping it when they see something within its remaining travel
/// (the module notes). Stall detection as in a plain mission.
#[allow(clippy::too_many_arguments)] // the link, the move and the three settings it obeys
pub fn drive_straight<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    cfg: &MissionConfig,
    model: &SensorModel,
    index: usize,
    mv: &Move,
    from: (i32, i32),
    belief: Option<&Belief<'_>>,
    stop: &AtomicBool,
) -> Result<Guarded, GuardError> {
    let target = (mv.left, mv.right);
    let travel = Travel::of(mv, from);
    let forward = travel != Travel::Backward;
    let mm = cfg.drive.mm_per_pulse;
    let remaining = |read: (i32, i32)| {
        let l = f64::from(target.0) - f64::from(read.0);
        let r = f64::from(target.1) - f64::from(read.1);
        (0.5 * (l + r) * mm).abs()
    };
    link.request(&mv.command(&cfg.drive))?;
    let mut track = MoveTrack::new(cfg.rules(), from, target, link.clock().now());
    loop {
        if stop.load(Ordering::Relaxed) {
            link.stop_wheels()?;
            return Err(RobotError::Interrupted { confirmed: index }.into());
        }
        let asked = link.clock().now();
        let read = link.read_counters()?;
        let now = link.clock().now();
        match track.on_reading_asked(read, asked, now) {
            Verdict::Confirmed => return Ok(Guarded::Reached),
            Verdict::Still => {}
            Verdict::CheckSpeeds => {
                let speeds = link.read_speeds()?;
                if !track.on_speeds(speeds, link.clock().now()) {
                    link.clock().sleep(cfg.poll_interval);
                }
            }
            Verdict::OnTheWay => {
                let ir = horizontal(&link.read_proximity()?);
                let left = remaining(read);
                // The map's word only where the reading alone would stop the move.
                let stops = |b: &Blocker| b.travel_mm < left;
                let judged = |b: &Belief<'_>| {
                    // Signed: the belief advances along its heading.
                    let l = f64::from(read.0) - f64::from(from.0);
                    let r = f64::from(read.1) - f64::from(from.1);
                    let done = 0.5 * (l + r) * mm;
                    free_travel_judged(model, &ir, forward, &b.advanced(done), left)
                };
                let blocker = free_travel(model, &ir, forward)
                    .filter(stops)
                    .and_then(|b| belief.map_or(Some(b), judged));
                if let Some(blocker) = blocker {
                    if stops(&blocker) {
                        let counts = stop_and_settle(link, cfg)?;
                        return Ok(Guarded::Stopped { blocker, remaining_mm: left, counts });
                    }
                }
                link.clock().sleep(cfg.poll_interval);
            }
            Verdict::Reset { read, .. } => {
                let _ = link.stop_wheels();
                return Err(GuardError::OffTheWay { index, read });
            }
            Verdict::Stalled { read } => {
                link.stop_wheels()?;
                let proximity = link.read_proximity().ok();
                return Err(RobotError::Stalled {
                    port: link.name().to_string(),
                    index,
                    counts: read,
                    target,
                    travel,
                    proximity,
                    threshold: cfg.obstacle_threshold,
                }
                .into());
            }
        }
    }
}

/// Stops the wheels and polls until two readings agree (at most for the stall timeout).
fn stop_and_settle<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    cfg: &MissionConfig,
) -> Result<(i32, i32), GuardError> {
    link.stop_wheels()?;
    let since = link.clock().now();
    let mut last = link.read_counters()?;
    loop {
        link.clock().sleep(cfg.poll_interval.max(Duration::from_millis(1)));
        let read = link.read_counters()?;
        if read == last || link.clock().now().saturating_sub(since) >= cfg.stall_timeout {
            return Ok(read);
        }
        last = read;
    }
}

/// The IR proximity values of `N` as the nine horizontal ones.
pub fn horizontal(p: &[u16; IR_SENSORS]) -> [u16; 9] {
    let mut ir = [0u16; 9];
    ir.copy_from_slice(&p[..9]);
    ir
}

#[cfg(test)]
mod tests {
    use super::super::range_map::test_room;
    use super::*;
    use khepera_protocol::motion::Pose;

    #[test]
    fn a_reading_never_puts_the_obstacle_farther_than_it_is() {
        let m = SensorModel::KHEPERA3;
        for d in (0..200).step_by(5) {
            let v = m.ir_value(Some(f64::from(d))).round() as u16;
            if let Some(near) = nearest_mm(&m, v) {
                assert!(near <= f64::from(d) + 1e-9, "{d} mm read {v}: nearest {near:.1}");
            } else {
                // Nothing admitted only where the reading is lost in the noise floor.
                assert!(d >= 150, "{d} mm read {v} admits nothing");
            }
        }
        assert_eq!(nearest_mm(&m, m.ir_base as u16), None, "the floor sees nothing");
        assert_eq!(nearest_mm(&m, 1023), Some(0.0), "saturated: could touch");
    }

    #[test]
    fn a_wall_ahead_limits_the_travel_to_its_distance_less_the_body() {
        // The test room's west wall has its face at x = 5 mm; the robot faces it from x = 160.
        let room = test_room();
        let m = SensorModel::KHEPERA3;
        let p = Pose::new(160.0, 750.0, std::f64::consts::PI);
        let ir = m.expected_ir(&room, &p).map(|v| v.round() as u16);
        let b = free_travel(&m, &ir, true).expect("the wall is in the way");
        let gap = 160.0 - 5.0 - m.body_radius_mm;
        assert!(b.travel_mm <= gap, "{b:?} against a gap of {gap} mm");
        assert!(b.travel_mm >= gap - 30.0, "{b:?}: not needlessly short");
        // Backwards nothing is in the way, and the wall beside a lane is not in it either.
        assert_eq!(free_travel(&m, &ir, false), None);
        let along = Pose::new(600.0, 5.0 + m.body_radius_mm + 20.0, 0.0);
        let ir = m.expected_ir(&room, &along).map(|v| v.round() as u16);
        assert_eq!(free_travel(&m, &ir, true), None, "{ir:?}");
    }

    /// A room of 2 m at 2 mm a pixel, walls at the border, with the squares `specks` (mm, x0 y0
    /// x1 y1) occupied.
    fn room_with(specks: &[(f64, f64, f64, f64)]) -> RangeMap {
        let map = crate::maps::Map::from_fn(1000, 1000, |x, y| {
            let (cx, cy) = (2.0 * x as f64 + 1.0, 2.0 * y as f64 + 1.0);
            let border = x == 0 || y == 0 || x == 999 || y == 999;
            let speck = specks.iter().any(|s| (s.0..s.2).contains(&cx) && (s.1..s.3).contains(&cy));
            !(border || speck)
        });
        RangeMap::new(map, 2.0)
    }

    #[test]
    fn a_speck_the_map_has_beside_the_path_does_not_stop_the_move() {
        // A speck 66-72 mm ahead and 66-72 mm to the right of the centre: outside the body's
        // path (radius 65), 28 mm from the rim on the right 45° sensor's axis. The reading
        // (about 950) is within 3σ of the host's noise of saturation, so alone it admits
        // contact now; the map, seen from an estimate within 0.5 mm, puts it where it is.
        let m = SensorModel::KHEPERA3;
        let room = room_with(&[(1066.0, 1066.0, 1072.0, 1072.0)]);
        let p = Pose::new(1000.0, 1000.0, 0.0);
        let ir = m.expected_ir(&room, &p).map(|v| v.round() as u16);
        let alone = free_travel(&m, &ir, true).expect("the reading alone blocks");
        assert_eq!((alone.sensor, alone.travel_mm), (5, 0.0), "{ir:?}");
        let b = Belief { map: &room, pose: p, pos_3sigma_mm: 0.5, heading_3sigma_rad: 0.001 };
        assert_eq!(free_travel_judged(&m, &ir, true, &b, 500.0), None);
        // An estimate 3 mm unsure admits the speck 3 mm nearer, inside the path: the move may
        // go until the body could touch it (after 49.6 mm), not farther.
        let unsure = Belief { pos_3sigma_mm: 3.0, ..b };
        let j = free_travel_judged(&m, &ir, true, &unsure, 500.0).expect("it may touch");
        assert!(j.travel_mm > 40.0 && j.travel_mm <= 49.6, "{j:?}");
        // Within a shorter move it does not limit it.
        assert_eq!(free_travel_judged(&m, &ir, true, &unsure, 30.0), None);
        // The same reading where the map has nothing: the map does not explain it (something it
        // lacks, or a wrong estimate), and the reading's own nearest distance stands.
        let empty = room_with(&[]);
        let lacks = Belief { map: &empty, ..b };
        assert_eq!(free_travel_judged(&m, &ir, true, &lacks, 500.0), Some(alone));
    }

    #[test]
    fn a_mapped_wall_ahead_still_limits_the_judged_travel() {
        let room = test_room();
        let m = SensorModel::KHEPERA3;
        let p = Pose::new(160.0, 750.0, std::f64::consts::PI);
        let ir = m.expected_ir(&room, &p).map(|v| v.round() as u16);
        let gap = 160.0 - 5.0 - m.body_radius_mm;
        let b = Belief { map: &room, pose: p, pos_3sigma_mm: 4.5, heading_3sigma_rad: 0.005 };
        let j = free_travel_judged(&m, &ir, true, &b, 500.0).expect("the wall is in the way");
        assert!(j.travel_mm <= gap - 4.5 && j.travel_mm > gap - 10.0, "{j:?}, gap {gap} mm");
        // 30 mm from it: the belief advanced by the travel.
        let near = b.advanced(gap - 30.0);
        let ir = m.expected_ir(&room, &near.pose).map(|v| v.round() as u16);
        let j = free_travel_judged(&m, &ir, true, &near, 500.0).expect("nearer still");
        assert!(j.travel_mm <= 30.0 - 4.5, "{j:?}");
    }

    #[test]
    fn the_robot_stops_well_within_what_the_sensors_see() {
        // At 115 200 baud and the runner's 10 ms poll interval: one cycle at top speed and the
        // braking, against the 20 cm the sensors see.
        let drive = DriveConfig::default();
        let s = stopping_mm(&drive, 115_200, Duration::from_millis(10));
        let v = drive.max_speed_mm_s();
        assert!(s > v * v / (2.0 * drive.est_acc_mm_s2), "{s}");
        assert!(s < SensorModel::KHEPERA3.ir_range_mm / 4.0, "{s:.1} mm");
    }
}
