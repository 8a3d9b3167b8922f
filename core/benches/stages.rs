//! The planner's stages, timed on three of the paper's maps (robot width 17 px):
//! `cargo bench -p isoc-core` (release).
//!
//! - `cspace`: the disc configuration space, then its regions and the start's region;
//! - `orientation_*`: the three approaches of the paper and `auto`'s proxy scan;
//! - `cut_segments`: the main segments at the exhaustive search's angle;
//! - `order`: the visiting order of those segments on routed link costs;
//! - `route`: 32 routes between fixed pairs of region points;
//! - `bcdc_order`: the BCDC baseline's decomposition, lanes and cell order (horizontal lanes);
//! - `plan_*`: the whole pipeline per approach.

use std::f32::consts::PI;
use std::path::PathBuf;
use std::sync::OnceLock;

use divan::Bencher;
use isoc_core::bcdc::{BcdcBuffers, Sweep};
use isoc_core::beam::{
    beam_cost, exhaustive_search, inertia_axis, quadrant_search, Beam, RowExtents, RowSpan,
};
use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::grid::cspace::{build_cspace, ClearSteps, Space};
use isoc_core::grid::flood::{SeedStack, FLOOD_STACK};
use isoc_core::grid::obstacles::{
    count_obstacle_runs, obstacle_index_words, Obstacles, PieceIntervals, Run, PIECE_INTERVALS,
};
use isoc_core::grid::regions::{extract_region, find_regions};
use isoc_core::plan::{plan, Approach, PlanParams, Waypoint};
use isoc_core::route::{route_scratch_words, RoutePath, Router, MAX_ROUTE_POINTS};
use isoc_core::segments::cut_main_segments;
use isoc_core::tour::{order_scratch_words, order_segments, Item, Visit, UNREACHABLE_COST};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use isoc_core::Point;

/// Robot width, px.
const W: f32 = 17.0;

/// Small (300 x 300, paper Fig. 9(d)), large (556 x 816, Fig. 9(b)), noisy (640 x 640, Fig. 9(c)).
const MAPS: &[&str] = &["02_003__300x300", "01_004__816x556", "03_001__640x640"];

fn main() {
    divan::main();
}

/// A map and what the stages before the one measured produce.
struct Fixture {
    w: usize,
    h: usize,
    free: Vec<u64>,
    region: Vec<u64>,
    ext: Vec<RowSpan>,
    start: Point,
    angle: f32,
    segs: Vec<Item>,
    pairs: Vec<(Point, Point)>,
    obstacles: Obstacles<'static>,
}

impl Fixture {
    fn free(&self) -> BitPlane<'_> {
        BitPlane::new(self.w, self.h, &self.free).unwrap()
    }

    fn region(&self) -> BitPlane<'_> {
        BitPlane::new(self.w, self.h, &self.region).unwrap()
    }

    fn space(&self) -> Space<'_> {
        Space { region: self.region().into(), obstacles: self.obstacles, clearance: W / 2.0 }
    }

    fn ext(&self) -> RowExtents<'static> {
        // the extents are recomputed into a leaked copy: cheap, and keeps the fixture immutable
        let buf: &'static mut [RowSpan] = Box::leak(self.ext.clone().into_boxed_slice());
        RowExtents::compute(&self.region(), buf)
    }
}

fn load(name: &str) -> (usize, usize, Vec<u64>) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps").join(format!("{name}.png"));
    let img = image::open(&path).expect("map").to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for (x, y, px) in img.enumerate_pixels() {
        p.set(x as i32, y as i32, px.0[0] >= 128);
    }
    (w, h, words)
}

