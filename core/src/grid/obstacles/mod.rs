//! The obstacles as runs of pixel squares, and exact body-clearance tests against them.
//!
//! The robot is a disc; it is *body-clear* at a point when the Euclidean distance from that point
//! to every obstacle pixel square (pixel `(c, r)` is the square `[c, c+1] x [r, r+1]`) and to the
//! outside of the map is at least the clearance radius `r` (half the robot width plus the safety
//! margin). Touching (distance exactly `r`) is allowed. Every test here is exact: continuous
//! geometry in `f64` on the `f32` coordinates the planner emits, no sampling, no tolerance.
//!
//! # Method
//! A row of obstacle pixels is a few *runs* (maximal horizontal pieces), and a run is one
//! rectangle `[start, end] x [y, y+1]`: the union of its squares. A query collects the rows its
//! shape can reach within `r`, finds the runs of each row that overlap the shape's reach in that
//! row by binary search, and measures each run's rectangle exactly:
//! - a segment against a rectangle: zero if they meet, else the least of the endpoints' distances
//!   to the rectangle and the rectangle corners' distances to the segment (for two disjoint convex
//!   polygons the least distance is attained at a vertex of one of them);
//! - a line against a rectangle: the set of line points closer than `r` is an open interval, the
//!   line's intersection with the rounded rectangle (the rectangle grown by `r` along each axis,
//!   and four discs at its corners, whose union is convex);
//! - the outside of the map: a point is clear of it when it lies in the inner rectangle
//!   `[r, W - r] x [r, H - r]`, which is convex, so a segment is when both its ends are.
//!
//! # Memory
//! One `u32` per row (the index of its first run, plus one at the end), one `u16` per
//! [`BLOCK_PX`] columns of a row (the block index: where a query's walk along the row starts, in
//! place of a binary search) and one `u32` per run (a [`Run`]: `start`, `end` exclusive, two
//! `u16`), in caller memory: the ten test maps have 2.1 to 4.8 runs a row (640 x 640 map 03_001:
//! 3089 runs, 27.5 KiB with both indexes), a few times less than a bit plane.
//! [`count_obstacle_runs`] sizes the runs for a given map, [`obstacle_index_words`] the indexes.
//!
//! # Measured
//! A segment test costs one block look-up per row the segment's capsule spans (`|dy| + 2r + 2`
//! rows) plus an exact distance per nearby run, a few hundred nanoseconds for a lane-long
//! segment (the block index took 16 % of `auto`'s instructions off the binary searches).

use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::bitplane::{words_per_row, BitPlane};
use crate::grid::morph::{for_each_run_by, last_word_mask};

mod grown;
mod index;
mod sure;
mod sure_runs;
pub use index::{obstacle_index_words, obstacle_row_index_words};
pub use sure::{sure_words, SurePixels, SURE_MARGIN_PX};
use sure::{Grouping, Verdict, Walk};
pub use sure_runs::{sure_run_words, SureRuns};

/// Most blocked intervals gathered for one piece of a line in [`Obstacles::free_intervals`];
/// a piece with more is halved (down to [`MIN_PIECE_PX`]).
pub const PIECE_INTERVALS: usize = 64;
/// The blocked intervals `[t0, t1]` of one piece of a line, [`PIECE_INTERVALS`] of them (1 KiB):
/// the caller lends them (from a scratch region idle while lanes are cut,
/// [`lend_piece_intervals`]) so that no stack frame holds them (the Cortex-M budget of 1 KiB a
/// frame).
pub type PieceIntervals = [[f64; 2]; PIECE_INTERVALS];

/// `u32` words [`lend_piece_intervals`] needs: the intervals, plus one word to reach an 8-byte
/// boundary.
pub const PIECE_INTERVAL_WORDS: usize = PIECE_INTERVALS * 4 + 1;

