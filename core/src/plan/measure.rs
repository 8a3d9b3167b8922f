//! The plan's last stage: the path's figures (its coverage measured on the covered-area plane).

use crate::build::{cover_path, Buffers, Built, Scene};
use crate::completion::coverage::CoverageCount;
use crate::path::{path_stats, PlanSummary, Waypoint};

use super::step_a::Counts;
use super::PlanParams;

/// The summary of the path `out[..built.waypoints]` at `angle`.
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn measure(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    built: Built,
    counts: Counts,
    out: &[Waypoint],
) -> PlanSummary {
    let path = &out[..built.waypoints];
    let cov =
        CoverageCount { covered: cover_path(scene, bufs, path), coverable: scene.coverable_px };
    let free_px = counts.free_px;
    let mut stats = path_stats(path);
    stats.coverage_pct = cov.percent();
    stats.covered_px = cov.covered as u32;
    stats.coverable_px = cov.coverable as u32;
    stats.free_px = free_px as u32;
    stats.unreachable_px = (free_px - cov.coverable.min(free_px)) as u32;
    stats.regions = counts.regions;
    stats.main_segments = built.main_segments;
    stats.extra_targets = built.targets;
    stats.skipped = built.skipped;
    stats.route_budget_exceeded = built.over_budget;
    stats.specks_removed = counts.specks;
    let goal = f64::from(scene.goal_pct) / 100.0;
    let completion_short =
        bufs.shortfall.items.is_some() || bufs.shortfall.boundary_pieces.is_some();
    stats.completion_capped =
        completion_short && (cov.covered as f64) < cov.coverable as f64 * goal - 0.5;
    stats.shortfall = bufs.shortfall;
    PlanSummary {
        approach: params.approach,
        angle_rad: angle,
        start: scene.start,
        waypoints: built.waypoints,
        stats,
    }
}
