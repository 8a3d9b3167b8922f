//! Tests of the router (and `cpu_ns`, the thread CPU clock the timing tests share).

extern crate std;
use super::*;
use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use std::collections::BinaryHeap;
use std::vec;
use std::vec::Vec;

struct Map {
    w: usize,
    h: usize,
    words: Vec<u64>,
}

impl Map {
    fn open(w: usize, h: usize) -> Self {
        let mut m = Map { w, h, words: vec![0; plane_words(w, h)] };
        m.fill(0, 0, w as i32, h as i32, true);
        m
    }
    fn closed(w: usize, h: usize) -> Self {
        Map { w, h, words: vec![0; plane_words(w, h)] }
    }
    fn fill(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, v: bool) {
        let mut p = BitPlaneMut::new(self.w, self.h, &mut self.words).unwrap();
        for y in y0..y1 {
            for x in x0..x1 {
                p.set(x, y, v);
            }
        }
    }
    fn set(&mut self, x: i32, y: i32, v: bool) {
        BitPlaneMut::new(self.w, self.h, &mut self.words).unwrap().set(x, y, v);
    }
    fn plane(&self) -> BitPlane<'_> {
        BitPlane::new(self.w, self.h, &self.words).unwrap()
    }
}

/// Full-resolution 8-connected Dijkstra between pixel centres (diagonals between free
/// pixels, as `segment_clear` allows them). `None` if unreachable.
fn dijkstra(cs: &BitPlane, a: (i32, i32), b: (i32, i32)) -> Option<f32> {
    let (w, h) = (cs.width() as i32, cs.height() as i32);
    let mut dist = vec![f64::INFINITY; (w * h) as usize];
    let mut heap = BinaryHeap::new();
    let id = |x: i32, y: i32| (y * w + x) as usize;
    dist[id(a.0, a.1)] = 0.0;
    heap.push((core::cmp::Reverse(0u64), a.0, a.1));
    while let Some((core::cmp::Reverse(dk), x, y)) = heap.pop() {
        let d = dk as f64 / 1e6;
        if d > dist[id(x, y)] + 1e-9 {
            continue;
        }
        if (x, y) == b {
            return Some(d as f32);
        }
        for &(dx, dy) in &DIRS {
            let (nx, ny) = (x + dx, y + dy);
            if !cs.get(nx, ny) {
                continue;
            }
            let step = if dx != 0 && dy != 0 { core::f64::consts::SQRT_2 } else { 1.0 };
            let nd = d + step;
            if nd + 1e-9 < dist[id(nx, ny)] {
                dist[id(nx, ny)] = nd;
                heap.push((core::cmp::Reverse((nd * 1e6) as u64), nx, ny));
            }
        }
    }
    None
}

fn scratch(w: usize, h: usize) -> Vec<u64> {
    vec![0; route_scratch_words(w, h)]
}

/// Asserts the path runs from `a` to `b`, every leg is clear, and returns its length.
fn check_path(cs: &BitPlane, path: &RoutePath, a: Point, b: Point, len: f32) -> f32 {
    assert!(path.len() >= 2);
    assert_eq!(path[0], a);
    assert_eq!(*path.last().unwrap(), b);
    for leg in path.windows(2) {
        assert!(cs.segment_clear(leg[0], leg[1]), "leg {:?} -> {:?} not clear", leg[0], leg[1]);
    }
    let total: f32 = path.windows(2).map(|l| l[0].dist(l[1])).sum();
    assert!((total - len).abs() < 1e-3 * total.max(1.0), "len {len} vs polyline {total}");
    total
}

fn c(x: i32, y: i32) -> Point {
    Point::pixel_centre(x as usize, y as usize)
}

