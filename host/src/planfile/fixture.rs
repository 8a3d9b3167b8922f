//! A small plan for unit tests (the plan file's fields all set, the stats of a 40 px path).

use super::{Leg, MapInfo, PlanFile, PlanStats, PLAN_FILE_VERSION};

/// A plan through the pixels `px` with `legs` on a 100 x 100 map `map_path` at 50 mm/px (robot
/// 4 px wide, no margin, no map frame): the stats of a 40 px path, half main, half auxiliary.
pub(crate) fn l_shaped(px: Vec<[f64; 2]>, legs: Vec<Leg>, map_path: &str) -> PlanFile {
    let mm = px.iter().map(|p| [p[0] * 50.0, p[1] * 50.0]).collect();
    PlanFile {
        version: PLAN_FILE_VERSION,
        approach: "auto".into(),
        objective: "length".into(),
        angle_deg: 0.0,
        robot_width_px: 4.0,
        margin_px: 0.0,
        coverage_goal_pct: 99.6,
        resolution_mm_per_px: 50.0,
        map: MapInfo {
            path: map_path.into(),
            width: 100,
            height: 100,
            content_sha256: None,
            min_obstacle_area: 0,
        },
        start_px: px[0],
        start_heading_deg: 0.0,
        waypoints_px: px,
        waypoints_mm: mm,
        legs,
        stats: PlanStats {
            length_px: 40.0,
            length_mm: 2000.0,
            main_length_px: 20.0,
            aux_length_px: 20.0,
            coverage_pct: 100.0,
            coverable_px: 10,
            covered_px: 10,
            free_px: 10,
            unreachable_px: 0,
            turns: 1,
            turning_deg: 90.0,
            main_segments: 1,
            regions: 1,
            plan_ms: 1.0,
            workspace_bytes: 1,
            extra_targets: 0,
            skipped: 0,
            specks_removed: 0,
        },
        frame: None,
        origin: None,
        unknown_cells: None,
        start_m: None,
        start_yaw_deg: None,
        waypoints_m: None,
        missions: None,
        scale: None,
    }
}
