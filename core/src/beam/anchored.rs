//! The beam anchored on walls (new, for `auto`): lines also on the long walls parallel to the
//! beam, so that lanes run right along them as a boustrophedon cell's lanes do.

use crate::beam::{Beam, RowExtents, MAX_ANCHORS};
use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::bitplane::Pixels;

/// A wall parallel to the beam becomes an anchor when at least this many robot widths of it
/// lie on one line.
const ANCHOR_MIN_WIDTHS: f32 = 4.0;

impl Beam {
    /// The beam at `angle` with lines also on the long walls parallel to it, so that lanes run
    /// right along those walls (as a boustrophedon cell's lanes do) instead of leaving a strip
    /// beside them. Between two anchors (walls, or the region's extremes) the lines are spaced
    /// evenly, at most `b` apart. `hist` is scratch, one `u32` per pixel of extent plus two.
    ///
    /// Errors: `hist` too short ([`Buffer::Scratch`]), or more walls qualify than a beam holds
    /// anchors ([`Buffer::Anchors`]: [`MAX_ANCHORS`] with the two extremes).
    pub fn anchored(
        region: &impl Pixels,
        ext: &RowExtents,
        angle: f32,
        b: f32,
        hist: &mut [u32],
    ) -> Result<Beam, CapacityError> {
        let mut beam = Beam::new(ext, angle, b);
        let (lo, hi) = ext.project(beam.normal);
        let bins = libm::ceilf(hi - lo) as usize + 2;
        if beam.lines < 2 {
            return Ok(beam);
        }
        CapacityError::check(Buffer::Scratch, bins, hist.len())?;
        let hist = &mut hist[..bins];
        hist.fill(0);
        // border pixels with the outside across the beam: walls parallel to the lines
        let (nx, ny) = (libm::roundf(beam.normal.x) as i32, libm::roundf(beam.normal.y) as i32);
        let (dx, dy) = (libm::roundf(beam.dir.x) as i32, libm::roundf(beam.dir.y) as i32);
        for y in 0..region.height() as i32 {
            for wi in 0..region.stride() {
                let word = region.word(y as usize, wi);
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
        let mut lost = 0usize;
        for i in 1..bins - 1 {
            let c = hist[i];
            if c < min_count || c < hist[i - 1] || c < hist[i + 1] {
                continue;
            }
            let v = lo + i as f32;
            let last = anchors[anchors.len() - 1];
            if v > lo + 0.5 * b && v < hi - 0.5 * b && v - last > 0.5 * b {
                if anchors.len() + 2 < MAX_ANCHORS {
                    let _ = anchors.push(v);
                } else {
                    lost += 1;
                }
            }
        }
        if lost > 0 {
            let needed = anchors.len() + lost + 2;
            return Err(CapacityError { buffer: Buffer::Anchors, needed, capacity: MAX_ANCHORS });
        }
        if anchors.len() > 1 && anchors[anchors.len() - 1] > hi - 0.5 * b {
            anchors.pop();
        }
        let _ = anchors.push(hi - 0.01);
        if anchors.len() <= 2 {
            return Ok(beam);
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
        Ok(beam)
    }
}
