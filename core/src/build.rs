//! One path construction for one orientation: the main segments of a beam, their visiting
//! order, the auxiliary segments routed between them, and the helpers the variants share
//! (coverage of a path, its score).

use crate::bcdc::build::{build_bcdc_path, build_cells_lapped};
use crate::beam::{Beam, RowExtents};
use crate::completion::coverage::{covered_free, rasterize_path};
use crate::completion::finish;
use crate::completion::hug_memo::HugMemo;
use crate::completion::laps::{clip_lanes_at_laps, LapSet};
use crate::error::{Buffer, CapacityError, PlanError};
use crate::geometry::Point;
use crate::grid::bitplane::BitPlaneMut;
use crate::grid::cspace::{Clearance, Space};
use crate::grid::obstacles::{lend_piece_intervals, PieceIntervals, PIECE_INTERVAL_WORDS};
use crate::grid::runrows::Plane;
use crate::lane_memo::{LaneKey, LaneMemo};
use crate::path::{path_stats, LegKind, Shortfall, Waypoint};
use crate::route::{RouteError, Router};
use crate::segments::cut_main_segments;
use crate::tour::{order_in, Item, Mode, Visit};

pub(crate) use crate::tour::UNREACHABLE_COST;

/// What every construction of one plan reads and none changes: the covered region and its
/// exact geometry, the coverable pixels, the robot and the goal.
pub(crate) struct Scene<'a> {
    /// The coverable set: free pixels within w/2 of the region (the rest cannot be covered).
    pub(crate) coverable: Plane<'a>,
    /// Pixels of [`Self::coverable`].
    pub(crate) coverable_px: u64,
    /// The region being covered: c-space pixels the start reaches by exactly clear steps.
    pub(crate) region: Plane<'a>,
    /// The region with the exact clearance of points and segments: every leg emitted passed
    /// `space.segment_clear`.
    pub(crate) space: Space<'a>,
    /// Row extents of the region.
    pub(crate) ext: RowExtents<'a>,
    /// The region's boundary pieces (cut once: they do not depend on the orientation).
    pub(crate) border: &'a [Item],
    /// Coverage radius, `w / 2`, px.
    pub(crate) r: f32,
    /// Robot width `w` (the paper's line spacing `b`), px.
    pub(crate) b: f32,
    /// Where the path starts.
    pub(crate) start: Point,
    /// [`crate::plan::PlanParams::coverage_goal_pct`], clamped to `0..=100`.
    pub(crate) goal_pct: f32,
    /// [`crate::plan::PlanParams::turn_cost_px_per_rad`].
    pub(crate) turn_cost: f32,
}

/// The memory every construction works in, in turn (each overwrites what the last left).
pub(crate) struct Buffers<'a> {
    /// Covered-area plane (rasterised paths, completion's marks).
    pub(crate) cover: BitPlaneMut<'a>,
    /// The router and its scratch.
    pub(crate) router: Router<'a>,
    /// Main segments, then completion items.
    pub(crate) segs: &'a mut [Item],
    /// The visiting order of `segs`.
    pub(crate) visits: &'a mut [Visit],
    /// `auto`'s kept lane orders.
    pub(crate) saved: &'a mut [Visit],
    /// The order's scratch, also completion's gains and path index and the anchor histogram.
    pub(crate) order_scratch: &'a mut [u32],
    /// The order scratch's nominal length, which the cost caches' slot counts are computed from
    /// ([`crate::workspace::WorkspaceLayout::scratch_nominal_words`]).
    pub(crate) order_nominal: usize,
    /// The words the plan's decisions take the order scratch to have (completion's room; the
    /// layout's [`crate::workspace::WorkspaceLayout::scratch_words`]), which a lean scratch
    /// ([`crate::workspace::WorkspaceLayout::with_lean_scratch`]) may not hold: what does not fit
    /// is a capacity error, never a smaller room.
    pub(crate) order_room: usize,
    /// What ran out over the plan's builds (without failing it).
    pub(crate) shortfall: Shortfall,
    /// Whether [`Self::saved`] keeps the border laps' hugs ([`crate::completion::laps`]).
    pub(crate) hugs: HugMemo,
    /// The cuts of lanes kept for the plan ([`crate::lane_memo`]).
    pub(crate) lanes_kept: LaneMemo<'a>,
}

