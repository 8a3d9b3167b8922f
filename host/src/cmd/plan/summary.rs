//! What `isoc plan` tells its user: the summary (as text, or as one JSON object with
//! `--json`), the warning about regions a plan leaves out, and the header of the pictures.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::UnknownArg;
use crate::checker::CheckReport;
use crate::maps::map_frame::{MapFrame, MAP_FRAME_ID};
use crate::maps::reachable::{Survey, LEFT_OUT_REPORT_PCT};
use crate::maps::Map;
use crate::pictures::scene::Scale;
use crate::planfile::{PlanFile, PlanStats};
use crate::planner::Planned;

/// Facts about the map beside the plan file.
#[derive(Clone, Copy, Debug)]
pub struct Info {
    /// The scale planned with.
    pub scale: Scale,
    /// The map frame.
    pub frame: MapFrame,
    /// How unknown cells were planned.
    pub unknown: UnknownArg,
    /// Unknown cells of the map.
    pub unknown_px: usize,
}

/// A region the plan leaves out.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeftOut {
    /// Its number in the survey (1: the region with the most coverable space).
    pub region: usize,
    /// Free pixels a robot in it could cover.
    pub coverable_px: u64,
    /// Their area, m² (when the scale is known).
    pub area_m2: Option<f64>,
    /// Their share of the map's coverable space, percent.
    pub share_pct: f64,
    /// A start inside it that `--start` accepts, pixels.
    pub start_px: [f64; 2],
    /// The same start in the map frame, metres.
    pub start_m: [f64; 2],
}

/// The regions of the map, as the summary reports them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegionsSummary {
    /// Regions of the c-space in all.
    pub count: u32,
    /// The region the plan covers (its number in the survey), if found.
    pub covered_region: Option<usize>,
    /// Its share of the map's coverable free space, percent.
    pub covered_share_pct: f64,
    /// Free pixels some region can cover.
    pub coverable_px: u64,
    /// The regions left out (none when every region is planned).
    pub left_out: Vec<LeftOut>,
}

/// One mission of a plan of every region.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionSummary {
    /// Its number (`isoc send --mission N`).
    pub mission: usize,
    /// Start, pixels.
    pub start_px: [f64; 2],
    /// Start, metres (map frame).
    pub start_m: [f64; 2],
    /// Waypoints.
    pub waypoints: usize,
    /// Path length, metres.
    pub length_m: f64,
    /// Coverage of its region, percent (the planner's figure).
    pub coverage_pct: f64,
    /// Coverable pixels of its region.
    pub coverable_px: u64,
}

/// The independent check's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckSummary {
    /// Pieces of the path closer to an obstacle than `w/2 + margin` (exact geometry).
    pub colliding_pieces: usize,
    /// Pieces measured.
    pub pieces: usize,
    /// Least exact clearance of the path, pixels.
    pub min_clearance_px: f64,
    /// Where the path comes closest to an obstacle, pixels.
    pub min_clearance_at_px: [f64; 2],
    /// The clearance required: `w/2 + margin`, pixels.
    pub required_clearance_px: f64,
    /// Largest overlap of the body (with its margin) with an obstacle, pixels.
    pub max_overlap_px: f64,
    /// Coverage by the checker, percent.
    pub coverage_pct: f64,
    /// Coverable pixels by the checker.
    pub coverable_px: usize,
    /// Covered coverable pixels by the checker.
    pub covered_px: usize,
}

/// The summary of one `isoc plan` run (`--json` prints it as is).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The map file.
    pub map: String,
    /// Width, pixels.
    pub width_px: u32,
    /// Height, pixels.
    pub height_px: u32,
    /// Free pixels as planned.
    pub free_px: usize,
    /// Unknown cells of the map.
    pub unknown_px: usize,
    /// How they were planned: `obstacle` or `free`.
    pub unknown_cells: &'static str,
    /// Millimetres per pixel.
    pub resolution_mm_per_px: f64,
    /// Whether that scale is known (from the map or `--resolution`) rather than the default.
    pub scale_known: bool,
    /// The frame of the metres: `map`.
    pub frame: &'static str,
    /// Its origin `[x, y, yaw]`.
    pub origin: [f64; 3],
    /// Robot width, pixels.
    pub robot_width_px: f64,
    /// Robot width, millimetres.
    pub robot_width_mm: f64,
    /// Approach.
    pub approach: String,
    /// Objective.
    pub objective: String,
    /// Orientation of the main lines, degrees.
    pub angle_deg: f64,
    /// Start, pixels.
    pub start_px: [f64; 2],
    /// Start, metres (map frame).
    pub start_m: [f64; 2],
    /// Start heading, degrees (image frame).
    pub start_heading_deg: f64,
    /// Start heading, degrees (map frame).
    pub start_yaw_deg: f64,
    /// Waypoints of the path.
    pub waypoints: usize,
    /// Main legs as the pictures number them ([`crate::planfile::main_leg_runs`]): the main
    /// segments and the completion pieces driven as segments.
    pub main_legs: usize,
    /// The plan's figures.
    pub stats: PlanStats,
    /// Bytes of the output waypoint buffer.
    pub output_bytes: usize,
    /// The map's regions.
    pub regions: RegionsSummary,
    /// The missions of a plan of every region (empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub missions: Vec<MissionSummary>,
    /// The independent check of each mission (with `--check`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub check: Vec<CheckSummary>,
    /// Warnings and notes (also on stderr).
    pub warnings: Vec<String>,
    /// The files written: `plan`, `svg`, `png`.
    pub wrote: BTreeMap<&'static str, String>,
}

