//! `isoc plan`: plan a coverage path over a map, write it as JSON, draw it as SVG / PNG.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use isoc_core::grid::regions::MAX_SPECK_AREA;
use isoc_core::plan::{Approach, LegKind, PlanParams};
use isoc_core::Point;

use crate::bench::{Drive, Objective};
use crate::check::{self, CheckReport, Masks};
use crate::error::{eprint_line, Error};
use crate::mapio::{self, Map};
use crate::planio::{heading_deg, round_to, Leg, MapInfo, PlanFile, PlanStats, PLAN_FILE_VERSION};
use crate::planning::{check_map_size, plan_map, Planned};
use crate::raster;
use crate::scene::Scene;
use crate::svg;
use crate::units::{parse_margin, parse_point, Length};

/// Millimetres per pixel when neither the map nor `--resolution` says (a 130 mm Khepera III is
/// 17 px).
pub const DEFAULT_RESOLUTION_MM_PER_PX: f64 = 7.65;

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
a ROS map_server YAML file is read with ROS's thresholds (unknown cells are obstacles).

Exit codes: 0 planned; 2 bad arguments or unusable input; 1 planning or output failure.")]
pub struct PlanArgs {
    /// The map: PNG or PGM image (white free, black obstacle) or ROS map_server YAML.
    #[arg(value_name = "MAP")]
    pub map: PathBuf,

    /// Robot (disc) diameter, also the spacing of the main lines: 17, 17px, 130mm, 13cm, 0.13m
    /// (a plain number is pixels).
    #[arg(long, short = 'w', value_name = "N[px|mm]", allow_hyphen_values = true)]
    pub robot_width: Length,

    /// Safety margin the robot's body keeps from every obstacle, beyond touching: 10mm, 1.5px,
    /// 0.02m [default: 0, the body may touch a wall]. Real robots drift: 10-20 mm is typical.
    #[arg(long, value_name = "N[px|mm|m]", value_parser = parse_margin, default_value = "0")]
    pub margin: Length,

    /// Millimetres per pixel [default: the YAML map's resolution, else 7.65]. Overrides a YAML
    /// map's resolution.
    #[arg(long, value_name = "MM_PER_PX", value_parser = positive, allow_hyphen_values = true)]
    pub resolution: Option<f64>,

    /// How the beam of main lines is oriented.
    #[arg(long, short = 'a', value_enum, default_value_t = ApproachArg::Auto)]
    pub approach: ApproachArg,

    /// Start position X,Y in pixels [default: a corner of the largest region].
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub start: Option<(f64, f64)>,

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

    /// Write the plan as JSON to this file (without it, a summary is printed).
    #[arg(long, short = 'o', value_name = "plan.json")]
    pub output: Option<PathBuf>,

    /// Draw the plan as SVG.
    #[arg(long, value_name = "plan.svg")]
    pub svg: Option<PathBuf>,

    /// Draw the plan as PNG.
    #[arg(long, value_name = "plan.png")]
    pub png: Option<PathBuf>,

    /// Also verify the path with the independent checker (collisions, coverage) and print its
    /// figures; exit 1 if it finds a collision.
    #[arg(long)]
    pub check: bool,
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
    /// The independent check, when it ran (with `--check`, `--svg` or `--png`).
    pub check: Option<CheckReport>,
    /// What to print.
    pub text: String,
}

/// Runs `isoc plan`: plans, writes the requested files, prints the summary.
pub fn run(args: &PlanArgs) -> Result<(), Error> {
    let outcome = execute(args)?;
    // A closed stdout (`isoc plan ... | head -1`) is not an error worth a panic.
    let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), outcome.text.as_bytes());
    if let Some(rep) = &outcome.check {
        if args.check && !rep.collision_free() {
            return Err(Error::CheckFailed {
                map: shown(&args.map),
                violations: rep.violation_count,
                min_clearance_px: rep.min_clearance_px,
            });
        }
    }
    Ok(())
}

