//! The errors of the `isoc` commands, and the one exit-code scheme of every subcommand
//! (docs/reference.md, "Exit codes"): 0 done, [`EXIT_FAILURE`] when the work failed,
//! [`EXIT_INPUT`] for bad arguments or input (clap's own usage errors exit 2 too), and
//! `128 +` the signal's number when Ctrl-C, SIGTERM or SIGHUP stopped the robot
//! ([`crate::cmd::stop_signals::exit_code`]: 130, 143, 129, the shell's convention).

use std::path::PathBuf;

use isoc_core::plan::PlanError;

use crate::maps::MapError;
use crate::planfile::PlanIoError;
use isoc_files::safe_write::WriteError;

/// Exit code for usage and input errors: bad arguments, an unreadable or unsuitable map, plan,
/// journal or measurement, a plan refused before the robot moves.
pub const EXIT_INPUT: u8 = 2;
/// Exit code for a failure of the work itself: the planner, an output file, the robot or its
/// link (the robot was stopped), a lost localisation.
pub const EXIT_FAILURE: u8 = 1;

/// An error a subcommand ends with: its message (`Display`) and its exit code in the scheme
/// above.
pub trait CommandError: std::fmt::Display {
    /// The process exit code: [`EXIT_INPUT`], [`EXIT_FAILURE`] or `128 +` a signal's number.
    fn exit_code(&self) -> u8;
}

/// The process exit code of a subcommand's result, printing its error (`error: ...` on stderr).
pub fn finish<E: CommandError>(result: Result<(), E>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprint_line(&format!("error: {e}"));
            std::process::ExitCode::from(e.exit_code())
        }
    }
}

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

impl CommandError for Error {
    /// [`EXIT_INPUT`] for input errors, [`EXIT_FAILURE`] otherwise.
    fn exit_code(&self) -> u8 {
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
