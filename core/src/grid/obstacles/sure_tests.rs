//! Tests of the sure pixels: their planes against their definitions by brute force, and every
//! clearance test answering the same with them as without.

extern crate std;
use super::tests::{brute_clearance, build, clutter, map, Rng};
use super::*;
use std::vec::Vec;

/// Least distance from the closed square of pixel `(x, y)` to the obstacle squares of `plane`
/// and to the outside of the map (grid squares: the gaps between their nearest sides).
fn brute_square_clearance(plane: &BitPlane, x: i32, y: i32) -> f64 {
    let (w, h) = (plane.width() as i32, plane.height() as i32);
    let mut best = f64::from(x.min(y).min(w - 1 - x).min(h - 1 - y));
    for oy in 0..h {
        for ox in 0..w {
            if !plane.get(ox, oy) {
                let gx = f64::from(((ox - x).abs() - 1).max(0));
                let gy = f64::from(((oy - y).abs() - 1).max(0));
                best = best.min(libm::sqrt(gx * gx + gy * gy));
            }
        }
    }
    best
}

/// `fast` cuts `lines` random lines of a `w` × `h` map into the same free intervals as `exact`,
/// at the lane cutting's radius (just over `r`).
pub(super) fn same_free_intervals(
    exact: &Obstacles,
    fast: &Obstacles,
    rng: &mut Rng,
    (w, h): (usize, usize),
    r: f32,
    lines: usize,
) {
    for _ in 0..lines {
        let ang = rng.unit() * core::f64::consts::PI;
        let u = (libm::cos(ang), libm::sin(ang));
        let origin = (rng.unit() * w as f64, rng.unit() * h as f64);
        let rl = f64::from(r) + 1e-3;
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let mut blocked = [[0.0; 2]; PIECE_INTERVALS];
        let b = &mut blocked;
        exact.free_intervals(b, origin, u, -150.0, 150.0, rl, |s, e| want.push((s, e)));
        fast.free_intervals(b, origin, u, -150.0, 150.0, rl, |s, e| got.push((s, e)));
        assert_eq!(got, want, "line {origin:?} {u:?}");
    }
}

/// A map with walls, a diagonal wall (a staircase), specks and blocks.
pub(super) fn rooms(w: usize, h: usize, seed: u64) -> Vec<u64> {
    let blocks = clutter(w, h, seed);
    let c = BitPlane::new(w, h, &blocks).unwrap();
    map(w, h, |x, y| {
        let wall = x < 2 || y < 2 || x >= w as i32 - 2 || y >= h as i32 - 2;
        let diagonal = (x - y - 10).abs() <= 1 && x > 30;
        c.get(x, y) && !wall && !diagonal
    })
}

pub(super) fn sure_of<'a>(plane: &BitPlane, r: f32, words: &'a mut Vec<u64>) -> SurePixels<'a> {
    words.resize(sure_words(plane.width(), plane.height()), 0);
    SurePixels::build(plane, r, words).unwrap()
}

#[test]
fn sure_pixels_keep_their_margins() {
    let (w, h) = (70usize, 52usize);
    for (seed, r) in [(3u64, 8.5f32), (5, 2.75), (7, 4.3), (9, 0.5)] {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let mut sw = Vec::new();
        let sure = sure_of(&plane, r, &mut sw);
        let (rf, m) = (f64::from(r), SURE_MARGIN_PX);
        let (mut clear, mut blocked) = (0, 0);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let square = brute_square_clearance(&plane, x, y);
                // sure clear exactly when the whole square clears r + m (no radius here puts
                // a square within rounding of it)
                assert_eq!(sure.clear.get(x, y), square >= rf + m, "clear {x},{y} r {r}");
                if sure.blocked.get(x, y) {
                    // every point of the square is within r - m: its centre within that less
                    // half the diagonal
                    let centre = brute_clearance(&plane, (f64::from(x) + 0.5, f64::from(y) + 0.5));
                    assert!(centre + core::f64::consts::FRAC_1_SQRT_2 < rf - m, "{x},{y} r {r}");
                    blocked += 1;
                }
                clear += usize::from(sure.clear.get(x, y));
            }
        }
        assert!(clear > 0 && (r < 1.0 || blocked > 0), "r {r}: {clear} clear, {blocked} blocked");
        // a coarse block is set exactly when its 8 x 8 pixels are all sure clear
        let mut full = 0;
        for by in 0..h as i32 / 8 {
            for bx in 0..w as i32 / 8 {
                let all = (0..64).all(|i| sure.clear.get(bx * 8 + i % 8, by * 8 + i / 8));
                assert_eq!(sure.coarse.get(bx, by), all, "block {bx},{by} r {r}");
                full += usize::from(all);
            }
        }
        assert!(r > 8.0 || full > 0, "r {r}: no full block");
    }
}

