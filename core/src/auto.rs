//! `auto` (new): the beam oriented by the length of the complete path rather than by `Gamma`.
//!
//! It collects candidate orientations (the dominant wall directions of the region, the inertia
//! axis, the best local minima of a cheap proxy: `Gamma` plus a link per segment), ranks them
//! by an estimate of the complete path, builds the best few in full (each with the uniform and
//! the wall-anchored beam and three ways of completion) and keeps the best by
//! [`crate::build::path_score`]. On small maps it names the neighbours of the orientations
//! built in full (a degree or two beside them), which the plan builds and prunes after it
//! ([`crate::plan::neighbours`]).

use core::f32::consts::PI;

use crate::bcdc::build::{build_bcdc_within, build_cells_lapped, Sweeps};
use crate::beam::walls::WALL_SCRATCH_WORDS;
use crate::beam::{beam_cost, inertia_axis, wall_directions, Beam};
use crate::build::{
    build_path, cover_path, cut_lanes, emit, goal_shortfall, lane_spacing, lanes, path_score,
    BeamKind, Buffers, Built, Completion, OrderEffort, Scene, Variant, UNREACHABLE_COST,
};
use crate::completion::hug_memo::{start_hug_memo, HugMemo};
use crate::completion::laps::has_islands;
use crate::completion::nearest::{index_path, nearest_indexed};
use crate::completion::prune::prune;
use crate::completion::{add_completion_targets, finish, finish_from, FirstRound};
use crate::error::{Buffer, CapacityError, PlanError};
use crate::path::Waypoint;
use crate::plan::neighbours::Centres;
use crate::tour::ItemKind;

/// `auto`: orientations scanned by the proxy.
const AUTO_SCAN_STEPS: u32 = 90;
/// `auto`: candidate orientations planned in full.
const AUTO_CANDIDATES: usize = 2;
/// `auto`: candidates built in full (the best by estimate), by length alone. A third was
/// built until issue 22's measurements: on the ten paper maps and on twelve of the thirteen
/// furnished plans of `maps/generated` none of its builds was the shortest (the winners'
/// orientations ranked first or second by the estimate; on furn_06, where no build reaches the
/// goal in its workspace, the third scored best among them), and dropping it takes a
/// tenth of `auto`'s instructions off the ten maps with the same plans.
const AUTO_FULL_BUILDS: usize = 2;
/// `auto`: candidates built in full when turns are priced: there the third pays (02_003: its
/// orientation turns the least, and wins by length plus turning).
const AUTO_FULL_BUILDS_PRICED: usize = 3;
/// `auto`: maps larger than this many pixels build only the best estimate in full.
const AUTO_LARGE_MAP_PX: usize = 4_000_000;
/// `auto`: candidates closer than this (radians) count as one.
const AUTO_SAME_ANGLE: f32 = 0.75 * PI / 180.0;
/// `auto`: BCDC's plans with more cells (with lanes) than this are not among its builds: a
/// furnished room has hundreds, and BCDC's cell order would take longer than all of `auto`'s
/// own builds (the paper's maps have 4-45, and 66 and 80 on 03_001, where BCDC's plans are a
/// third longer than `auto`'s).
const AUTO_BCDC_MAX_CELLS: usize = 64;
/// `auto`: dominant wall directions tried.
const AUTO_WALL_DIRECTIONS: usize = 3;
/// `auto-quick`: dominant wall directions tried.
const AUTO_QUICK_WALL_DIRECTIONS: usize = 2;
/// `auto`: weight of a segment in the proxy, in line spacings (one link per segment).
const AUTO_SEGMENT_WEIGHT: f32 = 1.5;

/// `auto` keeps a beam's lane path for its other completion variants when it takes at most
/// this share of the output (1 / this).
const LANES_COPY_SHARE: usize = 4;

/// How wide `auto`'s search of the orientation is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Breadth {
    /// [`crate::plan::Approach::Auto`]: every candidate (the wall directions, the inertia
    /// axis, the proxy's minima), the best few built in full, both beams, every completion.
    Full,
    /// [`crate::plan::Approach::AutoQuick`]: the two main wall directions and the inertia axis,
    /// the best one built, the uniform beam with point targets only.
    Quick,
}

