//! Why planning failed, and which buffer was too small.
//!
//! Every fixed-capacity buffer of the planner reports running out the way `heapless` does: a
//! [`CapacityError`] naming the [`Buffer`], what it needed and what it had. Where running out
//! makes a plan impossible (the arena, the obstacle runs, the main segments, the output, the
//! order's scratch) `plan` returns it as [`PlanError::Capacity`]; where it only makes the plan
//! worse (completion items, boundary pieces, wall anchors, a route's search budget) the plan is
//! made and the shortfall is reported in its figures ([`crate::plan::Shortfall`],
//! [`crate::plan::PlanStats::route_budget_exceeded`]).

use core::fmt;

/// A buffer that was too small.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CapacityError {
    /// Which buffer.
    pub buffer: Buffer,
    /// What it needed: exact where the planner can count it, else at least this (the count
    /// when it ran out).
    pub needed: usize,
    /// What it held.
    pub capacity: usize,
}

impl CapacityError {
    /// `Err` if `needed` exceeds `capacity`.
    pub const fn check(buffer: Buffer, needed: usize, capacity: usize) -> Result<(), Self> {
        if needed > capacity {
            Err(CapacityError { buffer, needed, capacity })
        } else {
            Ok(())
        }
    }
}

impl fmt::Display for CapacityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}) too small: {} needed, {} available",
            self.buffer.name(),
            self.buffer.unit(),
            self.needed,
            self.capacity
        )
    }
}

/// The planner's fixed-capacity buffers: the regions of the workspace arena (in arena order,
/// [`crate::workspace::WorkspaceLayout::REGIONS`]) and the fixed arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The whole workspace arena (`u64` words).
    Arena,
    /// Bit plane: the map, then the coverable set.
    FreePlane,
    /// Bit plane: the region being covered.
    RegionPlane,
    /// Bit plane: the c-space, then the covered area.
    CoverPlane,
    /// The router's coarse grid and search heap (`u64` words).
    Router,
    /// Main segments and completion items.
    Items,
    /// The region's boundary pieces.
    BoundaryPieces,
    /// The visiting order of the items.
    Visits,
    /// `auto`'s kept lane orders.
    SavedVisits,
    /// The region's row extents (one per map row).
    RowExtents,
    /// The obstacle runs' row and block index (`u32` words).
    ObstacleIndex,
    /// The obstacle runs of the map.
    ObstacleRuns,
    /// The sure clear and sure blocked pixels (two bit planes, `u64` words).
    SurePlanes,
    /// The order's scratch (neighbour lists, cost cache), also completion's and the anchored
    /// beam's (`u32` words).
    Scratch,
    /// The output waypoints.
    Waypoints,
    /// The wall anchors of one beam ([`crate::beam::MAX_ANCHORS`]).
    Anchors,
    /// The points of one route ([`crate::route::MAX_ROUTE_POINTS`]).
    RoutePoints,
    /// The open list of one route's search (heap entries in the router's region).
    RouteSearch,
    /// Segments one order can take ([`crate::tour::MAX_ORDER_SEGMENTS`]).
    OrderSegments,
    /// Cells of a BCDC decomposition ([`crate::bcdc::MAX_CELLS`]).
    BcdcCells,
    /// Edges of the BCDC cell graph ([`crate::bcdc::MAX_ADJACENCIES`]).
    BcdcAdjacencies,
    /// Intervals of one BCDC slice ([`crate::bcdc::MAX_SLICE_INTERVALS`]).
    BcdcSliceIntervals,
    /// Runs of one BCDC slice ([`crate::bcdc::MAX_SLICE_RUNS`]).
    BcdcSliceRuns,
}

impl Buffer {
    /// A name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Buffer::Arena => "workspace arena",
            Buffer::FreePlane => "free-space plane",
            Buffer::RegionPlane => "region plane",
            Buffer::CoverPlane => "cover plane",
            Buffer::Router => "router scratch",
            Buffer::Items => "main segments and completion items",
            Buffer::BoundaryPieces => "boundary pieces",
            Buffer::Visits => "visiting order",
            Buffer::SavedVisits => "saved lane orders",
            Buffer::RowExtents => "row extents",
            Buffer::ObstacleIndex => "obstacle row index",
            Buffer::ObstacleRuns => "obstacle runs",
            Buffer::SurePlanes => "sure-pixel planes",
            Buffer::Scratch => "order scratch",
            Buffer::Waypoints => "output waypoints",
            Buffer::Anchors => "wall anchors",
            Buffer::RoutePoints => "route points",
            Buffer::RouteSearch => "route search",
            Buffer::OrderSegments => "order segments",
            Buffer::BcdcCells => "BCDC cells",
            Buffer::BcdcAdjacencies => "BCDC cell adjacencies",
            Buffer::BcdcSliceIntervals => "BCDC slice intervals",
            Buffer::BcdcSliceRuns => "BCDC slice runs",
        }
    }

    /// What its capacity counts.
    pub const fn unit(self) -> &'static str {
        match self {
            Buffer::Arena | Buffer::FreePlane | Buffer::RegionPlane | Buffer::CoverPlane => {
                "u64 words"
            }
            Buffer::Router | Buffer::SurePlanes => "u64 words",
            Buffer::Scratch => "u32 words",
            Buffer::Items | Buffer::BoundaryPieces | Buffer::OrderSegments => "items",
            Buffer::Visits | Buffer::SavedVisits => "visits",
            Buffer::RowExtents => "rows",
            Buffer::ObstacleIndex => "u32 words",
            Buffer::ObstacleRuns | Buffer::BcdcSliceRuns => "runs",
            Buffer::Waypoints | Buffer::RoutePoints => "points",
            Buffer::Anchors => "anchors",
            Buffer::RouteSearch => "heap entries",
            Buffer::BcdcCells => "cells",
            Buffer::BcdcAdjacencies => "edges",
            Buffer::BcdcSliceIntervals => "intervals",
        }
    }
}