/// Plans and writes files; returns what to print.
pub fn execute(args: &PlanArgs) -> Result<PlanOutcome, Error> {
    let map = mapio::load(&args.map)?;
    let resolution = match (args.resolution, map.resolution_mm_per_px()) {
        (Some(r), Some(y)) if (r - y).abs() > 1e-9 * y => {
            eprint_line(&format!(
                "warning: --resolution {r} mm/px overrides the map's resolution of {y} mm/px"
            ));
            r
        }
        (Some(r), _) => r,
        (None, Some(y)) => y,
        (None, None) => DEFAULT_RESOLUTION_MM_PER_PX,
    };
    let robot_px = args.robot_width.to_px(resolution);
    if !(robot_px.is_finite() && robot_px > 0.0) {
        return Err(Error::Usage(format!(
            "robot width {} is not a positive size",
            args.robot_width
        )));
    }
    let margin_px = args.margin.to_px(resolution);
    let (mw, mh) = (map.width(), map.height());
    check_map_size(mw, mh).map_err(|error| Error::Plan {
        map: shown(&args.map),
        error,
        context: String::new(),
    })?;
    if robot_px + 2.0 * margin_px > mw.min(mh) as f64 {
        return Err(Error::Usage(format!(
            "robot width {} px with a margin of {} px on each side is wider than the map '{}' \
             ({mw} x {mh} px)",
            round_to(robot_px, 2),
            round_to(margin_px, 2),
            shown(&args.map)
        )));
    }
    if let Some((x, y)) = args.start {
        if x < 0.0 || y < 0.0 || x >= mw as f64 || y >= mh as f64 {
            return Err(Error::Usage(format!(
                "start ({x}, {y}) is outside the map '{}' (0 <= x < {mw}, 0 <= y < {mh})",
                shown(&args.map)
            )));
        }
    }
    let params = PlanParams {
        robot_width_px: robot_px as f32,
        approach: args.approach.into(),
        start: args.start.map(|(x, y)| Point::new(x as f32, y as f32)),
        min_obstacle_area_px: args.min_obstacle_area,
        angle_deg: args.angle.map(|a| a as f32),
        turn_cost_px_per_rad: args.objective.turn_cost_px_per_rad(&Drive::khepera3(), resolution),
        margin_px: margin_px as f32,
        ..PlanParams::default()
    };
    let planned = plan_map(&map, &params).map_err(|error| Error::Plan {
        map: shown(&args.map),
        error,
        context: match args.start {
            Some((x, y))
                if matches!(
                    error,
                    isoc_core::plan::PlanError::StartInObstacle
                        | isoc_core::plan::PlanError::StartOutsideMap
                        | isoc_core::plan::PlanError::StartTooCloseToObstacle
                ) =>
            {
                format!(
                    " (start {x}, {y}; robot width {} px, margin {} px)",
                    round_to(robot_px, 2),
                    round_to(margin_px, 2)
                )
            }
            _ => String::new(),
        },
    })?;
    let plan = plan_file(&args.map, &map, robot_px, margin_px, resolution, args, &planned);
    let st = &planned.summary.stats;
    if planned.replans > 0 {
        eprint_line(&format!(
            "note: completion needed more room than the default workspace: planned again ({}x) \
             with room for {} main segments and completion items ({} KiB of workspace)",
            planned.replans,
            planned.items,
            planned.workspace_bytes.div_ceil(1024)
        ));
    }
    if st.completion_capped {
        eprint_line(&format!(
            "warning: coverage {:.2} % is below the goal of {} %: completion ran out of room for \
             items even with {}",
            st.coverage_pct, params.coverage_goal_pct, planned.items
        ));
    }
    if st.route_budget_exceeded > 0 {
        eprint_line(&format!(
            "warning: the router ran out of room for {} segments or targets; they are left out",
            st.route_budget_exceeded
        ));
    }
    if plan.stats.skipped > 0 {
        eprint_line(&format!(
            "warning: the planner could not reach {} segments or targets; they are left out",
            plan.stats.skipped
        ));
    }

    // The independent check: needed for pictures (unreachable shading, covered tint). It sees
    // the map the planner planned on: with the speck filter applied (independently).
    let need_check = args.check || args.svg.is_some() || args.png.is_some();
    let map = if args.min_obstacle_area > 0 && need_check {
        map.without_specks(args.min_obstacle_area).0
    } else {
        map
    };
    let checked =
        need_check.then(|| check::check_with_masks(&map, robot_px, margin_px, &plan.points_px()));

    if let Some(path) = &args.output {
        plan.save(path)?;
    }
    if args.svg.is_some() || args.png.is_some() {
        let masks: Option<&Masks> = checked.as_ref().map(|(_, m)| m);
        draw(args, &map, &plan, masks)?;
    }

    let mut text = String::new();
    if args.output.is_none() {
        text.push_str(&human_summary(&plan, &map, &planned));
    }
    let _ = writeln!(text, "{}", summary_line(&plan));
    if let Some((rep, _)) = &checked {
        if args.check {
            let _ = writeln!(text, "{}", check_line(rep, &plan));
        }
    }
    for (what, p) in [("plan", &args.output), ("svg", &args.svg), ("png", &args.png)] {
        if let Some(p) = p {
            let _ = writeln!(text, "wrote {what} {}", p.display());
        }
    }
    Ok(PlanOutcome { plan, check: checked.map(|(r, _)| r), text })
}

