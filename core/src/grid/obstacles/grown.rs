//! Sure pixels at a grown radius, built from the obstacle runs into borrowed memory.
//!
//! `auto`'s lapped builds cut their lanes at the clearance radius grown by half a robot width
//! ([`crate::build::LaneEnds::InsideLaps`]), where the planner's sure pixels (built at the
//! clearance radius, [`SurePixels`]) do not answer: every test of such a cut measured every run
//! within reach, and the two lapped builds' lane cuts were a seventh of `auto`'s instructions
//! on the large paper maps. Here the sure clear plane of the grown radius is made for the
//! length of one cut, in the covered-area plane (idle while lanes are cut):
//! - *sure clear* as [`SurePixels::build`] makes it, bit for bit: the obstacle squares dilated
//!   by [`Disc::squares`] of the grown radius plus [`SURE_MARGIN_PX`], the outside of the map
//!   counting as obstacle ([`crate::grid::morph::erode_free`] of the free plane, which after
//!   Step A is no longer at hand; its inverted rows are exactly the runs);
//! - *sure blocked*: the planner's plane at the smaller radius, which stays a sufficient
//!   condition at a larger one (a square all within `r - margin` of an obstacle is all within
//!   `R - margin` of it for `R >= r`);
//! - the *coarse plane* where the caller has words for it, else none (the walk then looks at
//!   every row a segment crosses).
//!
//! The tests answer as the exact ones do at the grown radius (the argument of [`SurePixels`]
//! holds for any valid planes; `grown_tests`).

use crate::grid::bitplane::{plane_words, words_per_row, BitPlane, BitPlaneMut};
use crate::grid::morph::{last_word_mask, set_run, Disc};

use super::sure::{coarse_words, fill_coarse};
use super::{Obstacles, SurePixels, SURE_MARGIN_PX};

impl<'a> Obstacles<'a> {
    /// These obstacles with sure pixels at radius `r`, at least the radius of their own sure
    /// pixels: the sure clear plane built into `plane` ([`plane_words`] of the map) from the
    /// runs, the coarse plane into `coarse` if it holds [`coarse_words`] (else none), the sure
    /// blocked plane their own. `None` (the caller tests without) if they have no sure pixels,
    /// theirs are at a larger radius, `r` is beyond the largest disc ([`Disc::fits`]: a disc
    /// cut to that one would call pixels sure clear that are not), or `plane` is too small.
    /// Not inlined: its disc (a row table) stays out of the lane cut's frame (1 KiB budget).
    #[inline(never)]
    pub fn with_grown_sure<'b>(
        &self,
        r: f32,
        plane: &'b mut [u64],
        coarse: &'b mut [u64],
    ) -> Option<Obstacles<'b>>
    where
        'a: 'b,
    {
        let own = self.sure?;
        let reach = r + SURE_MARGIN_PX as f32;
        if f64::from(r) < own.radius() || !Disc::fits(reach) {
            return None;
        }
        let (w, h) = (self.width, self.height);
        let mut clear = BitPlaneMut::new(w, h, &mut plane[..]).filter(|_| w > 0 && h > 0)?;
        self.sure_clear_into(&Disc::squares(reach), &mut clear);
        let clear = BitPlane::new(w, h, &plane[..plane_words(w, h)])?;
        let (gw, gh) = (coarse_dims(w), coarse_dims(h));
        let coarse = if coarse.len() >= coarse_words(w, h) {
            let mut g = BitPlaneMut::new(gw, gh, &mut coarse[..])?;
            fill_coarse(&clear, &mut g);
            BitPlane::new(gw, gh, &coarse[..coarse_words(w, h)])?
        } else {
            BitPlane::new(0, 0, &[])?
        };
        let sure = SurePixels::from_planes(clear.into(), own.blocked, coarse, r);
        Some(Obstacles { sure: Some(sure), ..*self })
    }

    /// The pixels no obstacle square (nor the outside of the map) comes within `disc` of, into
    /// `out`: [`crate::grid::morph::erode_free`] of the map's free plane by `disc`, bit for
    /// bit, from the runs (a row's runs are its inverted free pixels, run by run).
    fn sure_clear_into(&self, disc: &Disc, out: &mut BitPlaneMut) {
        let (w, h) = (self.width, self.height);
        let n = words_per_row(w);
        let border = disc.reach();
        let mask = last_word_mask(w);
        for y in 0..h {
            let blocked_row = (y as i32) < border || (y as i32) >= h as i32 - border;
            let row_out = out.row_mut(y);
            row_out.fill(0);
            if blocked_row || w as i32 <= 2 * border {
                continue;
            }
            for dy in -disc.reach()..=disc.reach() {
                let Some(hw) = disc.half_width(dy) else { continue };
                let yy = (y as i32 + dy) as usize; // in range: border rows were skipped
                let runs = &self.runs[self.row_start[yy] as usize..self.row_start[yy + 1] as usize];
                for v in runs {
                    set_run(row_out, w, i32::from(v.start) - hw, i32::from(v.end) - 1 + hw);
                }
            }
            for d in row_out.iter_mut() {
                *d = !*d;
            }
            row_out[n - 1] &= mask;
            // the border bands (within the disc's reach of the outside)
            let b = border as usize;
            for x in (0..b).chain(w - b..w) {
                row_out[x / 64] &= !(1u64 << (x % 64));
            }
        }
    }
}

/// Blocks of the coarse plane along a side of `px` pixels.
fn coarse_dims(px: usize) -> usize {
    px.div_ceil(super::sure::COARSE_PX)
}

#[cfg(test)]
#[path = "grown_tests.rs"]
mod grown_tests;