/// [`PieceIntervals`] carved from the front of `words` (skipping a word to reach an 8-byte
/// boundary) and the words after them; `None` if `words` holds fewer than
/// [`PIECE_INTERVAL_WORDS`].
pub fn lend_piece_intervals(words: &mut [u32]) -> Option<(&mut PieceIntervals, &mut [u32])> {
    if words.len() < PIECE_INTERVAL_WORDS {
        return None;
    }
    let skip =
        usize::from(!(words.as_ptr() as usize).is_multiple_of(core::mem::align_of::<[f64; 2]>()));
    let (buf, rest) = words[skip..].split_at_mut(PIECE_INTERVALS * 4);
    let buf: &mut [[f64; 2]] = bytemuck::try_cast_slice_mut(buf).ok()?;
    Some((buf.try_into().ok()?, rest))
}

/// Longest piece of a line whose blocked intervals are gathered at once, px.
pub const PIECE_PX: f64 = 32.0;
/// Shortest piece of a line [`Obstacles::free_intervals`] halves down to, px; a piece this short
/// with more than [`PIECE_INTERVALS`] obstacle runs within reach is treated as blocked.
pub const MIN_PIECE_PX: f64 = 1.0 / 64.0;

/// Number of obstacle runs of `free` (bit = free pixel): the capacity [`Obstacles::build`] needs.
pub fn count_obstacle_runs(free: &BitPlane) -> usize {
    let mut n = 0;
    for y in 0..free.height() {
        for_each_obstacle_run(free, y, |_, _| n += 1);
    }
    n
}

/// Calls `f(start, end)` (inclusive) for every run of obstacle pixels of row `y` of `free`.
fn for_each_obstacle_run<F: FnMut(usize, usize)>(free: &BitPlane, y: usize, f: F) {
    let n = words_per_row(free.width());
    let (row, mask) = (free.row(y), last_word_mask(free.width()));
    let obstacle = |i: usize| if i == n - 1 { !row[i] & mask } else { !row[i] };
    for_each_run_by(n, obstacle, f);
}

/// A run of obstacle pixels in a row: columns `start..end` (a map is at most
/// [`MAX_MAP_SIDE`](crate::grid::morph::MAX_MAP_SIDE) = 8192 px wide).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct Run {
    /// First column.
    pub start: u16,
    /// One past the last column.
    pub end: u16,
}

/// The obstacles of a map as runs, with exact clearance tests (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct Obstacles<'a> {
    width: usize,
    height: usize,
    /// `row_start[y]..row_start[y + 1]` index the runs of row `y`.
    row_start: &'a [u32],
    /// The runs, sorted along each row.
    runs: &'a [Run],
    /// `blocks[y * nb + k]`: the first run of row `y` (counted from the row's first) that ends
    /// past column `k * BLOCK_PX`, so a query starts there instead of searching the row.
    blocks: &'a [u16],
    /// Blocks a row, `ceil(width / BLOCK_PX)`; 0 without the block index
    /// ([`Obstacles::build_without_blocks`]: a query searches the row).
    nb: usize,
    /// The sure pixels at the planner's clearance radius, which settle most tests before any run
    /// is measured ([`Obstacles::with_sure`]).
    sure: Option<SurePixels<'a>>,
}