fn build(name: &str) -> Fixture {
    let (w, h, free) = load(name);
    let fp = BitPlane::new(w, h, &free).unwrap();
    let mut cs = vec![0u64; plane_words(w, h)];
    let mut region = vec![0u64; plane_words(w, h)];
    let mut csm = BitPlaneMut::new(w, h, &mut cs).unwrap();
    build_cspace(&fp, W / 2.0, &mut csm);
    // the obstacle runs live as long as the benchmark process
    let idx: &'static mut [u32] =
        Box::leak(vec![0u32; obstacle_index_words(w, h)].into_boxed_slice());
    let runs: &'static mut [Run] =
        Box::leak(vec![Run::default(); count_obstacle_runs(&fp)].into_boxed_slice());
    let obstacles = Obstacles::build(&fp, idx, runs).unwrap();
    let mut rm = BitPlaneMut::new(w, h, &mut region).unwrap();
    let mut seeds = vec![0u64; FLOOD_STACK];
    let mut st = SeedStack::new(&mut seeds);
    // the planner's region: joined by exactly clear steps
    let csv = csm.view();
    let steps = ClearSteps { cspace: &csv, obstacles: &obstacles, clearance: W / 2.0 };
    let regions = find_regions(&csv, &steps, &mut rm, &mut st);
    let seed = regions.largest[0].seed;
    extract_region(&csv, &steps, seed, &mut rm, &mut st);
    let start = Point::pixel_centre(seed.0 as usize, seed.1 as usize);
    let rp = BitPlane::new(w, h, &region).unwrap();
    let mut ext_buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&rp, &mut ext_buf);
    let angle = exhaustive_search(&rp, &ext, W).0;
    let mut segs = Vec::new();
    let space = Space { region: rp.into(), obstacles, clearance: W / 2.0 };
    let mut iv: PieceIntervals = [[0.0; 2]; PIECE_INTERVALS];
    let beam = Beam::new(&ext, angle, W);
    cut_main_segments(&space, &ext, &beam, &mut iv, |s| segs.push(Item::lane(s)));
    // fixed pseudo-random pairs of region pixels (LCG)
    let mut cells = Vec::new();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            if rp.get(x, y) {
                cells.push(Point::pixel_centre(x as usize, y as usize));
            }
        }
    }
    let mut s = 0x2545_f491_u64;
    let mut pick = || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        cells[(s >> 33) as usize % cells.len()]
    };
    let pairs = (0..32).map(|_| (pick(), pick())).collect();
    Fixture { w, h, free, region, ext: ext_buf, start, angle, segs, pairs, obstacles }
}

fn fixture(name: &str) -> &'static Fixture {
    static F: OnceLock<Vec<Fixture>> = OnceLock::new();
    let all = F.get_or_init(|| MAPS.iter().map(|m| build(m)).collect());
    &all[MAPS.iter().position(|m| *m == name).unwrap()]
}

#[divan::bench(args = MAPS)]
fn cspace(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let free = f.free();
    let mut cs = vec![0u64; plane_words(f.w, f.h)];
    let mut reg = vec![0u64; plane_words(f.w, f.h)];
    let mut seeds = vec![0u64; FLOOD_STACK];
    bencher.bench_local(|| {
        let mut st = SeedStack::new(&mut seeds);
        let mut csm = BitPlaneMut::new(f.w, f.h, &mut cs).unwrap();
        build_cspace(&free, W / 2.0, &mut csm);
        let mut rm = BitPlaneMut::new(f.w, f.h, &mut reg).unwrap();
        let csv = csm.view();
        let steps = ClearSteps { cspace: &csv, obstacles: &f.obstacles, clearance: W / 2.0 };
        let regions = find_regions(&csv, &steps, &mut rm, &mut st);
        extract_region(&csv, &steps, regions.largest[0].seed, &mut rm, &mut st)
    });
}

#[divan::bench(args = MAPS, sample_count = 20)]
fn orientation_exhaustive(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let (region, ext) = (f.region(), f.ext());
    bencher.bench_local(|| exhaustive_search(&region, &ext, W));
}

#[divan::bench(args = MAPS, sample_count = 20)]
fn orientation_quadrant(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let region = f.region();
    bencher.bench_local(|| quadrant_search(&region, W));
}

#[divan::bench(args = MAPS)]
fn orientation_inertia(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let region = f.region();
    bencher.bench_local(|| inertia_axis(&region));
}

/// `auto`'s first step: `Gamma` plus a link per segment at 180 orientations.
#[divan::bench(args = MAPS, sample_count = 20)]
fn orientation_auto_proxy(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let (region, ext) = (f.region(), f.ext());
    bencher.bench_local(|| {
        let mut best = (f32::MAX, 0.0);
        for i in 0..180 {
            let a = PI * i as f32 / 180.0;
            let beam = Beam::new(&ext, a, W);
            let c = beam_cost(&region, &ext, &beam, 1.0);
            let v = c.gamma + 1.5 * c.segments as f32 * beam.spacing;
            if v < best.0 {
                best = (v, a);
            }
        }
        best
    });
}

