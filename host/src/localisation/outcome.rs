//! What a localized mission tells and returns: its stops (for an observer), its report, why
//! it stopped, and whether it keeps a journal.

use khepera_protocol::motion::MoveKind;

use super::guard::{Blocker, GuardError};
use super::journal::{LocalizedJournal, LocalizedJournalError, ResumeState};
use super::{Estimate, LocalizeError, Readings};
use crate::robot::{LinkError, RobotError};

/// One stop of the robot, for an observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// The corner being driven to.
    pub corner: usize,
    /// The move just driven.
    pub kind: MoveKind,
    /// The counters the robot stands at.
    pub counts: (i32, i32),
    /// The estimate after the readings.
    pub estimate: Estimate,
    /// Time spent reading the sensors at this stop, s.
    pub sensing_s: f64,
    /// The readings.
    pub readings: Readings,
    /// What the guard stopped the straight before this stop for, and the travel it still had
    /// to go, mm (`None`: no straight, or it reached its targets).
    pub guarded: Option<(Blocker, f64)>,
}

/// Hears of every stop (tests compare the estimate with the simulator's truth).
pub trait StopObserver {
    /// The robot stopped and was localized.
    fn stop(&mut self, _s: &Stop) {}
}

impl StopObserver for () {}

/// What a localized mission did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalizedReport {
    /// Corners of the merged plan.
    pub corners: usize,
    /// Moves driven.
    pub moves: usize,
    /// Of which rotations.
    pub rotations: usize,
    /// Stops with sensor readings.
    pub stops: usize,
    /// Time spent reading sensors, s.
    pub sensing_s: f64,
    /// Request lines of the sensor readings.
    pub sensing_lines: u64,
    /// Bytes of the sensor readings (requests and replies).
    pub sensing_bytes: u64,
    /// Whole mission time, s.
    pub elapsed_s: f64,
    /// The last estimate.
    pub last: Option<Estimate>,
    /// Largest position spread of the estimate over the mission, mm.
    pub max_spread_mm: f64,
    /// Straights the guard stopped (the IR sensors saw something within their travel).
    pub guard_stops: usize,
    /// Corners counted reached as near as the sensors allowed (a wall within the margin).
    pub near_corners: usize,
    /// Pixels marked in the working map (obstacles the sensors saw and the map lacks).
    pub marked_px: usize,
    /// Ways around driven.
    pub detours: usize,
    /// Plan corners left out: no way around what the sensors saw reaches them.
    pub skipped: usize,
    /// The first of them.
    pub first_skipped: Option<usize>,
    /// How far from the plan's start the start search found the robot (mm, degrees).
    pub start_offset: (f64, f64),
    /// Steps off a wall before a turn that had no room for its drift (`mission::turn_room`).
    pub step_offs: usize,
    /// Turns off a wall before a step off it (a turn first by a small angle whose drift has
    /// room, `mission::turn_room`).
    pub turns_off: usize,
}

/// Why a localized mission stopped.
#[derive(Debug, thiserror::Error)]
pub enum LocalizedError {
    /// The robot or the link failed.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The link failed between moves.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The estimate lost confidence; the robot was stopped.
    #[error(
        "localization lost on the way to waypoint {corner} of {corners}, after {moves} moves: {error}; the robot was stopped"
    )]
    Lost {
        /// Corner index.
        corner: usize,
        /// Corners in all.
        corners: usize,
        /// Moves driven.
        moves: usize,
        /// Why.
        error: LocalizeError,
    },
    /// A corner was not reached within [`MAX_MOVES_PER_CORNER`] moves.
    #[error(
        "waypoint {corner} of {corners} not reached after {moves} moves; the robot was stopped"
    )]
    NotReached {
        /// Corner index.
        corner: usize,
        /// Corners in all.
        corners: usize,
        /// Moves tried for it.
        moves: usize,
    },
    /// A guarded straight failed.
    #[error(transparent)]
    Guard(#[from] GuardError),
    /// The IR sensors see something in the way that the corner lies beyond.
    #[error(
        "an obstacle blocks the way to waypoint {corner} of {corners} after {moves} moves: the {} IR sensor reads {} (at most {:.0} mm more travel), {ahead_mm:.0} mm short of the waypoint; the robot was stopped",
        blocker.sensor_name(), blocker.reading, blocker.travel_mm
    )]
    Blocked {
        /// Corner index.
        corner: usize,
        /// Corners in all.
        corners: usize,
        /// Moves driven.
        moves: usize,
        /// What the sensors see.
        blocker: Blocker,
        /// How far the corner lies beyond it, mm.
        ahead_mm: f64,
    },
    /// A turn in place needs room for the centre's drift that the robot cannot gain by a step
    /// along its heading (`mission::turn_room`).
    #[error(
        "no room to turn at ({:.0}, {:.0}) mm after {moves} moves: a turn there may move the body {drift_mm:.1} mm, and it is {short_mm:.1} mm short of room for that beside an obstacle; the robot was stopped",
        at.0, at.1
    )]
    NoRoomToTurn {
        /// Where the estimate stands, mm.
        at: (f64, f64),
        /// Room missing, mm.
        short_mm: f64,
        /// The turn's drift (three standard deviations), mm.
        drift_mm: f64,
        /// Moves driven.
        moves: usize,
    },
    /// The journal could not be written: the robot was stopped rather than drive unrecorded.
    #[error(transparent)]
    Journal(#[from] LocalizedJournalError),
    /// The plan cannot be driven.
    #[error("{0}")]
    Plan(String),
}

/// Whether a localized mission keeps a journal, and whether it goes on from one.
pub enum Journalling<'j> {
    /// No journal.
    Off,
    /// A new journal: the mission starts at the plan's start.
    Record(&'j mut LocalizedJournal),
    /// Go on from the journal's last stop (the robot stands where it stopped).
    Resume(&'j mut LocalizedJournal, Box<ResumeState>),
}