/// What `auto` chose: the orientation and the variant of the best complete build, and its
/// figures if its path is in `out` (else the caller builds it again, the same as every step is
/// deterministic).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Winner {
    pub(crate) angle: f32,
    pub(crate) variant: Variant,
    pub(crate) built: Option<Built>,
    /// The second best build, where its score is within [`RUNNER_UP_MARGIN`] of the winner's
    /// and turns are not priced: the prune may make it the shorter ([`crate::plan`] prunes
    /// both and keeps the shorter).
    pub(crate) runner_up: Option<RunnerUp>,
    /// The candidates built in full, whose neighbours the plan builds too on small maps
    /// ([`crate::plan::neighbours::Neighbours::of`]).
    pub(crate) centres: Centres,
}

/// `auto`'s second best build, and its figures if its path is kept in the output: at the end
/// of the kept part while `full_builds` runs, then right after the winner's (`out[w..w + n]`,
/// `w` the winner's waypoints) once `auto_angle` has copied it there; else the caller builds it
/// again, the same path, as every step is deterministic.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RunnerUp {
    pub(crate) choice: Choice,
    pub(crate) built: Option<Built>,
}

/// How far behind the winner (a share of its score) the second best build is pruned too, by
/// length alone. A margin, not a bound (the prune shortened 02_001's lapped build by 5 %): the
/// runner-ups that won on the ten paper maps were 0.1-1.1 % behind (02_002, 03_001, 02_001),
/// and a build further behind is not built again, which keeps the cost of the second build and
/// prune to the plans where it may pay.
pub(crate) const RUNNER_UP_MARGIN: f32 = 0.02;

/// `auto`: collect candidate orientations (the main wall directions, the inertia axis, the best
/// local minima of a cheap proxy: `Gamma` plus a link per segment), rank them by an estimate of
/// the complete path, build the best few in full and keep the shortest. [`Breadth::Quick`]:
/// fewer candidates, one built, one way. `keep_best`: the best path so far is kept in the
/// second half of `out` (else the caller builds the winner again unless it was the last).
pub(crate) fn auto_angle(
    scene: &Scene,
    bufs: &mut Buffers,
    breadth: Breadth,
    keep_best: bool,
    out: &mut [Waypoint],
) -> Result<Winner, PlanError> {
    let mut cands: heapless::Vec<(f32, f32), 16> = heapless::Vec::new();
    let push = |cands: &mut heapless::Vec<(f32, f32), 16>, a: f32| {
        let a = crate::beam::normalize_angle(a);
        let close = |b: f32| {
            let d = libm::fabsf(a - b);
            d.min(PI - d) < AUTO_SAME_ANGLE
        };
        if !cands.iter().any(|&(_, b)| close(b)) {
            let _ = cands.push((0.0, a));
        }
    };
    // lanes parallel to the main walls meet the fewest walls obliquely
    let mut dirs = [0f32; AUTO_WALL_DIRECTIONS];
    CapacityError::check(Buffer::Scratch, WALL_SCRATCH_WORDS, bufs.order_scratch.len())?;
    let nd = wall_directions(&scene.region, bufs.order_scratch, &mut dirs);
    // quick: the two main wall directions (the third has rarely won)
    let nd = match breadth {
        Breadth::Full => nd,
        Breadth::Quick => nd.min(AUTO_QUICK_WALL_DIRECTIONS),
    };
    for &d in &dirs[..nd] {
        push(&mut cands, d);
    }
    push(&mut cands, inertia_axis(&scene.region));
    if breadth == Breadth::Full {
        proxy_minima(scene, &mut cands, push);
    }
    for c in cands.iter_mut() {
        c.0 = estimate_path(scene, bufs, c.1, out)?;
    }
    cands.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    // large maps: one orientation built in full keeps them within seconds
    let full = if breadth == Breadth::Quick
        || scene.region.width() * scene.region.height() > AUTO_LARGE_MAP_PX
    {
        1
    } else if scene.turn_cost > 0.0 {
        AUTO_FULL_BUILDS_PRICED
    } else {
        AUTO_FULL_BUILDS
    };
    let cands = &cands[..cands.len().min(full)];
    // by length alone, the full breadth and the usual builds: their neighbours where cheap
    let centres = if breadth == Breadth::Full && full == AUTO_FULL_BUILDS {
        Centres::of(cands.iter().map(|c| c.1))
    } else {
        Centres::default()
    };
    let with = |w: Winner| Winner { centres, ..w };
    // the best path so far is kept in the second half of `out` (no rebuild of the winner);
    // a path that needs more than half builds again with all of it; BCDC's plans are builds
    // too (not in a hurry, nor on the large maps)
    let cells = full > 1;
    if !keep_best {
        return full_builds(scene, bufs, cands, breadth, cells, out, None).map(with);
    }
    let half = out.len() / 2;
    let (work, keep) = out.split_at_mut(half);
    match full_builds(scene, bufs, cands, breadth, cells, work, Some(keep)) {
        Ok(w @ Winner { built: Some(built), .. }) => {
            out.copy_within(half..half + built.waypoints, 0);
            // the runner-up's path, kept at the end of `keep`, right after the winner's
            if let Some(RunnerUp { built: Some(second), .. }) = w.runner_up {
                out.copy_within(out.len() - second.waypoints.., built.waypoints);
            }
            Ok(with(w))
        }
        Err(PlanError::Capacity(CapacityError { buffer: Buffer::Waypoints, .. }))
        | Ok(Winner { built: None, .. }) => {
            full_builds(scene, bufs, cands, breadth, cells, out, None).map(with)
        }
        Err(e) => Err(e),
    }
}

