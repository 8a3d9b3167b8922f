//! khepera-onboard: the firmware of the `Q` extension, `no_std` and allocation-free, linked by
//! the simulated robot (`khepera-sim`) and by the Cortex-M image that serves it on a UART
//! (`embedded/`, under QEMU).
//!
//! Compact frames (`khepera_protocol::frame`) carry a compiled mission, or an occupancy map that
//! the robot plans on board with `isoc-core` ([`planner`]); the robot then drives the moves
//! itself, as the host would (`I,l0,l0`, `J`, then `F`/`P` to each target in turn: [`OnBoard::start`]
//! and [`OnBoard::step`] over the robot's [`Base`]). A committed mission starts at once; a
//! committed map is planned and the plan held: a host reads it back as a mission transfer
//! ([`Body::PlanRead`], answered by a frame reply), so it holds, CRC-checked, the very moves the
//! robot would drive, checks them against the map, and only then says [`Body::PlanDrive`].
//!
//! A stock Khepera III answers `$` to `Q`; so does a firmware without on-board memory. With
//! memory, `Q` answers `q,version,1` and frames are answered as `protocol/FORMAT.md` specifies.
//!
//! All memory is the caller's ([`OnBoardMemory`]): on a controller, `static` buffers; in a std
//! shell, [`OnBoardBuffers`]. Nothing allocates.
//!
//! While a mission runs, every text command still works (`R`, `E`, `N`, ...); a motion command
//! (`A`, `D`, `F`, `L`, `M`, `P`), an `Abort` frame or a new header stops it (the firmware calls
//! [`OnBoard::abort`]).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use khepera_protocol::frame::{
    parse_q_line, Body, Envelope, FrameStatus, PlanDrive, QReply, QRequest, Receiver, WireMove,
    FORMAT_VERSION,
};
use khepera_protocol::motion::DriveConfig;

mod readback;

/// Largest map side accepted on board, cells (640 x 640 = 51 200 bytes = 256 chunks).
pub const MAX_MAP_SIDE: usize = 640;
/// Bytes of the largest packed map.
pub const MAX_MAP_BYTES: usize = MAX_MAP_SIDE * MAX_MAP_SIDE / 8;
/// Largest mission (received or planned on board), moves.
pub const MAX_MOVES: usize = 16_384;

/// The caller's memory for the `Q` extension.
#[derive(Debug)]
pub struct OnBoardMemory<'a> {
    /// Packed map of a map transfer (at least `ceil(w * h / 8)` bytes of the largest map).
    pub map_bits: &'a mut [u8],
    /// Moves of a mission transfer.
    pub mission_moves: &'a mut [WireMove],
    /// Moves of a mission planned on board.
    pub plan_moves: &'a mut [WireMove],
    /// The planner's memory; `None`: map transfers are received but not planned.
    #[cfg(feature = "planner")]
    pub planner: Option<planner::PlannerMemory<'a>>,
}

/// What the on-board executor did (reported to the [`crate::Probe`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnBoardEvent {
    /// A committed mission transfer started executing.
    MissionStarted {
        /// Moves in the mission.
        moves: usize,
    },
    /// A committed map was planned on board; the plan is held until [`Body::PlanDrive`].
    Planned {
        /// Waypoints of the plan.
        waypoints: usize,
        /// Moves compiled from them.
        moves: usize,
    },
    /// The on-board plan started executing ([`Body::PlanDrive`]).
    PlanStarted {
        /// Waypoints of the plan.
        waypoints: usize,
        /// Moves compiled from them.
        moves: usize,
    },
    /// A committed map could not be planned (the robot does not move).
    PlanFailed(PlanFailure),
    /// The last move was reached.
    Finished {
        /// Moves executed.
        moves: usize,
    },
    /// Stopped before the end (a motion command, an `Abort`, a new transfer, a reset).
    Aborted {
        /// Moves completed.
        done: usize,
    },
}

/// Why on-board planning failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanFailure {
    /// This build has no on-board planner.
    Unavailable,
    /// The map or the plan does not fit the robot's buffers.
    TooLarge,
    /// The planner rejected the map (no free space, robot wider than the map, ...).
    Rejected,
    /// The motion compiler rejected the plan.
    Compile,
}

