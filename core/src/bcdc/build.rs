//! The BCDC baseline's complete path: cells, cell order and lanes from [`crate::bcdc`],
//! routed and completed like ISOC (completion items inserted into the fixed cell order).

use core::f32::consts::PI;

use crate::bcdc::{bcdc_order_within, cell_lanes, BcdcBuffers, Sweep};
use crate::build::insert_targets;
use crate::build::{
    emit, order_and_emit, path_score, Buffers, Built, Completion, OrderEffort, Scene,
    UNREACHABLE_COST,
};
use crate::completion::add_completion_targets;
use crate::completion::finish;
use crate::completion::laps::{clip_lanes_at_laps, LapSet};
use crate::completion::spurs::spur_round;
use crate::error::PlanError;
use crate::geometry::Point;
use crate::path::Waypoint;

/// The BCDC baseline for one sweep direction: cells, cell order and lanes from
/// [`crate::bcdc`], routed and completed like ISOC (targets inserted into the fixed order).
pub(crate) fn build_bcdc_path(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let built = build_bcdc_within(scene, bufs, angle, f32::INFINITY, usize::MAX, out)?;
    // (no finite plan reaches an infinite limit)
    Ok(built.unwrap_or(Built { length: f32::INFINITY, ..Built::default() }))
}

/// [`build_bcdc_path`], given up (`None`, nothing written to `out`) where its lanes or its cell
/// order are already at least `limit` px long, or more than `max_cells` cells have lanes
/// ([`crate::bcdc::bcdc_order_within`]).
pub(crate) fn build_bcdc_within(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    limit: f32,
    max_cells: usize,
    out: &mut [Waypoint],
) -> Result<Option<Built>, PlanError> {
    let n_main = {
        let router = &mut bufs.router;
        let space = &scene.space;
        let mut cost =
            |p: Point, q: Point| router.distance(space, p, q).unwrap_or(UNREACHABLE_COST);
        let sweep =
            Sweep { space: &scene.space, ext: &scene.ext, b: scene.b, angle, start: scene.start };
        let out = BcdcBuffers {
            segs: bufs.segs,
            visits: bufs.visits,
            scratch: bufs.order_scratch,
            nominal_words: bufs.order_nominal,
            room: bufs.order_room,
        };
        match bcdc_order_within(&sweep, out, &mut cost, limit, max_cells)? {
            Some(order) => order.segments,
            None => return Ok(None),
        }
    };
    let built = emit(scene, bufs, n_main, out)?;
    let n = add_completion_targets(
        scene,
        bufs,
        n_main,
        n_main,
        &out[..built.waypoints],
        Completion::Points,
    )?
    .end;
    let mut built = if n > n_main {
        insert_targets(scene, bufs, n_main, n);
        emit(scene, bufs, n, out)?
    } else {
        built
    };
    let n2 = spur_round(scene, bufs, n_main, n, &mut built, out)?;
    built.main_segments = n_main as u32;
    built.targets = (n2 - n_main) as u32;
    Ok(Some(built))
}

/// BCDC's lanes at `angle` (spaced to fit each cell: a lane on each wall side of a cell, the
/// others evenly between) with a lap along the region's outer contour: the lanes clipped where
/// they meet the lapped contour ([`clip_lanes_at_laps`]: a lane along a wall, within the lap's
/// band, is dropped), ordered as `auto` orders its own lanes (not by BCDC's cell order, which
/// was made for the lanes before the clip), then completed as [`Completion::OuterLaps`]. The
/// cells' spacing and the lap together: on 01_001 the lapped builds of the uniform beam lose
/// to BCDC's plan by the lanes that do not fit its rooms, and BCDC's plan to them by the wall
/// strips its point targets reach one detour at a time. `None` where more than `max_cells`
/// cells have lanes (the cap of [`build_bcdc_within`]; below it the decomposition, and so the
/// build, is the same whatever the cap).
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn build_cells_lapped(
    scene: &Scene,
    bufs: &mut Buffers,
    angle: f32,
    max_cells: usize,
    out: &mut [Waypoint],
) -> Result<Option<Built>, PlanError> {
    let sweep =
        Sweep { space: &scene.space, ext: &scene.ext, b: scene.b, angle, start: scene.start };
    let visits_cap = bufs.visits.len();
    let Some(n) = cell_lanes(&sweep, bufs.segs, visits_cap, bufs.order_scratch, max_cells)? else {
        return Ok(None);
    };
    let n_main = clip_lanes_at_laps(scene, bufs.segs, n, LapSet::Outer);
    let built = order_and_emit(scene, bufs, n_main, OrderEffort::Full, out)?;
    Ok(Some(finish(scene, bufs, n_main, built, Completion::OuterLaps, out)?.0))
}

/// The sweep directions of [`bcdc_angle`] (the axes; the first wins a tie), and the four of
/// [`crate::plan::Approach::BcdcBest`].
pub(crate) const BCDC_ANGLES: [f32; 4] = [PI / 2.0, 0.0, PI / 4.0, 3.0 * PI / 4.0];
/// How many of [`BCDC_ANGLES`] the default BCDC sweeps.
pub(crate) const BCDC_AXES: usize = 2;

/// Which of [`BCDC_ANGLES`] BCDC's sweep direction is chosen among.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sweeps {
    /// The two axes ([`crate::plan::Approach::Bcdc`]: the paper's BCDC sweeps along an axis).
    Axes,
    /// The axes and the two diagonals ([`crate::plan::Approach::BcdcBest`]).
    AxesAndDiagonals,
}

impl Sweeps {
    /// The sweep directions tried, radians (the first wins a tie).
    pub(crate) fn angles(self) -> &'static [f32] {
        match self {
            Sweeps::Axes => &BCDC_ANGLES[..BCDC_AXES],
            Sweeps::AxesAndDiagonals => &BCDC_ANGLES[..],
        }
    }
}

/// BCDC sweep direction: the better of `sweeps`' directions. Returns the angle and, when the
/// last build is the winner, its figures (its path is still in `out`).
pub(crate) fn bcdc_angle(
    scene: &Scene,
    bufs: &mut Buffers,
    out: &mut [Waypoint],
    sweeps: Sweeps,
) -> Result<(f32, Option<Built>), PlanError> {
    let mut best: Option<(f32, f32)> = None;
    let mut last: Option<(f32, Built)> = None;
    for &a in sweeps.angles() {
        let built = build_bcdc_path(scene, bufs, a, out)?;
        let score = path_score(scene, &built, out);
        if best.is_none_or(|(s, _)| score < s) {
            best = Some((score, a));
        }
        last = Some((a, built));
    }
    let angle = best.map_or(PI / 2.0, |b| b.1);
    Ok((angle, last.and_then(|(a, b)| (a == angle).then_some(b))))
}
