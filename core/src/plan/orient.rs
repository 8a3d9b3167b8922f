//! Step B's orientation: the angle of the beam, by the approach asked for (`auto` and BCDC
//! build complete paths to choose it, and may leave the winner's in the output).

use core::f32::consts::PI;

use crate::auto::{auto_angle, Breadth, RunnerUp};
use crate::bcdc::build::{bcdc_angle, Sweeps};
use crate::beam::{exhaustive_search, inertia_axis, quadrant_search};
use crate::build::{Buffers, Built, Scene, Variant};
use crate::path::Waypoint;

use super::neighbours::Centres;
use super::{Approach, PlanError, PlanParams};

/// The orientation chosen: the angle, the variant to build it with, and the winner's figures
/// when its path is already in the output.
#[derive(Clone, Copy, Debug)]
pub(super) struct Orientation {
    pub(super) angle: f32,
    pub(super) variant: Variant,
    pub(super) prebuilt: Option<Built>,
    /// `auto`: a second build to prune beside the winner, the shorter kept (its path after
    /// the winner's where [`RunnerUp::built`] says so).
    pub(super) runner_up: Option<RunnerUp>,
    /// `auto`: the candidates it built in full, whose neighbours are built and pruned after
    /// it, the shortest kept if shorter ([`super::neighbours`]).
    pub(super) centres: Centres,
}

/// The beam's orientation for `params` (its fixed angle, or its approach's choice); `keep_best`:
/// `auto` keeps a copy of its best path in the output
/// ([`crate::workspace::WorkspaceLayout::keep_best_path`]).
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn orient(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    keep_best: bool,
    out: &mut [Waypoint],
) -> Result<Orientation, PlanError> {
    let mut prebuilt: Option<Built> = None;
    let mut runner_up = None;
    let mut centres = Centres::default();
    let mut variant = Variant::DEFAULT;
    let angle = match (params.angle_deg, params.approach) {
        (Some(deg), _) => crate::beam::normalize_angle(deg * PI / 180.0),
        (None, Approach::Exhaustive) => exhaustive_search(&scene.region, &scene.ext, scene.b).0,
        (None, Approach::Quadrant) => quadrant_search(&scene.region, scene.b).0,
        (None, Approach::Inertia) => inertia_axis(&scene.region),
        (None, Approach::Auto | Approach::AutoQuick) => {
            let breadth =
                if params.approach == Approach::AutoQuick { Breadth::Quick } else { Breadth::Full };
            let winner = auto_angle(scene, bufs, breadth, keep_best, out)?;
            (prebuilt, variant, runner_up) = (winner.built, winner.variant, winner.runner_up);
            centres = winner.centres;
            winner.angle
        }
        (None, Approach::Bcdc | Approach::BcdcBest) => {
            let sweeps = if params.approach == Approach::BcdcBest {
                Sweeps::AxesAndDiagonals
            } else {
                Sweeps::Axes
            };
            let (a, built) = bcdc_angle(scene, bufs, out, sweeps)?;
            prebuilt = built;
            a
        }
    };
    Ok(Orientation { angle, variant, prebuilt, runner_up, centres })
}