/// Why planning failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// Robot width not a positive finite number.
    InvalidRobotWidth,
    /// [`crate::plan::PlanParams::turn_cost_px_per_rad`] negative or not finite.
    InvalidTurnCost,
    /// [`crate::plan::PlanParams::margin_px`] negative or not finite.
    InvalidMargin,
    /// Robot wider than the map.
    RobotWiderThanMap,
    /// The map has no pixel, or no free pixel.
    EmptyMap,
    /// The map is larger than the workspace.
    MapTooLarge {
        /// Map width.
        width: usize,
        /// Map height.
        height: usize,
        /// Largest width supported.
        max_width: usize,
        /// Largest height supported.
        max_height: usize,
    },
    /// The robot fits nowhere on the map.
    NoRoomForRobot,
    /// The start is outside the map.
    StartOutsideMap,
    /// The start is on an obstacle pixel.
    StartInObstacle,
    /// The start is free, but the robot does not fit there.
    StartTooCloseToObstacle,
    /// The robot's clearance disc is larger than the planner's discs reach
    /// ([`crate::grid::morph::MAX_RADIUS_PX`]): planned with a disc cut to the limit, the plan
    /// would be wrong (a c-space too large, coverage counted with the wrong body).
    RobotTooLarge {
        /// The radius needed, px: half the robot's width plus the margin, plus the staircase
        /// ripple of the pixel grid the planner adds for the robust part of the region.
        radius_px: f32,
        /// The largest radius the planner's discs take, px.
        max_radius_px: f32,
    },
    /// The default start (the largest region's seed pixel, no `start` given) fails the exact
    /// clearance check ([`crate::grid::obstacles::Obstacles::point_clear`]): the pixel test
    /// of the c-space and the exact one disagree there by float rounding.
    DefaultStartNotClear {
        /// The start, px (a pixel centre).
        x: f32,
        /// The start, px.
        y: f32,
        /// The clearance it fails, px (half the robot's width plus the margin).
        clearance_px: f32,
    },
    /// A buffer the plan cannot do without is too small.
    Capacity(CapacityError),
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::InvalidRobotWidth => write!(f, "robot width must be a positive number of pixels"),
            PlanError::InvalidTurnCost => {
                write!(f, "the turn cost must be a finite number of pixels per radian, at least 0")
            }
            PlanError::InvalidMargin => {
                write!(f, "the safety margin must be a finite number of pixels, at least 0")
            }
            PlanError::RobotWiderThanMap => write!(f, "the robot is wider than the map"),
            PlanError::EmptyMap => write!(f, "the map has no free space"),
            PlanError::MapTooLarge { width, height, max_width, max_height } => write!(
                f,
                "map of {width} x {height} px is larger than the workspace ({max_width} x {max_height} px supported)"
            ),
            PlanError::NoRoomForRobot => write!(f, "the robot fits nowhere on the map (no free area wide enough)"),
            PlanError::StartOutsideMap => write!(f, "the start is outside the map"),
            PlanError::StartInObstacle => write!(f, "the start is inside an obstacle"),
            PlanError::StartTooCloseToObstacle => {
                write!(f, "the start is too close to an obstacle: the robot does not fit there")
            }
            PlanError::RobotTooLarge { radius_px, max_radius_px } => write!(
                f,
                "the robot is too large for the planner: its clearance disc needs a radius of {radius_px:.2} px (half its width plus the margin, and the pixel grid's ripple), more than the {max_radius_px} px the planner's discs reach (about {:.0} px of width plus twice the margin at most); plan on a coarser map",
                2.0 * max_radius_px
            ),
            PlanError::DefaultStartNotClear { x, y, clearance_px } => write!(
                f,
                "the default start ({x}, {y}) px is closer than the clearance {clearance_px} px to an obstacle by the exact check (its pixel passed the grid test by float rounding); give a start"
            ),
            PlanError::Capacity(e) => write!(f, "{e}"),
        }
    }
}

impl From<CapacityError> for PlanError {
    fn from(e: CapacityError) -> Self {
        PlanError::Capacity(e)
    }
}
