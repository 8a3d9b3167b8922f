//! One path construction for one orientation: the main segments of a beam, their visiting
//! order, the auxiliary segments routed between them, and the helpers the variants share
//! (coverage of a path, its score).

use crate::beam::{Beam, RowExtents};
use crate::completion::coverage::{covered_free, rasterize_path};
use crate::completion::finish;
use crate::error::PlanError;
use crate::geometry::Point;
use crate::grid::bitplane::{BitPlane, BitPlaneMut};
use crate::grid::cspace::{Clearance, Space};
use crate::path::{path_stats, LegKind, Waypoint};
use crate::route::{RoutePath, Router};
use crate::segments::{cut_main_segments, MainSegment};
use crate::tour::{order_segments, Visit};

/// Cost of a link the router cannot make: large, so the order avoids it, finite.
pub(crate) const UNREACHABLE_COST: f32 = 1.0e7;

/// Everything one path construction needs.
pub(crate) struct Ctx<'a, 'w> {
    /// The coverable set: free pixels within w/2 of the region (the rest cannot be covered).
    pub(crate) free: BitPlane<'a>,
    pub(crate) region: BitPlane<'a>,
    /// The region with the exact clearance of points and segments: every leg emitted passed
    /// `space.segment_clear`.
    pub(crate) space: Space<'a>,
    pub(crate) cover: BitPlaneMut<'a>,
    pub(crate) router: Router<'a>,
    pub(crate) ext: RowExtents<'a>,
    pub(crate) segs: &'w mut [MainSegment],
    pub(crate) border: &'w [MainSegment],
    pub(crate) visits: &'w mut [Visit],
    pub(crate) order_scratch: &'w mut [u32],
    pub(crate) r: f32,
    pub(crate) b: f32,
    pub(crate) start: Point,
    pub(crate) goal_pct: f32,
    pub(crate) coverable: u64,
    /// Some completion round ran out of room for items (sticky).
    pub(crate) capped: bool,
    /// [`PlanParams::turn_cost_px_per_rad`].
    pub(crate) turn_cost: f32,
}

/// Which beam a build cuts its lanes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BeamKind {
    /// [`Beam::new`]: lines evenly spaced across the region.
    Uniform,
    /// [`Beam::anchored`]: lines also on the long walls parallel to the beam.
    Anchored,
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
    pub(crate) skipped: u32,
    /// The coverage goal is met for certain (the last completion round needed nothing, or its
    /// targets' gains make up the shortfall and every spur was added): no need to measure.
    pub(crate) goal_sure: bool,
}

/// What complete paths are compared by: the length, plus the turning at
/// [`PlanParams::turn_cost_px_per_rad`], plus [`UNREACHABLE_COST`] per skipped segment.
pub(crate) fn path_score(ctx: &Ctx, built: &Built, out: &[Waypoint]) -> f32 {
    let turning = if ctx.turn_cost > 0.0 {
        ctx.turn_cost * path_stats(&out[..built.waypoints]).turning_rad
    } else {
        0.0
    };
    built.length + turning + UNREACHABLE_COST * built.skipped as f32
}

/// Draws what `path` covers into `ctx.cover` (cleared first) and counts the covered coverable
/// pixels.
pub(crate) fn cover_path(ctx: &mut Ctx, path: &[Waypoint]) -> u64 {
    ctx.cover.clear();
    rasterize_path(&mut ctx.cover, path.iter().map(|w| w.p), ctx.r);
    covered_free(&ctx.free, &ctx.cover.view())
}

/// `true` if `path` covers the coverage goal (rasterises into `ctx.cover`).
pub(crate) fn goal_met(ctx: &mut Ctx, path: &[Waypoint]) -> bool {
    let covered = cover_path(ctx, path);
    covered as f64 >= ctx.coverable as f64 * f64::from(ctx.goal_pct) / 100.0 - 0.5
}

/// Builds the path for one orientation: main segments, order, routes, completion, re-order,
/// and a last completion round as spurs so that nothing the earlier rounds counted is lost.
pub(crate) fn build_path(
    ctx: &mut Ctx,
    angle: f32,
    variant: Variant,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let (built, n_main) = lanes(ctx, angle, variant.beam, OrderEffort::Full, out)?;
    Ok(finish(ctx, n_main, built, variant.completion, out)?.0)
}

