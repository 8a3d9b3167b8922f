//! `isoc bench`: the measurement loop (plan each map with each approach, time it, check it with
//! the independent checker, estimate the drive time) and the report (table, CSV, JSON, Markdown).
//!
//! Figures of one run (map × approach):
//! - lengths, turns and turning angle: the planner's [`PlanStats`](isoc_core::plan::PlanStats);
//! - coverage, coverable pixels, minimum clearance and collision samples: the independent
//!   checker ([`crate::checker`]: exact clearance against the obstacle squares, a collision is any
//!   point closer than `w/2 + margin` less the float rounding), not the planner;
//! - efficiency = `(coverable_px − π·(w/2)²) / w / length_px`: the length a perfect sweep of the
//!   checker's coverable area would need, over the plan's length (as in `maps/README.md`);
//! - planning time: the median of `repeat` calls of the core's `plan` (the workspace allocation
//!   is not timed);
//! - drive time: the waypoints in mm through the Khepera motion compiler
//!   ([`Compiler`](khepera_protocol::motion::Compiler)); each straight is a trapezoidal profile
//!   at [`Drive::speed_mm_s`], each in-place rotation one at [`Drive::turn_deg_s`]. With the
//!   defaults ([`Drive::khepera3`]: the profile speed of
//!   [`DriveConfig::default`](khepera_protocol::motion::DriveConfig::default), and the turn rate
//!   its wheels give on the 88 mm wheel base) this is
//!   exactly [`MissionStats::est_duration_s`](khepera_protocol::motion::MissionStats).
//!
//! Summary: per map, each approach's length over BCDC's (the `bcdc` approach), beside the
//! ratios of the paper's Table 2 for the maps it used; per approach, the mean of those ratios,
//! the mean and worst coverage, the mean efficiency and the median planning time.

use std::path::PathBuf;

use isoc_core::plan::{Approach, PlanParams};
use serde::Serialize;

use crate::checker;
use crate::maps::Map;
use crate::planner::drive_model::{drive_time_s, Drive, Objective};
use crate::planner::plan_map;

pub mod length_bound;
pub mod length_breakdown;
mod report;

pub use report::{fmt_duration, render_csv, render_json, render_md, render_table, CSV_HEADER};

/// The approaches benchmarked by default.
pub const DEFAULT_APPROACHES: [Approach; 6] = [
    Approach::Auto,
    Approach::AutoQuick,
    Approach::Exhaustive,
    Approach::Quadrant,
    Approach::Inertia,
    Approach::Bcdc,
];

/// The baseline of the length ratios.
pub const BASELINE: Approach = Approach::Bcdc;

/// A map of the paper's Table 2: ISOC length / BCDC length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperRatio {
    /// The figure of the paper, e.g. `9(b)`.
    pub figure: &'static str,
    /// The map's name in `maps/` (prefix of the file name), `None` when not in the set.
    pub map: Option<&'static str>,
    /// ISOC / BCDC path length.
    pub ratio: f64,
}

/// The paper's Table 2 ratios (9(a) is not in the map set).
pub const PAPER_RATIOS: [PaperRatio; 4] = [
    PaperRatio { figure: "9(a)", map: None, ratio: 0.964 },
    PaperRatio { figure: "9(b)", map: Some("01_004"), ratio: 0.862 },
    PaperRatio { figure: "9(c)", map: Some("03_001"), ratio: 0.819 },
    PaperRatio { figure: "9(d)", map: Some("02_003"), ratio: 1.000 },
];

/// The Table 2 entry of a map named `name` (file stem), if any.
pub fn paper_ratio(name: &str) -> Option<PaperRatio> {
    PAPER_RATIOS.into_iter().find(|p| p.map.is_some_and(|m| name.starts_with(m)))
}

/// Median (mean of the two middle values for an even count); `None` when empty.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

/// Arithmetic mean; `None` when empty.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// `(coverable_px − π·(w/2)²) / w / length_px`: a perfect sweep's length over the plan's.
pub fn efficiency(coverable_px: f64, robot_width_px: f64, length_px: f64) -> f64 {
    let ideal =
        (coverable_px - std::f64::consts::PI * (robot_width_px / 2.0).powi(2)) / robot_width_px;
    if length_px > 0.0 {
        ideal / length_px
    } else {
        0.0
    }
}

