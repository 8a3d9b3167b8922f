//! `isoc bench`: plan every map with every approach, check and time each plan, and report the
//! figures beside the paper's (the measurement and the rendering are in [`crate::bench`]).

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use isoc_core::plan::{Approach, PlanError, DEFAULT_COVERAGE_GOAL_PCT};

use crate::bench::{self, BenchMap, BenchSettings, Report, DEFAULT_APPROACHES};
use crate::cmd::plan::{check_robot_width, DEFAULT_RESOLUTION_MM_PER_PX};
use crate::error::{eprint_line, Error};
use crate::maps;
use crate::outputs::{refuse_clashes, Input, Output};
use crate::planner::check_map_size;
use crate::planner::drive_model::{Drive, Objective};
use crate::units::parse_positive;
use crate::units::{parse_coverage_goal, parse_margin, Length};

/// The progress bar appears once the benchmark has run this long.
const PROGRESS_AFTER: Duration = Duration::from_millis(700);

/// Report format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Aligned text for a terminal.
    Table,
    /// CSV: one `run` record per map × approach, one `summary` record per approach.
    Csv,
    /// JSON: settings, runs, per-approach summary, the paper's ratios.
    Json,
    /// Markdown tables, ready for a README.
    Md,
}

/// Names tried for the error message (those the core knows are listed).
const APPROACH_NAMES: [&str; 6] =
    ["auto", "exhaustive", "quadrant", "inertia", "bcdc", "bcdc-best"];

fn approach(s: &str) -> Result<Approach, String> {
    Approach::from_name(s.trim()).ok_or_else(|| {
        let names: Vec<&str> =
            APPROACH_NAMES.into_iter().filter(|n| Approach::from_name(n).is_some()).collect();
        format!("unknown approach '{s}' (expected one of: {})", names.join(", "))
    })
}

/// Arguments of `isoc bench`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
For each map and approach: path length (px, m), main / auxiliary length, coverage, turns and
turning angle, estimated Khepera III drive time, planning time (median of --repeat runs),
workspace bytes, efficiency = (coverable - pi (w/2)^2) / w / length, and the independent
checker's minimum clearance and collision samples. Then each approach's length over BCDC's per
map beside the paper's Table 2 ratios (01_004 = Fig. 9(b), 03_001 = 9(c), 02_003 = 9(d)), and
per approach the mean ratio, mean and worst coverage, mean efficiency, median planning time.

Drive time: the waypoints (mm) through the Khepera III motion compiler, trapezoidal profiles at
the straight speed and turn rate [defaults: the compiler's, 104.2 mm/s (15000 speed units,
firmware 2.x) and 135.6 deg/s (those wheel speeds in opposite directions, 88 mm wheel base),
acceleration 200 mm/s^2].

A map that cannot be used (unreadable, too large, robot too wide) is a row per approach with its
error; the others are still measured.

Exit codes: 0 all planned and collision-free; 2 bad arguments, or that many maps unusable (the
message counts them); 1 a plan failed or collided (the message counts them). The report is
written in every case but bad arguments.")]
pub struct BenchArgs {
    /// Maps (PNG, PGM, ROS YAML) or directories (every PNG / PGM / YAML in them, sorted).
    #[arg(value_name = "MAP|DIR", required = true)]
    pub inputs: Vec<PathBuf>,

    /// Robot (disc) diameter, also the spacing of the main lines, with its unit: 17px, 130mm,
    /// 0.13m.
    #[arg(long, short = 'w', value_name = "N<px|mm|m>", allow_hyphen_values = true)]
    pub robot_width: Length,

    /// Millimetres per pixel [default: a YAML map's resolution, else 7.65].
    #[arg(long, value_name = "MM_PER_PX", value_parser = parse_positive, allow_hyphen_values = true)]
    pub resolution: Option<f64>,

    /// Safety margin the robot's body keeps from every obstacle: 10mm, 1.5px, 0.02m [default: 0].
    #[arg(long, value_name = "N[px|mm|m]", value_parser = parse_margin, default_value = "0",
          allow_hyphen_values = true)]
    pub margin: Length,

    /// Approaches, comma-separated: auto, auto-quick, exhaustive, quadrant, inertia, bcdc,
    /// bcdc-best.
    #[arg(long, short = 'a', value_name = "LIST", value_delimiter = ',',
          value_parser = approach, default_value = "auto,auto-quick,exhaustive,quadrant,inertia,bcdc")]
    pub approach: Vec<Approach>,

    /// Planning runs per map and approach (the time is their median).
    #[arg(long, value_name = "N", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,

    /// Report format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,

    /// Write the report to this file instead of stdout.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// Straight speed of the drive-time estimate, mm/s [default: 104.2].
    #[arg(long, value_name = "V", value_parser = parse_positive, allow_hyphen_values = true)]
    pub speed_mm_s: Option<f64>,

    /// Turn rate of the drive-time estimate, degrees/s [default: 2 V / 88 mm, 135.6 at the
    /// default speed].
    #[arg(long, value_name = "W", value_parser = parse_positive, allow_hyphen_values = true)]
    pub turn_deg_s: Option<f64>,

    /// What auto (and BCDC's choice of sweep) minimises: the path length (the paper's measure),
    /// or the estimated driving time (turns cost what the drive model says).
    #[arg(long, value_enum, default_value_t = Objective::Length)]
    pub objective: Objective,

    /// Coverage goal, percent of the coverable pixels, for every plan [default: 99.6].
    #[arg(long, value_name = "PCT", value_parser = parse_coverage_goal,
          default_value_t = DEFAULT_COVERAGE_GOAL_PCT, allow_hyphen_values = true)]
    pub coverage_goal: f32,
}