/// `auto`'s candidates from the proxy: the best local minima of `Gamma` plus a link per
/// segment over [`AUTO_SCAN_STEPS`] orientations.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn proxy_minima(
    scene: &Scene,
    cands: &mut heapless::Vec<(f32, f32), 16>,
    push: impl Fn(&mut heapless::Vec<(f32, f32), 16>, f32),
) {
    let mut proxy = [0f32; AUTO_SCAN_STEPS as usize];
    for (i, p) in proxy.iter_mut().enumerate() {
        let a = PI * i as f32 / AUTO_SCAN_STEPS as f32;
        let beam = Beam::new(&scene.ext, a, lane_spacing(scene.b));
        let c = beam_cost(&scene.region, &scene.ext, &beam, 2.0);
        *p = c.gamma + AUTO_SEGMENT_WEIGHT * c.segments as f32 * beam.spacing;
    }
    // local minima of the circular proxy, best first
    let n = proxy.len();
    let mut minima: heapless::Vec<(f32, f32), 8> = heapless::Vec::new();
    for i in 0..n {
        let (l, r) = (proxy[(i + n - 1) % n], proxy[(i + 1) % n]);
        if proxy[i] <= l && proxy[i] < r {
            let a = PI * i as f32 / AUTO_SCAN_STEPS as f32;
            if minima.is_full() {
                minima.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
                if minima[minima.len() - 1].0 <= proxy[i] {
                    continue;
                }
                minima.pop();
            }
            let _ = minima.push((proxy[i], a));
        }
    }
    minima.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    for &(_, a) in minima.iter().take(AUTO_CANDIDATES) {
        push(cands, a);
    }
}

