//! `isoc send --compact` and `isoc send --onboard`: missions the robot drives by itself, over
//! the `Q` extension of its firmware (`protocol/FORMAT.md`; `khepera-sim` and the Cortex-M
//! serve image have it, a stock Khepera III answers `$`).
//!
//! - `--compact`: the host's compiled mission is sent as CRC-protected mission frames instead
//!   of one text move at a time; the robot drives it from its start.
//! - `--onboard`: the plan's map is sent as map frames with the plan's start and robot width
//!   (widened by twice its margin: the one width the map header carries keeps the same clearance
//!   from the walls); the robot plans it with `isoc-core` and holds the plan; the host reads it
//!   back (`PlanRead`, CRC-32 checked) and checks it as it checks a plan file
//!   ([`onboard::prepare`]: the path against the map with the robot's body and margin, the margin
//!   the drive can hold) before it says `PlanDrive`.
//!
//! Either way the sender's rules stay those of a text mission: the mission is what the journal
//! records and the progress display counts, the host follows the robot's counters
//! ([`follow`]), and a stop signal, a stall or a reset is handled as in a streamed mission. A
//! `--resume` drives the rest as text moves (the robot's own mission starts from zeroed
//! counters only).

pub mod follow;
pub mod onboard;
pub mod qport;

use std::io::{Read, Write};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use khepera_protocol::frame::{Body, FrameStatus, MissionFrames, PlanDrive};
use khepera_protocol::motion::Pose;

use crate::cmd::send::{link_config, Mission, RobotPort, SendArgs, SendError};
use crate::robot::{
    run_mission, Clock, DevicePort, Link, LinkError, MissionConfig, MissionReport, Observer,
    ResumePoint, RobotError, SystemClock,
};

pub use onboard::prepare;
use qport::QPort;

/// The `mission_id` of a `--compact` mission transfer (a header resets any earlier transfer,
/// so one id serves every mission).
pub const COMPACT_MISSION_ID: u16 = 1;
/// The `map_id` of an `--onboard` map transfer.
pub const ONBOARD_MAP_ID: u16 = 1;
/// How long the robot may take to plan a committed map before it answers the map's last
/// frame (03_001, 640 x 640, plans in well under a minute on a Cortex-M4F under QEMU).
pub const PLAN_TIMEOUT: Duration = Duration::from_secs(300);

/// How the mission gets to the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// One text move at a time (`F`/`P`, polled with `R`).
    Text,
    /// A mission transfer (`--compact`).
    Compact,
    /// The robot's own plan of the map (`--onboard`).
    OnBoard,
}

impl Mode {
    /// The mode `args` ask for.
    pub fn of(args: &SendArgs) -> Mode {
        match (args.compact, args.onboard) {
            (_, true) => Mode::OnBoard,
            (true, false) => Mode::Compact,
            (false, false) => Mode::Text,
        }
    }
}

/// Why a `--compact` or `--onboard` mission could not be handed to the robot.
#[derive(Debug, thiserror::Error)]
pub enum OnBoardError {
    /// The robot answered `$` to `Q`.
    #[error(
        "the robot on {port} answers '$' to Q: it runs a stock Khepera III firmware, without the Q extension (compact frames, on-board planning) that --compact and --onboard need; nothing was sent and the robot has not moved. Drive the plan as text moves: the same command without --compact or --onboard"
    )]
    Stock {
        /// The port.
        port: String,
    },
    /// No (valid) answer to a `Q` line.
    #[error("no reply from the robot on {port} to {what} (a Q line), after every re-send")]
    NoReply {
        /// The port.
        port: String,
        /// The frame.
        what: String,
    },
    /// The port failed.
    #[error("serial I/O on {port}: {detail}")]
    Port {
        /// The port.
        port: String,
        /// What failed.
        detail: String,
    },
    /// The robot refused a frame.
    #[error("the robot answered '{status}' to {what}: {}", status_text(*status))]
    Frame {
        /// The frame.
        what: String,
        /// The robot's status.
        status: FrameStatus,
    },
    /// The map cannot go into a map header.
    #[error("{0}")]
    Map(String),
    /// The robot's plan fails a check: nothing moved.
    #[error("refusing the robot's on-board plan: {0}; the robot has not moved")]
    Refused(String),
}

fn status_text(s: FrameStatus) -> &'static str {
    match s {
        FrameStatus::Full => "the map, the mission or the plan is larger than the robot's buffers",
        FrameStatus::Malformed => {
            "the robot could not use it (on a map's last frame: it could not plan the map, or compile the plan)"
        }
        FrameStatus::BadVersion => "the robot speaks another frame format version",
        FrameStatus::Order | FrameStatus::Mismatch => {
            "the transfer was out of step (a frame lost or repeated beyond recovery)"
        }
        _ => "the frame was damaged on the way, every time it was sent",
    }
}

