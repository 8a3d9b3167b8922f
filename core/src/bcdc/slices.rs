//! The runs of one slice of the sweep, as [`for_each_run`] finds them, found faster where the
//! slice stays in one pixel row or column (BCDC sweeps along the axes: every slice does).
//! [`for_each_run`] samples the slice every `step` px and tests each sample's pixel; here the
//! pixels of the row (64 at a time) or of the column (one at a time) are read instead, and a
//! run's first and last samples are found from its first and last pixels. The samples are the
//! same `f32` expressions, so the runs are the same bit for bit.

use crate::beam::{for_each_run, Beam};
use crate::geometry::{floor_i32, Point};
use crate::grid::bitplane::Pixels;

/// Calls `run(a, b)` for every maximal run of samples of line `k` of `beam` inside `region`, as
/// [`for_each_run`] does (the same runs, the same points).
pub(super) fn slice_runs<F: FnMut(Point, Point)>(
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
    // sample i, exactly as for_each_run computes it
    let at = |i: i32| Point::new(start.x + dstep.x * i as f32, start.y + dstep.y * i as f32);
    let (first, last) = (at(0), at(n.max(0)));
    let same_row = floor_i32(first.y) == floor_i32(last.y);
    let same_col = floor_i32(first.x) == floor_i32(last.x);
    if n < 0 || !(same_row && dstep.x > 0.0 || same_col && dstep.y > 0.0) {
        return for_each_run(region, bx, beam, k, step, run);
    }
    // the samples' coordinate along the slice rises with i (each product and sum rounds
    // monotonically), the other stays in one pixel: sample i is inside when its pixel along
    // the slice is
    let along_x = same_row && dstep.x > 0.0;
    let coord = |i: i32| if along_x { at(i).x } else { at(i).y };
    let d = if along_x { dstep.x } else { dstep.y };
    let s0 = coord(0);
    // the first sample whose pixel along the slice is at least `c` (n + 1: none)
    let first_at = |c: i32| -> i32 {
        let guess = libm::ceilf((c as f32 - s0) / d);
        let mut i = if guess.is_finite() { (guess as i32).clamp(0, n + 1) } else { 0 };
        while i > 0 && floor_i32(coord(i - 1)) >= c {
            i -= 1;
        }
        while i <= n && floor_i32(coord(i)) < c {
            i += 1;
        }
        i
    };
    let (c_lo, c_hi) = (floor_i32(coord(0)), floor_i32(coord(n)));
    let mut emit = |p0: i32, p1: i32| {
        // pixels p0..=p1 along the slice are inside: their samples are a run
        let (ia, ib) = (first_at(p0), first_at(p1 + 1) - 1);
        if ia <= ib {
            run(at(ia), at(ib));
        }
    };
    if along_x {
        let y = floor_i32(first.y);
        if y < 0 || y as usize >= region.height() {
            return;
        }
        let lo = c_lo.max(0);
        let hi = c_hi.min(region.width() as i32 - 1);
        if lo > hi {
            return;
        }
        let row = |wi: usize| region.word(y as usize, wi);
        let mut x = lo;
        while x <= hi {
            let Some(a) = next_bit(row, x, hi, true) else { break };
            let b = next_bit(row, a, hi, false).map_or(hi, |e| e - 1);
            emit(a, b);
            x = b + 1;
        }
    } else {
        let x = floor_i32(first.x);
        let mut open: Option<i32> = None;
        for y in c_lo..=c_hi {
            match (region.get(x, y), open) {
                (true, None) => open = Some(y),
                (false, Some(a)) => {
                    emit(a, y - 1);
                    open = None;
                }
                _ => {}
            }
        }
        if let Some(a) = open {
            emit(a, c_hi);
        }
    }
}

/// The first pixel `x` in `from..=to` of `row` whose bit is `set` (`to` below the row's width).
fn next_bit(row: impl Fn(usize) -> u64, from: i32, to: i32, set: bool) -> Option<i32> {
    let mut wi = (from / 64) as usize;
    let mut word = if set { row(wi) } else { !row(wi) };
    word &= u64::MAX << (from % 64);
    loop {
        if word != 0 {
            let x = (wi * 64) as i32 + word.trailing_zeros() as i32;
            return (x <= to).then_some(x);
        }
        wi += 1;
        if (wi * 64) as i32 > to {
            return None;
        }
        word = if set { row(wi) } else { !row(wi) };
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::beam::{region_box, RowExtents, RowSpan};
    use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
    use core::f32::consts::PI;
    use std::vec;
    use std::vec::Vec;

    /// The same runs as `for_each_run`, bit for bit, on random regions, at the axes and near
    /// them (where the fast path gives way to the samples).
    #[test]
    fn the_same_runs_as_the_samples() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for trial in 0..40 {
            let (w, h) = (40 + (rand() % 150) as usize, 30 + (rand() % 120) as usize);
            let mut words = vec![0u64; plane_words(w, h)];
            let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
            // blobs of free pixels, some touching the border
            for _ in 0..(5 + rand() % 30) {
                let (cx, cy) = ((rand() % w as u64) as i32, (rand() % h as u64) as i32);
                let (rx, ry) = (1 + (rand() % 30) as i32, 1 + (rand() % 20) as i32);
                for y in cy - ry..=cy + ry {
                    for x in cx - rx..=cx + rx {
                        if (0..w as i32).contains(&x) && (0..h as i32).contains(&y) {
                            p.set(x, y, trial % 3 != 0 || (x + y) % 7 != 0);
                        }
                    }
                }
            }
            let region = BitPlane::new(w, h, &words).unwrap();
            let mut spans = vec![RowSpan::EMPTY; h];
            let ext = RowExtents::compute(&region, &mut spans);
            if ext.is_empty() {
                continue;
            }
            let bx = region_box(&ext);
            for angle in [0.0, PI / 2.0, 1e-4, PI / 2.0 + 1e-4, PI - 1e-4, 0.3] {
                let beam = Beam::new(&ext, angle, 1.0);
                for k in 0..beam.lines {
                    for step in [0.5f32, 0.37] {
                        let mut want = Vec::new();
                        for_each_run(&region, bx, &beam, k, step, |a, b| want.push((a, b)));
                        let mut got = Vec::new();
                        slice_runs(&region, bx, &beam, k, step, |a, b| got.push((a, b)));
                        let bits = |v: &Vec<(Point, Point)>| -> Vec<[u32; 4]> {
                            v.iter()
                                .map(|(a, b)| {
                                    [a.x.to_bits(), a.y.to_bits(), b.x.to_bits(), b.y.to_bits()]
                                })
                                .collect()
                        };
                        assert_eq!(bits(&got), bits(&want), "trial {trial} angle {angle} k {k}");
                    }
                }
            }
        }
    }
}
