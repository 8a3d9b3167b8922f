//! Sure pixels: two bit planes that settle most clearance tests before any run is measured.
//!
//! At one clearance radius `r`, a pixel is
//! - *sure clear* when every point of its closed square is at least `r +` [`SURE_MARGIN_PX`] from
//!   every obstacle square and from the outside of the map (the least distance between two grid
//!   squares is between their nearest corners, so this is a dilation of the obstacles by
//!   [`Disc::squares`]);
//! - *sure blocked* when every point of its closed square is closer than `r -` [`SURE_MARGIN_PX`]
//!   to an obstacle square or to the outside: its centre is closer than that minus half the
//!   square's diagonal ([`Disc::clearance`] at the smaller radius; a sufficient condition).
//!
//! A segment (or a box) lies in the union of the closed squares it touches. If they are all sure
//! clear, every point of it clears `r` with the margin to spare; if one is sure blocked, some
//! point of it is closer than `r` by the margin. Either way the exact test
//! ([`super::Obstacles`]) would answer the same: its rounding (about 1e-11 px, 1e-9 px of slack
//! in its quick acceptance) is far below the margin, and so is the rounding of the squares
//! found here (a square missed or added by rounding is touched within 1e-12 px). Only the
//! segments that touch neither kind alone (those passing within the margin band of the
//! clearance boundary, or in the one-pixel band where neither condition is decided) are
//! measured exactly, run by run.
//!
//! A long segment first looks at a coarse plane (a bit per 8 x 8 block whose pixels are all
//! sure clear) and skips the rows of each band of blocks it finds all clear.
//!
//! # Memory
//! Two bit planes of the map and the coarse plane, in caller memory ([`sure_words`]): 101.3 KiB
//! for a 640 x 640 map, 7.2 KiB for 120 x 222, 3.9 MiB for 4000 x 4000. A controller keeps
//! the two planes as run-length rows instead ([`SurePixels::build_runs`], `sure_runs.rs`: a few
//! runs a row; 640 x 640, 03_001: 1 174 and 1 817 runs, 18 376 B with the coarse plane), the same
//! pixels.

use crate::error::{Buffer, CapacityError};
use crate::grid::bitplane::{plane_words, words_per_row, BitPlane, BitPlaneMut};
use crate::grid::morph::{erode_free, Disc};
use crate::grid::runrows::Plane;

use super::{Obstacles, BLOCK_PX};

/// How far inside (sure clear) or beyond (sure blocked) the clearance radius a pixel must be,
/// px: far above every rounding of the exact test and of the square walk, and above the
/// [`crate::segments::LANE_INSET_PX`] by which lane cutting widens the radius.
pub const SURE_MARGIN_PX: f64 = 0.01;

/// Radii (px) within this of the one the planes were built for are answered from them: the
/// margin less this still dwarfs every rounding.
const SURE_REACH_PX: f64 = 0.002;

/// Half the diagonal of a pixel square: the farthest a point of the square lies from its
/// centre (the rounding of the smaller radius to `f32` is far within the margin).
const HALF_DIAGONAL_PX: f64 = core::f64::consts::FRAC_1_SQRT_2;

/// Side of the blocks of [`SurePixels`]' coarse plane, px.
pub(super) const COARSE_PX: usize = 8;

/// `u64` words of the coarse plane of a `width` x `height` map.
pub(super) const fn coarse_words(width: usize, height: usize) -> usize {
    plane_words(width.div_ceil(COARSE_PX), height.div_ceil(COARSE_PX))
}

/// The coarse plane of `clear` into `coarse`: a block whose every pixel is sure clear (blocks
/// the map's edge cuts are not: their pixels are near the outside anyway).
pub(super) fn fill_coarse(clear: &BitPlane, coarse: &mut BitPlaneMut) {
    coarse.clear();
    for by in 0..clear.height() / COARSE_PX {
        for bx in 0..clear.width() / COARSE_PX {
            let (x0, y0) = (bx * COARSE_PX, by * COARSE_PX);
            let full = (y0..y0 + COARSE_PX).all(|y| {
                let byte = clear.row(y)[x0 / 64] >> (x0 % 64) & 0xff;
                byte == 0xff
            });
            if full {
                coarse.set(bx as i32, by as i32, true);
            }
        }
    }
}

