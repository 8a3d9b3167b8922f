//! The last completion round: what is still missing after the re-order, added as out-and-back
//! spurs, which keep every leg already there.

use crate::build::{Buffers, Built, Completion, Scene};
use crate::completion::add_completion_targets;
use crate::completion::nearest::nearest_on_path;
use crate::error::PlanError;
use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::path::{LegKind, Waypoint};
use crate::route::RouteError;

/// The last completion round: the re-order changed the links, and with them what they covered,
/// so what is still missing is added as out-and-back spurs, which keep every leg already there.
pub(crate) fn spur_round(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    n: usize,
    built: &mut Built,
    out: &mut [Waypoint],
) -> Result<usize, PlanError> {
    let round = add_completion_targets(
        scene,
        bufs,
        n_main,
        n,
        &out[..built.waypoints],
        Completion::Points,
    )?;
    let n2 = round.end;
    // each spur ends on its target, so it covers at least the target's disc: with every spur
    // added, the path covers what the round counted on
    built.goal_sure = round.met;
    for t in n..n2 {
        let target = bufs.segs[t].a;
        match add_spur(scene, bufs, out, built.waypoints, target)? {
            Ok((len, extra, reached)) => {
                built.waypoints = len;
                built.length += extra;
                if !reached {
                    // the spur went as near as the robot gets: the target itself is left out
                    built.skipped += 1;
                    built.goal_sure = false;
                }
            }
            Err(e) => {
                match e {
                    RouteError::Capacity(_) => built.over_budget += 1,
                    _ => built.skipped += 1,
                }
                built.goal_sure = false;
            }
        }
    }
    Ok(n2)
}

/// Adds an out-and-back detour to `target` from the nearest point of the path `out[..len]`,
/// or where the router cannot reach `target`, to the point nearest to it that the robot
/// reaches ([`crate::route::Router::route_toward_here`]: it covers what it can of the
/// target's area). Returns the new length, the added distance and whether the spur reached
/// `target`, or why the router did not route.
pub(crate) fn add_spur(
    scene: &Scene,
    bufs: &mut Buffers,
    out: &mut [Waypoint],
    len: usize,
    target: Point,
) -> Result<Result<(usize, f32, bool), RouteError>, PlanError> {
    if len == 0 {
        return Ok(Err(RouteError::Unreachable));
    }
    let best = nearest_on_path(&out[..len], target);
    let (_, i, p) = best;
    let (dist, route) = match bufs.router.route_toward_here(&scene.space, p, target) {
        Ok(r) => r,
        Err(e) => return Ok(Err(e)),
    };
    // new points: p, route[1..], reversed route[..len-1] (back to p)
    let k = route.len();
    let reached = route.last() == Some(&target);
    let leg = if i < len { out[i].leg } else { LegKind::Auxiliary };
    let add = 1 + (k - 1) + (k - 1);
    CapacityError::check(Buffer::Waypoints, len + add, out.len())?;
    out.copy_within(i..len, i + add);
    let mut j = i;
    out[j] = Waypoint { p, leg };
    j += 1;
    for &q in route.iter().skip(1) {
        out[j] = Waypoint { p: q, leg: LegKind::Auxiliary };
        j += 1;
    }
    for &q in route.iter().rev().skip(1) {
        out[j] = Waypoint { p: q, leg: LegKind::Auxiliary };
        j += 1;
    }
    Ok(Ok((len + add, 2.0 * dist, reached)))
}