/// Main segments of the `beam` at `angle`, their order (into `ctx.visits`) and path (into `out`). Returns the path's figures and the number of
/// main segments.
pub(crate) fn lanes(
    ctx: &mut Ctx,
    angle: f32,
    beam: BeamKind,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<(Built, usize), PlanError> {
    let n_main = cut_lanes(ctx, angle, beam)?;
    let built = order_and_emit(ctx, n_main, effort, out)?;
    Ok((built, n_main))
}

/// The main segments of the `beam` at `angle` into `ctx.segs`; returns their number.
pub(crate) fn cut_lanes(ctx: &mut Ctx, angle: f32, beam: BeamKind) -> Result<usize, PlanError> {
    let beam = match beam {
        BeamKind::Anchored => {
            Beam::anchored(&ctx.region, &ctx.ext, angle, lane_spacing(ctx.b), ctx.order_scratch)
        }
        BeamKind::Uniform => Beam::new(&ctx.ext, angle, lane_spacing(ctx.b)),
    };
    cut_main_segments(&ctx.space, &ctx.ext, &beam, ctx.segs).map_err(|_| {
        PlanError::CapacityExceeded("main segments (map too fragmented for the workspace)")
    })
}

/// Lane spacing for robot width `w`: a quarter pixel under `w`, so the pixel centres midway
/// between two lanes are within `w / 2` of one of them despite rounding.
pub(crate) fn lane_spacing(w: f32) -> f32 {
    (w - 0.25).max(w * 0.5)
}

/// Orders `ctx.segs[..n]` (the TSP-like order of Step C) and writes the path.
pub(crate) fn order_and_emit(
    ctx: &mut Ctx,
    n: usize,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    {
        let segs = &ctx.segs[..n];
        let visits = &mut ctx.visits[..n];
        let router = &mut ctx.router;
        let space = &ctx.space;
        let w = ctx.b;
        let mut cost = |p: Point, q: Point| link_cost(router, space, w, p, q);
        let order = match effort {
            OrderEffort::Full => order_segments,
            OrderEffort::Quick => crate::tour::order_segments_quick,
        };
        order(segs, ctx.start, &mut cost, ctx.order_scratch, visits)?;
    }
    emit(ctx, n, out)
}

/// How hard the lanes' order is searched: in full, or without the iterated local searches (for
/// the orientation estimates).
#[derive(Clone, Copy)]
pub(crate) enum OrderEffort {
    Full,
    Quick,
}

/// Links longer than this many robot widths that are not in line of sight are estimated, not
/// routed, while ordering (the order asks for many; a grid search each would dominate the
/// planning time).
pub(crate) const ROUTE_EXACT_WIDTHS: f32 = 0.0;
/// Estimate of a long blocked link: its straight length times this.
pub(crate) const DETOUR_FACTOR: f32 = 1.4;

/// Length of the auxiliary segment `p`-`q` as the order sees it: exact when in line of sight or
/// short, estimated when long and blocked.
pub(crate) fn link_cost(router: &mut Router, space: &Space, w: f32, p: Point, q: Point) -> f32 {
    let d = p.dist(q);
    if space.segment_clear(p, q) {
        return d;
    }
    if d > ROUTE_EXACT_WIDTHS * w {
        return d * DETOUR_FACTOR;
    }
    router.distance(space, p, q).unwrap_or(UNREACHABLE_COST)
}

/// Inserts the segments `ctx.segs[n_old..n]` (completion items) into the order
/// `ctx.visits[..n_old]`, each at its cheapest position and orientation (Euclidean estimate of
/// the links it replaces and adds).
pub(crate) fn insert_targets(ctx: &mut Ctx, n_old: usize, n: usize) {
    let segs = &ctx.segs[..n];
    let visits = &mut ctx.visits[..n];
    let ends = |v: Visit| {
        let s = segs[v.segment as usize];
        if v.reversed {
            (s.b, s.a)
        } else {
            (s.a, s.b)
        }
    };
    for (t, &s) in segs.iter().enumerate().skip(n_old) {
        // position i: insert before visits[i] (i == len: append)
        let len = t;
        let mut best = (f32::MAX, len, false);
        let mut prev_exit = ctx.start;
        #[allow(clippy::needless_range_loop)] // i == len is the append position
        for i in 0..=len {
            let next_entry = if i < len { Some(ends(visits[i]).0) } else { None };
            for (rev, (e, x)) in [(false, (s.a, s.b)), (true, (s.b, s.a))] {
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
        visits[pos] = Visit { segment: t as u32, reversed: rev };
    }
}

/// Writes the path of the order `ctx.visits[..n]`: start, then for each visit the auxiliary
/// route to its entry and the main segment to its exit.
pub(crate) fn emit(ctx: &mut Ctx, n: usize, out: &mut [Waypoint]) -> Result<Built, PlanError> {
    let segs = &ctx.segs[..n];
    let visits = &ctx.visits[..n];
    let mut len = 0usize;
    let cap = out.len();
    let mut push = |out: &mut [Waypoint], p: Point, leg: LegKind| -> Result<(), PlanError> {
        if len > 0 && out[len - 1].p == p {
            return Ok(());
        }
        if len >= cap {
            return Err(PlanError::OutputFull { capacity: cap });
        }
        out[len] = Waypoint { p, leg };
        len += 1;
        Ok(())
    };
    push(out, ctx.start, LegKind::Auxiliary)?;
    let mut cur = ctx.start;
    let mut length = 0.0f32;
    let mut skipped = 0u32;
    let mut route = RoutePath::new();
    for v in visits.iter() {
        let s = segs[v.segment as usize];
        let (entry, exit) = if v.reversed { (s.b, s.a) } else { (s.a, s.b) };
        route.clear();
        match ctx.router.route(&ctx.space, cur, entry, &mut route) {
            Ok(l) => length += l,
            Err(_) => {
                skipped += 1;
                continue;
            }
        }
        for &p in route.iter().skip(1) {
            push(out, p, LegKind::Auxiliary)?;
        }
        push(out, entry, LegKind::Auxiliary)?;
        push(out, exit, LegKind::Main)?;
        length += entry.dist(exit);
        cur = exit;
    }
    Ok(Built { waypoints: len, length, main_segments: 0, targets: 0, skipped, goal_sure: false })
}
