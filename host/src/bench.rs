//! `isoc bench`: the measurement loop (plan each map with each approach, time it, check it with
//! the independent checker, estimate the drive time) and the report (table, CSV, JSON, Markdown).
//!
//! Figures of one run (map × approach):
//! - lengths, turns and turning angle: the planner's [`PlanStats`](isoc_core::plan::PlanStats);
//! - coverage, coverable pixels, minimum clearance and collision samples: the independent
//!   checker ([`crate::check`]: exact clearance against the obstacle squares, a collision is any
//!   point closer than `w/2 + margin` less the float rounding), not the planner;
//! - efficiency = `(coverable_px − π·(w/2)²) / w / length_px`: the length a perfect sweep of the
//!   checker's coverable area would need, over the plan's length (as in `maps/README.md`);
//! - planning time: the median of `repeat` calls of the core's `plan` (the workspace allocation
//!   is not timed);
//! - drive time: the waypoints in mm through the Khepera motion compiler ([`Compiler`]); each
//!   straight is a trapezoidal profile at [`Drive::speed_mm_s`], each in-place rotation one at
//!   [`Drive::turn_deg_s`]. With the defaults ([`Drive::khepera3`]: the profile speed of
//!   [`DriveConfig::default`], and the turn rate its wheels give on the 88 mm wheel base) this is
//!   exactly [`MissionStats::est_duration_s`](khepera_protocol::motion::MissionStats).
//!
//! Summary: per map, each approach's length over BCDC's (the `bcdc` approach), beside the
//! ratios of the paper's Table 2 for the maps it used; per approach, the mean of those ratios,
//! the mean and worst coverage, the mean efficiency and the median planning time.

use std::fmt::Write as _;
use std::path::PathBuf;

use isoc_core::plan::{Approach, PlanParams};
use khepera_protocol::motion::{counts_to_mm, trapezoid_time_s, Compiler, DriveConfig, MoveKind};
use serde::Serialize;

use crate::check;
use crate::mapio::Map;
use crate::planio::round_to;
use crate::planning::plan_map;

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

/// The drive model of the time estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Drive {
    /// Peak speed on straights, mm/s.
    pub speed_mm_s: f64,
    /// Peak rate of in-place rotations, degrees/s.
    pub turn_deg_s: f64,
    /// Acceleration of the wheels, mm/s² (rotations: `2a / wheel_base`).
    pub accel_mm_s2: f64,
    /// Time added per move, s.
    pub per_move_overhead_s: f64,
    /// Wheel base, mm.
    pub wheel_base_mm: f64,
}

impl Drive {
    /// A Khepera III on firmware 2.x: [`DriveConfig::default`]'s profile speed (15 000 units ≈
    /// 104.2 mm/s), acceleration (200 mm/s²), and the turn rate of the wheels at that speed in
    /// opposite directions (2v / 88 mm ≈ 135.6 °/s).
    pub fn khepera3() -> Drive {
        Drive::from_config(&DriveConfig::default())
    }

    /// The model the motion compiler's `est_duration_s` uses for `cfg`.
    pub fn from_config(cfg: &DriveConfig) -> Drive {
        let v = cfg.max_speed_mm_s();
        Drive {
            speed_mm_s: v,
            turn_deg_s: (2.0 * v / cfg.wheel_base_mm).to_degrees(),
            accel_mm_s2: cfg.est_acc_mm_s2,
            per_move_overhead_s: cfg.per_move_overhead_s,
            wheel_base_mm: cfg.wheel_base_mm,
        }
    }

    /// The default drive with the straight speed and/or turn rate replaced. A new speed without
    /// a new turn rate keeps the compiler's coupling (turn rate = 2v / wheel base).
    pub fn with(speed_mm_s: Option<f64>, turn_deg_s: Option<f64>) -> Drive {
        let mut d = Drive::khepera3();
        if let Some(v) = speed_mm_s {
            d.speed_mm_s = v;
            d.turn_deg_s = (2.0 * v / d.wheel_base_mm).to_degrees();
        }
        if let Some(w) = turn_deg_s {
            d.turn_deg_s = w;
        }
        d
    }
}

