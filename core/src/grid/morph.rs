//! Row-wise binary morphology on bit planes: dilation by a disc, one row at a time.
//!
//! The disc is described by a half-width per row offset `dy` (see [`Disc`]), so the same
//! routine serves two distance conventions: the robot's clearance (distance from a pixel
//! centre to an obstacle pixel *square*) and coverage (distance between pixel *centres*).
//! Working a row at a time needs only two row buffers, never a per-pixel distance map.

use crate::error::PlanError;
use crate::grid::bitplane::{words_per_row, BitPlane, BitPlaneMut};

/// Widest map the row buffers support, in pixels.
pub const MAX_MAP_SIDE: usize = 8192;
/// `u64` words of one row buffer.
pub const MAX_ROW_WORDS: usize = MAX_MAP_SIDE / 64;
/// Rows a disc may reach on either side of its centre, plus one: the bound of [`Disc::build`]'s
/// scan.
pub const MAX_DISC_RADIUS: usize = 512;
/// Largest radius a [`Disc`] takes, px (its rows then reach at most `MAX_DISC_RADIUS - 1`
/// pixels). The planner refuses a robot whose discs would be larger
/// ([`crate::plan::PlanError::RobotTooLarge`]) rather than plan with a smaller one.
pub const MAX_RADIUS_PX: f32 = (MAX_DISC_RADIUS - 1) as f32;
/// Rows of a disc whose half-widths a [`Disc`] holds in a table (`|dy| < DISC_TABLE`: discs up
/// to this radius, robots up to twice it wide); farther rows compute theirs by the same rule
/// when asked. A table of every row (`2 MAX_DISC_RADIUS + 1` of them) would be 2 KiB in every
/// frame that holds a disc.
pub const DISC_TABLE: usize = 128;

/// A row buffer.
pub type RowBuf = [u64; MAX_ROW_WORDS];

/// A digital disc: for each row offset `dy` in `-reach..=reach`, the half-width `hw` such that
/// the pixels `x - hw ..= x + hw` of row `y + dy` lie within the disc around pixel `(x, y)`.
///
/// The disc is symmetric: the half-width depends on `|dy|` only.
#[derive(Clone, Debug)]
pub struct Disc {
    reach: i32,
    /// The squared radius.
    r2: f32,
    /// Between what the distance is measured.
    measure: Measure,
    /// Half-widths of rows `|dy| < DISC_TABLE` (`-1`: the row is outside).
    table: [i16; DISC_TABLE],
}

/// The distance conventions of a [`Disc`]: between which parts of two pixels `d` columns (or
/// rows) apart the gap along an axis is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Measure {
    /// Centre to centre: `d`; inside when within the radius ([`Disc::centres`]).
    Centres,
    /// Centre to square: `max(0, d - 0.5)`; inside when strictly closer ([`Disc::clearance`]).
    CentreToSquare,
    /// Square to square: `max(0, d - 1)`; inside when strictly closer ([`Disc::squares`]).
    SquareToSquare,
}

impl Disc {
    /// Pixels whose *square* comes closer than `radius` to the centre of pixel `(x, y)`:
    /// the obstacles that forbid the robot's centre on `(x, y)`. Touching (distance exactly
    /// `radius`) is allowed.
    pub fn clearance(radius: f32) -> Self {
        Self::build(radius, Measure::CentreToSquare)
    }

    /// Pixels whose *centre* lies within `radius` (inclusive) of the centre of pixel `(x, y)`.
    pub fn centres(radius: f32) -> Self {
        Self::build(radius, Measure::Centres)
    }

    /// Pixels whose *square* comes closer than `radius` to the *square* of pixel `(x, y)`: the
    /// obstacles that keep some point of that square closer than `radius` (the least distance
    /// between two grid squares is the one between their nearest corners).
    pub fn squares(radius: f32) -> Self {
        Self::build(radius, Measure::SquareToSquare)
    }

    /// The gap along an axis to the pixel `d >= 0` pixels away, by the disc's [`Measure`].
    fn gap(&self, d: i32) -> f32 {
        match self.measure {
            Measure::Centres => d as f32,
            Measure::CentreToSquare if d == 0 => 0.0,
            Measure::CentreToSquare => d as f32 - 0.5,
            Measure::SquareToSquare => (d - 1).max(0) as f32,
        }
    }

