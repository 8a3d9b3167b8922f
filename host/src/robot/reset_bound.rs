//! How far a robot reset in the middle of a move may have gone unseen, and whether the rest of
//! the mission can still be driven from its re-based counters.
//!
//! A reset zeroes the counters. The runner last saw the robot at its last good reading; whatever
//! it drove between that reading and the reset no count shows. That progress is not a guess to
//! be made: it lies anywhere between nothing and what the wheels can drive in the time the
//! robot was out of sight (from the poll of the last good reading to the arrival of the first
//! reading after the reset) at the profile's top speed, and never beyond the move's target.
//! Both wheels of a move run one trapezoidal profile (a straight: the same way; a rotation in
//! place: opposite ways), so that progress is one unknown fraction of the rest of the move.
//!
//! Re-based to the last good reading, the robot may then stand up to the unseen travel further
//! on and be turned up to the unseen rotation; a heading error of `θ` at the robot swings every
//! later point of the mission, at distance `d`, up to `d θ` off the path. The sum is
//! [`ResetBound::deviation_mm`], and the runner goes on only if it is within what the plan's
//! margin allows ([`MissionConfig::reset_allowance_mm`](super::MissionConfig)).

use std::time::Duration;

use khepera_protocol::motion::{pose_from_counts, DriveConfig, Move, Pose, TargetCommand};

/// The largest speed the Khepera III's regulator accepts, speed units: the bound on a `P` move,
/// which has no profile speed.
pub const MAX_REGULATED_SPEED: i32 = 43_000;

/// What a reset mid-move may have hidden.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResetBound {
    /// How long the robot was out of sight before the reset.
    pub unseen: Duration,
    /// How far its centre may have moved unseen, mm.
    pub travel_mm: f64,
    /// How far it may have turned unseen, rad.
    pub turn_rad: f64,
    /// The farthest the rest of the mission gets from where the robot stands, mm.
    pub reach_mm: f64,
    /// The most the rest of the mission may be off its path, mm: `travel + turn · reach`.
    pub deviation_mm: f64,
}

/// The fastest a wheel turns under `drive`, pulses per second.
pub fn top_speed_pulses_s(drive: &DriveConfig) -> f64 {
    let units = match drive.target {
        TargetCommand::Profiled => drive.max_speed,
        TargetCommand::Direct => MAX_REGULATED_SPEED,
    };
    f64::from(units) / drive.speed_units_per_mm_s / drive.mm_per_pulse
}

/// The bound for a reset during the move to `target` (counters), last seen at `last_good`,
/// out of sight for `unseen`; `rest` are the moves from this one to the end (their
/// `pose_counts`, the planned pose at each end, give the reach).
pub fn bound(
    drive: &DriveConfig,
    last_good: (i32, i32),
    target: (i32, i32),
    unseen: Duration,
    rest: &[Move],
) -> ResetBound {
    let to_go = (
        f64::from(target.0) - f64::from(last_good.0),
        f64::from(target.1) - f64::from(last_good.1),
    );
    let longest = to_go.0.abs().max(to_go.1.abs());
    let reach_pulses = top_speed_pulses_s(drive) * unseen.as_secs_f64();
    let share = if longest > 0.0 { (reach_pulses / longest).min(1.0) } else { 0.0 };
    // The unseen counts, rounded away from zero (a pulse more is the safe side).
    let away = |v: f64| if v >= 0.0 { v.ceil() } else { v.floor() };
    let unseen_counts = (away(to_go.0 * share) as i32, away(to_go.1 * share) as i32);
    let origin = Pose::new(0.0, 0.0, 0.0);
    let moved = pose_from_counts(origin, (0, 0), unseen_counts, drive);
    let travel_mm = moved.x_mm.hypot(moved.y_mm);
    let turn_rad = moved.heading_rad.abs();
    // Where the robot stands lies on this move, at most the rest of it from its end.
    let left_of_move = pose_from_counts(origin, (0, 0), (to_go.0 as i32, to_go.1 as i32), drive);
    let slack = left_of_move.x_mm.hypot(left_of_move.y_mm);
    let here = rest.first().map(|m| m.pose_counts);
    let reach_mm = match here {
        Some(h) => {
            rest.iter()
                .map(|m| (m.pose_counts.x_mm - h.x_mm).hypot(m.pose_counts.y_mm - h.y_mm))
                .fold(0.0, f64::max)
                + slack
        }
        None => slack,
    };
    ResetBound {
        unseen,
        travel_mm,
        turn_rad,
        reach_mm,
        deviation_mm: travel_mm + turn_rad * reach_mm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use khepera_protocol::motion::MoveKind;

    fn mv(left: i32, right: i32, kind: MoveKind, x: f64, y: f64) -> Move {
        Move { left, right, kind, pose_counts: Pose::new(x, y, 0.0), ..Move::ZERO }
    }

    #[test]
    fn a_reset_seen_at_once_hides_nothing() {
        let d = DriveConfig::default();
        let rest = [mv(2000, 2000, MoveKind::Straight, 93.2, 0.0)];
        let b = bound(&d, (1000, 1000), (2000, 2000), Duration::ZERO, &rest);
        assert_eq!((b.travel_mm, b.turn_rad, b.deviation_mm), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_straight_hides_travel_a_turn_hides_heading() {
        let d = DriveConfig::default();
        // J,l15000 on firmware 2.x: 104.2 mm/s; 20 ms unseen: up to 2.08 mm (and a pulse).
        let v = top_speed_pulses_s(&d) * d.mm_per_pulse;
        assert!((v - 15_000.0 / 144.01).abs() < 1e-9);
        let rest = [mv(20_000, 20_000, MoveKind::Straight, 932.0, 0.0)];
        let b = bound(&d, (1000, 1000), (20_000, 20_000), Duration::from_millis(20), &rest);
        assert!((b.travel_mm - v * 0.02).abs() <= d.mm_per_pulse, "{b:?}");
        assert!(b.turn_rad.abs() < 1e-12, "{b:?}");
        // A rotation in place: the centre stays, the heading may be off by 2 s / B.
        let rest = [
            mv(-1000, 1000, MoveKind::Rotate, 0.0, 0.0),
            mv(20_000, 22_000, MoveKind::Straight, 900.0, 0.0),
        ];
        let b = bound(&d, (0, 0), (-1000, 1000), Duration::from_millis(20), &rest);
        let want = 2.0 * v * 0.02 / d.wheel_base_mm;
        assert!((b.turn_rad - want).abs() <= 2.0 * d.mm_per_pulse / d.wheel_base_mm, "{b:?}");
        assert!(b.travel_mm < 1e-9, "{b:?}");
        assert!(b.reach_mm >= 900.0 && b.deviation_mm >= want * 900.0, "{b:?}");
        // Never more than the rest of the move.
        let b = bound(&d, (-990, 990), (-1000, 1000), Duration::from_secs(10), &rest);
        assert!(b.turn_rad <= 2.0 * 10.0 * d.mm_per_pulse / d.wheel_base_mm + 1e-12, "{b:?}");
    }
}
