//! Passes along the border of the configuration space region.
//!
//! Lanes one robot width apart leave the strip along a wall uncovered wherever the nearest lane
//! does not run right at the wall: walls parallel to the beam but between two lines, oblique
//! walls, curves, corners. A disc driven along the region's border covers that strip exactly.
//! The border is chained pixel by pixel and cut into short straight *boundary pieces*; the
//! completion step picks the pieces worth driving (most uncovered area per length).

use crate::geometry::{dist2_point_segment, Point};
use crate::grid::bitplane::{BitPlane, BitPlaneMut};
use crate::grid::cspace::{shift_clear, Clearance};
use crate::tour::Item;

/// Most border points held while growing one piece.
pub const PIECE_POINTS: usize = 256;
/// Largest distance of a border pixel centre from its piece's chord, px.
const PIECE_TOLERANCE: f32 = 1.0;

/// Clockwise 8-neighbourhood (image frame, y down), starting west.
const DIRS: [(i32, i32); 8] =
    [(-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1)];

fn dir_index(dx: i32, dy: i32) -> usize {
    DIRS.iter().position(|&d| d == (dx, dy)).unwrap_or(0)
}

/// The points of the piece being grown, over caller memory.
struct PointBuf<'p> {
    buf: &'p mut [Point],
    len: usize,
}

impl PointBuf<'_> {
    fn first(&self) -> Option<&Point> {
        self.iter().next()
    }
    fn iter(&self) -> core::slice::Iter<'_, Point> {
        self.buf[..self.len].iter()
    }
    fn is_full(&self) -> bool {
        self.len >= self.buf.len()
    }
    fn len(&self) -> usize {
        self.len
    }
    fn clear(&mut self) {
        self.len = 0;
    }
    fn push(&mut self, p: Point) -> Result<(), Point> {
        let slot = self.buf.get_mut(self.len).ok_or(p)?;
        *slot = p;
        self.len += 1;
        Ok(())
    }
}

impl core::ops::Index<usize> for PointBuf<'_> {
    type Output = Point;
    fn index(&self, i: usize) -> &Point {
        &self.buf[..self.len][i]
    }
}

/// Grows straight pieces from a stream of border points.
struct PieceBuilder<'o> {
    pts: PointBuf<'o>,
    /// The clear chord (maybe moved sideways, [`shift_clear`]) from the first to the last of
    /// `pts`, when there is one.
    piece: Option<(Point, Point)>,
    out: &'o mut [Item],
    n: usize,
    max_len: f32,
}

impl PieceBuilder<'_> {
    /// Stores the piece `a`-`b` while `out` has room; counts it either way.
    fn emit(&mut self, a: Point, b: Point) {
        if a != b {
            if let Some(slot) = self.out.get_mut(self.n) {
                *slot = Item::wall(a, b);
            }
            self.n += 1;
        }
    }

    fn push<C: Clearance>(&mut self, cs: &C, p: Point) {
        let Some(&start) = self.pts.first() else {
            let _ = self.pts.push(p);
            return;
        };
        let straight = self
            .pts
            .iter()
            .all(|&q| dist2_point_segment(q, start, p) <= PIECE_TOLERANCE * PIECE_TOLERANCE);
        let grows = straight && start.dist(p) <= self.max_len && !self.pts.is_full();
        if let Some(seg) = if grows { shift_clear(cs, start, p) } else { None } {
            let _ = self.pts.push(p);
            self.piece = Some(seg);
            return;
        }
        // the piece ends at the last point: emit what was found clear up to there
        if let Some((a, b)) = self.piece.take() {
            self.emit(a, b);
        }
        let last = self.pts[self.pts.len() - 1];
        self.pts.clear();
        let _ = self.pts.push(last);
        let _ = self.pts.push(p);
        self.piece = shift_clear(cs, last, p);
    }

    fn finish(&mut self) {
        if let Some((a, b)) = self.piece.take() {
            self.emit(a, b);
        }
        self.pts.clear();
    }
}

