//! Steps B (main segments) and C (order, auxiliary segments) and completion for the chosen
//! orientation, unless its path is already built.

use crate::bcdc::build::build_bcdc_path;
use crate::build::{build_path, Buffers, Built, Scene};
use crate::path::Waypoint;

use super::orient::Orientation;
use super::{Approach, PlanError, PlanParams};

/// The complete path of the orientation `o` in `out`, its detours that the coverage goal no
/// longer needs pruned ([`crate::completion::prune`]; BCDC stays the paper's baseline, and
/// `auto` pricing turns pruned every build it compared already).
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn build(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    o: Orientation,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let pruned = o.prebuilt.is_some() && scene.turn_cost > 0.0;
    let built = match o.prebuilt {
        Some(b) => b,
        None if matches!(params.approach, Approach::Bcdc | Approach::BcdcBest) => {
            build_bcdc_path(scene, bufs, o.angle, out)?
        }
        None => build_path(scene, bufs, o.angle, o.variant, out)?,
    };
    Ok(match params.approach {
        Approach::Bcdc | Approach::BcdcBest => built,
        _ if pruned => built,
        _ => crate::completion::prune::prune(scene, bufs, built, out),
    })
}
