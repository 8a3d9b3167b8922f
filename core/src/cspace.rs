//! Configuration space of a disc robot: where the robot's centre may go.
//!
//! A pixel belongs to the c-space when a disc of diameter `w` centred on the pixel centre
//! intersects no obstacle pixel (exact Euclidean clearance, pixels as unit squares).

use crate::bitplane::{BitPlane, BitPlaneMut};
use crate::geometry::Point;

/// Read access to a configuration space: the robot's centre may stand on pixel `(x, y)`.
pub trait Clearance {
    /// Width in pixels.
    fn width(&self) -> usize;
    /// Height in pixels.
    fn height(&self) -> usize;
    /// `true` if the robot's centre may stand on the centre of pixel `(x, y)`; `false` outside.
    fn is_free(&self, x: i32, y: i32) -> bool;

    /// `true` if the straight segment `a`-`b` stays in the c-space, sampled every half pixel.
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        let d = a.dist(b);
        let n = (d * 2.0) as usize + 1;
        for i in 0..=n {
            let p = a.lerp(b, i as f32 / n as f32);
            let (x, y) = p.pixel();
            if !self.is_free(x, y) {
                return false;
            }
        }
        true
    }
}

impl Clearance for BitPlane<'_> {
    fn width(&self) -> usize {
        BitPlane::width(self)
    }
    fn height(&self) -> usize {
        BitPlane::height(self)
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.get(x, y)
    }
}

impl Clearance for BitPlaneMut<'_> {
    fn width(&self) -> usize {
        BitPlaneMut::width(self)
    }
    fn height(&self) -> usize {
        BitPlaneMut::height(self)
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.get(x, y)
    }
}
