//! What the compiler produces: [`Move`]s (one absolute wheel target each), the figures of a
//! compiled mission ([`MissionStats`]) and why a plan cannot be compiled ([`CompileError`]).

use core::fmt;

use crate::text::Command;

use super::{DriveConfig, Pose, TargetCommand};

/// Whether a move turns in place or drives straight.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MoveKind {
    /// In-place rotation (the two wheels move by opposite amounts, ±1 pulse).
    #[default]
    Rotate,
    /// Straight line (both wheels move by the same amount).
    Straight,
}

/// One compiled move: absolute wheel targets, sent as one `F` (or `P`) command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Move {
    /// Left wheel absolute target, counts.
    pub left: i32,
    /// Right wheel absolute target, counts.
    pub right: i32,
    /// Rotation or straight.
    pub kind: MoveKind,
    /// The exact planned pose after the move: the plan's corner (for a rotation: the corner it
    /// turns at) and the plan's heading of the next leg.
    pub pose_after: Pose,
    /// The pose reached by dead reckoning of the integer targets ([`odometry_step`](super::odometry_step)) — what an
    /// ideal robot reaches.
    pub pose_counts: Pose,
}

impl Move {
    /// An all-zero move, to initialise output buffers.
    pub const ZERO: Move = Move {
        left: 0,
        right: 0,
        kind: MoveKind::Rotate,
        pose_after: Pose::new(0.0, 0.0, 0.0),
        pose_counts: Pose::new(0.0, 0.0, 0.0),
    };

    /// The command that executes this move (`F` or `P`, per `cfg.target`).
    pub fn command(&self, cfg: &DriveConfig) -> Command {
        match cfg.target {
            TargetCommand::Profiled => Command::MoveTo { left: self.left, right: self.right },
            TargetCommand::Direct => Command::MoveToDirect { left: self.left, right: self.right },
        }
    }

    /// Position error of the move's integer targets against the plan, mm.
    pub fn rounding_error_mm(&self) -> f64 {
        self.pose_counts.distance_mm(&self.pose_after)
    }
}

/// Compilation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompileError {
    /// A [`DriveConfig`] constant is non-finite, zero or negative.
    InvalidConfig,
    /// Waypoint `index` (or the start heading, `usize::MAX`) is NaN or infinite.
    NonFinite {
        /// Index of the offending waypoint.
        index: usize,
    },
    /// Move number `move_index` would need a counter beyond the `i32` range.
    CounterOverflow {
        /// Index of the move that overflows.
        move_index: usize,
    },
    /// The output buffer holds fewer moves than the plan needs.
    OutputFull {
        /// Capacity of the buffer.
        capacity: usize,
    },
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CompileError::InvalidConfig => f.write_str("invalid drive configuration"),
            CompileError::NonFinite { index } => write!(f, "waypoint {index} is not finite"),
            CompileError::CounterOverflow { move_index } => {
                write!(f, "move {move_index} overflows the 32-bit position counters")
            }
            CompileError::OutputFull { capacity } => {
                write!(f, "output buffer of {capacity} moves is too small")
            }
        }
    }
}

/// Size, duration and accuracy of a compiled mission.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionStats {
    /// Waypoints given.
    pub waypoints_in: usize,
    /// Corners kept after dropping repeats and merging collinear waypoints.
    pub corners: usize,
    /// Moves (= position commands).
    pub moves: usize,
    /// Of which rotations.
    pub rotations: usize,
    /// Of which straights.
    pub straights: usize,
    /// Commands on the wire: the [`DriveConfig::prelude`] plus one per move.
    pub commands: usize,
    /// Bytes of those commands on the wire (terminators included).
    pub wire_bytes: usize,
    /// Bytes of the robot's acknowledgements ([`ACK_LEN`](super::ACK_LEN) per command).
    pub reply_bytes: usize,
    /// Time the bytes take on a [`LINK_BAUD`](super::LINK_BAUD) link (requests + replies), s.
    pub link_time_s: f64,
    /// Estimated motion time: trapezoidal profile per move plus the per-move overhead, s.
    pub est_duration_s: f64,
    /// Straight distance driven, mm.
    pub path_length_mm: f64,
    /// Sum of |rotation|, rad.
    pub total_rotation_rad: f64,
    /// Largest distance between the pose reached with the integer counts and the planned pose
    /// over all moves, mm.
    pub max_rounding_error_mm: f64,
    /// Largest heading error of the same, rad.
    pub max_heading_error_rad: f64,
    /// Final absolute counter targets `(left, right)`.
    pub final_counts: (i32, i32),
    /// The heading the robot must have at the start (counters `(0, 0)`), rad.
    pub start_heading_rad: f64,
}

/// A final straight longer than this many wheel bases gets a last re-aim one wheel base before
/// its end (the end error of a straight grows with its length; see the module notes).
pub const FINAL_APPROACH_BASES: f64 = 2.0;