/// `auto`'s complete builds, in two stages. First, for each orientation of `cands`, the uniform
/// and (where it differs) the wall-anchored beam, its lanes ordered and completed with point
/// targets (the variant that wins most often). Then the two beams that came out best are
/// completed the two other ways (wall pieces and point targets; wall pieces first and every
/// point target as a spur), their lanes' order kept from the first stage. Returns the best
/// build and, if its path is at hand, its figures: with `keep`, the best path is copied there
/// as it is found; without, only when the best build was the last one (its path is still in
/// `out`). [`Breadth::Quick`]: the uniform beams with point targets only. `cells`: BCDC's plan
/// of each axis is a build too, given up where its lanes or its cell order are already as long
/// as the best build so far, and BCDC's lanes of the axis where its plan was shorter, lapped
/// along the outer contour ([`build_cells_lapped`]).
pub(crate) fn full_builds(
    scene: &Scene,
    bufs: &mut Buffers,
    cands: &[(f32, f32)],
    breadth: Breadth,
    cells: bool,
    out: &mut [Waypoint],
    keep: Option<&mut [Waypoint]>,
) -> Result<Winner, PlanError> {
    let mut pick =
        Pick { best: None, second: None, best_built: None, second_built: None, last: None, keep };
    // the saved visits hold the finalists' lane orders until the lapped builds
    bufs.hugs = HugMemo::Off;
    // the beams of the second stage, best first by their first-stage score
    let mut finalists: heapless::Vec<Finalist, AUTO_MAX_BEAMS> = heapless::Vec::new();
    // pricing turns, the winners are less often among the best with point targets: then every
    // beam is completed all three ways
    let wanted = if scene.turn_cost > 0.0 { AUTO_MAX_BEAMS } else { AUTO_FINALISTS };
    // every beam is kept in the list (those past `wanted` without a slot): where none of the
    // best `wanted` meets the goal with point targets, all of them go on (below)
    // the finalists' lanes' orders live in the saved visits, a slot each (and one for the beam
    // being built)
    let slot_len = bufs.saved.len() / (wanted + 1);
    for &(_, a) in cands {
        for beam in [BeamKind::Uniform, BeamKind::Anchored] {
            if beam == BeamKind::Anchored
                && (breadth == Breadth::Quick || !anchors_differ(scene, bufs, a)?)
            {
                continue; // the anchored beam is the uniform one
            }
            let (lanes_built, n_main) = lanes(scene, bufs, a, beam, OrderEffort::Full, out)?;
            // lanes already as long as the best complete path: completion only adds to them
            // (the re-order with the completion items starts from the lanes' searched order
            // and has never been seen to recover more than the items cost)
            let lanes_score = path_score(scene, &lanes_built, out);
            if pick.best.is_some_and(|(s, _)| lanes_score >= s) {
                continue;
            }
            // the lanes' order, for the second stage: into a free slot of the saved visits
            let slot = match breadth {
                Breadth::Full => free_slot(&finalists, wanted),
                Breadth::Quick => None,
            };
            if let Some(at) = slot.map(|k| k * slot_len).filter(|_| n_main <= slot_len) {
                debug_assert_eq!(bufs.hugs, HugMemo::Off, "the saved visits hold the hug memo");
                bufs.saved[at..at + n_main].copy_from_slice(&bufs.visits[..n_main]);
            }
            let variant = Variant { beam, completion: Completion::Points };
            let (built, first) = finish(scene, bufs, n_main, lanes_built, variant.completion, out)?;
            let round = first.reached;
            let score = pick.consider(scene, bufs, built, out, Choice { angle: a, variant })?;
            if breadth == Breadth::Quick {
                continue;
            }
            // a finalist? (its lanes are cut again in the second stage, the same as every step
            // is deterministic, and ordered as kept, or again if they did not fit a slot)
            let kept = slot.filter(|_| n_main <= slot_len);
            let rank = finalists.iter().position(|f| score < f.score).unwrap_or(finalists.len());
            if rank < AUTO_MAX_BEAMS {
                if finalists.is_full() {
                    finalists.pop();
                }
                let slot = kept.filter(|_| rank < wanted);
                let f = Finalist { score, angle: a, beam, round, n_main, slot };
                let _ = finalists.insert(rank, f);
                // the beam pushed past the best `wanted` gives its slot back
                if let Some(f) = finalists.get_mut(wanted) {
                    f.slot = None;
                }
            }
        }
    }
    // The point-target builds of the first stage rank the beams for the second. Where none
    // of the best meets the goal (on a furnished plan the candidate targets outgrow the items
    // buffer, and every such build falls short by a few percent), their order says little of
    // the second stage's lengths: every beam goes on (furn_01: the beam ranked third there is
    // the one whose wall pieces and spurs win).
    if finalists.iter().take(wanted).any(|f| f.score < UNREACHABLE_COST) {
        finalists.truncate(wanted);
    }
    // (by index, not over a clone: the finalists are not changed from here on, and a second
    // list would sit in this frame)
    for k in 0..finalists.len() {
        let f = finalists[k];
        if f.round == FirstRound::Nothing {
            continue; // nothing to complete: the other variants are the same build
        }
        let (lanes_built, n_main) = match f.slot {
            Some(k) => {
                let n_main = cut_lanes(scene, bufs, f.angle, f.beam)?;
                let at = k * slot_len;
                bufs.visits[..n_main].copy_from_slice(&bufs.saved[at..at + n_main]);
                (emit(scene, bufs, n_main, out)?, n_main)
            }
            None => lanes(scene, bufs, f.angle, f.beam, OrderEffort::Full, out)?,
        };
        debug_assert_eq!(n_main, f.n_main);
        // the lanes' order is the same for both variants: kept in the slot no finalist holds,
        // and their path at the end of `out`
        let spare = free_slot(&finalists, wanted).unwrap_or(wanted) * slot_len;
        let saved = n_main <= slot_len;
        if saved {
            debug_assert_eq!(bufs.hugs, HugMemo::Off, "the saved visits hold the hug memo");
            bufs.saved[spare..spare + n_main].copy_from_slice(&bufs.visits[..n_main]);
        }
        let lanes_len = lanes_built.waypoints;
        let kept_lanes = saved && lanes_len <= out.len() / LANES_COPY_SHARE;
        let (out, lanes_copy) = if kept_lanes {
            let at = out.len() - lanes_len;
            out.copy_within(..lanes_len, at);
            out.split_at_mut(at)
        } else {
            (&mut *out, &mut [][..])
        };
        let variant = Variant { beam: f.beam, completion: Completion::WallsAndPoints };
        let (built, first) = finish(scene, bufs, n_main, lanes_built, variant.completion, out)?;
        pick.consider(scene, bufs, built, out, Choice { angle: f.angle, variant })?;
        if first.reached == FirstRound::Walls {
            continue; // walls alone met the goal: the spur variant is the same build
        }
        let variant = Variant { beam: f.beam, completion: Completion::WallsThenSpurs };
        let built = if saved {
            bufs.visits[..n_main].copy_from_slice(&bufs.saved[spare..spare + n_main]);
            let lanes_built = if kept_lanes {
                out[..lanes_len].copy_from_slice(lanes_copy);
                lanes_built
            } else {
                emit(scene, bufs, n_main, out)?
            };
            // its first round is the previous variant's up to the wall pieces, which are still
            // in `bufs.segs[n_main..first.walls_end]` (the point targets went after them)
            finish_from(scene, bufs, n_main, first.walls_end, lanes_built, out)?
        } else {
            build_path(scene, bufs, f.angle, variant, out)?
        };
        pick.consider(scene, bufs, built, out, Choice { angle: f.angle, variant })?;
    }
    // border laps, the lanes clipped inside them: other lanes, so a build of their own; and,
    // where the region has islands, a lap along its outer contour alone, the lanes clipped
    // there only (the islands left to wall pieces and point targets)
    let islands = has_islands(scene);
    // from here on the saved visits keep the laps' hugs (the same in every lapped build)
    start_hug_memo(bufs);
    let lapped = [Completion::Laps, Completion::OuterLaps];
    let lapped = lapped.iter().filter(|&&c| islands || c == Completion::Laps);
    for (f, &completion) in lapped.flat_map(|c| finalists.iter().map(move |f| (f, c))) {
        let variant = Variant { beam: f.beam, completion };
        let built = match build_path(scene, bufs, f.angle, variant, out) {
            // with all of the output (no kept copy to make room for), a lapped path that does
            // not fit is not a candidate: the other variants' paths did fit (the output no
            // longer holds the last one's: the winner is built again)
            Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints && pick.keep.is_none() => {
                pick.last = None;
                continue;
            }
            r => r?,
        };
        pick.consider(scene, bufs, built, out, Choice { angle: f.angle, variant })?;
    }
    // BCDC's plan of each axis (lanes spaced to fit each cell: its edge on rectilinear rooms),
    // so that `auto` is never longer than the baseline (it is pruned like any winner); given
    // up before its cell order or its completion where they cannot make it win; the axis of
    // the shorter one is kept for the lapped build of BCDC's lanes (below)
    let mut cells_axis: Option<(f32, f32)> = None;
    for &a in Sweeps::Axes.angles().iter().filter(|_| cells) {
        let limit = pick.best.map_or(f32::INFINITY, |(s, _)| s);
        let built = match build_bcdc_within(scene, bufs, a, limit, AUTO_BCDC_MAX_CELLS, out) {
            Ok(Some(built)) => built,
            // its lanes or its cell order already as long as the best build
            Ok(None) => continue,
            // with a kept copy, a path that needs more than the half: all of the output again
            Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints && pick.keep.is_some() => {
                return Err(PlanError::Capacity(e));
            }
            // what the full scratch holds but a lean one does not: the plan's capacity error
            Err(PlanError::Capacity(e)) if lean_short(&e, bufs) => return Err(e.into()),
            // a decomposition or a path that does not fit: BCDC has no plan here (the output
            // may no longer hold the last build's path)
            Err(PlanError::Capacity(_)) => {
                pick.last = None;
                continue;
            }
            Err(e) => return Err(e),
        };
        let variant = Variant { beam: BeamKind::Cells, completion: Completion::Points };
        let score = pick.consider(scene, bufs, built, out, Choice { angle: a, variant })?;
        if cells_axis.is_none_or(|(s, _)| score < s) {
            cells_axis = Some((score, a));
        }
    }
    // BCDC's lanes (spaced to fit each cell) clipped at a lap of the outer contour, ordered
    // and completed as `auto`'s own: at one axis, the one where BCDC's own plan came out
    // shorter (none where both were given up, nor on the maps of more than
    // `AUTO_BCDC_MAX_CELLS` cells with lanes). It wins on 01_001 and 02_001 after the prune, as
    // the runner-up (unpruned it is 0.04 % and 0.6 % behind the best there)
    if let Some((_, a)) = cells_axis {
        match build_cells_lapped(scene, bufs, a, AUTO_BCDC_MAX_CELLS, out) {
            Ok(Some(built)) => {
                let variant = Variant { beam: BeamKind::Cells, completion: Completion::OuterLaps };
                pick.consider(scene, bufs, built, out, Choice { angle: a, variant })?;
            }
            // (not written: the output still holds the last build's path)
            Ok(None) => {}
            Err(PlanError::Capacity(e)) if e.buffer == Buffer::Waypoints && pick.keep.is_some() => {
                return Err(PlanError::Capacity(e));
            }
            Err(PlanError::Capacity(e)) if lean_short(&e, bufs) => return Err(e.into()),
            Err(PlanError::Capacity(_)) => pick.last = None,
            Err(e) => return Err(e),
        }
    }
    let best = pick.best.map_or(Choice { angle: 0.0, variant: Variant::DEFAULT }, |b| b.1);
    let built = if pick.keep.is_some() {
        pick.best_built
    } else {
        pick.last.and_then(|(last, b)| (last == best).then_some(b))
    };
    let runner_up = match (pick.best, pick.second) {
        (Some((s, _)), Some((r, choice)))
            if scene.turn_cost <= 0.0 && r <= s * (1.0 + RUNNER_UP_MARGIN) =>
        {
            Some(RunnerUp { choice, built: pick.best_built.and(pick.second_built) })
        }
        _ => None,
    };
    let centres = Centres::default();
    Ok(Winner { angle: best.angle, variant: best.variant, built, runner_up, centres })
}

