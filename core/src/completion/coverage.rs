//! What a path covers, and what is left to cover.
//!
//! A free pixel is *covered* when its centre lies within `w/2` of the path; it is *coverable*
//! when its centre lies within `w/2` of some pixel centre of the c-space region being covered
//! (no disc position can reach the others), except what only the cusps of the clearance
//! boundary along oblique walls reach ([`coverable_in_place`]). Coverage = covered coverable /
//! coverable.
//!
//! The covered set of a straight leg is a capsule, convex, so each pixel row meets it in one
//! interval: rasterising costs a few word writes per row, never a per-pixel distance.

use crate::geometry::Point;
use crate::grid::bitplane::{words_per_row, BitPlane, BitPlaneMut, Pixels};
use crate::grid::morph::{dilated_row, dilated_row_or, last_word_mask, set_run, Disc};

/// The ripple of the clearance boundary along a 45 degree staircase of pixel squares, at
/// clearance radius `r`: `r - sqrt(r^2 - 1/2)` (0.029 px for a 17 px robot, 0.2 mm at
/// 7.65 mm/px).
///
/// Why it matters: a wall that is not axis-aligned is a staircase of pixel squares, and the
/// body-clear positions beside it are bounded by circular arcs around the staircase's corners,
/// which meet in cusps pointing at the wall, this far beyond the arcs' closest points. Pixel
/// centres in those cusps are body-clear, yet a straight pass along the wall cannot enter them:
/// only a zig-zag of a few hundredths of a pixel at every pixel step (or a spur to each cusp)
/// does. [`coverable_in_place`] does not count what only the cusps reach.
pub fn staircase_ripple(r: f32) -> f32 {
    let r2 = r * r;
    if r2 > 0.5 {
        r - libm::sqrtf(r2 - 0.5)
    } else {
        r
    }
}

/// Turns the free plane into the coverable set, in place, and returns its size: the free pixels
/// whose centre lies within `body` (the robot's radius) of a centre of `robust` (the region's
/// pixels that clear the obstacles by at least the ripple `ripple` more than the clearance
/// radius), or within `body - ripple` of any centre of `region`. So a pixel reached only from a
/// cusp of the clearance boundary ([`staircase_ripple`]) is not coverable, while everything
/// else within `body` of the region is (an axis-aligned wall has no ripple: its strip stays
/// coverable to the last column). `row` is scratch of at least a row's words
/// ([`words_per_row`]`(free.width())`; the planner lends the router's region, idle until then).
pub fn coverable_in_place(
    free: &mut BitPlaneMut,
    region: &BitPlane,
    robust: &BitPlane,
    body: f32,
    ripple: f32,
    row: &mut [u64],
) -> u64 {
    let inner = Disc::centres((body - ripple).max(0.0));
    let outer = Disc::centres(body);
    let n = words_per_row(free.width());
    let reach = &mut row[..n];
    let mut total = 0u64;
    for y in 0..free.height() {
        // what the region's centres reach, or the robust centres' (both rows masked)
        dilated_row(region, &inner, y, reach);
        dilated_row_or(robust, &outer, y, reach);
        for (f, r) in free.row_mut(y).iter_mut().zip(reach.iter()) {
            *f &= r;
            total += u64::from(f.count_ones());
        }
    }
    total
}

/// The capsule of radius `r` around `a`-`b`, with its axis (direction, length) computed once
/// for all the rows it is cut along.
#[derive(Clone, Copy)]
struct Capsule {
    a: Point,
    b: Point,
    r: f32,
    len: f32,
    d: Point,
}

impl Capsule {
    fn new(a: Point, b: Point, r: f32) -> Self {
        let ab = b.sub(a);
        let len = ab.norm();
        let d = if len > 1e-6 { ab.scale(1.0 / len) } else { Point::new(0.0, 0.0) };
        Capsule { a, b, r, len, d }
    }
}