/// What `auto` (and BCDC's choice of sweep) minimises over the complete paths it builds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The path length (the paper's measure).
    #[default]
    Length,
    /// The driving time: each radian of turning costs the straight distance driven meanwhile
    /// (straight speed over turn rate of the drive model).
    Time,
}

impl Objective {
    /// Its command-line (and plan file) name.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Length => "length",
            Objective::Time => "time",
        }
    }

    /// [`PlanParams::turn_cost_px_per_rad`] for this objective, `drive` and a map resolution.
    pub fn turn_cost_px_per_rad(self, drive: &Drive, resolution_mm_per_px: f64) -> f32 {
        match self {
            Objective::Length => 0.0,
            Objective::Time => {
                (drive.speed_mm_s / (drive.turn_deg_s.to_radians() * resolution_mm_per_px)) as f32
            }
        }
    }
}

/// Estimated time for a Khepera III to drive `waypoints_mm` (starting already facing the first
/// leg), s: the moves of the motion compiler, each a trapezoidal profile. `None` if the compiler
/// refuses the path (e.g. a counter overflow).
pub fn drive_time_s(waypoints_mm: &[(f64, f64)], drive: &Drive) -> Option<f64> {
    let cfg = DriveConfig::default();
    let mut c = Compiler::new(waypoints_mm, None, &cfg);
    let turn_rad_s = drive.turn_deg_s.to_radians();
    let turn_acc = 2.0 * drive.accel_mm_s2 / drive.wheel_base_mm;
    let mut prev = (0i64, 0i64);
    let mut t = 0.0;
    for m in c.by_ref() {
        let (dl, dr) = (i64::from(m.left) - prev.0, i64::from(m.right) - prev.1);
        prev = (i64::from(m.left), i64::from(m.right));
        let wheel = counts_to_mm(dl.abs().max(dr.abs()), &cfg);
        t += drive.per_move_overhead_s
            + match m.kind {
                MoveKind::Straight => trapezoid_time_s(wheel, drive.speed_mm_s, drive.accel_mm_s2),
                MoveKind::Rotate => {
                    trapezoid_time_s(2.0 * wheel / cfg.wheel_base_mm, turn_rad_s, turn_acc)
                }
            };
    }
    match c.error() {
        Some(_) => None,
        None => Some(t),
    }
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
    let rep = check::check(&m.map, m.robot_width_px, m.margin_px, &pts);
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

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "–".to_string(), |x| format!("{x:.decimals$}"))
}

/// `m:ss` (minutes not wrapped into hours).
pub fn fmt_duration(s: f64) -> String {
    let t = s.max(0.0).round() as u64;
    format!("{}:{:02}", t / 60, t % 60)
}

const RUN_HEADER: [&str; 14] = [
    "map",
    "approach",
    "length px",
    "length m",
    "main / aux px",
    "coverage %",
    "turns",
    "turning °",
    "drive m:ss",
    "plan ms",
    "workspace KiB",
    "efficiency",
    "min clearance px",
    "collisions",
];

fn run_cells(r: &Row) -> Vec<String> {
    let mut c = vec![r.map.clone(), r.approach.clone()];
    match &r.metrics {
        Some(m) => c.extend([
            format!("{:.1}", m.length_px),
            format!("{:.2}", m.length_mm / 1000.0),
            format!("{:.0} / {:.0}", m.main_length_px, m.aux_length_px),
            format!("{:.2}", m.coverage_pct),
            m.turns.to_string(),
            format!("{:.0}", m.turning_deg),
            m.drive_time_s.map_or_else(|| "–".into(), fmt_duration),
            format!("{:.1}", m.plan_ms),
            format!("{:.0}", m.workspace_bytes as f64 / 1024.0),
            format!("{:.3}", m.efficiency),
            format!("{:.2}", m.min_clearance_px),
            m.violations.to_string(),
        ]),
        None => {
            c.push(format!("failed: {}", r.error.as_deref().unwrap_or("?")));
            c.extend(std::iter::repeat_n(String::new(), RUN_HEADER.len() - 3));
        }
    }
    c
}

