//! `isoc send`: drive a Khepera III through a plan over its serial port.

use std::io::{IsTerminal as _, Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use khepera_protocol::motion::{
    counts_to_mm, pose_from_counts, speed_mm_s_to_units, Compiler, DriveConfig, MissionStats, Move,
    MoveKind, Pose, TargetCommand,
};
use khepera_protocol::text::Command;

use crate::drive_constants::{self, DriveFlags};
use crate::error::eprint_line;
use crate::journal::{self, Journal, JournalContents, JournalError};
use crate::plancheck::{self, Validated};
use crate::planio::PlanFile;
use crate::robot::{
    command_text, run_mission, DevicePort, Event, Flow, Link, LinkConfig, LinkError, MissionConfig,
    MissionReport, Observer, ResumePoint, RobotError, SystemClock, RESUME_LOOKAHEAD,
};

/// Exit code: the robot or the link failed.
pub const EXIT_ROBOT: u8 = 1;
/// Exit code: bad arguments or input files.
pub const EXIT_INPUT: u8 = 2;
/// Exit code: interrupted by Ctrl-C; the journal is resumable. SIGTERM and SIGHUP stop the robot
/// the same way and exit with 143 and 129 ([`super::stop_signals::exit_code`]).
pub const EXIT_INTERRUPTED: u8 = 130;

fn positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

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
the robot with a message and exit code 1 rather than guessing; on a slippery floor (more than
1 % slip) tell it the slip with --slip. A localized mission is not
journalled (its moves depend on the readings): after a stop, start again from the start pose.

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

    /// Wheel travel per encoder pulse, mm [default: the documented value of the firmware the
    /// robot reports: 2.x 0.0466, 3.x 0.03068]. A value nearer to another firmware's is refused
    /// unless --force-drive-constants.
    #[arg(long, value_name = "MM", value_parser = positive)]
    pub mm_per_pulse: Option<f64>,

    /// Take the drive constants of this firmware major version (2 or 3) [default: the version
    /// the robot reports with B; --dry-run: 2]. One that contradicts the robot is refused unless
    /// --force-drive-constants.
    #[arg(long, value_name = "MAJOR", value_parser = clap::value_parser!(u16).range(2..=3))]
    pub firmware: Option<u16>,

    /// Drive with --firmware, --mm-per-pulse and --speed-units even where they contradict the
    /// firmware the robot reports.
    #[arg(long)]
    pub force_drive_constants: bool,

    /// Distance between the wheels, mm (`isoc calibrate` measures it).
    #[arg(long, value_name = "MM", value_parser = positive, default_value_t = 88.0)]
    pub wheel_base_mm: f64,

    /// The robot's body, mm across: a plan for a narrower robot is refused [default: 130, a
    /// Khepera III].
    #[arg(long, value_name = "MM", value_parser = positive,
          default_value_t = crate::preflight::KHEPERA3_BODY_MM)]
    pub robot_diameter_mm: f64,

    /// Ratio of the right wheel's diameter to the left's (`isoc calibrate` measures it).
    #[arg(long, value_name = "R", value_parser = positive, default_value_t = 1.0)]
    pub wheel_ratio: f64,

    /// Cruise speed of the moves, mm/s [default: J,l15000, 104 mm/s on firmware 2.x, 69 on 3.x].
    #[arg(long, value_name = "MM_S", value_parser = positive)]
    pub speed: Option<f64>,

    /// Acceleration of the J profile, firmware units.
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::value_parser!(i32).range(1..))]
    pub acc: i32,

    /// Speed units per mm/s [default: the documented value of the firmware the robot reports:
    /// 2.x 144.01, 3.x 218.72]; refused like --mm-per-pulse when it contradicts the robot.
    #[arg(long, value_name = "UNITS", value_parser = positive)]
    pub speed_units: Option<f64>,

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
    #[arg(long, conflicts_with_all = ["journal", "resume", "no_map_check", "dry_run"])]
    pub localize: bool,

    /// --localize: the robot's random slip as the filter assumes it, the standard deviation of
    /// each wheel's relative travel error while it accelerates or brakes (khepera-sim's --slip).
    /// The default suits a slip of 1 %; a smaller value than the robot's makes the filter
    /// overconfident, and it loses the robot.
    #[arg(long, value_name = "FRACTION", requires = "localize", value_parser = positive,
          default_value_t = crate::localize::LocalizeConfig::DEFAULT_SLIP)]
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
    Localized(crate::localized_mission::LocalizedError),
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

