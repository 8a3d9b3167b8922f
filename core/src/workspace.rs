//! The planner's memory: everything it needs, carved from slices the caller provides once.
//!
//! A host allocates the slices (e.g. `vec![0; layout.words]`); a controller declares them as
//! `static`s sized by [`WorkspaceLayout::for_map`] (a `const fn`). The planner never allocates.
//!
//! | part | size |
//! |---|---|
//! | three bit planes: free space, c-space region, covered area | `3 * ceil(w/64) * h` words |
//! | router scratch (coarse grid + heap) | [`route_scratch_words`] |
//! | main segments and completion targets | [`WorkspaceLayout::segments`] |
//! | visiting order | one [`Visit`] per segment |
//! | row extents, obstacle runs (index + runs), order scratch | `h + (h + 1) + runs + order_scratch_words(segments)` `u32`s |

use crate::grid::bitplane::plane_words;
use crate::grid::morph::MAX_MAP_SIDE;
use crate::plan::{PlanError, Waypoint};
use crate::route::route_scratch_words;
use crate::tour::Item;
use crate::tour::{order_scratch_words, Visit};

/// Bit planes kept per map.
pub const PLANES: usize = 3;
/// Main segments budgeted per main line (each obstacle a line crosses adds one).
pub const SEGMENTS_PER_LINE: usize = 10;
/// Segments budgeted on top (short lines, noise).
pub const SEGMENTS_EXTRA: usize = 64;
/// Waypoints budgeted per segment (its two ends plus the route to it).
pub const WAYPOINTS_PER_SEGMENT: usize = 6;

/// Sizes of every buffer of a [`Workspace`] for maps up to `width` x `height`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkspaceLayout {
    /// Largest map width, px.
    pub width: usize,
    /// Largest map height, px.
    pub height: usize,
    /// `u64` words of one bit plane.
    pub plane_words: usize,
    /// `u64` words of the router scratch.
    pub route_words: usize,
    /// Total `u64` words (`PLANES` planes + router).
    pub words: usize,
    /// Capacity for main segments plus completion targets (and visits).
    pub segments: usize,
    /// Obstacle runs the workspace holds ([`crate::grid::obstacles::count_obstacle_runs`] of the map
    /// must not exceed it).
    pub obstacle_runs: usize,
    /// `u32` words: row extents, the obstacle runs (index and runs) and the order scratch.
    pub ints: usize,
    /// Waypoints the output slice should hold.
    pub max_waypoints: usize,
}

/// Completion items budgeted per main segment by [`WorkspaceLayout::for_map`]: enough for the
/// ten test maps (at most 0.7 per main segment in the plans kept); a room cluttered with
/// small obstacles needs more (see [`WorkspaceLayout::for_map_with_targets`]).
pub const DEFAULT_TARGETS_PER_MAIN: usize = 1;

/// Obstacle runs budgeted per map row by [`WorkspaceLayout::for_map`]: the ten test maps have
/// 2.1 to 4.8 on average; [`WorkspaceLayout::with_obstacle_runs`] sizes for a given map.
pub const DEFAULT_OBSTACLE_RUNS_PER_ROW: usize = 8;

impl WorkspaceLayout {
    /// The layout for maps up to `width` x `height` and a robot at least `robot_width_px` wide.
    pub const fn for_map(width: usize, height: usize, robot_width_px: f32) -> WorkspaceLayout {
        Self::for_map_with_targets(width, height, robot_width_px, DEFAULT_TARGETS_PER_MAIN)
    }

    /// [`Self::for_map`] with room for `targets_per_main` completion items (wall pieces, point
    /// targets) per main segment budgeted. A plan whose completion ran out of room says so
    /// ([`crate::plan::PlanStats::completion_capped`]); planning again with more room reaches the
    /// coverage goal on maps with many small obstacles (a grid of posts needs about three).
    pub const fn for_map_with_targets(
        width: usize,
        height: usize,
        robot_width_px: f32,
        targets_per_main: usize,
    ) -> WorkspaceLayout {
        let pw = plane_words(width, height);
        let rw = route_scratch_words(width, height);
        let b = if robot_width_px >= 1.0 { robot_width_px } else { 1.0 };
        // lines of the beam: at most the diagonal over the spacing, plus the two extremes
        let diag = width + height; // >= the diagonal, exact enough for a budget
        let lines = (diag as f32 / b) as usize + 2;
        let main = lines * SEGMENTS_PER_LINE + SEGMENTS_EXTRA;
        let segments = (1 + targets_per_main) * main;
        let obstacle_runs = DEFAULT_OBSTACLE_RUNS_PER_ROW * height + 64;
        WorkspaceLayout {
            width,
            height,
            plane_words: pw,
            route_words: rw,
            words: PLANES * pw + rw,
            segments,
            obstacle_runs,
            ints: Self::ints_for(height, obstacle_runs, segments),
            max_waypoints: segments * WAYPOINTS_PER_SEGMENT,
        }
    }

    /// This layout with room for exactly `runs` obstacle runs (a host counts them with
    /// [`crate::grid::obstacles::count_obstacle_runs`]; a controller budgets its maps).
    pub const fn with_obstacle_runs(self, runs: usize) -> WorkspaceLayout {
        WorkspaceLayout {
            obstacle_runs: runs,
            ints: Self::ints_for(self.height, runs, self.segments),
            ..self
        }
    }

    const fn ints_for(height: usize, runs: usize, segments: usize) -> usize {
        height + (height + 1) + runs + order_scratch_words(segments)
    }

    /// Bytes of the workspace (all buffers but the output waypoints).
    pub const fn bytes(&self) -> usize {
        self.words * 8
            + self.segments * (core::mem::size_of::<Item>() + core::mem::size_of::<Visit>())
            + self.ints * 4
    }

    /// Bytes of an output slice of [`Self::max_waypoints`] waypoints.
    pub const fn waypoint_bytes(&self) -> usize {
        self.max_waypoints * core::mem::size_of::<Waypoint>()
    }
}

/// The planner's working memory, borrowed from the caller.
#[derive(Debug)]
pub struct Workspace<'a> {
    pub(crate) layout: WorkspaceLayout,
    pub(crate) words: &'a mut [u64],
    pub(crate) segments: &'a mut [Item],
    pub(crate) visits: &'a mut [Visit],
    pub(crate) ints: &'a mut [u32],
}

impl<'a> Workspace<'a> {
    /// A workspace over caller slices at least as long as `layout` says.
    pub fn new(
        layout: &WorkspaceLayout,
        words: &'a mut [u64],
        segments: &'a mut [Item],
        visits: &'a mut [Visit],
        ints: &'a mut [u32],
    ) -> Result<Self, PlanError> {
        if layout.width > MAX_MAP_SIDE || layout.height > MAX_MAP_SIDE {
            return Err(PlanError::MapTooLarge {
                width: layout.width,
                height: layout.height,
                max_width: MAX_MAP_SIDE,
                max_height: MAX_MAP_SIDE,
            });
        }
        if words.len() < layout.words
            || segments.len() < layout.segments
            || visits.len() < layout.segments
            || ints.len() < layout.ints
        {
            return Err(PlanError::WorkspaceTooSmall);
        }
        Ok(Workspace { layout: *layout, words, segments, visits, ints })
    }

    /// The layout this workspace was built for.
    pub fn layout(&self) -> &WorkspaceLayout {
        &self.layout
    }
}