    /// Whether the pixel `(gx, gy)` gaps away lies inside.
    fn inside(&self, gx: f32, gy: f32) -> bool {
        if self.measure == Measure::Centres {
            gx * gx + gy * gy <= self.r2 + 1e-4
        } else {
            gx * gx + gy * gy < self.r2
        }
    }

    /// `true` if a disc of `radius` px can be built as asked: `0 <= radius <=`
    /// [`MAX_RADIUS_PX`]. A disc of a larger radius would be cut to that one, and a robot
    /// planned with it would get a wrong plan (c-space, coverage) instead of an error: the
    /// planner checks its largest radius with [`check_radius`] first.
    pub fn fits(radius: f32) -> bool {
        (0.0..=MAX_RADIUS_PX).contains(&radius)
    }

    /// A disc of `radius`, which [`Disc::fits`] (the planner checks that first; a negative
    /// radius is taken as 0, a radius beyond [`MAX_RADIUS_PX`] as that radius).
    fn build(radius: f32, measure: Measure) -> Self {
        debug_assert!(Self::fits(radius.max(0.0)), "disc radius {radius} px beyond the limit");
        let r = radius.clamp(0.0, MAX_RADIUS_PX);
        let mut disc = Self { reach: 0, r2: r * r, measure, table: [-1; DISC_TABLE] };
        let mut reach = 0;
        while reach + 1 < MAX_DISC_RADIUS as i32 && disc.inside(disc.gap(reach + 1), 0.0) {
            reach += 1;
        }
        disc.reach = reach;
        for ady in 0..=reach.min(DISC_TABLE as i32 - 1) {
            disc.table[ady as usize] = disc.row_half_width(ady) as i16;
        }
        disc
    }