/// The ratio table: header and rows (map, one ratio per non-baseline approach, paper).
fn ratio_table(rep: &Report) -> (Vec<String>, Vec<Vec<String>>) {
    let others: Vec<&str> =
        rep.approaches().into_iter().filter(|a| *a != BASELINE.name()).collect();
    let mut header = vec!["map".to_string()];
    header.extend(others.iter().map(|a| format!("{a} / bcdc")));
    header.push("paper ISOC / BCDC".into());
    let mut rows = Vec::new();
    for map in rep.maps() {
        let mut c = vec![map.to_string()];
        for a in &others {
            c.push(opt(rep.row(map, a).and_then(|r| r.ratio_to_bcdc), 3));
        }
        c.push(match paper_ratio(map) {
            Some(p) => format!("{:.3} (Fig. {})", p.ratio, p.figure),
            None => "–".into(),
        });
        rows.push(c);
    }
    let sum = |a: &str| rep.summary.iter().find(|s| s.approach == a);
    let mut all = vec!["**mean, all maps**".to_string()];
    let mut t2 = vec!["**mean, Table 2 maps**".to_string()];
    for a in &others {
        all.push(opt(sum(a).and_then(|s| s.mean_ratio_to_bcdc), 3));
        t2.push(opt(sum(a).and_then(|s| s.mean_ratio_table2), 3));
    }
    let paper_t2 = rep.summary.iter().find_map(|s| s.paper_mean_ratio_table2);
    let paper_all = mean(&PAPER_RATIOS.iter().map(|p| p.ratio).collect::<Vec<_>>());
    all.push(format!("{} (its 4 maps)", opt(paper_all, 3)));
    t2.push(opt(paper_t2, 3));
    rows.push(all);
    rows.push(t2);
    (header, rows)
}

const SUMMARY_HEADER: [&str; 9] = [
    "approach",
    "maps",
    "mean / bcdc",
    "mean coverage %",
    "worst coverage %",
    "mean efficiency",
    "median plan ms",
    "total drive m:ss",
    "collisions",
];

fn summary_cells(s: &ApproachSummary) -> Vec<String> {
    vec![
        s.approach.clone(),
        if s.failures > 0 {
            format!("{} ({} failed)", s.maps, s.failures)
        } else {
            s.maps.to_string()
        },
        opt(s.mean_ratio_to_bcdc, 3),
        opt(s.mean_coverage_pct, 2),
        opt(s.worst_coverage_pct, 2),
        opt(s.mean_efficiency, 3),
        opt(s.median_plan_ms, 1),
        s.total_drive_time_s.map_or_else(|| "–".into(), fmt_duration),
        s.collisions.to_string(),
    ]
}

fn settings_line(rep: &Report) -> String {
    let s = &rep.settings;
    let d = &s.drive;
    format!(
        "robot width {}, resolution {}, {} run(s) per plan ({} build), objective {}, drive {:.1} mm/s straight, {:.1} °/s turning, {:.0} mm/s² (Khepera III motion compiler), margin {}, exact clearance (no tolerance but {} px of float rounding)",
        s.robot_width,
        s.resolution_mm_per_px
            .map_or_else(|| "from the map, else 7.65 mm/px".into(), |r| format!("{r} mm/px")),
        s.repeat,
        s.build,
        match s.objective {
            Objective::Length => "path length",
            Objective::Time => "driving time",
        },
        d.speed_mm_s,
        d.turn_deg_s,
        d.accel_mm_s2,
        s.margin,
        check::FLOAT_ROUNDING_PX
    )
}

