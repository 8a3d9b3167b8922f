//! Step 2 of the paper: the main segments, the beam's lines cut by the c-space region.
//!
//! Segments come out in the paper's order (Fig. 7): line by line along the intercept `k`, and
//! along each line in the direction of the beam, so segment `i.j` is the `j`-th piece of line `i`.

use crate::beam::{for_each_run, region_box, Beam, RowExtents};
use crate::geometry::Point;
use crate::grid::cspace::{Clearance, Space};
use crate::grid::obstacles::PieceIntervals;

/// Sampling step along a main line when cutting the final segments, px.
pub const CUT_STEP: f32 = 0.5;

/// A main segment: a maximal piece of one main line inside the c-space region, driven from one
/// end to the other (`a` first along the beam direction).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MainSegment {
    /// First end.
    pub a: Point,
    /// Second end.
    pub b: Point,
    /// The intercept index `k` of its main line.
    pub line: u32,
}

impl MainSegment {
    /// Length in px.
    pub fn length(&self) -> f32 {
        self.a.dist(self.b)
    }
}

/// Cuts every line of `beam` into main segments over the region of `space` and hands them to
/// `emit` in the paper's order. Returns how many there are.
///
/// Each piece is body-clear in exact geometry ([`lane_pieces`]): the line's runs over the
/// region's pixels (sampled every [`CUT_STEP`]) say where the lanes are, the obstacle squares say
/// exactly where they end. `intervals` is the exact test's scratch, lent by the caller.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub fn cut_main_segments(
    space: &Space,
    ext: &RowExtents,
    beam: &Beam,
    intervals: &mut PieceIntervals,
    mut emit: impl FnMut(MainSegment),
) -> usize {
    let bx = region_box(ext);
    let mut n = 0usize;
    for k in 0..beam.lines {
        for_each_run(&space.region, bx, beam, k, CUT_STEP, |a, b| {
            lane_pieces(space, beam, k, a, b, intervals, |a, b| {
                emit(MainSegment { a, b, line: k });
                n += 1;
            });
        });
    }
    n
}

/// How far inside the exact clearance boundary a lane is cut, px: the `f32` ends of a lane
/// rounded from the exact `f64` ends stay body-clear (on maps up to 8192 px a side the rounding
/// is below half of this).
pub const LANE_INSET_PX: f64 = 1e-3;

/// Largest sideways shift of a grazing lane, px ([`lane_pieces`]).
pub const LANE_SHIFT_MAX_PX: f64 = 1.0;
/// Step of the sideways shifts tried, px.
pub const LANE_SHIFT_STEP_PX: f64 = 0.05;

/// The body-clear pieces of the run `a`-`b` of line `k` of `beam` (`a`, `b`: its first and last
/// sample inside the region's pixels): the line's exactly free intervals (at least the clearance
/// radius from every obstacle square and the map border) within the pixels holding `a` and `b`
/// and everything between. Each piece's ends lie in region pixels and every point of it is
/// clear (checked on the `f32` points handed to `emit`).
///
/// A line that runs along a pixelated wall grazes the ripple of the clearance boundary (the
/// rounded corners of a staircase of squares: a few hundredths of a pixel on a 45 degree wall,
/// up to a pixel on a shallow one) and breaks into many short pieces. Such a run is moved
/// sideways, in steps of [`LANE_SHIFT_STEP_PX`] up to [`LANE_SHIFT_MAX_PX`] either way, to where its
/// pieces are longest in sum, each extra piece counting as one line spacing lost (the link and
/// turns it costs); its lanes then stay a little off the beam's line.
///
/// `intervals` is the exact test's scratch ([`crate::grid::obstacles::Obstacles::free_intervals`]),
/// lent by the caller so that this frame stays under 1 KiB.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub fn lane_pieces(
    space: &Space,
    beam: &Beam,
    k: u32,
    a: Point,
    b: Point,
    intervals: &mut PieceIntervals,
    mut emit: impl FnMut(Point, Point),
) {
    let run = RunLine::new(beam, k, a, b);
    let (mut count, mut total) = (0u32, 0.0f64);
    // the unshifted run's first pieces, emitted from here if no shift beats it (the same
    // pieces as a second walk would give: every step is deterministic)
    let mut kept = [(Point::default(), Point::default()); KEPT_PIECES];
    run.pieces(space, intervals, 0.0, |p, q| {
        if let Some(slot) = kept.get_mut(count as usize) {
            *slot = (p, q);
        }
        count += 1;
        total += f64::from(p.dist(q));
    });
    let unshifted = &kept[..(count as usize).min(KEPT_PIECES)];
    if count <= 1 {
        unshifted.iter().for_each(|&(p, q)| emit(p, q));
        return;
    }
    let penalty = f64::from(beam.spacing);
    let score = |count: u32, total: f64| total - penalty * f64::from(count.saturating_sub(1));
    let mut best = (score(count, total), 0.0f64);
    let steps = (LANE_SHIFT_MAX_PX / LANE_SHIFT_STEP_PX) as i32;
    for i in 1..=steps {
        for sign in [1.0, -1.0] {
            let delta = sign * f64::from(i) * LANE_SHIFT_STEP_PX;
            let (mut c, mut t) = (0u32, 0.0f64);
            run.pieces(space, intervals, delta, |p, q| {
                c += 1;
                t += f64::from(p.dist(q));
            });
            let sc = score(c, t);
            if c > 0 && sc > best.0 + 1e-6 {
                best = (sc, delta);
            }
        }
        if best.0 >= run.hi - run.lo - 0.05 {
            // one piece over (nearly) the whole run: no shift does better
            break;
        }
    }
    if best.1 == 0.0 && count as usize <= KEPT_PIECES {
        unshifted.iter().for_each(|&(p, q)| emit(p, q));
        return;
    }
    run.pieces(space, intervals, best.1, emit);
}

