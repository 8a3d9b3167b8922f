//! The ISOC algorithm (paper, Section 2.3): Step A (map, robot), Step B (main lines and main
//! segments), Step C (visiting order and auxiliary segments), then completion and measurement.
//!
//! On top of the paper:
//! - the configuration space is exact for a disc robot, and only the region holding the start is
//!   covered (the rest is reported as unreachable);
//! - *completion*: lanes one robot width apart leave slivers uncovered along walls that are not
//!   parallel to the beam and in corners; the planner finds robot positions that cover them
//!   ([`crate::completion`]) and visits them as zero-length segments in the same tour;
//! - `auto` orients the beam by the length of the complete path rather than by `Gamma`.
//!
//! Files: Step A is here; Step B is [`crate::beam`] (orientation) and [`crate::segments`] (main
//! segments); Step C is [`crate::tour`] (visiting order) and [`crate::route`] (auxiliary
//! segments), put together per orientation by `build.rs`; beyond the paper are
//! [`crate::completion`], `auto.rs` and the baseline [`crate::bcdc`].

use core::f32::consts::PI;

use crate::auto::auto_angle;
use crate::bcdc::build::{bcdc_angle, build_bcdc_path};
use crate::beam::{exhaustive_search, inertia_axis, quadrant_search, RowExtents};
use crate::build::{build_path, cover_path, Buffers, Built, Scene, Variant};
use crate::completion::boundary::{boundary_pieces, PIECE_POINTS};
use crate::completion::coverage::{coverable_in_place, staircase_ripple, CoverageCount};
use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::bitplane::{plane_words, words_per_row, BitPlane, BitPlaneMut};
use crate::grid::cspace::{build_cspace, Space};
use crate::grid::flood::{SeedStack, FLOOD_STACK};
use crate::grid::morph::check_radius;
use crate::grid::obstacles::{Obstacles, SurePixels};
use crate::grid::regions::{extract_region, largest_region, remove_specks};
use crate::route::Router;
use crate::workspace::Workspace;

