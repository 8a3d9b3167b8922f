//! The sure pixels kept as run-length rows, for a controller.
//!
//! The sure clear and sure blocked planes are built once, in Step A, and only read from then on
//! (the exact test's index, [`SurePixels`]); like the region and the coverable set they are a
//! few runs a row (640 x 640, 03_001: 2 x 51 200 B as bits; 1 174 and 1 817 runs, 17 096 B with
//! their row starts, as runs). [`SurePixels::build_runs`] builds each plane as bits in a
//! plane the caller lends (Step A: the covered-area plane, idle between the speck filter and
//! the c-space), then encodes it ([`RunRows::encode`]); the coarse plane stays bits (1.3 KiB
//! for 640 x 640). The blocked plane is kept as the runs of the pixels *not* sure blocked: the
//! outside of the map is sure blocked at both ends of every row, two runs a row that are one
//! gap less in the complement. A row's scan answers from the runs as from the bits
//! ([`RunRows::all_set`], [`RunRows::unset_span`]), so every test answers the same.
//!
//! The runs are counted from the map ([`crate::plan::step_a_counts`]): a map with more than the
//! layout counted fails with the capacity error of [`Buffer::SurePlanes`], never a wrong
//! answer.

use crate::error::{Buffer, CapacityError};
use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use crate::grid::morph::last_word_mask;
use crate::grid::runrows::{count_runs, count_unset_runs, run_rows_words, Plane, RunRows};

use super::sure::{blocked_into, clear_into, coarse_words, fill_coarse, COARSE_PX};
use super::{Obstacles, SurePixels};

/// Runs of the two sure planes of a map ([`crate::plan::step_a_counts`] counts them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SureRuns {
    /// Runs of the sure clear plane.
    pub clear: usize,
    /// Runs of the pixels not sure blocked (what is kept of the sure blocked plane: the map's
    /// outside, sure blocked at both ends of every row, is no run then).
    pub blocked: usize,
}

/// `u64` words the sure pixels of a `width` x `height` map take as run-length rows of `runs`:
/// the coarse plane, then the clear and the blocked plane's rows.
pub const fn sure_run_words(width: usize, height: usize, runs: SureRuns) -> usize {
    coarse_words(width, height)
        + run_rows_words(height, runs.clear)
        + run_rows_words(height, runs.blocked)
}

impl<'a> SurePixels<'a> {
    /// The sure pixels of `free` at clearance radius `r`, as [`Self::build`] makes them, kept
    /// as run-length rows in `words` ([`sure_run_words`] of the map's runs): each plane built
    /// as bits in `temp` (a plane of the map's size, overwritten) and encoded. A capacity error
    /// of [`Buffer::SurePlanes`] when the runs do not fit `words` (of [`Buffer::CoverPlane`]
    /// when `temp` is not a plane). Not inlined: Step A's frame stays within the 1 KiB budget.
    #[inline(never)]
    pub fn build_runs(
        free: &BitPlane,
        r: f32,
        words: &'a mut [u64],
        temp: &mut [u64],
    ) -> Result<SurePixels<'a>, CapacityError> {
        let (w, h) = (free.width(), free.height());
        let pw = plane_words(w, h);
        CapacityError::check(Buffer::CoverPlane, pw, temp.len())?;
        let capacity = words.len();
        let gn = coarse_words(w, h);
        CapacityError::check(Buffer::SurePlanes, gn, capacity)?;
        let (gw, gh) = (w.div_ceil(COARSE_PX), h.div_ceil(COARSE_PX));
        let misfit = CapacityError { buffer: Buffer::SurePlanes, needed: gn, capacity: 0 };
        let (gwords, rest) = words.split_at_mut(gn);
        let temp = &mut temp[..pw];
        // the clear plane and the coarse plane of it
        {
            let mut bits = BitPlaneMut::new(w, h, &mut *temp).ok_or(misfit)?;
            clear_into(free, r, &mut bits);
            let mut coarse = BitPlaneMut::new(gw, gh, &mut *gwords).ok_or(misfit)?;
            fill_coarse(&bits.view(), &mut coarse);
        }
        let bits = BitPlane::new(w, h, temp).ok_or(misfit)?;
        let cn = run_rows_words(h, count_runs(&bits));
        let short =
            |more: usize| CapacityError { buffer: Buffer::SurePlanes, needed: more, capacity };
        if cn > rest.len() {
            // the whole need: the blocked plane's runs too
            let mut bits = BitPlaneMut::new(w, h, &mut *temp).ok_or(misfit)?;
            not_blocked_into(free, r, &mut bits);
            return Err(short(gn + cn + run_rows_words(h, count_runs(&bits.view()))));
        }
        let (cwords, bwords) = rest.split_at_mut(cn);
        let clear = RunRows::encode(&bits, cwords, Buffer::SurePlanes)?;
        // the blocked plane, in the same bits, kept as the runs of the pixels *not* sure
        // blocked: a row's outside-of-the-map runs at both ends are not runs then (one run a
        // row less)
        {
            let mut bits = BitPlaneMut::new(w, h, &mut *temp).ok_or(misfit)?;
            not_blocked_into(free, r, &mut bits);
        }
        let bits = BitPlane::new(w, h, temp).ok_or(misfit)?;
        let blocked = RunRows::encode(&bits, bwords, Buffer::SurePlanes)
            .map_err(|e| short(gn + cn + e.needed))?;
        let coarse = BitPlane::new(gw, gh, gwords).ok_or(misfit)?;
        Ok(SurePixels::from_planes(Plane::Runs(clear), Plane::Runs(blocked), coarse, r))
    }

    /// The runs of the two planes as [`Self::build_runs`] keeps them (the sure clear pixels,
    /// the pixels not sure blocked), from bits or run-length rows alike.
    pub fn runs(&self) -> SureRuns {
        let clear = match &self.clear {
            Plane::Bits(bits) => count_runs(bits),
            Plane::Runs(runs) => runs.runs(),
        };
        let blocked = match &self.blocked {
            Plane::Bits(bits) => count_unset_runs(bits),
            Plane::Runs(not_blocked) => not_blocked.runs(),
        };
        SureRuns { clear, blocked }
    }
}

impl Obstacles<'_> {
    /// The runs of the sure pixels' planes ([`SurePixels::runs`]), if these obstacles have
    /// them: what a controller's layout counts ([`crate::plan::step_a_counts`]).
    pub fn sure_runs(&self) -> Option<SureRuns> {
        self.sure.as_ref().map(SurePixels::runs)
    }
}

/// The pixels of `free` not sure blocked at radius `r` into `out`: [`blocked_into`] inverted
/// within the map's width (padding bits clear).
fn not_blocked_into(free: &BitPlane, r: f32, out: &mut BitPlaneMut) {
    blocked_into(free, r, out);
    let (w, h) = (free.width(), free.height());
    let mask = last_word_mask(w);
    for y in 0..h {
        let row = out.row_mut(y);
        for v in row.iter_mut() {
            *v = !*v;
        }
        if let Some(last) = row.last_mut() {
            *last &= mask;
        }
    }
}

#[cfg(test)]
#[path = "sure_runs_tests.rs"]
mod tests;
