//! The ISOC algorithm (paper, Section 2.3): Step A (map, robot), Step B (main lines and main
//! segments), Step C (visiting order and auxiliary segments), then completion and measurement.
//!
//! On top of the paper:
//! - the configuration space is exact for a disc robot, and only the region holding the start is
//!   covered (the rest is reported as unreachable);
//! - *completion*: lanes one robot width apart leave slivers uncovered along walls that are not
//!   parallel to the beam and in corners; the planner finds robot positions that cover them
//!   ([`completion_targets`]) and visits them as zero-length segments in the same tour;
//! - `auto` orients the beam by the length of the complete path rather than by `Gamma`.
//!
//! Files: Step A is here; Step B is [`crate::beam`] (orientation) and [`crate::segments`] (main
//! segments); Step C is [`crate::tour`] (visiting order) and [`crate::route`] (auxiliary
//! segments), put together per orientation by [`crate::build`]; beyond the paper are
//! [`crate::completion`], [`crate::auto`] and the baseline [`crate::bcdc`].

use core::f32::consts::PI;

use crate::auto::auto_angle;
use crate::bcdc::build::{bcdc_angle, build_bcdc_path};
use crate::beam::{exhaustive_search, inertia_axis, quadrant_search, RowExtents};
use crate::build::{build_path, cover_path, Buffers, Built, Scene, Variant};
use crate::completion::boundary::boundary_pieces;
use crate::completion::coverage::{coverable_in_place, staircase_ripple, CoverageCount};
use crate::geometry::Point;
use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use crate::grid::cspace::{build_cspace, Space};
use crate::grid::obstacles::Obstacles;
use crate::grid::regions::{extract_region, find_regions, remove_specks};
use crate::route::Router;
use crate::workspace::Workspace;

pub use crate::error::PlanError;
pub use crate::params::{Approach, PlanParams, DEFAULT_COVERAGE_GOAL_PCT};
use crate::path::path_stats;
pub use crate::path::{LegKind, PlanStats, PlanSummary, Waypoint};

/// One segment slot in this many holds boundary pieces.
const BORDER_SHARE: usize = 3;
/// Longest boundary piece, in robot widths.
const BORDER_PIECE_WIDTHS: f32 = 2.0;

