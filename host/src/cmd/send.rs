//! `isoc send`: drive a Khepera III through a plan over its serial port.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use clap::Args;

use crate::error::eprint_line;
use crate::planfile::validate::Validated;
use crate::robot::journal::JournalError;
use crate::robot::{DevicePort, Link, LinkError, RobotError, SystemClock, RESUME_LOOKAHEAD};
use crate::units::parse_positive;

mod drive;
pub mod localize;
mod messages;
mod mission;
pub mod onboard_link;
mod resume;
#[cfg(test)]
mod tests;

pub use drive::{send_on, send_over, RobotPort};
pub use messages::{
    complete_text, dry_run_lines, last_confirmed_text, pose_at, remaining_text, start_text,
    summary_text, where_text,
};
pub use mission::{
    compile_plan, drive_config, for_firmware, link_config, load_mission, mission_config,
    reset_allowance_mm, Mission, SendOutcome, MARGIN_PX_DECIMALS,
};
pub use resume::{resume_view, ResumeView};

/// Exit code: the robot or the link failed (the scheme's [`EXIT_FAILURE`](crate::error::EXIT_FAILURE)).
pub const EXIT_ROBOT: u8 = crate::error::EXIT_FAILURE;
/// Exit code: bad arguments or input files.
pub use crate::error::EXIT_INPUT;
/// Exit code: interrupted by Ctrl-C; the journal is resumable. SIGTERM and SIGHUP stop the robot
/// the same way and exit with 143 and 129 ([`super::stop_signals::exit_code`]).
pub const EXIT_INTERRUPTED: u8 = 128 + signal_hook::consts::SIGINT as u8;

/// Arguments of `isoc send`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
The robot must stand at the plan's start pose (printed first) when the mission starts: its
counters are zeroed there and every move is an absolute wheel target from that pose.

Before anything is sent the plan is checked: its pixels, millimetres and metres agree, every
waypoint keeps the robot inside the map, and on the plan's map (or --map) the map is the one
planned on (its content hash, a ROS map's scale) and the path keeps the robot's body clear of
every obstacle. A plan that fails is refused with the first offending waypoint (exit 2);
--no-map-check skips the map part. Then the plan must suit the robot: made for a robot at least
as wide as its body (--robot-diameter-mm, 130 for a Khepera III), with a margin at least what
driving on whole encoder pulses can move it off the path (about 1-2 mm on a room of a few
metres); a plan that does not is refused with the isoc plan command that makes one that does.

Each move is sent once (F, or P with --direct) and confirmed by polling R until both wheels are
within --tolerance of their targets and stand still (E reads 0, 0): a move started while the
last one still turns a wheel would inherit its speed difference. Lost or garbled replies are
re-sent (moves are absolute, so a re-send is harmless); a robot reset mid-mission is detected
from its counters, which are then re-based (I) to where it was last seen, and the mission goes
on, but only if what the robot may have driven unseen (the time since that reading at top
speed) keeps the rest of the mission within the plan's margin: else the robot is stopped, not
driven on a guess. A move that makes no progress for --stall-ms (an obstacle, a blocked wheel)
is stopped at once and not re-sent; the proximity sensors tell whether something stands in
front (or that they cannot tell). The pulse size and speed units are those of the firmware the
robot reports with B (2.x or 3.x).

With --journal every confirmed move is written and fsync'd, each line with its checksum; after a
crash, a cable or power loss, a stall, or Ctrl-C, SIGTERM or SIGHUP (which brake the robot and
note the stop in the journal), run the same command with --resume to continue where it stopped:
the robot is found from its counters, also when the journal lost its last entries.
--resume --dry-run prints what a resumed run would send.

With --localize the robot is not driven on its counters alone: after every move it stops and
reads its nine IR sensors and five ultrasound transducers (N, G,1 .. G,5), a filter matches them
against the plan's map to estimate where the robot really is (and its true wheel base and wheel
diameter ratio), and the next move is compiled from that estimate to the plan's next waypoint, so
odometry errors (a wheel base or wheel diameters a little off, slip) do not add up. Long legs are
driven in pieces, each followed by a reading. It costs about 0.15 s of sensing a stop at 115 200
baud; missions take 20-50 % longer than open loop.
The map must be the room as the sensors see it (walls and furniture at their places). An
estimate that loses confidence (its uncertainty grows too large, or the readings match the map
nowhere near it: an unmapped obstacle, a wrong map or start pose, the robot was carried) stops
the robot with a message and exit code 1 rather than guessing. The filter learns the floor's
slip from its own corrections (--slip is the least it assumes). Before the first move the start
pose is searched within 50 mm and 10 degrees of the plan's. Straights are guarded: the IR
sensors are read at every poll and the robot is stopped when they see something within the
travel left, whatever the estimate says. What they see and the map lacks is marked in a working
copy of the map and driven around; a waypoint no way reaches is left out, and the completion
line says so. With --journal every stop is recorded (the estimate and what was marked); after a
stop, --journal <file> --resume goes on from where the robot stands.

