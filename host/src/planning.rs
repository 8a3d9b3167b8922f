//! Running the core planner on a loaded map: workspace allocation, timing.

use std::time::Instant;

use isoc_core::bitplane::BitPlane;
use isoc_core::morph::MAX_MAP_SIDE;
use isoc_core::order::Visit;
use isoc_core::plan::{plan, PlanError, PlanParams, PlanSummary, Waypoint};
use isoc_core::segments::MainSegment;
use isoc_core::workspace::{Workspace, WorkspaceLayout};

use crate::mapio::Map;

/// A plan and what it cost.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The planner's summary.
    pub summary: PlanSummary,
    /// The path (waypoint 0 is the start).
    pub waypoints: Vec<Waypoint>,
    /// Wall-clock time of the `plan` call, milliseconds.
    pub plan_ms: f64,
    /// Bytes of workspace the map needs ([`WorkspaceLayout::bytes`]).
    pub workspace_bytes: usize,
    /// Bytes of the output waypoint buffer ([`WorkspaceLayout::waypoint_bytes`]).
    pub output_bytes: usize,
}

/// Refuses maps larger than the planner supports, as [`Workspace::new`] would.
pub fn check_map_size(width: usize, height: usize) -> Result<(), PlanError> {
    if width > MAX_MAP_SIDE || height > MAX_MAP_SIDE {
        return Err(PlanError::MapTooLarge {
            width,
            height,
            max_width: MAX_MAP_SIDE,
            max_height: MAX_MAP_SIDE,
        });
    }
    Ok(())
}

/// Plans on `map` with `params`, sizing the workspace for this map.
pub fn plan_map(map: &Map, params: &PlanParams) -> Result<Planned, PlanError> {
    let (w, h) = (map.width(), map.height());
    // Refuse before allocating for it.
    check_map_size(w, h)?;
    let layout = WorkspaceLayout::for_map(w, h, params.robot_width_px);
    let words = map.to_plane_words();
    let plane = BitPlane::new(w, h, &words).ok_or(PlanError::WorkspaceTooSmall)?;
    let mut ws_words = vec![0u64; layout.words];
    let mut segments = vec![MainSegment::default(); layout.segments];
    let mut visits = vec![Visit::default(); layout.segments];
    let mut ints = vec![0u32; layout.ints];
    let mut ws = Workspace::new(&layout, &mut ws_words, &mut segments, &mut visits, &mut ints)?;
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let t0 = Instant::now();
    let summary = plan(&plane, params, &mut ws, &mut out)?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1000.0;
    out.truncate(summary.waypoints);
    Ok(Planned {
        summary,
        waypoints: out,
        plan_ms,
        workspace_bytes: layout.bytes(),
        output_bytes: layout.waypoint_bytes(),
    })
}
