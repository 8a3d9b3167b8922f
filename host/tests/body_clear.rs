//! Every approach on generated maps (rooms at odd angles, narrow corridors, islands, an all-free
//! map) keeps the exact body clearance the independent checker measures: at every point of the
//! path the robot's centre is at least `w/2 + margin` from every obstacle square and from the
//! map border (exact geometry, no tolerance but the float rounding of `f32` coordinates).

use isoc_core::grid::bitplane::BitPlane;
use isoc_core::grid::obstacles::count_obstacle_runs;
use isoc_core::plan::{plan, Approach, PlanParams, Waypoint};
use isoc_core::workspace::{Needs, Workspace, WorkspaceLayout};
use isoc_host::checker::check;
use isoc_host::maps::Map;

/// A room rotated by `deg` about the map's centre: free inside a `rw` x `rh` rectangle.
fn rotated_room(w: usize, h: usize, rw: f64, rh: f64, deg: f64) -> Map {
    let (s, c) = deg.to_radians().sin_cos();
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    Map::from_fn(w, h, |x, y| {
        let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        u.abs() < rw / 2.0 && v.abs() < rh / 2.0
    })
}

/// Corridors `width` px wide in a comb, joined by a hall along the top.
fn corridors(width: usize) -> Map {
    Map::from_fn(240, 200, |x, y| {
        let hall = (10..40).contains(&y) && (10..230).contains(&x);
        let tooth =
            (40..190).contains(&y) && (10..230).contains(&x) && (x - 10) % (width + 14) < width;
        hall || tooth
    })
}

/// A room with islands: round and square obstacles and a slanted bar.
fn islands() -> Map {
    Map::from_fn(260, 220, |x, y| {
        let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
        let disc = |cx: f64, cy: f64, r: f64| (fx - cx).powi(2) + (fy - cy).powi(2) < r * r;
        let bar = ((fx - fy * 0.7) - 60.0).abs() < 4.0 && (120.0..200.0).contains(&fy);
        let inside = (6..254).contains(&x) && (6..214).contains(&y);
        let block = (150..175).contains(&x) && (40..70).contains(&y);
        let obstacle = disc(70.0, 60.0, 18.0) || disc(190.0, 150.0, 25.0) || block || bar;
        inside && !obstacle
    })
}

fn plan_path(map: &Map, params: &PlanParams) -> Option<Vec<(f64, f64)>> {
    let (w, h) = (map.width(), map.height());
    let words = map.to_plane_words();
    let plane = BitPlane::new(w, h, &words).unwrap();
    let needs = Needs::for_map_with_targets(w, h, params.robot_width_px, 3)
        .with_obstacle_runs(count_obstacle_runs(&plane));
    let layout = WorkspaceLayout::for_needs(needs);
    let mut arena = vec![0u64; layout.arena_words()];
    let mut ws = Workspace::new(&layout, &mut arena).unwrap();
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let s = plan(&plane, params, &mut ws, &mut out).ok()?;
    Some(out[..s.waypoints].iter().map(|p| (f64::from(p.p.x), f64::from(p.p.y))).collect())
}

#[test]
fn generated_maps_keep_exact_clearance_with_and_without_a_margin() {
    let maps = [
        ("all free", Map::from_fn(150, 110, |_, _| true)),
        ("room at 17 deg", rotated_room(300, 300, 220.0, 140.0, 17.0)),
        ("room at 45 deg", rotated_room(300, 300, 200.0, 160.0, 45.0)),
        ("room at 71.3 deg", rotated_room(300, 300, 210.0, 120.0, 71.3)),
        ("corridors 18 px", corridors(18)),
        ("corridors 25 px", corridors(25)),
        ("islands", islands()),
    ];
    // 10 mm at 7.65 mm/px
    let margins = [0.0, 10.0 / 7.65];
    let mut planned = 0;
    for (name, map) in &maps {
        for approach in Approach::ALL {
            for &margin in &margins {
                let params =
                    PlanParams { approach, margin_px: margin as f32, ..PlanParams::default() };
                let Some(path) = plan_path(map, &params) else {
                    // only the narrow corridors may leave nothing to plan with the margin
                    assert!(name.starts_with("corridors"), "{name} {approach:?}: no plan");
                    continue;
                };
                planned += 1;
                let r = check(map, 17.0, margin, &path);
                assert!(
                    r.collision_free(),
                    "{name}, {}, margin {margin:.3} px: min clearance {:.5} px at {:?} (need {:.5})",
                    approach.name(),
                    r.min_clearance_px,
                    r.min_clearance_at,
                    r.required_clearance_px
                );
                assert!(r.min_clearance_px >= 8.5 + margin - 1e-3);
            }
        }
    }
    assert!(planned >= maps.len() * Approach::ALL.len(), "{planned} plans");
}