Exit codes: 0 mission complete; 1 robot or link failure, or the localization was lost; 2 bad
arguments or input (a refused plan); 130, 143, 129 interrupted by Ctrl-C, SIGTERM, SIGHUP (the
robot was stopped; the journal is resumable).")]
pub struct SendArgs {
    /// The plan (plan.json written by `isoc plan -o`).
    #[arg(value_name = "PLAN")]
    pub plan: PathBuf,

    /// The mission to drive, from 1, of a plan of every region (`isoc plan --all-regions`).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub mission: usize,

    /// Serial port of the robot (e.g. /dev/ttyUSB0); not needed with --dry-run.
    #[arg(long, value_name = "PATH", required_unless_present = "dry_run")]
    pub port: Option<String>,

    /// Baud rate (8N1, no flow control).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,

    /// Record every confirmed move in this file (append-only, fsync'd), for --resume.
    #[arg(long, value_name = "FILE")]
    pub journal: Option<PathBuf>,

    /// Continue the mission recorded in --journal.
    #[arg(long, requires = "journal")]
    pub resume: bool,

    /// The map to check the plan against [default: the map named in the plan].
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,

    /// Do not check the plan against its map (the body clearance of the path, the map's hash);
    /// the plan's own consistency is still checked. A warning says so.
    #[arg(long, conflicts_with = "map")]
    pub no_map_check: bool,

    /// Print the lines that would be sent (stdout, the first one empty: it ends any partial line
    /// on the robot), the start pose, the mission's size and estimated duration (stderr); no port.
    #[arg(long)]
    pub dry_run: bool,

    /// The drive settings (shared with `isoc calibrate`).
    #[command(flatten)]
    pub drive: super::drive_args::DriveArgs,

    /// The robot's body, mm across: a plan for a narrower robot is refused [default: 130, a
    /// Khepera III].
    #[arg(long, value_name = "MM", value_parser = parse_positive,
          default_value_t = crate::robot::preflight::KHEPERA3_BODY_MM)]
    pub robot_diameter_mm: f64,

    /// Send P (position without profile) instead of F.
    #[arg(long)]
    pub direct: bool,

    /// A move is reached when both counters are within this many pulses of the target.
    #[arg(long, value_name = "PULSES", default_value_t = 3,
          value_parser = clap::value_parser!(i32).range(0..=10_000))]
    pub tolerance: i32,

    /// Reply timeout of one attempt, ms.
    #[arg(long, value_name = "MS", default_value_t = 500,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub timeout_ms: u64,

    /// Re-sends of a request that got no (valid) reply before giving up.
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub retries: u32,

    /// Pause between position polls while a move runs, ms (0: back to back).
    #[arg(long, value_name = "MS", default_value_t = 10)]
    pub poll_ms: u64,

    /// A move whose counters come no closer to its target for this long, ms, has stalled (an
    /// obstacle, a blocked wheel): the robot is stopped, the mission ends, the move is not re-sent.
    #[arg(long, value_name = "MS", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub stall_ms: u64,

    /// Closed loop: localize the robot on the plan's map with its IR and ultrasound sensors after
    /// every move and compile each next move from the estimated pose (see below).
    #[arg(long, conflicts_with_all = ["no_map_check", "dry_run"])]
    pub localize: bool,

    /// Send the mission as CRC-protected mission frames (the `Q` extension) instead of one
    /// text move at a time; the robot drives it by itself, the host follows its counters.
    #[arg(long, conflicts_with_all = ["localize", "dry_run", "onboard"])]
    pub compact: bool,

    /// Upload the plan's map as frames; the robot plans it on board, the host reads the plan
    /// back and checks it against the map before the robot drives it (the `Q` extension).
    #[arg(long, conflicts_with_all = ["localize", "dry_run", "no_map_check"])]
    pub onboard: bool,

    /// --localize: the least random slip the filter assumes, the standard deviation of each
    /// wheel's relative travel error while it accelerates or brakes (khepera-sim's --slip). The
    /// filter scales it up (to five times) when its corrections show more.
    #[arg(long, value_name = "FRACTION", requires = "localize", value_parser = parse_positive,
          default_value_t = crate::localisation::LocalizeConfig::DEFAULT_SLIP)]
    pub slip: f64,
}

