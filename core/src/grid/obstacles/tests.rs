//! Tests of the obstacle runs and the exact clearance tests, against sampled brute force.

extern crate std;
use super::*;
use crate::grid::bitplane::{plane_words, BitPlaneMut};
use std::vec;
use std::vec::Vec;

/// A map from a predicate (true = free).
pub(super) fn map(w: usize, h: usize, mut free: impl FnMut(i32, i32) -> bool) -> Vec<u64> {
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            p.set(x, y, free(x, y));
        }
    }
    words
}

/// Brute force: exact distance from `p` to every obstacle square and to the outside.
pub(super) fn brute_clearance(plane: &BitPlane, p: (f64, f64)) -> f64 {
    let (w, h) = (plane.width() as f64, plane.height() as f64);
    let mut best = p.0.min(p.1).min(w - p.0).min(h - p.1).max(0.0);
    for y in 0..plane.height() as i32 {
        for x in 0..plane.width() as i32 {
            if !plane.get(x, y) {
                let d = point_rect_dist2(p, (x as f64, y as f64, x as f64 + 1.0, y as f64 + 1.0));
                best = best.min(libm::sqrt(d));
            }
        }
    }
    best
}

pub(super) struct Rng(pub(super) u64);
impl Rng {
    pub(super) fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub(super) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub(super) fn clutter(w: usize, h: usize, seed: u64) -> Vec<u64> {
    let mut rng = Rng(seed);
    let blocks: Vec<(i32, i32, i32, i32)> = (0..12)
        .map(|_| {
            let x = (rng.next() % w as u64) as i32;
            let y = (rng.next() % h as u64) as i32;
            (x, y, x + 1 + (rng.next() % 9) as i32, y + 1 + (rng.next() % 9) as i32)
        })
        .collect();
    map(w, h, |x, y| !blocks.iter().any(|b| x >= b.0 && x < b.2 && y >= b.1 && y < b.3))
}

pub(super) fn build<'a>(
    plane: &BitPlane,
    idx: &'a mut Vec<u32>,
    runs: &'a mut Vec<Run>,
) -> Obstacles<'a> {
    idx.resize(obstacle_index_words(plane.width(), plane.height()), 0);
    runs.resize(count_obstacle_runs(plane), Run::default());
    Obstacles::build(plane, idx, runs).unwrap()
}

#[test]
fn runs_are_counted_and_capacity_is_checked() {
    let words = map(70, 3, |x, y| !(x == 0 || (y == 1 && (10..20).contains(&x)) || x >= 64));
    let p = BitPlane::new(70, 3, &words).unwrap();
    assert_eq!(count_obstacle_runs(&p), 3 * 2 + 1);
    let mut idx = vec![0u32; obstacle_index_words(70, 3)];
    let mut runs = vec![Run::default(); 6];
    assert_eq!(
        Obstacles::build(&p, &mut idx, &mut runs).unwrap_err(),
        CapacityError { buffer: Buffer::ObstacleRuns, needed: 7, capacity: 6 }
    );
    let mut runs = vec![Run::default(); 7];
    let o = Obstacles::build(&p, &mut idx, &mut runs).unwrap();
    let row1: Vec<(f64, f64)> = o.row_runs(1, 0.0, 100.0).collect();
    assert_eq!(row1, vec![(0.0, 1.0), (10.0, 20.0), (64.0, 70.0)]);
    let mid: Vec<(f64, f64)> = o.row_runs(1, 19.5, 30.0).collect();
    assert_eq!(mid, vec![(10.0, 20.0)]);
}

#[test]
fn segment_test_matches_sampled_brute_force() {
    let (w, h) = (60usize, 45usize);
    for seed in 1..6u64 {
        let words = clutter(w, h, seed * 7919);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs) = (Vec::new(), Vec::new());
        let o = build(&plane, &mut idx, &mut runs);
        let mut rng = Rng(seed);
        for _ in 0..300 {
            let a = Point::new((rng.unit() * w as f64) as f32, (rng.unit() * h as f64) as f32);
            let b = Point::new((rng.unit() * w as f64) as f32, (rng.unit() * h as f64) as f32);
            let r = 1.0 + rng.unit() as f32 * 6.0;
            // brute force on 2000 samples plus the exact least distance
            let exact = o.segment_clearance(a, b, 1e9);
            let mut sampled = f64::INFINITY;
            for i in 0..=2000 {
                let t = i as f64 / 2000.0;
                let p = (
                    f64::from(a.x) + (f64::from(b.x) - f64::from(a.x)) * t,
                    f64::from(a.y) + (f64::from(b.y) - f64::from(a.y)) * t,
                );
                sampled = sampled.min(brute_clearance(&plane, p));
            }
            // the exact minimum is never above a sample, and samples 1/2000 apart on a
            // 1-Lipschitz function are at most half a step above it
            let step = f64::from(a.dist(b)) / 2000.0;
            assert!(f64::from(exact) <= sampled + 1e-5, "{a:?} {b:?}: {exact} > {sampled}");
            assert!(f64::from(exact) >= sampled - step * 0.5 - 1e-5, "{a:?} {b:?}");
            let clear = o.segment_clear(a, b, r);
            assert_eq!(clear, f64::from(exact) >= f64::from(r), "{a:?} {b:?} r {r}: {exact}");
        }
    }
}