#[test]
fn sizes() {
    assert_eq!(route_cell_size(640, 640), 4);
    // the search's words, the kept links (a u16 and a byte a cell), the kept routes (a ring of a
    // sixteenth as many points as cells, 256 to 4096, and a 3-word slot per 4 points), then
    // the router's own path (ROUTE_PATH_WORDS = 256)
    assert_eq!(route_scratch_words(640, 640), 3056 + 9600 + 2800 + ROUTE_PATH_WORDS);
    assert_eq!(route_cell_size(4000, 4000), 8);
    assert_eq!(route_scratch_words(4000, 4000), 27_599 + 93_750 + 7168 + ROUTE_PATH_WORDS);
    assert_eq!(route_scratch_words(800, 400), 2_530 + 7500 + 2186 + ROUTE_PATH_WORDS);
    assert_eq!(route_scratch_words(120, 222), 1_385 + 630 + 448 + ROUTE_PATH_WORDS);
    assert!(route_scratch_words(4000, 4000) * 8 <= 1024 * 1024);
    assert_eq!(route_scratch_words_lean(640, 640), 3056 + ROUTE_PATH_WORDS);
    assert_eq!(route_cell_size(100, 100), 4);
    assert_eq!(route_cell_size(300, 300), 4);
    // 16 px cells keep no links
    assert_eq!(route_cell_size(8000, 8000), 16);
    assert!(route_scratch_words(8000, 8000) * 8 <= 320 * 1024);
}

#[test]
fn straight_line_when_clear() {
    let m = Map::open(640, 640);
    let cs = m.plane();
    let mut s = scratch(640, 640);
    let mut r = Router::new(640, 640, &mut s).unwrap();
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let (a, b) = (Point::new(10.2, 20.7), Point::new(600.1, 500.9));
    let len = r.route(&cs, a, b, &mut path).unwrap();
    assert_eq!(path.len(), 2);
    assert!((len - a.dist(b)).abs() < 1e-4);
    assert_eq!(r.distance(&cs, a, b).unwrap(), len);
}

#[test]
fn around_a_box() {
    let mut m = Map::open(640, 640);
    m.fill(200, 250, 440, 390, false);
    let cs = m.plane();
    let mut s = scratch(640, 640);
    let mut r = Router::new(640, 640, &mut s).unwrap();
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let (a, b) = (c(100, 320), c(540, 320));
    let len = r.route(&cs, a, b, &mut path).unwrap();
    let len = check_path(&cs, &path, a, b, len);
    // Continuous optimum: around the bottom corners (200, 390), (440, 390) (b is 0.5 px
    // nearer the bottom edge); half-pixel sampling may cut a corner by a fraction of a pixel.
    let top = a.dist(Point::new(200.0, 250.0)) + 240.0 + Point::new(440.0, 250.0).dist(b);
    let opt = a.dist(Point::new(200.0, 390.0)) + 240.0 + Point::new(440.0, 390.0).dist(b);
    assert!(opt < top);
    assert!(len >= opt - 1.0 && len <= opt + 1.0, "len {len}, optimum {opt}, {path:?}");
    let reference = dijkstra(&cs, (100, 320), (540, 320)).unwrap();
    assert!(len <= reference, "len {len}, 8-connected reference {reference}");
    assert!(path.len() <= 6, "route should hug the corners: {path:?}");
    assert_eq!(r.distance(&cs, a, b).unwrap(), len);
    // Reverse direction: same quality.
    let back = r.route(&cs, b, a, &mut path).unwrap();
    assert!((back - len).abs() < 1.0);
}

/// Two rooms joined by corridors 1 and 2 px wide at awkward slopes.
#[test]
fn narrow_corridors() {
    for width in [1, 2] {
        let mut m = Map::closed(640, 640);
        m.fill(20, 20, 200, 200, true);
        m.fill(440, 440, 620, 620, true);
        // Digital line from (199, 150) to (440, 480), `width` px thick (vertical thickness).
        let (x0, y0, x1, y1) = (199.0f32, 150.0f32, 441.0f32, 480.0f32);
        let n = 2000;
        for i in 0..=n {
            let t = i as f32 / n as f32;
            let x = (x0 + (x1 - x0) * t) as i32;
            let y = (y0 + (y1 - y0) * t) as i32;
            for k in 0..width {
                m.set(x, y + k, true);
            }
        }
        let cs = m.plane();
        let mut s = scratch(640, 640);
        let mut r = Router::new(640, 640, &mut s).unwrap();
        let mut buf = [Point::default(); MAX_ROUTE_POINTS];
        let mut path = RoutePath::new(&mut buf);
        let (a, b) = (c(50, 60), c(600, 560));
        let len = r.route(&cs, a, b, &mut path).unwrap_or_else(|e| panic!("width {width}: {e}"));
        let len = check_path(&cs, &path, a, b, len);
        let reference = dijkstra(&cs, (50, 60), (600, 560)).unwrap();
        assert!(len <= reference + 0.01, "width {width}: {len} vs {reference}");
        assert!(len >= reference / 1.0824 - 1.0, "width {width}: {len} vs {reference}");
    }
}

