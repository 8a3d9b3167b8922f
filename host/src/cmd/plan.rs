//! `isoc plan`: plan a coverage path over a map, write it as JSON, draw it as SVG / PNG.
//!
//! The order of the work: refuse outputs that name an input, load the map (only regular files,
//! sizes checked first), refuse robot widths the planner cannot serve, plan, survey the map's
//! regions (and with `--all-regions` plan each one as its own mission), check independently,
//! write the files (all or none, each through a synced temporary renamed into place:
//! [`crate::outputs::safe_write`]), print the summary (text, or one JSON object with `--json`).

use std::path::Path;

use isoc_core::plan::{PlanError, PlanParams};
use isoc_core::tour::MAX_ORDER_SEGMENTS;
use isoc_core::Point;

use crate::checker::{self, CheckReport, Masks};
use crate::error::{eprint_line, Error};
use crate::maps::content_hash;
use crate::maps::map_frame::MapFrame;
use crate::maps::reachable::{self, Survey};
use crate::maps::{self, Map};
use crate::outputs::safe_write::{self, Contents};
use crate::outputs::{refuse_clashes, Input, Output};
use crate::pictures::scene::{Scale, Scene, Track};
use crate::pictures::{png, svg};
use crate::planfile::{round_to, PlanFile};
use crate::planner::drive_model::Drive;
use crate::planner::{check_map_size, plan_map, Planned};
use crate::units::{Length, Point as StartPoint};

mod args;
mod plan_file;
pub mod summary;

pub use args::{ApproachArg, PlanArgs, UnknownArg};
use plan_file::plan_file;
use summary::{LeftOut, Summary};

/// Millimetres per pixel when neither the map nor `--resolution` says (a 130 mm Khepera III is
/// 17 px).
pub const DEFAULT_RESOLUTION_MM_PER_PX: f64 = 7.65;

/// Narrowest robot planned, pixels: below two pixels a disc does not span a pixel's diagonal,
/// the main lines crowd the map, and the width was almost surely given in the wrong unit.
pub const MIN_ROBOT_WIDTH_PX: f64 = 2.0;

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
    maps::input_files(map)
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
    let map = maps::load(&args.map)?;
    let map_sha256 = content_hash::content_sha256(&map);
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
    let survey = reachable::survey(&map, robot_px, margin_px);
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
    if let Some(note) = crate::robot::preflight::plan_note(&plan) {
        warnings.push(note);
    }

    // The independent check: needed for pictures (covered, missed, unreachable cells).
    let need_check = args.check || args.svg.is_some() || args.png.is_some();
    let checked: Vec<(CheckReport, Masks)> = if need_check {
        (1..=plan.mission_count())
            .filter_map(|n| plan.mission(n).ok())
            .map(|m| checker::check_with_masks(&map, robot_px, margin_px, &m.points_px()))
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
    /// [`content_hash::content_sha256`] of the map as read from the file.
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