/// Why `isoc send` failed.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// Bad arguments or input.
    #[error("{0}")]
    Input(String),
    /// The journal cannot be used.
    #[error(transparent)]
    Journal(#[from] JournalError),
    /// A `--localize` mission stopped (the robot was stopped).
    #[error("{0}")]
    Localized(crate::localisation::mission::LocalizedError),
    /// `--compact` or `--onboard` could not hand the mission to the robot (it did not move).
    #[error("{0}")]
    OnBoard(onboard_link::OnBoardError),
    /// The robot or link failed.
    #[error("{error}")]
    Robot {
        /// What failed.
        error: RobotError,
        /// Moves confirmed in total when it failed (the journal holds them).
        confirmed: usize,
        /// A move's command was sent in this run: the robot may have left where it stood.
        moved: bool,
        /// What happened to the journal.
        journal: JournalFate,
    },
}

/// The journal after a failed run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum JournalFate {
    /// No `--journal`.
    None,
    /// It holds the confirmed moves: `--resume` continues from it.
    Kept(PathBuf),
    /// This run created it, the robot never moved and nothing was recorded: it was removed, so
    /// that the same command can simply be run again.
    Removed(PathBuf),
}

impl crate::error::CommandError for SendError {
    fn exit_code(&self) -> u8 {
        SendError::exit_code(self)
    }
}

impl SendError {
    /// What to do next, when there is something useful to say: a resume only where the journal
    /// can continue the mission and a resume can fix the error.
    pub fn hint(&self) -> Option<String> {
        if let SendError::Localized(e) = self {
            return localize::hint(e);
        }
        let SendError::Robot { error, confirmed, moved, journal } = self else {
            // Bad input or a journal of another mission: the message says what is wrong.
            return None;
        };
        let resume = |j: &PathBuf, first: &str| {
            format!(
                "{first}continue with --journal {} --resume (the journal holds {confirmed} confirmed moves; the robot is found from its counters)",
                j.display()
            )
        };
        let cause = match error {
            RobotError::Stalled { .. } => "clear what blocks the robot (or free its wheel), then ",
            RobotError::Lost { .. } => "make sure nothing else drives the robot, then ",
            RobotError::NotWhereLeft { .. } => "put the robot back where the journal left it and power-cycle it (its counters then read zero and are re-based to the journal's), then ",
            RobotError::ResetUnbounded { .. } => "put the robot at the pose given above (where its last confirmed move ended) and power-cycle it (its counters then read zero and are re-based there), then ",
            RobotError::Interrupted { .. } => "",
            RobotError::Observer(_) => "make the journal writable again (disk space?), then ",
            RobotError::Link(LinkError::Rejected { .. }) => {
                return Some(
                    "the robot's firmware does not accept this command: check the firmware version and --direct".into(),
                )
            }
            RobotError::Link(_) => {
                "once the robot answers on the port again (cable, power, --port, --baud), "
            }
        };
        if let (RobotError::ResetUnbounded { .. }, JournalFate::None) = (error, journal) {
            // (nothing to put it back for: without a journal the mission starts over)
            return Some("put the robot back at the plan's start pose and run the same command again: without --journal the mission cannot be continued".into());
        }
        match journal {
            JournalFate::Kept(j) if *confirmed > 0 || *moved => Some(resume(j, cause)),
            JournalFate::Kept(j) => Some(format!(
                "the robot has not moved: {cause}continue with --journal {} --resume",
                j.display()
            )),
            JournalFate::Removed(j) => Some(format!(
                "the robot has not moved and nothing was recorded (the journal '{}' was removed): {cause}run the same command again",
                j.display()
            )),
            JournalFate::None if *moved => Some(format!(
                "{cause}start again from the plan's start pose: without --journal the mission cannot be continued"
            )),
            JournalFate::None => None,
        }
    }

    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            SendError::Input(_) | SendError::Journal(JournalError::Invalid { .. }) => EXIT_INPUT,
            SendError::Journal(_) => EXIT_ROBOT,
            SendError::Robot { error: RobotError::Interrupted { .. }, .. } => {
                super::stop_signals::exit_code()
            }
            SendError::Robot { .. } => EXIT_ROBOT,
            SendError::Localized(e) => localize::exit_code(e),
            SendError::OnBoard(e) => e.exit_code(),
        }
    }
}