/// A loaded map to benchmark.
#[derive(Clone, Debug)]
pub struct BenchMap {
    /// Its name in the report (the file stem).
    pub name: String,
    /// The file.
    pub path: PathBuf,
    /// The map.
    pub map: Map,
    /// Millimetres per pixel used for it.
    pub resolution_mm_per_px: f64,
    /// Robot width on it, pixels.
    pub robot_width_px: f64,
    /// Safety margin on it, pixels.
    pub margin_px: f64,
    /// Coverage goal, percent of the coverable pixels ([`PlanParams::coverage_goal_pct`]).
    pub coverage_goal_pct: f32,
}

/// The figures of one successful run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Beam orientation, degrees.
    pub angle_deg: f64,
    /// Waypoints of the path.
    pub waypoints: usize,
    /// Path length, px.
    pub length_px: f64,
    /// Path length, mm.
    pub length_mm: f64,
    /// Along main segments, px.
    pub main_length_px: f64,
    /// Auxiliary segments, px.
    pub aux_length_px: f64,
    /// Coverage by the independent checker, percent.
    pub coverage_pct: f64,
    /// Coverage the planner reports, percent.
    pub planner_coverage_pct: f64,
    /// Coverable pixels by the checker.
    pub coverable_px: u64,
    /// Heading changes.
    pub turns: u64,
    /// Summed heading change, degrees.
    pub turning_deg: f64,
    /// Estimated drive time on a Khepera III, s (`None`: the motion compiler refused the path).
    pub drive_time_s: Option<f64>,
    /// Median planning time, ms.
    pub plan_ms: f64,
    /// Every run's planning time, ms.
    pub plan_ms_runs: Vec<f64>,
    /// Workspace bytes.
    pub workspace_bytes: u64,
    /// Efficiency (see the module docs).
    pub efficiency: f64,
    /// Smallest exact clearance of the path to an obstacle square, px (it must be at least
    /// `w/2 + margin`).
    pub min_clearance_px: f64,
    /// Largest overlap of the body (with its margin) with an obstacle, px.
    pub max_overlap_px: f64,
    /// Pieces of the path closer than `w/2 + margin` (less the float rounding) to an obstacle.
    pub violations: u64,
    /// Segments or targets the planner could not reach.
    pub skipped: u64,
    /// `false` if the repeated runs gave paths of different lengths.
    pub deterministic: bool,
}

/// One map × approach.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Map name.
    pub map: String,
    /// Approach name.
    pub approach: String,
    /// Map width, px.
    pub width_px: usize,
    /// Map height, px.
    pub height_px: usize,
    /// Robot width, px.
    pub robot_width_px: f64,
    /// Millimetres per pixel.
    pub resolution_mm_per_px: f64,
    /// The figures, when planning succeeded.
    #[serde(flatten)]
    pub metrics: Option<Metrics>,
    /// Why planning failed.
    pub error: Option<String>,
    /// Length / the baseline's length on the same map.
    pub ratio_to_bcdc: Option<f64>,
    /// The paper's ISOC/BCDC ratio for this map (Table 2).
    pub paper_ratio: Option<f64>,
    /// The paper's figure for this map.
    pub paper_figure: Option<&'static str>,
    #[serde(skip)]
    approach_id: Option<Approach>,
    #[serde(skip)]
    plan_error: Option<isoc_core::plan::PlanError>,
}

impl Row {
    /// A row for a map that could not be planned at all (unreadable, too large, robot too
    /// wide): its error, no figures.
    pub fn failed(map: &str, approach: Approach, error: String) -> Row {
        Row {
            map: map.to_string(),
            approach: approach.name().to_string(),
            width_px: 0,
            height_px: 0,
            robot_width_px: 0.0,
            resolution_mm_per_px: 0.0,
            metrics: None,
            error: Some(error),
            ratio_to_bcdc: None,
            paper_ratio: None,
            paper_figure: None,
            approach_id: Some(approach),
            plan_error: None,
        }
    }

    /// The planner's error, when planning failed.
    pub fn plan_error(&self) -> Option<isoc_core::plan::PlanError> {
        self.plan_error
    }

    /// The approach measured.
    pub fn approach_id(&self) -> Option<Approach> {
        self.approach_id
    }
}