/// Which beam a build cuts its lanes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BeamKind {
    /// [`Beam::new`]: lines evenly spaced across the region.
    Uniform,
    /// [`Beam::anchored`]: lines also on the long walls parallel to the beam.
    Anchored,
    /// No beam: BCDC's cells, each with its own lanes spaced to fit it, which `auto` weighs
    /// against its own builds: with [`Completion::Points`] the baseline's plan as it plans it
    /// ([`crate::bcdc::build::build_bcdc_path`]), with [`Completion::OuterLaps`] its lanes
    /// clipped at a lap of the outer contour and ordered and completed as `auto`'s own
    /// ([`crate::bcdc::build::build_cells_lapped`]).
    Cells,
}

/// How a build's first completion round completes its lanes (the last round always adds what
/// is still missing as spurs to point targets).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Completion {
    /// Point targets only.
    Points,
    /// Wall pieces, then point targets.
    WallsAndPoints,
    /// Wall pieces only: every point target is left to the spurs of the last round.
    WallsThenSpurs,
    /// Border laps (every boundary piece of the region, [`crate::completion::laps`]) with the
    /// lanes clipped inside the band they sweep, then wall pieces and point targets for what
    /// is left.
    Laps,
    /// A lap along the region's outer contour only, the lanes clipped inside its band where
    /// they meet it and running to the c-space edge where they meet an island
    /// ([`crate::completion::laps::clip_lanes_at_laps`]), then wall pieces and point targets:
    /// the islands (chair and table legs, columns) are left to them. Round a small island the
    /// lanes cover most of the band already, and a lap round it pays for little.
    OuterLaps,
}

impl Completion {
    /// The round may add wall pieces.
    pub(crate) fn walls(self) -> bool {
        self != Completion::Points
    }

    /// The round may add point targets.
    pub(crate) fn points(self) -> bool {
        self != Completion::WallsThenSpurs
    }

    /// Which contours the round laps first (`None`: no laps).
    pub(crate) fn laps(self) -> Option<LapSet> {
        match self {
            Completion::Laps => Some(LapSet::All),
            Completion::OuterLaps => Some(LapSet::Outer),
            _ => None,
        }
    }

    /// How the lanes end: at the c-space edge, or clipped inside the laps' band.
    pub(crate) fn lane_ends(self) -> LaneEnds {
        if self == Completion::Laps {
            LaneEnds::InsideLaps
        } else {
            LaneEnds::AtEdge
        }
    }
}

/// Where a lane ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LaneEnds {
    /// At the exact clearance boundary (the c-space edge).
    AtEdge,
    /// [`LAP_INSET_WIDTHS`] robot widths further in: the border laps sweep the band outside.
    InsideLaps,
}

/// How far inside the c-space edge lanes end when border laps run along it, in robot widths:
/// a lap on the edge covers `w / 2` beyond it, and a lane's end cap `w / 2` beyond its end,
/// so lanes ending half a width in leave no gap where they meet the lap squarely.
pub(crate) const LAP_INSET_WIDTHS: f32 = 0.5;

impl LaneEnds {
    /// The space lanes are cut from: the scene's, its clearance grown by the inset (the
    /// obstacles and the region are the same, so every lane is still body-clear).
    pub(crate) fn space<'s>(self, scene: &Scene<'s>) -> Space<'s> {
        match self {
            LaneEnds::AtEdge => scene.space,
            LaneEnds::InsideLaps => Space {
                clearance: scene.space.clearance + LAP_INSET_WIDTHS * scene.b,
                ..scene.space
            },
        }
    }
}

/// One way to build the path of an orientation: a beam and a completion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Variant {
    pub(crate) beam: BeamKind,
    pub(crate) completion: Completion,
}

impl Variant {
    /// The variant the paper's approaches (and a forced angle) build: the uniform beam, wall
    /// pieces and point targets.
    pub(crate) const DEFAULT: Variant =
        Variant { beam: BeamKind::Uniform, completion: Completion::WallsAndPoints };
}

/// A built path's figures (the waypoints are in `out`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Built {
    pub(crate) waypoints: usize,
    pub(crate) length: f32,
    pub(crate) main_segments: u32,
    pub(crate) targets: u32,
    /// Visits the router could not reach (left out).
    pub(crate) skipped: u32,
    /// Visits left out because the router ran out of room ([`RouteError::Capacity`]).
    pub(crate) over_budget: u32,
    /// The coverage goal is met for certain (the last completion round needed nothing, or its
    /// targets' gains make up the shortfall and every spur was added): no need to measure.
    pub(crate) goal_sure: bool,
}