impl<'a> Obstacles<'a> {
    /// The obstacles of `free` (bit = free pixel; the outside of the map counts as obstacle
    /// without being stored). `index` needs [`obstacle_index_words`] words (the row index and
    /// the block index), `runs` one word per run ([`count_obstacle_runs`]).
    pub fn build(
        free: &BitPlane,
        index: &'a mut [u32],
        runs: &'a mut [Run],
    ) -> Result<Obstacles<'a>, CapacityError> {
        Self::build_in(free, index, runs, true)
    }

    /// [`Self::build`], with the block index if `blocks` (else `index` needs only
    /// [`obstacle_row_index_words`]).
    fn build_in(
        free: &BitPlane,
        index: &'a mut [u32],
        runs: &'a mut [Run],
        blocks: bool,
    ) -> Result<Obstacles<'a>, CapacityError> {
        let (w, h) = (free.width(), free.height());
        let (nb, words) = if blocks {
            (w.div_ceil(BLOCK_PX), obstacle_index_words(w, h))
        } else {
            (0, obstacle_row_index_words(h))
        };
        CapacityError::check(Buffer::ObstacleIndex, words, index.len())?;
        let (row_start, tail) = index.split_at_mut(h + 1);
        let mut n = 0usize;
        for (y, start) in row_start.iter_mut().enumerate().take(h) {
            *start = n as u32;
            for_each_obstacle_run(free, y, |s, e| {
                if n < runs.len() {
                    runs[n] = Run { start: s as u16, end: e as u16 + 1 };
                }
                n += 1;
            });
        }
        row_start[h] = n as u32;
        CapacityError::check(Buffer::ObstacleRuns, n, runs.len())?;
        let runs = &runs[..n];
        let blocks = &mut bytemuck::cast_slice_mut::<u32, u16>(tail)[..h * nb];
        for y in 0..h {
            let row = &runs[row_start[y] as usize..row_start[y + 1] as usize];
            let mut i = 0usize;
            for (k, slot) in blocks[y * nb..(y + 1) * nb].iter_mut().enumerate() {
                while i < row.len() && usize::from(row[i].end) <= k * BLOCK_PX {
                    i += 1;
                }
                *slot = i as u16;
            }
        }
        Ok(Obstacles {
            width: w,
            height: h,
            row_start: &row_start[..],
            runs,
            blocks,
            nb,
            sure: None,
        })
    }

    /// These obstacles with the sure pixels of their map (built from the same free plane), which
    /// answer the tests at their radius without measuring runs: the answers stay those of the
    /// exact tests (see [`SurePixels`]).
    pub fn with_sure(self, sure: SurePixels<'a>) -> Obstacles<'a> {
        Obstacles { sure: Some(sure), ..self }
    }

    /// [`Self::with_sure`] in place.
    pub(crate) fn set_sure(&mut self, sure: SurePixels<'a>) {
        self.sure = Some(sure);
    }

    /// Width of the map, px.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the map, px.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Where the runs are in memory, and how many (with the sure planes' address): what
    /// [`crate::grid::cspace::Clearance::cache_key`] tells spaces apart by.
    pub fn identity(&self) -> usize {
        let sure = self.sure.map_or(0, |s| s.clear.identity());
        (self.runs.as_ptr() as usize ^ self.runs.len().rotate_left(40)) ^ sure.rotate_left(20)
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.runs.len()
    }

    /// The runs of row `y` as `(start, end)` (end exclusive) that overlap `[x0, x1]`: `end >=
    /// x0` and `start <= x1`, which for whole columns is `end >= ceil(x0)` and `start <=
    /// floor(x1)` (a `NaN` bound reads as the old search read it: `x0` as no bound, `x1` as
    /// excluding every run). The block index gives the first candidate; a short walk the rest.
    fn row_runs(&self, y: usize, x0: f64, x1: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let row = &self.runs[self.row_start[y] as usize..self.row_start[y + 1] as usize];
        let lo = if x0.is_nan() { 0 } else { ceil_col(x0.clamp(-COL_LIMIT, COL_LIMIT)) };
        let hi = if x1.is_nan() { -1 } else { floor_col(x1.clamp(-COL_LIMIT, COL_LIMIT)) };
        let first = self.first_reaching(y, row, lo);
        row[first..]
            .iter()
            .take_while(move |v| i64::from(v.start) <= hi)
            .map(|v| (f64::from(v.start), f64::from(v.end)))
    }

    /// Rows `y` whose strip `[y, y+1]` can come closer than `r` to y-coordinates in `[y0, y1]`.
    fn rows_near(&self, y0: f64, y1: f64, r: f64) -> core::ops::Range<usize> {
        let lo = libm::floor(y0 - r).max(0.0);
        let hi = (libm::ceil(y1 + r)).min(self.height as f64);
        if hi <= lo {
            return 0..0;
        }
        lo as usize..hi as usize
    }

    /// `true` if `p` lies in the inner rectangle `[r, W - r] x [r, H - r]` (clear of the
    /// outside of the map).
    fn inside_border(&self, p: (f64, f64), r: f64) -> bool {
        p.0 >= r && p.1 >= r && p.0 <= self.width as f64 - r && p.1 <= self.height as f64 - r
    }

    /// Calls `f(x0, y0, x1, y1)` for the rectangle of every run that may come closer than `r`
    /// to the segment `a`-`b` (a superset: the caller measures each exactly); stops when `f`
    /// returns `false`, and then returns `false`.
    fn for_each_run_near(
        &self,
        a: (f64, f64),
        b: (f64, f64),
        r: f64,
        mut f: impl FnMut(f64, f64, f64, f64) -> bool,
    ) -> bool {
        let (ymin, ymax) = (a.1.min(b.1), a.1.max(b.1));
        for y in self.rows_near(ymin, ymax, r) {
            let yf = y as f64;
            // the part of the segment with y in [yf - r, yf + 1 + r]: its x-range
            let Some((xl, xh)) = slab_x_range(a, b, yf - r, yf + 1.0 + r) else { continue };
            for (s, e) in self.row_runs(y, xl - r, xh + r) {
                if !f(s, yf, e, yf + 1.0) {
                    return false;
                }
            }
        }
        true
    }

    /// `true` if the robot's centre may stand at `p`: at least `r` from every obstacle square
    /// and from the outside of the map.
    pub fn point_clear(&self, p: Point, r: f32) -> bool {
        self.segment_clear(p, p, r)
    }

    /// `true` if every point of the segment `a`-`b` is at least `r` from every obstacle square
    /// and from the outside of the map (exact).
    pub fn segment_clear(&self, a: Point, b: Point, r: f32) -> bool {
        let (a, b, r) = (f64p(a), f64p(b), f64::from(r));
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            return false;
        }
        if !self.inside_border(a, r) || !self.inside_border(b, r) {
            return false;
        }
        let r2 = r * r;
        // every run that may come closer than `r` is measured, each the same way, so the answer
        // is the same whichever runs beside them are measured (or skipped by the sure pixels)
        if a == b {
            // a point: its distance to a square is the point-to-rectangle distance alone (what
            // the segment distance reduces to, bit for bit)
            let test = |x0, y0, x1, y1| point_rect_dist2(a, (x0, y0, x1, y1)) >= r2;
            return match self.sure_walk(a, b, r, Grouping::Near, true, test) {
                Walk::Clear | Walk::Passed => true,
                Walk::Blocked => false,
                Walk::Unanswered => self.for_each_run_near(a, b, r, test),
            };
        }
        // set up at the first run measured (most segments' squares are all sure clear)
        let mut far: Option<FarTest> = None;
        let mut test = |x0, y0, x1, y1| {
            let rect = (x0, y0, x1, y1);
            far.get_or_insert_with(|| FarTest::new(a, b, r)).clear(rect)
                || segment_rect_dist2(a, b, rect) >= r2
        };
        match self.sure_walk(a, b, r, Grouping::Near, true, &mut test) {
            Walk::Clear | Walk::Passed => true,
            Walk::Blocked => false,
            Walk::Unanswered => self.for_each_run_near(a, b, r, test),
        }
    }

    /// The least distance from the segment `a`-`b` to an obstacle square or the outside of the
    /// map, when it is below `cap`; otherwise `cap` (exact).
    pub fn segment_clearance(&self, a: Point, b: Point, cap: f32) -> f32 {
        let (a, b) = (f64p(a), f64p(b));
        let (w, h) = (self.width as f64, self.height as f64);
        // distance to the outside: least over the segment of min(x, y, W - x, H - y), a concave
        // function, so at an end
        let border = |p: (f64, f64)| p.0.min(p.1).min(w - p.0).min(h - p.1);
        let mut best = f64::from(cap).min(border(a)).min(border(b)).max(0.0);
        let mut best2 = best * best;
        self.for_each_run_near(a, b, best, |x0, y0, x1, y1| {
            best2 = best2.min(segment_rect_dist2(a, b, (x0, y0, x1, y1)));
            true
        });
        best = libm::sqrt(best2);
        best as f32
    }

    /// `true` if every point of the axis-aligned box `[x0, x1] x [y0, y1]` is at least `r` from
    /// every obstacle square and from the outside of the map (exact).
    pub fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32, r: f32) -> bool {
        let (x0, y0, x1, y1, r) =
            (f64::from(x0), f64::from(y0), f64::from(x1), f64::from(y1), f64::from(r));
        match self.sure.as_ref().map_or(Verdict::Open, |s| s.boxed(x0, y0, x1, y1, r)) {
            Verdict::Clear => return true,
            Verdict::Blocked => return false,
            Verdict::Open => {}
        }
        if !self.inside_border((x0, y0), r) || !self.inside_border((x1, y1), r) {
            return false;
        }
        let r2 = r * r;
        for y in self.rows_near(y0, y1, r) {
            let yf = y as f64;
            for (s, e) in self.row_runs(y, x0 - r, x1 + r) {
                let dx = (s - x1).max(x0 - e).max(0.0);
                let dy = (yf - y1).max(y0 - (yf + 1.0)).max(0.0);
                if dx * dx + dy * dy < r2 {
                    return false;
                }
            }
        }
        true
    }

    /// Calls `emit(t0, t1)` for every maximal interval `[t0, t1]` (of positive length) of
    /// parameters `t` in `[t_lo, t_hi]` at which `origin + t * dir` (`dir` a unit vector) is at
    /// least `r` from every obstacle square and from the outside of the map, in increasing order.
    /// `blocked` is the lent scratch of one piece's blocked intervals (its contents do not
    /// matter).
    #[allow(clippy::too_many_arguments)] // the line, its range, the radius, the scratch, the sink
    pub fn free_intervals(
        &self,
        blocked: &mut PieceIntervals,
        origin: (f64, f64),
        dir: (f64, f64),
        t_lo: f64,
        t_hi: f64,
        r: f64,
        mut emit: impl FnMut(f64, f64),
    ) {
        let (w, h) = (self.width as f64, self.height as f64);
        // the border: clip to the inner rectangle
        let Some((t_lo, t_hi)) = line_box_closed(origin, dir, (r, r, w - r, h - r))
            .map(|(a, b)| (a.max(t_lo), b.min(t_hi)))
        else {
            return;
        };
        if t_lo > t_hi {
            return;
        }
        let at = |t: f64| (origin.0 + dir.0 * t, origin.1 + dir.1 * t);
        let mut run: Option<(f64, f64)> = None; // free interval not yet emitted
        let mut push = |s: f64, e: f64, run: &mut Option<(f64, f64)>| match run {
            Some((_, re)) if s <= *re => *re = re.max(e),
            _ => {
                if let Some((rs, re)) = run.take() {
                    if re > rs {
                        emit(rs, re);
                    }
                }
                *run = Some((s, e));
            }
        };
        let mut c0 = t_lo;
        let mut len = PIECE_PX;
        while c0 < t_hi {
            let c1 = (c0 + len).min(t_hi);
            let mut nb = 0usize; // blocked intervals gathered
            let mut full = false;
            // the runs that block some of the piece (each met once: one patch; a run out of
            // the sure pixels' reach blocks none of it, so leaving it out changes nothing)
            let mut block = |x0, y0, x1, y1| {
                if let Some((s, e)) = line_rounded_rect(origin, dir, (x0, y0, x1, y1), r) {
                    let (s, e) = (s.max(c0), e.min(c1));
                    if e > s {
                        let Some(slot) = blocked.get_mut(nb) else {
                            full = true;
                            return false;
                        };
                        *slot = [s, e];
                        nb += 1;
                    }
                }
                true
            };
            let (p0, p1) = (at(c0), at(c1));
            if self.sure_walk(p0, p1, r, Grouping::One, false, &mut block) == Walk::Unanswered {
                self.for_each_run_near(p0, p1, r, &mut block);
            }
            if full {
                if len > MIN_PIECE_PX {
                    len *= 0.5;
                    continue;
                }
                // too crowded to resolve: leave this sliver out
                blocked[0] = [c0, c1];
                nb = 1;
            }
            let blocked = &mut blocked[..nb];
            blocked.sort_unstable_by(|p, q| p[0].total_cmp(&q[0]));
            let mut cur = c0;
            for &[s, e] in blocked.iter() {
                if s > cur {
                    push(cur, s, &mut run);
                }
                cur = cur.max(e);
            }
            if cur < c1 {
                push(cur, c1, &mut run);
            }
            c0 = c1;
            len = PIECE_PX;
        }
        if let Some((s, e)) = run {
            if e > s {
                emit(s, e);
            }
        }
    }
}

