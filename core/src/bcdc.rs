//! Boustrophedon cellular decomposition (Choset & Pignon), the paper's baseline.
//!
//! (Being written: see issue 4. Until it lands, `bcdc_order` reports `NotImplemented`.)

use core::fmt;

use crate::beam::RowExtents;
use crate::bitplane::BitPlane;
use crate::geometry::Point;
use crate::order::Visit;
use crate::segments::MainSegment;

/// Why BCDC failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BcdcError {
    /// Not implemented yet.
    NotImplemented,
}

impl fmt::Display for BcdcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("not implemented yet")
    }
}

/// What [`bcdc_order`] produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BcdcResult {
    /// Lanes written to `segs`.
    pub segments: usize,
    /// Cells of the decomposition.
    pub cells: u32,
}

/// Decomposes `region` into cells for a sweep whose lanes run at `sweep_angle`, orders the cells,
/// writes every cell's lanes to `segs` and the visiting order to `visits`.
#[allow(clippy::too_many_arguments)]
pub fn bcdc_order<F: FnMut(Point, Point) -> f32>(
    _region: &BitPlane,
    _ext: &RowExtents,
    _b: f32,
    _sweep_angle: f32,
    _start: Point,
    _segs: &mut [MainSegment],
    _visits: &mut [Visit],
    _scratch: &mut [u32],
    _link_cost: &mut F,
) -> Result<BcdcResult, BcdcError> {
    Err(BcdcError::NotImplemented)
}