impl SendError {
    /// What to do next, when there is something useful to say: a resume only where the journal
    /// can continue the mission and a resume can fix the error.
    pub fn hint(&self) -> Option<String> {
        if let SendError::Localized(e) = self {
            return super::localized::hint(e);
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
            SendError::Localized(e) => super::localized::exit_code(e),
        }
    }
}

/// A compiled mission.
#[derive(Clone, Debug)]
pub struct Mission {
    /// The plan.
    pub plan: PlanFile,
    /// Drive settings.
    pub drive: DriveConfig,
    /// The moves.
    pub moves: Vec<Move>,
    /// The compiler's figures.
    pub stats: MissionStats,
    /// Distance driven by the end of each move, mm.
    pub distance_mm: Vec<f64>,
    /// Estimated driving time by the end of each move, s (the compiler's estimate).
    pub duration_s: Vec<f64>,
    /// What the plan was checked against before compiling.
    pub validated: Validated,
}

impl Mission {
    /// Total distance, mm.
    pub fn total_mm(&self) -> f64 {
        self.distance_mm.last().copied().unwrap_or(0.0)
    }
}

/// The drive-constant flags of the arguments.
pub fn drive_flags(args: &SendArgs) -> DriveFlags {
    DriveFlags {
        firmware: args.firmware,
        mm_per_pulse: args.mm_per_pulse,
        speed_units: args.speed_units,
        force: args.force_drive_constants,
    }
}

/// The drive settings the arguments ask for, on a robot that reported firmware `reported`
/// (`(major, revision)`; `None` before the robot is asked: `--firmware` or 2.x).
pub fn drive_config(
    args: &SendArgs,
    reported: Option<(u16, u16)>,
) -> Result<DriveConfig, SendError> {
    let constants = drive_constants::resolve(&drive_flags(args), reported)
        .map_err(|e| SendError::Input(e.to_string()))?;
    let mut d = constants.apply(DriveConfig::default());
    d.wheel_base_mm = args.wheel_base_mm;
    d.wheel_ratio = args.wheel_ratio;
    if let Some(v) = args.speed {
        d.max_speed = speed_mm_s_to_units(v, &d);
        if !(1..=43_000).contains(&d.max_speed) {
            return Err(SendError::Input(format!(
                "--speed {v} mm/s is {} speed units, outside 1..=43000",
                d.max_speed
            )));
        }
    }
    d.acc = args.acc;
    d.target = if args.direct { TargetCommand::Direct } else { TargetCommand::Profiled };
    d.validate().map_err(|e| SendError::Input(format!("drive settings: {e}")))?;
    Ok(d)
}

/// `mission` for the robot that reported firmware `reported`: `None` if its drive settings are
/// already the ones for it, else the plan compiled again with them.
pub fn for_firmware(
    args: &SendArgs,
    mission: &Mission,
    reported: (u16, u16),
) -> Result<Option<Mission>, SendError> {
    let drive = drive_config(args, Some(reported))?;
    if drive == mission.drive {
        return Ok(None);
    }
    let mut m = compile_plan(mission.plan.clone(), drive)?;
    m.validated = mission.validated.clone();
    Ok(Some(m))
}