#[test]
fn unreachable_and_blocked() {
    let mut m = Map::open(640, 640);
    m.fill(300, 0, 304, 640, false);
    let cs = m.plane();
    let mut s = scratch(640, 640);
    let mut r = Router::new(640, 640, &mut s).unwrap();
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    assert_eq!(r.route(&cs, c(10, 10), c(600, 600), &mut path), Err(RouteError::Unreachable));
    assert!(path.is_empty());
    assert_eq!(r.distance(&cs, c(10, 10), c(600, 600)), Err(RouteError::Unreachable));
    assert_eq!(r.route(&cs, c(301, 10), c(600, 600), &mut path), Err(RouteError::EndpointBlocked));
    assert_eq!(
        r.route(&cs, Point::new(-3.0, 5.0), c(600, 600), &mut path),
        Err(RouteError::EndpointBlocked)
    );
    assert_eq!(
        r.route(&cs, Point::new(f32::NAN, 5.0), c(600, 600), &mut path),
        Err(RouteError::EndpointBlocked)
    );
    // Still usable after errors.
    assert!(r.route(&cs, c(10, 10), c(200, 600), &mut path).is_ok());
}

/// A serpentine of `walls` walls 2 px thick, 2 px apart, gaps alternately at the top and the
/// bottom: every wall costs two bends.
fn serpentine(walls: i32) -> Map {
    let (w, h) = (640, 120);
    let mut m = Map::open(w, h);
    for k in 0..walls {
        let x = 10 + 4 * k;
        if k % 2 == 0 {
            m.fill(x, 3, x + 2, h as i32, false);
        } else {
            m.fill(x, 0, x + 2, h as i32 - 3, false);
        }
    }
    m
}

#[test]
fn serpentine_many_bends_and_too_many_points() {
    let mut s = scratch(640, 120);
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let m = serpentine(60);
    let cs = m.plane();
    let mut r = Router::new(640, 120, &mut s).unwrap();
    let (a, b) = (c(2, 60), c(600, 60));
    let len = r.route(&cs, a, b, &mut path).unwrap();
    let len = check_path(&cs, &path, a, b, len);
    let reference = dijkstra(&cs, (2, 60), (600, 60)).unwrap();
    assert!(len <= reference && len >= reference / 1.0824 - 1.0, "{len} vs {reference}");
    assert!(path.len() >= 2 * 60, "{} points for 60 walls", path.len());
    // 150 walls need about 300 bends: more than a route holds.
    let m = serpentine(150);
    let cs = m.plane();
    let mut r = Router::new(640, 120, &mut s).unwrap();
    let res = r.route(&cs, a, Point::new(630.5, 60.5), &mut path);
    assert!(
        matches!(res, Err(RouteError::Capacity(e)) if e.buffer == Buffer::RoutePoints),
        "{res:?}"
    );
    assert!(path.is_empty() || path.len() <= MAX_ROUTE_POINTS);
}

/// The open list is bounded: with the heap capped at 64 entries, a search that needs more
/// stops with `SearchBudgetExceeded` (after compactions), and small searches still succeed.
#[test]
fn search_budget_is_bounded() {
    let (w, h) = (640, 640);
    let mut m = Map::open(w, h);
    m.fill(300, 0, 304, 630, false); // a wall with a far gap: the search floods first
    let cs = m.plane();
    let mut s = scratch(w, h);
    let mut r = Router::new(w, h, &mut s).unwrap();
    r.heap_limit = 64;
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let res = r.route(&cs, c(290, 5), c(320, 5), &mut path);
    assert!(
        matches!(res, Err(RouteError::Capacity(e)) if e.buffer == Buffer::RouteSearch),
        "{res:?}"
    );
    assert!(path.is_empty());
    assert!(r.stats().peak_open <= 64);
    // A short detour fits in 64 entries.
    m.fill(100, 100, 104, 140, false);
    let cs = m.plane();
    let mut r = Router::new(w, h, &mut s).unwrap();
    r.heap_limit = 64;
    let len = r.route(&cs, c(95, 120), c(110, 120), &mut path).unwrap();
    check_path(&cs, &path, c(95, 120), c(110, 120), len);
}

