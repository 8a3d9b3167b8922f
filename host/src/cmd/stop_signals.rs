//! The signals that stop the robot: Ctrl-C (`SIGINT`), a service manager stopping the program
//! (`SIGTERM`) and a closed terminal (`SIGHUP`) all brake it the same way.
//!
//! Each signal sets the mission's stop flag, which the runner checks between two polls: it
//! stops the wheels (`D,l0,l0`), the journal gets its stop note, and the program exits with
//! `128 + the signal's number` (130, 143, 129), as a shell reports a program killed by it. A
//! second Ctrl-C while the robot is being stopped leaves at once (the user insists); a repeated
//! SIGTERM or SIGHUP does not: a closed terminal may deliver SIGHUP twice (the kernel and the
//! shell), and leaving then would leave the robot driving. (A service manager that will not
//! wait sends SIGKILL.)

use std::io;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

/// The signals that stop a mission, with their names.
pub const STOP_SIGNALS: [(i32, &str); 3] =
    [(SIGINT, "SIGINT"), (SIGTERM, "SIGTERM"), (SIGHUP, "SIGHUP")];

/// The signal that stopped the mission (0: none yet); process-wide, as signals are.
static RECEIVED: AtomicUsize = AtomicUsize::new(0);

/// The stop flag, set by any of [`STOP_SIGNALS`].
#[derive(Debug)]
pub struct StopSignals {
    flag: Arc<AtomicBool>,
}

impl StopSignals {
    /// Installs the handlers. On error nothing but the handlers registered before it are in
    /// place: the caller warns that the signals will not stop the robot.
    pub fn install() -> io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        for (sig, _) in STOP_SIGNALS {
            // In this order, for each signal: a second Ctrl-C exits at once (the flag is set
            // already), the first signal records which it was and sets the flag.
            if sig == SIGINT {
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, flag.clone())?;
            }
            // (of several different signals the last names the stop and gives the exit code)
            signal_hook::flag::register_usize(sig, &RECEIVED, sig as usize)?;
            signal_hook::flag::register(sig, flag.clone())?;
        }
        Ok(Self { flag })
    }

    /// The flag the mission runner checks.
    pub fn flag(&self) -> &AtomicBool {
        &self.flag
    }
}

/// The signal received so far, if any: its number and name.
pub fn received() -> Option<(i32, &'static str)> {
    let n = RECEIVED.load(Ordering::SeqCst);
    STOP_SIGNALS.iter().copied().find(|&(sig, _)| sig as usize == n)
}

/// The exit code of a mission interrupted by a signal: `128 +` its number (130 for Ctrl-C, also
/// when the stop flag was set by other means).
pub fn exit_code() -> u8 {
    received().map_or(130, |(sig, _)| (128 + sig) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_received_is_ctrl_c() {
        // (no handler installed in this test process: nothing was received)
        assert_eq!(received(), None);
        assert_eq!(exit_code(), 130);
    }

    #[test]
    fn the_codes_are_the_shells() {
        let codes: Vec<i32> = STOP_SIGNALS.iter().map(|(s, _)| 128 + s).collect();
        assert_eq!(codes, [130, 143, 129]);
    }
}