fn md_table(out: &mut String, header: &[String], rows: &[Vec<String>], right_from: usize) {
    let esc = |s: &str| s.replace('|', "\\|");
    let _ = writeln!(out, "| {} |", header.iter().map(|h| esc(h)).collect::<Vec<_>>().join(" | "));
    let align: Vec<&str> =
        (0..header.len()).map(|i| if i < right_from { "---" } else { "---:" }).collect();
    let _ = writeln!(out, "|{}|", align.join("|"));
    for r in rows {
        let _ = writeln!(out, "| {} |", r.iter().map(|c| esc(c)).collect::<Vec<_>>().join(" | "));
    }
}

/// Markdown: the runs, the ratios to BCDC beside the paper's, the per-approach summary.
pub fn render_md(rep: &Report) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "### Benchmark\n\n{}.\n", settings_line(rep));
    let header: Vec<String> = RUN_HEADER.iter().map(|s| s.to_string()).collect();
    let rows: Vec<Vec<String>> = rep.runs.iter().map(run_cells).collect();
    md_table(&mut o, &header, &rows, 2);
    let _ = writeln!(
        o,
        "\nCoverage, clearance and collisions are the independent checker's (collisions: pieces \
         of the path closer than w/2 + margin to an obstacle square, exact geometry); efficiency \
         = (coverable − π·(w/2)²) / w / length; plan ms: median of {} run(s); drive: estimated \
         Khepera III time.",
        rep.settings.repeat
    );
    if rep.has_baseline() {
        let (h, r) = ratio_table(rep);
        let _ = writeln!(o, "\n#### Path length relative to BCDC\n");
        md_table(&mut o, &h, &r, 1);
        let _ = writeln!(
            o,
            "\nPaper: Table 2, ISOC vs BCDC (Fig. 9(a), 0.964, is a map not in this set). The \
             paper's scale is not stated: compare ratios, not lengths."
        );
    }
    let _ = writeln!(o, "\n#### Per approach\n");
    let header: Vec<String> = SUMMARY_HEADER.iter().map(|s| s.to_string()).collect();
    let rows: Vec<Vec<String>> = rep.summary.iter().map(summary_cells).collect();
    md_table(&mut o, &header, &rows, 1);
    o
}

fn text_table(out: &mut String, header: &[String], rows: &[Vec<String>], right_from: usize) {
    let n = header.len();
    let mut w = vec![0usize; n];
    for r in std::iter::once(header).chain(rows.iter().map(Vec::as_slice)) {
        for (i, c) in r.iter().enumerate().take(n) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let line = |r: &[String]| {
        let cells: Vec<String> = r
            .iter()
            .enumerate()
            .take(n)
            .map(|(i, c)| {
                let pad = w[i] - c.chars().count();
                if i < right_from {
                    format!("{c}{}", " ".repeat(pad))
                } else {
                    format!("{}{c}", " ".repeat(pad))
                }
            })
            .collect();
        cells.join("  ").trim_end().to_string()
    };
    let _ = writeln!(out, "{}", line(header));
    for r in rows {
        let _ = writeln!(out, "{}", line(r));
    }
}

/// Plain aligned text for a terminal.
pub fn render_table(rep: &Report) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "{}\n", settings_line(rep));
    let header: Vec<String> = RUN_HEADER.iter().map(|s| s.to_string()).collect();
    let rows: Vec<Vec<String>> = rep.runs.iter().map(run_cells).collect();
    text_table(&mut o, &header, &rows, 2);
    if rep.has_baseline() {
        let (h, mut r) = ratio_table(rep);
        for row in &mut r {
            row[0] = row[0].trim_matches('*').to_string();
        }
        let _ = writeln!(o, "\nlength relative to bcdc (paper: Table 2, ISOC / BCDC)");
        text_table(&mut o, &h, &r, 1);
    }
    let _ = writeln!(o, "\nper approach");
    let header: Vec<String> = SUMMARY_HEADER.iter().map(|s| s.to_string()).collect();
    let rows: Vec<Vec<String>> = rep.summary.iter().map(summary_cells).collect();
    text_table(&mut o, &header, &rows, 1);
    o
}

