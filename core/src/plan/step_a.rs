//! Step A (paper, Section 2.3): the map (with the speck filter), the configuration space, the
//! region holding the start, its coverable set and exact geometry, and the workspace's regions
//! put together into the scene every construction reads and the buffers it works in.

use crate::beam::RowExtents;
use crate::beam::RowSpan;
use crate::build::{Buffers, Scene};
use crate::completion::boundary::{boundary_pieces, PIECE_POINTS};
use crate::completion::coverage::{coverable_in_place, staircase_ripple};
use crate::completion::hug_memo::HugMemo;
use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::bitplane::{plane_words, words_per_row, BitPlane, BitPlaneMut};
use crate::grid::cspace::{build_cspace, ClearSteps, Space};
use crate::grid::flood::{SeedStack, FLOOD_STACK};
use crate::grid::obstacles::{Obstacles, Run, SurePixels};
use crate::grid::regions::{extract_region, largest_region, remove_specks};
use crate::grid::runrows::{Plane, RunRows};
use crate::lane_memo::LaneMemo;
use crate::path::Shortfall;
use crate::route::Router;
use crate::tour::Item;
use crate::workspace::{Tail, Workspace};

use super::validate::Checked;
use super::{PlanError, PlanParams};

/// Longest boundary piece, in robot widths.
const BORDER_PIECE_WIDTHS: f32 = 2.0;

/// What Step A counted, for the plan's figures.
#[derive(Clone, Copy, Debug)]
pub(super) struct Counts {
    /// Free pixels of the map (after the speck filter).
    pub(super) free_px: u64,
    /// Regions of the c-space.
    pub(super) regions: u32,
    /// Specks the filter removed.
    pub(super) specks: u32,
}

/// Step A over the workspace `ws`: the scene, the buffers and the counts.
///
/// The free and region planes are built as bit planes: in their own regions (the host's
/// layout), or, when the layout keeps them as run-length rows
/// ([`crate::workspace::WorkspaceLayout::with_run_planes`]), across the workspace's tail (the
/// items', visits', saved visits' and scratch regions, idle until Step A is done:
/// [`crate::workspace::WorkspaceLayout::TAIL`]), then encoded into their regions ([`RunRows::encode`]: a capacity error of the
/// plane's region when the map has more runs than the layout counted).
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn step_a<'w>(
    map: &BitPlane,
    params: &PlanParams,
    checked: &Checked,
    ws: &'w mut Workspace<'_>,
) -> Result<(Scene<'w>, Buffers<'w>, Counts), PlanError> {
    let Checked { w, h, .. } = *checked;
    let pw = plane_words(w, h);
    let plane_of = |buffer, words: &mut [u64]| -> Result<(), CapacityError> {
        CapacityError::check(buffer, pw, words.len())
    };
    plane_of(Buffer::CoverPlane, ws.cover)?;
    let Workspace {
        layout,
        free,
        region,
        cover,
        route,
        boundary,
        rows,
        obstacle_index,
        obstacle_runs,
        sure,
        tail,
    } = ws;
    let parts = Parts {
        sure_planes: layout.sure_planes,
        sure_runs: layout.sure_runs.is_some(),
        obstacle_blocks: layout.obstacle_blocks,
        boundary,
        rows,
        obstacle_index,
        obstacle_runs,
        sure,
    };
    let runs = layout.plane_runs.is_some();
    // the bit planes: in the tail's first words (the items', visits' and saved visits' regions
    // and the scratch, idle until Step A is done) until they are encoded, or in their regions
    let (free_w, region_w) = if runs {
        if 2 * pw > tail.len() {
            // what the scratch lacks, in its `u32` words
            let scratch = layout.region_bytes(Buffer::Scratch) / 4;
            let needed = scratch + 2 * (2 * pw - tail.len());
            return Err(CapacityError { buffer: Buffer::Scratch, needed, capacity: scratch }.into());
        }
        tail[..2 * pw].split_at_mut(pw)
    } else {
        plane_of(Buffer::FreePlane, free)?;
        plane_of(Buffer::RegionPlane, region)?;
        (&mut free[..pw], &mut region[..pw])
    };
    let made =
        bit_planes(map, params, checked, (free_w, region_w), &mut cover[..pw], route, parts)?;
    let (region, coverable) = if runs {
        let (coverable_bits, region_bits) = tail[..2 * pw].split_at(pw);
        let region_bits = plane(w, h, region_bits)?;
        let region = RunRows::encode(&region_bits, region, Buffer::RegionPlane)?;
        let coverable_bits = plane(w, h, coverable_bits)?;
        (
            Plane::Runs(region),
            Plane::Runs(RunRows::encode(&coverable_bits, free, Buffer::FreePlane)?),
        )
    } else {
        // the same planes, seen for the plan's whole life
        (Plane::Bits(plane(w, h, region)?), Plane::Bits(plane(w, h, free)?))
    };
    let Made { counts, coverable_px, obstacles, start, ext, n_border, border_needed, border } =
        made;
    // Step A is done with the tail: the items, visits, saved visits and scratch
    let Tail { items, visits, saved, scratch } = Tail::split(layout, tail)?;
    let rw = checked.rw;
    let capacity = border.len();
    // the pieces' region past the pieces: idle for the plan, it keeps cut lanes
    let (border, idle) = border.split_at_mut(n_border);
    let router = Router::new(w, h, route)?;
    let mut shortfall = Shortfall::default();
    if border_needed > n_border {
        shortfall.note(CapacityError {
            buffer: Buffer::BoundaryPieces,
            needed: border_needed,
            capacity,
        });
    }
    let scene = Scene {
        coverable,
        coverable_px,
        region,
        space: Space { region, obstacles, clearance: checked.clearance },
        ext,
        border: &*border,
        r: rw * 0.5,
        b: rw,
        start,
        goal_pct: params.coverage_goal_pct.clamp(0.0, 100.0),
        turn_cost: checked.turn_cost,
    };
    let bufs = Buffers {
        cover: plane_mut(w, h, &mut cover[..pw])?,
        router,
        segs: items,
        visits,
        saved,
        order_scratch: scratch,
        order_nominal: layout.scratch_nominal_words,
        order_room: layout.scratch_words,
        shortfall,
        hugs: HugMemo::Off,
        lanes_kept: LaneMemo::new(idle),
    };
    Ok((scene, bufs, counts))
}