/// Beams that `auto` completes in all three ways.
pub(crate) const AUTO_FINALISTS: usize = 2;
/// Most beams `auto` builds: both beams of each orientation built in full.
pub(crate) const AUTO_MAX_BEAMS: usize = 2 * AUTO_FULL_BUILDS_PRICED;

/// A beam of `auto`'s first stage that made the second.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Finalist {
    /// Its score with point-target completion.
    pub(crate) score: f32,
    pub(crate) angle: f32,
    pub(crate) beam: BeamKind,
    /// What that completion's first round came to.
    pub(crate) round: FirstRound,
    pub(crate) n_main: usize,
    /// Slot of the visits tail holding its lanes' order (`None`: did not fit).
    pub(crate) slot: Option<usize>,
}

/// A slot of the visits tail no finalist holds (there are `wanted + 1`, and at most `wanted`
/// finalists hold one).
pub(crate) fn free_slot(finalists: &[Finalist], wanted: usize) -> Option<usize> {
    (0..=wanted).find(|&k| finalists.iter().all(|f| f.slot != Some(k)))
}

/// One of `auto`'s complete builds: an orientation and a variant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Choice {
    pub(crate) angle: f32,
    pub(crate) variant: Variant,
}

/// The best of `auto`'s complete builds so far.
pub(crate) struct Pick<'o> {
    /// The best build's score and choice.
    pub(crate) best: Option<(f32, Choice)>,
    /// The second best's.
    pub(crate) second: Option<(f32, Choice)>,
    /// Its figures, when its path is in `keep` (at its start).
    pub(crate) best_built: Option<Built>,
    /// The second best's figures, when its path is in `keep` too (at its end, after the best's).
    pub(crate) second_built: Option<Built>,
    /// The last build (its path is still in the output).
    pub(crate) last: Option<(Choice, Built)>,
    /// Where the best path is copied as it is found (`None`: it is not kept).
    pub(crate) keep: Option<&'o mut [Waypoint]>,
}

