//! Nearest point of a polyline, answered from a uniform grid of buckets.
//!
//! Completion prices every candidate target by its detour from the path, the distance to the
//! path's nearest point: a scan over all legs per query is `targets x legs`, the largest single
//! cost of `auto` before this index. The index files each leg under every grid cell it passes
//! through (compressed rows: cell starts, then leg numbers) in caller scratch, and a query looks
//! at rings of cells around the point until no unseen leg can be nearer.
//!
//! Answers are exactly those of the linear scan [`nearest_scan`]: the same distance formula, and
//! of equally near legs the hint, else the lowest-numbered one.

use crate::geometry::Point;
use crate::grid::bitplane::Pixels;
use crate::path::Waypoint;

/// Grid cell side, px: a few robot widths, so that a query meets a handful of legs.
pub const CELL_PX: f32 = 32.0;
/// Paths with fewer legs than this are scanned (building the index would cost more).
pub const MIN_INDEXED_LEGS: usize = 64;

/// Relative margin of the lower bounds (bounding box, ring) against the rounding of distances.
const BOX_MARGIN: f32 = 1e-5;

/// Squared distance from `p` to the leg `a`-`b` and the leg's nearest point.
#[inline]
fn leg_dist2(a: Point, b: Point, p: Point) -> (f32, Point) {
    let ab = b.sub(a);
    let l2 = ab.dot(ab);
    let t = if l2 > 0.0 { (p.sub(a).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    let q = a.add(ab.scale(t));
    (q.dist2(p), q)
}

/// The nearest point of the polyline `pt(0), pt(1), ..., pt(n - 1)` to `p` by a scan of every
/// leg (leg `i` ends at point `i`), trying leg `hint` first. Returns the distance, the leg and the
/// point; for `n == 1` the only point (leg 1).
pub fn nearest_scan(
    n: usize,
    pt: impl Fn(usize) -> Point,
    p: Point,
    hint: usize,
) -> (f32, usize, Point) {
    if n == 1 {
        return (pt(0).dist(p), 1, pt(0));
    }
    let mut best = (f32::MAX, 0usize, if n > 0 { pt(0) } else { p });
    let visit = |i: usize, best: &mut (f32, usize, Point)| {
        let (a, b) = (pt(i - 1), pt(i));
        // the leg's bounding box is a cheap lower bound (with a margin for the rounding of
        // the leg's own distance: the nearest leg is never skipped)
        let dx = (a.x.min(b.x) - p.x).max(p.x - a.x.max(b.x)).max(0.0);
        let dy = (a.y.min(b.y) - p.y).max(p.y - a.y.max(b.y)).max(0.0);
        if (dx * dx + dy * dy) * (1.0 - BOX_MARGIN) > best.0 {
            return;
        }
        let (d, q) = leg_dist2(a, b, p);
        if d < best.0 {
            *best = (d, i, q);
        }
    };
    // (ties: the hint, else the lowest leg, as `d < best` keeps the first)
    if (1..n).contains(&hint) {
        visit(hint, &mut best);
    }
    for i in 1..n {
        visit(i, &mut best);
    }
    (libm::sqrtf(best.0), best.1, best.2)
}

/// A bucket grid over the legs of one polyline, in caller scratch.
pub struct PathIndex<'s> {
    /// `cells + 1` starts into `legs`, then the leg numbers.
    words: &'s [u32],
    cols: usize,
    rows: usize,
    n: usize,
}

impl<'s> PathIndex<'s> {
    /// Files the legs of the polyline of `n` points (`pt(i)`) over a `width` x `height` map into
    /// `scratch`. `None` when the scratch is too small or the path too short to be worth it.
    pub fn build(
        n: usize,
        pt: impl Fn(usize) -> Point,
        width: usize,
        height: usize,
        scratch: &'s mut [u32],
    ) -> Option<PathIndex<'s>> {
        if n < MIN_INDEXED_LEGS || width == 0 || height == 0 {
            return None;
        }
        let cols = (width as f32 / CELL_PX) as usize + 1;
        let rows = (height as f32 / CELL_PX) as usize + 1;
        let cells = cols * rows;
        if scratch.len() < cells + 1 {
            return None;
        }
        let (starts, legs) = scratch.split_at_mut(cells + 1);
        starts.fill(0);
        // pass 1: entries per cell (stored one cell up, to become the starts by a prefix sum)
        for i in 1..n {
            for_cells(pt(i - 1), pt(i), cols, rows, |c| starts[c + 1] += 1);
        }
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        let total = starts[cells] as usize;
        if total > legs.len() {
            return None;
        }
        // pass 2: file the legs, each cell's cursor running from its start (ends in
        // `starts[c + 1]` afterwards: shifted back below)
        for i in 1..n {
            for_cells(pt(i - 1), pt(i), cols, rows, |c| {
                legs[starts[c] as usize] = i as u32;
                starts[c] += 1;
            });
        }
        for c in (1..=cells).rev() {
            starts[c] = starts[c - 1];
        }
        starts[0] = 0;
        let words = &scratch[..cells + 1 + total];
        Some(PathIndex { words, cols, rows, n })
    }

    /// [`nearest_scan`] over the indexed polyline (`pt` must give the points it was built from).
    pub fn nearest(
        &self,
        pt: impl Fn(usize) -> Point,
        p: Point,
        hint: usize,
    ) -> (f32, usize, Point) {
        let cells = self.cols * self.rows;
        let (starts, legs) = self.words.split_at(cells + 1);
        let cx = cell_of(p.x, self.cols);
        let cy = cell_of(p.y, self.rows);
        // (squared distance, leg, point); equal distances: the hint, else the lowest leg
        let mut best = (f32::MAX, usize::MAX, p);
        let consider = |i: usize, best: &mut (f32, usize, Point)| {
            let (d, q) = leg_dist2(pt(i - 1), pt(i), p);
            let better = d < best.0 || d == best.0 && best.1 != hint && (i == hint || i < best.1);
            if better {
                *best = (d, i, q);
            }
        };
        let mut k = 0usize;
        loop {
            let (x0, x1) = (cx.saturating_sub(k), (cx + k).min(self.cols - 1));
            let (y0, y1) = (cy.saturating_sub(k), (cy + k).min(self.rows - 1));
            for y in y0..=y1 {
                let ring_row = y + k == cy || y == cy + k;
                let mut x = x0;
                while x <= x1 {
                    if ring_row || x + k == cx || x == cx + k {
                        let c = y * self.cols + x;
                        for &i in &legs[starts[c] as usize..starts[c + 1] as usize] {
                            consider(i as usize, &mut best);
                        }
                        x += 1;
                    } else {
                        // inside the ring: seen already
                        x = cx + k;
                    }
                }
            }
            // every leg not yet seen lies outside the block of rings 0..=k: no nearer than the
            // block's sides that have map beyond them
            let whole = x0 == 0 && y0 == 0 && x1 == self.cols - 1 && y1 == self.rows - 1;
            if whole {
                break;
            }
            let mut bound = f32::MAX;
            if x0 > 0 {
                bound = bound.min(p.x - x0 as f32 * CELL_PX);
            }
            if x1 < self.cols - 1 {
                bound = bound.min((x1 + 1) as f32 * CELL_PX - p.x);
            }
            if y0 > 0 {
                bound = bound.min(p.y - y0 as f32 * CELL_PX);
            }
            if y1 < self.rows - 1 {
                bound = bound.min((y1 + 1) as f32 * CELL_PX - p.y);
            }
            // strictly nearer: an unseen leg at exactly the bound could tie
            if best.1 != usize::MAX && best.0 < bound * bound * (1.0 - BOX_MARGIN) {
                break;
            }
            k += 1;
        }
        if best.1 == usize::MAX {
            return nearest_scan(self.n, pt, p, hint);
        }
        (libm::sqrtf(best.0), best.1, best.2)
    }
}

