//! Compiles plans into Khepera III missions and prints their size and the pose error that
//! encoder rounding leaves: `cargo run --release -p isoc-host --example mission_report -- plan.json...`

use std::path::Path;

use isoc_host::planfile::PlanFile;
use khepera_protocol::motion::{compile, DriveConfig, Move};

fn main() {
    let cfg = DriveConfig::default();
    println!("| plan | moves | commands | bytes | est. drive | largest rounding error (mm) | end error (mm) | one pulse (mm) |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for arg in std::env::args().skip(1) {
        let plan = match PlanFile::load(Path::new(&arg)) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {arg}: {e}");
                std::process::exit(2);
            }
        };
        let wps: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
        let mut out = vec![Move::default(); 4 * wps.len() + 8];
        let heading = plan.start_heading_deg.to_radians();
        match compile(&wps, Some(heading), &cfg, &mut out) {
            Ok(s) => {
                let end = out[..s.moves].last().map_or(0.0, |m| m.rounding_error_mm());
                let secs = s.est_duration_s as u64;
                println!(
                    "| {} | {} | {} | {} | {}:{:02}:{:02} | {:.3} | {:.3} | {:.4} |",
                    Path::new(&arg)
                        .file_stem()
                        .map_or(arg.clone(), |s| s.to_string_lossy().into_owned()),
                    s.moves,
                    s.commands,
                    s.wire_bytes,
                    secs / 3600,
                    secs / 60 % 60,
                    secs % 60,
                    s.max_rounding_error_mm,
                    end,
                    cfg.mm_per_pulse
                );
            }
            Err(e) => {
                eprintln!("error: {arg}: {e}");
                std::process::exit(1);
            }
        }
    }
}
