//! Running the core planner on a loaded map: workspace allocation, timing.

use std::time::Instant;

use isoc_core::grid::bitplane::BitPlane;
use isoc_core::grid::morph::MAX_MAP_SIDE;
use isoc_core::grid::obstacles::count_obstacle_runs;
use isoc_core::plan::{plan, PlanError, PlanParams, PlanSummary, Waypoint};
use isoc_core::tour::Item;
use isoc_core::tour::Visit;
use isoc_core::workspace::{Workspace, WorkspaceLayout, DEFAULT_TARGETS_PER_MAIN};

use crate::mapio::Map;

/// A plan and what it cost.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The planner's summary.
    pub summary: PlanSummary,
    /// The path (waypoint 0 is the start).
    pub waypoints: Vec<Waypoint>,
    /// Wall-clock time of the `plan` calls, milliseconds.
    pub plan_ms: f64,
    /// Bytes of workspace the map needs ([`WorkspaceLayout::bytes`]).
    pub workspace_bytes: usize,
    /// Bytes of the output waypoint buffer ([`WorkspaceLayout::waypoint_bytes`]).
    pub output_bytes: usize,
    /// Completion items budgeted per main segment in the workspace of the plan kept (more than
    /// [`DEFAULT_TARGETS_PER_MAIN`]: planned again for room).
    pub targets_per_main: usize,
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

/// Most completion items per main segment the host budgets when it plans again (see
/// [`plan_map`]): a grid of posts needs about three.
pub const MAX_TARGETS_PER_MAIN: usize = 7;

/// Plans on `map` with `params`, sizing the workspace for this map. When completion runs out of
/// room before the coverage goal ([`PlanStats::completion_capped`]), plans again with room for
/// more completion items (`2 k + 1` per main segment: 1, 3, 7), so a cluttered map is not
/// handed back short of its goal while memory is there; the times of all attempts count.
///
/// [`PlanStats::completion_capped`]: isoc_core::plan::PlanStats::completion_capped
pub fn plan_map(map: &Map, params: &PlanParams) -> Result<Planned, PlanError> {
    let (w, h) = (map.width(), map.height());
    // Refuse before allocating for it.
    check_map_size(w, h)?;
    let words = map.to_plane_words();
    let plane = BitPlane::new(w, h, &words).ok_or(PlanError::WorkspaceTooSmall)?;
    let mut targets = DEFAULT_TARGETS_PER_MAIN;
    let mut plan_ms = 0.0;
    // the obstacle runs of this map (the speck filter only removes some)
    let runs = count_obstacle_runs(&plane);
    loop {
        let layout = WorkspaceLayout::for_map_with_targets(w, h, params.robot_width_px, targets)
            .with_obstacle_runs(runs);
        let mut ws_words = vec![0u64; layout.words];
        let mut segments = vec![Item::default(); layout.segments];
        let mut visits = vec![Visit::default(); layout.segments];
        let mut ints = vec![0u32; layout.ints];
        let mut ws = Workspace::new(&layout, &mut ws_words, &mut segments, &mut visits, &mut ints)?;
        let mut out = vec![Waypoint::default(); layout.max_waypoints];
        let t0 = Instant::now();
        let summary = plan(&plane, params, &mut ws, &mut out)?;
        plan_ms += t0.elapsed().as_secs_f64() * 1000.0;
        if summary.stats.completion_capped && targets < MAX_TARGETS_PER_MAIN {
            targets = 2 * targets + 1;
            continue;
        }
        out.truncate(summary.waypoints);
        return Ok(Planned {
            summary,
            waypoints: out,
            plan_ms,
            workspace_bytes: layout.bytes(),
            output_bytes: layout.waypoint_bytes(),
            targets_per_main: targets,
        });
    }
}