/// The regions Step A writes beside the free and region planes.
struct Parts<'w> {
    sure_planes: bool,
    /// The sure planes as run-length rows (built as bits in the cover plane first).
    sure_runs: bool,
    /// The obstacle runs' block index is built.
    obstacle_blocks: bool,
    boundary: &'w mut [Item],
    rows: &'w mut [RowSpan],
    obstacle_index: &'w mut [u32],
    obstacle_runs: &'w mut [Run],
    sure: &'w mut [u64],
}

/// What Step A made in [`Parts`], for the scene and the buffers.
struct Made<'w> {
    counts: Counts,
    coverable_px: u64,
    obstacles: Obstacles<'w>,
    start: Point,
    ext: RowExtents<'w>,
    n_border: usize,
    /// Boundary pieces the region has (more than `n_border` when they did not fit).
    border_needed: usize,
    border: &'w mut [Item],
}

/// Step A's work on bit planes: the map (with the speck filter) into `free_w`, the region into
/// `region_w`, the free plane turned into the coverable set (both left there); the c-space and
/// the speck and trace marks in `cover_w`, the fills' seeds, a row and the boundary points in
/// `route` (before the router is made); the rest into `parts`.
#[inline(never)] // called for either layout: one frame, not two copies in step_a's
fn bit_planes<'w>(
    map: &BitPlane,
    params: &PlanParams,
    checked: &Checked,
    (free_w, region_w): (&mut [u64], &mut [u64]),
    cover_w: &mut [u64],
    route: &mut [u64],
    parts: Parts<'w>,
) -> Result<Made<'w>, PlanError> {
    let Checked { w, h, rw, clearance, .. } = *checked;
    let pw = plane_words(w, h);
    let Parts {
        sure_planes,
        sure_runs,
        obstacle_blocks,
        boundary,
        rows,
        obstacle_index,
        obstacle_runs,
        sure,
    } = parts;

    // the map (with the speck filter) and the configuration space
    free_w.copy_from_slice(&map.words()[..pw]);
    let mut region_m = plane_mut(w, h, region_w)?;
    // The fills' seeds, in the router's region until the router is made (after the regions).
    CapacityError::check(Buffer::Router, FLOOD_STACK, route.len())?;
    let mut seeds = SeedStack::new(&mut route[..FLOOD_STACK]);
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
    let mut obstacles = if obstacle_blocks {
        Obstacles::build(&free, obstacle_index, obstacle_runs)?
    } else {
        Obstacles::build_without_blocks(&free, obstacle_index, obstacle_runs)?
    };
    // ... and the sure pixels, which settle most tests of that geometry without measuring
    // (unless the layout leaves them out: the same answers, measured); as run-length rows, each
    // built as bits in the cover plane first (idle from the speck filter to the c-space)
    if sure_planes {
        obstacles.set_sure(if sure_runs {
            SurePixels::build_runs(&free, clearance, sure, cover_w)?
        } else {
            SurePixels::build(&free, clearance, sure)?
        });
    }
    let mut cs_m = plane_mut(w, h, &mut *cover_w)?;
    if build_cspace(&free, clearance, &mut cs_m) == 0 {
        return Err(PlanError::NoRoomForRobot);
    }
    let (start, region_count) = start_region(
        params,
        &free,
        &cs_m.view(),
        &obstacles,
        clearance,
        &mut region_m,
        &mut seeds,
    )?;
    let region = plane(w, h, region_w)?;
    // The c-space is no longer needed: its plane takes the region's robust pixels (those that
    // clear the obstacles by the staircase ripple more than needed), then the free plane turns
    // into the coverable set (free pixels within w/2 of the region, but for what only the
    // ripple's cusps reach), which is all the planner needs of the free pixels from here on;
    // the c-space plane becomes the covered-area scratch.
    let ripple = robust_pixels(&free, &region, clearance, &mut cs_m);
    let mut coverable_m = plane_mut(w, h, free_w)?;
    // a row of scratch, in the router's region too (the router is made next)
    let row = &mut route[..words_per_row(w)];
    let coverable =
        coverable_in_place(&mut coverable_m, &region, &cs_m.view(), rw * 0.5, ripple, row);
    let mut scratch_m = plane_mut(w, h, cover_w)?;

    let ext = RowExtents::compute(&region, rows);
    let space = Space { region: region.into(), obstacles, clearance };
    // boundary pieces do not depend on the orientation: cut them once (the piece builder's
    // points in the router's region, before the router is made)
    let points = bytemuck::cast_slice_mut(&mut route[..PIECE_POINTS]);
    let (n_border, border_needed) = boundary_pieces(
        &region,
        &space,
        &mut scratch_m,
        BORDER_PIECE_WIDTHS * rw,
        boundary,
        points,
    );
    let made = Made {
        counts: Counts { free_px, regions: region_count, specks },
        coverable_px: coverable,
        obstacles,
        start,
        ext,
        n_border,
        border_needed,
        border: boundary,
    };
    Ok(made)
}

