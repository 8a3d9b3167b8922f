//! Where a query's walk along a row of obstacle runs starts: the block index, or (a
//! controller's, [`Obstacles::build_without_blocks`]) a walk along the row from its first run
//! (a few runs a row: 4.8 on 640 x 640 03_001; fewer instructions than a binary search there).
//!
//! The block index holds, for every [`BLOCK_PX`] columns of a row, the first run that ends past
//! them: a `u16` per block (640 x 640: 12 800 B of the obstacle index's 15 364 B). The runs of a
//! row are sorted and disjoint, so their ends increase along it, and the first run reaching a
//! column is also the first of the row whose `end` reaches it: both find the same run, and every query
//! walks the same runs from it. Without the block index the index is the row starts alone
//! ([`obstacle_row_index_words`]).

use crate::error::CapacityError;
use crate::grid::bitplane::BitPlane;

use super::{Obstacles, Run, BLOCK_PX};

/// `u32` words of the `index` [`Obstacles::build`] takes for a `width` x `height` map: the row
/// index (one a row, plus one) and the block index (a `u16` per [`BLOCK_PX`] columns of a row).
pub const fn obstacle_index_words(width: usize, height: usize) -> usize {
    height + 1 + (height * width.div_ceil(BLOCK_PX)).div_ceil(2)
}

/// `u32` words of the `index` [`Obstacles::build_without_blocks`] takes for a map of `height`
/// rows: the row index (one a row, plus one).
pub const fn obstacle_row_index_words(height: usize) -> usize {
    height + 1
}

impl<'a> Obstacles<'a> {
    /// [`Self::build`] without the block index: `index` needs [`obstacle_row_index_words`]
    /// words. Every test answers the same (a row's first run reaching a column found by a walk
    /// along the row), in a few more instructions.
    pub fn build_without_blocks(
        free: &BitPlane,
        index: &'a mut [u32],
        runs: &'a mut [Run],
    ) -> Result<Obstacles<'a>, CapacityError> {
        Self::build_in(free, index, runs, false)
    }

    /// The index in `row` (the runs of row `y`) of the first run that ends at or past column
    /// `lo` (`end >= lo`, `end` exclusive); `row.len()` if none does.
    #[inline]
    pub(super) fn first_reaching(&self, y: usize, row: &[Run], lo: i64) -> usize {
        if lo <= 0 {
            return 0;
        }
        if self.nb == 0 {
            return row.iter().position(|v| i64::from(v.end) >= lo).unwrap_or(row.len());
        }
        let k = (lo - 1) as usize / BLOCK_PX;
        if k >= self.nb {
            return row.len();
        }
        let mut i = usize::from(self.blocks[y * self.nb + k]);
        while i < row.len() && i64::from(row[i].end) < lo {
            i += 1;
        }
        i
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::super::sure_tests::{rooms, segments, sure_of};
    use super::super::tests::{build, Rng};
    use super::super::*;
    use super::obstacle_row_index_words;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn without_the_block_index_every_test_answers_the_same() {
        // wider than two blocks (the index matters), with and without the sure pixels
        for (w, h, seed, r) in [(200usize, 90usize, 11u64, 8.5f32), (130, 70, 13, 3.5)] {
            let words = rooms(w, h, seed);
            let plane = BitPlane::new(w, h, &words).unwrap();
            let (mut idx, mut runs, mut sw) = (Vec::new(), Vec::new(), Vec::new());
            let blocks = build(&plane, &mut idx, &mut runs);
            let mut row_idx = vec![0u32; obstacle_row_index_words(h)];
            let mut lean_runs = vec![Run::default(); count_obstacle_runs(&plane)];
            let lean = Obstacles::build_without_blocks(&plane, &mut row_idx, &mut lean_runs);
            let lean = lean.unwrap();
            let mut sw2 = Vec::new();
            let pairs = [
                (blocks, lean),
                (
                    blocks.with_sure(sure_of(&plane, r, &mut sw)),
                    lean.with_sure(sure_of(&plane, r, &mut sw2)),
                ),
            ];
            let mut rng = Rng(seed);
            let segs = segments(w, h, &mut rng);
            for (want, got) in pairs {
                for &(a, b) in &segs {
                    assert_eq!(
                        got.segment_clear(a, b, r),
                        want.segment_clear(a, b, r),
                        "{a:?} {b:?}"
                    );
                    let (cw, cg) =
                        (want.segment_clearance(a, b, 1e9), got.segment_clearance(a, b, 1e9));
                    assert_eq!(cg.to_bits(), cw.to_bits(), "{a:?} {b:?}");
                }
                for _ in 0..200 {
                    let ang = rng.unit() * core::f64::consts::PI;
                    let u = (libm::cos(ang), libm::sin(ang));
                    let origin = (rng.unit() * w as f64, rng.unit() * h as f64);
                    let rl = f64::from(r) + 1e-3;
                    let (mut a, mut b) = (Vec::new(), Vec::new());
                    let mut iv = [[0.0; 2]; PIECE_INTERVALS];
                    want.free_intervals(&mut iv, origin, u, -250.0, 250.0, rl, |s, e| {
                        a.push((s, e))
                    });
                    got.free_intervals(&mut iv, origin, u, -250.0, 250.0, rl, |s, e| {
                        b.push((s, e))
                    });
                    assert_eq!(b, a, "line {origin:?} {u:?}");
                }
            }
        }
        // too few words for the row index: a capacity error
        let words = rooms(64, 20, 3);
        let plane = BitPlane::new(64, 20, &words).unwrap();
        let mut row_idx = vec![0u32; obstacle_row_index_words(20) - 1];
        let mut runs = vec![Run::default(); count_obstacle_runs(&plane)];
        let e = Obstacles::build_without_blocks(&plane, &mut row_idx, &mut runs).unwrap_err();
        assert_eq!(e.buffer, Buffer::ObstacleIndex);
    }
}
