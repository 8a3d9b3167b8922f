//! The report of a finished benchmark: a plain text table for a terminal, Markdown, CSV and JSON.

use std::fmt::Write as _;

use serde::Serialize;

use super::{mean, paper_ratio, ApproachSummary, Metrics, Report, Row, BASELINE, PAPER_RATIOS};
use crate::checker;
use crate::planfile::round_to;
use crate::planner::drive_model::Objective;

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
        "robot width {}, resolution {}, {} run(s) per plan ({} build), objective {}, coverage goal {} %, drive {:.1} mm/s straight, {:.1} °/s turning, {:.0} mm/s² (Khepera III motion compiler), margin {}, exact clearance (no tolerance but {} px of float rounding)",
        s.robot_width,
        s.resolution_mm_per_px
            .map_or_else(|| "from the map, else 7.65 mm/px".into(), |r| format!("{r} mm/px")),
        s.repeat,
        s.build,
        match s.objective {
            Objective::Length => "path length",
            Objective::Time => "driving time",
        },
        s.coverage_goal_pct,
        d.speed_mm_s,
        d.turn_deg_s,
        d.accel_mm_s2,
        s.margin,
        checker::FLOAT_ROUNDING_PX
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
pub(super) const CSV_TAIL: [&str; 2] = ["median_plan_ms", "total_drive_time_s"];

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
