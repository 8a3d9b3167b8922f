//! `isoc plan`: plan a coverage path over a map, write it as JSON, draw it as SVG / PNG.
//!
//! The order of the work: refuse outputs that name an input, load the map (only regular files,
//! sizes checked first), refuse robot widths the planner cannot serve, plan, survey the map's
//! regions (and with `--all-regions` plan each one as its own mission), check independently,
//! write the files (all or none, each through a synced temporary renamed into place:
//! [`crate::safe_write`]), print the summary (text, or one JSON object with `--json`).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use isoc_core::grid::regions::MAX_SPECK_AREA;
use isoc_core::plan::{Approach, LegKind, PlanError, PlanParams, DEFAULT_COVERAGE_GOAL_PCT};
use isoc_core::tour::MAX_ORDER_SEGMENTS;
use isoc_core::Point;

use crate::bench::{Drive, Objective};
use crate::check::{self, CheckReport, Masks};
use crate::cmd::summary::{self, LeftOut, Summary};
use crate::error::{eprint_line, Error};
use crate::frame::{MapFrame, MAP_FRAME_ID};
use crate::maphash;
use crate::mapio::{self, Map};
use crate::outputs::{refuse_clashes, Input, Output};
use crate::planio::{
    heading_deg, round_to, Leg, MapInfo, Mission, PlanFile, PlanStats, PLAN_FILE_VERSION,
};
use crate::planning::{check_map_size, plan_map, Planned};
use crate::regions::{self, Survey};
use crate::safe_write::{self, Contents};
use crate::scene::{Scale, Scene, Track};
use crate::units::{parse_coverage_goal, parse_margin, parse_start, Length, Point as StartPoint};
use crate::{png, svg};

/// Millimetres per pixel when neither the map nor `--resolution` says (a 130 mm Khepera III is
/// 17 px).
pub const DEFAULT_RESOLUTION_MM_PER_PX: f64 = 7.65;

/// Narrowest robot planned, pixels: below two pixels a disc does not span a pixel's diagonal,
/// the main lines crowd the map, and the width was almost surely given in the wrong unit.
pub const MIN_ROBOT_WIDTH_PX: f64 = 2.0;

/// How unknown map cells are planned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum UnknownArg {
    /// Unknown cells are obstacles (safe: the robot never enters what the map does not know).
    #[default]
    Obstacle,
    /// Unknown cells are free space: plan through them.
    Free,
}

impl UnknownArg {
    /// The name in `plan.json` and the summary.
    pub fn name(self) -> &'static str {
        match self {
            UnknownArg::Obstacle => "obstacle",
            UnknownArg::Free => "free",
        }
    }
}

/// Orientation approach (the paper's three, the automatic choice, and the BCDC baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ApproachArg {
    /// Best of candidate orientations by the length of the complete path.
    Auto,
    /// auto in a hurry: one orientation built in full, one way (about four times faster, paths
    /// about 2 % longer).
    AutoQuick,
    /// The paper's first approach: slope search over [0, pi).
    Exhaustive,
    /// The paper's second approach: four-quadrant composition over [0, pi/4].
    Quadrant,
    /// The paper's third approach: the map's inertia axis.
    Inertia,
    /// Boustrophedon cellular decomposition (the paper's baseline), swept along the better axis.
    Bcdc,
    /// BCDC swept along the best of 0, 45, 90 and 135 degrees.
    BcdcBest,
}

impl From<ApproachArg> for Approach {
    fn from(a: ApproachArg) -> Self {
        match a {
            ApproachArg::Auto => Approach::Auto,
            ApproachArg::AutoQuick => Approach::AutoQuick,
            ApproachArg::Exhaustive => Approach::Exhaustive,
            ApproachArg::Quadrant => Approach::Quadrant,
            ApproachArg::Inertia => Approach::Inertia,
            ApproachArg::Bcdc => Approach::Bcdc,
            ApproachArg::BcdcBest => Approach::BcdcBest,
        }
    }
}