/// Pieces of an unshifted run [`lane_pieces`] keeps (128 B of its frame).
const KEPT_PIECES: usize = 8;

/// A run of samples on a beam line, in `f64`: the line's direction `u`, normal `n` and
/// intercept `v`, the samples' parameters `ta..tb` and the span `lo..hi` of their end pixels.
struct RunLine {
    u: (f64, f64),
    n: (f64, f64),
    v: f64,
    ta: f64,
    lo: f64,
    hi: f64,
}

impl RunLine {
    fn new(beam: &Beam, k: u32, a: Point, b: Point) -> RunLine {
        let v = f64::from(beam.intercept(k));
        let (ux, uy) = (f64::from(beam.dir.x), f64::from(beam.dir.y));
        let norm = libm::sqrt(ux * ux + uy * uy);
        let u = (ux / norm, uy / norm);
        let n = (-u.1, u.0);
        let nb = (f64::from(beam.normal.x), f64::from(beam.normal.y));
        let o = (nb.0 * v, nb.1 * v);
        // the intercept along our own unit normal (the beam's normal up to rounding)
        let v = o.0 * n.0 + o.1 * n.1;
        let o = (n.0 * v, n.1 * v);
        let t_of = |p: Point| (f64::from(p.x) - o.0) * u.0 + (f64::from(p.y) - o.1) * u.1;
        let (ta, tb) = (t_of(a), t_of(b));
        // the run may extend to where the line leaves the pixels of its end samples
        let lo = pixel_span(o, u, a.pixel()).map_or(ta, |s| s.0.min(ta)) + LANE_INSET_PX;
        let hi = pixel_span(o, u, b.pixel()).map_or(tb, |s| s.1.max(tb)) - LANE_INSET_PX;
        RunLine { u, n, v, ta, lo, hi }
    }

    /// The clear pieces of the run moved `delta` px along the normal.
    // a frame of its own, not its caller's: with the exact test inlined it is most of
    // `lane_pieces`' frame, over the Cortex-M budget of 1 KiB on the M4F with the shifts' locals
    #[inline(never)]
    fn pieces(
        &self,
        space: &Space,
        intervals: &mut PieceIntervals,
        delta: f64,
        mut emit: impl FnMut(Point, Point),
    ) {
        let u = self.u;
        let v = self.v + delta;
        let o = (self.n.0 * v, self.n.1 * v);
        let r = f64::from(space.clearance) + LANE_INSET_PX;
        let at = |t: f64| Point::new((o.0 + u.0 * t) as f32, (o.1 + u.1 * t) as f32);
        let in_region = |t: f64| {
            let (x, y) = at(t).pixel();
            space.region.get(x, y)
        };
        let ta = self.ta;
        // the first parameter from `t` towards `toward` (inclusive) whose point lies in a region
        // pixel: `t` itself, else the run's sample positions from there on
        let settle = |t: f64, toward: f64| -> Option<f64> {
            if in_region(t) {
                return Some(t);
            }
            let step = f64::from(CUT_STEP);
            let j = (t - ta) / step;
            let first = if toward > t { libm::ceil(j) } else { libm::floor(j) };
            let dir = if toward > t { 1.0 } else { -1.0 };
            for i in 0..=4 {
                let c = ta + (first + dir * f64::from(i)) * step;
                if (toward - c) * dir < 0.0 {
                    return None;
                }
                if in_region(c) {
                    return Some(c);
                }
            }
            None
        };
        space.obstacles.free_intervals(intervals, o, u, self.lo, self.hi, r, |s, e| {
            let (Some(s), Some(e)) = (settle(s, e), settle(e, s)) else { return };
            if e < s {
                return;
            }
            // rounding the ends to `f32` keeps them clear thanks to the inset; a piece that
            // still fails (a tangency at the limit of `f32`) is cut a little shorter once
            for shrink in [0.0, 0.01] {
                let (pa, pb) = (at(s + shrink), at(e - shrink));
                if e - s >= 2.0 * shrink && space.segment_clear(pa, pb) {
                    emit(pa, pb);
                    return;
                }
            }
        });
    }
}

/// The parameter interval over which the line `o + t * u` crosses the square of pixel `px`.
fn pixel_span(o: (f64, f64), u: (f64, f64), px: (i32, i32)) -> Option<(f64, f64)> {
    let (x0, y0) = (f64::from(px.0), f64::from(px.1));
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (p, d, a) in [(o.0, u.0, x0), (o.1, u.1, y0)] {
        if d == 0.0 {
            if p < a || p > a + 1.0 {
                return None;
            }
        } else {
            let (s, e) = ((a - p) / d, (a + 1.0 - p) / d);
            lo = lo.max(s.min(e));
            hi = hi.min(s.max(e));
        }
    }
    (lo <= hi).then_some((lo, hi))
}