fn is_map_file(p: &Path) -> bool {
    let ext = p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    matches!(ext.as_deref(), Some("png" | "pgm" | "yaml" | "yml"))
}

/// The map files: files as given, directories expanded to their maps, sorted.
pub fn map_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    for input in inputs {
        if !input.is_dir() {
            files.push(input.clone());
            continue;
        }
        let entries = std::fs::read_dir(input).map_err(|e| {
            Error::Usage(format!("cannot read directory '{}': {e}", input.display()))
        })?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_map_file(p))
            .collect();
        if found.is_empty() {
            return Err(Error::Usage(format!(
                "no map (PNG, PGM or YAML file) in directory '{}'",
                input.display()
            )));
        }
        found.sort();
        files.extend(found);
    }
    Ok(files)
}

/// A map of the benchmark, or why it cannot be planned (reported as a row, the bench goes on).
type Loaded = Result<BenchMap, (String, Error)>;

fn map_name(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned())
}

fn load_map(args: &BenchArgs, path: PathBuf) -> Result<BenchMap, Error> {
    let map = maps::load(&path)?;
    let resolution =
        args.resolution.or(map.resolution_mm_per_px()).unwrap_or(DEFAULT_RESOLUTION_MM_PER_PX);
    let robot_px = args.robot_width.to_px(resolution);
    let margin_px = args.margin.to_px(resolution);
    let (w, h) = (map.width(), map.height());
    check_map_size(w, h).map_err(|error| Error::Plan {
        map: path.display().to_string(),
        error,
        context: String::new(),
    })?;
    check_robot_width(args.robot_width, robot_px, &path, (w, h))?;
    if robot_px + 2.0 * margin_px > w.min(h) as f64 {
        return Err(Error::Usage(format!(
            "robot width {} px with a margin of {} px on each side is wider than the map '{}' \
             ({w} x {h} px)",
            crate::planfile::round_to(robot_px, 2),
            crate::planfile::round_to(margin_px, 2),
            path.display()
        )));
    }
    Ok(BenchMap {
        name: map_name(&path),
        path,
        map,
        resolution_mm_per_px: resolution,
        robot_width_px: robot_px,
        margin_px,
        coverage_goal_pct: args.coverage_goal,
    })
}

fn load_maps(files: Vec<PathBuf>, args: &BenchArgs) -> Vec<Loaded> {
    files
        .into_iter()
        .map(|path| {
            let name = map_name(&path);
            load_map(args, path).map_err(|e| (name, e))
        })
        .collect()
}

/// The approaches in the order given, without repeats.
fn approaches(args: &BenchArgs) -> Vec<Approach> {
    let given = if args.approach.is_empty() { &DEFAULT_APPROACHES[..] } else { &args.approach[..] };
    let mut v: Vec<Approach> = Vec::new();
    for &a in given {
        if !v.contains(&a) {
            v.push(a);
        }
    }
    v
}

/// A progress bar on stderr that appears only when stderr is a terminal and the run is long.
struct Progress {
    bar: Option<ProgressBar>,
    shown: bool,
    started: Instant,
}

