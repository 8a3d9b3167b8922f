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

/// `line` value of a wall piece: a completion segment joining the ends of two main segments of
/// neighbouring lines along the region's border.
pub const WALL_LINE: u32 = u32::MAX - 1;

/// A main segment: a maximal piece of one main line inside the c-space region, driven from one
/// end to the other (fields `a`, `b`: its ends, `a` first along the beam direction; `line`: the
/// intercept index `k` of its main line). A segment with `a == b` and `line == TARGET_LINE` is
/// a completion target. The same type is what the visiting order works on.
pub type MainSegment = crate::order::SegmentEnds;

#[allow(clippy::derivable_impls)] // the type is defined in `order`, without a derive
impl Default for MainSegment {
    fn default() -> Self {
        MainSegment { a: Point::default(), b: Point::default(), line: 0 }
    }
}

#[allow(clippy::derivable_impls)]
impl Default for crate::order::Visit {
    fn default() -> Self {
        crate::order::Visit { segment: 0, reversed: false }
    }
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
