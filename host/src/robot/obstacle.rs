//! Which way a move goes and whether the proximity sensors see something there: what a stalled
//! move reports ([`RobotError::Stalled`](super::RobotError::Stalled)).

use khepera_protocol::motion::{Move, MoveKind};
use khepera_protocol::text::{IR_SENSORS, IR_SENSOR_NAMES};

/// Default [`MissionConfig::obstacle_threshold`]: half the 10-bit range of the Khepera III's IR
/// proximity sensors. K-Team gives no distance for it (the readings depend on the surface);
/// `khepera-sim` reads it about 30 mm from the rim. Calibrate on the robot.
pub const OBSTACLE_THRESHOLD: u16 = 512;

/// Which way a move drives the robot (which sensors look where it goes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Travel {
    /// A straight forwards: the front-left and front-right sensors.
    Forward,
    /// A straight backwards: the back sensor.
    Backward,
    /// A rotation in place: nothing is in front; the body's rim sweeps no new ground.
    Turning,
}

impl Travel {
    /// The way a move from counters `from` to `mv` goes.
    pub fn of(mv: &Move, from: (i32, i32)) -> Travel {
        let ahead =
            (i64::from(mv.left) - i64::from(from.0)) + (i64::from(mv.right) - i64::from(from.1));
        match mv.kind {
            MoveKind::Rotate => Travel::Turning,
            MoveKind::Straight if ahead >= 0 => Travel::Forward,
            MoveKind::Straight => Travel::Backward,
        }
    }

    /// Indices (in `IR_SENSOR_NAMES` order) of the sensors that look where the robot goes.
    pub fn sensors(self) -> &'static [usize] {
        match self {
            Travel::Forward => &[3, 4],
            Travel::Backward => &[8],
            Travel::Turning => &[],
        }
    }
}

/// Is there an obstacle where the robot goes (`None`: a rotation, or the sensors unread)?
pub fn obstacle_in_front(
    proximity: Option<[u16; IR_SENSORS]>,
    travel: Travel,
    threshold: u16,
) -> Option<bool> {
    let p = proximity?;
    let s = travel.sensors();
    (!s.is_empty()).then(|| s.iter().any(|&i| p[i] > threshold))
}

/// What the sensors say about the way ahead, for messages.
pub(crate) fn obstacle_text(
    proximity: Option<[u16; IR_SENSORS]>,
    travel: Travel,
    threshold: u16,
) -> String {
    let Some(p) = proximity else {
        return "the proximity sensors could not be read".into();
    };
    let list = |idx: &[usize]| {
        idx.iter()
            .map(|&i| format!("{} {}", IR_SENSOR_NAMES[i], p[i]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // The nine horizontal sensors (the last two look at the floor).
    let (near, value) = (0..9).map(|i| (i, p[i])).max_by_key(|&(_, v)| v).unwrap_or((0, 0));
    // Never more certain than the readings: a stall with no sensor above the threshold may be a
    // wall the sensors do not see (beside the body, below them) as well as a blocked wheel.
    let beside = || {
        if value > threshold {
            format!("; {} reads {value}: an obstacle at that side", IR_SENSOR_NAMES[near])
        } else {
            format!(
                "; no sensor sees anything close (the strongest is {} {value}): cannot tell what stops it (an obstacle out of the sensors' sight, or a blocked wheel)",
                IR_SENSOR_NAMES[near]
            )
        }
    };
    match obstacle_in_front(proximity, travel, threshold) {
        Some(true) => format!("obstacle in front ({} of 1023)", list(travel.sensors())),
        Some(false) => format!("nothing seen in front ({}){}", list(travel.sensors()), beside()),
        None => format!("stalled turning in place{}", beside()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Readings with sensor `i` at `v` and every other one at 40 (the floor of a clear room).
    fn reads(at: &[(usize, u16)]) -> Option<[u16; IR_SENSORS]> {
        let mut p = [40; IR_SENSORS];
        for &(i, v) in at {
            p[i] = v;
        }
        Some(p)
    }

    #[test]
    fn a_stall_nothing_sees_is_not_blamed_on_a_wheel() {
        // Nothing above the threshold: the readings cannot tell a wall out of the sensors'
        // sight from a blocked wheel, and the message says so rather than guess.
        for travel in [Travel::Forward, Travel::Backward, Travel::Turning] {
            let t = obstacle_text(reads(&[(1, 300)]), travel, OBSTACLE_THRESHOLD);
            assert!(t.contains("cannot tell what stops it"), "{t}");
            assert!(!t.contains("a blocked wheel?"), "{t}");
            assert!(t.contains("left 90 300"), "{t}");
        }
    }

    #[test]
    fn what_the_sensors_see_is_said_where_they_see_it() {
        let t = obstacle_text(reads(&[(3, 900)]), Travel::Forward, OBSTACLE_THRESHOLD);
        assert!(t.starts_with("obstacle in front"), "{t}");
        // Clear in front, close at a side: that side, and no "cannot tell".
        let t = obstacle_text(reads(&[(1, 800)]), Travel::Forward, OBSTACLE_THRESHOLD);
        assert!(t.starts_with("nothing seen in front"), "{t}");
        assert!(t.contains("left 90 reads 800: an obstacle at that side"), "{t}");
        assert!(!t.contains("cannot tell"), "{t}");
        let t = obstacle_text(reads(&[(1, 800)]), Travel::Turning, OBSTACLE_THRESHOLD);
        assert!(t.contains("stalled turning in place; left 90 reads 800"), "{t}");
        let t = obstacle_text(None, Travel::Forward, OBSTACLE_THRESHOLD);
        assert_eq!(t, "the proximity sensors could not be read");
    }
}
