//! The report of `docs/robot.md` ("Odometry errors, calibration and `--localize`"): the ten
//! maps (130 mm robot, 20 mm margin), `--odometry-error typical`, three seeds each, driven open
//! loop, open loop with the wheel base and ratio `isoc calibrate` measured (UMBmark with the
//! robot's ultrasound, 20 runs a direction, in a 3 m room), and with `isoc send --localize`; on
//! the in-process simulator at contact tolerance 0, the link at 115 200 baud.
//!
//! ```text
//! cargo run -p isoc-e2e --example odometry_report -- [--maps 02_003,03_001] [--seeds 1,2,3] [--modes open,calibrated,localize] [--errors typical|calibrated|poor] [--slip FRACTION]
//! ```
//! Prints one Markdown row per run, then the table per map and mode (means over the seeds).

use isoc_e2e::odometry::{calibrate_robot, drive_with, plan_with_margin, Mode, Outcome};
use khepera_sim::model::OdometryError;

/// UMBmark runs each way for the calibrated column.
const CALIBRATION_RUNS: u32 = 20;

fn list(args: &[String], flag: &str) -> Option<Vec<String>> {
    let i = args.iter().position(|a| a == flag)?;
    Some(args.get(i + 1)?.split(',').map(str::to_string).collect())
}

fn hms(s: f64) -> String {
    let s = s.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let all: Vec<String> = std::fs::read_dir(isoc_e2e::root().join("maps"))
        .expect("maps/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".png"))
        .collect();
    let mut maps: Vec<String> = match list(&args, "--maps") {
        Some(prefixes) => {
            all.into_iter().filter(|m| prefixes.iter().any(|p| m.starts_with(p.as_str()))).collect()
        }
        None => all,
    };
    maps.sort();
    let seeds: Vec<u64> = list(&args, "--seeds")
        .map(|v| v.iter().map(|s| s.parse().expect("a seed")).collect())
        .unwrap_or_else(|| vec![1, 2, 3]);
    let modes = list(&args, "--modes")
        .unwrap_or_else(|| vec!["open".into(), "calibrated".into(), "localize".into()]);
    let errors = match list(&args, "--errors").as_deref() {
        None => OdometryError::Typical,
        Some([e]) if e == "typical" => OdometryError::Typical,
        Some([e]) if e == "calibrated" => OdometryError::Calibrated,
        Some([e]) if e == "poor" => OdometryError::Poor,
        Some(other) => panic!("--errors calibrated|typical|poor, not {other:?}"),
    };
    // isoc send --localize --slip, when given.
    let slip: Option<String> = list(&args, "--slip").and_then(|v| v.first().cloned());
    let dir = tempfile::tempdir().expect("temp dir");
    println!("| map | mode | seed | result | collisions | coverage % | end error mm | mission time | moves | stops | sensing s | s / stop | bytes / stop |");
    println!("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows: Vec<(String, String, Outcome)> = Vec::new();
    for map in &maps {
        let plan = plan_with_margin(map, dir.path());
        let real = isoc_e2e::map_path(map);
        for seed in &seeds {
            for mode in &modes {
                let m = match mode.as_str() {
                    "open" => Mode::OpenLoop,
                    "calibrated" => {
                        let (b, e) = calibrate_robot(errors, *seed, CALIBRATION_RUNS);
                        Mode::Calibrated { wheel_base_mm: b, wheel_ratio: e }
                    }
                    "localize" => Mode::Localize,
                    other => panic!("unknown mode {other}"),
                };
                let extra: Vec<&str> = slip.iter().flat_map(|s| ["--slip", s.as_str()]).collect();
                let o = drive_with(&plan, &real, m, errors, *seed, &extra);
                let label = match m {
                    Mode::Calibrated { wheel_base_mm, wheel_ratio } => {
                        format!("calibrated ({wheel_base_mm:.2} mm, {wheel_ratio:.4})")
                    }
                    _ => m.label().to_string(),
                };
                let result = match &o.failure {
                    None => "completed".to_string(),
                    Some(f) if f.contains("stalled") => {
                        let at = f.split_whitespace().nth(1).unwrap_or("?");
                        format!("stalled at move {at}")
                    }
                    Some(f) => {
                        eprintln!("{} {label} seed {seed}: {f}", &map[..6]);
                        f.chars().take(60).collect()
                    }
                };
                let l = o.localized.unwrap_or_default();
                let per = |v: f64| if l.stops == 0 { 0.0 } else { v / l.stops as f64 };
                println!(
                    "| {} | {label} | {seed} | {result} | {} | {:.2} | {:.1} | {} | {} | {} | {:.0} | {:.3} | {:.0} |",
                    &map[..6],
                    o.collisions,
                    o.coverage_pct,
                    o.end_error_mm,
                    hms(o.time_s),
                    o.moves,
                    l.stops,
                    l.sensing_s,
                    per(l.sensing_s),
                    per(l.sensing_bytes as f64)
                );
                rows.push((map.clone(), m.label().to_string(), o));
            }
        }
    }
    println!();
    println!("| map | mode | completed | collisions | coverage % (min) | end error mm (max) | mission time (mean) |");
    println!("|---|---|---:|---:|---:|---:|---:|");
    for map in &maps {
        for mode in ["open loop", "calibrated", "--localize"] {
            let r: Vec<&Outcome> =
                rows.iter().filter(|(m, l, _)| m == map && l == mode).map(|(_, _, o)| o).collect();
            if r.is_empty() {
                continue;
            }
            let done = r.iter().filter(|o| o.failure.is_none()).count();
            let coll: usize = r.iter().map(|o| o.collisions).sum();
            let cov = r.iter().map(|o| o.coverage_pct).fold(f64::INFINITY, f64::min);
            let end = r.iter().map(|o| o.end_error_mm).fold(0.0, f64::max);
            let t = r.iter().map(|o| o.time_s).sum::<f64>() / r.len() as f64;
            println!(
                "| {} | {mode} | {done}/{} | {coll} | {cov:.2} | {end:.0} | {} |",
                &map[..6],
                r.len(),
                hms(t)
            );
        }
    }
}