impl Built {
    /// Visits left out of the path, for whatever reason.
    pub(crate) fn left_out(&self) -> u32 {
        self.skipped + self.over_budget
    }
}

/// What complete paths are compared by: the length, plus the turning at
/// [`crate::plan::PlanParams::turn_cost_px_per_rad`], plus [`UNREACHABLE_COST`] per visit left
/// out.
pub(crate) fn path_score(scene: &Scene, built: &Built, out: &[Waypoint]) -> f32 {
    let turning = if scene.turn_cost > 0.0 {
        scene.turn_cost * path_stats(&out[..built.waypoints]).turning_rad
    } else {
        0.0
    };
    built.length + turning + UNREACHABLE_COST * built.left_out() as f32
}

/// Draws what `path` covers into `bufs.cover` (cleared first) and counts the covered coverable
/// pixels.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn cover_path(scene: &Scene, bufs: &mut Buffers, path: &[Waypoint]) -> u64 {
    bufs.cover.clear();
    rasterize_path(&mut bufs.cover, path.iter().map(|w| w.p), scene.r);
    covered_free(&scene.coverable, &bufs.cover.view())
}

/// What a complete path that covers `covered` coverable pixels adds to its score for falling
/// short of the coverage goal: 0 if it meets it; else [`UNREACHABLE_COST`], so that every
/// build that meets the goal ranks first, plus the least length that could cover what it
/// misses of the goal (a disc of width `w` sweeps at most `w` new pixels per pixel of path), so
/// that of two builds that both fall short, the shorter one ranks first only if it does not
/// miss more than its lead can cover.
pub(crate) fn goal_shortfall(scene: &Scene, covered: u64) -> f32 {
    let goal = scene.coverable_px as f64 * f64::from(scene.goal_pct) / 100.0 - 0.5;
    if covered as f64 >= goal {
        0.0
    } else {
        UNREACHABLE_COST + ((goal - covered as f64) / f64::from(scene.b)) as f32
    }
}

/// Builds the path for one orientation: main segments, order, routes, completion, re-order,
/// and a last completion round as spurs so that nothing the earlier rounds counted is lost.
pub(crate) fn build_path(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    variant: Variant,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    if variant.beam == BeamKind::Cells {
        return match variant.completion {
            Completion::Points => build_bcdc_path(scene, bufs, angle, out),
            // (no cap: the build `auto` chose had at most its cap of cells, and below the cap
            // the decomposition is the same)
            Completion::OuterLaps => Ok(build_cells_lapped(scene, bufs, angle, usize::MAX, out)?
                .unwrap_or(Built { length: f32::INFINITY, ..Built::default() })),
            // no other completion of BCDC's lanes is a build of `auto`
            c => {
                debug_assert!(false, "BCDC's lanes with {c:?}");
                build_bcdc_path(scene, bufs, angle, out)
            }
        };
    }
    let ends = variant.completion.lane_ends();
    let n_main = cut_lanes_within(scene, bufs, angle, variant.beam, &ends.space(scene))?;
    let n_main = match variant.completion {
        Completion::OuterLaps => clip_lanes_at_laps(scene, bufs.segs, n_main, LapSet::Outer),
        _ => n_main,
    };
    let built = order_and_emit(scene, bufs, n_main, OrderEffort::Full, out)?;
    Ok(finish(scene, bufs, n_main, built, variant.completion, out)?.0)
}

/// Main segments of the `beam` at `angle`, their order (into `bufs.visits`) and path (into `out`). Returns the path's figures and the number of
/// main segments.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn lanes(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    beam: BeamKind,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<(Built, usize), PlanError> {
    let n_main = cut_lanes(scene, bufs, angle, beam)?;
    let built = order_and_emit(scene, bufs, n_main, effort, out)?;
    Ok((built, n_main))
}

/// The main segments of the `beam` at `angle` into `bufs.segs`; returns their number.
pub(crate) fn cut_lanes(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    beam: BeamKind,
) -> Result<usize, PlanError> {
    cut_lanes_within(scene, bufs, angle, beam, &scene.space)
}