fn positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

/// Arguments of `isoc plan`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
Coordinates are pixels in the image frame: x to the right, y down, origin at the top-left corner;
angles are degrees from +x towards +y. Map pixels are free when white (luma >= 128, alpha != 0);
a ROS map_server YAML file is read as nav2_map_server reads it (mode trinary, scale or raw,
negate, thresholds); unknown cells are obstacles unless --unknown free. plan.json carries the
path also in the ROS map frame (metres, y up, the YAML's origin): waypoints_m.

Exit codes: 0 planned; 2 bad arguments or unusable input; 1 planning or output failure.")]
pub struct PlanArgs {
    /// The map: PNG or PGM image (white free, black obstacle) or ROS map_server YAML.
    #[arg(value_name = "MAP")]
    pub map: PathBuf,

    /// Robot (disc) diameter, also the spacing of the main lines, with its unit: 17px, 130mm,
    /// 13cm, 0.13m.
    #[arg(long, short = 'w', value_name = "N<px|mm|m>", allow_hyphen_values = true)]
    pub robot_width: Length,

    /// Safety margin the robot's body keeps from every obstacle, beyond touching: 10mm, 1.5px,
    /// 0.02m [default: 0, the body may touch a wall]. Real robots drift: 10-20 mm is typical.
    #[arg(long, value_name = "N<px|mm|m>", value_parser = parse_margin, default_value = "0",
          allow_hyphen_values = true)]
    pub margin: Length,

    /// Millimetres per pixel [default: the YAML map's resolution, else 7.65]. Overrides a YAML
    /// map's resolution.
    #[arg(long, value_name = "MM_PER_PX", value_parser = positive, allow_hyphen_values = true)]
    pub resolution: Option<f64>,

    /// How the beam of main lines is oriented.
    #[arg(long, short = 'a', value_enum, default_value_t = ApproachArg::Auto)]
    pub approach: ApproachArg,

    /// Start position: X,Y in pixels (image frame) or Xm,Ym in metres (ROS map frame), e.g.
    /// 120,40 or 1.20m,3.45m [default: a corner of the largest region].
    #[arg(long, value_name = "X,Y", value_parser = parse_start, allow_hyphen_values = true)]
    pub start: Option<StartPoint>,

    /// Heading of the robot at the start, degrees (stored in [0, 360)) [default: the direction
    /// of the first leg].
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    pub start_heading: Option<f64>,

    /// Treat obstacle specks smaller than this many pixels (8-connected) as free space
    /// (at most 4096).
    #[arg(long, value_name = "PX", default_value_t = 0,
          value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_SPECK_AREA)))]
    pub min_obstacle_area: u32,

    /// Force the orientation of the main lines, degrees (skips the search).
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    pub angle: Option<f64>,

    /// What auto (and BCDC's choice of sweep) minimises: the path length (the paper's measure),
    /// or the Khepera III's estimated driving time (a radian of turning costs the distance the
    /// robot drives straight meanwhile).
    #[arg(long, value_enum, default_value_t = Objective::Length)]
    pub objective: Objective,

    /// Coverage goal, percent of the coverable pixels: completion adds visits (best gain per
    /// driven length first) until this much is covered [default: 99.6]. 0 drives the lanes and
    /// their links only.
    #[arg(long, value_name = "PCT", value_parser = parse_coverage_goal,
          default_value_t = DEFAULT_COVERAGE_GOAL_PCT, allow_hyphen_values = true)]
    pub coverage_goal: f32,

    /// Unknown map cells (ROS YAML maps): obstacles, or free space to plan through.
    #[arg(long, value_enum, default_value_t = UnknownArg::Obstacle)]
    pub unknown: UnknownArg,

    /// Plan every region of the map, each as its own mission in one plan.json (`missions`;
    /// `isoc send --mission N` drives one).
    #[arg(long)]
    pub all_regions: bool,

    /// Write the plan as JSON to this file (without it, a summary is printed).
    #[arg(long, short = 'o', value_name = "plan.json")]
    pub output: Option<PathBuf>,

    /// Draw the plan as SVG.
    #[arg(long, value_name = "plan.svg")]
    pub svg: Option<PathBuf>,

    /// Draw the plan as PNG (the SVG, rendered).
    #[arg(long, value_name = "plan.png")]
    pub png: Option<PathBuf>,

    /// Also verify the path with the independent checker (collisions, coverage) and print its
    /// figures; exit 1 if it finds a collision.
    #[arg(long)]
    pub check: bool,

    /// Print the summary as one JSON object on stdout (warnings stay on stderr).
    #[arg(long, conflicts_with = "quiet")]
    pub json: bool,

    /// Print nothing but errors.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// The map file as given, for messages and the plan file.