/// `u64` words the planes of a `width` x `height` map take: the two planes and the coarse one.
pub const fn sure_words(width: usize, height: usize) -> usize {
    2 * plane_words(width, height)
        + plane_words(width.div_ceil(COARSE_PX), height.div_ceil(COARSE_PX))
}

/// What the sure pixels say about a segment or a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Every point clears the radius.
    Clear,
    /// Some point is closer than the radius.
    Blocked,
    /// Not settled: measure it.
    Open,
}

/// How [`SurePixels::walk`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Walk {
    /// The planes do not answer (another radius, or the segment reaches the outside).
    Unanswered,
    /// Every square touched is sure clear (no patch was given).
    Clear,
    /// A sure blocked square is touched, or a patch failed.
    Blocked,
    /// Every patch passed.
    Passed,
}

/// How [`SurePixels::walk`] groups the squares that are not sure clear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Grouping {
    /// In patches of nearby rows and a bounded hull (a run may fall in two patches' reach).
    Near,
    /// All in one patch (each run within reach of them is met once).
    One,
}

/// Squares of rows `y0..=y1`, columns `c0..=c1`: the hull of some of the squares a segment
/// touches that are not sure clear. The runs that can come within the radius plus
/// [`SURE_MARGIN_PX`] of them lie within [`patch_reach`] rows and columns of the hull.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Patch {
    pub(crate) y0: usize,
    pub(crate) y1: usize,
    pub(crate) c0: usize,
    pub(crate) c1: usize,
}

/// Rows and columns (whole px) beyond a patch within which the runs that may come closer than
/// `r` plus [`SURE_MARGIN_PX`] to it lie: a square `k` rows away is `k - 1` away, so `k` up to
/// `ceil(r + margin)` (and a millionth of a pixel more, for a point of the segment that lies
/// in a square of the patch only up to rounding).
pub(crate) fn patch_reach(r: f64) -> usize {
    libm::ceil(r + SURE_MARGIN_PX + 1e-6) as usize
}

/// Widest hull of a [`Grouping::Near`] patch, in [`patch_reach`]es: wider, a new patch starts
/// (a long segment along a wall gets several small windows rather than one over all of it).
const PATCH_SPAN_REACHES: usize = 4;

/// One row of the squares a segment touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Row {
    Clear,
    Blocked,
    /// The first and last square that is not sure clear.
    Open(usize, usize),
}

/// The sure clear and sure blocked pixels of a map at one clearance radius (see the module
/// docs).
#[derive(Clone, Copy, Debug)]
pub struct SurePixels<'a> {
    /// The sure clear pixels: bits, or run-length rows ([`Self::build_runs`]).
    pub(super) clear: Plane<'a>,
    /// The sure blocked pixels as bits, or (`Plane::Runs`) the run-length rows of the pixels
    /// *not* sure blocked ([`Self::build_runs`]: a run a row fewer).
    pub(super) blocked: Plane<'a>,
    /// Blocks of [`COARSE_PX`] x [`COARSE_PX`] pixels all sure clear: a long segment skips
    /// their rows without a look at its squares.
    pub(super) coarse: BitPlane<'a>,
    /// The radius the planes were built for.
    r: f64,
    /// [`patch_reach`] of that radius (a `ceil` per test saved).
    reach: usize,
}

