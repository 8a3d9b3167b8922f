//! Length against coverage goal: plans every map at each goal and prints the length (and its
//! growth over the previous goal), the coverage reached and the completion items:
//!
//! ```sh
//! cargo run --release -p isoc-host --example goal_curve -- maps/*.png \
//!     [--goals 0,99,99.5,99.6,99.8] [--approach auto] [--width 17]
//! ```
//!
//! Goal 0 is the lanes and their links alone (no completion).

use std::path::PathBuf;

use clap::Parser;
use isoc_core::plan::{Approach, PlanParams};
use isoc_host::bench::efficiency;
use isoc_host::checker;
use isoc_host::maps;
use isoc_host::planner::plan_map;

#[derive(Parser)]
#[command(about = "Path length against coverage goal")]
struct Cli {
    /// Maps.
    #[arg(required = true)]
    maps: Vec<PathBuf>,
    /// Coverage goals, percent.
    #[arg(long, value_delimiter = ',', default_value = "0,99,99.5,99.6,99.8")]
    goals: Vec<f32>,
    /// Approach.
    #[arg(long, default_value = "auto")]
    approach: String,
    /// Robot width, px.
    #[arg(long, default_value_t = 17.0)]
    width: f64,
}

fn main() {
    let cli = Cli::parse();
    let Some(approach) = Approach::from_name(&cli.approach) else {
        eprintln!("error: unknown approach '{}'", cli.approach);
        std::process::exit(2);
    };
    let mut head = vec!["map".to_string()];
    for g in &cli.goals {
        head.push(format!("{g} %: length px (coverage %, items, eff)"));
    }
    println!("| {} |", head.join(" | "));
    println!("|---|{}", "---:|".repeat(cli.goals.len()));
    for path in &cli.maps {
        let map = maps::load(path).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2);
        });
        let name = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let mut row = vec![name];
        let mut last: Option<f64> = None;
        for &goal in &cli.goals {
            let params = PlanParams {
                robot_width_px: cli.width as f32,
                approach,
                coverage_goal_pct: goal,
                ..PlanParams::default()
            };
            match plan_map(&map, &params) {
                Ok(p) => {
                    let pts: Vec<(f64, f64)> =
                        p.waypoints.iter().map(|w| (f64::from(w.p.x), f64::from(w.p.y))).collect();
                    let rep = checker::check(&map, cli.width, 0.0, &pts);
                    let len = f64::from(p.summary.stats.length_px);
                    let grow = last
                        .map_or(String::new(), |l| format!(" {:+.1} %", 100.0 * (len / l - 1.0)));
                    row.push(format!(
                        "{len:.0}{grow} ({:.2}, {}, {:.3})",
                        rep.coverage_pct,
                        p.summary.stats.extra_targets,
                        efficiency(rep.coverable_px as f64, cli.width, len)
                    ));
                    last = Some(len);
                }
                Err(e) => row.push(format!("failed: {e}")),
            }
        }
        println!("| {} |", row.join(" | "));
    }
}