fn shown(p: &Path) -> String {
    p.display().to_string()
}

/// Everything `isoc plan` produced, for callers that want more than the files.
#[derive(Debug)]
pub struct PlanOutcome {
    /// The plan file contents.
    pub plan: PlanFile,
    /// The independent check of each mission, when it ran (with `--check`, `--svg` or
    /// `--png`).
    pub checks: Vec<CheckReport>,
    /// Notes and warnings for stderr (without `--quiet`).
    pub warnings: Vec<String>,
    /// The summary.
    pub summary: Summary,
    /// What to print on stdout (the text summary, or the JSON object with `--json`).
    pub text: String,
}

impl PlanOutcome {
    /// The check of the first mission (the plan's own path).
    pub fn check(&self) -> Option<&CheckReport> {
        self.checks.first()
    }
}

/// Runs `isoc plan`: plans, writes the requested files, prints the summary.
pub fn run(args: &PlanArgs) -> Result<(), Error> {
    let outcome = execute(args)?;
    if !args.quiet {
        for w in &outcome.warnings {
            eprint_line(w);
        }
        // A closed stdout (`isoc plan ... | head -1`) is not an error worth a panic.
        let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), outcome.text.as_bytes());
    }
    if args.check {
        if let Some(rep) = outcome.checks.iter().find(|r| !r.collision_free()) {
            return Err(Error::CheckFailed {
                map: shown(&args.map),
                violations: rep.violation_count,
                min_clearance_px: rep.min_clearance_px,
            });
        }
    }
    Ok(())
}

/// The inputs of a plan run, for the output check.
fn inputs(map: &Path) -> Vec<Input> {
    mapio::input_files(map)
        .into_iter()
        .enumerate()
        .map(|(i, path)| Input { what: if i == 0 { "the map" } else { "the map's image" }, path })
        .collect()
}

fn outputs(args: &PlanArgs) -> Vec<Output<'_>> {
    [("-o", &args.output), ("--svg", &args.svg), ("--png", &args.png)]
        .into_iter()
        .filter_map(|(option, p)| p.as_deref().map(|path| Output { option, path }))
        .collect()
}

/// Refuses robot widths the planner cannot serve, before planning: under
/// [`MIN_ROBOT_WIDTH_PX`], wider than the map, or so narrow that the beam has more main lines
/// than the planner can order.
pub fn check_robot_width(
    width: Length,
    robot_px: f64,
    map: &Path,
    (mw, mh): (usize, usize),
) -> Result<(), Error> {
    if !(robot_px.is_finite() && robot_px > 0.0) {
        return Err(Error::Usage(format!("robot width {width} is not a positive size")));
    }
    if robot_px < MIN_ROBOT_WIDTH_PX {
        let on_map = match width {
            Length::Px(_) => String::new(),
            Length::Mm(_) => format!(" = {} px on this map", Length::Px(robot_px)),
        };
        return Err(Error::Usage(format!(
            "robot width {width}{on_map} is under the {MIN_ROBOT_WIDTH_PX} px the planner needs \
             (the main lines are one robot width apart); was another unit meant (px, mm, m)?"
        )));
    }
    if robot_px > mw.min(mh) as f64 {
        return Err(Error::Usage(format!(
            "robot width {} px is wider than the map '{}' ({mw} x {mh} px)",
            round_to(robot_px, 2),
            shown(map)
        )));
    }
    // Every main line holds at least one main segment; the diagonal bounds the beam's extent.
    let lines = ((mw as f64).hypot(mh as f64) / robot_px).ceil() as u64 + 1;
    if lines > MAX_ORDER_SEGMENTS as u64 {
        return Err(Error::Usage(format!(
            "robot width {} px gives up to {lines} main lines across the {mw} x {mh} px map, more \
             than the {MAX_ORDER_SEGMENTS} segments the planner can order",
            round_to(robot_px, 4)
        )));
    }
    Ok(())
}

