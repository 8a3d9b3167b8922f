//! What to plan: the orientation approach and the planner's parameters.

use crate::geometry::Point;

/// How the beam is oriented.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Approach {
    /// Best of the candidate orientations by the length of the complete path (default):
    /// several orientations (main wall directions, inertia axis, the best minima of a proxy)
    /// built in full, each with both beams and three completion variants.
    Auto,
    /// `auto` in a hurry: the two main wall directions and the inertia axis estimated, the best
    /// one built with the uniform beam and point-target completion. About four times faster,
    /// paths about 2 % longer (for replanning on board).
    AutoQuick,
    /// The paper's first approach: slope search over `[0, pi)`.
    Exhaustive,
    /// The paper's second approach: four-quadrant map composition over `[0, pi/4]`.
    Quadrant,
    /// The paper's third approach: the map's inertia axis.
    Inertia,
    /// Boustrophedon cellular decomposition (the paper's baseline), swept along the better axis.
    Bcdc,
    /// BCDC swept along the best of four directions (0, 45, 90, 135 degrees).
    BcdcBest,
}

impl Approach {
    /// Every approach.
    pub const ALL: [Approach; 7] = [
        Approach::Auto,
        Approach::AutoQuick,
        Approach::Exhaustive,
        Approach::Quadrant,
        Approach::Inertia,
        Approach::Bcdc,
        Approach::BcdcBest,
    ];

    /// The three approaches of the paper.
    pub const PAPER: [Approach; 3] = [Approach::Exhaustive, Approach::Quadrant, Approach::Inertia];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Approach::Auto => "auto",
            Approach::AutoQuick => "auto-quick",
            Approach::Exhaustive => "exhaustive",
            Approach::Quadrant => "quadrant",
            Approach::Inertia => "inertia",
            Approach::Bcdc => "bcdc",
            Approach::BcdcBest => "bcdc-best",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(s: &str) -> Option<Approach> {
        Approach::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// What to plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanParams {
    /// Robot (disc) diameter `w`, px; also the main line spacing `b`.
    pub robot_width_px: f32,
    /// Orientation approach.
    pub approach: Approach,
    /// Start point; `None`: the top-left corner of the largest region.
    pub start: Option<Point>,
    /// Speck filter: 8-connected obstacle components smaller than this many pixels are treated
    /// as free space (0 = off). At most [`crate::grid::regions::MAX_SPECK_AREA`].
    pub min_obstacle_area_px: u32,
    /// Force the beam orientation, degrees (skips the search).
    pub angle_deg: Option<f32>,
    /// Completion adds visits until this share of the coverable pixels is covered, percent
    /// (it picks the visits with the best gain per detour length first).
    pub coverage_goal_pct: f32,
    /// What a radian of turning costs when `auto` (and BCDC's sweep choice) compare complete
    /// paths, in px of straight driving: 0 compares lengths only (the paper's measure); the
    /// straight speed over the turn rate (in px) compares driving times.
    pub turn_cost_px_per_rad: f32,
    /// Safety margin, px: the robot's centre keeps at least `robot_width_px / 2 + margin_px`
    /// from every obstacle square and from the map border (exact geometry); coverage still
    /// counts what the body, `robot_width_px` wide, sweeps.
    pub margin_px: f32,
}

impl Default for PlanParams {
    fn default() -> Self {
        PlanParams {
            robot_width_px: 17.0,
            approach: Approach::Auto,
            start: None,
            min_obstacle_area_px: 0,
            angle_deg: None,
            coverage_goal_pct: DEFAULT_COVERAGE_GOAL_PCT,
            turn_cost_px_per_rad: 0.0,
            margin_px: 0.0,
        }
    }
}

/// Default of [`PlanParams::coverage_goal_pct`].
pub const DEFAULT_COVERAGE_GOAL_PCT: f32 = 99.6;
