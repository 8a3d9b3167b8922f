//! The planned path and its figures.

use core::f32::consts::PI;

use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::params::Approach;

/// Kind of a leg of the path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegKind {
    /// Along a main segment.
    Main,
    /// An auxiliary segment (link between main segments, or to a completion target).
    #[default]
    Auxiliary,
}

/// A waypoint; `leg` is the kind of the leg that ends here (waypoint 0 is the start).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Waypoint {
    /// Position, px.
    pub p: Point,
    /// Kind of the leg arriving here.
    pub leg: LegKind,
}

/// Figures of a plan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanStats {
    /// Path length, px.
    pub length_px: f32,
    /// Length along main segments, px.
    pub main_length_px: f32,
    /// Length of auxiliary segments, px.
    pub aux_length_px: f32,
    /// Covered share of the coverable pixels, percent.
    pub coverage_pct: f32,
    /// Covered coverable pixels.
    pub covered_px: u32,
    /// Coverable pixels (free pixels within w/2 of the covered region's c-space).
    pub coverable_px: u32,
    /// Free pixels of the map (after the speck filter).
    pub free_px: u32,
    /// Free pixels no robot position in the covered region can reach.
    pub unreachable_px: u32,
    /// Number of c-space regions.
    pub regions: u32,
    /// Heading changes along the path.
    pub turns: u32,
    /// Summed absolute heading change, radians.
    pub turning_rad: f32,
    /// Number of main segments.
    pub main_segments: u32,
    /// Completion targets visited.
    pub extra_targets: u32,
    /// Segments or targets the router could not reach (left out of the path).
    pub skipped: u32,
    /// Segments or targets left out because the router ran out of room on the way (its search
    /// outgrew the scratch, or the route needed more than [`crate::route::MAX_ROUTE_POINTS`]
    /// points): apart from [`Self::skipped`], as more router scratch may reach them.
    pub route_budget_exceeded: u32,
    /// Obstacle specks removed by the filter.
    pub specks_removed: u32,
    /// The coverage goal was missed and completion had run out of room for items or boundary
    /// pieces ([`Self::shortfall`] says how much it needed: a workspace sized with
    /// [`crate::workspace::Needs::covering`] covers more).
    pub completion_capped: bool,
    /// The buffers that ran out without failing the plan.
    pub shortfall: Shortfall,
}

/// Buffers that ran out while planning without failing the plan: the plan is valid
/// (body-clear), but with more room it could cover more or be shorter. Each holds the most it
/// needed over the plan's builds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Shortfall {
    /// Main segments and completion items ([`crate::workspace::WorkspaceLayout::items`]):
    /// completion stopped adding candidates.
    pub items: Option<CapacityError>,
    /// The region's boundary pieces ([`crate::workspace::WorkspaceLayout::boundary_pieces`]):
    /// the border was cut short.
    pub boundary_pieces: Option<CapacityError>,
    /// The wall anchors of `auto`'s anchored beam ([`crate::beam::MAX_ANCHORS`]): where more walls
    /// qualified, the anchored beam was left out.
    pub anchors: Option<CapacityError>,
}

impl Shortfall {
    /// Records `e` (keeping the larger need of its buffer).
    pub fn note(&mut self, e: CapacityError) {
        let slot = match e.buffer {
            Buffer::BoundaryPieces => &mut self.boundary_pieces,
            Buffer::Anchors => &mut self.anchors,
            _ => &mut self.items,
        };
        match slot {
            Some(old) if old.needed >= e.needed => {}
            _ => *slot = Some(e),
        }
    }
}

/// Result of [`crate::plan::plan`]: the path is `out[..waypoints]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSummary {
    /// Approach used.
    pub approach: Approach,
    /// Beam orientation, radians in `[0, pi)` (image frame, from +x towards +y).
    pub angle_rad: f32,
    /// Start point.
    pub start: Point,
    /// Number of waypoints written.
    pub waypoints: usize,
    /// Figures.
    pub stats: PlanStats,
}

/// Heading changes below this (radians) are not turns.
const TURN_EPS: f32 = 0.5 * PI / 180.0;

/// Lengths and turns of a path.
pub(crate) fn path_stats(path: &[Waypoint]) -> PlanStats {
    let mut s = PlanStats::default();
    let mut heading: Option<f32> = None;
    for pair in path.windows(2) {
        let (a, b) = (pair[0].p, pair[1].p);
        let d = a.dist(b);
        if d < 1e-4 {
            continue;
        }
        s.length_px += d;
        match pair[1].leg {
            LegKind::Main => s.main_length_px += d,
            LegKind::Auxiliary => s.aux_length_px += d,
        }
        let hd = libm::atan2f(b.y - a.y, b.x - a.x);
        if let Some(prev) = heading {
            let mut dh = hd - prev;
            while dh > PI {
                dh -= 2.0 * PI;
            }
            while dh < -PI {
                dh += 2.0 * PI;
            }
            if libm::fabsf(dh) > TURN_EPS {
                s.turns += 1;
                s.turning_rad += libm::fabsf(dh);
            }
        }
        heading = Some(hd);
    }
    s
}
