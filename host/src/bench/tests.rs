use khepera_protocol::motion::DriveConfig;

use super::report::CSV_TAIL;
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
        coverage_goal_pct: 99.6,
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
    assert!(md.contains("| auto | 2 | 1.050 | 99.25 | 99.00 | 0.900 | 20.0 | 3:20 | 0 |"), "{md}");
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