impl Pick<'_> {
    /// Scores the build just made (its path in `out`), keeps it if best; returns its score.
    pub(crate) fn consider(
        &mut self,
        scene: &Scene,
        bufs: &mut Buffers,
        built: Built,
        out: &mut [Waypoint],
        choice: Choice,
    ) -> Result<f32, PlanError> {
        // pricing turns, the builds are compared pruned (the prune shortens and the winner by
        // length plus turning may change); by length alone, only the winner is pruned
        // (`plan()`): the prune seldom reorders builds
        let built = if scene.turn_cost > 0.0 { prune(scene, bufs, built, out) } else { built };
        let covered = if built.goal_sure {
            None
        } else {
            Some(cover_path(scene, bufs, &out[..built.waypoints]))
        };
        let short = covered.map_or(0.0, |c| goal_shortfall(scene, c));
        let score = path_score(scene, &built, out) + short;
        let n = built.waypoints;
        if self.best.is_some_and(|(s, _)| score >= s) {
            if self.second.is_none_or(|(s, _)| score < s) {
                self.second = Some((score, choice));
                // kept at the end of `keep` where it fits beside the best's path (else the
                // runner-up is built again if it is pruned)
                self.second_built = None;
                let best_n = self.best_built.map_or(0, |b| b.waypoints);
                if let Some(keep) = self.keep.as_deref_mut().filter(|k| best_n + n <= k.len()) {
                    let at = keep.len() - n;
                    keep[at..].copy_from_slice(&out[..n]);
                    self.second_built = Some(built);
                }
            }
        } else {
            self.second = self.best;
            self.best = Some((score, choice));
            if let Some(keep) = self.keep.as_deref_mut() {
                // the best's path becomes the second's: moved to the end where both fit
                self.second_built = match self.best_built {
                    Some(b) if b.waypoints + n <= keep.len() => {
                        let at = keep.len() - b.waypoints;
                        keep.copy_within(..b.waypoints, at);
                        Some(b)
                    }
                    _ => None,
                };
                CapacityError::check(Buffer::Waypoints, n, keep.len())?;
                keep[..n].copy_from_slice(&out[..n]);
                self.best_built = Some(built);
            }
        }
        self.last = Some((choice, built));
        Ok(score)
    }
}