impl<'a> SurePixels<'a> {
    /// The sure pixels of `free` (bit = free pixel) at clearance radius `r`, in `words`
    /// ([`sure_words`]).
    pub fn build(
        free: &BitPlane,
        r: f32,
        words: &'a mut [u64],
    ) -> Result<SurePixels<'a>, CapacityError> {
        let (w, h) = (free.width(), free.height());
        let pw = plane_words(w, h);
        let (gw, gh) = (w.div_ceil(COARSE_PX), h.div_ceil(COARSE_PX));
        let needed = sure_words(w, h);
        CapacityError::check(Buffer::SurePlanes, needed, words.len())?;
        let (cw, rest) = words[..needed].split_at_mut(pw);
        let (bw, gwords) = rest.split_at_mut(pw);
        let misfit = CapacityError { buffer: Buffer::SurePlanes, needed, capacity: 0 };
        {
            // (both planes are `pw` words: they always fit)
            let mut clear = BitPlaneMut::new(w, h, &mut *cw).ok_or(misfit)?;
            clear_into(free, r, &mut clear);
            let mut blocked = BitPlaneMut::new(w, h, &mut *bw).ok_or(misfit)?;
            blocked_into(free, r, &mut blocked);
            let mut coarse = BitPlaneMut::new(gw, gh, &mut *gwords).ok_or(misfit)?;
            fill_coarse(&clear.view(), &mut coarse);
        }
        Ok(SurePixels {
            clear: Plane::Bits(BitPlane::new(w, h, cw).ok_or(misfit)?),
            blocked: Plane::Bits(BitPlane::new(w, h, bw).ok_or(misfit)?),
            coarse: BitPlane::new(gw, gh, gwords).ok_or(misfit)?,
            r: f64::from(r),
            reach: patch_reach(f64::from(r)),
        })
    }

    /// Planes made elsewhere for radius `r` (`grown.rs`, `sure_runs.rs`: they must keep the
    /// definitions).
    pub(super) fn from_planes(
        clear: Plane<'a>,
        blocked: Plane<'a>,
        coarse: BitPlane<'a>,
        r: f32,
    ) -> SurePixels<'a> {
        let r = f64::from(r);
        SurePixels { clear, blocked, coarse, r, reach: patch_reach(r) }
    }

    /// The radius the planes were built for.
    pub(super) fn radius(&self) -> f64 {
        self.r
    }

    /// Whether the planes answer for radius `r`.
    fn answers(&self, r: f64) -> bool {
        (r - self.r).abs() <= SURE_REACH_PX
    }

    /// [`patch_reach`]`(r)`, without its `ceil` at the planes' own radius.
    #[inline]
    pub(crate) fn reach(&self, r: f64) -> usize {
        if r == self.r {
            self.reach
        } else {
            patch_reach(r)
        }
    }

    /// Walks the closed squares the segment `a`-`b` (finite coordinates) touches, row by row,
    /// for radius `r`, and hands the squares that are not sure clear to `patch` in groups (each
    /// with its hull); a `false` from `patch` ends the walk with [`Walk::Blocked`]. A sure
    /// blocked square ends it so too when `stop_at_blocked` (else it counts as not sure clear).
    /// `grouping`: how the squares are grouped ([`Grouping`]).
    pub(crate) fn walk(
        &self,
        a: (f64, f64),
        b: (f64, f64),
        r: f64,
        grouping: Grouping,
        stop_at_blocked: bool,
        mut patch: impl FnMut(Patch) -> bool,
    ) -> Walk {
        if !self.answers(r) {
            return Walk::Unanswered;
        }
        let width = self.clear.width();
        let (w, h) = (width as f64, self.clear.height() as f64);
        let (xmin, xmax) = (a.0.min(b.0), a.0.max(b.0));
        let (ymin, ymax) = (a.1.min(b.1), a.1.max(b.1));
        if !(xmin >= 0.0 && ymin >= 0.0 && xmax < w && ymax < h) {
            return Walk::Unanswered; // reaches the outside: the exact test says so
        }
        let reach = self.reach(r);
        let mut open: Option<Patch> = None;
        let mut given = false;
        // x along the segment as a function of y (rounding moves a square's edge by 1e-12 px at
        // most: a square missed or added so is touched within that, which the margin covers)
        let slope = if b.1 != a.1 { (b.0 - a.0) / (b.1 - a.1) } else { 0.0 };
        let x_at = |y: f64| if b.1 != a.1 { a.0 + (y - a.1) * slope } else { a.0 };
        let (ya, yb) = (ymin as usize, ymax as usize);
        let mut next = ya;
        while next <= yb {
            let y = next;
            next += 1;
            if y == ya || y % COARSE_PX == 0 {
                // a band of rows within one row of blocks: skipped if every block it touches
                // is all sure clear (the squares of each row lie within the band's x-range)
                let band_end = (y / COARSE_PX + 1) * COARSE_PX; // exclusive
                let (p, q) = (x_at((y as f64).max(ymin)), x_at((band_end as f64).min(ymax)));
                let (xl, xh) = if b.1 == a.1 {
                    (xmin, xmax)
                } else {
                    (p.min(q).max(xmin), p.max(q).min(xmax))
                };
                if self.coarse_clear(y / COARSE_PX, xl, xh) {
                    // the band's rows are skipped: the next row looked at starts a band
                    next = band_end;
                    continue;
                }
            }
            let yf = y as f64;
            // the part of the segment in the row's closed strip, and the squares it touches
            let (xl, xh) = if b.1 == a.1 {
                (xmin, xmax)
            } else {
                let (p, q) = (x_at(yf.max(ymin)), x_at((yf + 1.0).min(ymax)));
                (p.min(q).max(xmin), p.max(q).min(xmax))
            };
            let c0 = (xl.max(0.0) as usize).min(width - 1);
            let c1 = (xh.max(0.0) as usize).min(width - 1);
            let Some((n0, n1)) = (match self.row_scan(y, c0, c1) {
                Row::Clear => None,
                Row::Blocked if stop_at_blocked => return Walk::Blocked,
                Row::Blocked => Some((c0, c1)),
                Row::Open(n0, n1) => Some((n0, n1)),
            }) else {
                continue;
            };
            let here = Patch { y0: y, y1: y, c0: n0, c1: n1 };
            open = Some(match open {
                None => here,
                Some(p) => {
                    let (c0, c1) = (p.c0.min(n0), p.c1.max(n1));
                    let near = y - p.y1 <= 2 * reach && c1 - c0 <= PATCH_SPAN_REACHES * reach;
                    if grouping == Grouping::One || near {
                        Patch { y0: p.y0, y1: y, c0, c1 }
                    } else {
                        given = true;
                        if !patch(p) {
                            return Walk::Blocked;
                        }
                        here
                    }
                }
            });
        }
        match open {
            None if !given => Walk::Clear,
            None => Walk::Passed,
            Some(p) if patch(p) => Walk::Passed,
            Some(_) => Walk::Blocked,
        }
    }

    /// The verdict on the box `[x0, x1] x [y0, y1]` at radius `r`.
    pub(crate) fn boxed(&self, x0: f64, y0: f64, x1: f64, y1: f64, r: f64) -> Verdict {
        let (w, h) = (self.clear.width() as f64, self.clear.height() as f64);
        if !(self.answers(r) && x0 >= 0.0 && y0 >= 0.0 && x1 < w && y1 < h) || x0 > x1 || y0 > y1 {
            return Verdict::Open;
        }
        let (c0, c1) = (x0 as usize, x1 as usize);
        let mut all_clear = true;
        for y in y0 as usize..=y1 as usize {
            match self.row_scan(y, c0, c1) {
                Row::Blocked => return Verdict::Blocked,
                Row::Open(..) => all_clear = false,
                Row::Clear => {}
            }
        }
        if all_clear {
            Verdict::Clear
        } else {
            Verdict::Open
        }
    }

    /// `true` if the blocks of block row `by` over columns `[xl, xh]` are all sure clear.
    fn coarse_clear(&self, by: usize, xl: f64, xh: f64) -> bool {
        let g = &self.coarse;
        if by >= g.height() {
            return false;
        }
        let (b0, b1) = (xl.max(0.0) as usize / COARSE_PX, xh.max(0.0) as usize / COARSE_PX);
        if b1 >= g.width() {
            return false;
        }
        let row = g.row(by);
        (b0..=b1).all(|bx| row[bx / 64] >> (bx % 64) & 1 == 1)
    }

    /// The squares `c0..=c1` of row `y`: all sure clear, one sure blocked, or the first and
    /// last that are not sure clear. Bit planes here; run-length rows (or a grown bit plane
    /// beside them) in [`row_scan_planes`], not inlined.
    #[inline]
    pub(super) fn row_scan(&self, y: usize, c0: usize, c1: usize) -> Row {
        let (Plane::Bits(clear), Plane::Bits(blocked)) = (&self.clear, &self.blocked) else {
            return row_scan_planes(&self.clear, &self.blocked, y, c0, c1);
        };
        let at = y * clear.stride();
        let (w0, w1) = (at + c0 / 64, at + c1 / 64);
        let (clear, blocked) = (&clear.words()[w0..=w1], &blocked.words()[w0..=w1]);
        if w0 == w1 {
            // one word (most segments' rows)
            let mask = (u64::MAX << (c0 % 64)) & (u64::MAX >> (63 - c1 % 64));
            let open = !clear[0] & mask;
            return if blocked[0] & mask != 0 {
                Row::Blocked
            } else if open == 0 {
                Row::Clear
            } else {
                let base = c0 & !63;
                Row::Open(
                    base + open.trailing_zeros() as usize,
                    base + 63 - open.leading_zeros() as usize,
                )
            };
        }
        let (w0, w1) = (c0 / 64, c1 / 64);
        let mut first = None;
        let mut last = 0;
        for (k, wi) in (w0..=w1).enumerate() {
            let lo = if wi == w0 { u64::MAX << (c0 % 64) } else { u64::MAX };
            let hi = if wi == w1 { u64::MAX >> (63 - c1 % 64) } else { u64::MAX };
            let mask = lo & hi;
            if blocked[k] & mask != 0 {
                return Row::Blocked;
            }
            let open = !clear[k] & mask;
            if open != 0 {
                first = first.or(Some(wi * 64 + open.trailing_zeros() as usize));
                last = wi * 64 + 63 - open.leading_zeros() as usize;
            }
        }
        match first {
            None => Row::Clear,
            Some(f) => Row::Open(f, last),
        }
    }
}

