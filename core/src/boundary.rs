//! Passes along the border of the configuration space region.
//!
//! Lanes one robot width apart leave the strip along a wall uncovered wherever the nearest lane
//! does not run right at the wall: walls parallel to the beam but between two lines, oblique
//! walls, curves, corners. A disc driven along the region's border covers that strip exactly.
//! The border is chained pixel by pixel and cut into short straight *boundary pieces*; the
//! completion step picks the pieces worth driving (most uncovered area per length).

use crate::bitplane::{words_per_row, BitPlane, BitPlaneMut};
use crate::cspace::Clearance;
use crate::geometry::{dist2_point_segment, Point};
use crate::morph::{RowBuf, MAX_ROW_WORDS};
use crate::segments::{MainSegment, WALL_LINE};

/// Most border points held while growing one piece.
const PIECE_POINTS: usize = 256;
/// Largest distance of a border pixel centre from its piece's chord, px.
const PIECE_TOLERANCE: f32 = 1.0;

fn is_border(region: &BitPlane, x: i32, y: i32) -> bool {
    region.get(x, y)
        && !(region.get(x - 1, y)
            && region.get(x + 1, y)
            && region.get(x, y - 1)
            && region.get(x, y + 1))
}

/// Chains the border pixels of `region` and cuts the chains into straight pieces at most
/// `max_len` long (each piece collision-free), written to `out` as segments with
/// `line == WALL_LINE`. `visited` is scratch (cleared first). Returns the number written;
/// stops when `out` is full.
pub fn boundary_pieces(
    region: &BitPlane,
    visited: &mut BitPlaneMut,
    max_len: f32,
    out: &mut [MainSegment],
) -> usize {
    visited.clear();
    let (w, h) = (region.width() as i32, region.height() as i32);
    let mut n = 0usize;
    const STEPS: [(i32, i32); 8] =
        [(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1)];
    let nw = words_per_row(w as usize);
    let mut border: RowBuf = [0; MAX_ROW_WORDS];
    for y in 0..h {
        // border pixels of this row: in the region, some 4-neighbour outside
        let row = region.row(y as usize);
        #[allow(clippy::needless_range_loop)] // neighbours of word wi are read too
        for wi in 0..nw {
            let up = if y > 0 { region.row(y as usize - 1)[wi] } else { 0 };
            let down = if y + 1 < h { region.row(y as usize + 1)[wi] } else { 0 };
            let left = (row[wi] << 1) | if wi > 0 { row[wi - 1] >> 63 } else { 0 };
            let right = (row[wi] >> 1) | if wi + 1 < nw { row[wi + 1] << 63 } else { 0 };
            border[wi] = row[wi] & !(up & down & left & right);
        }
        for (wi, &word) in border.iter().enumerate().take(nw) {
            let mut bits = word;
            while bits != 0 {
                let x = (wi * 64 + bits.trailing_zeros() as usize) as i32;
                bits &= bits - 1;
                if visited.get(x, y) {
                    continue;
                }
                // follow the chain from (x, y)
                let mut pts: heapless::Vec<Point, PIECE_POINTS> = heapless::Vec::new();
                let mut cur = (x, y);
                visited.set(x, y, true);
                let _ = pts.push(Point::pixel_centre(x as usize, y as usize));
                loop {
                    let next = STEPS
                        .iter()
                        .map(|&(dx, dy)| (cur.0 + dx, cur.1 + dy))
                        .find(|&(nx, ny)| !visited.get(nx, ny) && is_border(region, nx, ny));
                    let Some(nx) = next else { break };
                    visited.set(nx.0, nx.1, true);
                    cur = nx;
                    let p = Point::pixel_centre(nx.0 as usize, nx.1 as usize);
                    let start = pts[0];
                    let straight = pts.iter().all(|&q| {
                        dist2_point_segment(q, start, p) <= PIECE_TOLERANCE * PIECE_TOLERANCE
                    });
                    if !straight
                        || start.dist(p) > max_len
                        || pts.is_full()
                        || !region.segment_clear(start, p)
                    {
                        let last = pts[pts.len() - 1];
                        if n < out.len() && last != start {
                            out[n] = MainSegment { a: start, b: last, line: WALL_LINE };
                            n += 1;
                        }
                        pts.clear();
                        let _ = pts.push(last);
                    }
                    let _ = pts.push(p);
                }
                let (start, last) = (pts[0], pts[pts.len() - 1]);
                if n < out.len() && pts.len() > 1 && region.segment_clear(start, last) {
                    out[n] = MainSegment { a: start, b: last, line: WALL_LINE };
                    n += 1;
                }
                if n >= out.len() {
                    return n;
                }
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::bitplane::plane_words;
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
        let mut out = vec![MainSegment::default(); 64];
        let n = boundary_pieces(&p.view(), &mut visited, 40.0, &mut out);
        let total: f32 = out[..n].iter().map(|s| s.length()).sum();
        // perimeter of the pixel-centre rectangle: 2 * (99 + 59) = 316, minus the joints
        assert!(n >= 8 && total > 280.0 && total < 320.0, "{n} pieces, {total} px");
        for s in &out[..n] {
            assert!(s.length() <= 40.0 + 1e-3);
            assert!(p.view().segment_clear(s.a, s.b));
        }
    }
}