/// Open the serial port of `args` (115 200 8N1 by default, no flow control, short read timeout:
/// the link does its own waiting).
pub fn open_port(
    args: &SendArgs,
    path: &str,
) -> Result<Box<dyn serialport::SerialPort>, SendError> {
    serialport::new(path, args.baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(Duration::from_millis(10))
        .open()
        .map_err(|e| SendError::Input(format!("cannot open serial port {path}: {e}")))
}

/// `isoc send` without the exit code.
pub fn run(args: &SendArgs) -> Result<(), SendError> {
    let mission = load_mission(args)?;
    if mission.validated == Validated::WithoutMap {
        eprint_line(
            "warning: --no-map-check: the path is not checked against the map (the robot's clearance from obstacles, the map being the one planned on)",
        );
    }
    let out = &mut std::io::stdout().lock();
    if args.dry_run && args.resume {
        let v = resume_view(args, &mission)?;
        let j = args.journal.as_deref().unwrap_or(std::path::Path::new("")).display();
        let c = &v.contents;
        if v.next >= mission.moves.len() {
            eprint_line(&format!(
                "resume: the journal '{j}' records a complete mission: nothing remains"
            ));
            return Ok(());
        }
        if let Some(t) = c.torn {
            eprint_line(&format!(
                "resume: the journal '{j}' ends in a torn entry ({} bytes after byte {}; cut when resumed)",
                t.len, t.offset
            ));
        }
        let at = match v.next {
            0 => "the start".to_string(),
            n => format!("the end of move {n}"),
        };
        eprint_line(&format!(
            "resume: the journal '{j}' confirms {} of {} moves; a resumed run finds the robot from its counters: at {at}, or on the way of the {RESUME_LOOKAHEAD} moves after it (those it has passed are recorded as done); anywhere else it was reset, and its counters are re-based with I. From {at} it sends:",
            c.confirmed.len(),
            mission.moves.len(),
        ));
        for line in &v.lines {
            let _ = writeln!(out, "{line}");
        }
        let _ = out.flush();
        eprint_line(&remaining_text(&mission, v.next));
        return Ok(());
    }
    if args.dry_run {
        // stdout: exactly the lines; the rest on stderr.
        eprint_line(&start_text(&mission));
        for line in dry_run_lines(&mission) {
            let _ = writeln!(out, "{line}");
        }
        let _ = out.flush();
        eprint_line(&summary_text(&mission));
        return Ok(());
    }
    let _ = writeln!(out, "{}", start_text(&mission));
    let _ = out.flush();
    if !args.localize {
        eprint_line(&summary_text(&mission));
    }
    let Some(path) = args.port.as_deref() else {
        return Err(SendError::Input("--port is required (or use --dry-run)".into()));
    };
    // Before the port: a map that cannot be read is bad input.
    let localized = match args.localize {
        true => Some(localize::LocalizedSetup::new(args, &mission)?),
        false => None,
    };
    let port = open_port(args, path)?;
    // Ctrl-C, SIGTERM and SIGHUP stop the robot (see `stop_signals`).
    let signals = match super::stop_signals::StopSignals::install() {
        Ok(s) => Some(s),
        Err(e) => {
            eprint_line(&format!(
                "warning: cannot catch Ctrl-C, SIGTERM and SIGHUP ({e}); they will not stop the robot"
            ));
            None
        }
    };
    let unset = AtomicBool::new(false);
    let stop = signals.as_ref().map_or(&unset, |s| s.flag());
    if let Some(setup) = localized {
        let mut link =
            Link::new(DevicePort::new(port), path, SystemClock::new(), link_config(args));
        // The drive constants of the robot's firmware, as in `send_over`.
        let mut setup = setup;
        let firmware = link.version().map_err(|e| SendError::Localized(e.into()))?;
        if let Some(m) = for_firmware(args, &mission, firmware)? {
            setup.config_mut().mission.drive = m.drive;
        }
        setup.config_mut().mission.firmware = Some(firmware);
        let journal = args.journal.as_deref();
        let r = setup.send_journalled(&mut link, stop, &mut (), false, journal, args.resume);
        if let Err(e) = &r {
            let hint = match e {
                SendError::Localized(l) => localize::hint_with_journal(l, journal),
                _ => e.hint(),
            };
            if let Some(h) = hint {
                eprint_line(&format!("isoc send: {h}"));
            }
        }
        return r.map(|_| ());
    }
    let res = onboard_link::send(args, &mission, port, path, stop, &mut (), false);
    match res {
        Ok(o) => {
            eprint_line(&format!("isoc send: {}", complete_text(&o)));
            Ok(())
        }
        Err(e) => {
            if let Some(h) = e.hint() {
                eprint_line(&format!("isoc send: {h}"));
            }
            Err(e)
        }
    }
}

/// `isoc send`, printing its error and returning the exit code.
pub fn main(args: &SendArgs) -> ExitCode {
    crate::error::finish(run(args))
}