/// [`cut_lanes`] against `space` (the scene's, or its clearance grown: [`LaneEnds::space`]):
/// copied from [`Buffers::lanes_kept`] where that cut was kept, else cut (and kept there if
/// it fits).
pub(crate) fn cut_lanes_within(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    beam: BeamKind,
    space: &Space,
) -> Result<usize, PlanError> {
    let key = LaneKey { angle, beam, clearance: space.clearance };
    if let Some(n) = bufs.lanes_kept.get(key, bufs.segs) {
        return Ok(n);
    }
    let n = cut_beam(scene, bufs, angle, beam, space)?;
    bufs.lanes_kept.put(key, &bufs.segs[..n]);
    Ok(n)
}

/// [`cut_lanes_within`]'s cut, made. Not inlined: the beam built here and the lane memo's
/// lookup in the caller would share one frame, over the 1 KiB a core frame may take on a
/// controller.
#[inline(never)]
fn cut_beam(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    beam: BeamKind,
    space: &Space,
) -> Result<usize, PlanError> {
    let beam = match beam {
        BeamKind::Anchored => Beam::anchored(
            &scene.region,
            &scene.ext,
            angle,
            lane_spacing(scene.b),
            bufs.order_scratch,
        )?,
        // (BCDC's cells are cut by its decomposition: `build_path` does not come here for them)
        BeamKind::Uniform | BeamKind::Cells => Beam::new(&scene.ext, angle, lane_spacing(scene.b)),
    };
    // the exact test's scratch: the order's scratch is idle while lanes are cut
    let capacity = bufs.order_scratch.len();
    let needed = PIECE_INTERVAL_WORDS;
    let (intervals, rest) = lend_piece_intervals(bufs.order_scratch).ok_or(CapacityError {
        buffer: Buffer::Scratch,
        needed,
        capacity,
    })?;
    cut_lanes_in(scene, space, &beam, intervals, rest, &mut bufs.cover, &mut *bufs.segs)
}

/// [`cut_lanes_within`]'s cut of `beam` into `segs`, once the beam is built and the intervals
/// lent. Not inlined: the beam's construction and the grown sure pixels would share one frame,
/// over the 1 KiB a core frame may take on a controller.
#[inline(never)]
fn cut_lanes_in(
    scene: &Scene,
    space: &Space,
    beam: &Beam,
    intervals: &mut PieceIntervals,
    rest: &mut [u32],
    cover: &mut BitPlaneMut,
    segs: &mut [Item],
) -> Result<usize, PlanError> {
    // lanes inside the laps (the clearance grown): sure pixels at that radius for this cut, or
    // every test measures every run within reach; in the covered-area plane (idle while lanes
    // are cut) and the scratch after the intervals (answers unchanged: `grown.rs`)
    let grown;
    let space = if space.clearance > scene.space.clearance {
        let coarse = u64_words(rest);
        grown = space
            .obstacles
            .with_grown_sure(space.clearance, cover.words_mut(), coarse)
            .map(|obstacles| Space { obstacles, ..*space });
        grown.as_ref().unwrap_or(space)
    } else {
        space
    };
    let mut k = 0usize;
    let n = cut_main_segments(space, &scene.ext, beam, intervals, |s| {
        if let Some(slot) = segs.get_mut(k) {
            *slot = Item::lane(s);
        }
        k += 1;
    });
    CapacityError::check(Buffer::Items, n, segs.len())?;
    Ok(n)
}

/// The `u64` words within `words` (from its first 8-byte boundary).
fn u64_words(words: &mut [u32]) -> &mut [u64] {
    let skip = usize::from(!(words.as_ptr() as usize).is_multiple_of(core::mem::align_of::<u64>()));
    let skip = skip.min(words.len());
    let words = &mut words[skip..];
    let even = words.len() & !1;
    bytemuck::try_cast_slice_mut(&mut words[..even]).unwrap_or_default()
}

/// Lane spacing for robot width `w`: a quarter pixel under `w`, so the pixel centres midway
/// between two lanes are within `w / 2` of one of them despite rounding.
pub(crate) fn lane_spacing(w: f32) -> f32 {
    (w - 0.25).max(w * 0.5)
}