/// Columns of a block of the run index.
pub const BLOCK_PX: usize = 64;

/// Bounds a column query is clamped to before it is rounded to whole columns (far beyond any
/// map, [`crate::grid::morph::MAX_MAP_SIDE`] px).
const COL_LIMIT: f64 = 1e9;

/// `ceil(x)` of an `x` within `COL_LIMIT` (exact: every such integer is an `f64`).
fn ceil_col(x: f64) -> i64 {
    let t = x as i64; // toward zero
    if (t as f64) < x {
        t + 1
    } else {
        t
    }
}

/// `floor(x)` of an `x` within `COL_LIMIT`.
fn floor_col(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

fn f64p(p: Point) -> (f64, f64) {
    (f64::from(p.x), f64::from(p.y))
}

/// The x-range of the part of segment `a`-`b` whose y lies in `[y0, y1]`, if any.
fn slab_x_range(a: (f64, f64), b: (f64, f64), y0: f64, y1: f64) -> Option<(f64, f64)> {
    let dy = b.1 - a.1;
    let (t0, t1) = if dy == 0.0 {
        if a.1 < y0 || a.1 > y1 {
            return None;
        }
        (0.0, 1.0)
    } else {
        let (p, q) = ((y0 - a.1) / dy, (y1 - a.1) / dy);
        let (lo, hi) = (p.min(q).max(0.0), p.max(q).min(1.0));
        if lo > hi {
            return None;
        }
        (lo, hi)
    };
    let x0 = a.0 + (b.0 - a.0) * t0;
    let x1 = a.0 + (b.0 - a.0) * t1;
    Some((x0.min(x1), x0.max(x1)))
}

/// Squared distance from point `p` to the closed rectangle `(x0, y0, x1, y1)`.
fn point_rect_dist2(p: (f64, f64), r: (f64, f64, f64, f64)) -> f64 {
    let dx = (r.0 - p.0).max(p.0 - r.2).max(0.0);
    let dy = (r.1 - p.1).max(p.1 - r.3).max(0.0);
    dx * dx + dy * dy
}

/// Squared distance from point `p` to the closed segment `a`-`b`.
fn point_segment_dist2(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (a.0 + dx * t - p.0, a.1 + dy * t - p.1);
    ex * ex + ey * ey
}

/// `true` if the closed segment `a`-`b` meets the closed rectangle (Liang-Barsky clipping).
fn segment_meets_rect(a: (f64, f64), b: (f64, f64), r: (f64, f64, f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - r.0), (dx, r.2 - a.0), (-dy, a.1 - r.1), (dy, r.3 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Slack of [`FarTest`], px: far above the rounding of its sums (coordinates below 2^16 px, so
/// about 1e-11 px), far below anything a plan could notice.
const FAR_SLACK_PX: f64 = 1e-9;

/// A quick, conservative acceptance for [`Obstacles::segment_clear`]: a rectangle lies at least
/// `r` from the segment `a`-`b` when it lies wholly on one side of the segment's line at least
/// `r` from it, or wholly beyond one of its ends (along the segment's direction) by at least `r`.
/// Either bounds the true distance from below, so an acceptance is exact; with
/// [`FAR_SLACK_PX`] added to `r` it never accepts a rectangle that the exact distance
/// ([`segment_rect_dist2`]) would put at less than `r` by its own rounding either, so the answers
/// are those of the exact test alone, only cheaper: most runs near a lane are the walls it runs
/// along.
struct FarTest {
    /// Unit normal of the segment, and its offset `n . a`.
    n: (f64, f64),
    c: f64,
    /// Unit direction, and the ends' coordinates along it (`ua < ub`).
    u: (f64, f64),
    ua: f64,
    ub: f64,
    /// `r` plus the slack.
    rs: f64,
}

impl FarTest {
    /// For a segment of positive length.
    fn new(a: (f64, f64), b: (f64, f64), r: f64) -> Self {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = libm::sqrt(dx * dx + dy * dy);
        let u = (dx / len, dy / len);
        let n = (-u.1, u.0);
        FarTest {
            n,
            c: n.0 * a.0 + n.1 * a.1,
            u,
            ua: u.0 * a.0 + u.1 * a.1,
            ub: u.0 * b.0 + u.1 * b.1,
            rs: r + FAR_SLACK_PX,
        }
    }

    /// `true` if the rectangle is certainly at least `r` from the segment.
    fn clear(&self, (x0, y0, x1, y1): (f64, f64, f64, f64)) -> bool {
        // least and greatest of v . corner over the rectangle's corners
        let lo = |v: (f64, f64)| {
            v.0 * if v.0 >= 0.0 { x0 } else { x1 } + v.1 * if v.1 >= 0.0 { y0 } else { y1 }
        };
        let hi = |v: (f64, f64)| {
            v.0 * if v.0 >= 0.0 { x1 } else { x0 } + v.1 * if v.1 >= 0.0 { y1 } else { y0 }
        };
        lo(self.n) - self.c >= self.rs
            || self.c - hi(self.n) >= self.rs
            || lo(self.u) - self.ub >= self.rs
            || self.ua - hi(self.u) >= self.rs
    }
}

/// Squared distance between the closed segment `a`-`b` and the closed rectangle.
fn segment_rect_dist2(a: (f64, f64), b: (f64, f64), r: (f64, f64, f64, f64)) -> f64 {
    if segment_meets_rect(a, b, r) {
        return 0.0;
    }
    let mut d = point_rect_dist2(a, r).min(point_rect_dist2(b, r));
    for c in [(r.0, r.1), (r.2, r.1), (r.0, r.3), (r.2, r.3)] {
        d = d.min(point_segment_dist2(c, a, b));
    }
    d
}

/// Parameters `t` at which `o + t * u` lies in the closed box `(x0, y0, x1, y1)`.
fn line_box_closed(o: (f64, f64), u: (f64, f64), bx: (f64, f64, f64, f64)) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (p, d, a, b) in [(o.0, u.0, bx.0, bx.2), (o.1, u.1, bx.1, bx.3)] {
        if d == 0.0 {
            if p < a || p > b {
                return None;
            }
        } else {
            let (s, e) = ((a - p) / d, (b - p) / d);
            lo = lo.max(s.min(e));
            hi = hi.min(s.max(e));
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The open interval of `t` at which `o + t * u` (`u` a unit vector) is closer than `r` to the
/// closed rectangle `(x0, y0, x1, y1)`: its intersection with the rectangle grown by `r` along
/// each axis and with the discs of radius `r` at its corners (the rounded rectangle, convex, so
/// the hull of the pieces' intervals).
fn line_rounded_rect(
    o: (f64, f64),
    u: (f64, f64),
    rect: (f64, f64, f64, f64),
    r: f64,
) -> Option<(f64, f64)> {
    let (x0, y0, x1, y1) = rect;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |iv: Option<(f64, f64)>| {
        if let Some((s, e)) = iv {
            if e > s {
                lo = lo.min(s);
                hi = hi.max(e);
            }
        }
    };
    add(line_box_closed(o, u, (x0 - r, y0, x1 + r, y1)));
    add(line_box_closed(o, u, (x0, y0 - r, x1, y1 + r)));
    for c in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        let (cx, cy) = (c.0 - o.0, c.1 - o.1);
        let tc = cx * u.0 + cy * u.1;
        let d2 = cx * cx + cy * cy - tc * tc;
        let s2 = r * r - d2;
        if s2 > 0.0 {
            let s = libm::sqrt(s2);
            add(Some((tc - s, tc + s)));
        }
    }
    (hi > lo).then_some((lo, hi))
}

#[cfg(test)]
mod sure_tests;
#[cfg(test)]
mod tests;