/// What a [`Summary`] is made of.
pub struct Parts<'a> {
    /// The plan file.
    pub plan: &'a PlanFile,
    /// The map as planned.
    pub map: &'a Map,
    /// The plans made (mission 1 first).
    pub runs: &'a [Planned],
    /// Facts about the map.
    pub info: Info,
    /// The map's regions.
    pub survey: &'a Survey,
    /// The region the plan covers.
    pub covered: Option<usize>,
    /// The regions left out.
    pub left_out: Vec<LeftOut>,
    /// The checks, when `--check` asked for them.
    pub checks: Option<&'a [CheckReport]>,
    /// Warnings and notes.
    pub warnings: &'a [String],
    /// Files written.
    pub written: Vec<(&'static str, String)>,
}

impl Summary {
    /// The summary of a run.
    pub fn new(p: Parts) -> Summary {
        let plan = p.plan;
        let missions = plan
            .missions
            .iter()
            .flatten()
            .map(|m| MissionSummary {
                mission: m.mission as usize,
                start_px: m.start_px,
                start_m: m.start_m,
                waypoints: m.waypoints_px.len(),
                length_m: m.stats.length_mm / 1000.0,
                coverage_pct: m.stats.coverage_pct,
                coverable_px: m.stats.coverable_px,
            })
            .collect();
        let check = p
            .checks
            .unwrap_or_default()
            .iter()
            .map(|r| CheckSummary {
                colliding_pieces: r.violation_count,
                pieces: r.samples,
                min_clearance_px: r.min_clearance_px,
                min_clearance_at_px: [r.min_clearance_at.0, r.min_clearance_at.1],
                required_clearance_px: r.required_clearance_px,
                max_overlap_px: r.max_overlap_px,
                coverage_pct: r.coverage_pct,
                coverable_px: r.coverable_px,
                covered_px: r.covered_coverable_px,
            })
            .collect();
        Summary {
            map: plan.map.path.clone(),
            width_px: plan.map.width,
            height_px: plan.map.height,
            free_px: p.map.free_px(),
            unknown_px: p.info.unknown_px,
            unknown_cells: p.info.unknown.name(),
            resolution_mm_per_px: plan.resolution_mm_per_px,
            scale_known: p.info.scale.known,
            frame: MAP_FRAME_ID,
            origin: p.info.frame.origin.to_array(),
            robot_width_px: plan.robot_width_px,
            robot_width_mm: plan.robot_width_px * plan.resolution_mm_per_px,
            approach: plan.approach.clone(),
            objective: plan.objective.clone(),
            angle_deg: plan.angle_deg,
            start_px: plan.start_px,
            start_m: plan.start_m.unwrap_or_default(),
            start_heading_deg: plan.start_heading_deg,
            start_yaw_deg: plan.start_yaw_deg.unwrap_or_default(),
            waypoints: plan.waypoints_px.len(),
            main_legs: plan.main_leg_count(),
            stats: plan.stats.clone(),
            output_bytes: p.runs.first().map_or(0, |r| r.output_bytes),
            regions: RegionsSummary {
                count: p.survey.count,
                covered_region: p.covered.map(|i| i + 1),
                covered_share_pct: p.covered.map_or(0.0, |i| p.survey.share_pct(i)),
                coverable_px: p.survey.coverable_px,
                left_out: p.left_out,
            },
            missions,
            check,
            warnings: p.warnings.to_vec(),
            wrote: p.written.into_iter().collect(),
        }
    }

