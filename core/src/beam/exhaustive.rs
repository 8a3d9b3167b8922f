//! The paper's first approach (Sub-section 2.1, eq. 5-7): the slope search over `D = [0, pi)`
//! minimising `Gamma`.

use core::f32::consts::PI;

use crate::beam::{beam_cost, Beam, BeamCost, RowExtents};
use crate::grid::bitplane::Pixels;

/// Number of slopes the exhaustive search tries over `[0, pi)`.
pub const EXHAUSTIVE_STEPS: u32 = 360;

/// The first approach: slope search over `D = [0, pi)` (eq. 5), minimising `Gamma`.
/// Returns the best angle and its cost.
pub fn exhaustive_search(region: &impl Pixels, ext: &RowExtents, b: f32) -> (f32, BeamCost) {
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
