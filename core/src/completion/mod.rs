//! Completion (new): lanes one robot width apart cannot reach the strip along a wall that is
//! not parallel to them, nor the wedges between two lane ends. After the lanes are ordered and
//! linked, the planner measures what is still uncovered and adds, best gain per driven length
//! first, until the coverage goal is met: *wall pieces* (`walls.rs`: the border between the ends
//! of two neighbouring lanes, and [`boundary`] pieces of the region's traced contour) and
//! *point targets* (robot positions that cover a leftover wedge, [`coverage`]). They join the
//! tour by cheapest insertion and the order's local search; a last round adds what the new links
//! no longer cover as out-and-back spurs (`spurs.rs`), which never remove coverage.

pub mod boundary;
pub mod coverage;
pub(crate) mod hug_memo;
pub(crate) mod laps;
pub mod nearest;
pub(crate) mod prune;
pub(crate) mod spurs;
pub(crate) mod walls;

use crate::build::{
    cover_path, emit, estimated_link_cost, insert_targets, Buffers, Built, Completion, Scene,
};
use crate::completion::coverage::{completion_targets, covered_free};
use crate::completion::laps::{add_laps, insert_laps};
use crate::completion::nearest::{index_path, nearest_indexed};
use crate::error::{Buffer, CapacityError, PlanError};
use crate::geometry::Point;
use crate::path::Waypoint;
use crate::tour::Item;
use crate::tour::{order_in, Mode};
use spurs::spur_round;
use walls::add_wall_pieces;

/// What a completion round selected: the items are `bufs.segs[n..end]` (wall pieces first, up
/// to `walls_end`, then point targets).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Round {
    pub(crate) end: usize,
    /// The border laps are `bufs.segs[n..laps_end]` (none unless [`Completion::laps`] says which).
    pub(crate) laps_end: usize,
    pub(crate) walls_end: usize,
    /// How far it went.
    pub(crate) reached: FirstRound,
    /// It met the goal: nothing was missing, or what it selected gains at least the shortfall
    /// (counted against the path's coverage, each item's gain only what the items before it
    /// left).
    pub(crate) met: bool,
}

/// How far a completion round went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FirstRound {
    /// The lanes alone met the coverage goal: nothing was added.
    Nothing,
    /// Wall pieces met the goal: no point target was needed.
    Walls,
    /// Point targets were selected (or would have been, were they allowed).
    Points,
}

/// Everything after the lanes (`bufs.segs[..n_main]` in the order `bufs.visits[..n_main]`, their
/// path `lanes` in `out`): the first completion round, the re-order with its items, the path,
/// the spurs; the first round completes as `completion` says.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn finish(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    lanes: Built,
    completion: Completion,
    out: &mut [Waypoint],
) -> Result<(Built, Round), PlanError> {
    let path = &out[..lanes.waypoints];
    let first = add_completion_targets(scene, bufs, n_main, n_main, path, completion)?;
    let built = finish_items(scene, bufs, n_main, first.laps_end, first.end, lanes, out)?;
    Ok((built, first))
}

/// [`finish`] after its first completion round, whose items are `bufs.segs[n_main..n]`.
pub(crate) fn finish_from(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    n: usize,
    lanes: Built,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    finish_items(scene, bufs, n_main, n_main, n, lanes, out)
}

/// [`finish_from`] with border laps: `bufs.segs[n_main..laps_end]` are laps (inserted chain by
/// chain), the rest up to `n` wall pieces and point targets.
fn finish_items(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    laps_end: usize,
    n: usize,
    lanes: Built,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let mut built = if n > n_main {
        insert_laps(scene, bufs, n_main, laps_end);
        insert_targets(scene, bufs, laps_end, n);
        {
            let segs = &bufs.segs[..n];
            let visits = &mut bufs.visits[..n];
            let space = &scene.space;
            let mut cost = |p: Point, q: Point| estimated_link_cost(space, p, q);
            let (scratch, nominal) = (&mut *bufs.order_scratch, bufs.order_nominal);
            order_in(segs, scene.start, &mut cost, scratch, nominal, visits, Mode::Improve)?;
        }
        emit(scene, bufs, n, out)?
    } else {
        lanes
    };
    let n2 = spur_round(scene, bufs, n_main, n, &mut built, out)?;
    built.main_segments = n_main as u32;
    built.targets = (n2 - n_main) as u32;
    Ok(built)
}

