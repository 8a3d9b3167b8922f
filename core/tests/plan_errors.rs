//! Issue 21, item 6: where the planner cannot make the plan it was asked for, it says so with a
//! `PlanError` naming the limit, instead of planning with something else.

use isoc_core::grid::bitplane::{plane_words, BitPlane};
use isoc_core::grid::morph::MAX_RADIUS_PX;
use isoc_core::plan::{plan, PlanError, PlanParams, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};

/// Plans a `w` x `h` map, free but for the pixels `obstacles`, with `params`.
fn plan_map(
    w: usize,
    h: usize,
    obstacles: &[(usize, usize)],
    params: &PlanParams,
) -> Result<usize, PlanError> {
    let mut words = vec![0u64; plane_words(w, h)];
    let per_row = w.div_ceil(64);
    for y in 0..h {
        for x in 0..w {
            if !obstacles.contains(&(x, y)) {
                words[y * per_row + x / 64] |= 1 << (x % 64);
            }
        }
    }
    let map = BitPlane::new(w, h, &words).unwrap();
    let layout = WorkspaceLayout::for_map(w, h, params.robot_width_px);
    let mut arena = vec![0u64; layout.arena_words()];
    let mut ws = Workspace::new(&layout, &mut arena).unwrap();
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    plan(&map, params, &mut ws, &mut out).map(|s| s.waypoints)
}

#[test]
fn a_robot_beyond_the_discs_limit_is_refused_and_one_within_it_is_planned() {
    // Issue 21: a 1030 px robot on a 3000² free map got Ok with 1 waypoint (its disc cut to
    // 511 px). The check comes before any plane is built, so a map of a robot's size serves.
    let params = PlanParams { robot_width_px: 1030.0, ..PlanParams::default() };
    match plan_map(1100, 1100, &[], &params) {
        Err(PlanError::RobotTooLarge { radius_px, max_radius_px }) => {
            assert!(radius_px >= 515.0, "{radius_px}");
            assert_eq!(max_radius_px, MAX_RADIUS_PX);
        }
        other => panic!("{other:?}"),
    }
    // The margin counts: 1000 px and 15 px on either side is beyond it too.
    let params = PlanParams { robot_width_px: 1000.0, margin_px: 15.0, ..PlanParams::default() };
    assert!(matches!(plan_map(1100, 1100, &[], &params), Err(PlanError::RobotTooLarge { .. })));
    let msg = PlanError::RobotTooLarge { radius_px: 515.0, max_radius_px: 511.0 }.to_string();
    assert!(msg.contains("515.00 px") && msg.contains("511 px"), "{msg}");
    // Within the limit the room is planned.
    let params = PlanParams { robot_width_px: 60.0, ..PlanParams::default() };
    assert!(plan_map(200, 200, &[], &params).unwrap() > 1);
}

/// `r` and an obstacle offset `(dx, dy)` from a pixel where the c-space's f32 disc test lets
/// the pixel's centre stand, while the exact test (f64, `point_clear`) finds the obstacle's
/// square closer than `r`: `fl32(r²) <= gx² + gy² < r²` with the gaps `gx = dx - 0.5`,
/// `gy = dy - 0.5`.
fn disagreeing_radius() -> (f32, usize, usize) {
    for dy in 2..40usize {
        for dx in 1..dy {
            let (gx, gy) = (dx as f64 - 0.5, dy as f64 - 0.5);
            let n = gx * gx + gy * gy;
            let mut r = n.sqrt() as f32;
            while f64::from(r) * f64::from(r) <= n {
                r = f32::from_bits(r.to_bits() + 1);
            }
            if f64::from(r * r) <= n {
                return (r, dx, dy);
            }
        }
    }
    panic!("no radius found");
}

#[test]
fn a_default_start_that_fails_the_exact_clearance_test_is_an_error() {
    let (r, dx, dy) = disagreeing_radius();
    // The first c-space pixel in scan order is the corner pixel the border leaves free:
    // (b, b) with b the disc's reach, the most pixels (d - 1/2 < r) it blocks from the edge.
    let b = (r + 0.5).ceil() as usize - 1;
    assert!((b as f32 - 0.5) < r && (b as f32 + 0.5) >= r);
    let obstacle = (b + dx, b + dy);
    let params = PlanParams { robot_width_px: 2.0 * r, ..PlanParams::default() };
    match plan_map(120, 120, &[obstacle], &params) {
        Err(PlanError::DefaultStartNotClear { x, y, clearance_px }) => {
            // The corner pixel, or (when the obstacle cuts that one off as a region of its
            // own) the first of the largest region: the mirror image across the obstacle's
            // column, the same offset.
            let (ox, oy) = (obstacle.0 as f32, obstacle.1 as f32);
            assert_eq!(((x - 0.5 - ox).abs(), oy - (y - 0.5)), (dx as f32, dy as f32));
            assert_eq!(clearance_px, r);
        }
        other => panic!("r {r}, obstacle {obstacle:?}: {other:?}"),
    }
    // Without the obstacle that corner is clear and the map is planned from it.
    assert!(plan_map(120, 120, &[], &params).is_ok());
}