fn plan_file(
    map_path: &Path,
    map: &Map,
    robot_px: f64,
    margin_px: f64,
    resolution: f64,
    args: &PlanArgs,
    planned: &Planned,
) -> PlanFile {
    let start_heading = args.start_heading;
    let s = &planned.summary;
    let st = &s.stats;
    let px: Vec<[f64; 2]> =
        planned.waypoints.iter().map(|w| [shortest(w.p.x), shortest(w.p.y)]).collect();
    let mm: Vec<[f64; 2]> = px
        .iter()
        .map(|p| [round_to(p[0] * resolution, 2), round_to(p[1] * resolution, 2)])
        .collect();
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
    let length_px = f64::from(st.length_px);
    PlanFile {
        version: PLAN_FILE_VERSION,
        approach: s.approach.name().to_string(),
        objective: args.objective.name().to_string(),
        angle_deg: round_to(f64::from(s.angle_rad).to_degrees(), 3),
        robot_width_px: round_to(robot_px, 4),
        margin_px: round_to(margin_px, 4),
        resolution_mm_per_px: resolution,
        map: MapInfo {
            path: shown(map_path),
            width: map.width() as u32,
            height: map.height() as u32,
        },
        start_px: [shortest(s.start.x), shortest(s.start.y)],
        start_heading_deg: round_to(start_heading.unwrap_or(first_heading).rem_euclid(360.0), 3),
        waypoints_px: px,
        waypoints_mm: mm,
        legs,
        stats: PlanStats {
            length_px: round_to(length_px, 2),
            length_mm: round_to(length_px * resolution, 1),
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

/// `plan: auto, angle 90.00°, length 5234.2 px = 40.04 m, coverage 99.81 %, unreachable 744 px, 12.3 ms`
pub fn summary_line(p: &PlanFile) -> String {
    let s = &p.stats;
    format!(
        "plan: {}, angle {:.2}°, length {:.1} px = {:.2} m, coverage {:.2} %, unreachable {} px, {:.1} ms",
        p.approach,
        p.angle_deg,
        s.length_px,
        s.length_mm / 1000.0,
        s.coverage_pct,
        s.unreachable_px,
        s.plan_ms
    )
}

/// The waypoint coordinate as the shortest decimal that reads back as the planner's `f32`: the
/// exact clearance the planner proved holds for the file's numbers (to within half an `f32`
/// step), without the noise digits of the `f64` widening.
fn shortest(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(f64::from(v))
}

fn check_line(rep: &CheckReport, p: &PlanFile) -> String {
    let mm = p.resolution_mm_per_px;
    format!(
        "check: {} colliding pieces of {}; min clearance {:.4} px at ({:.2}, {:.2}) (leg {}), \
         required {:.4} px (radius {:.2} + margin {:.2}), largest overlap {:.4} px = {:.3} mm; \
         coverage {:.2} % ({} of {} coverable px; planner says {:.2} %)",
        rep.violation_count,
        rep.samples,
        rep.min_clearance_px,
        rep.min_clearance_at.0,
        rep.min_clearance_at.1,
        rep.min_clearance_leg,
        rep.required_clearance_px,
        rep.robot_width_px / 2.0,
        rep.margin_px,
        rep.max_overlap_px,
        rep.max_overlap_px * mm,
        rep.coverage_pct,
        rep.covered_coverable_px,
        rep.coverable_px,
        p.stats.coverage_pct
    )
}

fn human_summary(p: &PlanFile, map: &Map, planned: &Planned) -> String {
    let s = &p.stats;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "map         {} ({} x {} px, {} free px, {} mm/px)",
        p.map.path,
        p.map.width,
        p.map.height,
        map.free_px(),
        p.resolution_mm_per_px
    );
    let _ = writeln!(
        t,
        "robot       {} px = {:.1} mm wide",
        p.robot_width_px,
        p.robot_width_px * p.resolution_mm_per_px
    );
    let _ = writeln!(
        t,
        "orientation {} approach, main lines at {:.2}°, {} main segments, {} c-space region(s)",
        p.approach, p.angle_deg, s.main_segments, s.regions
    );
    let _ = writeln!(
        t,
        "path        {} waypoints from ({:.1}, {:.1}) heading {:.1}°, {:.1} px = {:.2} m (main {:.1}, aux {:.1} px)",
        p.waypoints_px.len(),
        p.start_px[0],
        p.start_px[1],
        p.start_heading_deg,
        s.length_px,
        s.length_mm / 1000.0,
        s.main_length_px,
        s.aux_length_px
    );
    let _ = writeln!(
        t,
        "turns       {} ({:.0}° in all); {} completion targets, {} specks removed",
        s.turns, s.turning_deg, s.extra_targets, s.specks_removed
    );
    if s.skipped > 0 {
        let _ = writeln!(t, "warning     {} segments or targets could not be reached", s.skipped);
    }
    let _ = writeln!(
        t,
        "coverage    {:.2} % ({} of {} coverable px), {} free px unreachable",
        s.coverage_pct, s.covered_px, s.coverable_px, s.unreachable_px
    );
    let _ = writeln!(
        t,
        "cost        {:.1} ms, workspace {:.1} KiB (+ {:.1} KiB output)",
        s.plan_ms,
        s.workspace_bytes as f64 / 1024.0,
        planned.output_bytes as f64 / 1024.0
    );
    let shown_n = 8.min(p.waypoints_px.len());
    let mut pts: Vec<String> =
        p.waypoints_px[..shown_n].iter().map(|w| format!("({:.1}, {:.1})", w[0], w[1])).collect();
    if p.waypoints_px.len() > shown_n {
        pts.push(format!("... {} more", p.waypoints_px.len() - shown_n));
    }
    let _ = writeln!(t, "waypoints   {}", pts.join(" "));
    let _ = writeln!(t, "(write the plan with -o plan.json, draw it with --svg / --png)");
    t
}

/// The header lines of pictures.
pub fn picture_header(p: &PlanFile) -> Vec<String> {
    let s = &p.stats;
    let name = Path::new(&p.map.path)
        .file_name()
        .map_or_else(|| p.map.path.clone(), |n| n.to_string_lossy().into_owned());
    vec![
        format!("isoc · {} · {} · main lines at {:.1}°", name, p.approach, p.angle_deg),
        format!(
            "length {:.0} px = {:.2} m · coverage {:.2} %",
            s.length_px,
            s.length_mm / 1000.0,
            s.coverage_pct
        ),
        format!(
            "{} turns · unreachable {} px · robot {} px = {:.0} mm",
            s.turns,
            s.unreachable_px,
            p.robot_width_px,
            p.robot_width_px * p.resolution_mm_per_px
        ),
    ]
}

fn draw(args: &PlanArgs, map: &Map, plan: &PlanFile, masks: Option<&Masks>) -> Result<(), Error> {
    let header = picture_header(plan);
    let path = plan.points_px();
    let scene = Scene {
        map,
        masks,
        robot_width_px: plan.robot_width_px,
        path: &path,
        legs: &plan.legs,
        header: &header,
    };
    if let Some(out) = &args.svg {
        std::fs::write(out, svg::render(&scene))
            .map_err(|source| Error::Write { path: out.clone(), source })?;
    }
    if let Some(out) = &args.png {
        raster::save_png(&raster::render(&scene), out)
            .map_err(|source| Error::Write { path: out.clone(), source })?;
    }
    Ok(())
}