/// Compile `plan` into moves.
pub fn compile_plan(plan: PlanFile, drive: DriveConfig) -> Result<Mission, SendError> {
    let wp: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    let heading = plan.start_heading_deg.to_radians();
    let mut c = Compiler::new(&wp, Some(heading), &drive);
    let mut moves = Vec::new();
    let mut duration_s = Vec::new();
    while let Some(m) = c.next() {
        moves.push(m);
        duration_s.push(c.stats().est_duration_s);
    }
    if let Some(e) = c.error() {
        return Err(SendError::Input(format!("cannot compile the plan into moves: {e}")));
    }
    let stats = c.stats();
    let mut prev = (0i64, 0i64);
    let mut total = 0.0;
    let distance_mm = moves
        .iter()
        .map(|m| {
            let (l, r) = (i64::from(m.left), i64::from(m.right));
            if m.kind == MoveKind::Straight {
                total += counts_to_mm(((l - prev.0) + (r - prev.1)).abs(), &drive) / 2.0;
            }
            prev = (l, r);
            total
        })
        .collect();
    Ok(Mission {
        plan,
        drive,
        moves,
        stats,
        distance_mm,
        duration_s,
        validated: Validated::WithoutMap,
    })
}

/// Load the plan, validate it ([`plancheck::validate`]: refused with the first offending
/// waypoint) and compile it with the arguments' drive settings.
pub fn load_mission(args: &SendArgs) -> Result<Mission, SendError> {
    let plan = PlanFile::load(&args.plan).map_err(|e| SendError::Input(e.to_string()))?;
    // A plan of every region: drive the chosen mission's path (the rest of send is unchanged).
    let plan = plan.mission(args.mission).map_err(SendError::Input)?;
    let validated = plancheck::validate(&plan, &args.plan, args.map.as_deref(), !args.no_map_check)
        .map_err(|e| {
            SendError::Input(format!("refusing the plan '{}': {e}", args.plan.display()))
        })?;
    let mut mission = compile_plan(plan, drive_config(args, None)?)?;
    mission.validated = validated;
    // Before the port: the plan must suit this robot and its drive (crate::preflight).
    let passed = crate::preflight::check(
        &mission.plan,
        &args.plan,
        &mission.drive,
        &mission.stats,
        args.robot_diameter_mm,
    )
    .map_err(|e| SendError::Input(format!("refusing the plan '{}': {e}", args.plan.display())))?;
    for w in &passed.warnings {
        eprint_line(w);
    }
    Ok(mission)
}

/// The mission runner's settings from the arguments.
pub fn mission_config(args: &SendArgs, drive: DriveConfig) -> MissionConfig {
    MissionConfig {
        drive,
        tolerance: args.tolerance,
        poll_interval: Duration::from_millis(args.poll_ms),
        stall_timeout: Duration::from_millis(args.stall_ms),
        ..MissionConfig::default()
    }
}

/// The link's settings from the arguments.
pub fn link_config(args: &SendArgs) -> LinkConfig {
    LinkConfig { timeout: Duration::from_millis(args.timeout_ms), retries: args.retries }
}

fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The start pose line.
pub fn start_text(m: &Mission) -> String {
    let p = &m.plan;
    let r = p.resolution_mm_per_px;
    format!(
        "start: place the robot at ({:.2}, {:.2}) px = ({:.1}, {:.1}) mm, heading {:.2} deg (image frame: x right, y down, degrees from +x towards +y)",
        p.start_px[0],
        p.start_px[1],
        p.start_px[0] * r,
        p.start_px[1] * r,
        p.start_heading_deg
    )
}

/// Where the robot stands when its counters read `counts` during move `index`: dead reckoning
/// from the pose the move starts at (mm, image frame).
pub fn pose_at(m: &Mission, index: usize, counts: (i32, i32)) -> Pose {
    let (pose, from) = match index.checked_sub(1).and_then(|i| m.moves.get(i)) {
        Some(prev) => (prev.pose_counts, (prev.left, prev.right)),
        None => {
            let w = m.plan.waypoints_mm.first().copied().unwrap_or([0.0, 0.0]);
            (Pose::new(w[0], w[1], m.plan.start_heading_deg.to_radians()), (0, 0))
        }
    };
    pose_from_counts(pose, from, counts, &m.drive)
}