/// The region into `region`: the c-space pixels of `cs` the start reaches by exactly clear
/// steps ([`ClearSteps`]); returns the start and the number of regions of `cs`. A frame of
/// its own (the 1 KiB frame budget: Step A's is near it).
#[inline(never)]
fn start_region(
    params: &PlanParams,
    free: &BitPlane,
    cs: &BitPlane,
    obstacles: &Obstacles,
    clearance: f32,
    region: &mut BitPlaneMut,
    seeds: &mut SeedStack,
) -> Result<(Point, u32), PlanError> {
    let steps = ClearSteps { cspace: cs, obstacles, clearance };
    let (largest, region_count) = largest_region(cs, &steps, region, seeds);
    let (seed, start) = start_of(params, free, cs, obstacles, clearance, largest.map(|r| r.seed))?;
    extract_region(cs, &steps, seed, region, seeds);
    Ok((start, region_count))
}

/// The start and its pixel: the caller's `params.start` (inside the map, on a free pixel of
/// `free`, on the c-space `cs` and body-clear), else the centre of the largest region's `seed`
/// pixel (body-clear).
fn start_of(
    params: &PlanParams,
    free: &BitPlane,
    cs: &BitPlane,
    obstacles: &Obstacles,
    clearance: f32,
    seed: Option<(i32, i32)>,
) -> Result<((i32, i32), Point), PlanError> {
    let (w, h) = (free.width(), free.height());
    let Some(p) = params.start else {
        let seed = seed.ok_or(PlanError::NoRoomForRobot)?;
        let start = Point::pixel_centre(seed.0 as usize, seed.1 as usize);
        if !obstacles.point_clear(start, clearance) {
            let (x, y) = (start.x, start.y);
            return Err(PlanError::DefaultStartNotClear { x, y, clearance_px: clearance });
        }
        return Ok((seed, start));
    };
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
    if !cs.get(x, y) || !obstacles.point_clear(p, clearance) {
        return Err(PlanError::StartTooCloseToObstacle);
    }
    Ok(((x, y), p))
}

/// Turns the c-space plane `cs` into the region's robust pixels: those that clear the
/// obstacles of `free` by the staircase ripple more than `clearance` (returned).
fn robust_pixels(free: &BitPlane, region: &BitPlane, clearance: f32, cs: &mut BitPlaneMut) -> f32 {
    let ripple = staircase_ripple(clearance);
    build_cspace(free, clearance + ripple, cs);
    for y in 0..free.height() {
        for (c, r) in cs.row_mut(y).iter_mut().zip(region.row(y)) {
            *c &= *r;
        }
    }
    ripple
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