/// The sure clear pixels of `free` at radius `r` into `out` (a plane of the map's size): the
/// obstacle squares and the outside dilated by [`Disc::squares`] of `r` plus the margin.
pub(super) fn clear_into(free: &BitPlane, r: f32, out: &mut BitPlaneMut) {
    erode_free(free, &Disc::squares(r + SURE_MARGIN_PX as f32), out);
}

/// The sure blocked pixels of `free` at radius `r` into `out`: the c-space at the smaller
/// radius, inverted (a radius at or below zero marks nothing: sure blocked then stays empty).
pub(super) fn blocked_into(free: &BitPlane, r: f32, out: &mut BitPlaneMut) {
    let (w, h) = (free.width(), free.height());
    let rb = (f64::from(r) - SURE_MARGIN_PX - HALF_DIAGONAL_PX) as f32;
    if rb > 0.0 {
        erode_free(free, &Disc::clearance(rb), out);
        let mask = crate::grid::morph::last_word_mask(w);
        let n = words_per_row(w);
        for y in 0..h {
            let row = out.row_mut(y);
            for v in row.iter_mut() {
                *v = !*v;
            }
            row[n - 1] &= mask;
        }
    } else {
        out.clear();
    }
}

/// [`SurePixels::row_scan`] over planes either of which may be run-length rows (the same
/// answer as over their bits). The clear squares first: a sure clear square is never sure
/// blocked (every point of it clears `r +` [`SURE_MARGIN_PX`], where a sure blocked one has a
/// point closer than `r -` [`SURE_MARGIN_PX`]; at a grown radius the clear squares clear more),
/// so a row all sure clear is [`Row::Clear`] without a look at the blocked plane, as the bit
/// scan finds it. Not inlined: the walk keeps one call here beside the bit planes' scan.
#[inline(never)]
fn row_scan_planes(clear: &Plane, blocked: &Plane, y: usize, c0: usize, c1: usize) -> Row {
    let open = match clear {
        Plane::Runs(c) => c.unset_span(y, c0, c1 + 1),
        Plane::Bits(c) => {
            let row = c.row(y);
            let open = |wi: usize| !row[wi] & span_mask(wi, c0, c1);
            let first = (c0 / 64..=c1 / 64).find(|&wi| open(wi) != 0);
            first.map(|f| {
                let l = (f..=c1 / 64).rev().find(|&wi| open(wi) != 0).unwrap_or(f);
                (
                    f * 64 + open(f).trailing_zeros() as usize,
                    l * 64 + 63 - open(l).leading_zeros() as usize,
                )
            })
        }
    };
    let Some((f, l)) = open else { return Row::Clear };
    // the sure blocked squares lie among the open ones (`f..=l`)
    let blocked = match blocked {
        Plane::Runs(not_blocked) => !not_blocked.all_set(y, f, l + 1),
        Plane::Bits(b) => (f / 64..=l / 64).any(|wi| b.row(y)[wi] & span_mask(wi, f, l) != 0),
    };
    if blocked {
        Row::Blocked
    } else {
        Row::Open(f, l)
    }
}