/// [`pose_at`] in both frames, for messages: what the counters say, which is only as right as
/// the start pose the robot was put at (a robot that did not stand at the mission's start is
/// elsewhere, and its counters do not know).
pub fn where_text(m: &Mission, index: usize, counts: (i32, i32)) -> String {
    let p = pose_at(m, index, counts);
    let r = m.plan.resolution_mm_per_px;
    format!(
        "by its counters the robot stands at about ({:.1}, {:.1}) mm = ({:.2}, {:.2}) px, heading {:.1} deg, in move {} of {} (dead reckoning from the mission's start pose: elsewhere if it did not start there)",
        p.x_mm,
        p.y_mm,
        p.x_mm / r,
        p.y_mm / r,
        p.heading_rad.to_degrees().rem_euclid(360.0),
        index + 1,
        m.moves.len()
    )
}

/// Where the robot stood when move `index` started (the end of the move before it, or the
/// start), for a robot to be put back there.
pub fn last_confirmed_text(m: &Mission, index: usize) -> String {
    let from = match index.checked_sub(1).and_then(|i| m.moves.get(i)) {
        Some(prev) => (prev.left, prev.right),
        None => (0, 0),
    };
    let p = pose_at(m, index, from);
    let r = m.plan.resolution_mm_per_px;
    let which = match index {
        0 => "the mission's start is".to_string(),
        i => format!("the last confirmed move, move {i}, ended"),
    };
    format!(
        "{which} at ({:.1}, {:.1}) mm = ({:.2}, {:.2}) px, heading {:.1} deg",
        p.x_mm,
        p.y_mm,
        p.x_mm / r,
        p.y_mm / r,
        p.heading_rad.to_degrees().rem_euclid(360.0)
    )
}

/// How far a re-base after a reset mid-move may leave the mission off its path: the plan's
/// margin, mm (the room it keeps beyond the robot's half width; see `robot::reset_bound`).
/// plan.json writes `margin_px` to [`MARGIN_PX_DECIMALS`] decimals, so the recorded margin may
/// be half a unit of the last one larger than the one planned with: that half is taken off.
pub fn reset_allowance_mm(plan: &PlanFile) -> f64 {
    let rounding = 0.5 * 10f64.powi(-MARGIN_PX_DECIMALS);
    (plan.margin_px - rounding).max(0.0) * plan.resolution_mm_per_px
}

/// The decimals plan.json keeps of `margin_px` (`isoc plan` rounds it so).
pub const MARGIN_PX_DECIMALS: i32 = 4;

/// The size and duration summary.
pub fn summary_text(m: &Mission) -> String {
    let s = &m.stats;
    format!(
        "mission: {} moves ({} rotations, {} straights), {} commands, {} bytes to send, {} bytes of acknowledgements; {:.1} m, {:.0} deg of turning; estimated {} driving + {:.1} s on the wire (plus R polls)",
        s.moves,
        s.rotations,
        s.straights,
        s.commands + 1,
        s.wire_bytes + Command::Version.wire_len() + 1,
        s.reply_bytes,
        s.path_length_mm / 1000.0,
        s.total_rotation_rad.to_degrees(),
        hms(s.est_duration_s),
        s.link_time_s
    )
}

/// The exact lines `isoc send` writes before the first poll, in order: the empty sync line,
/// `B`, the prelude (`I,l0,l0`, `J`), then one position command per move (each followed on the
/// wire by `R` polls).
pub fn dry_run_lines(m: &Mission) -> Vec<String> {
    let mut out = vec![String::new(), "B".to_string()];
    out.extend(
        khepera_protocol::motion::mission_commands(&m.moves, &m.drive).map(|c| command_text(&c)),
    );
    out
}