/// Which resolution applies, and whether the scale is known (not the default).
fn resolution(args: &PlanArgs, map: &Map, warnings: &mut Vec<String>) -> Scale {
    match (args.resolution, map.resolution_mm_per_px()) {
        (Some(r), Some(y)) if (r - y).abs() > 1e-9 * y => {
            warnings.push(format!(
                "warning: --resolution {r} mm/px overrides the map's resolution of {y} mm/px"
            ));
            Scale { mm_per_px: r, known: true }
        }
        (Some(r), _) => Scale { mm_per_px: r, known: true },
        (None, Some(y)) => Scale { mm_per_px: y, known: true },
        (None, None) => Scale { mm_per_px: DEFAULT_RESOLUTION_MM_PER_PX, known: false },
    }
}

fn plan_error(
    args: &PlanArgs,
    error: PlanError,
    start: Option<(f64, f64)>,
    robot_px: f64,
    margin_px: f64,
) -> Error {
    let context = match start {
        Some((x, y))
            if matches!(
                error,
                PlanError::StartInObstacle
                    | PlanError::StartOutsideMap
                    | PlanError::StartTooCloseToObstacle
            ) =>
        {
            format!(
                " (start {x}, {y} px; robot width {} px, margin {} px)",
                round_to(robot_px, 2),
                round_to(margin_px, 2)
            )
        }
        _ => String::new(),
    };
    Error::Plan { map: shown(&args.map), error, context }
}