    /// The summary as one line of JSON.
    pub fn to_json(&self) -> String {
        // Serialising plain data to a String cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// The warning for a plan that leaves regions out: when the covered region holds less than
/// [`LEFT_OUT_REPORT_PCT`] of the coverable free space (and not every region is planned).
pub fn left_out_warning(
    left_out: &[LeftOut],
    survey: &Survey,
    covered: Option<usize>,
    all_regions: bool,
) -> Option<String> {
    let share = covered.map_or(0.0, |i| survey.share_pct(i));
    if all_regions || left_out.is_empty() || share >= LEFT_OUT_REPORT_PCT {
        return None;
    }
    let mut w = format!(
        "warning: the plan covers one region of {}, {:.1} % of the coverable free space; {} region{} left out (plan one with --start, or every one with --all-regions):",
        survey.count,
        share,
        survey.count.saturating_sub(1),
        if survey.count == 2 { " is" } else { "s are" }
    );
    for l in left_out {
        let _ = write!(w, "\n  {}", left_out_line(l));
    }
    let unlisted = survey.count as usize - survey.regions.len();
    if unlisted > 0 {
        let _ = write!(w, "\n  ... and {unlisted} smaller regions");
    }
    Some(w)
}

fn left_out_line(l: &LeftOut) -> String {
    let area = match l.area_m2 {
        Some(a) => format!("{a:.2} m² ({} px)", l.coverable_px),
        None => format!("{} px", l.coverable_px),
    };
    format!(
        "region {}: {area}, {:.1} % of the coverable space, --start {},{} (= {}m,{}m)",
        l.region, l.share_pct, l.start_px[0], l.start_px[1], l.start_m[0], l.start_m[1]
    )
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

fn unknown_line(s: &Summary) -> String {
    match (s.unknown_px, s.unknown_cells) {
        (0, _) => "none".into(),
        (n, "free") => format!("{n} px, planned as free space (--unknown free)"),
        (n, _) => format!("{n} px, planned as obstacles (--unknown free plans through them)"),
    }
}

/// The summary as text: the full one when `full` (no `-o`), always the summary line, the
/// checker's figures with `--check`, and the files written.
pub fn text(s: &Summary, plan: &PlanFile, full: bool) -> String {
    let st = &s.stats;
    let mut t = String::new();
    if full {
        let _ = writeln!(
            t,
            "map         {} ({} x {} px, {} free px, {} mm/px{})",
            s.map,
            s.width_px,
            s.height_px,
            s.free_px,
            s.resolution_mm_per_px,
            if s.scale_known { "" } else { ", assumed" }
        );
        let _ = writeln!(t, "unknown     {}", unknown_line(s));
        let _ = writeln!(
            t,
            "frame       map: origin ({}, {}) m, yaw {} rad; start ({}, {}) m, yaw {:.1}°",
            s.origin[0], s.origin[1], s.origin[2], s.start_m[0], s.start_m[1], s.start_yaw_deg
        );
        let _ =
            writeln!(t, "robot       {} px = {:.1} mm wide", s.robot_width_px, s.robot_width_mm);
        let _ = writeln!(
            t,
            "orientation {} approach, main lines at {:.2}°, {} main segments, {} c-space region(s); {} main legs with the completion pieces (numbered in the pictures)",
            s.approach, s.angle_deg, st.main_segments, s.regions.count, s.main_legs
        );
        let _ = writeln!(
            t,
            "path        {} waypoints from ({:.1}, {:.1}) heading {:.1}°, {:.1} px = {:.2} m (main {:.1}, aux {:.1} px)",
            s.waypoints,
            s.start_px[0],
            s.start_px[1],
            s.start_heading_deg,
            st.length_px,
            st.length_mm / 1000.0,
            st.main_length_px,
            st.aux_length_px
        );
        let _ = writeln!(
            t,
            "turns       {} ({:.0}° in all); {} completion targets, {} specks removed",
            st.turns, st.turning_deg, st.extra_targets, st.specks_removed
        );
        if st.skipped > 0 {
            let _ =
                writeln!(t, "warning     {} segments or targets could not be reached", st.skipped);
        }
        let _ = writeln!(
            t,
            "coverage    {:.2} % ({} of {} coverable px), {} free px unreachable",
            st.coverage_pct, st.covered_px, st.coverable_px, st.unreachable_px
        );
        let r = &s.regions;
        let _ = writeln!(
            t,
            "regions     {} in all; the plan's holds {:.1} % of the coverable free space",
            r.count, r.covered_share_pct
        );
        for l in &r.left_out {
            let _ = writeln!(t, "  left out  {}", left_out_line(l));
        }
        let _ = writeln!(
            t,
            "cost        {:.1} ms, workspace {:.1} KiB (+ {:.1} KiB output)",
            st.plan_ms,
            st.workspace_bytes as f64 / 1024.0,
            s.output_bytes as f64 / 1024.0
        );
        let shown_n = 8.min(plan.waypoints_px.len());
        let mut pts: Vec<String> = plan.waypoints_px[..shown_n]
            .iter()
            .map(|w| format!("({:.1}, {:.1})", w[0], w[1]))
            .collect();
        if plan.waypoints_px.len() > shown_n {
            pts.push(format!("... {} more", plan.waypoints_px.len() - shown_n));
        }
        let _ = writeln!(t, "waypoints   {}", pts.join(" "));
        let _ = writeln!(t, "(write the plan with -o plan.json, draw it with --svg / --png)");
    }
    let _ = writeln!(t, "{}", summary_line(plan));
    for m in &s.missions {
        let _ = writeln!(
            t,
            "mission {}: start ({}, {}) px, {} waypoints, {:.2} m, coverage {:.2} % of {} px (isoc send --mission {})",
            m.mission, m.start_px[0], m.start_px[1], m.waypoints, m.length_m, m.coverage_pct, m.coverable_px, m.mission
        );
    }
    for (i, c) in s.check.iter().enumerate() {
        let which = if s.check.len() > 1 { format!(" (mission {})", i + 1) } else { String::new() };
        let _ = writeln!(
            t,
            "check{which}: {} colliding pieces of {}; min clearance {:.4} px at ({:.2}, {:.2}), required {:.4} px, largest overlap {:.4} px = {:.3} mm; coverage {:.2} % ({} of {} coverable px; planner says {:.2} %)",
            c.colliding_pieces,
            c.pieces,
            c.min_clearance_px,
            c.min_clearance_at_px[0],
            c.min_clearance_at_px[1],
            c.required_clearance_px,
            c.max_overlap_px,
            c.max_overlap_px * s.resolution_mm_per_px,
            c.coverage_pct,
            c.covered_px,
            c.coverable_px,
            if i == 0 { st.coverage_pct } else { s.missions.get(i).map_or(0.0, |m| m.coverage_pct) }
        );
    }
    for (what, p) in &s.wrote {
        let _ = writeln!(t, "wrote {what} {p}");
    }
    t
}

/// The header lines of pictures.
pub fn picture_header(p: &PlanFile, info: &Info) -> Vec<String> {
    // (a plan of every region: each mission's own figures, see `every_region_header`)
    let s = &p.stats;
    let name = Path::new(&p.map.path)
        .file_name()
        .map_or_else(|| p.map.path.clone(), |n| n.to_string_lossy().into_owned());
    let missions = match p.mission_count() {
        1 => String::new(),
        n => format!(" · {n} missions (every region)"),
    };
    // An image map without --resolution: the figures at the assumed scale, said so.
    let assumed = match info.scale.known {
        true => String::new(),
        false => format!(" (assumed {} mm/px)", p.resolution_mm_per_px),
    };
    let robot = format!(
        "robot {} px = {:.0} mm{assumed}",
        p.robot_width_px,
        p.robot_width_px * p.resolution_mm_per_px
    );
    let length = format!("length {:.0} px = {:.2} m", s.length_px, s.length_mm / 1000.0);
    let unknown = match (info.unknown_px, info.unknown) {
        (0, _) => String::new(),
        (n, UnknownArg::Free) => format!(" · {n} unknown px planned as free"),
        (n, UnknownArg::Obstacle) => format!(" · {n} unknown px as obstacles"),
    };
    if p.mission_count() > 1 {
        return every_region_header(p, info, &name, &robot, &unknown);
    }
    vec![
        format!("isoc · {} · {} · main lines at {:.1}°{missions}", name, p.approach, p.angle_deg),
        format!("{length} · coverage {:.2} % · {} turns · {robot}", s.coverage_pct, s.turns),
        format!(
            "{} main segments, {} main legs with the completion pieces · unreachable {} px{unknown}",
            s.main_segments,
            p.main_leg_count(),
            s.unreachable_px
        ),
    ]
}

/// The header of a picture of every region: one line per mission with its own angle and
/// figures (the plan's top-level fields are mission 1's alone).
fn every_region_header(
    p: &PlanFile,
    info: &Info,
    name: &str,
    robot: &str,
    unknown: &str,
) -> Vec<String> {
    let missions: Vec<PlanFile> =
        (1..=p.mission_count()).filter_map(|n| p.mission(n).ok()).collect();
    let mut lines = vec![
        format!("isoc · {name} · {} · {} missions (every region)", p.approach, missions.len()),
        // (no "unreachable": mission 1's count holds the other regions)
        format!("{robot}{unknown}"),
    ];
    for (i, m) in missions.iter().enumerate() {
        let s = &m.stats;
        let length = if info.scale.known {
            format!("{:.0} px = {:.2} m", s.length_px, s.length_mm / 1000.0)
        } else {
            format!("{:.0} px", s.length_px)
        };
        lines.push(format!(
            "mission {}: main lines at {:.1}° · length {length} · coverage {:.2} % · {} turns",
            i + 1,
            m.angle_deg,
            s.coverage_pct,
            s.turns
        ));
    }
    lines
}
