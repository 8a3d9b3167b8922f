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
    match obstacle_in_front(proximity, travel, threshold) {
        Some(true) => format!("obstacle in front ({} of 1023)", list(travel.sensors())),
        Some(false) => format!(
            "no obstacle in front ({}; the strongest reading is {} {}): a blocked wheel?",
            list(travel.sensors()),
            IR_SENSOR_NAMES[near],
            value
        ),
        None => format!(
            "stalled turning in place; the strongest proximity reading is {} {}{}",
            IR_SENSOR_NAMES[near],
            value,
            if value > threshold { " (an obstacle at that side)" } else { " (nothing close)" }
        ),
    }
}