impl Progress {
    fn new(total: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
            b.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:24}] {pos}/{len} plans, ETA {eta} {wide_msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b
        });
        Progress { bar, shown: false, started: Instant::now() }
    }

    fn set_message(&self, msg: String) {
        if let Some(b) = &self.bar {
            b.set_message(msg);
        }
    }

    fn tick(&mut self) {
        if let Some(b) = &self.bar {
            if !self.shown && self.started.elapsed() >= PROGRESS_AFTER {
                b.set_draw_target(ProgressDrawTarget::stderr());
                self.shown = true;
            }
            b.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// The benchmark's report and the maps that could not be used (name, error).
pub struct Outcome {
    /// The report (a bad map is a row per approach with its error).
    pub report: Report,
    /// The maps that could not be loaded or planned at all.
    pub bad_maps: Vec<(String, Error)>,
}

/// Runs the benchmark and returns the report.
pub fn execute(args: &BenchArgs) -> Result<Outcome, Error> {
    let files = map_files(&args.inputs)?;
    if let Some(out) = &args.output {
        let inputs: Vec<Input> = files
            .iter()
            .flat_map(|f| maps::input_files(f))
            .map(|path| Input { what: "a map", path })
            .collect();
        refuse_clashes(&inputs, &[Output { option: "-o", path: out }])?;
    }
    let loaded = load_maps(files, args);
    let aps = approaches(args);
    let maps: Vec<&BenchMap> = loaded.iter().filter_map(|m| m.as_ref().ok()).collect();
    let repeat = args.repeat.max(1) as usize;
    let drive = Drive::with(args.speed_mm_s, args.turn_deg_s);
    let mut progress = Progress::new((maps.len() * aps.len() * repeat) as u64);
    let mut runs = Vec::new();
    let mut bad_maps = Vec::new();
    for entry in loaded {
        let m = match entry {
            Ok(m) => m,
            Err((name, e)) => {
                for &a in &aps {
                    runs.push(bench::Row::failed(&name, a, e.to_string()));
                }
                bad_maps.push((name, e));
                continue;
            }
        };
        let m = &m;
        for &a in &aps {
            progress.set_message(format!("{} {}", m.name, a.name()));
            // The first call only counts the previous run: tick after each planning call.
            let mut first = true;
            let row = bench::measure(m, a, repeat, &drive, args.objective, &mut || {
                if !first {
                    progress.tick();
                }
                first = false;
            });
            progress.tick();
            runs.push(row);
        }
    }
    progress.finish();
    let settings = BenchSettings {
        robot_width: args.robot_width.to_string(),
        resolution_mm_per_px: args.resolution,
        repeat,
        drive,
        build: if cfg!(debug_assertions) { "debug" } else { "release" },
        margin: args.margin.to_string(),
        objective: args.objective,
        coverage_goal_pct: args.coverage_goal,
    };
    Ok(Outcome { report: Report::new(settings, runs, &aps), bad_maps })
}

/// Renders `rep` in `format`.
pub fn render(rep: &Report, format: Format) -> String {
    match format {
        Format::Table => bench::render_table(rep),
        Format::Csv => bench::render_csv(rep),
        Format::Json => bench::render_json(rep),
        Format::Md => bench::render_md(rep),
    }
}

/// Runs `isoc bench`: measures, writes the report, fails if a map could not be used (exit 2) or
/// a plan failed or collided (exit 1); the message says how many.
pub fn run(args: &BenchArgs) -> Result<(), Error> {
    let Outcome { report: rep, bad_maps } = execute(args)?;
    let text = render(&rep, args.format);
    match &args.output {
        Some(path) => crate::outputs::safe_write::write("-o", path, text.as_bytes())?,
        // A closed stdout (`isoc bench ... | head`) is not an error worth a panic.
        None => {
            let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), text.as_bytes());
        }
    }
    let maps =
        rep.runs.iter().map(|r| r.map.as_str()).collect::<std::collections::BTreeSet<_>>().len();
    for (name, e) in &bad_maps {
        eprint_line(&format!("warning: map {name} skipped: {e}"));
    }
    if let Some((_, first)) = bad_maps.first() {
        return Err(Error::Usage(format!(
            "{} of {maps} maps could not be benchmarked (the report has a row with the error \
             for each); the first: {first}",
            bad_maps.len()
        )));
    }
    let failed: Vec<&bench::Row> = rep.runs.iter().filter(|r| r.metrics.is_none()).collect();
    let collided: Vec<&bench::Row> =
        rep.runs.iter().filter(|r| r.metrics.as_ref().is_some_and(|m| m.violations > 0)).collect();
    for r in &failed {
        eprint_line(&format!(
            "warning: {} with {} failed: {}",
            r.map,
            r.approach,
            r.error.as_deref().unwrap_or("?")
        ));
    }
    if let Some(r) = failed.first() {
        let more = failed.len() - 1;
        return Err(Error::Plan {
            map: r.map.clone(),
            error: r.plan_error().unwrap_or(PlanError::EmptyMap),
            context: format!(
                " (approach {}{})",
                r.approach,
                if more > 0 { format!("; {more} more plans failed") } else { String::new() }
            ),
        });
    }
    if let Some(r) = collided.first() {
        let m = r.metrics.as_ref().expect("collided rows have metrics");
        return Err(Error::CheckFailed {
            map: format!("{} ({})", r.map, r.approach),
            violations: m.violations as usize,
            min_clearance_px: m.min_clearance_px,
        });
    }
    Ok(())
}