/// Where the moves being executed come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    Mission,
    Plan,
}

/// A mission being driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Execution {
    source: Source,
    /// Index of the move being driven.
    current: usize,
    /// Number of moves.
    total: usize,
    /// `F` (true) or `P`.
    profiled: bool,
}

/// A mission committed by a frame, to be started by the firmware ([`OnBoard::start`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// The `J` profile to set first (a mission transfer's), or `None`: the robot's current one.
    profile: Option<(i32, i32)>,
    /// What started.
    event: OnBoardEvent,
}

/// The wheels the executor drives: the robot's motor controllers (the simulated drive model in
/// `khepera-sim`, a stand-in on the Cortex-M image). The text commands of the same names do
/// the same.
pub trait Base {
    /// Stop both motors where they are (`D,l0,l0` without a speed).
    fn halt(&mut self);
    /// Set the position counters (`I`).
    fn set_counters(&mut self, left: i32, right: i32);
    /// Set the trapezoidal profile (`J`).
    fn set_profile(&mut self, max_speed: i32, acc: i32);
    /// Drive both wheels to absolute counts: with the profile (`F`) or directly (`P`).
    fn move_to(&mut self, left: i32, right: i32, profiled: bool);
    /// `true` when both wheels have reached their targets and stand.
    fn is_idle(&self) -> bool;
}

/// The answer to a `Q` line.
// No allocator to box into: the ~230-byte frame is returned by value on purpose.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// `q,version,..` or `q,<status>[,<seq>]` ([`khepera_protocol::frame::encode_q_reply`]).
    Status(QReply),
    /// `q,frame,<hex>`: a frame of the plan read-back
    /// ([`khepera_protocol::frame::encode_q_frame_reply`]).
    Frame(Envelope),
}

/// State of the `Q` extension.
#[derive(Debug)]
pub struct OnBoard<'a> {
    receiver: Receiver<'a>,
    plan_moves: &'a mut [WireMove],
    plan_len: usize,
    /// Waypoints of the last on-board plan.
    plan_waypoints: usize,
    /// What the last on-board plan's read-back header says (`None`: no plan).
    plan_header: Option<khepera_protocol::frame::MissionHeader>,
    exec: Option<Execution>,
    #[cfg(feature = "planner")]
    planner: Option<planner::PlannerMemory<'a>>,
}

impl<'a> OnBoard<'a> {
    /// The extension over caller memory.
    pub fn new(mem: OnBoardMemory<'a>) -> Self {
        Self {
            receiver: Receiver::new(mem.map_bits, mem.mission_moves),
            plan_moves: mem.plan_moves,
            plan_len: 0,
            plan_waypoints: 0,
            plan_header: None,
            exec: None,
            #[cfg(feature = "planner")]
            planner: mem.planner,
        }
    }

    /// The mission in progress: `(move being driven, number of moves)`.
    pub fn progress(&self) -> Option<(usize, usize)> {
        self.exec.map(|e| (e.current, e.total))
    }

    /// `true` while a mission runs.
    pub fn is_running(&self) -> bool {
        self.exec.is_some()
    }

    /// The moves of the last on-board plan.
    pub fn plan_moves(&self) -> &[WireMove] {
        &self.plan_moves[..self.plan_len]
    }

    /// The move `i` of the running mission.
    fn target(&self, exec: &Execution, i: usize) -> Option<WireMove> {
        match exec.source {
            Source::Mission => self.receiver.mission.mission().and_then(|(_, m)| m.get(i).copied()),
            Source::Plan => self.plan_moves[..self.plan_len].get(i).copied(),
        }
    }

    /// Begin driving a committed mission: `I,l0,l0`, the `J` profile, the first target.
    /// Returns the events to report (started, and finished at once for an empty mission).
    pub fn start(
        &mut self,
        start: Start,
        base: &mut impl Base,
    ) -> (OnBoardEvent, Option<OnBoardEvent>) {
        base.halt();
        base.set_counters(0, 0);
        if let Some((max_speed, acc)) = start.profile {
            base.set_profile(max_speed, acc);
        }
        (start.event, self.next_target(base))
    }