/// Orders `bufs.segs[..n]` (the TSP-like order of Step C) and writes the path.
pub(crate) fn order_and_emit(
    scene: &Scene,
    bufs: &mut Buffers,
    n: usize,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    {
        let segs = &bufs.segs[..n];
        let visits = &mut bufs.visits[..n];
        let space = &scene.space;
        let mut cost = |p: Point, q: Point| estimated_link_cost(space, p, q);
        let mode = match effort {
            OrderEffort::Full => Mode::Build,
            OrderEffort::Quick => Mode::BuildQuick,
        };
        let (scratch, nominal) = (&mut *bufs.order_scratch, bufs.order_nominal);
        order_in(segs, scene.start, &mut cost, scratch, nominal, visits, mode)?;
    }
    emit(scene, bufs, n, out)
}

/// How hard the lanes' order is searched: in full, or without the iterated local searches (for
/// the orientation estimates).
#[derive(Clone, Copy)]
pub(crate) enum OrderEffort {
    Full,
    Quick,
}

/// The estimate of a blocked link: its straight length times this (a routed length would be
/// exact, but the order asks for thousands of links and a grid search each would dominate the
/// planning time; the path itself is routed, [`emit`]).
pub(crate) const DETOUR_FACTOR: f32 = 1.4;

/// The length of the auxiliary segment `p`-`q` as the order sees it: exact when the straight
/// segment is clear, else estimated as [`DETOUR_FACTOR`] times it.
pub(crate) fn estimated_link_cost(space: &Space, p: Point, q: Point) -> f32 {
    let d = p.dist(q);
    if space.segment_clear(p, q) {
        d
    } else {
        d * DETOUR_FACTOR
    }
}

/// Inserts the segments `bufs.segs[n_old..n]` (completion items) into the order
/// `bufs.visits[..n_old]`, each at its cheapest position and orientation (Euclidean estimate of
/// the links it replaces and adds).
pub(crate) fn insert_targets(scene: &Scene, bufs: &mut Buffers, n_old: usize, n: usize) {
    cheapest_insertions(&bufs.segs[..n], &mut bufs.visits[..n], scene.start, n_old);
}

/// [`insert_targets`] on plain slices: `segs[n_old..]` into the order `visits[..n_old]` of the
/// path from `start` (the first minimum of the added length wins, position before
/// orientation).
fn cheapest_insertions(segs: &[Item], visits: &mut [Visit], start: Point, n_old: usize) {
    let ends = |v: Visit| segs[v.segment as usize].ends(v);
    for (t, &s) in segs.iter().enumerate().skip(n_old) {
        // position i: insert before visits[i] (i == len: append)
        let len = t;
        let mut best = (f32::MAX, len, false);
        let mut prev_exit = start;
        // a point target (both ends the same bits) reversed adds the same, bit for bit, and a
        // tie never replaces the best: its reversal is not priced (half the work)
        let ways = if same_bits(s.a, s.b) { 1 } else { 2 };
        #[allow(clippy::needless_range_loop)] // i == len is the append position
        for i in 0..=len {
            let next_entry = if i < len { Some(ends(visits[i]).0) } else { None };
            for (rev, (e, x)) in [(false, (s.a, s.b)), (true, (s.b, s.a))].into_iter().take(ways) {
                let add =
                    prev_exit.dist(e) + next_entry.map_or(0.0, |q| x.dist(q) - prev_exit.dist(q));
                if add < best.0 {
                    best = (add, i, rev);
                }
            }
            if i < len {
                prev_exit = ends(visits[i]).1;
            }
        }
        let (_, pos, rev) = best;
        visits.copy_within(pos..len, pos + 1);
        visits[pos] = Visit::new(t as u32, rev);
    }
}

/// `true` if `p` and `q` have the same coordinates, bit for bit.
fn same_bits(p: Point, q: Point) -> bool {
    p.x.to_bits() == q.x.to_bits() && p.y.to_bits() == q.y.to_bits()
}

