//! What the runner tells its caller: [`Event`]s, and the [`Observer`] that hears them with every
//! reading and confirmed move, and answers with a [`Flow`].

use std::fmt;

use khepera_protocol::motion::Move;

use super::track::{Found, RESUME_LOOKAHEAD};

/// Something worth telling the user.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The robot answered `B`.
    Connected {
        /// Firmware version.
        version: u16,
        /// Firmware revision.
        revision: u16,
    },
    /// A resumed mission found the robot (the moves before `next` were confirmed before).
    Resumed {
        /// The first move the journal does not confirm.
        next: usize,
        /// Counters read.
        read: (i32, i32),
        /// Where that puts the robot (a reset: re-based to the journal's last confirmed move).
        found: Found,
    },
    /// A reset was detected during move `index`; the counters were set to `counts`.
    Rebased {
        /// Move in progress.
        index: usize,
        /// The reading that gave the reset away.
        read: (i32, i32),
        /// Counters set.
        counts: (i32, i32),
        /// What the robot may have driven unseen before the reset (within the allowance).
        bound: super::ResetBound,
    },
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Event::Connected { version, revision } => {
                write!(f, "Khepera III firmware {version}.{revision}")
            }
            // Move numbers for people count from 1 (move `i` of the runner is move `i + 1`).
            Event::Resumed { next, read, found } => {
                let (l, r) = read;
                let done = |upto: usize| match upto.cmp(next) {
                    std::cmp::Ordering::Less => String::new(),
                    std::cmp::Ordering::Equal => {
                        format!("; move {} recorded as done by its counters", next + 1)
                    }
                    std::cmp::Ordering::Greater => format!(
                        "; moves {} to {} recorded as done by its counters",
                        next + 1,
                        upto + 1
                    ),
                };
                match *found {
                    Found::AtEnd(None) => {
                        write!(f, "robot found at the start (counters ({l}, {r})): resuming at move 1")
                    }
                    Found::AtEnd(Some(j)) => write!(
                        f,
                        "robot found at the end of move {} (counters ({l}, {r})){}: resuming at move {}",
                        j + 1,
                        done(j),
                        j + 2
                    ),
                    Found::InMove(j) => write!(
                        f,
                        "robot found in move {} (counters ({l}, {r})), interrupted: driving it on from where it is{}",
                        j + 1,
                        j.checked_sub(1).map(done).unwrap_or_default()
                    ),
                    Found::Reset => write!(
                        f,
                        "robot counters ({l}, {r}) lie on the way of none of moves {} to {}: a reset; re-based to the journal's last confirmed move, resuming at move {}",
                        next + 1,
                        next + RESUME_LOOKAHEAD,
                        next + 1
                    ),
                }
            }
            Event::Rebased { index, read, counts, bound } => write!(
                f,
                "robot reset detected during move {} (counters read ({}, {})): counters re-based to ({}, {}), move re-sent; out of sight {:.0} ms, it may be up to {:.1} mm off the path from here on",
                index + 1,
                read.0,
                read.1,
                counts.0,
                counts.1,
                bound.unseen.as_secs_f64() * 1000.0,
                bound.deviation_mm
            ),
        }
    }
}

/// What the runner does after a confirmed move.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Flow {
    /// Go on with the next move.
    #[default]
    Continue,
    /// Leave at once without stopping the robot, as a killed sender would (for tests of crash
    /// recovery); with `send_next`, after sending the next move's command. The mission ends
    /// with [`RobotError::Interrupted`].
    Abandon {
        /// Send the next move's command first (the robot drives it on its own).
        send_next: bool,
    },
}

/// Hears of readings, confirmed moves and events.
pub trait Observer {
    /// Move `index` reached its targets. An error stops the mission (the journal could not
    /// record it); [`Flow::Abandon`] leaves it.
    fn confirmed(&mut self, index: usize, mv: &Move) -> Result<Flow, String>;
    /// Move `index`'s command is about to be sent for the first time: from now on the robot may
    /// move.
    fn sending(&mut self, _index: usize, _mv: &Move) {}
    /// A plausible position reading while move `index` runs (its counters, as read): every pose
    /// the robot passed through, for a localiser.
    fn reading(&mut self, _index: usize, _counts: (i32, i32)) {}
    /// Something happened.
    fn event(&mut self, _e: &Event) {}
}

impl Observer for () {
    fn confirmed(&mut self, _index: usize, _mv: &Move) -> Result<Flow, String> {
        Ok(Flow::Continue)
    }
}
