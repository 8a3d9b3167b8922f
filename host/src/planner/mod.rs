//! Running the core planner on a loaded map: workspace allocation, timing.

use std::time::Instant;

use isoc_core::error::{Buffer, CapacityError};
use isoc_core::grid::bitplane::{plane_words, BitPlane};
use isoc_core::grid::morph::MAX_MAP_SIDE;
use isoc_core::grid::obstacles::count_obstacle_runs;
use isoc_core::plan::{plan, PlanError, PlanParams, PlanSummary, Waypoint};
use isoc_core::workspace::{Needs, Workspace, WorkspaceLayout};

use crate::maps::Map;

pub mod drive_model;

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
    /// Times the map was planned again with room for what completion lacked (0: the default
    /// workspace did).
    pub replans: usize,
    /// Main segments and completion items the workspace of the plan kept held.
    pub items: usize,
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

/// Most times [`plan_map`] plans again for room.
pub const MAX_REPLANS: usize = 3;

/// Plans on `map` with `params` in a workspace sized for this map: its obstacle runs counted,
/// the default budgets for the rest ([`Needs::for_map`]). When completion runs out of room
/// before the coverage goal ([`PlanStats::completion_capped`]), the plan says how much it needed
/// ([`PlanStats::shortfall`]) and the map is planned again with exactly that room. How many
/// items completion needs depends on the lanes and what they leave uncovered, known only once
/// planned, and `auto` compares several builds, each with its own need: a plan sized for the
/// needs it saw can meet a build it never made, so this repeats while the need grows (at most
/// [`MAX_REPLANS`] times; one on every map seen). The times of all attempts count.
///
/// [`PlanStats::completion_capped`]: isoc_core::plan::PlanStats::completion_capped
/// [`PlanStats::shortfall`]: isoc_core::plan::PlanStats::shortfall
pub fn plan_map(map: &Map, params: &PlanParams) -> Result<Planned, PlanError> {
    let (w, h) = (map.width(), map.height());
    // Refuse before allocating for it.
    check_map_size(w, h)?;
    let words = map.to_plane_words();
    let plane = BitPlane::new(w, h, &words).ok_or(PlanError::Capacity(CapacityError {
        buffer: Buffer::FreePlane,
        needed: plane_words(w, h),
        capacity: words.len(),
    }))?;
    // the obstacle runs of this map (the speck filter only removes some)
    let mut needs =
        Needs::for_map(w, h, params.robot_width_px).with_obstacle_runs(count_obstacle_runs(&plane));
    let mut plan_ms = 0.0;
    let mut replans = 0;
    loop {
        let layout = WorkspaceLayout::for_needs(needs);
        let mut arena = vec![0u64; layout.arena_words()];
        let mut ws = Workspace::new(&layout, &mut arena)?;
        let mut out = vec![Waypoint::default(); layout.max_waypoints];
        let t0 = Instant::now();
        let summary = plan(&plane, params, &mut ws, &mut out)?;
        plan_ms += t0.elapsed().as_secs_f64() * 1000.0;
        let more = needs.covering(&summary.stats.shortfall);
        if let Some(more) =
            more.filter(|_| summary.stats.completion_capped && replans < MAX_REPLANS)
        {
            needs = more;
            replans += 1;
            continue;
        }
        out.truncate(summary.waypoints);
        return Ok(Planned {
            summary,
            waypoints: out,
            plan_ms,
            workspace_bytes: layout.bytes(),
            output_bytes: layout.waypoint_bytes(),
            replans,
            items: layout.items,
        });
    }
}
