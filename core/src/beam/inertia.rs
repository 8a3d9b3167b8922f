//! The paper's third approach (Sub-section 2.1, eq. 12-13): the map's inertia axis.

use crate::beam::normalize_angle;
use crate::grid::bitplane::Pixels;

/// The third approach: the map axis of eq. (12)-(13), from the second moments of the area to
/// cover (the region's pixels). Eq. (12) gives the axis up to a quarter turn (its `atan` loses
/// the quadrant); we take the principal axis along which the area is longest.
pub fn inertia_axis(region: &impl Pixels) -> f32 {
    let (mut n, mut sx, mut sy) = (0f64, 0f64, 0f64);
    let (mut sxx, mut syy, mut sxy) = (0f64, 0f64, 0f64);
    for y in 0..region.height() {
        for wi in 0..region.stride() {
            let word = region.word(y, wi);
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