/// Writes the path of the order `bufs.visits[..n]`: start, then for each visit the auxiliary
/// route to its entry and the main segment to its exit.
pub(crate) fn emit(
    scene: &Scene,
    bufs: &mut Buffers,
    n: usize,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let segs = &bufs.segs[..n];
    let visits = &bufs.visits[..n];
    let mut len = 0usize;
    let cap = out.len();
    let mut push = |out: &mut [Waypoint], p: Point, leg: LegKind| -> Result<(), PlanError> {
        if len > 0 && out[len - 1].p == p {
            return Ok(());
        }
        CapacityError::check(Buffer::Waypoints, len + 1, cap)?;
        out[len] = Waypoint { p, leg };
        len += 1;
        Ok(())
    };
    push(out, scene.start, LegKind::Auxiliary)?;
    let mut cur = scene.start;
    let mut length = 0.0f32;
    let (mut skipped, mut over_budget) = (0u32, 0u32);
    for v in visits.iter() {
        let s = segs[v.segment as usize];
        let (entry, exit) = s.ends(*v);
        // the tour's link, through a gap narrower than the coarse cells too (a route that ends
        // short of the entry is no link)
        let route = match bufs.router.route_toward_here(&scene.space, cur, entry) {
            Ok((l, route)) if route.last() == Some(&entry) => {
                length += l;
                route
            }
            Ok(_) => {
                skipped += 1;
                continue;
            }
            Err(RouteError::Capacity(_)) => {
                over_budget += 1;
                continue;
            }
            Err(_) => {
                skipped += 1;
                continue;
            }
        };
        for &p in route.iter().skip(1) {
            push(out, p, LegKind::Auxiliary)?;
        }
        push(out, entry, LegKind::Auxiliary)?;
        push(out, exit, LegKind::Main)?;
        length += entry.dist(exit);
        cur = exit;
    }
    Ok(Built {
        waypoints: len,
        length,
        main_segments: 0,
        targets: 0,
        skipped,
        over_budget,
        goal_sure: false,
    })
}

#[cfg(test)]
mod insertion_tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// The insertion as it priced every item both ways (before point targets were priced once).
    fn reference(segs: &[Item], visits: &mut [Visit], start: Point, n_old: usize) {
        let ends = |v: Visit| segs[v.segment as usize].ends(v);
        for (t, &s) in segs.iter().enumerate().skip(n_old) {
            let mut best = (f32::MAX, t, false);
            let mut prev_exit = start;
            #[allow(clippy::needless_range_loop)] // i == t is the append position
            for i in 0..=t {
                let next_entry = if i < t { Some(ends(visits[i]).0) } else { None };
                for (rev, (e, x)) in [(false, (s.a, s.b)), (true, (s.b, s.a))] {
                    let add = prev_exit.dist(e)
                        + next_entry.map_or(0.0, |q| x.dist(q) - prev_exit.dist(q));
                    if add < best.0 {
                        best = (add, i, rev);
                    }
                }
                if i < t {
                    prev_exit = ends(visits[i]).1;
                }
            }
            visits.copy_within(best.1..t, best.1 + 1);
            visits[best.1] = Visit::new(t as u32, best.2);
        }
    }

    #[test]
    fn point_targets_priced_once_insert_as_priced_both_ways() {
        let mut state = 11u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            // coarse coordinates: many equal distances, so ties are exercised
            ((state >> 40) % 64) as f32 * 2.5
        };
        for trial in 0..40 {
            let lanes = 3 + trial % 9;
            let mut segs: Vec<Item> = Vec::new();
            for k in 0..lanes {
                segs.push(Item::lane(crate::segments::MainSegment {
                    a: Point::new(rnd(), rnd()),
                    b: Point::new(rnd(), rnd()),
                    line: k as u32,
                }));
            }
            for k in 0..30 {
                let p = Point::new(rnd(), rnd());
                segs.push(match k % 3 {
                    0 => Item::wall(p, Point::new(rnd(), rnd())),
                    // a target on a lane's end: its distance ties with the lane's
                    1 => Item::target(segs[k % lanes].b),
                    _ => Item::target(p),
                });
            }
            let order = |v: &mut Vec<Visit>| {
                v.clear();
                v.extend((0..lanes).map(|k| Visit::new(k as u32, k % 2 == 1)));
                v.resize(segs.len(), Visit::new(0, false));
            };
            let (mut got, mut want) = (Vec::new(), Vec::new());
            order(&mut got);
            order(&mut want);
            let start = Point::new(rnd(), rnd());
            cheapest_insertions(&segs, &mut got, start, lanes);
            reference(&segs, &mut want, start, lanes);
            assert_eq!(got, want, "trial {trial}");
        }
    }
}
