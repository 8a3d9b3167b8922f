//! `auto`'s neighbour builds: on small maps, the orientations a degree or two beside the
//! candidates built in full, each built the default way and pruned, the shortest kept.
//!
//! The complete path's length is a rough function of the orientation: a degree apart it can
//! differ by 5 % (the lanes meet the walls' pixel steps otherwise, and the prune removes more
//! or fewer detours), which neither the proxy's 2° scan nor the estimate resolves. Only builds
//! sample it, and they cost in proportion to the map: [`NEIGHBOUR_BUDGET_PX`] spends them where
//! they are cheap. They come after `auto`'s choice is built and pruned and replace it only
//! where shorter, so they never lengthen a plan.

use core::f32::consts::PI;

use crate::build::{build_path, cover_path, goal_shortfall, path_score, Buffers, Built, Scene};
use crate::build::{Variant, UNREACHABLE_COST};
use crate::completion::prune::prune;
use crate::error::Buffer;
use crate::path::Waypoint;

use super::PlanError;

/// The work budget of the neighbour builds, in builds times coverable pixels: a neighbour is
/// built while (the neighbours built so far + 1) × the coverable pixels stay within it. A build
/// and prune of the default variant costs instructions in proportion to the coverable pixels,
/// 1.1-3.7 k per pixel on the paper's small rooms (callgrind, `plan_maps --repeat 1`, the
/// instructions added divided by the neighbours built: 02_002 30 M a build at 28 k pixels,
/// 02_003 51 M at 34 k, 02_001 51 M at 14 k), beside 17 k per pixel for a whole `auto` plan of
/// 02_002. So the budget caps a plan's neighbour work at about 0.37 G instructions whatever the
/// map (3.5 % of the ten paper maps' planning; the small maps get several neighbours, a map of
/// more than this many coverable pixels none).
pub(crate) const NEIGHBOUR_BUDGET_PX: u64 = 100_000;
/// Offsets (degrees) of the neighbours from each centre, nearest first.
const NEIGHBOUR_DEG: [f32; 2] = [1.0, 2.0];
/// Centres: the candidates `auto` built in full, best by its estimate first.
pub(crate) const NEIGHBOUR_CENTRES: usize = 2;
/// Most neighbours: both sides of each centre at each offset.
const MAX_NEIGHBOURS: usize = NEIGHBOUR_CENTRES * 2 * NEIGHBOUR_DEG.len();
/// Orientations closer than this (radians) count as one.
const SAME_ANGLE: f32 = 0.75 * PI / 180.0;

/// The orientations whose neighbours are built: `auto`'s candidates built in full, best first
/// (none where it names none). Small, as it rides in `auto`'s answer through frames that the
/// Cortex-M budget of 1 KiB a frame bounds; the neighbours are found from it where built.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Centres {
    angles: [f32; NEIGHBOUR_CENTRES],
    len: usize,
}

impl Centres {
    /// The first [`NEIGHBOUR_CENTRES`] of `angles`.
    pub(crate) fn of(angles: impl Iterator<Item = f32>) -> Centres {
        let mut c = Centres::default();
        for (slot, a) in c.angles.iter_mut().zip(angles) {
            *slot = a;
            c.len += 1;
        }
        c
    }

    /// The angles, best first.
    pub(crate) fn as_slice(&self) -> &[f32] {
        &self.angles[..self.len]
    }
}

/// The orientations of the neighbour builds, in the order they are built.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Neighbours {
    angles: [f32; MAX_NEIGHBOURS],
    len: usize,
}