/// Plans and writes files; returns what to print.
pub fn execute(args: &PlanArgs) -> Result<PlanOutcome, Error> {
    // Nothing is written over an input, nor two outputs into one file: refused before loading.
    refuse_clashes(&inputs(&args.map), &outputs(args))?;
    let mut warnings = Vec::new();
    let map = mapio::load(&args.map)?;
    let map_sha256 = maphash::content_sha256(&map);
    let scale = resolution(args, &map, &mut warnings);
    let res = scale.mm_per_px;
    let robot_px = args.robot_width.to_px(res);
    let margin_px = args.margin.to_px(res);
    let (mw, mh) = (map.width(), map.height());
    check_map_size(mw, mh).map_err(|error| Error::Plan {
        map: shown(&args.map),
        error,
        context: String::new(),
    })?;
    check_robot_width(args.robot_width, robot_px, &args.map, (mw, mh))?;
    if robot_px + 2.0 * margin_px > mw.min(mh) as f64 {
        return Err(Error::Usage(format!(
            "robot width {} px with a margin of {} px on each side is wider than the map '{}' \
             ({mw} x {mh} px)",
            round_to(robot_px, 2),
            round_to(margin_px, 2),
            shown(&args.map)
        )));
    }
    let frame = MapFrame::new(map.origin().unwrap_or_default(), res, mh);
    let start = args.start.map(|p| match p {
        StartPoint::Px(x, y) => (x, y),
        StartPoint::Metres(x, y) => frame.to_pixel((x, y)),
    });
    if let Some((x, y)) = start {
        if !(x >= 0.0 && y >= 0.0 && x < mw as f64 && y < mh as f64) {
            let given = args.start.map(|p| p.to_string()).unwrap_or_default();
            return Err(Error::Usage(format!(
                "start ({given}) is outside the map '{}' (0 <= x < {mw}, 0 <= y < {mh} px){}",
                shown(&args.map),
                match args.start {
                    Some(StartPoint::Metres(..)) => format!(" : it is pixel ({x:.1}, {y:.1})"),
                    _ => String::new(),
                }
            )));
        }
    }
    let unknown_px = map.unknown_px();
    let map = match args.unknown {
        UnknownArg::Free => map.with_unknown_free(),
        UnknownArg::Obstacle => map,
    };
    let params = PlanParams {
        robot_width_px: robot_px as f32,
        approach: args.approach.into(),
        start: start.map(|(x, y)| Point::new(x as f32, y as f32)),
        min_obstacle_area_px: args.min_obstacle_area,
        angle_deg: args.angle.map(|a| a as f32),
        turn_cost_px_per_rad: args.objective.turn_cost_px_per_rad(&Drive::khepera3(), res),
        margin_px: margin_px as f32,
        coverage_goal_pct: args.coverage_goal,
    };
    let planned =
        plan_map(&map, &params).map_err(|e| plan_error(args, e, start, robot_px, margin_px))?;
    note_workspace(&planned, &params, &mut warnings);

    // The map as planned (the speck filter applied independently), its regions, and with
    // --all-regions a plan of every other one.
    let map =
        if args.min_obstacle_area > 0 { map.without_specks(args.min_obstacle_area).0 } else { map };
    let survey = regions::survey(&map, robot_px, margin_px);
    let start_px = (f64::from(planned.summary.start.x), f64::from(planned.summary.start.y));
    let covered = survey.region_of(&map, robot_px, margin_px, start_px);
    let mut runs = vec![planned];
    if args.all_regions {
        for (i, r) in survey.regions.iter().enumerate() {
            if Some(i) == covered {
                continue;
            }
            let p = PlanParams {
                start: Some(Point::new(r.start_px.0 as f32, r.start_px.1 as f32)),
                ..params
            };
            match plan_map(&map, &p) {
                Ok(planned) => {
                    note_workspace(&planned, &p, &mut warnings);
                    runs.push(planned);
                }
                Err(e) => warnings.push(format!(
                    "warning: region {} (start {}, {} px) could not be planned: {e}",
                    i + 1,
                    r.start_px.0,
                    r.start_px.1
                )),
            }
        }
    }

    let ctx = Ctx { args, map: &map, robot_px, margin_px, map_sha256, scale, frame, unknown_px };
    let plan = plan_file(&ctx, &runs);
    if plan.stats.skipped > 0 {
        warnings.push(format!(
            "warning: the planner could not reach {} segments or targets; they are left out",
            plan.stats.skipped
        ));
    }
    let left_out = left_out(&ctx, &survey, covered, args.all_regions);
    if let Some(w) = summary::left_out_warning(&left_out, &survey, covered, args.all_regions) {
        warnings.push(w);
    }
    // Said when the plan is made, not first at the robot: `isoc send` refuses a margin below
    // what the drive can hold.
    if let Some(note) = crate::preflight::plan_note(&plan) {
        warnings.push(note);
    }

    // The independent check: needed for pictures (covered, missed, unreachable cells).
    let need_check = args.check || args.svg.is_some() || args.png.is_some();
    let checked: Vec<(CheckReport, Masks)> = if need_check {
        (1..=plan.mission_count())
            .filter_map(|n| plan.mission(n).ok())
            .map(|m| check::check_with_masks(&map, robot_px, margin_px, &m.points_px()))
            .collect()
    } else {
        Vec::new()
    };

    write_outputs(&ctx, &plan, &checked)?;
    let checks: Vec<CheckReport> = checked.into_iter().map(|(r, _)| r).collect();
    let summary = Summary::new(summary::Parts {
        plan: &plan,
        map: &map,
        runs: &runs,
        info: ctx.summary_info(),
        survey: &survey,
        covered,
        left_out,
        checks: args.check.then_some(&checks[..]),
        warnings: &warnings,
        written: written(args),
    });
    let text = if args.json {
        let mut t = summary.to_json();
        t.push('\n');
        t
    } else {
        summary::text(&summary, &plan, args.output.is_none())
    };
    Ok(PlanOutcome { plan, checks, warnings, summary, text })
}

