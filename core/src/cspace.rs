//! Configuration space of a disc robot: where the robot's centre may go.
//!
//! A pixel belongs to the c-space when a disc of diameter `w` centred on the pixel centre
//! intersects no obstacle pixel (exact Euclidean clearance, pixels as unit squares).

use crate::bitplane::{BitPlane, BitPlaneMut};
use crate::geometry::{floor_i32, Point};

/// Read access to a configuration space: the robot's centre may stand on pixel `(x, y)`.
pub trait Clearance {
    /// Width in pixels.
    fn width(&self) -> usize;
    /// Height in pixels.
    fn height(&self) -> usize;
    /// `true` if the robot's centre may stand on the centre of pixel `(x, y)`; `false` outside.
    fn is_free(&self, x: i32, y: i32) -> bool;

    /// `true` if the straight segment `a`-`b` stays in the c-space, sampled every half pixel.
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        let d = a.dist(b);
        let n = (d * 2.0) as usize + 1;
        let (sx, sy) = ((b.x - a.x) / n as f32, (b.y - a.y) / n as f32);
        let (mut last_x, mut last_y) = (i32::MIN, i32::MIN);
        for i in 0..=n {
            let (x, y) = (floor_i32(a.x + sx * i as f32), floor_i32(a.y + sy * i as f32));
            if (x, y) == (last_x, last_y) {
                continue;
            }
            if !self.is_free(x, y) {
                return false;
            }
            (last_x, last_y) = (x, y);
        }
        true
    }
}

impl Clearance for BitPlane<'_> {
    fn width(&self) -> usize {
        BitPlane::width(self)
    }
    fn height(&self) -> usize {
        BitPlane::height(self)
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.get(x, y)
    }
}

impl Clearance for BitPlaneMut<'_> {
    fn width(&self) -> usize {
        BitPlaneMut::width(self)
    }
    fn height(&self) -> usize {
        BitPlaneMut::height(self)
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.get(x, y)
    }
}

use crate::bitplane::words_per_row;
use crate::morph::{dilate_row_or, last_word_mask, Disc, RowBuf, MAX_ROW_WORDS};

/// Builds the configuration space of a disc robot of diameter `robot_width` over `free`
/// (bit = 1: free pixel) into `out`: a pixel is set when the disc centred on its centre comes
/// no closer than `robot_width / 2` to any obstacle pixel square or to the map border
/// (everything outside the map counts as obstacle). Returns the number of c-space pixels.
pub fn build_cspace(free: &BitPlane, robot_width: f32, out: &mut BitPlaneMut) -> u64 {
    let (w, h) = (free.width(), free.height());
    let n = words_per_row(w);
    debug_assert!(n <= MAX_ROW_WORDS);
    let disc = Disc::clearance(robot_width * 0.5);
    // The border: columns/rows within `reach` of the outside are blocked (row dy = 0 reaches
    // farthest horizontally, and the disc is symmetric).
    let border = disc.reach();
    let mask = last_word_mask(w);
    let mut acc: RowBuf = [0; MAX_ROW_WORDS];
    let mut inv: RowBuf = [0; MAX_ROW_WORDS];
    let mut total = 0u64;
    for y in 0..h {
        let blocked_row = (y as i32) < border || (y as i32) >= h as i32 - border;
        let row_out = out.row_mut(y);
        if blocked_row || w as i32 <= 2 * border {
            row_out.fill(0);
            continue;
        }
        acc[..n].fill(0);
        for dy in -disc.reach()..=disc.reach() {
            let Some(hw) = disc.half_width(dy) else { continue };
            let yy = (y as i32 + dy) as usize; // in range: border rows were skipped
            for (i, (d, s)) in inv[..n].iter_mut().zip(free.row(yy)).enumerate() {
                *d = !*s;
                if i == n - 1 {
                    *d &= mask;
                }
            }
            dilate_row_or(&inv[..n], hw as usize, &mut acc[..n], w);
        }
        for (d, a) in row_out.iter_mut().zip(&acc[..n]) {
            *d = !*a;
        }
        row_out[n - 1] &= mask;
        // clear the border bands
        let b = border as usize;
        for x in (0..b).chain(w - b..w) {
            row_out[x / 64] &= !(1u64 << (x % 64));
        }
        total += row_out.iter().map(|v| u64::from(v.count_ones())).sum::<u64>();
    }
    total
}

#[cfg(test)]
mod build_tests {
    extern crate std;
    use super::*;
    use crate::bitplane::plane_words;
    use std::vec;

    /// Brute force: distance from pixel centre to every obstacle square and to the border.
    fn brute(free: &BitPlane, r: f32, x: i32, y: i32) -> bool {
        let (w, h) = (free.width() as i32, free.height() as i32);
        let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
        if cx < r || cy < r || (w as f32 - cx) < r || (h as f32 - cy) < r {
            return false;
        }
        for oy in 0..h {
            for ox in 0..w {
                if free.get(ox, oy) {
                    continue;
                }
                let gx = (cx - (ox as f32 + 0.5)).abs() - 0.5;
                let gy = (cy - (oy as f32 + 0.5)).abs() - 0.5;
                let (gx, gy) = (gx.max(0.0), gy.max(0.0));
                if gx * gx + gy * gy < r * r {
                    return false;
                }
            }
        }
        true
    }

    #[test]
    fn cspace_matches_brute_force() {
        let (w, h) = (70usize, 50usize);
        let mut fw = vec![0u64; plane_words(w, h)];
        let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let obstacle = (x - 30).abs() < 4 && (y - 20).abs() < 6 || (x == 50 && y == 30);
                free.set(x, y, !obstacle);
            }
        }
        for width in [5.0f32, 8.0, 11.0] {
            let mut cw = vec![0u64; plane_words(w, h)];
            let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
            build_cspace(&free.view(), width, &mut cs);
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    assert_eq!(
                        cs.get(x, y),
                        brute(&free.view(), width / 2.0, x, y),
                        "w {width} at {x},{y}"
                    );
                }
            }
        }
    }
}