/// A 1 px corridor whose cells' nearest-to-centre pixels are isolated islands: the 4 px grid
/// cannot use it (Unreachable with the default scratch); with scratch for finer cells the
/// router retries at 2 px and routes.
#[test]
fn finer_retry_when_the_coarse_grid_fails() {
    let (w, h) = (400, 400);
    let mut m = Map::closed(w, h);
    m.fill(10, 40, 301, 41, true); // corridor along row 40 ...
    m.fill(300, 40, 301, 300, true); // ... then down column 300
    for x in (8..300).step_by(4) {
        m.set(x + 2, 42, true); // islands at the centres of the corridor's cells
    }
    for y in (40..300).step_by(4) {
        m.set(302, y + 2, true);
    }
    let cs = m.plane();
    let (a, b) = (c(10, 40), c(300, 290));
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let mut s = scratch(w, h);
    let mut r = Router::new(w, h, &mut s).unwrap();
    assert_eq!(r.route(&cs, a, b, &mut path), Err(RouteError::Unreachable));
    let mut big = vec![0u64; route_scratch_words_for_cell(w, h, 2)];
    let mut r = Router::new(w, h, &mut big).unwrap();
    let len = r.route(&cs, a, b, &mut path).unwrap();
    assert_eq!(r.stats().searches, 2);
    let len = check_path(&cs, &path, a, b, len);
    assert!((len - (290.0 + 250.0)).abs() < 1.0, "{len}");
}

/// The same corridor, short: with the default scratch `route` finds no route (the map's grid at
/// 2 px would not fit), `route_toward_here` retries with 1 px cells in a window around the
/// endpoints and reaches `b`.
#[test]
fn finer_retry_in_a_window_around_the_endpoints() {
    let (w, h) = (400, 400);
    let mut m = Map::closed(w, h);
    m.fill(10, 40, 71, 41, true); // corridor along row 40 ...
    m.fill(70, 40, 71, 71, true); // ... then down column 70
    for x in (8..70).step_by(4) {
        m.set(x + 2, 42, true);
    }
    for y in (40..70).step_by(4) {
        m.set(72, y + 2, true);
    }
    let cs = m.plane();
    let (a, b) = (c(10, 40), c(70, 70));
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let mut s = scratch(w, h);
    let mut r = Router::new(w, h, &mut s).unwrap();
    // the window's grid fits what the first search uses; the map's at 2 px does not
    assert!(r.scratch.len() < search_words(w, h, 2));
    let window = r.window(1, a, b).expect("a window");
    assert!(window != r.map_area() && window.x0 <= 10 && window.x1 > 70 && window.y1 > 70);
    assert_eq!(r.route(&cs, a, b, &mut path), Err(RouteError::Unreachable));
    let (len, pts) = r.route_toward_here(&cs, a, b).unwrap();
    path.clear();
    for &p in pts {
        path.push(p).unwrap();
    }
    let len = check_path(&cs, &path, a, b, len);
    assert!((len - 90.0).abs() < 1.0, "{len}");
    // a target beyond a wall: the spur goes as near as the corridor's end
    m.fill(70, 71, 71, 72, false);
    m.set(70, 75, true);
    let cs = m.plane();
    let target = c(70, 75);
    let (_, pts) = r.route_toward_here(&cs, a, target).unwrap();
    assert_eq!(*pts.last().unwrap(), c(70, 70));
}