/// `true` if `e` is a scratch shortfall within the layout's full scratch
/// ([`Buffers::order_room`]) of a lean one
/// ([`crate::workspace::WorkspaceLayout::with_lean_scratch`]): an error of the plan, not a build
/// given up, so that a lean scratch never plans otherwise. (An error's `needed` may be a lower
/// bound, at the step that failed: then the lean scratch fails where the full one might have
/// given the build up and planned; a capacity error, never another plan.)
fn lean_short(e: &CapacityError, bufs: &Buffers) -> bool {
    e.buffer == Buffer::Scratch && e.needed <= bufs.order_room
}

/// `true` if the wall-anchored beam at `angle` differs from the uniform one. Where more walls
/// qualify than a beam holds anchors, there is no anchored beam (the shortfall is noted).
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn anchors_differ(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
) -> Result<bool, PlanError> {
    let b = lane_spacing(scene.b);
    match Beam::anchored(&scene.region, &scene.ext, angle, b, bufs.order_scratch) {
        Ok(beam) => Ok(beam.pieces > 0),
        Err(e) if e.buffer == Buffer::Anchors => {
            bufs.shortfall.note(e);
            Ok(false)
        }
        Err(e) => Err(e.into()),
    }
}

/// Cheap estimate of the path length at one orientation, for comparing orientations: the lanes'
/// tour (ordered without the iterated local searches) plus the length of the wall pieces and the
/// detours to the point targets that the first completion round selects (no re-order).
pub(crate) fn estimate_path(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    out: &mut [Waypoint],
) -> Result<f32, PlanError> {
    let variant = Variant::DEFAULT;
    let (built, n_main) = lanes(scene, bufs, angle, variant.beam, OrderEffort::Quick, out)?;
    let path = &out[..built.waypoints];
    let n = add_completion_targets(scene, bufs, n_main, n_main, path, variant.completion)?.end;
    let path = &out[..built.waypoints];
    let index = index_path(&scene.coverable, path, bufs.order_scratch);
    let mut extra = 0.0;
    for s in &bufs.segs[n_main..n] {
        extra += if s.kind == ItemKind::Wall {
            s.length()
        } else {
            2.0 * nearest_indexed(&index, path, s.a, 1).0
        };
    }
    Ok(built.length + extra + UNREACHABLE_COST * built.left_out() as f32)
}