#[test]
fn the_far_test_never_changes_an_answer() {
    // segment_clear (with FarTest) against the exact distance alone, on random segments
    // and on segments that touch: lanes and diagonals at exactly r from the squares
    let (w, h) = (60usize, 45usize);
    for seed in 1..6u64 {
        let words = clutter(w, h, seed * 104_729);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs) = (Vec::new(), Vec::new());
        let o = build(&plane, &mut idx, &mut runs);
        let exact = |a: Point, b: Point, r: f32| {
            let (fa, fb, r) = (f64p(a), f64p(b), f64::from(r));
            o.inside_border(fa, r)
                && o.inside_border(fb, r)
                && o.for_each_run_near(fa, fb, r, |x0, y0, x1, y1| {
                    segment_rect_dist2(fa, fb, (x0, y0, x1, y1)) >= r * r
                })
        };
        let mut rng = Rng(seed);
        for i in 0..2000 {
            let r = (1 + rng.next() % 6) as f32 + if i % 2 == 0 { 0.5 } else { 0.0 };
            let (a, b) = match i % 3 {
                // grid-aligned ends: lanes and links that touch squares exactly
                0 => {
                    let g = |rng: &mut Rng, n: usize| (rng.next() % (2 * n as u64)) as f32 * 0.5;
                    (
                        Point::new(g(&mut rng, w), g(&mut rng, h)),
                        Point::new(g(&mut rng, w), g(&mut rng, h)),
                    )
                }
                // horizontal lanes
                1 => {
                    let y = (rng.next() % (2 * h as u64)) as f32 * 0.5;
                    let x0 = (rng.next() % w as u64) as f32;
                    (Point::new(x0, y), Point::new(x0 + (rng.next() % 30) as f32 + 0.25, y))
                }
                _ => (
                    Point::new((rng.unit() * w as f64) as f32, (rng.unit() * h as f64) as f32),
                    Point::new((rng.unit() * w as f64) as f32, (rng.unit() * h as f64) as f32),
                ),
            };
            assert_eq!(o.segment_clear(a, b, r), exact(a, b, r), "{a:?} {b:?} r {r}");
        }
    }
}

#[test]
fn touching_is_allowed_and_the_border_counts() {
    // a room 40 x 30, one obstacle pixel at (20, 15)
    let words = map(40, 30, |x, y| !(x == 20 && y == 15));
    let plane = BitPlane::new(40, 30, &words).unwrap();
    let (mut idx, mut runs) = (Vec::new(), Vec::new());
    let o = build(&plane, &mut idx, &mut runs);
    // 5 px right of the obstacle square's right edge
    assert!(o.point_clear(Point::new(26.0, 15.5), 5.0));
    assert!(!o.point_clear(Point::new(25.999, 15.5), 5.0));
    // the map border: x = 5 is exactly 5 from the outside
    assert!(o.point_clear(Point::new(5.0, 5.0), 5.0));
    assert!(!o.point_clear(Point::new(4.99, 5.0), 5.0));
    assert!(!o.point_clear(Point::new(35.01, 5.0), 5.0));
    // a lane along y = 10.0 passes 5 px above the square's top edge at y = 15
    assert!(o.segment_clear(Point::new(5.0, 10.0), Point::new(35.0, 10.0), 5.0));
    assert!(!o.segment_clear(Point::new(5.0, 10.01), Point::new(35.0, 10.01), 5.0));
    // diagonal past the corner (21, 15): distance from the corner to the line
    let a = Point::new(26.0, 5.0);
    let b = Point::new(36.0, 15.0);
    let want = f64::from(o.segment_clearance(a, b, 100.0));
    let corner = libm::sqrt(point_segment_dist2((21.0, 15.0), f64p(a), f64p(b)));
    assert!((want - corner.min(4.0)).abs() < 1e-6, "{want} vs {corner}");
    assert!(o.box_clear(5.0, 5.0, 15.0, 10.0, 5.0));
    assert!(!o.box_clear(5.0, 5.0, 17.0, 12.0, 5.0));
}

