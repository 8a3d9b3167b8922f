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

use core::f32::consts::PI;

use crate::geometry::{floor_i32, Point};
use crate::grid::bitplane::BitPlane;

/// Per-row horizontal extent of a region: `(x_min, x_max)` of its pixels, `None` if the row is
/// empty. Stored packed in caller memory (one `u32` a row: `x_min << 16 | x_max`,
/// `u32::MAX` for an empty row).
#[derive(Debug)]
pub struct RowExtents<'a> {
    rows: &'a [u32],
    /// Bounding box of the region's pixels: (x_min, y_min, x_max, y_max), inclusive.
    pub bbox: (i32, i32, i32, i32),
}

const EMPTY_ROW: u32 = u32::MAX;

impl<'a> RowExtents<'a> {
    /// Computes the extents of `region` into `buf` (at least `region.height()` long).
    pub fn compute(region: &BitPlane, buf: &'a mut [u32]) -> RowExtents<'a> {
        let mut bbox = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        for (y, slot) in buf.iter_mut().enumerate().take(region.height()) {
            let row = region.row(y);
            let first = row.iter().position(|&w| w != 0);
            *slot = EMPTY_ROW;
            if let Some(fi) = first {
                let li = row.iter().rposition(|&w| w != 0).unwrap_or(fi);
                let x0 = fi * 64 + row[fi].trailing_zeros() as usize;
                let x1 = li * 64 + 63 - row[li].leading_zeros() as usize;
                *slot = ((x0 as u32) << 16) | x1 as u32;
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
            if e == EMPTY_ROW {
                continue;
            }
            let cy = y as f32 + 0.5;
            for x in [(e >> 16) as f32 + 0.5, (e & 0xffff) as f32 + 0.5] {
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
/// A wall parallel to the beam becomes an anchor when at least this many robot widths of it
/// lie on one line.
const ANCHOR_MIN_WIDTHS: f32 = 4.0;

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

    /// The beam at `angle` with lines also on the long walls parallel to it, so that lanes run
    /// right along those walls (as a boustrophedon cell's lanes do) instead of leaving a strip
    /// beside them. Between two anchors (walls, or the region's extremes) the lines are spaced
    /// evenly, at most `b` apart. `hist` is scratch, one `u32` per pixel of extent (with too
    /// little the beam stays uniform).
    pub fn anchored(
        region: &BitPlane,
        ext: &RowExtents,
        angle: f32,
        b: f32,
        hist: &mut [u32],
    ) -> Beam {
        let mut beam = Beam::new(ext, angle, b);
        let (lo, hi) = ext.project(beam.normal);
        let bins = libm::ceilf(hi - lo) as usize + 2;
        if beam.lines < 2 || bins > hist.len() {
            return beam;
        }
        let hist = &mut hist[..bins];
        hist.fill(0);
        // border pixels with the outside across the beam: walls parallel to the lines
        let (nx, ny) = (libm::roundf(beam.normal.x) as i32, libm::roundf(beam.normal.y) as i32);
        let (dx, dy) = (libm::roundf(beam.dir.x) as i32, libm::roundf(beam.dir.y) as i32);
        for y in 0..region.height() as i32 {
            for (wi, &word) in region.row(y as usize).iter().enumerate() {
                if word == 0 {
                    continue;
                }
                // 64 pixels at a time: outside across the beam on one side, inside along it
                let across =
                    !(region.shifted_word(y + ny, wi, nx) & region.shifted_word(y - ny, wi, -nx));
                let along =
                    region.shifted_word(y + dy, wi, dx) & region.shifted_word(y - dy, wi, -dx);
                let mut bits = word & across & along;
                while bits != 0 {
                    let x = (wi * 64 + bits.trailing_zeros() as usize) as i32;
                    bits &= bits - 1;
                    let v = beam.normal.dot(Point::pixel_centre(x as usize, y as usize)) - lo;
                    let bin = (libm::floorf(v + 0.5).max(0.0) as usize).min(bins - 1);
                    hist[bin] += 1;
                }
            }
        }
        let min_count = (ANCHOR_MIN_WIDTHS * b) as u32;
        let mut anchors: heapless::Vec<f32, MAX_ANCHORS> = heapless::Vec::new();
        let _ = anchors.push(lo + 0.01);
        for i in 1..bins - 1 {
            let c = hist[i];
            if c < min_count || c < hist[i - 1] || c < hist[i + 1] {
                continue;
            }
            let v = lo + i as f32;
            let last = anchors[anchors.len() - 1];
            if v > lo + 0.5 * b
                && v < hi - 0.5 * b
                && v - last > 0.5 * b
                && anchors.len() + 2 < MAX_ANCHORS
            {
                let _ = anchors.push(v);
            }
        }
        if anchors.len() > 1 && anchors[anchors.len() - 1] > hi - 0.5 * b {
            anchors.pop();
        }
        let _ = anchors.push(hi - 0.01);
        if anchors.len() <= 2 {
            return beam;
        }
        let mut line = 0u32;
        for pair in anchors.windows(2) {
            let gap = pair[1] - pair[0];
            let k = libm::ceilf(gap / b - 1e-3).max(1.0);
            beam.piece[beam.pieces] = (pair[0], gap / k, line);
            beam.pieces += 1;
            line += k as u32;
        }
        beam.lines = line + 1;
        beam.v0 = anchors[0];
        beam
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
    region: &BitPlane,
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
pub fn beam_cost(region: &BitPlane, ext: &RowExtents, beam: &Beam, step: f32) -> BeamCost {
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

/// Number of slopes the exhaustive search tries over `[0, pi)`.
pub const EXHAUSTIVE_STEPS: u32 = 360;

/// The first approach: slope search over `D = [0, pi)` (eq. 5), minimising `Gamma`.
/// Returns the best angle and its cost.
pub fn exhaustive_search(region: &BitPlane, ext: &RowExtents, b: f32) -> (f32, BeamCost) {
    let mut best = (0.0, BeamCost { gamma: f32::MAX, segments: 0 });
    for i in 0..EXHAUSTIVE_STEPS {
        let a = PI * i as f32 / EXHAUSTIVE_STEPS as f32;
        let c = beam_cost(region, ext, &Beam::new(ext, a, b), 1.0);
        if c.segments > 0 && c.gamma < best.1.gamma {
            best = (a, c);
        }
    }
    best
}

/// One of the four maps of eq. (8)-(11): how an index `(i, j)` (row, column) of the composed
/// quadrant map reads the original map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrant {
    /// Eq. (8): the map itself.
    I,
    /// Eq. (9): columns mirrored.
    II,
    /// Eq. (10): transposed.
    III,
    /// Eq. (11): transposed and mirrored.
    IV,
}

impl Quadrant {
    /// All four quadrants.
    pub const ALL: [Quadrant; 4] = [Quadrant::I, Quadrant::II, Quadrant::III, Quadrant::IV];

    /// Rows and columns of the quadrant map of a `w` x `h` map.
    fn dims(self, w: i32, h: i32) -> (i32, i32) {
        match self {
            Quadrant::I | Quadrant::II => (h, w),
            Quadrant::III | Quadrant::IV => (w, h),
        }
    }

    /// Original pixel `(x, y)` read at quadrant-map index `(i, j)`.
    fn pixel(self, i: i32, j: i32, w: i32, h: i32) -> (i32, i32) {
        match self {
            Quadrant::I => (j, i),
            Quadrant::II => (w - 1 - j, i),
            Quadrant::III => (i, j),
            Quadrant::IV => (i, h - 1 - j),
        }
    }

    /// Direction angle in the original image frame of a quadrant-map line of slope `s`.
    pub fn angle(self, s: f32) -> f32 {
        let t = libm::atanf(s);
        normalize_angle(match self {
            Quadrant::I => t,
            Quadrant::II => PI - t,
            Quadrant::III => PI / 2.0 - t,
            Quadrant::IV => PI / 2.0 + t,
        })
    }
}

/// Slopes tried per quadrant by [`quadrant_search`] (the paper tries every `q = 1..m`; a
/// fixed count keeps the cost independent of the map size, ~0.7 degree apart).
pub const QUADRANT_SLOPES: i32 = 64;

/// `Gamma` of eq. (6) for the discrete beam of eq. (2)-(3) with slope `q / (m + 1)` on quadrant
/// map `quad`: lines `i = floor(j q / (m + 1)) + k + 1`, intercepts `k` a multiple of `delta`.
pub fn discrete_gamma(region: &BitPlane, quad: Quadrant, q: i32, q_den: i32, b: f32) -> f32 {
    let (w, h) = (region.width() as i32, region.height() as i32);
    let (n, m) = quad.dims(w, h);
    let s = q as f32 / q_den as f32;
    // eq. (3): delta = floor(b sqrt(q^2 + (m+1)^2) / (m+1)); eq. (7): lambda = sqrt(1 + s^2)
    let root = libm::sqrtf(1.0 + s * s);
    let delta = (libm::floorf(b * root) as i32).max(1);
    let lambda = root;
    let drop = libm::floorf(m as f32 * s) as i32;
    let mut count = 0u32;
    // intercepts from -drop (lines entering from the top) to n - 1, step delta
    let mut k = -(drop / delta) * delta;
    while k < n {
        for j in 0..m {
            let i = floor_i32(j as f32 * s) + k;
            if i < 0 || i >= n {
                continue;
            }
            let (x, y) = quad.pixel(i, j, w, h);
            if region.get(x, y) {
                count += 1;
            }
        }
        k += delta;
    }
    lambda * count as f32
}

/// The second approach: the four-quadrant composition, slopes `[0, pi/4]` on each quadrant
/// map. Returns the best angle (image frame) and its `Gamma`.
pub fn quadrant_search(region: &BitPlane, b: f32) -> (f32, f32) {
    let mut best = (0.0, f32::MAX);
    for quad in Quadrant::ALL {
        for q in 0..=QUADRANT_SLOPES {
            let g = discrete_gamma(region, quad, q, QUADRANT_SLOPES, b);
            if g > 0.0 && g < best.1 {
                best = (quad.angle(q as f32 / QUADRANT_SLOPES as f32), g);
            }
        }
    }
    best
}

/// The third approach: the map axis of eq. (12)-(13), from the second moments of the area to
/// cover (the region's pixels). Eq. (12) gives the axis up to a quarter turn (its `atan` loses
/// the quadrant); we take the principal axis along which the area is longest.
pub fn inertia_axis(region: &BitPlane) -> f32 {
    let (mut n, mut sx, mut sy) = (0f64, 0f64, 0f64);
    let (mut sxx, mut syy, mut sxy) = (0f64, 0f64, 0f64);
    for y in 0..region.height() {
        for (wi, &word) in region.row(y).iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let x = (wi * 64 + bits.trailing_zeros() as usize) as f64;
                bits &= bits - 1;
                let yf = y as f64;
                n += 1.0;
                sx += x;
                sy += yf;
                sxx += x * x;
                syy += yf * yf;
                sxy += x * yf;
            }
        }
    }
    if n < 1.0 {
        return 0.0;
    }
    // central moments: I_x = sum j_c^2 (columns, x), I_y = sum i_c^2 (rows, y), I_xy
    let ix = sxx - sx * sx / n;
    let iy = syy - sy * sy / n;
    let ixy = sxy - sx * sy / n;
    // the principal axis of largest spread: 1/2 atan2(2 I_xy, I_x - I_y)
    let a = 0.5 * libm::atan2(2.0 * ixy, ix - iy);
    normalize_angle(a as f32)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::{plane_words, BitPlaneMut};
    use std::vec;

    fn rect(w: usize, h: usize, f: impl Fn(i32, i32) -> bool) -> std::vec::Vec<u64> {
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                p.set(x, y, f(x, y));
            }
        }
        words
    }

    #[test]
    fn beam_spans_region_extremes() {
        let (w, h) = (100, 60);
        let words = rect(w, h, |x, y| (10..90).contains(&x) && (10..50).contains(&y));
        let region = BitPlane::new(w, h, &words).unwrap();
        let mut buf = vec![0u32; h];
        let ext = RowExtents::compute(&region, &mut buf);
        let beam = Beam::new(&ext, 0.0, 17.0);
        // extent 39 px (centres 10.5 .. 49.5): 3 gaps of 13 px
        assert_eq!(beam.lines, 4);
        assert!(beam.spacing <= 17.0 && beam.spacing > 12.9);
        let c = beam_cost(&region, &ext, &beam, 0.5);
        assert_eq!(c.segments, 4);
        assert!((c.gamma - 4.0 * 79.0).abs() < 2.5, "{c:?}");
    }

    #[test]
    fn inertia_of_long_bar_is_its_axis() {
        let (w, h) = (200, 200);
        // a bar along the diagonal y = x
        let words = rect(w, h, |x, y| (x - y).abs() < 10 && (20..180).contains(&x));
        let region = BitPlane::new(w, h, &words).unwrap();
        let a = inertia_axis(&region);
        assert!((a - PI / 4.0).abs() < 0.02, "{a}");
        let words = rect(w, h, |x, y| (80..120).contains(&x) && (10..190).contains(&y));
        let region = BitPlane::new(w, h, &words).unwrap();
        assert!((inertia_axis(&region) - PI / 2.0).abs() < 0.02);
    }

    #[test]
    fn quadrant_angles_cover_half_turn() {
        let deg = |a: f32| a * 180.0 / PI;
        assert!((deg(Quadrant::I.angle(1.0)) - 45.0).abs() < 1e-3);
        assert!((deg(Quadrant::II.angle(0.5)) - (180.0 - 26.565)).abs() < 1e-2);
        assert!((deg(Quadrant::III.angle(0.0)) - 90.0).abs() < 1e-3);
        assert!((deg(Quadrant::IV.angle(1.0)) - 135.0).abs() < 1e-3);
    }

    #[test]
    fn searches_return_the_minimum_gamma() {
        let (w, h) = (160, 120);
        let words = rect(w, h, |x, y| {
            (5..155).contains(&x)
                && (5..115).contains(&y)
                && !((60..90).contains(&x) && (40..70).contains(&y))
        });
        let region = BitPlane::new(w, h, &words).unwrap();
        let mut buf = vec![0u32; h];
        let ext = RowExtents::compute(&region, &mut buf);
        let (a, c) = exhaustive_search(&region, &ext, 17.0);
        assert!(c.segments >= 1);
        for i in 0..EXHAUSTIVE_STEPS {
            let t = PI * i as f32 / EXHAUSTIVE_STEPS as f32;
            let other = beam_cost(&region, &ext, &Beam::new(&ext, t, 17.0), 1.0);
            assert!(c.gamma <= other.gamma, "angle {a} beaten by {t}");
        }
        let (qa, g) = quadrant_search(&region, 17.0);
        assert!((0.0..PI).contains(&qa));
        for quad in Quadrant::ALL {
            for q in 0..=QUADRANT_SLOPES {
                assert!(g <= discrete_gamma(&region, quad, q, QUADRANT_SLOPES, 17.0));
            }
        }
    }
}

/// Bins of the wall-direction histogram over `[0, pi)`.
const WALL_BINS: usize = 180;

/// The dominant directions of the region's border, radians in `[0, pi)`, strongest first: the
/// orientations at which lanes run parallel to the most wall, so the fewest lane ends meet walls
/// obliquely. A histogram of the border's Sobel gradient directions (weighted by magnitude),
/// smoothed, with peaks at least 10 degrees apart. Writes up to `out.len()`; returns the count.
pub fn wall_directions(region: &BitPlane, out: &mut [f32]) -> usize {
    let mut hist = [0f32; WALL_BINS];
    let (w, h) = (region.width() as i32, region.height() as i32);
    let v = |x: i32, y: i32| if region.get(x, y) { 1.0f32 } else { 0.0 };
    let words = crate::grid::bitplane::words_per_row(w as usize);
    for y in 0..h {
        // border pixels (in the region, a 4-neighbour outside), 64 at a time, in scan order
        for wi in 0..words {
            let inner = region.shifted_word(y, wi, -1)
                & region.shifted_word(y, wi, 1)
                & region.shifted_word(y - 1, wi, 0)
                & region.shifted_word(y + 1, wi, 0);
            let mut border = region.shifted_word(y, wi, 0) & !inner;
            while border != 0 {
                let x = (wi * 64) as i32 + border.trailing_zeros() as i32;
                border &= border - 1;
                border_gradient(&mut hist, v, x, y);
            }
        }
    }
    smoothed_peaks(&hist, out)
}

/// Adds the Sobel gradient of the region's indicator `v` at border pixel `(x, y)` to the wall
/// direction histogram.
fn border_gradient(hist: &mut [f32; WALL_BINS], v: impl Fn(i32, i32) -> f32, x: i32, y: i32) {
    let gx = v(x + 1, y - 1) + 2.0 * v(x + 1, y) + v(x + 1, y + 1)
        - v(x - 1, y - 1)
        - 2.0 * v(x - 1, y)
        - v(x - 1, y + 1);
    let gy = v(x - 1, y + 1) + 2.0 * v(x, y + 1) + v(x + 1, y + 1)
        - v(x - 1, y - 1)
        - 2.0 * v(x, y - 1)
        - v(x + 1, y - 1);
    let mag = libm::sqrtf(gx * gx + gy * gy);
    if mag < 1e-3 {
        return;
    }
    let wall = normalize_angle(libm::atan2f(gy, gx) + PI / 2.0);
    let bin = (libm::roundf(wall / PI * WALL_BINS as f32) as usize) % WALL_BINS;
    hist[bin] += mag;
}

/// The peaks of the circularly smoothed histogram, strongest first, at least 10 bins apart,
/// each refined to the centroid of the raw histogram around it.
fn smoothed_peaks(hist: &[f32; WALL_BINS], out: &mut [f32]) -> usize {
    // circular smoothing, +-3 bins
    let mut smooth = [0f32; WALL_BINS];
    for (i, s) in smooth.iter_mut().enumerate() {
        for d in 0..7 {
            *s += hist[(i + WALL_BINS + d - 3) % WALL_BINS];
        }
    }
    let mut n = 0;
    while n < out.len() {
        let (i, &m) =
            smooth.iter().enumerate().fold((0, &0.0), |b, c| if c.1 > b.1 { c } else { b });
        if m <= 0.0 {
            break;
        }
        // refine to the centroid of the raw histogram around the peak
        let (mut sw, mut sa) = (0f32, 0f32);
        for d in -3i32..=3 {
            let j = (i as i32 + d).rem_euclid(WALL_BINS as i32) as usize;
            sw += hist[j];
            sa += hist[j] * d as f32;
        }
        let centre = i as f32 + if sw > 0.0 { sa / sw } else { 0.0 };
        out[n] = normalize_angle(centre * PI / WALL_BINS as f32);
        n += 1;
        for d in -10i32..=10 {
            smooth[(i as i32 + d).rem_euclid(WALL_BINS as i32) as usize] = 0.0;
        }
    }
    n
}

#[cfg(test)]
mod wall_tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::{plane_words, BitPlaneMut};
    use std::vec;

    #[test]
    fn diamond_walls_are_diagonal() {
        let (w, h) = (200usize, 200usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                p.set(x, y, (x - 100).abs() + (y - 100).abs() < 80);
            }
        }
        let mut dirs = [0f32; 2];
        assert_eq!(wall_directions(&p.view(), &mut dirs), 2);
        let deg: std::vec::Vec<f32> = dirs.iter().map(|a| a.to_degrees()).collect();
        assert!(deg.iter().any(|d| (d - 45.0).abs() < 2.0), "{deg:?}");
        assert!(deg.iter().any(|d| (d - 135.0).abs() < 2.0), "{deg:?}");
    }
}
