//! Step B of the paper: the beam of parallel main lines and the three ways to orient it.
//!
//! A beam (eq. 2-3) is a family of parallel lines, one robot width `b` apart. Here a line is
//! kept in continuous form: direction `d = (cos a, sin a)` (angle `a` in the image frame, from +x
//! towards +y, in `[0, pi)`), normal `n = (-sin a, cos a)`, and line `k` is the set of points
//! `p` with `n . p = v0 + k * spacing` (the intercept `k` of the paper). The spacing is `b`
//! shrunk just enough that the first and the last line touch the two extremes of the region, so
//! the walls parallel to the beam are swept exactly.
//!
//! The three approaches of Sub-section 2.1:
//! - [`exhaustive_search`]: the slope search over `D = [0, pi)` of eq. (5)-(7), minimising the
//!   summed main-line length `Gamma` inside the c-space region;
//! - [`quadrant_search`]: the four-quadrant map composition of eq. (8)-(11), searching the
//!   discrete slopes `q / (m + 1)` of eq. (2) in `[0, pi/4]` on each of the four reflected /
//!   transposed maps with the integer intercept step `delta` of eq. (3) and the step length
//!   `lambda` of eq. (7);
//! - [`inertia_axis`]: the map axis of eq. (12)-(13).
//!
//! Files: this one holds the beam ([`Beam`], eq. 2-3) and the paper's objective `Gamma`
//! ([`beam_cost`], eq. 6); [`exhaustive`], [`quadrant`] and [`inertia`] the three approaches;
//! [`anchored`] the beam with lines on the walls parallel to it and [`walls`] the region's
//! dominant wall directions (both new, for `auto`).

pub mod anchored;
pub mod exhaustive;
pub mod inertia;
pub mod quadrant;
#[cfg(test)]
mod tests;
pub mod walls;

pub use exhaustive::{exhaustive_search, EXHAUSTIVE_STEPS};
pub use inertia::inertia_axis;
pub use quadrant::{discrete_gamma, quadrant_search, Quadrant, QUADRANT_SLOPES};
pub use walls::wall_directions;

use core::f32::consts::PI;

use crate::geometry::{floor_i32, Point};
use crate::grid::bitplane::{BitPlane, Pixels};

/// The columns of a region's pixels in one row: `x0..=x1` ([`RowSpan::EMPTY`]: none).
#[derive(Clone, Copy, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct RowSpan {
    /// Leftmost column.
    pub x0: u16,
    /// Rightmost column.
    pub x1: u16,
}

impl RowSpan {
    /// The span of an empty row.
    pub const EMPTY: RowSpan = RowSpan { x0: u16::MAX, x1: 0 };
}

impl Default for RowSpan {
    fn default() -> Self {
        RowSpan::EMPTY
    }
}

/// Per-row horizontal extent of a region (a [`RowSpan`] a row, in caller memory) and its
/// bounding box.
#[derive(Debug)]
pub struct RowExtents<'a> {
    rows: &'a [RowSpan],
    /// Bounding box of the region's pixels: (x_min, y_min, x_max, y_max), inclusive.
    pub bbox: (i32, i32, i32, i32),
}

impl<'a> RowExtents<'a> {
    /// Computes the extents of `region` into `buf` (at least `region.height()` long).
    pub fn compute(region: &BitPlane, buf: &'a mut [RowSpan]) -> RowExtents<'a> {
        let mut bbox = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        for (y, slot) in buf.iter_mut().enumerate().take(region.height()) {
            let row = region.row(y);
            let first = row.iter().position(|&w| w != 0);
            *slot = RowSpan::EMPTY;
            if let Some(fi) = first {
                let li = row.iter().rposition(|&w| w != 0).unwrap_or(fi);
                let x0 = fi * 64 + row[fi].trailing_zeros() as usize;
                let x1 = li * 64 + 63 - row[li].leading_zeros() as usize;
                *slot = RowSpan { x0: x0 as u16, x1: x1 as u16 };
                bbox.0 = bbox.0.min(x0 as i32);
                bbox.2 = bbox.2.max(x1 as i32);
                bbox.1 = bbox.1.min(y as i32);
                bbox.3 = bbox.3.max(y as i32);
            }
        }
        RowExtents { rows: &buf[..region.height()], bbox }
    }

    /// `true` if the region has no pixel.
    pub fn is_empty(&self) -> bool {
        self.bbox.0 > self.bbox.2
    }

    /// Range of `dir . c` over the centres `c` of the region's pixels.
    pub fn project(&self, dir: Point) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for (y, &e) in self.rows.iter().enumerate() {
            if e == RowSpan::EMPTY {
                continue;
            }
            let cy = y as f32 + 0.5;
            for x in [f32::from(e.x0) + 0.5, f32::from(e.x1) + 0.5] {
                let v = dir.x * x + dir.y * cy;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }
}

/// A beam of parallel main lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Direction of the lines, radians in `[0, pi)`.
    pub angle: f32,
    /// Unit direction of the lines.
    pub dir: Point,
    /// Unit normal (the intercept axis).
    pub normal: Point,
    /// Distance between neighbouring lines (`<= b`).
    pub spacing: f32,
    /// Intercept of line 0 along the normal.
    pub v0: f32,
    /// Number of lines.
    pub lines: u32,
    /// Piecewise spacing of a beam anchored on walls ([`Beam::anchored`]): the first `pieces`
    /// entries are `(intercept of the piece's first line, spacing, index of that line)`; none for
    /// a uniform beam.
    pub piece: [(f32, f32, u32); MAX_ANCHORS],
    /// Number of valid `piece` entries.
    pub pieces: usize,
}

/// Most wall anchors of one beam (extremes included).
pub const MAX_ANCHORS: usize = 32;

/// Normalises an angle to `[0, pi)`.
pub fn normalize_angle(a: f32) -> f32 {
    let mut a = a % PI;
    if a < 0.0 {
        a += PI;
    }
    if a >= PI {
        a -= PI;
    }
    a
}

impl Beam {
    /// The beam at `angle` over a region, lines at most `b` apart, first and last line on the
    /// region's extremes.
    pub fn new(ext: &RowExtents, angle: f32, b: f32) -> Beam {
        let angle = normalize_angle(angle);
        let (s, c) = libm::sincosf(angle);
        let dir = Point::new(c, s);
        let normal = Point::new(-s, c);
        let (lo, hi) = ext.project(normal);
        let extent = (hi - lo).max(0.0);
        let gaps = libm::ceilf(extent / b - 1e-3).max(0.0);
        // inset a hair so the extreme lines pass through the extreme pixels
        let eps = 0.01;
        let (lines, spacing, v0) = if gaps < 1.0 {
            (1, b, (lo + hi) * 0.5)
        } else {
            (gaps as u32 + 1, (extent - 2.0 * eps) / gaps, lo + eps)
        };
        Beam {
            angle,
            dir,
            normal,
            spacing,
            v0,
            lines,
            piece: [(0.0, 0.0, 0); MAX_ANCHORS],
            pieces: 0,
        }
    }

