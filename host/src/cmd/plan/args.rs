//! The arguments of `isoc plan`, and the names of its choices on the command line.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use isoc_core::grid::regions::MAX_SPECK_AREA;
use isoc_core::plan::{Approach, DEFAULT_COVERAGE_GOAL_PCT};

use crate::planner::drive_model::Objective;
use crate::units::parse_positive;
use crate::units::{parse_coverage_goal, parse_margin, parse_start, Length, Point as StartPoint};

/// How unknown map cells are planned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum UnknownArg {
    /// Unknown cells are obstacles (safe: the robot never enters what the map does not know).
    #[default]
    Obstacle,
    /// Unknown cells are free space: plan through them.
    Free,
}

impl UnknownArg {
    /// The name in `plan.json` and the summary.
    pub fn name(self) -> &'static str {
        match self {
            UnknownArg::Obstacle => "obstacle",
            UnknownArg::Free => "free",
        }
    }
}

/// Orientation approach (the paper's three, the automatic choice, and the BCDC baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ApproachArg {
    /// Best of candidate orientations by the length of the complete path.
    Auto,
    /// auto in a hurry: one orientation built in full, one way (about four times faster, paths
    /// about 2 % longer).
    AutoQuick,
    /// The paper's first approach: slope search over [0, pi).
    Exhaustive,
    /// The paper's second approach: four-quadrant composition over [0, pi/4].
    Quadrant,
    /// The paper's third approach: the map's inertia axis.
    Inertia,
    /// Boustrophedon cellular decomposition (the paper's baseline), swept along the better axis.
    Bcdc,
    /// BCDC swept along the best of 0, 45, 90 and 135 degrees.
    BcdcBest,
}

impl From<ApproachArg> for Approach {
    fn from(a: ApproachArg) -> Self {
        match a {
            ApproachArg::Auto => Approach::Auto,
            ApproachArg::AutoQuick => Approach::AutoQuick,
            ApproachArg::Exhaustive => Approach::Exhaustive,
            ApproachArg::Quadrant => Approach::Quadrant,
            ApproachArg::Inertia => Approach::Inertia,
            ApproachArg::Bcdc => Approach::Bcdc,
            ApproachArg::BcdcBest => Approach::BcdcBest,
        }
    }
}

fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

/// Arguments of `isoc plan`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
Coordinates are pixels in the image frame: x to the right, y down, origin at the top-left corner;
angles are degrees from +x towards +y. Map pixels are free when white (luma >= 128, alpha != 0);
a ROS map_server YAML file is read as nav2_map_server reads it (mode trinary, scale or raw,
negate, thresholds); unknown cells are obstacles unless --unknown free. plan.json carries the
path also in the ROS map frame (metres, y up, the YAML's origin): waypoints_m.

Exit codes: 0 planned; 2 bad arguments or unusable input; 1 planning or output failure.")]
pub struct PlanArgs {
    /// The map: PNG or PGM image (white free, black obstacle) or ROS map_server YAML.
    #[arg(value_name = "MAP")]
    pub map: PathBuf,

    /// Robot (disc) diameter, also the spacing of the main lines, with its unit: 17px, 130mm,
    /// 13cm, 0.13m.
    #[arg(long, short = 'w', value_name = "N<px|mm|m>", allow_hyphen_values = true)]
    pub robot_width: Length,

    /// Safety margin the robot's body keeps from every obstacle, beyond touching: 10mm, 1.5px,
    /// 0.02m [default: 0, the body may touch a wall]. Real robots drift: 10-20 mm is typical.
    #[arg(long, value_name = "N<px|mm|m>", value_parser = parse_margin, default_value = "0",
          allow_hyphen_values = true)]
    pub margin: Length,

    /// Millimetres per pixel [default: the YAML map's resolution, else 7.65]. Overrides a YAML
    /// map's resolution.
    #[arg(long, value_name = "MM_PER_PX", value_parser = parse_positive, allow_hyphen_values = true)]
    pub resolution: Option<f64>,

    /// How the beam of main lines is oriented.
    #[arg(long, short = 'a', value_enum, default_value_t = ApproachArg::Auto)]
    pub approach: ApproachArg,

    /// Start position: X,Y in pixels (image frame) or Xm,Ym in metres (ROS map frame), e.g.
    /// 120,40 or 1.20m,3.45m [default: a corner of the largest region].
    #[arg(long, value_name = "X,Y", value_parser = parse_start, allow_hyphen_values = true)]
    pub start: Option<StartPoint>,

    /// Heading of the robot at the start, degrees (stored in [0, 360)) [default: the direction
    /// of the first leg].
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    pub start_heading: Option<f64>,

    /// Treat obstacle specks smaller than this many pixels (8-connected) as free space
    /// (at most 4096).
    #[arg(long, value_name = "PX", default_value_t = 0,
          value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_SPECK_AREA)))]
    pub min_obstacle_area: u32,

    /// Force the orientation of the main lines, degrees (skips the search).
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    pub angle: Option<f64>,

    /// What auto (and BCDC's choice of sweep) minimises: the path length (the paper's measure),
    /// or the Khepera III's estimated driving time (a radian of turning costs the distance the
    /// robot drives straight meanwhile).
    #[arg(long, value_enum, default_value_t = Objective::Length)]
    pub objective: Objective,

    /// Coverage goal, percent of the coverable pixels: completion adds visits (best gain per
    /// driven length first) until this much is covered [default: 99.6]. 0 drives the lanes and
    /// their links only.
    #[arg(long, value_name = "PCT", value_parser = parse_coverage_goal,
          default_value_t = DEFAULT_COVERAGE_GOAL_PCT, allow_hyphen_values = true)]
    pub coverage_goal: f32,

    /// Unknown map cells (ROS YAML maps): obstacles, or free space to plan through.
    #[arg(long, value_enum, default_value_t = UnknownArg::Obstacle)]
    pub unknown: UnknownArg,

    /// Plan every region of the map, each as its own mission in one plan.json (`missions`;
    /// `isoc send --mission N` drives one).
    #[arg(long)]
    pub all_regions: bool,

    /// Write the plan as JSON to this file (without it, a summary is printed).
    #[arg(long, short = 'o', value_name = "plan.json")]
    pub output: Option<PathBuf>,

    /// Draw the plan as SVG.
    #[arg(long, value_name = "plan.svg")]
    pub svg: Option<PathBuf>,

    /// Draw the plan as PNG (the SVG, rendered).
    #[arg(long, value_name = "plan.png")]
    pub png: Option<PathBuf>,

    /// Also verify the path with the independent checker (collisions, coverage) and print its
    /// figures; exit 1 if it finds a collision.
    #[arg(long)]
    pub check: bool,

    /// Print the summary as one JSON object on stdout (warnings stay on stderr).
    #[arg(long, conflicts_with = "quiet")]
    pub json: bool,

    /// Print nothing but errors.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}