/// Plans `m` with `approach` `repeat` times (at least once), choosing by `objective`, and
/// measures the result; `before_run` is called before each planning call.
pub fn measure(
    m: &BenchMap,
    approach: Approach,
    repeat: usize,
    drive: &Drive,
    objective: Objective,
    before_run: &mut dyn FnMut(),
) -> Row {
    let params = PlanParams {
        robot_width_px: m.robot_width_px as f32,
        approach,
        turn_cost_px_per_rad: objective.turn_cost_px_per_rad(drive, m.resolution_mm_per_px),
        margin_px: m.margin_px as f32,
        coverage_goal_pct: m.coverage_goal_pct,
        ..PlanParams::default()
    };
    let mut row = Row {
        map: m.name.clone(),
        approach: approach.name().to_string(),
        width_px: m.map.width(),
        height_px: m.map.height(),
        robot_width_px: m.robot_width_px,
        resolution_mm_per_px: m.resolution_mm_per_px,
        metrics: None,
        error: None,
        ratio_to_bcdc: None,
        paper_ratio: None,
        paper_figure: None,
        approach_id: Some(approach),
        plan_error: None,
    };
    let mut first = None;
    let mut times = Vec::new();
    let mut deterministic = true;
    for _ in 0..repeat.max(1) {
        before_run();
        match plan_map(&m.map, &params) {
            Ok(p) => {
                times.push(p.plan_ms);
                match &first {
                    None => first = Some(p),
                    Some(f) => {
                        deterministic &= f.summary.stats.length_px == p.summary.stats.length_px
                    }
                }
            }
            Err(e) => {
                row.error = Some(e.to_string());
                row.plan_error = Some(e);
                return row;
            }
        }
    }
    let Some(p) = first else { return row };
    let st = &p.summary.stats;
    let pts: Vec<(f64, f64)> =
        p.waypoints.iter().map(|w| (f64::from(w.p.x), f64::from(w.p.y))).collect();
    let rep = checker::check(&m.map, m.robot_width_px, m.margin_px, &pts);
    let res = m.resolution_mm_per_px;
    let mm: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (x * res, y * res)).collect();
    let length_px = f64::from(st.length_px);
    row.metrics = Some(Metrics {
        angle_deg: f64::from(p.summary.angle_rad).to_degrees(),
        waypoints: p.waypoints.len(),
        length_px,
        length_mm: length_px * res,
        main_length_px: f64::from(st.main_length_px),
        aux_length_px: f64::from(st.aux_length_px),
        coverage_pct: rep.coverage_pct,
        planner_coverage_pct: f64::from(st.coverage_pct),
        coverable_px: rep.coverable_px as u64,
        turns: u64::from(st.turns),
        turning_deg: f64::from(st.turning_rad).to_degrees(),
        drive_time_s: drive_time_s(&mm, drive),
        plan_ms: median(&times).unwrap_or(0.0),
        plan_ms_runs: times,
        workspace_bytes: p.workspace_bytes as u64,
        efficiency: efficiency(rep.coverable_px as f64, m.robot_width_px, length_px),
        min_clearance_px: rep.min_clearance_px,
        max_overlap_px: rep.max_overlap_px,
        violations: rep.violation_count as u64,
        skipped: u64::from(st.skipped),
        deterministic,
    });
    row
}

/// Fills in each row's ratio to the baseline on its map and the paper's ratio.
pub fn attach_ratios(rows: &mut [Row]) {
    let base: Vec<(String, f64)> = rows
        .iter()
        .filter(|r| r.approach_id == Some(BASELINE))
        .filter_map(|r| r.metrics.as_ref().map(|m| (r.map.clone(), m.length_px)))
        .collect();
    for r in rows.iter_mut() {
        let p = paper_ratio(&r.map);
        r.paper_ratio = p.map(|p| p.ratio);
        r.paper_figure = p.map(|p| p.figure);
        r.ratio_to_bcdc = match (&r.metrics, base.iter().find(|(m, _)| *m == r.map)) {
            (Some(m), Some(&(_, b))) if b > 0.0 => Some(m.length_px / b),
            _ => None,
        };
    }
}

