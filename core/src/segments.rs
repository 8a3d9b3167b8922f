//! Step 2 of the paper: the main segments, the beam's lines cut by the c-space region.
//!
//! Segments come out in the paper's order (Fig. 7): line by line along the intercept `k`, and
//! along each line in the direction of the beam, so segment `i.j` is the `j`-th piece of line `i`.

use crate::beam::{for_each_run, region_box, Beam, RowExtents};
use crate::bitplane::BitPlane;
use crate::geometry::Point;

/// Sampling step along a main line when cutting the final segments, px.
pub const CUT_STEP: f32 = 0.5;

/// `line` value of a completion target (a point to visit, not a piece of a main line).
pub const TARGET_LINE: u32 = u32::MAX;

/// A main segment: a maximal piece of one main line inside the c-space region, driven from one
/// end to the other. A segment with `a == b` and `line == TARGET_LINE` is a completion target.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MainSegment {
    /// First end (smaller parameter along the beam direction).
    pub a: Point,
    /// Second end.
    pub b: Point,
    /// Index of the main line (the intercept index `k`), or [`TARGET_LINE`].
    pub line: u32,
}

impl MainSegment {
    /// Length in px.
    pub fn length(&self) -> f32 {
        self.a.dist(self.b)
    }

    /// `true` for a completion target.
    pub fn is_target(&self) -> bool {
        self.line == TARGET_LINE
    }
}

/// Cuts every line of `beam` into main segments over `region`, writing them into `out` in the
/// paper's order. Returns how many were written, or `Err(needed_at_least)` if `out` is full.
pub fn cut_main_segments(
    region: &BitPlane,
    ext: &RowExtents,
    beam: &Beam,
    out: &mut [MainSegment],
) -> Result<usize, usize> {
    let bx = region_box(ext);
    let mut n = 0usize;
    for k in 0..beam.lines {
        for_each_run(region, bx, beam, k, CUT_STEP, |a, b| {
            if n < out.len() {
                out[n] = MainSegment { a, b, line: k };
            }
            n += 1;
        });
    }
    if n > out.len() {
        Err(n)
    } else {
        Ok(n)
    }
}
