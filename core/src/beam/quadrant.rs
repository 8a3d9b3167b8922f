//! The paper's second approach (Sub-section 2.1, eq. 8-11): the four-quadrant map composition,
//! the discrete slopes `q / (m + 1)` of eq. (2) in `[0, pi/4]` on each of the four reflected /
//! transposed maps, with the integer intercept step `delta` of eq. (3) and the step length
//! `lambda` of eq. (7).

use core::f32::consts::PI;

use crate::beam::normalize_angle;
use crate::geometry::floor_i32;
use crate::grid::bitplane::Pixels;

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
pub fn discrete_gamma(region: &impl Pixels, quad: Quadrant, q: i32, q_den: i32, b: f32) -> f32 {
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
pub fn quadrant_search(region: &impl Pixels, b: f32) -> (f32, f32) {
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