#[divan::bench(args = MAPS)]
fn cut_segments(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let (space, ext) = (f.space(), f.ext());
    let beam = Beam::new(&ext, f.angle, W);
    let mut segs = vec![Item::default(); 8192];
    let mut iv: PieceIntervals = [[0.0; 2]; PIECE_INTERVALS];
    bencher.bench_local(|| {
        let mut k = 0;
        cut_main_segments(&space, &ext, &beam, &mut iv, |s| {
            segs[k % 8192] = Item::lane(s);
            k += 1;
        })
    });
}

#[divan::bench(args = MAPS, sample_count = 10)]
fn order(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let region = f.space();
    let mut route_words = vec![0u64; route_scratch_words(f.w, f.h)];
    let mut scratch = vec![0u32; order_scratch_words(f.segs.len())];
    let mut visits = vec![Visit::default(); f.segs.len()];
    bencher.bench_local(|| {
        let mut router = Router::new(f.w, f.h, &mut route_words).unwrap();
        let mut cost =
            |p: Point, q: Point| router.distance(&region, p, q).unwrap_or(UNREACHABLE_COST);
        order_segments(&f.segs, f.start, &mut cost, &mut scratch, &mut visits).unwrap()
    });
}

#[divan::bench(args = MAPS, sample_count = 20)]
fn route(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let region = f.space();
    let mut route_words = vec![0u64; route_scratch_words(f.w, f.h)];
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    bencher.bench_local(|| {
        let mut router = Router::new(f.w, f.h, &mut route_words).unwrap();
        let mut total = 0.0;
        for &(a, b) in &f.pairs {
            total += router.route(&region, a, b, &mut path).unwrap_or(0.0);
        }
        total
    });
}

#[divan::bench(args = MAPS, sample_count = 10)]
fn bcdc_order(bencher: Bencher, map: &str) {
    let f = fixture(map);
    let (region, ext) = (f.space(), f.ext());
    let mut route_words = vec![0u64; route_scratch_words(f.w, f.h)];
    let layout = WorkspaceLayout::for_map(f.w, f.h, W);
    let mut segs = vec![Item::default(); layout.items];
    let mut visits = vec![Visit::default(); layout.items];
    let mut scratch = vec![0u32; layout.scratch_words];
    bencher.bench_local(|| {
        let mut router = Router::new(f.w, f.h, &mut route_words).unwrap();
        let mut cost =
            |p: Point, q: Point| router.distance(&region, p, q).unwrap_or(UNREACHABLE_COST);
        let sweep = Sweep { space: &region, ext: &ext, b: W, angle: 0.0, start: f.start };
        let bufs = BcdcBuffers {
            segs: &mut segs,
            visits: &mut visits,
            scratch: &mut scratch,
            nominal_words: 0,
            room: 0,
        };
        isoc_core::bcdc::bcdc_order(&sweep, bufs, &mut cost).unwrap()
    });
}

fn bench_plan(bencher: Bencher, map: &str, approach: Approach) {
    let f = fixture(map);
    let free = f.free();
    let layout = WorkspaceLayout::for_map(f.w, f.h, W);
    let mut arena = vec![0u64; layout.arena_words()];
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let params = PlanParams { approach, ..PlanParams::default() };
    bencher.bench_local(|| {
        let mut ws = Workspace::new(&layout, &mut arena).unwrap();
        plan(&free, &params, &mut ws, &mut out).unwrap().stats.length_px
    });
}

#[divan::bench(args = MAPS, sample_count = 5)]
fn plan_auto(bencher: Bencher, map: &str) {
    bench_plan(bencher, map, Approach::Auto);
}

#[divan::bench(args = MAPS, sample_count = 5)]
fn plan_auto_quick(bencher: Bencher, map: &str) {
    bench_plan(bencher, map, Approach::AutoQuick);
}

#[divan::bench(args = MAPS, sample_count = 5)]
fn plan_exhaustive(bencher: Bencher, map: &str) {
    bench_plan(bencher, map, Approach::Exhaustive);
}

#[divan::bench(args = MAPS, sample_count = 5)]
fn plan_inertia(bencher: Bencher, map: &str) {
    bench_plan(bencher, map, Approach::Inertia);
}

#[divan::bench(args = MAPS, sample_count = 5)]
fn plan_bcdc(bencher: Bencher, map: &str) {
    bench_plan(bencher, map, Approach::Bcdc);
}