/// Cell column (or row) of coordinate `v`, clamped to the grid.
fn cell_of(v: f32, count: usize) -> usize {
    if v.is_nan() || v <= 0.0 {
        0
    } else {
        ((v / CELL_PX) as usize).min(count - 1)
    }
}

/// Calls `f` with every cell the segment `a`-`b` may pass through (a margin of a thousandth of a
/// pixel: listing a cell too many only costs a distance).
fn for_cells(a: Point, b: Point, cols: usize, rows: usize, mut f: impl FnMut(usize)) {
    const MARGIN: f32 = 1e-3;
    let (top, bottom) = if a.y <= b.y { (a, b) } else { (b, a) };
    let y_lo = cell_of(top.y - MARGIN, rows);
    let y_hi = cell_of(bottom.y + MARGIN, rows);
    let dy = bottom.y - top.y;
    for cy in y_lo..=y_hi {
        // the part of the segment in the band of cell row cy
        let (band0, band1) = (cy as f32 * CELL_PX - MARGIN, (cy + 1) as f32 * CELL_PX + MARGIN);
        let (x_a, x_b) = if dy > 1e-6 {
            let t0 = ((band0 - top.y) / dy).clamp(0.0, 1.0);
            let t1 = ((band1 - top.y) / dy).clamp(0.0, 1.0);
            (top.x + (bottom.x - top.x) * t0, top.x + (bottom.x - top.x) * t1)
        } else {
            (top.x, bottom.x)
        };
        let x_lo = cell_of(x_a.min(x_b) - MARGIN, cols);
        let x_hi = cell_of(x_a.max(x_b) + MARGIN, cols);
        for cx in x_lo..=x_hi {
            f(cy * cols + cx);
        }
    }
}