/// A space whose pixel `hole` is not a c-space pixel although the points in it are clear (its
/// centre's disc touches an obstacle, a point beside the centre's does not).
struct Hole<'a> {
    p: BitPlane<'a>,
    hole: (i32, i32),
}
impl Clearance for Hole<'_> {
    fn width(&self) -> usize {
        self.p.width()
    }
    fn height(&self) -> usize {
        self.p.height()
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        (x, y) != self.hole && self.p.get(x, y)
    }
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        self.p.segment_clear(a, b)
    }
    fn point_clear(&self, p: Point) -> bool {
        self.p.point_clear(p)
    }
    fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
        self.p.box_clear(x0, y0, x1, y1)
    }
}

/// An endpoint that is clear in a pixel that is not a c-space pixel routes from a neighbouring
/// c-space pixel's centre (the step to it clear), both ways; one that is not clear is refused.
#[test]
fn endpoint_clear_off_the_cspace_pixels() {
    let (w, h) = (120, 120);
    let mut m = Map::open(w, h);
    m.fill(30, 0, 32, 100, false); // a wall to go around
    let cs = Hole { p: m.plane(), hole: (10, 50) };
    let a = Point::new(10.3, 50.8);
    let b = c(60, 50);
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let mut s = scratch(w, h);
    let mut r = Router::new(w, h, &mut s).unwrap();
    for (p, q) in [(a, b), (b, a)] {
        let len = r.route(&cs, p, q, &mut path).unwrap();
        let total = check_path(&cs.p, &path, p, q, len);
        assert!(total > p.dist(q), "{total}");
        assert_eq!(r.distance(&cs, p, q), Ok(len));
    }
    m.set(11, 50, false);
    let cs = Hole { p: m.plane(), hole: (10, 50) };
    assert_eq!(
        r.route(&cs, Point::new(11.5, 50.5), b, &mut path),
        Err(RouteError::EndpointBlocked)
    );
}

#[test]
fn scratch_too_small() {
    // the lean size is the least (the full one keeps links and routes besides)
    let mut s = vec![0u64; route_scratch_words_lean(640, 640) - 1];
    let e = Router::new(640, 640, &mut s).expect_err("too small");
    assert_eq!((e.buffer, e.capacity), (Buffer::Router, s.len()));
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: i32) -> i32 {
        (self.next() % n as u64) as i32
    }
}

fn random_map(rng: &mut Rng, w: usize, h: usize, boxes: usize) -> Map {
    let mut m = Map::open(w, h);
    for _ in 0..boxes {
        let x = rng.below(w as i32);
        let y = rng.below(h as i32);
        let bw = 3 + rng.below(80);
        let bh = 3 + rng.below(80);
        m.fill(x, y, x + bw, y + bh, false);
    }
    m
}

fn random_free(rng: &mut Rng, cs: &BitPlane) -> (i32, i32) {
    loop {
        let x = rng.below(cs.width() as i32);
        let y = rng.below(cs.height() as i32);
        if cs.get(x, y) {
            return (x, y);
        }
    }
}

/// The pixel walk of a bare plane never accepts a segment that touches a blocked pixel.
#[test]
fn pixel_walk_is_conservative() {
    let mut rng = Rng(77);
    let m = random_map(&mut rng, 200, 200, 10);
    let cs = m.plane();
    let mut accepted = 0;
    for i in 0..20000 {
        let f = |rng: &mut Rng| rng.below(200 * 64) as f32 / 64.0;
        let a = Point::new(f(&mut rng), f(&mut rng));
        let b = if i % 3 == 0 {
            // short, often axis-aligned or diagonal, through pixel corners
            let d = (rng.below(9) - 4, rng.below(9) - 4);
            Point::new(libm::floorf(a.x) + d.0 as f32, libm::floorf(a.y) + d.1 as f32)
        } else {
            Point::new(f(&mut rng), f(&mut rng))
        };
        if cs.segment_clear(a, b) {
            accepted += 1;
            // brute force: dense sampling never meets a blocked pixel
            for k in 0..=4000 {
                let (x, y) = a.lerp(b, k as f32 / 4000.0).pixel();
                assert!(cs.get(x, y), "{a:?} -> {b:?} touches blocked ({x}, {y})");
            }
        }
    }
    assert!(accepted > 1000, "{accepted}");
}