/// What `--resume --dry-run` found in the journal (read only, never changed).
#[derive(Clone, Debug, PartialEq)]
pub struct ResumeView {
    /// The journal's contents, checked against the mission.
    pub contents: JournalContents,
    /// The first move a resumed run drives, if the robot stands at the end of the journal's last
    /// confirmed move (it is found from its counters: up to [`RESUME_LOOKAHEAD`] moves on).
    pub next: usize,
    /// The exact lines a resumed run writes before its first poll, when the robot is found at
    /// `next`: the sync line, `B`, `R` (where is it?), `J` (or nothing with `--direct`), then
    /// one position command per remaining move.
    pub lines: Vec<String>,
}

/// The journal of `args` read and checked against `mission` for `--resume --dry-run`.
pub fn resume_view(args: &SendArgs, mission: &Mission) -> Result<ResumeView, SendError> {
    let path = journal_to_resume(args)?;
    let contents = journal::read(path)?;
    if let Err(message) = contents.check_mission(&mission.moves) {
        let message = match other_firmware_of(args, mission, &contents) {
            Some(major) => format!(
                "{message}; it is this plan's mission as compiled for a firmware {major}.x robot: add --firmware {major} (a dry run asks no robot, and assumes 2.x)"
            ),
            None => message,
        };
        return Err(JournalError::Invalid { path: path.into(), message }.into());
    }
    let next = if contents.done { mission.moves.len() } else { contents.resume_point().next };
    let mut lines = Vec::new();
    if next < mission.moves.len() {
        lines.extend([String::new(), "B".into(), "R".into()]);
        let (prelude, n) = mission.drive.prelude();
        lines.extend(
            prelude[..n]
                .iter()
                .filter(|c| matches!(c, Command::SpeedProfile { .. }))
                .map(command_text),
        );
        lines
            .extend(mission.moves[next..].iter().map(|m| command_text(&m.command(&mission.drive))));
    }
    Ok(ResumeView { contents, next, lines })
}

/// The documented firmware, other than the one `mission` was compiled for, whose drive
/// constants make the moves of `contents` (a journal written on a robot of that firmware, read
/// by a dry run that asked no robot); `None` with `--firmware` given or if none does.
fn other_firmware_of(
    args: &SendArgs,
    mission: &Mission,
    contents: &JournalContents,
) -> Option<u16> {
    if args.firmware.is_some() {
        return None;
    }
    drive_constants::DOCUMENTED.iter().map(|f| f.major).find(|&major| {
        let mut on = args.clone();
        on.firmware = Some(major);
        drive_config(&on, None).ok().is_some_and(|drive| {
            drive != mission.drive
                && compile_plan(mission.plan.clone(), drive)
                    .is_ok_and(|m| contents.check_mission(&m.moves).is_ok())
        })
    })
}

/// The `--journal` of a `--resume`, which must exist.
fn journal_to_resume(args: &SendArgs) -> Result<&std::path::Path, SendError> {
    let Some(path) = args.journal.as_deref() else {
        return Err(SendError::Input("--resume needs --journal".into()));
    };
    if !path.exists() {
        return Err(SendError::Input(format!(
            "--resume: the journal '{}' does not exist (start the mission without --resume)",
            path.display()
        )));
    }
    Ok(path)
}

/// What is left from move index `next` on (move `next + 1` for people): moves, distance and
/// estimated driving time.
pub fn remaining_text(m: &Mission, next: usize) -> String {
    let before = |v: &[f64]| next.checked_sub(1).and_then(|i| v.get(i)).copied().unwrap_or(0.0);
    let n = m.moves.len();
    format!(
        "remaining: {} of {n} moves (from move {}), {:.1} of {:.1} m, estimated {} of {} driving",
        n - next.min(n),
        next + 1,
        (m.total_mm() - before(&m.distance_mm)) / 1000.0,
        m.total_mm() / 1000.0,
        hms(m.stats.est_duration_s - before(&m.duration_s)),
        hms(m.stats.est_duration_s)
    )
}