/// CSV columns: `record` is `run` (one per map × approach) or `summary` (one per approach).
pub const CSV_HEADER: [&str; 36] = [
    "record",
    "map",
    "approach",
    "width_px",
    "height_px",
    "robot_width_px",
    "resolution_mm_per_px",
    "angle_deg",
    "waypoints",
    "length_px",
    "length_mm",
    "main_length_px",
    "aux_length_px",
    "coverage_pct",
    "planner_coverage_pct",
    "coverable_px",
    "turns",
    "turning_deg",
    "drive_time_s",
    "plan_ms",
    "workspace_bytes",
    "efficiency",
    "min_clearance_px",
    "violations",
    "error",
    "ratio_to_bcdc",
    "paper_ratio",
    "maps",
    "failures",
    "collisions",
    "mean_ratio_to_bcdc",
    "mean_ratio_table2",
    "paper_mean_ratio_table2",
    "mean_coverage_pct",
    "worst_coverage_pct",
    "mean_efficiency",
];

/// Extra summary column, after [`CSV_HEADER`].
const CSV_TAIL: [&str; 2] = ["median_plan_ms", "total_drive_time_s"];

fn num(v: Option<f64>, decimals: i32) -> String {
    v.map_or_else(String::new, |x| round_to(x, decimals).to_string())
}

