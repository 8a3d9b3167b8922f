//! The planner on random maps up to 64 x 64 (random rectangles and specks, robot widths, starts,
//! approaches and goals), each plan judged by the independent checker (`isoc_host::checker`),
//! which shares no code with the planner.
//!
//! What is promised, and so asserted: `plan` never panics (a bad request is an error value), and
//! every `Ok` plan has finite waypoints inside the map, a coverage within 0..=100 % by both the
//! planner's count and the checker's, and no collision at all (tolerance 0: the robot's disc
//! never comes closer than w/2 to an obstacle square or the map border; with the speck filter on,
//! judged on the map without the specks the request asked to ignore, as `isoc plan --check`
//! does). A coverage threshold is not a promise on a random map (a room may be mostly too narrow
//! for the robot) and is not asserted.
//!
//! Deterministic: proptest runs from a fixed seed; a failure shrinks to a small map, printed as
//! ASCII art with the request.

use isoc_core::geometry::Point;
use isoc_core::grid::bitplane::BitPlane;
use isoc_core::plan::{plan, Approach, PlanError, PlanParams, PlanSummary, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use isoc_host::checker::check;
use isoc_host::maps::Map;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Largest side of a random map, px.
const MAX_SIDE: usize = 64;

/// A random request: the map and the planner's parameters.
#[derive(Clone, Debug)]
struct Case {
    map: Map,
    params: PlanParams,
}

/// A map of `w` x `h` free pixels with obstacle rectangles `(x, y, w, h)` and specks `(x, y)`
/// (coordinates taken modulo the map), optionally framed by a wall one pixel thick.
fn build_map(
    w: usize,
    h: usize,
    rects: &[(usize, usize, usize, usize)],
    specks: &[(usize, usize)],
    framed: bool,
) -> Map {
    let mut free = vec![true; w * h];
    for &(x, y, rw, rh) in rects {
        let (x0, y0) = (x % w, y % h);
        for yy in y0..(y0 + rh).min(h) {
            for xx in x0..(x0 + rw).min(w) {
                free[yy * w + xx] = false;
            }
        }
    }
    for &(x, y) in specks {
        free[(y % h) * w + x % w] = false;
    }
    Map::from_fn(w, h, |x, y| {
        free[y * w + x] && !(framed && (x == 0 || y == 0 || x == w - 1 || y == h - 1))
    })
}

fn arb_approach() -> impl Strategy<Value = Approach> {
    proptest::sample::select(Approach::ALL.to_vec())
}

/// Mostly maps and robots on which a plan exists (the error paths get their share too): sides
/// of 16 to 64 px, a robot of 1 to 12 px, the default start or one inside the map.
fn arb_case() -> impl Strategy<Value = Case> {
    let side = || prop_oneof![9 => 16..=MAX_SIDE, 1 => 1..16usize];
    let map = (
        side(),
        side(),
        proptest::collection::vec((0..MAX_SIDE, 0..MAX_SIDE, 1..16usize, 1..16usize), 0..6),
        proptest::collection::vec((0..MAX_SIDE, 0..MAX_SIDE), 0..30),
        any::<bool>(),
    )
        .prop_map(|(w, h, rects, specks, framed)| build_map(w, h, &rects, &specks, framed));
    let params = (
        prop_oneof![6 => 1.0f32..12.0, 1 => 0.25f32..1.0, 1 => 12.0f32..70.0],
        arb_approach(),
        prop_oneof![3 => Just(None), 1 => (-0.05f32..1.05, -0.05f32..1.05).prop_map(Some)],
        prop_oneof![Just(0u32), 1u32..6],
        proptest::option::of(0.0f32..180.0),
        prop_oneof![3 => Just(99.6f32), 1 => 0.0f32..=100.0],
        prop_oneof![Just(0.0f32), 0.0f32..50.0],
        prop_oneof![3 => Just(0.0f32), 1 => 0.0f32..3.0],
    );
    (map, params).prop_map(
        |(map, (robot_width_px, approach, start, specks, angle, goal, turn, margin_px))| {
            // The start as a share of the map's sides (a little outside it, now and then).
            let (w, h) = (map.width() as f32, map.height() as f32);
            let start = start.map(|(fx, fy)| Point { x: fx * w, y: fy * h });
            let params = PlanParams {
                robot_width_px,
                approach,
                start,
                min_obstacle_area_px: specks,
                angle_deg: angle,
                coverage_goal_pct: goal,
                turn_cost_px_per_rad: turn,
                margin_px,
            };
            Case { map, params }
        },
    )
}

/// Plans `case` in a workspace of [`WorkspaceLayout::for_map`]; the summary and the path.
fn plan_case(case: &Case) -> Result<(PlanSummary, Vec<Waypoint>), PlanError> {
    let (w, h) = (case.map.width(), case.map.height());
    let words = case.map.to_plane_words();
    let plane = BitPlane::new(w, h, &words).expect("the map's own words");
    let layout = WorkspaceLayout::for_map(w, h, case.params.robot_width_px);
    let mut arena = vec![0u64; layout.arena_words()];
    let mut ws = Workspace::new(&layout, &mut arena)?;
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let summary = plan(&plane, &case.params, &mut ws, &mut out)?;
    out.truncate(summary.waypoints);
    Ok((summary, out))
}

/// The map as ASCII art (`#` obstacle), for failure messages.
fn art(map: &Map) -> String {
    let mut s = String::new();
    for y in 0..map.height() as i64 {
        for x in 0..map.width() as i64 {
            s.push(if map.is_free(x, y) { '.' } else { '#' });
        }
        s.push('\n');
    }
    s
}

/// The map the plan is judged on: with the speck filter on, the map without the specks the
/// request asked to ignore (computed by the host, independently of the core), as `isoc plan
/// --check` does.
fn judged_map(case: &Case) -> Map {
    case.map.without_specks(case.params.min_obstacle_area_px).0
}

/// Plans `case` and checks what is promised without the checker's collision test: an error
/// value with a message, or a path of finite waypoints inside the map with coverages in
/// 0..=100 %. Returns the path of an `Ok` plan.
fn plan_and_check_shape(case: &Case) -> Result<Option<Vec<(f64, f64)>>, TestCaseError> {
    let (w, h) = (case.map.width() as f32, case.map.height() as f32);
    let ctx = || format!("{:?}\n{}", case.params, art(&case.map));
    let (summary, waypoints) = match plan_case(case) {
        Ok(p) => p,
        Err(e) => {
            prop_assert!(!e.to_string().is_empty(), "an error without a message: {e:?}");
            return Ok(None);
        }
    };
    prop_assert!(!waypoints.is_empty(), "an Ok plan without waypoints\n{}", ctx());
    for (i, wp) in waypoints.iter().enumerate() {
        let p = wp.p;
        prop_assert!(
            p.x.is_finite()
                && p.y.is_finite()
                && (0.0..=w).contains(&p.x)
                && (0.0..=h).contains(&p.y),
            "waypoint {i} {p:?} outside the {w} x {h} map\n{}",
            ctx()
        );
    }
    let stats = summary.stats;
    prop_assert!(
        (0.0..=100.0).contains(&stats.coverage_pct),
        "planner coverage {} %\n{}",
        stats.coverage_pct,
        ctx()
    );
    prop_assert!(
        stats.length_px.is_finite() && stats.length_px >= 0.0,
        "length {}",
        stats.length_px
    );
    let path: Vec<(f64, f64)> =
        waypoints.iter().map(|wp| (f64::from(wp.p.x), f64::from(wp.p.y))).collect();
    let report = check(
        &judged_map(case),
        f64::from(case.params.robot_width_px),
        f64::from(case.params.margin_px),
        &path,
    );
    prop_assert!(
        (0.0..=100.0).contains(&report.coverage_pct),
        "checker coverage {} %\n{}",
        report.coverage_pct,
        ctx()
    );
    Ok(Some(path))
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig { cases, rng_seed: RngSeed::Fixed(64), ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(config(1000))]

    /// No panic; errors carry a message; `Ok` plans have finite, in-map waypoints and
    /// coverages within 0..=100 %.
    #[test]
    fn random_maps_never_panic(case in arb_case()) {
        plan_and_check_shape(&case)?;
    }

    /// Every `Ok` plan passes the independent checker's exact test: no point of the path comes
    /// closer than w/2 + margin to an obstacle square or the map border (but for 1e-3 px of
    /// float rounding).
    #[test]
    fn random_plans_are_collision_free(case in arb_case()) {
        if let Some(path) = plan_and_check_shape(&case)? {
            let map = judged_map(&case);
            let r = check(
                &map,
                f64::from(case.params.robot_width_px),
                f64::from(case.params.margin_px),
                &path,
            );
            prop_assert!(
                r.collision_free(),
                "{} pieces closer than w/2 + margin (min clearance {:.4} px at {:?}, need {:.4}); first {:?}\n{:?}\n{}",
                r.violation_count,
                r.min_clearance_px,
                r.min_clearance_at,
                r.required_clearance_px,
                r.violations.first(),
                case.params,
                art(&map)
            );
        }
    }
}
