//! `isoc bench` end to end: the built binary on two small maps of the paper's set in every
//! format (rows for each approach, ratios to BCDC, a well-formed Markdown table), and on bad
//! inputs (clear message, non-zero exit). No timing assertions.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const APPROACHES: [&str; 6] = ["auto", "auto-quick", "exhaustive", "quadrant", "inertia", "bcdc"];

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn map(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps").join(name)
}

fn small_maps() -> [String; 2] {
    [
        map("02_001__120x222.png").to_str().unwrap().to_string(),
        map("02_003__300x300.png").to_str().unwrap().to_string(),
    ]
}

/// Runs the bench on the two small maps with every default approach, once each.
fn bench(format: &str) -> String {
    let [a, b] = small_maps();
    let o = isoc(&["bench", &a, &b, "--robot-width", "17px", "--repeat", "1", "--format", format]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    assert_eq!(stderr(&o), "", "nothing on stderr when it is not a terminal");
    stdout(&o)
}

fn assert_fails(o: &Output, code: i32, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}\nstdout: {}", stdout(o));
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected {n:?} in: {err}");
    }
}

#[test]
fn csv_has_a_row_per_map_and_approach_and_the_ratios() {
    let csv = bench("csv");
    let lines: Vec<&str> = csv.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).expect(name);
    let records: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    for r in &records {
        assert_eq!(r.len(), header.len(), "{r:?}");
    }
    let runs: Vec<&Vec<&str>> = records.iter().filter(|r| r[0] == "run").collect();
    let sums: Vec<&Vec<&str>> = records.iter().filter(|r| r[0] == "summary").collect();
    assert_eq!(runs.len(), 2 * APPROACHES.len());
    assert_eq!(sums.len(), APPROACHES.len());
    for m in ["02_001__120x222", "02_003__300x300"] {
        for a in APPROACHES {
            let r = runs
                .iter()
                .find(|r| r[col("map")] == m && r[col("approach")] == a)
                .unwrap_or_else(|| panic!("no row for {m} {a}"));
            let f = |c: &str| r[col(c)].parse::<f64>().unwrap_or_else(|_| panic!("{c}: {r:?}"));
            assert!(f("length_px") > 0.0);
            assert!((f("length_mm") / f("length_px") - 7.65).abs() < 0.01);
            assert!(f("coverage_pct") > 90.0, "{r:?}");
            assert!(f("drive_time_s") > 0.0);
            assert!(f("plan_ms") >= 0.0);
            assert!(f("workspace_bytes") > 0.0);
            assert!(f("efficiency") > 0.3 && f("efficiency") < 1.5, "{r:?}");
            assert_eq!(f("violations"), 0.0, "collision on {m} {a}");
            assert!(f("ratio_to_bcdc") > 0.0);
            if a == "bcdc" {
                assert_eq!(f("ratio_to_bcdc"), 1.0);
            }
            assert_eq!(r[col("paper_ratio")], if m.starts_with("02_003") { "1" } else { "" });
        }
    }
    for s in &sums {
        assert!(s[col("mean_ratio_to_bcdc")].parse::<f64>().is_ok(), "{s:?}");
        assert!(s[col("median_plan_ms")].parse::<f64>().is_ok(), "{s:?}");
        assert!(s[col("worst_coverage_pct")].parse::<f64>().is_ok(), "{s:?}");
    }
}

#[test]
fn json_has_runs_summary_and_paper_ratios() {
    let v: serde_json::Value = serde_json::from_str(&bench("json")).expect("valid JSON");
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2 * APPROACHES.len());
    for r in runs {
        assert!(r["length_px"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["ratio_to_bcdc"].as_f64().unwrap() > 0.0, "{r}");
        assert_eq!(r["violations"], 0, "{r}");
        assert!(r["min_clearance_px"].as_f64().unwrap() >= 8.5 - 1.0, "{r}");
        assert_eq!(r["plan_ms_runs"].as_array().unwrap().len(), 1);
    }
    let d3 = runs.iter().find(|r| r["map"] == "02_003__300x300").unwrap();
    assert_eq!(d3["paper_ratio"], 1.0);
    assert_eq!(d3["paper_figure"], "9(d)");
    let summary = v["summary"].as_array().unwrap();
    let names: Vec<&str> = summary.iter().map(|s| s["approach"].as_str().unwrap()).collect();
    assert_eq!(names, APPROACHES);
    for s in summary {
        assert!(s["mean_ratio_to_bcdc"].as_f64().is_some(), "{s}");
        assert_eq!(s["paper_mean_ratio_table2"], 1.0, "{s}");
        assert_eq!(s["maps"], 2);
        assert_eq!(s["collisions"], 0);
    }
    assert_eq!(v["paper_ratios"].as_array().unwrap().len(), 4);
    assert_eq!(v["settings"]["repeat"], 1);
}

