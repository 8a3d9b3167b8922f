//! Generates furnished floor plans ([`isoc_host::maps::furnished`]):
//!
//! ```sh
//! cargo run --release -p isoc-host --example furnish -- --seed 7 --size 1000x800 [--rotate 20] --out room.png
//! cargo run --release -p isoc-host --example furnish -- --shipped maps/generated   # the shipped set
//! ```
//!
//! It never overwrites a file unless `--force` is given.

use std::path::{Path, PathBuf};

use clap::Parser;
use isoc_host::maps::furnished::{furnish, FurnishParams, SHIPPED};

#[derive(Parser)]
#[command(about = "Generate furnished floor plans (white free, black obstacle)")]
struct Cli {
    /// The seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Canvas size, WIDTHxHEIGHT px.
    #[arg(long, default_value = "1000x800", value_parser = size)]
    size: (u32, u32),
    /// Rotation of the plan on the canvas, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    rotate: f64,
    /// The PNG to write.
    #[arg(long, required_unless_present = "shipped")]
    out: Option<PathBuf>,
    /// Write the shipped set (maps/generated) into this directory instead.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    shipped: Option<PathBuf>,
    /// Overwrite existing files.
    #[arg(long)]
    force: bool,
}

fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let p = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("'{s}' is not WIDTHxHEIGHT"));
    Ok((p(w)?, p(h)?))
}

fn write(params: &FurnishParams, out: &Path, force: bool) -> Result<(), String> {
    if out.exists() && !force {
        return Err(format!("'{}' exists (give --force to overwrite it)", out.display()));
    }
    let plan = furnish(params).map_err(|e| e.to_string())?;
    plan.image.save(out).map_err(|e| format!("cannot write '{}': {e}", out.display()))?;
    println!(
        "wrote {} ({} x {} px, seed {}, rotated {}°): {} rooms, {} doors, {} pieces of furniture",
        out.display(),
        params.width,
        params.height,
        params.seed,
        params.rotate_deg,
        plan.rooms.len(),
        plan.doors.len(),
        plan.pieces
    );
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match (&cli.shipped, &cli.out) {
        (Some(dir), _) => {
            SHIPPED.iter().try_for_each(|(name, p)| write(p, &dir.join(name), cli.force))
        }
        (None, Some(out)) => {
            let p = FurnishParams {
                seed: cli.seed,
                width: cli.size.0,
                height: cli.size.1,
                rotate_deg: cli.rotate,
            };
            write(&p, out, cli.force)
        }
        (None, None) => Err("give --out FILE or --shipped DIR".into()),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
