//! The matrix of issue 24: `isoc send --localize` on robots whose odometry errors are not among
//! the presets (wheel base ±2 %, diameter ratio ±1 %, slip 2 and 3 %, both signs), on five maps
//! (02_003, the speckled laboratory 03_001, two furnished floor plans, two rooms joined by a
//! narrow corridor), three seeds each, at contact tolerance 0, in simulated time.
//!
//! Done when every run has no collision, at least 90 % of the runs complete with at least 98 %
//! of the plan's own coverage (the same judge on the plan's path) and the rest stop with a
//! message, and the true position lies within 3 times the reported spread at at least 99 % of
//! the stops of each odometry value (the figure per value and per preset is printed).
//!
//! CI runs one representative case (the harshest corner of the matrix on 02_003); the whole
//! matrix is `#[ignore]`d and run by `scripts/slow.sh`. `ISOC_MATRIX_MAPS` (comma-separated
//! names) and `ISOC_MATRIX_SEEDS` (`1,2,3`) run a part of it; `ISOC_MATRIX_FILTER=user_map,floor`
//! turns on the filter's settings named (`LocalizeConfig::match_user_map`, `map_floor`), and
//! `ISOC_MATRIX_ROBOTS` (labels as printed, `|`-separated) runs only the robots named.
//! `ISOC_LOC_TRACE=<file>` appends one line a stop (stop, corner, move, the true position less
//! the estimate in x and y, the reported spread, the heading's error and spread in degrees,
//! the distance, the slip assumed), to read a run's consistency from.

mod localize_support;

use localize_support::{run, Case, Odometry, Outcome};

/// The unseen values: every sign of wheel base ±2 % and ratio ±1 %, at slip 2 % and 3 %.
fn unseen() -> Vec<Odometry> {
    let mut v = Vec::new();
    for slip in [0.02, 0.03] {
        for base in [0.02, -0.02] {
            for ratio in [1.01, 0.99] {
                v.push(Odometry { base, ratio, slip });
            }
        }
    }
    v
}

/// The share of stops within 3 sigma is at least this (the issue's).
const CONSISTENT: f64 = 0.99;
/// A completed run covers at least this share of the plan's own coverage (the issue's).
const COMPLETE: f64 = 0.98;

fn completed(o: &Outcome) -> bool {
    o.result.is_ok() && o.of_plan() >= COMPLETE
}

#[test]
fn unseen_odometry_errors_on_02_003_complete_with_an_honest_estimate() {
    // Wheel base 2 % short, right wheel 1 % smaller, 3 % slip: opposite in sign to every preset.
    let odometry = Odometry { base: -0.02, ratio: 0.99, slip: 0.03 };
    let o = run(&Case::new("02_003__300x300.png", odometry, 1));
    eprintln!("{}: {}", odometry.label(), o.line());
    assert_eq!(o.collisions, 0);
    assert!(completed(&o), "{}", o.line());
    let share = o.within_3sigma as f64 / o.stops as f64;
    assert!(share >= CONSISTENT, "{}", o.line());
}

#[test]
#[ignore = "the whole matrix: scripts/slow.sh"]
fn the_matrix_of_issue_24() {
    let all = "02_003__300x300.png,03_001__640x640.png,furn_09__300x400.png,furn_24_r12__300x400.png,two_rooms";
    let maps_env = std::env::var("ISOC_MATRIX_MAPS").unwrap_or_else(|_| all.to_string());
    let maps: Vec<&str> = maps_env.split(',').collect();
    let seeds: Vec<u64> = std::env::var("ISOC_MATRIX_SEEDS")
        .unwrap_or_else(|_| "1,2,3".into())
        .split(',')
        .map(|s| s.trim().parse().expect("ISOC_MATRIX_SEEDS: numbers"))
        .collect();
    let filter = std::env::var("ISOC_MATRIX_FILTER").unwrap_or_default();
    let (match_user_map, map_floor) = (filter.contains("user_map"), filter.contains("floor"));
    let mut values: Vec<(String, Odometry)> =
        unseen().into_iter().map(|o| (o.label(), o)).collect();
    values.push(("preset typical".into(), Odometry::TYPICAL));
    values.push(("preset poor".into(), Odometry::POOR));
    if let Ok(names) = std::env::var("ISOC_MATRIX_ROBOTS") {
        let names: Vec<&str> = names.split('|').map(str::trim).collect();
        values.retain(|(label, _)| names.contains(&label.as_str()));
        assert!(!values.is_empty(), "ISOC_MATRIX_ROBOTS names no robot of the matrix");
    }
    let (mut runs, mut done, mut collisions) = (0, 0, 0);
    let mut failures = Vec::new();
    let mut inconsistent: Vec<String> = Vec::new();
    eprintln!("| odometry | runs | completed | collisions | stops within 3 sigma |");
    eprintln!("|---|---:|---:|---:|---:|");
    for (label, odometry) in &values {
        let (mut n, mut ok, mut hit, mut stops, mut within) = (0, 0, 0, 0, 0);
        for &map in &maps {
            for &seed in &seeds {
                let case = Case { match_user_map, map_floor, ..Case::new(map, *odometry, seed) };
                let o = run(&case);
                eprintln!("{map} {label} seed {seed}: {}", o.line());
                if let (false, Ok(text)) = (completed(&o), &o.result) {
                    // What the mission says it left out, and why.
                    eprintln!("  {text}");
                }
                n += 1;
                ok += usize::from(completed(&o));
                hit += o.collisions;
                stops += o.stops;
                within += o.within_3sigma;
                if let Err(e) = &o.result {
                    assert!(!e.is_empty(), "a stop says why");
                }
                if !completed(&o) {
                    failures.push(format!("{map} {label} seed {seed}: {}", o.line()));
                }
            }
        }
        let share = within as f64 / stops.max(1) as f64;
        eprintln!("| {label} | {n} | {ok} | {hit} | {:.2} % of {stops} |", 100.0 * share);
        if share < CONSISTENT {
            inconsistent.push(format!("{label}: {:.2} % within 3 sigma", 100.0 * share));
        }
        runs += n;
        done += ok;
        collisions += hit;
    }
    eprintln!("{done} of {runs} runs completed; {collisions} collisions");
    for f in &failures {
        eprintln!("not completed: {f}");
    }
    assert_eq!(collisions, 0);
    assert!(inconsistent.is_empty(), "{inconsistent:?}");
    assert!(done as f64 >= 0.9 * runs as f64, "{done} of {runs}");
}