#[test]
fn markdown_tables_are_well_formed() {
    let md = bench("md");
    let mut tables = 0;
    let mut cols: Option<usize> = None;
    let mut lines_in_table = 0;
    for line in md.lines().chain(std::iter::once("")) {
        if !line.starts_with('|') {
            if cols.is_some() {
                tables += 1;
                assert!(lines_in_table >= 3, "header, separator and a row");
            }
            cols = None;
            lines_in_table = 0;
            continue;
        }
        assert!(line.ends_with('|'), "{line}");
        let n = line.replace("\\|", "").matches('|').count() - 1;
        if lines_in_table == 1 {
            assert!(line.chars().all(|c| "|-: ".contains(c)), "separator: {line}");
        }
        match cols {
            None => cols = Some(n),
            Some(c) => assert_eq!(c, n, "{line}"),
        }
        lines_in_table += 1;
    }
    assert_eq!(tables, 3, "runs, ratios, per approach:\n{md}");
    for a in APPROACHES {
        assert!(md.contains(&format!("| 02_001__120x222 | {a} |")), "{a}:\n{md}");
        assert!(md.contains(&format!("| 02_003__300x300 | {a} |")), "{a}:\n{md}");
    }
    assert!(md.contains("| map | auto / bcdc |"), "{md}");
    assert!(md.contains("1.000 (Fig. 9(d))"), "{md}");
    assert!(md.contains("| **mean, all maps** |"), "{md}");
}

#[test]
fn a_directory_is_every_map_in_it_sorted() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["02_003__300x300.png", "02_001__120x222.png"] {
        std::fs::copy(map(name), dir.path().join(name)).unwrap();
    }
    std::fs::write(dir.path().join("notes.txt"), "not a map").unwrap();
    let out = dir.path().join("bench.csv");
    let o = isoc(&[
        "bench",
        dir.path().to_str().unwrap(),
        "-w",
        "17px",
        "--repeat",
        "1",
        "--approach",
        "inertia,bcdc",
        "--format",
        "csv",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    assert_eq!(stdout(&o), "");
    let csv = std::fs::read_to_string(&out).unwrap();
    let maps: Vec<&str> = csv
        .lines()
        .filter(|l| l.starts_with("run,"))
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(maps, ["02_001__120x222", "02_001__120x222", "02_003__300x300", "02_003__300x300"]);
}

#[test]
fn table_format_and_mm_robot_width() {
    let [a, _] = small_maps();
    let o =
        isoc(&["bench", &a, "-w", "130mm", "--repeat", "1", "-a", "bcdc", "--speed-mm-s", "50"]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("02_001__120x222  bcdc"), "{out}");
    assert!(out.contains("50.0 mm/s straight"), "{out}");
    assert!(out.contains("per approach"), "{out}");
}

#[test]
fn bad_inputs_fail_clearly() {
    let [a, _] = small_maps();
    let o = isoc(&["bench", "/nonexistent/map.png", "-w", "17px"]);
    assert_fails(&o, 2, &["error: ", "/nonexistent/map.png"]);

    let dir = tempfile::tempdir().unwrap();
    let o = isoc(&["bench", dir.path().to_str().unwrap(), "-w", "17px"]);
    assert_fails(&o, 2, &["error: ", "no map"]);

    let garbage = dir.path().join("garbage.png");
    std::fs::write(&garbage, "not a png").unwrap();
    let o = isoc(&["bench", garbage.to_str().unwrap(), "-w", "17px"]);
    assert_fails(&o, 2, &["error: ", "garbage.png"]);

    let o = isoc(&["bench", &a, "-w", "17px", "--approach", "auto,zigzag"]);
    assert_fails(&o, 2, &["zigzag", "auto, exhaustive, quadrant, inertia, bcdc"]);

    let o = isoc(&["bench", &a, "-w", "500px"]);
    assert_fails(&o, 2, &["error: ", "wider than the map"]);

    let o = isoc(&["bench", &a, "-w", "17px", "--repeat", "0"]);
    assert_fails(&o, 2, &["--repeat"]);

    let o = isoc(&["bench", "-w", "17px"]);
    assert_fails(&o, 2, &["MAP|DIR"]);
}

#[test]
fn a_bad_map_in_a_folder_is_a_row_and_the_bench_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(map("02_001__120x222.png"), dir.path().join("02_001__120x222.png")).unwrap();
    std::fs::write(dir.path().join("broken.png"), "not a png").unwrap();
    let o = isoc(&[
        "bench",
        dir.path().to_str().unwrap(),
        "-w",
        "17px",
        "--repeat",
        "1",
        "--approach",
        "inertia,bcdc",
        "--format",
        "csv",
    ]);
    assert_fails(&o, 2, &["1 of 2 maps could not be benchmarked", "broken.png"]);
    let csv = stdout(&o);
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let header = r.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    let rows: Vec<csv::StringRecord> =
        r.records().map(Result::unwrap).filter(|r| &r[0] == "run").collect();
    assert_eq!(rows.len(), 4, "{csv}");
    for row in &rows {
        match &row[col("map")] {
            "broken" => assert!(row[col("error")].contains("cannot read map"), "{row:?}"),
            "02_001__120x222" => {
                assert_eq!(&row[col("error")], "");
                assert!(row[col("length_px")].parse::<f64>().unwrap() > 0.0);
            }
            other => panic!("unexpected map {other}"),
        }
    }
}
