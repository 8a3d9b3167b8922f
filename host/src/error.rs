//! The errors of the `isoc` commands, with their exit codes.

use std::path::PathBuf;

use isoc_core::plan::PlanError;

use crate::maps::MapError;
use crate::outputs::safe_write::WriteError;
use crate::planfile::PlanIoError;

/// Exit code for usage and input errors (bad arguments, unreadable or unsuitable maps).
pub const EXIT_INPUT: i32 = 2;
/// Exit code for planning failures and output errors.
pub const EXIT_FAILURE: i32 = 1;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The map could not be loaded.
    #[error(transparent)]
    Map(#[from] MapError),
    /// A bad combination of arguments or an unsuitable input.
    #[error("{0}")]
    Usage(String),
    /// The planner refused or failed.
    #[error("cannot plan on '{map}': {error}{context}")]
    Plan {
        /// The map file.
        map: String,
        /// The planner's error.
        error: PlanError,
        /// Extra context, e.g. " (start 10, 20)".
        context: String,
    },
    /// The independent checker found the path too close to an obstacle.
    #[error(
        "the path on '{map}' fails the independent check: {violations} samples closer than allowed to an obstacle (min clearance {min_clearance_px:.2} px)"
    )]
    CheckFailed {
        /// The map file.
        map: String,
        /// Samples in violation.
        violations: usize,
        /// Smallest clearance found.
        min_clearance_px: f64,
    },
    /// A plan file could not be read or written.
    #[error(transparent)]
    PlanFile(#[from] PlanIoError),
    /// An output file could not be written.
    #[error("cannot write '{path}': {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Outputs could not be written (all or none: the message says which were).
    #[error(transparent)]
    Output(#[from] WriteError),
}

/// `true` for planner errors caused by the input (the map, the robot, the start) rather than by
/// the planner.
pub fn is_input_error(e: &PlanError) -> bool {
    matches!(
        e,
        PlanError::InvalidRobotWidth
            | PlanError::RobotWiderThanMap
            | PlanError::EmptyMap
            | PlanError::MapTooLarge { .. }
            | PlanError::NoRoomForRobot
            | PlanError::StartOutsideMap
            | PlanError::StartInObstacle
            | PlanError::StartTooCloseToObstacle
            | PlanError::RobotTooLarge { .. }
            | PlanError::DefaultStartNotClear { .. }
    )
}

impl Error {
    /// The process exit code: [`EXIT_INPUT`] for input errors, [`EXIT_FAILURE`] otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Map(_) | Error::Usage(_) => EXIT_INPUT,
            Error::Plan { error, .. } if is_input_error(error) => EXIT_INPUT,
            Error::Plan { .. }
            | Error::CheckFailed { .. }
            | Error::Write { .. }
            | Error::Output(_) => EXIT_FAILURE,
            Error::PlanFile(PlanIoError::Io { action: "write", .. }) => EXIT_FAILURE,
            Error::PlanFile(_) => EXIT_INPUT,
        }
    }
}

/// Writes `line` and a newline to stderr, ignoring failures (a closed stderr is no reason to
/// panic, which `eprintln!` would).
pub fn eprint_line(line: &str) {
    use std::io::Write as _;
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(line.as_bytes());
    let _ = err.write_all(b"\n");
}
