//! Steps B (main segments) and C (order, auxiliary segments) and completion for the chosen
//! orientation, unless its path is already built.

use crate::auto::RunnerUp;
use crate::bcdc::build::build_bcdc_path;
use crate::build::{build_path, path_score, Buffers, Built, Scene};
use crate::completion::prune::prune;
use crate::error::Buffer;
use crate::path::Waypoint;

use super::neighbours::{shortest_neighbour, Neighbours};
use super::orient::Orientation;
use super::{Approach, PlanError, PlanParams};

/// The complete path of the orientation `o` in `out`, its detours that the coverage goal no
/// longer needs pruned ([`crate::completion::prune`]; BCDC stays the paper's baseline, and
/// `auto` pricing turns pruned every build it compared already). Where `auto` names a runner-up
/// ([`crate::auto::Winner::runner_up`]), it is pruned too (built again unless `auto` kept its
/// path after the winner's: the same path, as every step is deterministic, so the plan does not
/// depend on the output's size) and the shorter kept. Then, where `auto` names neighbours of its
/// candidates ([`Orientation::centres`]), the shortest of their builds pruned replaces that
/// path if shorter ([`super::neighbours::shortest_neighbour`]). Returns the path's figures and
/// the angle of the orientation it was built at.
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn build(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    o: Orientation,
    out: &mut [Waypoint],
) -> Result<(f32, Built), PlanError> {
    let first = chosen(params, scene, bufs, o, out)?;
    let neighbours = Neighbours::of(scene, o.centres.as_slice());
    if neighbours.as_slice().is_empty() {
        return Ok(first);
    }
    // built again over a neighbour's path: without the kept paths (the same path)
    let again = Orientation { prebuilt: None, ..o };
    let rebuild =
        |bufs: &mut Buffers, out: &mut [Waypoint]| chosen(params, scene, bufs, again, out);
    shortest_neighbour(scene, bufs, &neighbours, first, out, rebuild)
}

/// The complete path of the orientation `o` and its runner-up's, pruned, the shorter kept
/// (see [`build`]).
#[inline(never)] // a frame of its own (the 1 KiB frame budget)
fn chosen(
    params: &PlanParams,
    scene: &Scene,
    bufs: &mut Buffers,
    o: Orientation,
    out: &mut [Waypoint],
) -> Result<(f32, Built), PlanError> {
    let pruned = o.prebuilt.is_some() && scene.turn_cost > 0.0;
    let built = match o.prebuilt {
        Some(b) => b,
        None if matches!(params.approach, Approach::Bcdc | Approach::BcdcBest) => {
            build_bcdc_path(scene, bufs, o.angle, out)?
        }
        None => build_path(scene, bufs, o.angle, o.variant, out)?,
    };
    // where `auto` kept the runner-up's path, it follows the winner's as built
    let end = built.waypoints;
    let built = match params.approach {
        Approach::Bcdc | Approach::BcdcBest => return Ok((o.angle, built)),
        _ if pruned => return Ok((o.angle, built)),
        _ => prune(scene, bufs, built, out),
    };
    match o.runner_up {
        Some(RunnerUp { built: Some(second), choice }) if o.prebuilt.is_some() => {
            let (head, tail) = out.split_at_mut(end);
            let second = prune(scene, bufs, second, tail);
            if path_score(scene, &second, tail) < path_score(scene, &built, head) {
                out.copy_within(end..end + second.waypoints, 0);
                return Ok((choice.angle, second));
            }
            Ok((o.angle, built))
        }
        Some(runner) => shorter_pruned(scene, bufs, o, runner.choice, built, out),
        None => Ok((o.angle, built)),
    }
}

/// `auto`'s winner `o` (built and pruned in `out`) or its runner-up pruned, whichever scores
/// less (the winner on a tie). The runner-up is built after the winner's path where it fits,
/// else over it, and then the winner is built again if it stays the better (the same path:
/// every step is deterministic), so the result does not depend on the output's size. Returns
/// the angle of the one kept and its figures.
#[inline(never)] // a frame of its own (the 1 KiB frame budget)
fn shorter_pruned(
    scene: &Scene,
    bufs: &mut Buffers,
    o: Orientation,
    runner: crate::auto::Choice,
    built: Built,
    out: &mut [Waypoint],
) -> Result<(f32, Built), PlanError> {
    let n = built.waypoints;
    let winner_score = path_score(scene, &built, out);
    let tail = &mut out[n..];
    match build_path(scene, bufs, runner.angle, runner.variant, tail) {
        Ok(second) => {
            let second = prune(scene, bufs, second, tail);
            if path_score(scene, &second, tail) < winner_score {
                out.copy_within(n..n + second.waypoints, 0);
                return Ok((runner.angle, second));
            }
            Ok((o.angle, built))
        }
        Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints => {
            let second = build_path(scene, bufs, runner.angle, runner.variant, out)?;
            let second = prune(scene, bufs, second, out);
            if path_score(scene, &second, out) < winner_score {
                return Ok((runner.angle, second));
            }
            let again = build_path(scene, bufs, o.angle, o.variant, out)?;
            Ok((o.angle, prune(scene, bufs, again, out)))
        }
        Err(e) => Err(e),
    }
}