impl Neighbours {
    /// The neighbours of `centres` (each built in full by `auto`, best first) that the budget
    /// affords on `scene`: at each offset of [`NEIGHBOUR_DEG`], each centre's two sides, the
    /// best centre's first; none that is a centre or another neighbour already.
    pub(crate) fn of(scene: &Scene, centres: &[f32]) -> Neighbours {
        let mut n = Neighbours::default();
        let px = scene.coverable_px.max(1);
        let same = |a: f32, b: f32| {
            let d = libm::fabsf(a - b);
            d.min(PI - d) < SAME_ANGLE
        };
        for &d in &NEIGHBOUR_DEG {
            for &c in centres.iter().take(NEIGHBOUR_CENTRES) {
                for side in [-1.0, 1.0] {
                    if (n.len as u64 + 1) * px > NEIGHBOUR_BUDGET_PX || n.len == MAX_NEIGHBOURS {
                        return n;
                    }
                    let a = crate::beam::normalize_angle(c + side * d * PI / 180.0);
                    let taken = centres.iter().chain(n.as_slice()).any(|&b| same(a, b));
                    if !taken {
                        n.angles[n.len] = a;
                        n.len += 1;
                    }
                }
            }
        }
        n
    }

    /// The angles, in build order.
    pub(crate) fn as_slice(&self) -> &[f32] {
        &self.angles[..self.len]
    }
}

/// The plan so far (`built`, pruned, in `out`, at `angle`) or the shortest of the neighbours'
/// builds pruned, whichever scores less (the plan so far on a tie). Each neighbour is built
/// after the kept path where it fits, else over it; then the kept path is built again by
/// `rebuild` (the same path: every step is deterministic), so the result does not depend on the
/// output's size, but for a neighbour whose path the whole output cannot hold (not a candidate,
/// as `auto`'s lapped builds).
#[inline(never)] // a frame of its own (the 1 KiB frame budget)
pub(super) fn shortest_neighbour(
    scene: &Scene,
    bufs: &mut Buffers,
    neighbours: &Neighbours,
    (angle, built): (f32, Built),
    out: &mut [Waypoint],
    rebuild: impl FnOnce(&mut Buffers, &mut [Waypoint]) -> Result<(f32, Built), PlanError>,
) -> Result<(f32, Built), PlanError> {
    let mut best = (path_score(scene, &built, out), angle, built);
    // a neighbour's build holds the best score (else the plan so far does)
    let mut neighbour_best = false;
    // the best path was built over (by a neighbour's that did not fit after it)
    let mut overwritten = false;
    for &a in neighbours.as_slice() {
        let n = if overwritten { 0 } else { best.2.waypoints };
        let (b, at) = match build_path(scene, bufs, a, Variant::DEFAULT, &mut out[n..]) {
            Ok(b) => (b, n),
            Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints && n > 0 => {
                overwritten = true;
                match build_path(scene, bufs, a, Variant::DEFAULT, out) {
                    Ok(b) => (b, 0),
                    // a neighbour's path longer than the output is not a candidate (as `auto`'s
                    // lapped builds): the plan so far is built again
                    Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints => continue,
                    Err(e) => return Err(e),
                }
            }
            Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints => continue,
            Err(e) => return Err(e),
        };
        let b = pruned_score(scene, bufs, b, &mut out[at..]);
        if b.0 < best.0 && b.0 < UNREACHABLE_COST {
            out.copy_within(at..at + b.1.waypoints, 0);
            (best, neighbour_best, overwritten) = ((b.0, a, b.1), true, false);
        }
    }
    match (overwritten, neighbour_best) {
        (false, _) => Ok((best.1, best.2)),
        (true, false) => rebuild(bufs, out),
        (true, true) => {
            let b = build_path(scene, bufs, best.1, Variant::DEFAULT, out)?;
            Ok((best.1, pruned_score(scene, bufs, b, out).1))
        }
    }
}

/// `built` (its path in `out`) pruned, and its score with the shortfall from the coverage goal.
fn pruned_score(
    scene: &Scene,
    bufs: &mut Buffers,
    built: Built,
    out: &mut [Waypoint],
) -> (f32, Built) {
    let b = prune(scene, bufs, built, out);
    let short = if b.goal_sure {
        0.0
    } else {
        goal_shortfall(scene, cover_path(scene, bufs, &out[..b.waypoints]))
    };
    (path_score(scene, &b, out) + short, b)
}