/// The bits of word `wi` of a row that fall in pixels `c0..=c1`.
#[inline]
fn span_mask(wi: usize, c0: usize, c1: usize) -> u64 {
    let lo = if wi == c0 / 64 { u64::MAX << (c0 % 64) } else { u64::MAX };
    let hi = if wi == c1 / 64 { u64::MAX >> (63 - c1 % 64) } else { u64::MAX };
    lo & hi
}

impl Obstacles<'_> {
    /// [`SurePixels::walk`] over the segment `a`-`b` at radius `r`, handing `f` the rectangle of
    /// every run within reach of the squares that are not sure clear (see [`Self::runs_of`]).
    pub(super) fn sure_walk(
        &self,
        a: (f64, f64),
        b: (f64, f64),
        r: f64,
        grouping: Grouping,
        stop_at_blocked: bool,
        mut f: impl FnMut(f64, f64, f64, f64) -> bool,
    ) -> Walk {
        let Some(sure) = &self.sure else { return Walk::Unanswered };
        sure.walk(a, b, r, grouping, stop_at_blocked, |p| self.runs_of(sure, p, r, &mut f))
    }

    /// Calls `f(x0, y0, x1, y1)` for the rectangle of every run within [`patch_reach`] of the
    /// patch `p`: among them every run closer than `r` plus [`SURE_MARGIN_PX`] to the segment
    /// whose squares the patch holds, since the segment's other squares are sure clear (the
    /// runs left out would pass any test at `r`: leaving them out changes no answer). Stops
    /// when `f` returns `false`, and then returns `false`.
    fn runs_of(
        &self,
        sure: &SurePixels,
        p: Patch,
        r: f64,
        mut f: impl FnMut(f64, f64, f64, f64) -> bool,
    ) -> bool {
        let k = sure.reach(r);
        // whole columns: the runs with `end >= lo` and `start <= hi`, those with a square at
        // most `k` columns from the patch's (`end` is exclusive)
        let (lo, hi) = ((p.c0 + 1).saturating_sub(k), p.c1 + k);
        let k0 = lo.saturating_sub(1) / BLOCK_PX;
        if lo != 0 && k0 >= self.nb && self.nb != 0 {
            return true; // beyond every row's last block: no run reaches the patch
        }
        for y in p.y0.saturating_sub(k)..(p.y1 + k + 1).min(self.height) {
            let (rs, re) = (self.row_start[y] as usize, self.row_start[y + 1] as usize);
            let row = &self.runs[rs..re];
            // the first run reaching `lo` ([`Obstacles::first_reaching`], its block found once)
            let mut i = if lo == 0 {
                0
            } else if self.nb == 0 {
                row.iter().position(|v| usize::from(v.end) >= lo).unwrap_or(row.len())
            } else {
                usize::from(self.blocks[y * self.nb + k0])
            };
            while i < row.len() && usize::from(row[i].end) < lo {
                i += 1;
            }
            let yf = y as f64;
            while i < row.len() && usize::from(row[i].start) <= hi {
                let v = row[i];
                if !f(f64::from(v.start), yf, f64::from(v.end), yf + 1.0) {
                    return false;
                }
                i += 1;
            }
        }
        true
    }
}