/// Progress display and journal, as the mission's [`Observer`]; `tap` hears everything after
/// them and decides the [`Flow`] (tests abandon the mission with it, as a killed sender would).
struct Progress<'a> {
    mission: &'a Mission,
    tap: &'a mut dyn Observer,
    journal: Option<Journal>,
    bar: Option<ProgressBar>,
    started: Instant,
    first: usize,
    last_log: Instant,
    last_pct: f64,
    quiet: bool,
    /// Moves confirmed in total.
    confirmed: usize,
    /// The resumed journal ended in a torn entry (said when the robot is found).
    torn: bool,
    /// A move's command was sent.
    moved: bool,
}

impl Progress<'_> {
    fn log(&self, line: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(line),
            None => eprint_line(&format!("isoc send: {line}")),
        }
    }
}

impl Observer for Progress<'_> {
    fn confirmed(&mut self, index: usize, mv: &Move) -> Result<Flow, String> {
        if let Some(j) = &mut self.journal {
            j.record(index, mv).map_err(|e| e.to_string())?;
        }
        self.confirmed = index + 1;
        let n = self.mission.moves.len();
        let done_mm = self.mission.distance_mm.get(index).copied().unwrap_or(0.0);
        let total_m = self.mission.total_mm() / 1000.0;
        match &self.bar {
            Some(b) => {
                b.set_position(index as u64 + 1);
                b.set_message(format!("{:.1}/{:.1} m", done_mm / 1000.0, total_m));
            }
            None => {
                let pct = (index + 1) as f64 * 100.0 / n.max(1) as f64;
                let now = Instant::now();
                if index + 1 == n
                    || pct - self.last_pct >= 10.0
                    || now - self.last_log >= Duration::from_secs(10)
                {
                    self.last_pct = pct;
                    self.last_log = now;
                    let el = self.started.elapsed().as_secs_f64();
                    let done_here = (index + 1 - self.first).max(1) as f64;
                    let eta = el / done_here * (n - index - 1) as f64;
                    self.log(&format!(
                        "move {}/{n} ({pct:.1} %), {:.1} of {total_m:.1} m, {} elapsed, ETA {}",
                        index + 1,
                        done_mm / 1000.0,
                        hms(el),
                        hms(eta)
                    ));
                }
            }
        }
        self.tap.confirmed(index, mv)
    }

    fn sending(&mut self, index: usize, mv: &Move) {
        self.moved = true;
        self.tap.sending(index, mv);
    }

    fn reading(&mut self, index: usize, counts: (i32, i32)) {
        self.tap.reading(index, counts);
    }

    fn event(&mut self, e: &Event) {
        let text = match e {
            Event::Resumed { .. } if self.torn => format!("journal ends in a torn entry; {e}"),
            _ => e.to_string(),
        };
        if let Some(j) = &mut self.journal {
            if !matches!(e, Event::Connected { .. }) {
                let _ = j.note(&text);
            }
        }
        self.log(&text);
        self.tap.event(e);
    }
}

/// What a completed `isoc send` did.
#[derive(Clone, Debug)]
pub struct SendOutcome {
    /// The runner's report.
    pub report: MissionReport,
    /// The index of the move the run started with (0, or the resume point): the number of moves
    /// the journal confirmed before.
    pub first_move: usize,
    /// Moves of the mission.
    pub moves: usize,
    /// The drive settings it was driven with (the constants of the robot's firmware).
    pub drive: DriveConfig,
}