/// One approach over all maps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ApproachSummary {
    /// Approach name.
    pub approach: String,
    /// Maps planned successfully.
    pub maps: usize,
    /// Maps where planning failed.
    pub failures: usize,
    /// Maps whose path has collision samples.
    pub collisions: usize,
    /// Mean length ratio to BCDC over the maps that have one.
    pub mean_ratio_to_bcdc: Option<f64>,
    /// Mean length ratio to BCDC over the paper's Table 2 maps present.
    pub mean_ratio_table2: Option<f64>,
    /// The paper's mean ratio over the same maps.
    pub paper_mean_ratio_table2: Option<f64>,
    /// Mean coverage (checker), percent.
    pub mean_coverage_pct: Option<f64>,
    /// Worst coverage (checker), percent.
    pub worst_coverage_pct: Option<f64>,
    /// Mean efficiency.
    pub mean_efficiency: Option<f64>,
    /// Median over maps of the median planning time, ms.
    pub median_plan_ms: Option<f64>,
    /// Total estimated drive time over the maps, s.
    pub total_drive_time_s: Option<f64>,
}

/// Per-approach summary of `rows` (with ratios attached), in the order of `approaches`.
pub fn summarize(rows: &[Row], approaches: &[Approach]) -> Vec<ApproachSummary> {
    approaches
        .iter()
        .map(|&a| {
            let rs: Vec<&Row> = rows.iter().filter(|r| r.approach_id == Some(a)).collect();
            let ok: Vec<&Metrics> = rs.iter().filter_map(|r| r.metrics.as_ref()).collect();
            let col = |f: fn(&Metrics) -> f64| ok.iter().map(|m| f(m)).collect::<Vec<f64>>();
            let ratios: Vec<f64> = rs.iter().filter_map(|r| r.ratio_to_bcdc).collect();
            let t2: Vec<(f64, f64)> =
                rs.iter().filter_map(|r| Some((r.ratio_to_bcdc?, r.paper_ratio?))).collect();
            let drive: Option<Vec<f64>> = ok.iter().map(|m| m.drive_time_s).collect();
            ApproachSummary {
                approach: a.name().to_string(),
                maps: ok.len(),
                failures: rs.len() - ok.len(),
                collisions: ok.iter().filter(|m| m.violations > 0).count(),
                mean_ratio_to_bcdc: mean(&ratios),
                mean_ratio_table2: mean(&t2.iter().map(|t| t.0).collect::<Vec<_>>()),
                paper_mean_ratio_table2: mean(&t2.iter().map(|t| t.1).collect::<Vec<_>>()),
                mean_coverage_pct: mean(&col(|m| m.coverage_pct)),
                worst_coverage_pct: col(|m| m.coverage_pct).into_iter().reduce(f64::min),
                mean_efficiency: mean(&col(|m| m.efficiency)),
                median_plan_ms: median(&col(|m| m.plan_ms)),
                total_drive_time_s: drive.filter(|d| !d.is_empty()).map(|d| d.iter().sum()),
            }
        })
        .collect()
}

/// Settings of a benchmark, for the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchSettings {
    /// Robot width as given.
    pub robot_width: String,
    /// `--resolution`, when given.
    pub resolution_mm_per_px: Option<f64>,
    /// Planning calls per map × approach.
    pub repeat: usize,
    /// The drive model.
    pub drive: Drive,
    /// `release` or `debug`.
    pub build: &'static str,
    /// Safety margin as given.
    pub margin: String,
    /// What `auto` and BCDC's sweep choice minimised.
    pub objective: Objective,
    /// Coverage goal, percent of the coverable pixels.
    pub coverage_goal_pct: f32,
}

/// A finished benchmark.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Settings.
    pub settings: BenchSettings,
    /// One per map × approach, maps outer.
    pub runs: Vec<Row>,
    /// One per approach.
    pub summary: Vec<ApproachSummary>,
}

impl Report {
    /// Builds the report from measured rows (attaches the ratios, computes the summary).
    pub fn new(settings: BenchSettings, mut runs: Vec<Row>, approaches: &[Approach]) -> Report {
        attach_ratios(&mut runs);
        let summary = summarize(&runs, approaches);
        Report { settings, runs, summary }
    }

    fn maps(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        for r in &self.runs {
            if !v.contains(&r.map.as_str()) {
                v.push(&r.map);
            }
        }
        v
    }

    fn approaches(&self) -> Vec<&str> {
        self.summary.iter().map(|s| s.approach.as_str()).collect()
    }

    fn row(&self, map: &str, approach: &str) -> Option<&Row> {
        self.runs.iter().find(|r| r.map == map && r.approach == approach)
    }

    fn has_baseline(&self) -> bool {
        self.summary.iter().any(|s| s.approach == BASELINE.name())
    }
}

#[cfg(test)]
mod tests;