fn written(args: &PlanArgs) -> Vec<(&'static str, String)> {
    [("plan", &args.output), ("svg", &args.svg), ("png", &args.png)]
        .into_iter()
        .filter_map(|(what, p)| p.as_ref().map(|p| (what, p.display().to_string())))
        .collect()
}

fn note_workspace(planned: &Planned, params: &PlanParams, warnings: &mut Vec<String>) {
    let st = &planned.summary.stats;
    if planned.replans > 0 {
        warnings.push(format!(
            "note: completion needed more room than the default workspace: planned again with \
             room for {} main segments and completion items ({} KiB of workspace{})",
            planned.items,
            planned.workspace_bytes.div_ceil(1024),
            if planned.replans > 1 {
                format!(", {} times", planned.replans)
            } else {
                String::new()
            }
        ));
    }
    if st.completion_capped {
        warnings.push(format!(
            "warning: coverage {:.2} % is below the goal of {} %: completion ran out of room for \
             items even with {}",
            st.coverage_pct, params.coverage_goal_pct, planned.items
        ));
    }
    if st.route_budget_exceeded > 0 {
        warnings.push(format!(
            "warning: the router ran out of room for {} segments or targets; they are left out",
            st.route_budget_exceeded
        ));
    }
}

/// What the plan file and the summary are built from.
struct Ctx<'a> {
    args: &'a PlanArgs,
    map: &'a Map,
    robot_px: f64,
    margin_px: f64,
    /// [`maphash::content_sha256`] of the map as read from the file.
    map_sha256: String,
    scale: Scale,
    frame: MapFrame,
    unknown_px: usize,
}

impl Ctx<'_> {
    fn summary_info(&self) -> summary::Info {
        summary::Info {
            scale: self.scale,
            frame: self.frame,
            unknown: self.args.unknown,
            unknown_px: self.unknown_px,
        }
    }
}

/// The regions the plan leaves out (all but the covered one, unless every region is planned).
fn left_out(ctx: &Ctx, survey: &Survey, covered: Option<usize>, all: bool) -> Vec<LeftOut> {
    if all {
        return Vec::new();
    }
    let px_area = (ctx.scale.mm_per_px / 1000.0).powi(2);
    survey
        .regions
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != covered)
        .map(|(i, r)| LeftOut {
            region: i + 1,
            coverable_px: r.coverable_px,
            area_m2: ctx.scale.known.then(|| round_to(r.coverable_px as f64 * px_area, 4)),
            share_pct: round_to(survey.share_pct(i), 3),
            start_px: [r.start_px.0, r.start_px.1],
            start_m: {
                let m = ctx.frame.to_map(r.start_px);
                let d = ctx.frame.decimals() as i32;
                [round_to(m.0, d), round_to(m.1, d)]
            },
        })
        .collect()
}

/// The path of one plan in the plan file's terms.
struct Body {
    angle_deg: f64,
    start_px: [f64; 2],
    start_m: [f64; 2],
    start_heading_deg: f64,
    start_yaw_deg: f64,
    px: Vec<[f64; 2]>,
    mm: Vec<[f64; 2]>,
    m: Vec<[f64; 2]>,
    legs: Vec<Leg>,
    stats: PlanStats,
}

/// The waypoint coordinate as the shortest decimal that reads back as the planner's `f32`: the
/// exact clearance the planner proved holds for the file's numbers (to within half an `f32`
/// step), without the noise digits of the `f64` widening.
fn shortest(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(f64::from(v))
}

/// Decimal places of `waypoints_m`: nanometres.
const METRE_DECIMALS: i32 = 9;