    /// Intercept of line `k`.
    pub fn intercept(&self, k: u32) -> f32 {
        if self.pieces == 0 {
            return self.v0 + k as f32 * self.spacing;
        }
        let p = self.piece[..self.pieces].iter().rev().find(|p| p.2 <= k).unwrap_or(&self.piece[0]);
        p.0 + (k - p.2) as f32 * p.1
    }

    /// The part of line `k` inside the box `[x0, x1] x [y0, y1]`, as parameters `(u_min, u_max)`
    /// along `dir` from the foot point `normal * v`, or `None`.
    pub fn clip(&self, k: u32, bx: (f32, f32, f32, f32)) -> Option<(Point, f32, f32)> {
        let base = self.normal.scale(self.intercept(k));
        let (mut t0, mut t1) = (f32::MIN, f32::MAX);
        for (p, d, lo, hi) in [(base.x, self.dir.x, bx.0, bx.2), (base.y, self.dir.y, bx.1, bx.3)] {
            if libm::fabsf(d) < 1e-7 {
                if p < lo || p > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - p) / d, (hi - p) / d);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        (t0 <= t1).then_some((base, t0, t1))
    }
}

/// Box of the region's pixels (inclusive pixel bbox grown to pixel edges).
pub fn region_box(ext: &RowExtents) -> (f32, f32, f32, f32) {
    let (x0, y0, x1, y1) = ext.bbox;
    (x0 as f32, y0 as f32, x1 as f32 + 1.0, y1 as f32 + 1.0)
}

/// Walks line `k` of `beam` in steps of `step` px and calls `run(a, b)` for every maximal run
/// of samples inside `region` (a and b: first and last inside sample).
pub fn for_each_run<F: FnMut(Point, Point)>(
    region: &impl Pixels,
    bx: (f32, f32, f32, f32),
    beam: &Beam,
    k: u32,
    step: f32,
    mut run: F,
) {
    let Some((base, t0, t1)) = beam.clip(k, bx) else { return };
    let n = libm::floorf((t1 - t0) / step) as i32;
    let start = base.add(beam.dir.scale(t0));
    let dstep = beam.dir.scale(step);
    let mut first: Option<Point> = None;
    let mut last = start;
    for i in 0..=n {
        let p = Point::new(start.x + dstep.x * i as f32, start.y + dstep.y * i as f32);
        let inside = region.get(floor_i32(p.x), floor_i32(p.y));
        if inside {
            if first.is_none() {
                first = Some(p);
            }
            last = p;
        } else if let Some(a) = first.take() {
            run(a, last);
        }
    }
    if let Some(a) = first {
        run(a, last);
    }
}

/// The paper's objective for one beam: `Gamma` = summed main-segment length, plus the number of
/// main segments.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamCost {
    /// Summed length of the main segments, px.
    pub gamma: f32,
    /// Number of main segments.
    pub segments: u32,
}

/// Evaluates a beam: `Gamma` (eq. 6 in continuous form) and the segment count.
pub fn beam_cost(region: &impl Pixels, ext: &RowExtents, beam: &Beam, step: f32) -> BeamCost {
    let bx = region_box(ext);
    let mut cost = BeamCost::default();
    for k in 0..beam.lines {
        for_each_run(region, bx, beam, k, step, |a, b| {
            cost.gamma += a.dist(b);
            cost.segments += 1;
        });
    }
    cost
}