impl OnBoardError {
    /// The process exit code: 2 for input the robot cannot take or a refused plan, 1 for the
    /// robot or the link.
    pub fn exit_code(&self) -> u8 {
        match self {
            OnBoardError::Map(_) | OnBoardError::Refused(_) => crate::cmd::send::EXIT_INPUT,
            _ => crate::cmd::send::EXIT_ROBOT,
        }
    }

    /// As a link failure of the running mission (`send_over` reports those).
    fn into_robot(self, port: &str) -> RobotError {
        match self {
            OnBoardError::Port { port, detail } => {
                RobotError::Link(LinkError::PortClosed { port, detail })
            }
            e => RobotError::Link(LinkError::Rejected {
                port: port.to_string(),
                command: format!("Q ({e})"),
            }),
        }
    }
}

impl From<OnBoardError> for SendError {
    fn from(e: OnBoardError) -> Self {
        SendError::OnBoard(e)
    }
}

/// Drive `mission` on the robot behind `link` as `args` ask (see the module docs), on the
/// link's clock; called by `send_on` (and so `send_over`) in place of [`run_mission`], which a
/// text mission and every `--resume` use.
pub fn drive<P: Read + Write, C: Clock + Clone>(
    args: &SendArgs,
    link: Link<DevicePort<P>, C>,
    mission: &Mission,
    cfg: &MissionConfig,
    resume: Option<ResumePoint>,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
) -> Result<MissionReport, RobotError> {
    let mut link = link;
    let mode = Mode::of(args);
    if mode == Mode::Text || resume.is_some() {
        return run_mission(&mut link, &mission.moves, cfg, resume, stop, obs);
    }
    let name = link.name().to_string();
    let lcfg = link.config();
    let clock = link.clock().clone();
    let mut q = QPort::new(link.into_port(), &name, clock.clone(), lcfg);
    let started = match mode {
        Mode::Compact => send_mission(&mut q, mission),
        _ => q.frame(0, Body::PlanDrive(PlanDrive { map_id: ONBOARD_MAP_ID }), lcfg.timeout),
    };
    let mut link = Link::new(q.into_port(), name.clone(), clock, link_config(args));
    if let Err(e) = started {
        // (the robot may have started: a lost last reply)
        let _ = link.stop_wheels();
        return Err(e.into_robot(&name));
    }
    follow::follow(&mut link, &mission.moves, cfg, stop, obs)
}

/// The mission transfer of `mission`: `done` on its last frame starts it.
fn send_mission<P: Read + Write, C: Clock>(
    q: &mut QPort<P, C>,
    mission: &Mission,
) -> Result<FrameStatus, OnBoardError> {
    let start = mission.plan.waypoints_mm.first().copied().unwrap_or([0.0, 0.0]);
    let pose = Pose::new(start[0], start[1], mission.plan.start_heading_deg.to_radians());
    let frames =
        MissionFrames::new(COMPACT_MISSION_ID, &mission.moves, &mission.drive, pose).map_err(
            |_| OnBoardError::Frame { what: "MissionHeader".into(), status: FrameStatus::Full },
        )?;
    let timeout = q.timeout();
    let mut last = FrameStatus::Ok;
    for (i, body) in frames.enumerate() {
        last = q.frame(i as u16, body, timeout)?;
    }
    match last {
        FrameStatus::Done => Ok(last),
        status => Err(OnBoardError::Frame { what: "MissionEnd".into(), status }),
    }
}

/// `isoc send` from the port on, in the mode `args` ask for, on the system clock: `--onboard`
/// plans on the robot first ([`prepare`]), then [`crate::cmd::send::send_over`] drives the
/// mission. [`send_on`] is the same run on another clock.
pub fn send<P: Read + Write>(
    args: &SendArgs,
    mission: &Mission,
    port: P,
    port_name: &str,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
) -> Result<crate::cmd::send::SendOutcome, SendError> {
    let robot = RobotPort { port, name: port_name, clock: SystemClock::new() };
    send_on(args, mission, robot, stop, tap, quiet)
}

/// [`send`] on `robot`'s clock: the `Q` probe, the map upload and the on-board plan's wait
/// ([`prepare`]), the frames and the following of the robot's own mission all time their replies
/// and polls on `robot.clock` (tests drive the in-process simulated robot on simulated time),
/// then [`crate::cmd::send::send_on`] drives the mission.
pub fn send_on<P: Read + Write, C: Clock + Clone>(
    args: &SendArgs,
    mission: &Mission,
    robot: RobotPort<'_, P, C>,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
) -> Result<crate::cmd::send::SendOutcome, SendError> {
    let RobotPort { port, name, clock } = robot;
    let (robot_mission, port) = prepare(args, mission, port, name, clock.clone(), quiet)?;
    let mission = robot_mission.as_ref().unwrap_or(mission);
    let robot = RobotPort { port, name, clock };
    crate::cmd::send::send_on(args, mission, robot, stop, tap, quiet)
}