/// Run the mission of `args` over an already open `port` (the CLI opens the serial device;
/// tests pass one side of a pty pair). `stop` interrupts it (Ctrl-C, SIGTERM, SIGHUP); `tap`
/// hears every reading, confirmed move and event after the journal and the progress display
/// (`&mut ()` for none).
///
/// The robot is asked its firmware (`B`) first, and the mission is driven with that firmware's
/// drive constants ([`drive_constants`]): `mission` is compiled again when they differ from the
/// ones it was compiled with (the assumed 2.x, or the flags'); [`SendOutcome::mission`] is then
/// the mission driven.
pub fn send_over<P: Read + Write>(
    args: &SendArgs,
    mission: &Mission,
    port: P,
    port_name: &str,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
) -> Result<SendOutcome, SendError> {
    let mut link =
        Link::new(DevicePort::new(port), port_name, SystemClock::new(), link_config(args));
    let log = |line: &str| {
        if !quiet {
            eprint_line(&format!("isoc send: {line}"));
        }
    };
    let resume_path = match (&args.journal, args.resume) {
        (Some(_), true) => Some(journal_to_resume(args)?),
        _ => None,
    };
    // A fresh journal is created before the robot is asked (a journal that cannot be written
    // stops the run before the robot is addressed); re-created if the firmware's constants make
    // other moves.
    let mut created = match (&args.journal, resume_path) {
        (Some(path), None) => Some(Journal::create(path, &mission.moves)?),
        _ => None,
    };
    let before = match resume_path {
        Some(path) => journal::read(path)?.resume_point().next,
        None => 0,
    };
    let firmware = match link.version() {
        Ok(v) => v,
        Err(e) => {
            let journal = match (created.take(), resume_path) {
                (Some(j), _) => remove_unused(j),
                (None, Some(path)) => JournalFate::Kept(path.to_path_buf()),
                (None, None) => JournalFate::None,
            };
            return Err(SendError::Robot {
                error: RobotError::Link(e),
                confirmed: before,
                moved: false,
                journal,
            });
        }
    };
    let recompiled = match for_firmware(args, mission, firmware) {
        Ok(m) => m,
        Err(e) => {
            if let Some(j) = created.take() {
                remove_unused(j);
            }
            return Err(e);
        }
    };
    let mission = recompiled.as_ref().unwrap_or(mission);
    log(&drive_constants::describe(
        &drive_constants::Resolved {
            mm_per_pulse: mission.drive.mm_per_pulse,
            speed_units_per_mm_s: mission.drive.speed_units_per_mm_s,
            base: drive_constants::documented(firmware.0).map(|f| f.major).or(args.firmware),
        },
        Some(firmware),
    ));
    if recompiled.is_some() {
        if let (Some(j), Some(path)) = (created.take(), &args.journal) {
            remove_unused(j);
            created = Some(Journal::create(path, &mission.moves)?);
        }
        log(&format!(
            "compiled for firmware {}.{}: {}",
            firmware.0,
            firmware.1,
            summary_text(mission)
        ));
    }
    let (journal, resume) = match (created, resume_path) {
        (Some(j), _) => (Some(j), None),
        (None, Some(path)) => {
            let (j, c) = Journal::resume(path, &mission.moves)?;
            if c.done || c.confirmed.len() == mission.moves.len() {
                log(&format!(
                    "the journal '{}' records a complete mission: nothing to do",
                    path.display()
                ));
                return Ok(SendOutcome {
                    report: MissionReport::default(),
                    first_move: mission.moves.len(),
                    moves: mission.moves.len(),
                    drive: mission.drive,
                });
            }
            (Some(j), Some((c.resume_point(), c.torn.is_some())))
        }
        (None, None) => (None, None),
    };
    let created = resume_path.is_none() && journal.is_some();
    let (resume, torn) = (resume.map(|r| r.0), resume.is_some_and(|r| r.1));
    let first = resume.map_or(0, |p: ResumePoint| p.next);
    let n = mission.moves.len();
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} moves, {msg}, ETA {eta_precise}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_position(first as u64);
        b.reset_eta();
        b
    });
    let mut obs = Progress {
        mission,
        tap,
        journal,
        bar,
        started: Instant::now(),
        first,
        last_log: Instant::now(),
        last_pct: -100.0,
        quiet,
        confirmed: first,
        torn,
        moved: false,
    };
    obs.event(&Event::Connected { version: firmware.0, revision: firmware.1 });
    let cfg = MissionConfig {
        firmware: Some(firmware),
        reset_allowance_mm: reset_allowance_mm(&mission.plan),
        ..mission_config(args, mission.drive)
    };
    let result = run_mission(&mut link, &mission.moves, &cfg, resume, stop, &mut obs);
    if let Some(b) = &obs.bar {
        b.abandon();
    }
    match result {
        Ok(report) => {
            if let Some(j) = &mut obs.journal {
                j.finish()?;
            }
            Ok(SendOutcome { report, first_move: first, moves: n, drive: mission.drive })
        }
        Err(error) => {
            let (confirmed, moved) = (obs.confirmed, obs.moved);
            let journal = match obs.journal.take() {
                None => JournalFate::None,
                Some(j) if created && confirmed == 0 && !moved => remove_unused(j),
                Some(mut j) => {
                    let by = match (&error, super::stop_signals::received()) {
                        (RobotError::Interrupted { .. }, Some((_, name))) => format!(" by {name}"),
                        _ => String::new(),
                    };
                    let _ = j.note(&format!("stopped{by}: {error}"));
                    JournalFate::Kept(j.path().to_path_buf())
                }
            };
            let at = match &error {
                RobotError::Stalled { index, counts, .. } => {
                    Some(where_text(mission, *index, *counts))
                }
                RobotError::ResetUnbounded { index, .. } => {
                    Some(last_confirmed_text(mission, *index))
                }
                _ => None,
            };
            // Where the robot is, or where to put it back (printed before the hint).
            if let Some(at) = at {
                log(&at);
            }
            Err(SendError::Robot { error, confirmed, moved, journal })
        }
    }
}