/// Interval `[x_lo, x_hi]` of the line `y = yc` inside the capsule.
fn capsule_row(cap: &Capsule, yc: f32) -> Option<(f32, f32)> {
    let Capsule { a, b, r, len, d } = *cap;
    let mut lo = f32::MAX;
    let mut hi = f32::MIN;
    for c in [a, b] {
        let dy = yc - c.y;
        let s = r * r - dy * dy;
        if s >= 0.0 {
            let h = libm::sqrtf(s);
            lo = lo.min(c.x - h);
            hi = hi.max(c.x + h);
        }
    }
    // the band |cross(d, p - a)| <= r, 0 <= dot(d, p - a) <= len, with p = (x, yc)
    if len > 1e-6 {
        let (mut t0, mut t1) = (f32::MIN, f32::MAX);
        let ry = yc - a.y;
        // cross = d.x * ry - d.y * (x - a.x); dot = d.x * (x - a.x) + d.y * ry
        for (coef, off, lo_b, hi_b) in [(-d.y, d.x * ry, -r, r), (d.x, d.y * ry, 0.0, len)] {
            // coef * (x - a.x) + off in [lo_b, hi_b]
            if libm::fabsf(coef) < 1e-9 {
                if off < lo_b || off > hi_b {
                    t0 = f32::MAX;
                    t1 = f32::MIN;
                }
            } else {
                let u = (lo_b - off) / coef;
                let v = (hi_b - off) / coef;
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
            }
        }
        if t0 <= t1 {
            lo = lo.min(a.x + t0);
            hi = hi.max(a.x + t1);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Marks in `cover` every pixel whose centre lies within `r` of the segment `a`-`b`.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub fn rasterize_leg(cover: &mut BitPlaneMut, a: Point, b: Point, r: f32) {
    let w = cover.width();
    let leg = LegCover::new(a, b, r, cover.height());
    for y in leg.y0..=leg.y1 {
        if let Some((x0, x1)) = leg.row_span(y) {
            set_run(cover.row_mut(y), w, x0, x1);
        }
    }
}

/// What one leg covers, row by row: the pixels whose centre lies within `r` of the segment
/// `a`-`b`, exactly as [`rasterize_leg`] marks them (it draws these spans).
#[derive(Clone, Copy)]
pub(crate) struct LegCover {
    cap: Capsule,
    /// The lower end (smaller `y`) and the upper one.
    lo_end: Point,
    hi_end: Point,
    /// The rows the leg may reach (clamped to the plane).
    pub(crate) y0: usize,
    pub(crate) y1: usize,
}

impl LegCover {
    /// The leg `a`-`b` at radius `r` on a plane of `height` rows (at least one).
    pub(crate) fn new(a: Point, b: Point, r: f32, height: usize) -> Self {
        let y0 = libm::floorf(a.y.min(b.y) - r - 0.5).max(0.0) as usize;
        let y1 = (libm::ceilf(a.y.max(b.y) + r) as i64).clamp(0, height as i64 - 1) as usize;
        let (lo_end, hi_end) = if a.y <= b.y { (a, b) } else { (b, a) };
        LegCover { cap: Capsule::new(a, b, r), lo_end, hi_end, y0, y1 }
    }

    /// The columns `x0..=x1` of row `y` whose centres the leg covers (unclamped), if any.
    pub(crate) fn row_span(&self, y: usize) -> Option<(i32, i32)> {
        let Capsule { a, b, r, .. } = self.cap;
        let yc = y as f32 + 0.5;
        // rows strictly between the two end discs' reach of a near-vertical leg: the band alone
        let interval =
            if libm::fabsf(b.x - a.x) < 1e-6 && yc >= self.lo_end.y && yc <= self.hi_end.y {
                Some((a.x - r, a.x + r))
            } else {
                capsule_row(&self.cap, yc)
            };
        let (lo, hi) = interval?;
        // centres c + 0.5 in [lo, hi]
        let x0 = crate::geometry::floor_i32(lo - 0.5);
        let x0 = if (x0 as f32) < lo - 0.5 { x0 + 1 } else { x0 };
        let x1 = crate::geometry::floor_i32(hi - 0.5);
        (x0 <= x1).then_some((x0, x1))
    }
}

/// Counts the free pixels not yet in `cover` whose centre lies within `r` of `a`-`b`.
pub fn count_uncovered_capsule(
    free: &impl Pixels,
    cover: &BitPlaneMut,
    a: Point,
    b: Point,
    r: f32,
) -> u32 {
    let (w, h) = (free.width(), free.height());
    let y0 = libm::floorf(a.y.min(b.y) - r - 0.5).max(0.0) as usize;
    let y1 = (libm::ceilf(a.y.max(b.y) + r) as i64).clamp(0, h as i64 - 1) as usize;
    let cap = Capsule::new(a, b, r);
    let mut n = 0;
    for y in y0..=y1 {
        let Some((lo, hi)) = capsule_row(&cap, y as f32 + 0.5) else { continue };
        let x0 = libm::ceilf(lo - 0.5) as i32;
        let x1 = libm::floorf(hi - 0.5) as i32;
        n += count_row_span(|wi| free.word(y, wi), cover.view().row(y), w, x0, x1);
    }
    n
}

/// Marks everything a polyline covers.
pub fn rasterize_path(cover: &mut BitPlaneMut, points: impl Iterator<Item = Point>, r: f32) {
    let mut prev: Option<Point> = None;
    for p in points {
        rasterize_leg(cover, prev.unwrap_or(p), p, r);
        prev = Some(p);
    }
}

/// Counts of a coverage measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoverageCount {
    /// Covered coverable pixels.
    pub covered: u64,
    /// Coverable pixels.
    pub coverable: u64,
}

impl CoverageCount {
    /// Covered share of the coverable pixels, percent (100 when nothing is coverable).
    pub fn percent(&self) -> f32 {
        if self.coverable == 0 {
            100.0
        } else {
            (self.covered as f64 * 100.0 / self.coverable as f64) as f32
        }
    }
}

/// Finds robot positions (region pixel centres) that cover what `cover` leaves uncovered, in
/// scan order, greedily: for each uncovered coverable pixel, the candidate position within `r`
/// (on a coarse grid, plus the nearest region pixel) that covers most uncovered free pixels.
/// Each chosen position is marked covered and handed to `on_target(position, gain)`; stops early
/// when that returns `false`. Returns the pixels gained.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub fn completion_targets<F: FnMut(Point, u32) -> bool>(
    free: &impl Pixels,
    region: &impl Pixels,
    cover: &mut BitPlaneMut,
    r: f32,
    mut on_target: F,
) -> u64 {
    let disc = Disc::centres(r);
    let reach = disc.reach();
    let (w, h) = (free.width(), free.height());
    let n = words_per_row(w);
    let mut gained = 0u64;
    let step = (reach / 2).max(1);
    // uncovered free pixels within r of (cx, cy): a masked popcount per disc row
    let gain_at = |cover: &BitPlaneMut, cx: i32, cy: i32| -> u32 {
        let mut g = 0;
        for dy in -reach..=reach {
            let y = cy + dy;
            if y < 0 || y as usize >= h {
                continue;
            }
            let Some(hw) = disc.half_width(dy) else { continue };
            g += count_row_span(
                |wi| free.word(y as usize, wi),
                cover.view().row(y as usize),
                w,
                cx - hw,
                cx + hw,
            );
        }
        g
    };
    for y in 0..h {
        #[allow(clippy::needless_range_loop)] // the cover row is re-read each step
        for wi in 0..n {
            // pixels of this word found not coverable (skipped from then on; only the word
            // being scanned ever gains one)
            let mut skip = 0u64;
            loop {
                let mut pending = free.word(y, wi) & !cover.row_mut(y)[wi] & !skip;
                if wi == n - 1 {
                    pending &= last_word_mask(w);
                }
                if pending == 0 {
                    break;
                }
                let bit = pending.trailing_zeros() as usize;
                let x = (wi * 64 + bit) as i32;
                let y = y as i32;
                // candidates: region pixels within r of (x, y), on a coarse grid plus the nearest
                let mut best: Option<((i32, i32), u32)> = None;
                let mut nearest: Option<((i32, i32), i32)> = None;
                for dy in -reach..=reach {
                    let cy = y + dy;
                    if cy < 0 || cy as usize >= h {
                        continue;
                    }
                    let Some(hw) = disc.half_width(dy) else { continue };
                    let row = |wi: usize| region.word(cy as usize, wi);
                    if let Some(dx) = nearest_set(row, w, x, hw) {
                        let d2 = dx * dx + dy * dy;
                        if nearest.is_none_or(|(_, nd)| d2 < nd) {
                            nearest = Some(((x + dx, cy), d2));
                        }
                    }
                    if dy % step == 0 {
                        let mut dx = -(hw / step) * step;
                        while dx <= hw {
                            if region.get(x + dx, cy) {
                                let g = gain_at(cover, x + dx, cy);
                                if best.is_none_or(|(_, bg)| g > bg) {
                                    best = Some(((x + dx, cy), g));
                                }
                            }
                            dx += step;
                        }
                    }
                }
                let Some((np, _)) = nearest else {
                    // not coverable: no disc position reaches it
                    skip |= 1u64 << bit;
                    continue;
                };
                let (p, g) = match best {
                    Some(b) if b.1 > 0 => b,
                    _ => (np, gain_at(cover, np.0, np.1)),
                };
                let centre = Point::pixel_centre(p.0 as usize, p.1 as usize);
                rasterize_leg(cover, centre, centre, r);
                if !cover.get(x, y) {
                    // the coarse candidate missed (x, y) itself: take the nearest as well
                    let c2 = Point::pixel_centre(np.0 as usize, np.1 as usize);
                    let g2 = gain_at(cover, np.0, np.1);
                    rasterize_leg(cover, c2, c2, r);
                    gained += u64::from(g2);
                    if !on_target(c2, g2) {
                        return gained;
                    }
                }
                gained += u64::from(g);
                if !on_target(centre, g) {
                    return gained;
                }
            }
        }
    }
    gained
}

/// Offset `dx` in `-hw..=hw` of the set bit of `row` nearest to column `x`, if any.
fn nearest_set(row: impl Fn(usize) -> u64, width: usize, x: i32, hw: i32) -> Option<i32> {
    let bit = |c: i32| {
        c >= 0 && (c as usize) < width && (row(c as usize / 64) >> (c as usize % 64)) & 1 == 1
    };
    // lowest set bit at or right of x within the span
    let right = {
        let (mut c, end) = (x.max(0), (x + hw).min(width as i32 - 1));
        let mut found = None;
        while c <= end {
            let wi = c as usize / 64;
            let word = row(wi) >> (c as usize % 64);
            if word != 0 {
                let cand = c + word.trailing_zeros() as i32;
                if cand <= end {
                    found = Some(cand - x);
                }
                break;
            }
            c = (wi as i32 + 1) * 64;
        }
        found
    };
    if right == Some(0) || bit(x) {
        return Some(0);
    }
    // highest set bit left of x within the span
    let left = {
        let (mut c, end) = ((x - 1).min(width as i32 - 1), (x - hw).max(0));
        let mut found = None;
        while c >= end {
            let wi = c as usize / 64;
            let word = row(wi) << (63 - c as usize % 64);
            if word != 0 {
                let cand = c - word.leading_zeros() as i32;
                if cand >= end {
                    found = Some(cand - x);
                }
                break;
            }
            c = wi as i32 * 64 - 1;
        }
        found
    };
    match (left, right) {
        (Some(l), Some(r)) => Some(if -l <= r { l } else { r }),
        (l, r) => l.or(r),
    }
}

/// Number of pixels set in `a` and not in `b` among columns `x0..=x1` (clipped to the row).
pub(crate) fn count_row_span(
    a: impl Fn(usize) -> u64,
    b: &[u64],
    width: usize,
    x0: i32,
    x1: i32,
) -> u32 {
    let x0 = x0.max(0);
    let x1 = x1.min(width as i32 - 1);
    if x0 > x1 {
        return 0;
    }
    let (x0, x1) = (x0 as usize, x1 as usize);
    let mut n = 0;
    #[allow(clippy::needless_range_loop)] // `a` is read by index too, through its closure
    for wi in x0 / 64..=x1 / 64 {
        let mut m = u64::MAX;
        if wi == x0 / 64 {
            m &= u64::MAX << (x0 % 64);
        }
        if wi == x1 / 64 {
            m &= u64::MAX >> (63 - x1 % 64);
        }
        n += (a(wi) & !b[wi] & m).count_ones();
    }
    n
}

/// Covered pixels of `cover` that are free (all of them coverable when `cover` was drawn by a
/// path inside the region).
pub fn covered_free(free: &impl Pixels, cover: &BitPlane) -> u64 {
    free.count_and(cover)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::geometry::dist_point_segment;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    #[test]
    fn leg_raster_matches_distance() {
        let (w, h) = (80usize, 60usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut cover = BitPlaneMut::new(w, h, &mut words).unwrap();
        let legs = [
            (Point::new(10.3, 12.7), Point::new(70.1, 40.2)),
            (Point::new(40.0, 5.0), Point::new(40.0, 55.0)),
            (Point::new(5.5, 50.5), Point::new(5.5, 50.5)),
        ];
        for (a, b) in legs {
            cover.clear();
            rasterize_leg(&mut cover, a, b, 8.5);
            for y in 0..h {
                for x in 0..w {
                    let d = dist_point_segment(Point::pixel_centre(x, y), a, b);
                    if (d - 8.5).abs() > 1e-3 {
                        assert_eq!(cover.get(x as i32, y as i32), d <= 8.5, "{x},{y} d {d}");
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod span_tests {
    use super::*;

    #[test]
    fn nearest_set_matches_scan() {
        let row = [0x0000_0100_0000_0001u64, 0x8000_0000_0000_0010, 0x1];
        let width = 150;
        let get = |c: i32| {
            c >= 0 && (c as usize) < width && (row[c as usize / 64] >> (c as usize % 64)) & 1 == 1
        };
        for x in 0..width as i32 {
            for hw in [0, 1, 5, 17, 70] {
                let want = (0..=hw).flat_map(|d| [-d, d]).find(|&d| get(x + d));
                assert_eq!(
                    nearest_set(|wi| row[wi], width, x, hw).map(i32::abs),
                    want.map(i32::abs),
                    "x {x} hw {hw}"
                );
            }
        }
    }
}