    /// Command the current move's target, or finish the mission.
    fn next_target(&mut self, base: &mut impl Base) -> Option<OnBoardEvent> {
        let exec = self.exec?;
        match self.target(&exec, exec.current) {
            Some(m) => {
                base.move_to(m.left, m.right, exec.profiled);
                None
            }
            None => {
                self.exec = None;
                Some(OnBoardEvent::Finished { moves: exec.total })
            }
        }
    }

    /// Between control steps: when the current target is reached, go on to the next one.
    /// Returns [`OnBoardEvent::Finished`] after the last.
    pub fn step(&mut self, base: &mut impl Base) -> Option<OnBoardEvent> {
        if !base.is_idle() {
            return None;
        }
        let exec = self.exec.as_mut()?;
        exec.current += 1;
        self.next_target(base)
    }

    /// Handle one `Q` line. Returns the answer and, when a transfer was committed for the first
    /// time, what to start ([`Self::start`]), and an event to report.
    pub fn handle_line(
        &mut self,
        line: &[u8],
        drive: &DriveConfig,
    ) -> (Answer, Option<Start>, Option<OnBoardEvent>) {
        let env = match parse_q_line(line) {
            Ok(QRequest::Probe) => {
                return (Answer::Status(QReply::Version(FORMAT_VERSION)), None, None)
            }
            Ok(QRequest::Frame(env)) => env,
            Err(e) => return (Answer::Status(QReply::from_error(e)), None, None),
        };
        if let Body::PlanRead(r) = &env.body {
            let answer = match &self.plan_header {
                None => Answer::Status(QReply::Status {
                    status: FrameStatus::Order,
                    seq: Some(env.seq),
                }),
                Some(h) => match readback::frame(h, self.plan_moves(), r.index) {
                    Some(body) => Answer::Frame(Envelope::new(env.seq, body)),
                    None => Answer::Status(QReply::Status {
                        status: FrameStatus::Mismatch,
                        seq: Some(env.seq),
                    }),
                },
            };
            return (answer, None, None);
        }
        if let Body::PlanDrive(d) = &env.body {
            let (status, start) = self.drive_plan(d);
            return (Answer::Status(QReply::Status { status, seq: Some(env.seq) }), start, None);
        }
        let (reply, start, event) = self.handle_frame(&env, drive);
        (Answer::Status(reply), start, event)
    }

    fn handle_frame(
        &mut self,
        env: &Envelope,
        drive: &DriveConfig,
    ) -> (QReply, Option<Start>, Option<OnBoardEvent>) {
        let mission_was_committed = self.receiver.mission.mission().is_some();
        let map_was_committed = self.receiver.map.map().is_some();
        // Anything that replaces a transfer stops a mission that drives from it.
        let stops = match &env.body {
            Body::Abort => self.exec.is_some(),
            Body::MissionHeader(_) => self.exec.is_some_and(|e| e.source == Source::Mission),
            Body::MapHeader(_) => self.exec.is_some_and(|e| e.source == Source::Plan),
            _ => false,
        };
        let aborted = if stops { self.abort() } else { None };
        let reply = self.receiver.accept(env);
        let QReply::Status { status: FrameStatus::Done, seq } = reply else {
            return (reply, None, aborted);
        };
        match &env.body {
            Body::MissionEnd(_) if !mission_was_committed => {
                let (header, moves) = self.receiver.mission.mission().expect("committed");
                let profiled = header.target == 0;
                let profile = profiled.then_some((header.max_speed, header.acc));
                let total = moves.len();
                let aborted = self.abort().or(aborted);
                self.exec =
                    Some(Execution { source: Source::Mission, current: 0, total, profiled });
                let start = Start { profile, event: OnBoardEvent::MissionStarted { moves: total } };
                (reply, Some(start), aborted)
            }
            Body::MapEnd(_) if !map_was_committed => {
                let aborted = self.abort().or(aborted);
                match self.plan(drive) {
                    // Held: the host reads it back and checks it before `PlanDrive`.
                    Ok((waypoints, moves)) => {
                        (reply, None, aborted.or(Some(OnBoardEvent::Planned { waypoints, moves })))
                    }
                    Err(f) => {
                        let status = match f {
                            PlanFailure::TooLarge => FrameStatus::Full,
                            _ => FrameStatus::Malformed,
                        };
                        (QReply::Status { status, seq }, None, Some(OnBoardEvent::PlanFailed(f)))
                    }
                }
            }
            _ => (reply, None, aborted),
        }
    }