#[test]
fn free_intervals_match_point_tests() {
    let (w, h) = (80usize, 50usize);
    for seed in 1..6u64 {
        let words = clutter(w, h, seed * 104_729);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs) = (Vec::new(), Vec::new());
        let o = build(&plane, &mut idx, &mut runs);
        let mut rng = Rng(seed + 11);
        for _ in 0..60 {
            let ang = rng.unit() * core::f64::consts::PI;
            let u = (libm::cos(ang), libm::sin(ang));
            let origin = (rng.unit() * w as f64, rng.unit() * h as f64);
            let r = 1.0 + rng.unit() * 5.0;
            let mut ivs: Vec<(f64, f64)> = Vec::new();
            let mut blocked = [[0.0; 2]; PIECE_INTERVALS];
            o.free_intervals(&mut blocked, origin, u, -200.0, 200.0, r, |s, e| ivs.push((s, e)));
            for pair in ivs.windows(2) {
                assert!(pair[0].1 < pair[1].0, "{ivs:?}");
            }
            // every sample agrees with the brute-force clearance (away from the interval
            // ends, where rounding decides)
            for i in 0..4000 {
                let t = -200.0 + 400.0 * i as f64 / 4000.0;
                let p = (origin.0 + u.0 * t, origin.1 + u.1 * t);
                let c = brute_clearance(&plane, p);
                let inside = ivs.iter().any(|&(s, e)| t >= s && t <= e);
                if (c - r).abs() > 1e-6 {
                    assert_eq!(inside, c > r, "t {t} clearance {c} r {r} {ivs:?}");
                }
            }
            for &(s, e) in &ivs {
                let p =
                    |t: f64| Point::new((origin.0 + u.0 * t) as f32, (origin.1 + u.1 * t) as f32);
                // the interval is clear up to the rounding of its ends to f32
                let c = o.segment_clearance(p(s + 1e-3), p(e - 1e-3), 1e9);
                assert!(e - s < 2e-3 || f64::from(c) >= r - 1e-4, "{s} {e}: {c} < {r}");
            }
        }
    }
}

/// The runs of a row overlapping `[x0, x1]` as the binary search over the row found them before
/// the block index: the first run whose end reaches `x0`, then every run starting by `x1`.
fn row_runs_by_search(o: &Obstacles, y: usize, x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let row = &o.runs[o.row_start[y] as usize..o.row_start[y + 1] as usize];
    let first = row.partition_point(|v| f64::from(v.end) < x0);
    row[first..]
        .iter()
        .map(|v| (f64::from(v.start), f64::from(v.end)))
        .take_while(|&(s, _)| s <= x1)
        .collect()
}

/// The block index finds the same runs as the binary search, for bounds on and off whole
/// columns, across block edges, outside the map and not finite.
#[test]
fn block_index_matches_the_binary_search() {
    for (w, h, seed) in [(200usize, 30usize, 3u64), (64, 20, 5), (130, 25, 11), (7, 9, 13)] {
        let mut rng = Rng(seed);
        let words = map(w, h, |_, _| !rng.next().is_multiple_of(5));
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs) = (Vec::new(), Vec::new());
        let o = build(&plane, &mut idx, &mut runs);
        let mut rng = Rng(seed + 1);
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e12, 1e12, 0.0, -0.5];
        for _ in 0..4000 {
            let pick = |rng: &mut Rng| match rng.next() % 8 {
                0 => specials[(rng.next() % specials.len() as u64) as usize],
                1 => (rng.next() % (w as u64 + 3)) as f64 - 1.0,
                2 => {
                    64.0 * (rng.next() % 4) as f64
                        + [-1.0, -1e-9, 0.0, 1e-9, 1.0][(rng.next() % 5) as usize]
                }
                _ => rng.unit() * (w as f64 + 40.0) - 20.0,
            };
            let (x0, x1) = (pick(&mut rng), pick(&mut rng));
            let y = (rng.next() % h as u64) as usize;
            let got: Vec<(f64, f64)> = o.row_runs(y, x0, x1).collect();
            assert_eq!(got, row_runs_by_search(&o, y, x0, x1), "{w}x{h} row {y} [{x0}, {x1}]");
        }
    }
}