/// Distance from `p` to the nearest point of the polyline, and that point's leg index (the
/// leg ending at waypoint `i`) and position.
pub(crate) fn nearest_on_path(path: &[Waypoint], p: Point) -> (f32, usize, Point) {
    nearest_scan(path.len(), |i| path[i].p, p, 1)
}

/// The nearest-point index of `path` over the map of `plane`, in `scratch` (`None`: too short
/// a path, or too little scratch).
pub(crate) fn index_path<'s>(
    plane: &impl Pixels,
    path: &[Waypoint],
    scratch: &'s mut [u32],
) -> Option<PathIndex<'s>> {
    PathIndex::build(path.len(), |i| path[i].p, plane.width(), plane.height(), scratch)
}

/// [`nearest_on_path`] from an index of `path` if there is one, trying leg `hint` first.
pub(crate) fn nearest_indexed(
    index: &Option<PathIndex>,
    path: &[Waypoint],
    p: Point,
    hint: usize,
) -> (f32, usize, Point) {
    match index {
        Some(ix) => ix.nearest(|i| path[i].p, p, hint),
        None => nearest_scan(path.len(), |i| path[i].p, p, hint),
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec;
    use std::vec::Vec;

    fn lcg(state: &mut u64) -> f32 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn index_answers_as_the_scan() {
        let (w, h) = (300usize, 200usize);
        let mut s = 7u64;
        for trial in 0..20 {
            // a lawnmower-like path with random detours, some legs repeated (ties)
            let mut pts: Vec<Point> = Vec::new();
            for i in 0..40 {
                let y = 5.0 + i as f32 * 4.7;
                let (x0, x1) = if i % 2 == 0 { (3.0, 290.0) } else { (290.0, 3.0) };
                pts.push(Point::new(x0, y.min(199.0)));
                if trial % 3 == 0 {
                    pts.push(Point::new(lcg(&mut s) * 299.0, lcg(&mut s) * 199.0));
                }
                pts.push(Point::new(x1, y.min(199.0)));
            }
            pts.push(pts[3]);
            let pt = |i: usize| pts[i];
            let mut scratch = vec![0u32; 20_000];
            let idx = PathIndex::build(pts.len(), pt, w, h, &mut scratch).expect("index");
            for q in 0..500 {
                let p = if q % 50 == 0 {
                    pts[q % pts.len()]
                } else {
                    Point::new(lcg(&mut s) * 300.0, lcg(&mut s) * 200.0)
                };
                let hint = 1 + q % (pts.len() - 1);
                let want = nearest_scan(pts.len(), pt, p, hint);
                let got = idx.nearest(pt, p, hint);
                assert_eq!(got.0.to_bits(), want.0.to_bits(), "trial {trial} query {p:?}");
                assert_eq!(got.1, want.1, "trial {trial} query {p:?}");
                assert_eq!(got.2, want.2);
            }
        }
    }

    #[test]
    fn short_paths_and_small_scratch_are_not_indexed() {
        let pts = [Point::new(1.0, 1.0), Point::new(50.0, 1.0)];
        let mut scratch = vec![0u32; 1000];
        assert!(PathIndex::build(2, |i| pts[i], 100, 100, &mut scratch).is_none());
        let long: Vec<Point> = (0..100).map(|i| Point::new(i as f32, (i % 7) as f32)).collect();
        let mut tiny = vec![0u32; 3];
        assert!(PathIndex::build(long.len(), |i| long[i], 100, 100, &mut tiny).is_none());
    }
}
