//! The mission `isoc send` drives: the plan loaded, validated and compiled with the drive
//! settings of the arguments (and again with the constants of the firmware the robot reports),
//! and the settings of the link and the runner.

use std::time::Duration;

use khepera_protocol::motion::{
    counts_to_mm, Compiler, DriveConfig, MissionStats, Move, MoveKind, TargetCommand,
};

use crate::error::eprint_line;
use crate::planfile::validate::{self, Validated};
use crate::planfile::PlanFile;
use crate::robot::{LinkConfig, MissionConfig, MissionReport};

use super::{SendArgs, SendError};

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

/// The drive settings the arguments ask for, on a robot that reported firmware `reported`
/// (`(major, revision)`; `None` before the robot is asked: `--firmware` or 2.x): the shared
/// drive options ([`DriveArgs::config`](crate::cmd::drive_args::DriveArgs::config)) and
/// `--direct`.
pub fn drive_config(
    args: &SendArgs,
    reported: Option<(u16, u16)>,
) -> Result<DriveConfig, SendError> {
    let mut d = args.drive.config(reported).map_err(SendError::Input)?;
    d.target = if args.direct { TargetCommand::Direct } else { TargetCommand::Profiled };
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

/// Load the plan, validate it ([`validate::validate`]: refused with the first offending
/// waypoint) and compile it with the arguments' drive settings.
pub fn load_mission(args: &SendArgs) -> Result<Mission, SendError> {
    let plan = PlanFile::load(&args.plan).map_err(|e| SendError::Input(e.to_string()))?;
    // A plan of every region: drive the chosen mission's path (the rest of send is unchanged).
    let plan = plan.mission(args.mission).map_err(SendError::Input)?;
    let validated = validate::validate(&plan, &args.plan, args.map.as_deref(), !args.no_map_check)
        .map_err(|e| {
            SendError::Input(format!("refusing the plan '{}': {e}", args.plan.display()))
        })?;
    let mut mission = compile_plan(plan, drive_config(args, None)?)?;
    mission.validated = validated;
    // Before the port: the plan must suit this robot and its drive (crate::robot::preflight).
    let passed = crate::robot::preflight::check(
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