/// CSV (RFC 4180, written by the `csv` crate): a header, one `run` record per map × approach,
/// one `summary` record per approach.
pub fn render_csv(rep: &Report) -> String {
    let mut o = csv::Writer::from_writer(Vec::new());
    let all: Vec<&str> = CSV_HEADER.iter().chain(CSV_TAIL.iter()).copied().collect();
    let _ = o.write_record(&all);
    let n = all.len();
    for r in &rep.runs {
        let m = r.metrics.as_ref();
        let f = |g: fn(&Metrics) -> f64, d: i32| num(m.map(g), d);
        let mut c = vec![
            "run".to_string(),
            r.map.clone(),
            r.approach.clone(),
            r.width_px.to_string(),
            r.height_px.to_string(),
            num(Some(r.robot_width_px), 4),
            r.resolution_mm_per_px.to_string(),
            f(|m| m.angle_deg, 3),
            m.map_or_else(String::new, |m| m.waypoints.to_string()),
            f(|m| m.length_px, 2),
            f(|m| m.length_mm, 1),
            f(|m| m.main_length_px, 2),
            f(|m| m.aux_length_px, 2),
            f(|m| m.coverage_pct, 3),
            f(|m| m.planner_coverage_pct, 3),
            m.map_or_else(String::new, |m| m.coverable_px.to_string()),
            m.map_or_else(String::new, |m| m.turns.to_string()),
            f(|m| m.turning_deg, 1),
            num(m.and_then(|m| m.drive_time_s), 1),
            f(|m| m.plan_ms, 3),
            m.map_or_else(String::new, |m| m.workspace_bytes.to_string()),
            f(|m| m.efficiency, 4),
            f(|m| m.min_clearance_px, 3),
            m.map_or_else(String::new, |m| m.violations.to_string()),
            r.error.clone().unwrap_or_default(),
            num(r.ratio_to_bcdc, 4),
            num(r.paper_ratio, 3),
        ];
        c.resize(n, String::new());
        let _ = o.write_record(&c);
    }
    for s in &rep.summary {
        let mut c = vec!["summary".to_string(), String::new(), s.approach.clone()];
        c.resize(27, String::new());
        c.extend([
            s.maps.to_string(),
            s.failures.to_string(),
            s.collisions.to_string(),
            num(s.mean_ratio_to_bcdc, 4),
            num(s.mean_ratio_table2, 4),
            num(s.paper_mean_ratio_table2, 4),
            num(s.mean_coverage_pct, 3),
            num(s.worst_coverage_pct, 3),
            num(s.mean_efficiency, 4),
            num(s.median_plan_ms, 3),
            num(s.total_drive_time_s, 1),
        ]);
        let _ = o.write_record(&c);
    }
    // Writing records into a Vec cannot fail; the fields are UTF-8.
    String::from_utf8(o.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// JSON: `{settings, runs: [...], summary: [...], paper_ratios: [...]}`.
pub fn render_json(rep: &Report) -> String {
    #[derive(Serialize)]
    struct Paper {
        figure: &'static str,
        map: Option<&'static str>,
        ratio: f64,
    }
    #[derive(Serialize)]
    struct Doc<'a> {
        #[serde(flatten)]
        report: &'a Report,
        paper_ratios: Vec<Paper>,
    }
    let doc = Doc {
        report: rep,
        paper_ratios: PAPER_RATIOS
            .iter()
            .map(|p| Paper { figure: p.figure, map: p.map, ratio: p.ratio })
            .collect(),
    };
    let mut s =
        serde_json::to_string_pretty(&doc).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(length_px: f64, coverage_pct: f64, plan_ms: f64) -> Metrics {
        Metrics {
            angle_deg: 0.0,
            waypoints: 2,
            length_px,
            length_mm: length_px * 7.65,
            main_length_px: length_px * 0.8,
            aux_length_px: length_px * 0.2,
            coverage_pct,
            planner_coverage_pct: coverage_pct,
            coverable_px: 10_000,
            turns: 4,
            turning_deg: 360.0,
            drive_time_s: Some(100.0),
            plan_ms,
            plan_ms_runs: vec![plan_ms],
            workspace_bytes: 2048,
            efficiency: 0.9,
            min_clearance_px: 8.5,
            max_overlap_px: 0.0,
            violations: 0,
            skipped: 0,
            deterministic: true,
        }
    }

    fn row(map: &str, a: Approach, m: Option<Metrics>) -> Row {
        Row {
            map: map.into(),
            approach: a.name().into(),
            width_px: 100,
            height_px: 100,
            robot_width_px: 17.0,
            resolution_mm_per_px: 7.65,
            error: m.is_none().then(|| "the map has no free space".to_string()),
            metrics: m,
            ratio_to_bcdc: None,
            paper_ratio: None,
            paper_figure: None,
            approach_id: Some(a),
            plan_error: None,
        }
    }

    fn settings() -> BenchSettings {
        BenchSettings {
            robot_width: "17 px".into(),
            resolution_mm_per_px: None,
            repeat: 1,
            drive: Drive::khepera3(),
            build: "debug",
            margin: "0 px".into(),
            objective: Objective::Length,
        }
    }

    fn report() -> Report {
        let aps = [Approach::Auto, Approach::Bcdc];
        let runs = vec![
            row("02_003__300x300", Approach::Auto, Some(metrics(900.0, 99.0, 10.0))),
            row("02_003__300x300", Approach::Bcdc, Some(metrics(1000.0, 98.0, 2.0))),
            row("x|y", Approach::Auto, Some(metrics(600.0, 99.5, 30.0))),
            row("x|y", Approach::Bcdc, Some(metrics(500.0, 97.0, 4.0))),
        ];
        Report::new(settings(), runs, &aps)
    }

    #[test]
    fn medians_and_means() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0]), Some(3.0));
        assert_eq!(median(&[5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(mean(&[]), None);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
    }

    #[test]
    fn efficiency_matches_the_readme_definition() {
        // A 100 x 17 strip swept once: (1700 - pi 8.5^2) / 17 = 86.65 px ideal.
        let ideal = (1700.0 - std::f64::consts::PI * 72.25) / 17.0;
        assert!((efficiency(1700.0, 17.0, ideal) - 1.0).abs() < 1e-12);
        assert!((efficiency(1700.0, 17.0, 2.0 * ideal) - 0.5).abs() < 1e-12);
        assert_eq!(efficiency(1700.0, 17.0, 0.0), 0.0);
    }

    #[test]
    fn paper_maps_are_matched_by_prefix() {
        assert_eq!(paper_ratio("01_004__816x556").map(|p| p.ratio), Some(0.862));
        assert_eq!(paper_ratio("03_001__640x640").map(|p| p.figure), Some("9(c)"));
        assert_eq!(paper_ratio("02_003__300x300").map(|p| p.ratio), Some(1.0));
        assert_eq!(paper_ratio("02_001__120x222"), None);
    }

    #[test]
    fn ratios_and_summary() {
        let rep = report();
        let r = |m: &str, a: &str| rep.row(m, a).unwrap().ratio_to_bcdc.unwrap();
        assert!((r("02_003__300x300", "auto") - 0.9).abs() < 1e-12);
        assert!((r("x|y", "auto") - 1.2).abs() < 1e-12);
        assert_eq!(r("x|y", "bcdc"), 1.0);
        assert_eq!(rep.row("02_003__300x300", "auto").unwrap().paper_ratio, Some(1.0));
        let auto = &rep.summary[0];
        assert_eq!(auto.approach, "auto");
        assert!((auto.mean_ratio_to_bcdc.unwrap() - 1.05).abs() < 1e-12);
        assert!((auto.mean_ratio_table2.unwrap() - 0.9).abs() < 1e-12);
        assert_eq!(auto.paper_mean_ratio_table2, Some(1.0));
        assert!((auto.mean_coverage_pct.unwrap() - 99.25).abs() < 1e-12);
        assert_eq!(auto.worst_coverage_pct, Some(99.0));
        assert_eq!(auto.median_plan_ms, Some(20.0));
        assert_eq!(auto.total_drive_time_s, Some(200.0));
        assert_eq!(rep.summary[1].worst_coverage_pct, Some(97.0));
    }

    #[test]
    fn no_baseline_no_ratios() {
        let runs = vec![row("a", Approach::Auto, Some(metrics(900.0, 99.0, 10.0)))];
        let rep = Report::new(settings(), runs, &[Approach::Auto]);
        assert_eq!(rep.runs[0].ratio_to_bcdc, None);
        assert_eq!(rep.summary[0].mean_ratio_to_bcdc, None);
        assert!(!render_md(&rep).contains("relative to BCDC"));
    }

    #[test]
    fn failures_are_counted_and_shown() {
        let runs = vec![
            row("a", Approach::Auto, None),
            row("a", Approach::Bcdc, Some(metrics(500.0, 97.0, 4.0))),
        ];
        let rep = Report::new(settings(), runs, &[Approach::Auto, Approach::Bcdc]);
        assert_eq!(rep.summary[0].failures, 1);
        assert_eq!(rep.summary[0].maps, 0);
        assert_eq!(rep.summary[0].mean_coverage_pct, None);
        assert!(render_md(&rep).contains("failed: the map has no free space"));
        assert!(render_csv(&rep).contains(",the map has no free space,"));
    }

    /// Every line of every Markdown table has the header's number of cells.
    fn assert_md_well_formed(md: &str) {
        let mut cols = None;
        for line in md.lines() {
            if !line.starts_with('|') {
                cols = None;
                continue;
            }
            assert!(line.ends_with('|'), "{line}");
            let n = line.replace("\\|", "").matches('|').count() - 1;
            match cols {
                None => cols = Some(n),
                Some(c) => assert_eq!(c, n, "{line}"),
            }
        }
    }

    #[test]
    fn markdown_tables_are_well_formed() {
        let md = render_md(&report());
        assert_md_well_formed(&md);
        assert!(md.contains("| map | approach | length px |"));
        assert!(md.contains("|---|---|---:|"));
        assert!(md.contains("| 02_003__300x300 | auto | 900.0 |"));
        assert!(md.contains("x\\|y"), "pipes escaped");
        assert!(md.contains("| 02_003__300x300 | 0.900 | 1.000 (Fig. 9(d)) |"), "{md}");
        assert!(md.contains("| **mean, Table 2 maps** | 0.900 | 1.000 |"), "{md}");
        assert!(
            md.contains("| auto | 2 | 1.050 | 99.25 | 99.00 | 0.900 | 20.0 | 3:20 | 0 |"),
            "{md}"
        );
    }

    #[test]
    fn csv_has_one_record_per_run_and_approach() {
        let csv = render_csv(&report());
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 1 + 4 + 2);
        let n = lines[0].split(',').count();
        assert_eq!(n, CSV_HEADER.len() + CSV_TAIL.len());
        for l in &lines[1..] {
            // The "x|y" map has no comma, so a plain split counts fields.
            assert_eq!(l.split(',').count(), n, "{l}");
        }
        let h: Vec<&str> = lines[0].split(',').collect();
        let col = |name: &str| h.iter().position(|c| *c == name).unwrap();
        let run: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(run[0], "run");
        assert_eq!(run[col("ratio_to_bcdc")], "0.9");
        assert_eq!(run[col("paper_ratio")], "1");
        let sum: Vec<&str> = lines[5].split(',').collect();
        assert_eq!(sum[0], "summary");
        assert_eq!(sum[col("approach")], "auto");
        assert_eq!(sum[col("mean_ratio_to_bcdc")], "1.05");
        assert_eq!(sum[col("median_plan_ms")], "20");
        let mut rep = report();
        rep.runs[0].error = Some("say \"x\", twice".into());
        let csv = render_csv(&rep);
        assert!(csv.contains(",\"say \"\"x\"\", twice\","), "{csv}");
        let mut r = csv::Reader::from_reader(csv.as_bytes());
        let first = r.records().next().unwrap().unwrap();
        assert!(first.iter().any(|f| f == "say \"x\", twice"));
    }

    #[test]
    fn json_round_trips() {
        let v: serde_json::Value = serde_json::from_str(&render_json(&report())).unwrap();
        assert_eq!(v["runs"].as_array().unwrap().len(), 4);
        assert_eq!(v["runs"][0]["length_px"], 900.0);
        assert_eq!(v["runs"][0]["ratio_to_bcdc"], 0.9);
        assert_eq!(v["summary"][0]["approach"], "auto");
        assert_eq!(v["paper_ratios"].as_array().unwrap().len(), 4);
        assert_eq!(v["settings"]["repeat"], 1);
    }

    #[test]
    fn durations() {
        assert_eq!(fmt_duration(0.4), "0:00");
        assert_eq!(fmt_duration(200.0), "3:20");
        assert_eq!(fmt_duration(3725.0), "62:05");
    }

    #[test]
    fn drive_time_matches_the_motion_compiler_by_default() {
        let wp = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 130.0), (0.0, 130.0), (0.0, 400.0)];
        let cfg = DriveConfig::default();
        let est = khepera_protocol::motion::mission_stats(&wp, None, &cfg).unwrap().est_duration_s;
        let ours = drive_time_s(&wp, &Drive::khepera3()).unwrap();
        assert!((ours - est).abs() < 1e-9, "{ours} vs {est}");
        let d = Drive::khepera3();
        assert!((d.speed_mm_s - 15_000.0 / 144.01).abs() < 1e-9);
        assert!((d.turn_deg_s - 135.63).abs() < 0.01, "{}", d.turn_deg_s);
        // Faster turning, same straights: less time; faster straights: less again.
        let fast_turn = drive_time_s(&wp, &Drive::with(None, Some(360.0))).unwrap();
        assert!(fast_turn < ours);
        let fast = drive_time_s(&wp, &Drive::with(Some(200.0), Some(360.0))).unwrap();
        assert!(fast < fast_turn);
        // Long straights at constant speed: distance / speed plus v/a per straight.
        let line = [(0.0, 0.0), (5000.0, 0.0)];
        let t = drive_time_s(&line, &Drive::with(Some(100.0), None)).unwrap();
        assert!((t - (50.0 + 0.5)).abs() < 0.01, "{t}");
    }
}