/// Segments of every kind a plan asks about: random, short and long, between pixel centres
/// (the region's boundary pixels among them: lane ends), axis-parallel, points.
pub(super) fn segments(w: usize, h: usize, rng: &mut Rng) -> Vec<(Point, Point)> {
    let mut out = Vec::new();
    let any =
        |rng: &mut Rng| Point::new((rng.unit() * w as f64) as f32, (rng.unit() * h as f64) as f32);
    let centre = |rng: &mut Rng| {
        Point::pixel_centre((rng.next() % w as u64) as usize, (rng.next() % h as u64) as usize)
    };
    for _ in 0..1500 {
        let a = any(rng);
        let kind = rng.next() % 6;
        let b = match kind {
            0 => any(rng),
            1 => Point::new(
                a.x + (rng.unit() * 8.0 - 4.0) as f32,
                a.y + (rng.unit() * 8.0 - 4.0) as f32,
            ),
            2 => Point::new(a.x + (rng.unit() * 60.0 - 30.0) as f32, a.y),
            3 => Point::new(a.x, a.y + (rng.unit() * 60.0 - 30.0) as f32),
            4 => a,
            _ => {
                let (p, q) = (centre(rng), centre(rng));
                out.push((p, Point::new(p.x + 3.0, p.y + 1.0)));
                q
            }
        };
        out.push((a, b));
    }
    out
}

/// `segment_clear`, `point_clear`, `box_clear` and `free_intervals` give the same answers with
/// the sure pixels as the exact tests alone, bit for bit, at the sure pixels' radius and at the
/// lane cutting's (a thousandth more), on segments that touch the clearance boundary.
#[test]
fn sure_pixels_change_no_answer() {
    let (w, h) = (90usize, 64usize);
    for (seed, r) in [(11u64, 8.5f32), (13, 3.5), (17, 6.05)] {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs, mut sw) = (Vec::new(), Vec::new(), Vec::new());
        let exact = build(&plane, &mut idx, &mut runs);
        let fast = exact.with_sure(sure_of(&plane, r, &mut sw));
        let mut rng = Rng(seed);
        let (mut clear, mut blocked) = (0, 0);
        for (a, b) in segments(w, h, &mut rng) {
            assert_eq!(fast.segment_clear(a, b, r), exact.segment_clear(a, b, r), "{a:?} {b:?}");
            assert_eq!(fast.point_clear(a, r), exact.point_clear(a, r), "{a:?}");
            let (x0, x1) = (a.x.min(b.x), a.x.max(b.x));
            let (y0, y1) = (a.y.min(b.y), a.y.max(b.y));
            let bx = (x0, y0, x0.max(x1.min(x0 + 9.0)), y0.max(y1.min(y0 + 9.0)));
            assert_eq!(
                fast.box_clear(bx.0, bx.1, bx.2, bx.3, r),
                exact.box_clear(bx.0, bx.1, bx.2, bx.3, r),
                "{bx:?}"
            );
            let c = exact.segment_clear(a, b, r);
            clear += usize::from(c);
            blocked += usize::from(!c);
        }
        // (the segments touching the boundary: the next test)
        assert!(clear > 100 && blocked > 100, "r {r}: {clear} clear, {blocked} blocked");
        // lanes: free intervals along random lines, at the lane cutting's radius
        same_free_intervals(&exact, &fast, &mut rng, (w, h), r, 300);
    }
}

/// Segments that touch the clearance boundary exactly (within the f32 rounding of their ends):
/// lanes along walls at `r` and chords of the clearance band, checked with and without the sure
/// pixels.
#[test]
fn sure_pixels_agree_on_touching_segments() {
    let (w, h) = (80usize, 60usize);
    let words = rooms(w, h, 23);
    let plane = BitPlane::new(w, h, &words).unwrap();
    let r = 8.5f32;
    let (mut idx, mut runs, mut sw) = (Vec::new(), Vec::new(), Vec::new());
    let exact = build(&plane, &mut idx, &mut runs);
    let fast = exact.with_sure(sure_of(&plane, r, &mut sw));
    let mut rng = Rng(29);
    let mut n = 0;
    for _ in 0..3000 {
        // a point, moved along a random direction until it is at r (bisection on the exact
        // clearance), then a segment from there in a random direction
        let p = (rng.unit() * w as f64, rng.unit() * h as f64);
        let ang = rng.unit() * core::f64::consts::TAU;
        let u = (libm::cos(ang), libm::sin(ang));
        let at = |t: f64| Point::new((p.0 + u.0 * t) as f32, (p.1 + u.1 * t) as f32);
        let cl = |t: f64| f64::from(exact.segment_clearance(at(t), at(t), 1e9));
        let (mut lo, mut hi) = (0.0f64, 30.0f64);
        if (cl(lo) >= f64::from(r)) == (cl(hi) >= f64::from(r)) {
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (cl(mid) >= f64::from(r)) == (cl(lo) >= f64::from(r)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let a = at(lo);
        let ang = rng.unit() * core::f64::consts::TAU;
        let len = rng.unit() * 40.0;
        let b =
            Point::new(a.x + (libm::cos(ang) * len) as f32, a.y + (libm::sin(ang) * len) as f32);
        for (p, q) in [(a, b), (a, a), (b, a)] {
            assert_eq!(fast.segment_clear(p, q, r), exact.segment_clear(p, q, r), "{p:?} {q:?}");
        }
        n += 1;
    }
    assert!(n > 500, "{n} touching segments");
}