/// Traces every contour of `region` (Moore-neighbour tracing, outer borders and the borders of
/// holes alike) and cuts it into straight pieces at most `max_len` long (each collision-free),
/// written to `out` as wall pieces (each passed `cs.segment_clear`). `visited` is scratch (cleared
/// first). `points` holds the piece being grown (a piece ends at `points.len()` points, at most
/// [`PIECE_POINTS`]; the planner lends the router's region). Returns the number written and the
/// number there are (more when `out` is full: the first pieces traced are kept, the rest only
/// counted).
pub fn boundary_pieces<C: Clearance>(
    region: &BitPlane,
    cs: &C,
    visited: &mut BitPlaneMut,
    max_len: f32,
    out: &mut [Item],
    points: &mut [Point],
) -> (usize, usize) {
    visited.clear();
    let points = if points.len() > PIECE_POINTS { &mut points[..PIECE_POINTS] } else { points };
    let (w, h) = (region.width() as i32, region.height() as i32);
    let max_steps = 4 * (w as usize) * (h as usize) + 8;
    let pts = PointBuf { buf: points, len: 0 };
    let mut pb = PieceBuilder { pts, piece: None, out, n: 0, max_len };
    let words = crate::grid::bitplane::words_per_row(w as usize);
    for y in 0..h {
        for wi in 0..words {
            // contour starts: region pixels whose west neighbour is outside, not yet traced
            // (re-read after each trace, which marks pixels further along the row)
            let starts = region.shifted_word(y, wi, 0) & !region.shifted_word(y, wi, -1);
            let mut from = 0u32;
            loop {
                let open = starts & !visited.view().row(y as usize)[wi] & (u64::MAX << from);
                if open == 0 {
                    break;
                }
                let bit = open.trailing_zeros();
                from = bit + 1;
                let x = (wi * 64) as i32 + bit as i32;
                trace_contour(region, cs, visited, &mut pb, (x, y), max_steps);
                if from == 64 {
                    break;
                }
            }
        }
    }
    (pb.n.min(pb.out.len()), pb.n)
}

/// Traces the contour that starts at `start` (Moore-neighbour tracing), marking it in `visited`
/// and handing its pixels to `pb`.
fn trace_contour<C: Clearance>(
    region: &BitPlane,
    cs: &C,
    visited: &mut BitPlaneMut,
    pb: &mut PieceBuilder,
    start: (i32, i32),
    max_steps: usize,
) {
    let mut cur = start;
    let mut back = 0usize; // direction from cur to the last outside pixel seen
    let mut steps = 0usize;
    loop {
        visited.set(cur.0, cur.1, true);
        pb.push(cs, Point::pixel_centre(cur.0 as usize, cur.1 as usize));
        let mut next = None;
        for k in 1..=8 {
            let d = (back + k) % 8;
            let q = (cur.0 + DIRS[d].0, cur.1 + DIRS[d].1);
            if region.get(q.0, q.1) {
                let pd = (back + k - 1) % 8; // the outside neighbour examined before q
                let b = (cur.0 + DIRS[pd].0, cur.1 + DIRS[pd].1);
                back = dir_index(b.0 - q.0, b.1 - q.1);
                next = Some(q);
                break;
            }
        }
        steps += 1;
        match next {
            Some(q) if q != start && steps < max_steps => cur = q,
            Some(q) => {
                // closed: end the piece on the start
                pb.push(cs, Point::pixel_centre(q.0 as usize, q.1 as usize));
                break;
            }
            None => break,
        }
    }
    pb.finish();
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    #[test]
    fn rectangle_border_becomes_straight_pieces() {
        let (w, h) = (120usize, 80usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for y in 10..70 {
            for x in 10..110 {
                p.set(x, y, true);
            }
        }
        let mut vw = vec![0u64; plane_words(w, h)];
        let mut visited = BitPlaneMut::new(w, h, &mut vw).unwrap();
        let mut out = vec![Item::default(); 64];
        let mut points = [Point::default(); PIECE_POINTS];
        let (n, _) =
            boundary_pieces(&p.view(), &p.view(), &mut visited, 40.0, &mut out, &mut points);
        let total: f32 = out[..n].iter().map(|s| s.length()).sum();
        // perimeter of the pixel-centre rectangle: 2 * (99 + 59) = 316, minus the joints
        assert!(n >= 8 && total > 280.0 && total < 320.0, "{n} pieces, {total} px");
        for s in &out[..n] {
            assert!(s.length() <= 40.0 + 1e-3);
            assert!(p.view().segment_clear(s.a, s.b));
        }
    }
}