/// A journal this run created that holds only its header (the robot never moved, nothing is
/// lost): removed, so that the same command can simply be run again.
fn remove_unused(j: Journal) -> JournalFate {
    let path = j.path().to_path_buf();
    drop(j);
    match std::fs::remove_file(&path) {
        Ok(()) => JournalFate::Removed(path),
        Err(_) => JournalFate::Kept(path),
    }
}

/// The line a completed mission ends with. Its counts add up to the mission's moves: those the
/// journal confirmed before, those a resume found done from the counters, those driven now.
pub fn complete_text(o: &SendOutcome) -> String {
    let r = &o.report;
    let before = o.first_move;
    let how = match (before, r.moves_found) {
        (0, 0) => format!("{} moves driven", r.moves_driven),
        (b, 0) => format!(
            "{} moves driven (moves {} to {}), {b} confirmed before",
            r.moves_driven,
            b + 1,
            o.moves
        ),
        (b, f) => format!(
            "{} moves driven (moves {} to {}), {f} found done from the robot's counters ({}), {b} confirmed before",
            r.moves_driven,
            b + f + 1,
            o.moves,
            match f {
                1 => format!("move {}", b + 1),
                _ => format!("moves {} to {}", b + 1, b + f),
            }
        ),
    };
    format!(
        "mission complete: {} moves: {how}; {} resets re-based, {} timeouts, {} garbled replies, {} re-sent commands, {} polls in {}",
        o.moves,
        r.rebases,
        r.link.timeouts,
        r.link.garbage,
        r.link.resends,
        r.polls,
        hms(r.elapsed_s)
    )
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
        true => Some(super::localized::LocalizedSetup::new(args, &mission)?),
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
        let r = setup.send(&mut link, stop, &mut (), false);
        if let Err(e) = &r {
            if let Some(h) = e.hint() {
                eprint_line(&format!("isoc send: {h}"));
            }
        }
        return r.map(|_| ());
    }
    let res = send_over(args, &mission, port, path, stop, &mut (), false);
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
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprint_line(&format!("error: {e}"));
            ExitCode::from(e.exit_code())
        }
    }
}