/// Completion: rasterises `path`, then adds what covers the rest until the coverage goal is
/// met, best gain per length first: wall pieces (if `completion` allows them: the border
/// between the ends of main segments on neighbouring lines, `bufs.segs[..n_main]`, and the
/// boundary pieces) and point targets (if it allows them). Appends them to `bufs.segs` after
/// the first `n`.
pub(crate) fn add_completion_targets(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    n: usize,
    path: &[Waypoint],
    completion: Completion,
) -> Result<Round, PlanError> {
    // covered coverable pixels (a path point off a pixel centre can also reach a few free
    // pixels no centre reaches: those do not count)
    let mut covered = cover_path(scene, bufs, path);
    // laps first, whatever the coverage: the lanes were clipped for them
    let n = if let Some(set) = completion.laps() {
        let end = add_laps(scene, bufs, n, set);
        covered = covered_free(&scene.coverable, &bufs.cover.view());
        end
    } else {
        n
    };
    let laps_end = n;
    let allowed = (scene.coverable_px as f64 * (1.0 - f64::from(scene.goal_pct) / 100.0)) as u64;
    let missing = scene.coverable_px.saturating_sub(covered);
    if missing <= allowed {
        return Ok(Round {
            end: n,
            walls_end: n,
            laps_end,
            reached: FirstRound::Nothing,
            met: true,
        });
    }
    let mut need = missing - allowed;
    let n = if completion.walls() {
        add_wall_pieces(scene, bufs, n_main, n, path, &mut need)
    } else {
        n
    };
    let reached = if need == 0 { FirstRound::Walls } else { FirstRound::Points };
    let walls_round = Round { end: n, walls_end: n, laps_end, reached, met: need == 0 };
    if need == 0 || !completion.points() {
        return Ok(walls_round);
    }
    // candidates into segs[n..], their gains into the order scratch (free at this point)
    // (the room of the nominal scratch: a lean one holds it, `scratch_lean_words`)
    let (room, scratch_room) = (bufs.segs.len() - n, bufs.order_room / 4);
    let cap = room.min(scratch_room);
    CapacityError::check(Buffer::Scratch, 2 * cap, bufs.order_scratch.len())?;
    let mut hint = 1usize;
    let (mut m, mut lost) = (0usize, 0usize);
    {
        let segs = &mut bufs.segs[n..n + cap];
        let (gains, rest) = bufs.order_scratch.split_at_mut(cap);
        let (costs, index_words) = rest.split_at_mut(cap);
        let index = index_path(&scene.coverable, path, index_words);
        completion_targets(&scene.coverable, &scene.region, &mut bufs.cover, scene.r, |p, g| {
            if m >= cap {
                lost += 1; // counted, for the shortfall
                return true;
            }
            segs[m] = Item::target(p);
            gains[m] = g;
            // detour estimate: out and back from the nearest point of the path
            let near = nearest_indexed(&index, path, p, hint);
            hint = near.1;
            let d = near.0;
            costs[m] = (2.0 * d + 1.0).to_bits();
            m += 1;
            true
        });
    }
    if lost > 0 {
        bufs.shortfall.note(if room <= scratch_room {
            CapacityError { buffer: Buffer::Items, needed: n + m + lost, capacity: n + room }
        } else {
            let needed = 4 * (m + lost);
            CapacityError { buffer: Buffer::Scratch, needed, capacity: bufs.order_room }
        });
    }
    // best gain per length first, until the goal is met
    let mut got = 0u64;
    let mut kept = 0usize;
    while got < need && kept < m {
        let (gains, costs) = bufs.order_scratch.split_at_mut(cap);
        let mut best = (f32::MIN, kept);
        for i in kept..m {
            let ratio = gains[i] as f32 / f32::from_bits(costs[i]);
            if ratio > best.0 {
                best = (ratio, i);
            }
        }
        let i = best.1;
        got += u64::from(gains[i]);
        gains.swap(kept, i);
        costs.swap(kept, i);
        bufs.segs.swap(n + kept, n + i);
        kept += 1;
    }
    Ok(Round { end: n + kept, met: got >= need, ..walls_round })
}