fn body(ctx: &Ctx, planned: &Planned, start_heading: Option<f64>) -> Body {
    let res = ctx.scale.mm_per_px;
    let s = &planned.summary;
    let st = &s.stats;
    let px: Vec<[f64; 2]> =
        planned.waypoints.iter().map(|w| [shortest(w.p.x), shortest(w.p.y)]).collect();
    let mm: Vec<[f64; 2]> =
        px.iter().map(|p| [round_to(p[0] * res, 2), round_to(p[1] * res, 2)]).collect();
    let in_m = |p: [f64; 2]| {
        let (x, y) = ctx.frame.to_map((p[0], p[1]));
        [round_to(x, METRE_DECIMALS), round_to(y, METRE_DECIMALS)]
    };
    let m: Vec<[f64; 2]> = px.iter().map(|&p| in_m(p)).collect();
    let legs: Vec<Leg> = planned
        .waypoints
        .iter()
        .skip(1)
        .map(|w| match w.leg {
            LegKind::Main => Leg::Main,
            LegKind::Auxiliary => Leg::Aux,
        })
        .collect();
    let first_heading = px
        .windows(2)
        .find_map(|w| heading_deg((w[0][0], w[0][1]), (w[1][0], w[1][1])))
        .unwrap_or(0.0);
    let heading = start_heading.unwrap_or(first_heading).rem_euclid(360.0);
    let yaw = ctx.frame.heading_to_map(heading.to_radians()).to_degrees().rem_euclid(360.0);
    let start_px = [shortest(s.start.x), shortest(s.start.y)];
    let length_px = f64::from(st.length_px);
    Body {
        angle_deg: round_to(f64::from(s.angle_rad).to_degrees(), 3),
        start_px,
        start_m: in_m(start_px),
        start_heading_deg: round_to(heading, 3),
        start_yaw_deg: round_to(yaw, 3),
        px,
        mm,
        m,
        legs,
        stats: PlanStats {
            length_px: round_to(length_px, 2),
            length_mm: round_to(length_px * res, 1),
            main_length_px: round_to(f64::from(st.main_length_px), 2),
            aux_length_px: round_to(f64::from(st.aux_length_px), 2),
            coverage_pct: round_to(f64::from(st.coverage_pct), 3),
            coverable_px: u64::from(st.coverable_px),
            covered_px: u64::from(st.covered_px),
            free_px: u64::from(st.free_px),
            unreachable_px: u64::from(st.unreachable_px),
            turns: u64::from(st.turns),
            turning_deg: round_to(f64::from(st.turning_rad).to_degrees(), 1),
            main_segments: u64::from(st.main_segments),
            regions: u64::from(st.regions),
            plan_ms: round_to(planned.plan_ms, 3),
            workspace_bytes: planned.workspace_bytes as u64,
            extra_targets: u64::from(st.extra_targets),
            skipped: u64::from(st.skipped),
            specks_removed: u64::from(st.specks_removed),
        },
    }
}