pub use crate::error::PlanError;
pub use crate::params::{Approach, PlanParams, DEFAULT_COVERAGE_GOAL_PCT};
use crate::path::path_stats;
pub use crate::path::{LegKind, PlanStats, PlanSummary, Shortfall, Waypoint};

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
    // the largest disc the planner builds: the robust part of the region's (below), or the
    // sure pixels' (r + SURE_MARGIN_PX), whichever is wider
    let sure = clearance + crate::grid::obstacles::SURE_MARGIN_PX as f32;
    check_radius((clearance + staircase_ripple(clearance)).max(sure))?;
    let pw = plane_words(w, h);
    let plane_of = |buffer, words: &mut [u64]| -> Result<(), CapacityError> {
        CapacityError::check(buffer, pw, words.len())
    };
    plane_of(Buffer::FreePlane, ws.free)?;
    plane_of(Buffer::RegionPlane, ws.region)?;
    plane_of(Buffer::CoverPlane, ws.cover)?;
    let (free_w, region_w, cover_w) =
        (&mut ws.free[..pw], &mut ws.region[..pw], &mut ws.cover[..pw]);

    // Step A: the map (with the speck filter) and the configuration space.
    free_w.copy_from_slice(&map.words()[..pw]);
    let mut region_m = plane_mut(w, h, region_w)?;
    // The fills' seeds, in the router's region until the router is made (after the regions).
    CapacityError::check(Buffer::Router, FLOOD_STACK, ws.route.len())?;
    let mut seeds = SeedStack::new(&mut ws.route[..FLOOD_STACK]);
    let specks = {
        let mut free_m = plane_mut(w, h, &mut *free_w)?;
        free_m.mask_padding();
        // the cover plane is idle until the c-space: it takes the specks
        let mut specks_m = plane_mut(w, h, &mut *cover_w)?;
        let min_area = params.min_obstacle_area_px;
        remove_specks(&mut free_m, min_area, &mut region_m, &mut specks_m, &mut seeds)
    };
    let free = plane(w, h, &*free_w)?;
    let free_px = free.count_ones();
    if free_px == 0 {
        return Err(PlanError::EmptyMap);
    }
    // the obstacles as runs: the exact geometry every piece of path is checked against
    let obstacles = Obstacles::build(&free, ws.obstacle_index, ws.obstacle_runs)?;
    // ... and the sure pixels, which settle most tests of that geometry without measuring
    let obstacles = obstacles.with_sure(SurePixels::build(&free, clearance, ws.sure)?);
    let mut cs_m = plane_mut(w, h, &mut *cover_w)?;
    if build_cspace(&free, clearance, &mut cs_m) == 0 {
        return Err(PlanError::NoRoomForRobot);
    }
    let (largest, region_count) = largest_region(&cs_m.view(), &mut region_m, &mut seeds);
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
        None => largest.map(|r| r.seed).ok_or(PlanError::NoRoomForRobot)?,
    };
    let start = params.start.unwrap_or(Point::pixel_centre(seed.0 as usize, seed.1 as usize));
    if params.start.is_none() && !obstacles.point_clear(start, clearance) {
        return Err(PlanError::DefaultStartNotClear {
            x: start.x,
            y: start.y,
            clearance_px: clearance,
        });
    }
    extract_region(&cs_m.view(), seed, &mut region_m, &mut seeds);
    let region = plane(w, h, &*region_w)?;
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
    let mut coverable_m = plane_mut(w, h, free_w)?;
    // a row of scratch, in the router's region too (the router is made next)
    let row = &mut ws.route[..words_per_row(w)];
    let coverable =
        coverable_in_place(&mut coverable_m, &region, &cs_m.view(), rw * 0.5, ripple, row);
    let coverable_plane = plane(w, h, &*free_w)?;
    let mut scratch_m = plane_mut(w, h, cover_w)?;

    let ext = RowExtents::compute(&region, ws.rows);
    let space = Space { region, obstacles, clearance };
    // boundary pieces do not depend on the orientation: cut them once (the piece builder's
    // points in the router's region, before the router is made)
    let points = bytemuck::cast_slice_mut(&mut ws.route[..PIECE_POINTS]);
    let (n_border, border_needed) = boundary_pieces(
        &space.region,
        &space,
        &mut scratch_m,
        BORDER_PIECE_WIDTHS * rw,
        ws.boundary,
        points,
    );
    let router = Router::new(w, h, ws.route)?;
    let mut shortfall = Shortfall::default();
    if border_needed > n_border {
        let e = CapacityError {
            buffer: Buffer::BoundaryPieces,
            needed: border_needed,
            capacity: ws.boundary.len(),
        };
        shortfall.note(e);
    }
    let scene = Scene {
        coverable: coverable_plane,
        coverable_px: coverable,
        region,
        space,
        ext,
        border: &ws.boundary[..n_border],
        r: rw * 0.5,
        b: rw,
        start,
        goal_pct: params.coverage_goal_pct.clamp(0.0, 100.0),
        turn_cost,
    };
    let mut bufs = Buffers {
        cover: scratch_m,
        router,
        segs: ws.items,
        visits: ws.visits,
        saved: ws.saved,
        order_scratch: ws.scratch,
        shortfall,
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
    // the ISOC plans' detours that the goal no longer needs (BCDC stays the paper's baseline;
    // `auto` pricing turns pruned every build it compared)
    let pruned = prebuilt.is_some() && scene.turn_cost > 0.0;
    let built = match params.approach {
        Approach::Bcdc | Approach::BcdcBest => built,
        _ if pruned => built,
        _ => crate::completion::prune::prune(&scene, &mut bufs, built, out),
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
    stats.regions = region_count;
    stats.main_segments = built.main_segments;
    stats.extra_targets = built.targets;
    stats.skipped = built.skipped;
    stats.route_budget_exceeded = built.over_budget;
    stats.specks_removed = specks;
    let goal = f64::from(scene.goal_pct) / 100.0;
    let completion_short =
        bufs.shortfall.items.is_some() || bufs.shortfall.boundary_pieces.is_some();
    stats.completion_capped =
        completion_short && (cov.covered as f64) < cov.coverable as f64 * goal - 0.5;
    stats.shortfall = bufs.shortfall;
    Ok(PlanSummary {
        approach: params.approach,
        angle_rad: angle,
        start,
        waypoints: built.waypoints,
        stats,
    })
}

/// The `w` x `h` plane over `words` (which hold `plane_words(w, h)`: checked above).
fn plane_mut(w: usize, h: usize, words: &mut [u64]) -> Result<BitPlaneMut<'_>, PlanError> {
    let len = words.len();
    BitPlaneMut::new(w, h, words).ok_or(PlanError::Capacity(CapacityError {
        buffer: Buffer::FreePlane,
        needed: plane_words(w, h),
        capacity: len,
    }))
}

/// [`plane_mut`], read-only.
fn plane(w: usize, h: usize, words: &[u64]) -> Result<BitPlane<'_>, PlanError> {
    BitPlane::new(w, h, words).ok_or(PlanError::Capacity(CapacityError {
        buffer: Buffer::FreePlane,
        needed: plane_words(w, h),
        capacity: words.len(),
    }))
}