/// Plans a coverage path over `map` (bit = 1: free pixel), writing the waypoints into `out`.
pub fn plan(
    map: &BitPlane,
    params: &PlanParams,
    ws: &mut Workspace,
    out: &mut [Waypoint],
) -> Result<PlanSummary, PlanError> {
    let (w, h) = (map.width(), map.height());
    let rw = params.robot_width_px;
    if !rw.is_finite() || rw <= 0.0 {
        return Err(PlanError::InvalidRobotWidth);
    }
    let turn_cost = params.turn_cost_px_per_rad;
    if !turn_cost.is_finite() || turn_cost < 0.0 {
        return Err(PlanError::InvalidTurnCost);
    }
    let margin = params.margin_px;
    if !margin.is_finite() || margin < 0.0 {
        return Err(PlanError::InvalidMargin);
    }
    // the clearance radius: every point of the path keeps this far from the obstacles
    let clearance = rw * 0.5 + margin;
    if w == 0 || h == 0 {
        return Err(PlanError::EmptyMap);
    }
    let lay = ws.layout;
    if w > lay.width || h > lay.height {
        return Err(PlanError::MapTooLarge {
            width: w,
            height: h,
            max_width: lay.width,
            max_height: lay.height,
        });
    }
    if 2.0 * clearance > w as f32 || 2.0 * clearance > h as f32 {
        return Err(PlanError::RobotWiderThanMap);
    }
    let pw = plane_words(w, h);
    let (free_w, rest) = ws.words.split_at_mut(lay.plane_words);
    let (region_w, rest) = rest.split_at_mut(lay.plane_words);
    let (cover_w, route_w) = rest.split_at_mut(lay.plane_words);
    let (free_w, region_w, cover_w) = (&mut free_w[..pw], &mut region_w[..pw], &mut cover_w[..pw]);

    // Step A: the map (with the speck filter) and the configuration space.
    free_w.copy_from_slice(&map.words()[..pw]);
    let mut region_m = BitPlaneMut::new(w, h, region_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let specks = {
        let mut free_m =
            BitPlaneMut::new(w, h, &mut *free_w).ok_or(PlanError::WorkspaceTooSmall)?;
        free_m.mask_padding();
        remove_specks(&mut free_m, params.min_obstacle_area_px, &mut region_m)
    };
    let free = BitPlane::new(w, h, &*free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let free_px = free.count_ones();
    if free_px == 0 {
        return Err(PlanError::EmptyMap);
    }
    // the obstacles as runs: the exact geometry every piece of path is checked against
    let (ext_buf, rest) = ws.ints.split_at_mut(lay.height);
    let (obstacle_index, rest) = rest.split_at_mut(lay.height + 1);
    let (obstacle_runs, order_scratch) = rest.split_at_mut(lay.obstacle_runs);
    let obstacles = Obstacles::build(&free, obstacle_index, obstacle_runs).map_err(|_| {
        PlanError::CapacityExceeded("obstacle runs (map too cluttered for the workspace)")
    })?;
    let mut cs_m = BitPlaneMut::new(w, h, &mut *cover_w).ok_or(PlanError::WorkspaceTooSmall)?;
    if build_cspace(&free, clearance, &mut cs_m) == 0 {
        return Err(PlanError::NoRoomForRobot);
    }
    let regions = find_regions(&cs_m.view(), &mut region_m);
    let seed = match params.start {
        Some(p) => {
            if !(p.x.is_finite() && p.y.is_finite())
                || p.x < 0.0
                || p.y < 0.0
                || p.x >= w as f32
                || p.y >= h as f32
            {
                return Err(PlanError::StartOutsideMap);
            }
            let (x, y) = p.pixel();
            if !free.get(x, y) {
                return Err(PlanError::StartInObstacle);
            }
            if !cs_m.get(x, y) || !obstacles.point_clear(p, clearance) {
                return Err(PlanError::StartTooCloseToObstacle);
            }
            (x, y)
        }
        None => regions.largest.first().map(|r| r.seed).ok_or(PlanError::NoRoomForRobot)?,
    };
    let start = params.start.unwrap_or(Point::pixel_centre(seed.0 as usize, seed.1 as usize));
    extract_region(&cs_m.view(), seed, &mut region_m);
    let region = BitPlane::new(w, h, &*region_w).ok_or(PlanError::WorkspaceTooSmall)?;
    // The c-space is no longer needed: its plane takes the region's robust pixels (those that
    // clear the obstacles by the staircase ripple more than needed), then the free plane turns
    // into the coverable set (free pixels within w/2 of the region, but for what only the
    // ripple's cusps reach), which is all the planner needs of the free pixels from here on;
    // the c-space plane becomes the covered-area scratch.
    let ripple = staircase_ripple(clearance);
    build_cspace(&free, clearance + ripple, &mut cs_m);
    for y in 0..h {
        for (c, r) in cs_m.row_mut(y).iter_mut().zip(region.row(y)) {
            *c &= *r;
        }
    }
    let mut coverable_m = BitPlaneMut::new(w, h, free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let coverable = coverable_in_place(&mut coverable_m, &region, &cs_m.view(), rw * 0.5, ripple);
    let coverable_plane = BitPlane::new(w, h, &*free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let mut scratch_m = BitPlaneMut::new(w, h, cover_w).ok_or(PlanError::WorkspaceTooSmall)?;

    let ext = RowExtents::compute(&region, ext_buf);
    let space = Space { region, obstacles, clearance };
    let router = Router::new(w, h, route_w)?;
    // boundary pieces do not depend on the orientation: cut them once, into the segments' tail
    let (segs, border) =
        ws.segments[..lay.segments].split_at_mut(lay.segments - lay.segments / BORDER_SHARE);
    let n_border =
        boundary_pieces(&space.region, &space, &mut scratch_m, BORDER_PIECE_WIDTHS * rw, border);
    let scene = Scene {
        coverable: coverable_plane,
        coverable_px: coverable,
        region,
        space,
        ext,
        border: &border[..n_border],
        r: rw * 0.5,
        b: rw,
        start,
        goal_pct: params.coverage_goal_pct.clamp(0.0, 100.0),
        turn_cost,
    };
    let mut bufs = Buffers {
        cover: scratch_m,
        router,
        segs,
        visits: &mut ws.visits[..lay.segments],
        order_scratch,
        capped: false,
    };

    // Step B: orientation (`auto` and BCDC build complete paths to choose it: the winner's is
    // in `out` if `prebuilt` says so).
    let mut prebuilt: Option<Built> = None;
    let mut variant = Variant::DEFAULT;
    let angle = match (params.angle_deg, params.approach) {
        (Some(deg), _) => crate::beam::normalize_angle(deg * PI / 180.0),
        (None, Approach::Exhaustive) => exhaustive_search(&scene.region, &scene.ext, scene.b).0,
        (None, Approach::Quadrant) => quadrant_search(&scene.region, scene.b).0,
        (None, Approach::Inertia) => inertia_axis(&scene.region),
        (None, Approach::Auto | Approach::AutoQuick) => {
            let winner =
                auto_angle(&scene, &mut bufs, params.approach == Approach::AutoQuick, out)?;
            (prebuilt, variant) = (winner.built, winner.variant);
            winner.angle
        }
        (None, Approach::Bcdc | Approach::BcdcBest) => {
            let (a, built) =
                bcdc_angle(&scene, &mut bufs, out, params.approach == Approach::BcdcBest)?;
            prebuilt = built;
            a
        }
    };

    // Steps B (segments) and C (order, auxiliary segments), completion.
    let built = match prebuilt {
        Some(b) => b,
        None if matches!(params.approach, Approach::Bcdc | Approach::BcdcBest) => {
            build_bcdc_path(&scene, &mut bufs, angle, out)?
        }
        None => build_path(&scene, &mut bufs, angle, variant, out)?,
    };
    let path = &out[..built.waypoints];
    let cov = CoverageCount {
        covered: cover_path(&scene, &mut bufs, path),
        coverable: scene.coverable_px,
    };
    let mut stats = path_stats(path);
    stats.coverage_pct = cov.percent();
    stats.covered_px = cov.covered as u32;
    stats.coverable_px = cov.coverable as u32;
    stats.free_px = free_px as u32;
    stats.unreachable_px = (free_px - cov.coverable.min(free_px)) as u32;
    stats.regions = regions.count;
    stats.main_segments = built.main_segments;
    stats.extra_targets = built.targets;
    stats.skipped = built.skipped;
    stats.specks_removed = specks;
    let goal = f64::from(scene.goal_pct) / 100.0;
    stats.completion_capped =
        bufs.capped && (cov.covered as f64) < cov.coverable as f64 * goal - 0.5;
    Ok(PlanSummary {
        approach: params.approach,
        angle_rad: angle,
        start,
        waypoints: built.waypoints,
        stats,
    })
}
