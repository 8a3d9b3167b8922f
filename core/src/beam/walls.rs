//! The region's dominant wall directions (new, for `auto`): lanes parallel to the main walls
//! meet the fewest walls obliquely.

use core::f32::consts::PI;

use crate::beam::normalize_angle;
use crate::grid::bitplane::Pixels;

/// Bins of the wall-direction histogram over `[0, pi)`.
pub const WALL_BINS: usize = 180;
/// `u32` words of scratch [`wall_directions`] needs: the histogram and its smoothed copy.
pub const WALL_SCRATCH_WORDS: usize = 2 * WALL_BINS;

/// The dominant directions of the region's border, radians in `[0, pi)`, strongest first: the
/// orientations at which lanes run parallel to the most wall, so the fewest lane ends meet walls
/// obliquely. A histogram of the border's Sobel gradient directions (weighted by magnitude),
/// smoothed, with peaks at least 10 degrees apart. Writes up to `out.len()`; returns the count.
/// `scratch` holds the histograms (at least [`WALL_SCRATCH_WORDS`] words, else nothing is found;
/// the planner lends the order scratch, idle until the candidates are estimated).
pub fn wall_directions(region: &impl Pixels, scratch: &mut [u32], out: &mut [f32]) -> usize {
    let Some(scratch) = scratch.get_mut(..WALL_SCRATCH_WORDS) else { return 0 };
    let (hist, smooth) = scratch.split_at_mut(WALL_BINS);
    let (hist, smooth): (&mut [f32], &mut [f32]) =
        (bytemuck::cast_slice_mut(hist), bytemuck::cast_slice_mut(smooth));
    hist.fill(0.0);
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
                border_gradient(hist, v, x, y);
            }
        }
    }
    smoothed_peaks(hist, smooth, out)
}

/// Adds the Sobel gradient of the region's indicator `v` at border pixel `(x, y)` to the wall
/// direction histogram.
fn border_gradient(hist: &mut [f32], v: impl Fn(i32, i32) -> f32, x: i32, y: i32) {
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
fn smoothed_peaks(hist: &[f32], smooth: &mut [f32], out: &mut [f32]) -> usize {
    // circular smoothing, +-3 bins
    smooth.fill(0.0);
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
        let mut scratch = [0u32; WALL_SCRATCH_WORDS];
        assert_eq!(wall_directions(&p.view(), &mut scratch, &mut dirs), 2);
        let deg: std::vec::Vec<f32> = dirs.iter().map(|a| a.to_degrees()).collect();
        assert!(deg.iter().any(|d| (d - 45.0).abs() < 2.0), "{deg:?}");
        assert!(deg.iter().any(|d| (d - 135.0).abs() < 2.0), "{deg:?}");
    }
}