fn plan_file(ctx: &Ctx, runs: &[Planned]) -> PlanFile {
    let args = ctx.args;
    let first = body(ctx, &runs[0], args.start_heading);
    let missions = args.all_regions.then(|| {
        runs.iter()
            .enumerate()
            .map(|(i, p)| {
                let b = if i == 0 { body(ctx, p, args.start_heading) } else { body(ctx, p, None) };
                Mission {
                    mission: i as u32 + 1,
                    angle_deg: b.angle_deg,
                    start_px: b.start_px,
                    start_m: b.start_m,
                    start_heading_deg: b.start_heading_deg,
                    start_yaw_deg: b.start_yaw_deg,
                    waypoints_px: b.px,
                    waypoints_mm: b.mm,
                    waypoints_m: b.m,
                    legs: b.legs,
                    stats: b.stats,
                }
            })
            .collect()
    });
    PlanFile {
        version: PLAN_FILE_VERSION,
        approach: runs[0].summary.approach.name().to_string(),
        objective: args.objective.name().to_string(),
        angle_deg: first.angle_deg,
        robot_width_px: round_to(ctx.robot_px, 4),
        margin_px: round_to(ctx.margin_px, 4),
        coverage_goal_pct: shortest(args.coverage_goal),
        resolution_mm_per_px: ctx.scale.mm_per_px,
        map: MapInfo {
            path: shown(&args.map),
            width: ctx.map.width() as u32,
            height: ctx.map.height() as u32,
            content_sha256: Some(ctx.map_sha256.clone()),
            min_obstacle_area: args.min_obstacle_area,
        },
        start_px: first.start_px,
        start_heading_deg: first.start_heading_deg,
        waypoints_px: first.px,
        waypoints_mm: first.mm,
        legs: first.legs,
        stats: first.stats,
        frame: Some(MAP_FRAME_ID.to_string()),
        origin: Some(ctx.frame.origin.to_array()),
        unknown_cells: Some(args.unknown.name().to_string()),
        start_m: Some(first.start_m),
        start_yaw_deg: Some(first.start_yaw_deg),
        waypoints_m: Some(first.m),
        missions,
        scale: Some(
            match (ctx.scale.known, args.resolution) {
                (false, _) => "assumed",
                (true, Some(_)) => "given",
                (true, None) => "map",
            }
            .to_string(),
        ),
    }
}

/// The picture of the plan, as SVG.
fn draw(ctx: &Ctx, plan: &PlanFile, checked: &[(CheckReport, Masks)]) -> String {
    let header = summary::picture_header(plan, &ctx.summary_info());
    let missions: Vec<PlanFile> =
        (1..=plan.mission_count()).filter_map(|n| plan.mission(n).ok()).collect();
    let paths: Vec<Vec<(f64, f64)>> = missions.iter().map(PlanFile::points_px).collect();
    let tracks: Vec<Track> =
        paths.iter().zip(&missions).map(|(p, m)| Track { path: p, legs: &m.legs }).collect();
    // One picture of every mission: the union of their covered and coverable cells.
    let mut masks = checked[0].1.clone();
    for (_, m) in &checked[1..] {
        for (a, b) in masks.covered.iter_mut().zip(&m.covered) {
            *a |= *b;
        }
        for (a, b) in masks.coverable.iter_mut().zip(&m.coverable) {
            *a |= *b;
        }
    }
    let scene = Scene {
        map: ctx.map,
        masks: &masks,
        robot_width_px: plan.robot_width_px,
        tracks: &tracks,
        header: &header,
        scale: ctx.scale,
    };
    svg::render(&scene)
}

/// Writes `-o`, `--svg` and `--png` all or none ([`safe_write`]): every picture is rendered
/// and every destination staged before any file is replaced.
fn write_outputs(
    ctx: &Ctx,
    plan: &PlanFile,
    checked: &[(CheckReport, Masks)],
) -> Result<(), Error> {
    let args = ctx.args;
    let json = args.output.as_ref().map(|_| plan.file_text());
    let doc = match args.svg.is_some() || args.png.is_some() {
        true => Some(draw(ctx, plan, checked)),
        false => None,
    };
    let png_bytes = match (&args.png, &doc) {
        (Some(out), Some(doc)) => Some(png::render(doc).map_err(|e| Error::Write {
            path: out.clone(),
            source: match e {
                png::RenderError::Io(io) => io,
                other => std::io::Error::other(other.to_string()),
            },
        })?),
        _ => None,
    };
    let mut outs = Vec::new();
    if let (Some(path), Some(text)) = (&args.output, &json) {
        outs.push(Contents { option: "-o", path, bytes: text.as_bytes() });
    }
    if let (Some(path), Some(doc)) = (&args.svg, &doc) {
        outs.push(Contents { option: "--svg", path, bytes: doc.as_bytes() });
    }
    if let (Some(path), Some(bytes)) = (&args.png, &png_bytes) {
        outs.push(Contents { option: "--png", path, bytes });
    }
    safe_write::write_all_or_none(&outs)?;
    Ok(())
}