#[test]
fn random_maps_against_reference() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (w, h) = (320, 320);
    let mut routed = 0;
    for _ in 0..6 {
        let m = random_map(&mut rng, w, h, 40);
        let cs = m.plane();
        let mut s = scratch(w, h);
        let mut r = Router::new(w, h, &mut s).unwrap();
        let mut buf = [Point::default(); MAX_ROUTE_POINTS];
        let mut path = RoutePath::new(&mut buf);
        for _ in 0..15 {
            let (pa, pb) = (random_free(&mut rng, &cs), random_free(&mut rng, &cs));
            let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
            let reference = dijkstra(&cs, pa, pb);
            match (r.route(&cs, a, b, &mut path), reference) {
                (Ok(len), Some(refl)) => {
                    let len = check_path(&cs, &path, a, b, len);
                    assert!(len <= refl + 0.01, "{len} vs {refl}");
                    assert!(len >= refl / 1.0824 - 1.0, "{len} vs {refl}");
                    routed += 1;
                }
                (Err(RouteError::Unreachable), None) => {}
                (got, want) => panic!("{pa:?} -> {pb:?}: got {got:?}, reference {want:?}"),
            }
        }
    }
    assert!(routed > 50);
}

/// CPU time of this thread (ns), robust to other processes sharing the cores.
pub(crate) fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
    s.split_whitespace().next().unwrap().parse().unwrap()
}

/// Timing on 640 x 640 random maps (run with `--release --ignored --nocapture`): pairs
/// anywhere on the map, and local pairs (at most 120 px apart, like links between
/// neighbouring segments); only pairs whose straight segment is blocked are counted.
#[test]
#[ignore]
fn timing_640() {
    let (w, h) = (640, 640);
    for max_d in [f32::INFINITY, 120.0] {
        let mut rng = Rng(12345);
        let mut total = std::time::Duration::ZERO;
        let mut worst = std::time::Duration::ZERO;
        let (mut n, mut fails, mut expanded, mut peak) = (0u32, 0, 0u64, 0);
        for _ in 0..5 {
            let m = random_map(&mut rng, w, h, 60);
            let cs = m.plane();
            let mut s = scratch(w, h);
            let mut r = Router::new(w, h, &mut s).unwrap();
            let mut buf = [Point::default(); MAX_ROUTE_POINTS];
            let mut path = RoutePath::new(&mut buf);
            let mut k = 0;
            while k < 200 {
                let (pa, pb) = (random_free(&mut rng, &cs), random_free(&mut rng, &cs));
                let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
                if a.dist(b) > max_d || cs.segment_clear(a, b) {
                    continue;
                }
                k += 1;
                let t = cpu_ns();
                let res = r.route(&cs, a, b, &mut path);
                let dt = std::time::Duration::from_nanos(cpu_ns() - t);
                total += dt;
                worst = worst.max(dt);
                n += 1;
                expanded += u64::from(r.stats().expanded);
                peak = peak.max(r.stats().peak_open);
                if res.is_err() {
                    fails += 1;
                }
            }
        }
        std::println!(
            "640x640 pairs <= {max_d} px: {n} blocked-line routes, mean {:?}, worst {:?}, \
             mean expanded {}, peak open {peak}, {fails} unreachable",
            total / n,
            worst,
            expanded / u64::from(n)
        );
    }
}

struct Counting<'a> {
    p: BitPlane<'a>,
    free: core::cell::Cell<u64>,
    clear: core::cell::Cell<u64>,
    samples: core::cell::Cell<u64>,
}
impl Clearance for Counting<'_> {
    fn width(&self) -> usize {
        self.p.width()
    }
    fn height(&self) -> usize {
        self.p.height()
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.free.set(self.free.get() + 1);
        self.p.get(x, y)
    }
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        self.clear.set(self.clear.get() + 1);
        self.samples.set(self.samples.get() + (a.dist(b) * 2.0) as u64 + 2);
        self.p.segment_clear(a, b)
    }
    fn point_clear(&self, p: Point) -> bool {
        self.p.point_clear(p)
    }
    fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
        self.p.box_clear(x0, y0, x1, y1)
    }
}

