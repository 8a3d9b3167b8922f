//! Steps B (main segments) and C (order, auxiliary segments) and completion for the chosen
//! orientation, unless its path is already built.

use crate::bcdc::build::build_bcdc_path;
use crate::build::{build_path, Buffers, Built, Scene};
use crate::path::Waypoint;

use super::orient::Orientation;
use super::{Approach, PlanError, PlanParams};

/// The complete path of the orientation `o` in `out`.
pub(super) fn build(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    o: Orientation,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    Ok(match o.prebuilt {
        Some(b) => b,
        None if matches!(params.approach, Approach::Bcdc | Approach::BcdcBest) => {
            build_bcdc_path(scene, bufs, o.angle, out)?
        }
        None => build_path(scene, bufs, o.angle, o.variant, out)?,
    })
}