    /// `PlanDrive`: start driving the held plan of that map (a repeat while it runs, after a
    /// lost reply, is `ok` without a restart); `order` without one.
    fn drive_plan(&mut self, d: &PlanDrive) -> (FrameStatus, Option<Start>) {
        let Some(h) = self.plan_header.filter(|h| h.mission_id == d.map_id) else {
            return (FrameStatus::Order, None);
        };
        if self.exec.is_some_and(|e| e.source == Source::Plan) {
            return (FrameStatus::Ok, None);
        }
        let profiled = h.target == 0;
        let total = self.plan_len;
        self.exec = Some(Execution { source: Source::Plan, current: 0, total, profiled });
        let start = Start {
            profile: profiled.then_some((h.max_speed, h.acc)),
            event: OnBoardEvent::PlanStarted { waypoints: self.plan_waypoints, moves: total },
        };
        (FrameStatus::Ok, Some(start))
    }

    /// Plan the committed map: `(waypoints, moves)`.
    #[cfg(not(feature = "planner"))]
    fn plan(&mut self, _drive: &DriveConfig) -> Result<(usize, usize), PlanFailure> {
        self.plan_len = 0;
        self.plan_header = None;
        Err(PlanFailure::Unavailable)
    }

    /// Plan the committed map: `(waypoints, moves)`.
    #[cfg(feature = "planner")]
    fn plan(&mut self, drive: &DriveConfig) -> Result<(usize, usize), PlanFailure> {
        self.plan_len = 0;
        self.plan_header = None;
        let Some(mem) = self.planner.as_mut() else {
            return Err(PlanFailure::Unavailable);
        };
        let (header, bits) = self.receiver.map.map().ok_or(PlanFailure::Rejected)?;
        let (waypoints, moves) =
            planner::plan_and_compile(header, bits, mem, drive, self.plan_moves)?;
        self.plan_len = moves;
        self.plan_waypoints = waypoints;
        self.plan_header = Some(readback::header(header, drive, &self.plan_moves[..moves]));
        Ok((waypoints, moves))
    }

    /// Stop the running mission, if any (a motion command, a reset, a collision).
    pub fn abort(&mut self) -> Option<OnBoardEvent> {
        self.exec.take().map(|e| OnBoardEvent::Aborted { done: e.current })
    }
}

#[cfg(feature = "planner")]
pub mod planner;

#[cfg(feature = "std")]
pub use owned::OnBoardBuffers;

#[cfg(feature = "std")]
mod owned {
    extern crate std;
    use super::*;
    use std::vec;
    use std::vec::Vec;

    /// Heap-allocated [`OnBoardMemory`] for the std shell, sized by the constants of this module.
    #[derive(Debug)]
    pub struct OnBoardBuffers {
        map_bits: Vec<u8>,
        mission_moves: Vec<WireMove>,
        plan_moves: Vec<WireMove>,
        #[cfg(feature = "planner")]
        planner: super::planner::PlannerBuffers,
    }

    impl Default for OnBoardBuffers {
        fn default() -> Self {
            Self::new()
        }
    }

    impl OnBoardBuffers {
        /// Buffers for maps up to [`MAX_MAP_SIDE`]² and missions up to [`MAX_MOVES`] moves.
        pub fn new() -> Self {
            Self {
                map_bits: vec![0; MAX_MAP_BYTES],
                mission_moves: vec![WireMove::default(); MAX_MOVES],
                plan_moves: vec![WireMove::default(); MAX_MOVES],
                #[cfg(feature = "planner")]
                planner: super::planner::PlannerBuffers::new(),
            }
        }

        /// The planner's buffers (to read back what the robot planned).
        #[cfg(feature = "planner")]
        pub fn planner(&self) -> &super::planner::PlannerBuffers {
            &self.planner
        }

        /// The borrowed view the firmware takes.
        pub fn memory(&mut self) -> OnBoardMemory<'_> {
            OnBoardMemory {
                map_bits: &mut self.map_bits,
                mission_moves: &mut self.mission_moves,
                plan_moves: &mut self.plan_moves,
                #[cfg(feature = "planner")]
                planner: Some(self.planner.memory()),
            }
        }
    }
}
