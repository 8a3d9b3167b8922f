//! Plans every map shipped in `maps/` and checks the core's promises on each.

use std::path::PathBuf;
use std::time::Instant;

use isoc_core::error::Buffer;
use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::grid::obstacles::SureRuns;
use isoc_core::plan::{plan, step_a_counts, Approach, PlanError, PlanParams, Waypoint};
use isoc_core::workspace::{Needs, PlaneRuns, Workspace, WorkspaceLayout};

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

/// Loads a PNG into free bits (white = free, threshold 128).
fn load(path: &std::path::Path) -> (usize, usize, Vec<u64>) {
    let img = image::open(path).expect("map").to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for (x, y, px) in img.enumerate_pixels() {
        p.set(x as i32, y as i32, px.0[0] >= 128);
    }
    (w, h, words)
}

/// Clearance shortfall allowed for the rounding of the `f32` waypoints, px: the host's
/// independent checker's allowance (`isoc_host::checker::FLOAT_ROUNDING_PX`); an `f32` of a
/// coordinate below 4096 px is within 2.5e-4 px of the value the planner computed.
const FLOAT_ROUNDING_PX: f64 = 1e-3;

/// Longest piece of a leg measured at once, px (only the squares near a piece are visited).
const PIECE_PX: f64 = 4.0;

/// Exact distance from the point `(x, y)` to the square `[c, c+1] x [r, r+1]`.
fn point_square(x: f64, y: f64, c: f64, r: f64) -> f64 {
    let dx = (c - x).max(0.0).max(x - (c + 1.0));
    let dy = (r - y).max(0.0).max(y - (r + 1.0));
    dx.hypot(dy)
}

