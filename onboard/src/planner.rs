//! On-board planning: a committed map transfer is planned with `isoc-core` and compiled into
//! wheel targets with `khepera_protocol::motion`, all in caller memory sized at compile time
//! ([`LAYOUT`]), without allocation.

use isoc_core::geometry::Point;
use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::plan::{plan, PlanError, PlanParams, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use khepera_protocol::frame::{cell, MapHeader, WireMove};
use khepera_protocol::motion::{Compiler, DriveConfig};

use super::{PlanFailure, MAX_MAP_SIDE};

/// Narrowest robot (in map cells) the static workspace is budgeted for: a robot narrower than
/// this on the map (a finer map) needs more segments than the workspace holds.
pub const MIN_ROBOT_WIDTH_PX: f32 = 8.0;

/// The workspace layout of the on-board planner: maps up to [`MAX_MAP_SIDE`]², robots at least
/// [`MIN_ROBOT_WIDTH_PX`] wide.
pub const LAYOUT: WorkspaceLayout =
    WorkspaceLayout::for_map(MAX_MAP_SIDE, MAX_MAP_SIDE, MIN_ROBOT_WIDTH_PX);

/// `u64` words of the received map as a free-space plane.
pub const MAP_WORDS: usize = plane_words(MAX_MAP_SIDE, MAX_MAP_SIDE);

/// The planner's memory (sizes: [`LAYOUT`], [`MAP_WORDS`]).
#[derive(Debug)]
pub struct PlannerMemory<'a> {
    /// The received map as a free-space plane, [`MAP_WORDS`] words.
    pub map_words: &'a mut [u64],
    /// The workspace arena, `LAYOUT.arena_words()` words.
    pub arena: &'a mut [u64],
    /// The plan, `LAYOUT.max_waypoints`.
    pub waypoints: &'a mut [Waypoint],
    /// The plan in mm, `LAYOUT.max_waypoints`.
    pub waypoints_mm: &'a mut [(f64, f64)],
}

fn failure(e: PlanError) -> PlanFailure {
    match e {
        PlanError::MapTooLarge { .. } | PlanError::Capacity(_) => PlanFailure::TooLarge,
        _ => PlanFailure::Rejected,
    }
}

/// Plan the map `bits` (bit set = occupied, `frame` packing) described by `header`, compile it
/// for `drive`, and write the wheel targets into `out`. Returns `(waypoints, moves)`.
pub fn plan_and_compile(
    header: &MapHeader,
    bits: &[u8],
    mem: &mut PlannerMemory<'_>,
    drive: &DriveConfig,
    out: &mut [WireMove],
) -> Result<(usize, usize), PlanFailure> {
    let (w, h) = (usize::from(header.width), usize::from(header.height));
    if w > MAX_MAP_SIDE || h > MAX_MAP_SIDE {
        return Err(PlanFailure::TooLarge);
    }
    let res = header.resolution_mm;
    let robot_px = header.robot_width_mm / res;
    if !(res.is_finite() && res > 0.0 && robot_px.is_finite() && robot_px > 0.0) {
        return Err(PlanFailure::Rejected);
    }
    if robot_px < MIN_ROBOT_WIDTH_PX {
        return Err(PlanFailure::TooLarge);
    }
    let pw = plane_words(w, h);
    {
        let words = mem.map_words.get_mut(..pw).ok_or(PlanFailure::TooLarge)?;
        let mut plane = BitPlaneMut::new(w, h, words).ok_or(PlanFailure::TooLarge)?;
        plane.clear();
        for y in 0..header.height {
            for x in 0..header.width {
                if !cell(bits, header.width, x, y) {
                    plane.set(i32::from(x), i32::from(y), true);
                }
            }
        }
    }
    let map = BitPlane::new(w, h, &mem.map_words[..pw]).ok_or(PlanFailure::TooLarge)?;
    let layout = WorkspaceLayout::for_map(w, h, robot_px);
    let mut ws = Workspace::new(&layout, &mut *mem.arena).map_err(failure)?;
    let params = PlanParams {
        robot_width_px: robot_px,
        start: Some(Point::pixel_centre(usize::from(header.start_x), usize::from(header.start_y))),
        ..PlanParams::default()
    };
    let summary = plan(&map, &params, &mut ws, mem.waypoints).map_err(failure)?;
    let n = summary.waypoints;
    let mm = mem.waypoints_mm.get_mut(..n).ok_or(PlanFailure::TooLarge)?;
    let r = f64::from(res);
    for (dst, wp) in mm.iter_mut().zip(&mem.waypoints[..n]) {
        *dst = (f64::from(wp.p.x) * r, f64::from(wp.p.y) * r);
    }
    let mut compiler = Compiler::new(mm, Some(f64::from(header.start_heading_rad)), drive);
    let mut k = 0;
    for m in compiler.by_ref() {
        *out.get_mut(k).ok_or(PlanFailure::TooLarge)? = WireMove { left: m.left, right: m.right };
        k += 1;
    }
    if compiler.error().is_some() {
        return Err(PlanFailure::Compile);
    }
    Ok((n, k))
}

#[cfg(feature = "std")]
pub use owned::PlannerBuffers;

#[cfg(feature = "std")]
mod owned {
    extern crate std;
    use super::*;
    use std::vec;
    use std::vec::Vec;

    /// Heap-allocated [`PlannerMemory`] for the std shell, sized by [`LAYOUT`].
    #[derive(Debug)]
    pub struct PlannerBuffers {
        map_words: Vec<u64>,
        arena: Vec<u64>,
        waypoints: Vec<Waypoint>,
        waypoints_mm: Vec<(f64, f64)>,
    }

    impl Default for PlannerBuffers {
        fn default() -> Self {
            Self::new()
        }
    }

    impl PlannerBuffers {
        /// Buffers of the sizes [`LAYOUT`] gives.
        pub fn new() -> Self {
            Self {
                map_words: vec![0; MAP_WORDS],
                arena: vec![0; LAYOUT.arena_words()],
                waypoints: vec![Waypoint::default(); LAYOUT.max_waypoints],
                waypoints_mm: vec![(0.0, 0.0); LAYOUT.max_waypoints],
            }
        }

        /// The waypoints of the last on-board plan (as many as its `PlanStarted` event says).
        pub fn waypoints(&self) -> &[Waypoint] {
            &self.waypoints
        }

        /// The borrowed view.
        pub fn memory(&mut self) -> PlannerMemory<'_> {
            PlannerMemory {
                map_words: &mut self.map_words,
                arena: &mut self.arena,
                waypoints: &mut self.waypoints,
                waypoints_mm: &mut self.waypoints_mm,
            }
        }
    }
}