    /// The half-width of row `|dy| = ady <= reach` by the rule: the largest `hw <= reach` with
    /// every pixel `0..=hw` of the row inside, `-1` for none. Inside-ness falls with `hw` (the
    /// gap grows, rounding keeps the order), so a bisection finds the last pixel inside.
    fn row_half_width(&self, ady: i32) -> i32 {
        let gy = self.gap(ady);
        // invariant: pixel `lo` inside (or lo = -1), pixel `hi` outside (or hi = reach + 1)
        let (mut lo, mut hi) = (-1, self.reach + 1);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.inside(self.gap(mid), gy) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Largest `|dy|` (and `|dx|`) the disc reaches.
    pub fn reach(&self) -> i32 {
        self.reach
    }

    /// Half-width of the disc at row offset `dy`, or `None` if that row is outside the disc.
    pub fn half_width(&self, dy: i32) -> Option<i32> {
        if dy.abs() > self.reach {
            return None;
        }
        let ady = dy.abs();
        let hw = match self.table.get(ady as usize) {
            Some(&hw) => i32::from(hw),
            None => self.row_half_width(ady),
        };
        (hw >= 0).then_some(hw)
    }
}

/// `Ok` if a disc of `radius_px` [`Disc::fits`]; else the error that names the limit.
pub fn check_radius(radius_px: f32) -> Result<(), PlanError> {
    if Disc::fits(radius_px) {
        Ok(())
    } else {
        Err(PlanError::RobotTooLarge { radius_px, max_radius_px: MAX_RADIUS_PX })
    }
}

/// ORs into `out` the dilation of `src` by the window `[x - hw, x + hw]`, run by run (rows of
/// maps are mostly long runs, so this touches few words). `width` bounds the output. Bits
/// outside the row count as unset.
pub fn dilate_row_or(src: &[u64], hw: usize, out: &mut [u64], width: usize) {
    dilate_row_or_by(src.len(), |i| src[i], hw, out, width);
}

/// [`dilate_row_or`] of the row whose `n` words `word(i)` gives (an inverted row, say, without a
/// buffer to hold it).
pub fn dilate_row_or_by<W: Fn(usize) -> u64>(
    n: usize,
    word: W,
    hw: usize,
    out: &mut [u64],
    width: usize,
) {
    for_each_run_by(n, word, |s, e| {
        set_run(out, width, s as i32 - hw as i32, e as i32 + hw as i32)
    });
}

/// Calls `f(start, end)` (inclusive) for every run of set bits of a row of words.
pub fn for_each_run<F: FnMut(usize, usize)>(row: &[u64], f: F) {
    for_each_run_by(row.len(), |i| row[i], f);
}

/// [`for_each_run`] of the row whose `n` words `word(i)` gives.
pub fn for_each_run_by<W: Fn(usize) -> u64, F: FnMut(usize, usize)>(n: usize, at: W, mut f: F) {
    let mut wi = 0;
    let mut bit = 0u32; // bits below `bit` of at(wi) are done
    while wi < n {
        let word = if bit >= 64 { 0 } else { at(wi) & (u64::MAX << bit) };
        if word == 0 {
            wi += 1;
            bit = 0;
            continue;
        }
        let start_bit = word.trailing_zeros();
        let start = wi * 64 + start_bit as usize;
        // extend over ones
        let mut ew = wi;
        let mut ones = (at(ew) >> start_bit).trailing_ones() + start_bit;
        while ones == 64 && ew + 1 < n {
            ew += 1;
            ones = at(ew).trailing_ones();
        }
        let end = ew * 64 + ones as usize - 1;
        f(start, end);
        wi = ew;
        bit = ones;
    }
}

/// Mask of the valid bits of the last word of a row `width` pixels wide.
pub fn last_word_mask(width: usize) -> u64 {
    match width % 64 {
        0 => u64::MAX,
        r => (1u64 << r) - 1,
    }
}

/// Sets bits `x0 ..= x1` (clipped to the row) of a row of words.
pub fn set_run(row: &mut [u64], width: usize, x0: i32, x1: i32) {
    let x0 = x0.max(0) as usize;
    if x1 < 0 {
        return;
    }
    let x1 = (x1 as usize).min(width.saturating_sub(1));
    if x0 > x1 || width == 0 {
        return;
    }
    let (w0, w1) = (x0 / 64, x1 / 64);
    let lo = u64::MAX << (x0 % 64);
    let hi = u64::MAX >> (63 - x1 % 64);
    if w0 == w1 {
        row[w0] |= lo & hi;
    } else {
        row[w0] |= lo;
        for w in &mut row[w0 + 1..w1] {
            *w = u64::MAX;
        }
        row[w1] |= hi;
    }
}

/// Computes into `out` row `y` of the dilation of `src` by `disc` (set bits grow). `tmp` is
/// scratch. Rows outside the plane count as empty.
pub fn dilated_row(src: &BitPlane, disc: &Disc, y: usize, out: &mut [u64]) {
    let n = words_per_row(src.width());
    out[..n].fill(0);
    dilated_row_or(src, disc, y, out);
}

/// ORs into `out` row `y` of the dilation of `src` by `disc` (as [`dilated_row`] computes it).
pub fn dilated_row_or(src: &BitPlane, disc: &Disc, y: usize, out: &mut [u64]) {
    let n = words_per_row(src.width());
    for dy in -disc.reach()..=disc.reach() {
        let yy = y as i32 + dy;
        if yy < 0 || yy as usize >= src.height() {
            continue;
        }
        if let Some(hw) = disc.half_width(dy) {
            dilate_row_or(src.row(yy as usize), hw as usize, &mut out[..n], src.width());
        }
    }
    out[n - 1] &= last_word_mask(src.width());
}

/// Writes into `out` the pixels of `free` (bit = 1: free pixel) whose `disc` holds no obstacle
/// pixel, the outside of the map counting as obstacle (rows and columns within the disc's reach
/// of the border are unset). Returns the number of pixels set. The obstacles are dilated row by
/// row into the output row, which is inverted at last.
pub fn erode_free(free: &BitPlane, disc: &Disc, out: &mut BitPlaneMut) -> u64 {
    let (w, h) = (free.width(), free.height());
    let n = words_per_row(w);
    // The border: columns/rows within `reach` of the outside are blocked (row dy = 0 reaches
    // farthest horizontally, and the disc is symmetric).
    let border = disc.reach();
    let mask = last_word_mask(w);
    let mut total = 0u64;
    for y in 0..h {
        let blocked_row = (y as i32) < border || (y as i32) >= h as i32 - border;
        let row_out = out.row_mut(y);
        if blocked_row || w as i32 <= 2 * border {
            row_out.fill(0);
            continue;
        }
        // the obstacles (the free row inverted) dilated into the output row, inverted at last
        row_out.fill(0);
        for dy in -disc.reach()..=disc.reach() {
            let Some(hw) = disc.half_width(dy) else { continue };
            let yy = (y as i32 + dy) as usize; // in range: border rows were skipped
            let src = free.row(yy);
            let obstacle = |i: usize| if i == n - 1 { !src[i] & mask } else { !src[i] };
            dilate_row_or_by(n, obstacle, hw as usize, row_out, w);
        }
        for d in row_out.iter_mut() {
            *d = !*d;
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
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn dilate_matches_brute_force() {
        let width = 200;
        let n = words_per_row(width);
        let mut src = [0u64; 4];
        for &x in &[0usize, 5, 63, 64, 130, 199] {
            src[x / 64] |= 1 << (x % 64);
        }
        for hw in [0usize, 1, 3, 8, 17, 70] {
            let mut out = [0u64; 4];
            dilate_row_or(&src[..n], hw, &mut out[..n], width);
            for x in 0..width {
                let want = (0..256).any(|s| {
                    src[s / 64] >> (s % 64) & 1 == 1
                        && (x as i64 - s as i64).unsigned_abs() as usize <= hw
                });
                let got = out[x / 64] >> (x % 64) & 1 == 1;
                assert_eq!(want, got, "hw {hw} x {x}");
            }
        }
    }

    #[test]
    fn disc_half_widths() {
        let d = Disc::centres(8.5);
        assert_eq!(d.reach(), 8);
        assert_eq!(d.half_width(0), Some(8));
        assert_eq!(d.half_width(8), Some(2)); // 2^2 + 8^2 = 68 <= 72.25
        let c = Disc::clearance(8.5);
        // a square 9 px away is at 8.5: touching is allowed
        assert_eq!(c.half_width(0), Some(8));
        assert_eq!(c.reach(), 8);
    }

    #[test]
    fn set_run_edges() {
        let mut row = [0u64; 3];
        set_run(&mut row, 150, 60, 130);
        for x in 0..192 {
            let got = row[x / 64] >> (x % 64) & 1 == 1;
            assert_eq!(got, (60..=130).contains(&x));
        }
    }

    /// The half-widths (tabled or bisected) against the rule as a plain scan, for radii within
    /// the table and past it.
    #[test]
    fn disc_rows_follow_the_rule() {
        for measure in [Measure::Centres, Measure::CentreToSquare, Measure::SquareToSquare] {
            for radius in [0.0f32, 0.4, 1.0, 3.5, 8.5, 17.3, 126.9, 127.5, 128.0, 200.25, 511.0] {
                let d = Disc::build(radius, measure);
                let r = radius;
                let gap = |k: i32| match measure {
                    Measure::Centres => k as f32,
                    Measure::CentreToSquare if k == 0 => 0.0,
                    Measure::CentreToSquare => k as f32 - 0.5,
                    Measure::SquareToSquare => (k - 1).max(0) as f32,
                };
                let strict = measure != Measure::Centres;
                let inside = |gx: f32, gy: f32| {
                    if strict {
                        gx * gx + gy * gy < r * r
                    } else {
                        gx * gx + gy * gy <= r * r + 1e-4
                    }
                };
                let mut reach = 0;
                while reach + 1 < MAX_DISC_RADIUS as i32 && inside(gap(reach + 1), 0.0) {
                    reach += 1;
                }
                assert_eq!(d.reach(), reach, "{radius} {measure:?}");
                for dy in -reach - 2..=reach + 2 {
                    let mut hw: i32 = -1;
                    if dy.abs() <= reach {
                        while hw < reach && inside(gap(hw + 1), gap(dy.abs())) {
                            hw += 1;
                        }
                    }
                    let want = (dy.abs() <= reach && hw >= 0).then_some(hw);
                    assert_eq!(d.half_width(dy), want, "radius {radius} {measure:?} dy {dy}");
                }
            }
        }
    }

    #[test]
    fn a_radius_beyond_the_limit_is_an_error_naming_it() {
        assert!(check_radius(MAX_RADIUS_PX).is_ok());
        assert!(check_radius(0.0).is_ok());
        let e = check_radius(515.0).unwrap_err();
        assert_eq!(e, PlanError::RobotTooLarge { radius_px: 515.0, max_radius_px: 511.0 });
        assert!(check_radius(f32::NAN).is_err());
        assert!(check_radius(-1.0).is_err());
        // The largest disc reaches its full radius: nothing is cut.
        assert_eq!(Disc::clearance(MAX_RADIUS_PX).reach(), MAX_DISC_RADIUS as i32 - 1);
        assert_eq!(Disc::centres(MAX_RADIUS_PX).reach(), MAX_DISC_RADIUS as i32 - 1);
    }
}