/// Exact distance from the point `p` to the segment `a b`.
fn point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (vx, vy) = (b.0 - a.0, b.1 - a.1);
    let l2 = vx * vx + vy * vy;
    let t =
        if l2 > 0.0 { (((p.0 - a.0) * vx + (p.1 - a.1) * vy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (p.0 - (a.0 + t * vx)).hypot(p.1 - (a.1 + t * vy))
}

/// `true` when the segment `a b` meets the square `[c, c+1] x [r, r+1]` (Liang-Barsky clip).
fn segment_meets_square(a: (f64, f64), b: (f64, f64), c: f64, r: f64) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - c), (dx, c + 1.0 - a.0), (-dy, a.1 - r), (dy, r + 1.0 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

/// Exact distance from the segment `a b` to the square `[c, c+1] x [r, r+1]`: 0 when they
/// meet, else the least of the ends' distances to the square and the corners' to the segment
/// (two disjoint convex polygons are nearest at a vertex of one of them).
fn segment_square(a: (f64, f64), b: (f64, f64), c: f64, r: f64) -> f64 {
    if segment_meets_square(a, b, c, r) {
        return 0.0;
    }
    let ends = point_square(a.0, a.1, c, r).min(point_square(b.0, b.1, c, r));
    [(c, r), (c + 1.0, r), (c, r + 1.0), (c + 1.0, r + 1.0)]
        .into_iter()
        .map(|q| point_segment(q, a, b))
        .fold(ends, f64::min)
}

/// The least exact clearance of the segment `a b` to the obstacle squares and the outside of
/// the map, looking `reach` px around it (a clearance beyond `reach` reads as `reach`).
fn segment_clearance(plane: &BitPlane, a: (f64, f64), b: (f64, f64), reach: f64) -> f64 {
    let (w, h) = (plane.width() as f64, plane.height() as f64);
    // the outside of the map: the distance to a half-plane is linear along the segment
    let mut best =
        [a, b].iter().map(|p| p.0.min(p.1).min(w - p.0).min(h - p.1)).fold(reach, f64::min);
    let x0 = (a.0.min(b.0) - reach).floor().max(0.0) as i32;
    let x1 = (a.0.max(b.0) + reach).ceil().min(w - 1.0) as i32;
    let y0 = (a.1.min(b.1) - reach).floor().max(0.0) as i32;
    let y1 = (a.1.max(b.1) + reach).ceil().min(h - 1.0) as i32;
    for y in y0..=y1 {
        for x in x0..=x1 {
            if !plane.get(x, y) {
                best = best.min(segment_square(a, b, f64::from(x), f64::from(y)));
            }
        }
    }
    best
}

fn run(approach: Approach) {
    let mut entries: Vec<_> =
        std::fs::read_dir(maps_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    entries.retain(|p| p.extension().is_some_and(|e| e == "png"));
    entries.sort();
    assert!(entries.len() >= 10);
    for path in entries {
        let params = PlanParams {
            approach,
            angle_deg: std::env::var("ANGLE").ok().map(|v| v.parse().unwrap()),
            coverage_goal_pct: std::env::var("GOAL").map(|v| v.parse().unwrap()).unwrap_or(99.7),
            ..PlanParams::default()
        };
        let planned = plan_path(&path, &params);
        let (w, h, words, ms) = (planned.width, planned.height, &planned.words, planned.ms);
        let s = planned.result.expect("plan");
        let out = &planned.out;
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let path = &out[..s.waypoints];
        if let Ok(dir) = std::env::var("DUMP") {
            let mut txt = String::new();
            for wp in path {
                txt += &format!(
                    "{} {} {}\n",
                    wp.p.x,
                    wp.p.y,
                    if wp.leg == isoc_core::plan::LegKind::Main { "m" } else { "a" }
                );
            }
            std::fs::write(format!("{dir}/{}-{}.txt", name, approach.name()), txt).unwrap();
        }
        let worst = worst_clearance(words, w, h, path);
        let ideal = (s.stats.coverable_px as f32 - std::f32::consts::PI * 8.5 * 8.5) / 17.0;
        println!(
            "{:<22} {:<10} angle {:6.1} len {:8.0} eff {:.3} cov {:6.2}% segs {:4} tgts {:4} skip {} turns {:4} clear {:.2} unreach {} {:.1} ms",
            name,
            approach.name(),
            s.angle_rad.to_degrees(),
            s.stats.length_px,
            ideal / s.stats.length_px,
            s.stats.coverage_pct,
            s.stats.main_segments,
            s.stats.extra_targets,
            s.stats.skipped,
            s.stats.turns,
            worst,
            s.stats.unreachable_px,
            ms
        );
        assert_clear(worst, &name);
        assert!(s.stats.coverage_pct >= 99.5, "{name}: coverage {}", s.stats.coverage_pct);
        // Every segment and completion target given to the router is placed on the path (a
        // skipped item is area the plan claims and does not drive), on every map with every
        // approach: none is unreachable, none left out for the router's room.
        assert_eq!(
            (s.stats.skipped, s.stats.route_budget_exceeded),
            (0, 0),
            "{name} {}: router items skipped, left out for room",
            approach.name()
        );
    }
}

/// The least exact clearance of the path (segment to obstacle square), px: each leg is cut into
/// pieces of at most [`PIECE_PX`], each measured exactly against the squares near it.
fn worst_clearance(words: &[u64], w: usize, h: usize, path: &[Waypoint]) -> f64 {
    let plane = BitPlane::new(w, h, words).unwrap();
    let mut worst = f64::MAX;
    for pair in path.windows(2) {
        let (a, b) = (pair[0].p, pair[1].p);
        let (a, b) = ((f64::from(a.x), f64::from(a.y)), (f64::from(b.x), f64::from(b.y)));
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let n = (len / PIECE_PX).ceil().max(1.0) as usize;
        for i in 0..n {
            let (t0, t1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let p = (a.0 + t0 * (b.0 - a.0), a.1 + t0 * (b.1 - a.1));
            let q = (a.0 + t1 * (b.0 - a.0), a.1 + t1 * (b.1 - a.1));
            worst = worst.min(segment_clearance(&plane, p, q, ROBOT_R + 2.0));
        }
    }
    worst
}

/// The clearance the body needs: half the 17 px robot of `PlanParams::default()`, no margin.
const ROBOT_R: f64 = 8.5;

/// Asserts `worst` clears the body exactly (see [`FLOAT_ROUNDING_PX`]).
fn assert_clear(worst: f64, what: &str) {
    assert!(worst >= ROBOT_R - FLOAT_ROUNDING_PX, "{what}: collision, exact clearance {worst} px");
}

#[test]
fn cluttered_map_needs_and_gets_more_completion_room() {
    // a 360 x 360 room with a grid of 6 x 6 px posts: every main line is cut about a dozen
    // times, and the corners around the posts need about three completion items per main
    // segment. The default workspace runs out of room short of the goal and says so; one with
    // room for three covers the goal. (So many main segments also exceed what `auto` keeps
    // orders of in the visits buffer: its second stage orders those lanes again.)
    let (w, h) = (360usize, 360usize);
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let post = (x % 30) >= 12 && (x % 30) < 18 && (y % 30) >= 12 && (y % 30) < 18;
            p.set(x, y, !post);
        }
    }
    for approach in [Approach::Auto, Approach::AutoQuick] {
        let params = PlanParams { approach, ..PlanParams::default() };
        let name = approach.name();
        let mut needs = Needs::for_map(w, h, 17.0);
        let small = WorkspaceLayout::for_needs(needs);
        let s = plan_words(w, h, words.clone(), &params, &small).result.expect("plan");
        assert!(s.stats.coverage_pct < 99.5, "{name}: {}", s.stats.coverage_pct);
        assert!(s.stats.completion_capped, "{name}: the shortfall is not reported");
        let e = s.stats.shortfall.items.expect("the items' shortfall");
        assert_eq!(e.capacity, small.items, "{name}");
        assert!(e.needed > e.capacity, "{name}: {e:?}");
        // planned again with the room each plan says it lacked: the goal is met, and soon
        let (mut s, mut replans) = (s, 0);
        let out = loop {
            needs = needs.covering(&s.stats.shortfall).expect("a need to grow");
            let layout = WorkspaceLayout::for_needs(needs);
            let planned = plan_words(w, h, words.clone(), &params, &layout);
            s = planned.result.expect("plan");
            replans += 1;
            if !s.stats.completion_capped || replans == 3 {
                break planned.out;
            }
        };
        // (`auto` builds those lanes too, but its winner is the build lapped along the outer
        // wall, whose lanes that end there are clipped or, with posts within a width of the
        // wall, dropped: 90 of them)
        if approach == Approach::AutoQuick {
            assert!(s.stats.main_segments > 150, "{name}: {} main segments", s.stats.main_segments);
        }
        assert!(s.stats.coverage_pct >= 99.5, "{name}: coverage {}", s.stats.coverage_pct);
        assert!(!s.stats.completion_capped, "{name} after {replans} replans");
        let worst = worst_clearance(&words, w, h, &out[..s.waypoints]);
        assert_clear(worst, name);
    }
}

#[test]
fn auto_covers_every_map() {
    run(Approach::Auto);
}

#[test]
fn auto_quick_covers_every_map() {
    run(Approach::AutoQuick);
}

#[test]
fn auto_quick_is_close_to_auto_and_beats_the_paper() {
    // the quick search builds one orientation, one way: in sum within a few per cent of
    // `auto`, and still shorter than the best of the paper's three approaches per map
    let mut entries: Vec<_> =
        std::fs::read_dir(maps_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    entries.retain(|p| p.extension().is_some_and(|e| e == "png"));
    entries.sort();
    let len = |path: &std::path::Path, approach: Approach| {
        let params = PlanParams { approach, ..PlanParams::default() };
        plan_path(path, &params).result.expect("plan").stats.length_px
    };
    let (mut quick, mut full, mut paper_best) = (0.0, 0.0, 0.0);
    for path in &entries {
        quick += len(path, Approach::AutoQuick);
        full += len(path, Approach::Auto);
        paper_best += Approach::PAPER.iter().map(|&a| len(path, a)).fold(f32::MAX, f32::min);
    }
    println!("sum of lengths: auto {full}, auto-quick {quick}, best paper approach {paper_best}");
    assert!(quick <= full * 1.03, "auto-quick {quick} px, auto {full} px");
    assert!(quick < paper_best, "auto-quick {quick} px, best paper approaches {paper_best} px");
}

#[test]
fn bcdc_covers_every_map() {
    run(Approach::Bcdc);
}

#[test]
fn auto_is_never_longer_than_bcdc() {
    // BCDC's plan of each axis is one of auto's builds: on the two rectilinear offices where
    // BCDC's lanes, spaced to fit each cell, used to be shorter, auto is now no longer
    for name in ["01_001__800x400.png", "01_002__748x480.png"] {
        let path = maps_dir().join(name);
        let length = |approach| {
            let params = PlanParams { approach, ..PlanParams::default() };
            plan_path(&path, &params).result.expect("plan").stats.length_px
        };
        let (auto, bcdc) = (length(Approach::Auto), length(Approach::Bcdc));
        assert!(auto <= bcdc, "{name}: auto {auto} px, BCDC {bcdc} px");
    }
}

#[test]
fn paper_approaches_cover_every_map() {
    for a in Approach::PAPER {
        run(a);
    }
}

/// A map planned by [`plan_path`].
struct Planned {
    width: usize,
    height: usize,
    /// The map's free bits.
    words: Vec<u64>,
    result: Result<isoc_core::plan::PlanSummary, isoc_core::plan::PlanError>,
    /// The waypoints (`result`'s count of them).
    out: Vec<Waypoint>,
    /// Planning time.
    ms: f64,
}

/// Plans the map at `path` with `params` in a workspace sized for it.
fn plan_path(path: &std::path::Path, params: &PlanParams) -> Planned {
    let (w, h, words) = load(path);
    let layout = WorkspaceLayout::for_map(w, h, params.robot_width_px);
    plan_words(w, h, words, params, &layout)
}

/// Plans the map of free bits `words` (`w` x `h`) with `params` in a workspace of `layout`.
fn plan_words(
    w: usize,
    h: usize,
    words: Vec<u64>,
    params: &PlanParams,
    layout: &WorkspaceLayout,
) -> Planned {
    let map = isoc_core::grid::bitplane::BitPlane::new(w, h, &words).unwrap();
    let layout = *layout;
    let mut arena = vec![0u64; layout.arena_words()];
    let mut ws = Workspace::new(&layout, &mut arena).unwrap();
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let t = Instant::now();
    let result = plan(&map, params, &mut ws, &mut out);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    Planned { width: w, height: h, words, result, out, ms }
}

/// Plans `name` from `maps/` with `params`.
fn plan_map(
    name: &str,
    params: &PlanParams,
) -> Result<isoc_core::plan::PlanSummary, isoc_core::plan::PlanError> {
    plan_path(&maps_dir().join(name), params).result
}

#[test]
fn turn_cost_trades_length_for_turning() {
    // pricing turns (a Khepera III's straight speed over its turn rate at 7.65 mm/px: 5.8 px
    // per radian) makes `auto` pick, among complete paths, the one cheapest in length plus
    // priced turning: never worse than the shortest by that measure, and better where the
    // shortest turns a lot
    let cost = 5.8;
    let (mut sum_l, mut sum_t) = (0.0f64, 0.0f64);
    for name in ["02_002__288x288.png", "02_003__300x300.png", "01_003__680x670.png"] {
        let by_length = plan_map(name, &PlanParams::default()).unwrap();
        let by_time =
            plan_map(name, &PlanParams { turn_cost_px_per_rad: cost, ..PlanParams::default() })
                .unwrap();
        let (l, t) = (&by_length.stats, &by_time.stats);
        let score = |s: &isoc_core::plan::PlanStats| f64::from(s.length_px + cost * s.turning_rad);
        println!(
            "{name}: length objective {:.0} px, {:.0} deg; time objective {:.0} px, {:.0} deg",
            l.length_px,
            l.turning_rad.to_degrees(),
            t.length_px,
            t.turning_rad.to_degrees()
        );
        assert!(score(t) <= score(l) * (1.0 + 1e-6), "{name}: {} > {}", score(t), score(l));
        assert!(t.coverage_pct >= 99.5 && l.coverage_pct >= 99.5);
        sum_l += score(l);
        sum_t += score(t);
    }
    assert!(sum_t < sum_l, "the time objective found nothing cheaper to drive: {sum_t} vs {sum_l}");
    for bad in [-1.0, f32::NAN, f32::INFINITY] {
        let r = plan_map(
            "02_001__120x222.png",
            &PlanParams { turn_cost_px_per_rad: bad, ..PlanParams::default() },
        );
        assert_eq!(r.unwrap_err(), isoc_core::plan::PlanError::InvalidTurnCost);
    }
}

#[test]
fn auto_with_a_tight_output_buffer_plans_the_same_path() {
    // `auto` keeps its best path in the second half of the output, and the runner-up's beside
    // it where both fit (02_002 prunes a runner-up, 02_001 BCDC's lanes lapped as one); when
    // half is too small it builds again with all of it, and a runner-up not kept is built
    // again: same plan, no error
    for name in ["02_003__300x300.png", "02_002__288x288.png", "02_001__120x222.png"] {
        let params = PlanParams::default();
        let roomy = plan_path(&maps_dir().join(name), &params);
        let s = roomy.result.unwrap();
        let (w, h, words) = load(&maps_dir().join(name));
        let map = isoc_core::grid::bitplane::BitPlane::new(w, h, &words).unwrap();
        let layout = WorkspaceLayout::for_map(w, h, 17.0);
        let mut arena = vec![0u64; layout.arena_words()];
        // half of the first is less than the plan (the path as built is longer: the prune
        // cuts it after), or than the build it reports does not fit where the whole output is
        // less (02_002: a neighbour's build is the plan, half the waypoints of `auto`'s, which
        // an output that small cannot hold); in the second the best path fits the kept half,
        // and on 02_002 the runner-up's beside it
        let n = s.waypoints;
        for mut len in [n * 2 - 1, n * 4] {
            let tight = loop {
                let mut ws = Workspace::new(&layout, &mut arena).unwrap();
                let mut out = vec![Waypoint::default(); len];
                match plan(&map, &params, &mut ws, &mut out) {
                    Err(PlanError::Capacity(e))
                        if e.buffer == Buffer::Waypoints && e.needed > len =>
                    {
                        len = e.needed * 2 - 1;
                    }
                    r => break (r.unwrap(), out),
                }
            };
            let (tight, out) = tight;
            let what = format!("{name}, an output of {len}");
            assert_eq!(tight.waypoints, s.waypoints, "{what}");
            assert_eq!(tight.stats.length_px, s.stats.length_px, "{what}");
            assert_eq!(&out[..tight.waypoints], &roomy.out[..s.waypoints], "{what}");
        }
    }
}

#[test]
fn the_controller_layout_plans_the_same_paths() {
    // the Cortex-M images' layout (embedded/): the lean router, the sure planes as run-length
    // rows or none (every clearance test measured run by run), an output of one build (`auto`
    // keeps no copy of its best path and builds the winner again), the coverable set and the
    // region as run-length rows and the boundary pieces' region as many as the map has (all
    // counted by the core's Step A), the order scratch lean (its cost caches emulated in fewer
    // slots): the same waypoints, bit for bit, by length and with turns priced
    for name in ["02_001__120x222.png", "02_003__300x300.png"] {
        let (w, h, words) = load(&maps_dir().join(name));
        let full = WorkspaceLayout::for_map(w, h, 17.0);
        let counts = {
            let map = BitPlane::new(w, h, &words).unwrap();
            let mut arena = vec![0u64; full.arena_words()];
            let mut ws = Workspace::new(&full, &mut arena).unwrap();
            step_a_counts(&map, &PlanParams::default(), &mut ws).unwrap()
        };
        let (runs, pieces) = (counts.runs, counts.boundary_pieces);
        assert!(pieces > 0 && pieces <= full.boundary_pieces, "{name}: {pieces} pieces");
        let sure = counts.sure.unwrap();
        let lean = full
            .with_lean_router()
            .with_lean_waypoints()
            .without_obstacle_blocks()
            .with_run_planes(runs)
            .with_boundary_pieces(pieces)
            .with_lean_scratch();
        // the lean scratch: fewer words, the same room for the plan's decisions
        let scratch = full.region_bytes(Buffer::Scratch);
        assert!(lean.region_bytes(Buffer::Scratch) < scratch, "{name}: {scratch} B");
        assert_eq!(lean.scratch_words, full.scratch_words);
        let measured = lean.without_sure_planes();
        let sure_runs = lean.with_sure_runs(sure);
        assert!(measured.bytes() < full.bytes() && measured.max_waypoints < full.max_waypoints);
        assert!(!measured.keep_best_path && measured.region_bytes(Buffer::SurePlanes) == 0);
        let plane = full.region_bytes(Buffer::RegionPlane);
        // the runs, in fewer bytes than the bit planes
        assert!(measured.region_bytes(Buffer::RegionPlane) < plane, "{name}: {runs:?}");
        assert!(measured.region_bytes(Buffer::FreePlane) < plane, "{name}: {runs:?}");
        let sure_bits = full.region_bytes(Buffer::SurePlanes);
        assert!(sure_runs.region_bytes(Buffer::SurePlanes) < sure_bits / 2, "{name}: {sure:?}");
        for (approach, turn_cost, lean) in [
            (Approach::Auto, 0.0, measured),
            (Approach::Auto, 5.8, measured),
            (Approach::AutoQuick, 0.0, measured),
            (Approach::Auto, 0.0, sure_runs),
            (Approach::Auto, 5.8, sure_runs),
        ] {
            let params =
                PlanParams { approach, turn_cost_px_per_rad: turn_cost, ..PlanParams::default() };
            let a = plan_words(w, h, words.clone(), &params, &full);
            let b = plan_words(w, h, words.clone(), &params, &lean);
            let (sa, sb) = (a.result.unwrap(), b.result.unwrap());
            let what = format!("{name} {} turn {turn_cost}", approach.name());
            assert_eq!(sa.waypoints, sb.waypoints, "{what}");
            assert_eq!(sa.stats, sb.stats, "{what}");
            let bits = |o: &[Waypoint]| {
                o.iter().map(|p| (p.p.x.to_bits(), p.p.y.to_bits(), p.leg)).collect::<Vec<_>>()
            };
            assert_eq!(bits(&a.out[..sa.waypoints]), bits(&b.out[..sb.waypoints]), "{what}");
        }
    }
}

#[test]
fn a_lean_scratch_fails_where_the_full_one_fails() {
    // furn_05 planned by BCDC: its cell order's compact cost cache does not fit the host's
    // full scratch (a capacity error there); the lean scratch must not emulate that table in
    // fewer slots and plan, but fail too (found in review: it planned)
    let (w, h, words) = load(&maps_dir().join("generated/furn_05__450x600.png"));
    let full = WorkspaceLayout::for_map(w, h, 17.0);
    let lean = full.with_lean_scratch();
    for approach in [Approach::Bcdc, Approach::BcdcBest] {
        let params = PlanParams { approach, ..PlanParams::default() };
        let a = plan_words(w, h, words.clone(), &params, &full).result;
        let b = plan_words(w, h, words.clone(), &params, &lean).result;
        match (a, b) {
            (Ok(sa), Ok(sb)) => assert_eq!(sa.stats, sb.stats, "{}", approach.name()),
            (Ok(_), Err(PlanError::Capacity(e))) => assert_eq!(e.buffer, Buffer::Scratch),
            (Err(_), Err(_)) => {}
            (a, b) => panic!("{}: full {a:?}, lean {b:?}", approach.name()),
        }
    }
}

#[test]
fn run_planes_short_of_the_maps_runs_are_a_capacity_error() {
    // a layout counted for fewer runs than the map's region or coverable set has: the plan
    // fails with the capacity error of that plane's region (in u64 words), not a wrong plan
    let (w, h, words) = load(&maps_dir().join("02_001__120x222.png"));
    let full = WorkspaceLayout::for_map(w, h, 17.0);
    let map = BitPlane::new(w, h, &words).unwrap();
    let mut arena = vec![0u64; full.arena_words()];
    let mut ws = Workspace::new(&full, &mut arena).unwrap();
    let runs = step_a_counts(&map, &PlanParams::default(), &mut ws).unwrap().runs;

    let short_region = PlaneRuns { region: runs.region - 2, ..runs };
    let short_coverable = PlaneRuns { coverable: runs.coverable - 2, ..runs };
    for (short, buffer) in
        [(short_region, Buffer::RegionPlane), (short_coverable, Buffer::FreePlane)]
    {
        let layout = full.with_run_planes(short);
        let planned = plan_words(w, h, words.clone(), &PlanParams::default(), &layout);
        match planned.result {
            Err(PlanError::Capacity(e)) => {
                assert_eq!(e.buffer, buffer);
                assert_eq!(e.capacity, layout.region_bytes(buffer) / 8);
                assert!(e.needed > e.capacity);
            }
            other => panic!("{buffer:?}: {other:?}"),
        }
    }
    // exactly the counted runs plan
    let exact = full.with_run_planes(runs);
    assert!(plan_words(w, h, words.clone(), &PlanParams::default(), &exact).result.is_ok());

    // the sure planes' runs likewise: the capacity error of their region
    let sure = step_a_counts(&map, &PlanParams::default(), &mut ws).unwrap().sure.unwrap();
    for short in
        [SureRuns { clear: sure.clear - 2, ..sure }, SureRuns { blocked: sure.blocked - 2, ..sure }]
    {
        let layout = full.with_sure_runs(short);
        let planned = plan_words(w, h, words.clone(), &PlanParams::default(), &layout);
        match planned.result {
            Err(PlanError::Capacity(e)) => {
                assert_eq!(e.buffer, Buffer::SurePlanes);
                assert_eq!(e.capacity, layout.region_bytes(Buffer::SurePlanes) / 8);
                assert!(e.needed > e.capacity);
            }
            other => panic!("{short:?}: {other:?}"),
        }
    }
    let exact = full.with_sure_runs(sure);
    assert!(plan_words(w, h, words, &PlanParams::default(), &exact).result.is_ok());
}

#[test]
fn a_lean_router_plans_the_same_paths() {
    // the links and routes the router keeps for a plan only spare it searches: with the
    // router's fewest words (nothing kept) every approach plans the same waypoints, bit for bit
    for name in ["02_001__120x222.png", "02_002__288x288.png"] {
        let (w, h, words) = load(&maps_dir().join(name));
        let full = WorkspaceLayout::for_map(w, h, 17.0);
        let lean = full.with_lean_router();
        assert!(lean.bytes() < full.bytes());
        for approach in [Approach::Auto, Approach::AutoQuick, Approach::Bcdc, Approach::Inertia] {
            let params = PlanParams { approach, ..PlanParams::default() };
            let a = plan_words(w, h, words.clone(), &params, &full);
            let b = plan_words(w, h, words.clone(), &params, &lean);
            let (sa, sb) = (a.result.unwrap(), b.result.unwrap());
            assert_eq!(sa.waypoints, sb.waypoints, "{name} {}", approach.name());
            assert_eq!(sa.stats.length_px.to_bits(), sb.stats.length_px.to_bits());
            let bits = |o: &[Waypoint]| {
                o.iter().map(|p| (p.p.x.to_bits(), p.p.y.to_bits(), p.leg)).collect::<Vec<_>>()
            };
            assert_eq!(bits(&a.out[..sa.waypoints]), bits(&b.out[..sb.waypoints]), "{name}");
        }
    }
}
