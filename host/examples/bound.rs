//! The area bound and the dead-end bound ([`isoc_host::bench::length_bound`]) of each map:
//!
//! ```sh
//! cargo run --release -p isoc-host --example bound -- maps/*.png [--width 17] [--goal 99.6]
//! ```

use std::path::PathBuf;

use clap::Parser;
use isoc_host::bench::length_bound::lower_bound;
use isoc_host::maps;

#[derive(Parser)]
#[command(about = "Lower bounds on the length of a covering path")]
struct Cli {
    /// Maps.
    #[arg(required = true)]
    maps: Vec<PathBuf>,
    /// Robot width, px.
    #[arg(long, default_value_t = 17.0)]
    width: f64,
    /// Coverage goal, percent, for the second pair of bounds.
    #[arg(long, default_value_t = 99.6)]
    goal: f64,
}

fn main() {
    let cli = Cli::parse();
    println!(
        "| map | coverable px | area bound px | dead-end bound px | gain | branches | best branch px | area bound at {g} % | dead-end bound at {g} % | edge px | wall-only px | edge covers % | edge + rest / w px |",
        g = cli.goal
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for path in &cli.maps {
        let map = match maps::load(path) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        };
        let b = lower_bound(&map, cli.width, cli.goal);
        let name = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        println!(
            "| {name} | {} | {:.0} | {:.0} | {:+.2} % | {} | {:.0} | {:.0} | {:.0} | {} | {} | {:.1} | {:.0} |",
            b.coverable_px,
            b.area_px,
            b.tight_px,
            100.0 * (b.tight_px / b.area_px - 1.0),
            b.branches,
            b.best_branch_px,
            b.area_goal_px,
            b.tight_goal_px,
            b.edge_samples,
            b.wall_only_px,
            100.0 * b.edge_covers_px as f64 / b.coverable_px.max(1) as f64,
            b.edge_samples as f64 + (b.coverable_px - b.edge_covers_px) as f64 / cli.width
        );
    }
}