#[test]
#[ignore]
fn diag_640() {
    let mut rng = Rng(12345);
    let (w, h) = (640, 640);
    let m = random_map(&mut rng, w, h, 60);
    let cs = Counting { p: m.plane(), free: 0.into(), clear: 0.into(), samples: 0.into() };
    let mut s = scratch(w, h);
    let mut r = Router::new(w, h, &mut s).unwrap();
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let mut k = 0;
    while k < 20 {
        let (pa, pb) = (random_free(&mut rng, &cs.p), random_free(&mut rng, &cs.p));
        let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
        if cs.p.segment_clear(a, b) {
            continue;
        }
        k += 1;
        cs.free.set(0);
        cs.clear.set(0);
        cs.samples.set(0);
        let t = std::time::Instant::now();
        let res = r.route(&cs, a, b, &mut path);
        std::println!(
            "{:?} {:?} {:?} free {} clear {} samples {} pts {} dist {}",
            t.elapsed(),
            res,
            r.stats(),
            cs.free.get(),
            cs.clear.get(),
            cs.samples.get(),
            path.len(),
            a.dist(b)
        );
    }
}

/// One route `a`-`b` as its length's bits and points' bits.
fn route_bits<C: Clearance>(r: &mut Router, cs: &C, a: Point, b: Point) -> Option<(u32, Vec<u64>)> {
    let mut buf = [Point::default(); MAX_ROUTE_POINTS];
    let mut path = RoutePath::new(&mut buf);
    let len = r.route(cs, a, b, &mut path).ok()?;
    let pts = path.iter().map(|p| (u64::from(p.x.to_bits()) << 32) | u64::from(p.y.to_bits()));
    Some((len.to_bits(), pts.collect()))
}

/// The links and routes a router keeps for a space change no route: a router that routed many
/// pairs before (each twice, and in a second space between) routes every pair bit for bit as a
/// new router does, and the second time without a search.
#[test]
fn kept_links_and_routes_change_nothing() {
    use crate::grid::cspace::testing::{region_space, Storage};
    let mut rng = Rng(0x51_7CC1_B727_220A);
    let (w, h) = (320, 320);
    let maps = [random_map(&mut rng, w, h, 40), random_map(&mut rng, w, h, 60)];
    let planes = [maps[0].plane(), maps[1].plane()];
    let mut stores = [Storage::new(&planes[0]), Storage::new(&planes[1])];
    let [s0, s1] = &mut stores;
    let spaces = [region_space(s0, planes[0]), region_space(s1, planes[1])];
    let mut pairs = Vec::new();
    for k in 0..60 {
        let cs = &planes[k % 2];
        let (pa, pb) = (random_free(&mut rng, cs), random_free(&mut rng, cs));
        pairs.push((k % 2, c(pa.0, pa.1), c(pb.0, pb.1)));
    }
    let mut kept = scratch(w, h);
    let mut shared = Router::new(w, h, &mut kept).unwrap();
    let (mut searched, mut again) = (0, 0);
    for &(m, a, b) in &pairs {
        let mut fresh_words = scratch(w, h);
        let mut fresh = Router::new(w, h, &mut fresh_words).unwrap();
        let want = route_bits(&mut fresh, &spaces[m], a, b);
        assert_eq!(route_bits(&mut shared, &spaces[m], a, b), want, "{a:?} -> {b:?}");
        if shared.stats().searches > 0 && want.is_some() {
            searched += 1;
            // the same pair again: the kept route
            assert_eq!(route_bits(&mut shared, &spaces[m], a, b), want);
            if shared.stats().searches == 0 {
                again += 1;
            }
        }
        // and the other space in between (the kept answers are dropped, not reused)
        let other = &spaces[1 - m];
        let mut fresh_words = scratch(w, h);
        let mut fresh = Router::new(w, h, &mut fresh_words).unwrap();
        assert_eq!(route_bits(&mut shared, other, a, b), route_bits(&mut fresh, other, a, b));
    }
    assert!(searched >= 10, "{searched}");
    assert_eq!(again, searched);
}
