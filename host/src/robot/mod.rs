//! Driving a Khepera III over its serial text protocol, in three layers:
//!
//! - [`link`]: a request/reply [`Link`] over any `Read + Write` byte port (timeouts, re-sends,
//!   line noise), with [`DevicePort`] ([`port`]) between it and a real serial device;
//! - [`track`]: what the position readings of one move mean (a sans-IO state machine: on the
//!   way, at the target, confirmed, reset, stalled);
//! - [`mission`]: the runner that streams a compiled mission one position move at a time
//!   ([`run_mission`], or move by move with a [`Driver`]), telling an [`Observer`]
//!   ([`observer`]); a stalled move says what its sensors see ([`obstacle`]); [`replan`]
//!   compiles the rest of a plan from a corrected pose (for a localiser); [`reset_bound`] says
//!   what a reset mid-move may have hidden.
//!
//! Time comes from a [`Clock`] ([`clock`]), so tests run all of it on a simulated clock.
//!
//! Beside the layers: the drive constants of the firmware the robot reports
//! ([`drive_constants`]), the pre-flight checks that a plan suits the robot ([`preflight`]), the
//! mission journal of `isoc send --journal` ([`journal`]), and the UMBmark calibration of its
//! odometry ([`umbmark`]).

pub mod clock;
pub mod drive_constants;
pub mod journal;
pub mod link;
pub mod mission;
pub mod observer;
pub mod obstacle;
pub mod port;
pub mod preflight;
pub mod replan;
pub mod reset_bound;
#[cfg(test)]
pub(crate) mod toy;
pub mod track;
pub mod umbmark;

pub use clock::{Clock, SystemClock};
pub use link::{command_text, Link, LinkConfig, LinkError, LinkStats};
pub use mission::{run_mission, Driver, MissionConfig, MissionReport, ResumePoint, RobotError};
pub use observer::{Event, Flow, Observer};
pub use obstacle::{obstacle_in_front, Travel, OBSTACLE_THRESHOLD};
pub use port::DevicePort;
pub use replan::compile_from;
pub use reset_bound::ResetBound;
pub use track::{Found, RESUME_LOOKAHEAD};
