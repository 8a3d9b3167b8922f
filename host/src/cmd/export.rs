//! `isoc export`: a plan's path for other tools (CSV, a ROS `nav_msgs/Path` YAML, GeoJSON).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::error::Error;
use crate::outputs::{refuse_clashes, Input, Output};
use crate::planfile::export;
use crate::planfile::PlanFile;

/// Export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// One row per waypoint: pixels, image-frame mm, map-frame metres, yaw.
    Csv,
    /// A nav_msgs/Path message as YAML (map frame, a pose per waypoint with its yaw).
    RosPath,
    /// A GeoJSON FeatureCollection: the path and the start, in map-frame metres.
    Geojson,
}

/// Arguments of `isoc export`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
Coordinates are metres in the ROS map frame (x right, y up, the map YAML's origin; origin 0 for an
image map); CSV also gives pixels and image-frame millimetres. A waypoint's yaw is the direction
of the leg leaving it.

  isoc export plan.json --format ros-path -o path.yaml
  ros2 topic pub --once /plan nav_msgs/msg/Path \"$(cat path.yaml)\"

The plan is checked first: its pixels, millimetres and metres must agree (an edited point is
refused, exit 2). The file is written safely: to a temporary beside it, then renamed over it.

Exit codes: 0 written; 2 bad arguments, an unreadable or edited plan; 1 output failure.")]
pub struct ExportArgs {
    /// The plan file (`isoc plan -o`).
    #[arg(value_name = "plan.json")]
    pub plan: PathBuf,

    /// What to write.
    #[arg(long, short = 'f', value_enum)]
    pub format: ExportFormat,

    /// The mission of a plan of every region (`isoc plan --all-regions`), from 1.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub mission: usize,

    /// Write to this file instead of stdout.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `isoc export`.
pub fn run(args: &ExportArgs) -> Result<(), Error> {
    if let Some(out) = &args.output {
        refuse_clashes(
            &[Input { what: "the plan", path: args.plan.clone() }],
            &[Output { option: "-o", path: out }],
        )?;
    }
    let plan = PlanFile::load(&args.plan)?.mission(args.mission).map_err(Error::Usage)?;
    // An edited point (pixels, millimetres and metres that disagree) is not exported.
    crate::planfile::validate::check_geometry(&plan)
        .map_err(|e| Error::Usage(format!("refusing the plan '{}': {e}", args.plan.display())))?;
    let text = match args.format {
        ExportFormat::Csv => export::to_csv(&plan),
        ExportFormat::RosPath => export::to_ros_path(&plan),
        ExportFormat::Geojson => export::to_geojson(&plan),
    };
    match &args.output {
        Some(path) => crate::outputs::safe_write::write("-o", path, text.as_bytes())?,
        // A closed stdout (`isoc export ... | head`) is not an error worth a panic.
        None => {
            let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), text.as_bytes());
        }
    }
    Ok(())
}
