//! Boustrophedon cellular decomposition (Choset & Pignon), the paper's baseline.
//!
//! # Method
//! 1. **Decomposition.** A slice (a line at the sweep angle) is swept across the c-space region
//!    along its normal, [`SLICE_STEP`] px at a time. At each position the slice meets the region
//!    in intervals. An interval that overlaps exactly one interval of the previous slice, which in
//!    turn overlaps only it, continues that interval's cell; anything else (an interval appearing
//!    or vanishing, a split, a merge: the critical points where the slice's connectivity changes)
//!    closes the cells involved and opens new ones. Each cell is therefore a run of consecutive
//!    slices with exactly one interval on each: a region without holes, covered by back-and-forth
//!    motions. A cell opened at a critical point is adjacent to the cells closed there (the
//!    *adjacency graph*, Reeb graph of the sweep).
//! 2. **Lanes.** Each cell is covered by lanes, pieces of slices inside the cell, at most `b` apart.
//!    A cell side that is a wall (no neighbour across it) gets a lane on its extreme slice; a side
//!    entirely covered by the neighbour's extreme lane (the new cells after a split, the old cells
//!    before a merge) does not repeat it. Consecutive lanes of a cell alternate direction.
//! 3. **Cell order.** Each cell can be entered at one of its four corners (first or last lane,
//!    either end), which fixes its exit. The order is a TSP over cells: greedy from `start` over
//!    the nearest and the adjacent cells, then 2-opt with cell reversal, or-opt (moving chains of
//!    up to [`OR_OPT_CHAIN`] cells, either way round) and an exact orientation pass (dynamic
//!    programming over the four corner choices), all with the caller's routed `link_cost`
//!    (cached in the caller's scratch, straight-line lower bounds to skip hopeless moves). The
//!    cell tour is the ISOC cell snake's engine (`tour/cell_tour.rs`) with BCDC's own search
//!    (`BCDC_SEARCH`) and the same cost cache (`tour/costs.rs`).
//!
//! All lanes of a cell are consecutive in the visiting order.
//!
//! # Output
//! Lanes are written cell by cell, each lane in order along the slice (a lane crossing a gap of
//! the region narrower than [`TOPOLOGY_GAP`] is several segments). `Item::line` numbers
//! the lanes: a cell's lanes get consecutive numbers, and consecutive cells are one number apart,
//! so `line + 1` is the next lane of the same cell (as neighbouring main lines are for ISOC).
//!
//! # Memory
//! Every buffer is the caller's `scratch` (none is in a stack frame: the Cortex-M budget of
//! 1 KiB a frame): the cells (17 words each) and the adjacency (a word an edge), counted by a
//! first sweep and made by a second, at its front; behind them, lent for the sweep, a slice's
//! intervals and flags (1 248 words) and a word a cell; then the toured cells, the cell tour
//! (four words a cell) and the link-cost cache (two words an entry, at least 64 entries). The
//! capacities stay bounds ([`MAX_CELLS`], [`MAX_ADJACENCIES`], [`MAX_SLICE_INTERVALS`],
//! [`MAX_SLICE_RUNS`]); a scratch too small for a decomposition is a [`Buffer::Scratch`]
//! shortfall.

pub(crate) mod build;
mod cells;
mod slices;
#[cfg(test)]
mod tests;

use crate::beam::RowExtents;
use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::cspace::Space;
use crate::segments::{MainSegment, CUT_STEP};
use crate::tour::cell_tour::{
    descend, greedy_priced, ApplyWays, CellTour, Relocation, Rescan, Search,
};
use crate::tour::costs::{Costs, Ends};
use crate::tour::Item;
use crate::tour::Visit;
use cells::{decompose, drive, CellWays, Decomposition};

/// Most cells of a decomposition.
pub const MAX_CELLS: usize = 512;
/// Most adjacencies (edges of the cell graph).
pub const MAX_ADJACENCIES: usize = 4 * MAX_CELLS;
/// Most intervals of one slice.
pub const MAX_SLICE_INTERVALS: usize = 128;
/// Most runs (maximal pieces inside the region) of one slice.
pub const MAX_SLICE_RUNS: usize = 512;
/// Runs of a slice closer than this (px) form one interval for the decomposition: a slice
/// almost parallel to a pixelated wall grazes its staircase, and the noise must not split cells.
/// (Lanes still follow the runs: a lane across such a gap is several segments.)
pub const TOPOLOGY_GAP: f32 = 3.0;
/// Distance between two slice positions of the sweep, px (critical points are found to this).
pub const SLICE_STEP: f32 = 1.0;
/// Sampling step along a slice, px.
pub const SAMPLE_STEP: f32 = CUT_STEP;
/// An interval counts as covered by its neighbour's extreme lane when it sticks out of it by at
/// most this much at either end, px.
const CONTAIN_TOL: f32 = 2.0;
/// Longest chain of cells or-opt moves.
pub const OR_OPT_CHAIN: usize = 3;

/// BCDC's cell order on the cell-tour engine: at most 40 rounds of 2-opt (each start tried
/// against every later end), or-opt chains of up to [`OR_OPT_CHAIN`] cells and the way DP,
/// costs summed in `f32`: the baseline's search as measured.
const BCDC_SEARCH: Search = Search {
    rounds: 40,
    rescan: Rescan::SameStart,
    relocation: Relocation::Chains(OR_OPT_CHAIN),
    apply_ways: ApplyWays::IfBetter,
};

/// What [`bcdc_order`] produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BcdcResult {
    /// Lane segments written to `segs` (and visits to `visits`); a lane crossing a gap of the
    /// region narrower than [`TOPOLOGY_GAP`] is several segments.
    pub segments: usize,
    /// Lanes.
    pub lanes: u32,
    /// Cells of the decomposition.
    pub cells: u32,
    /// Cells that got at least one lane (the others are covered by their neighbours' lanes).
    pub cells_with_lanes: u32,
    /// Edges of the cell adjacency graph.
    pub adjacencies: u32,
    /// Estimated tour length: links between cells by `link_cost`, lanes and the turns between
    /// them by straight-line length, px.
    pub cost: f32,
    /// Calls of `link_cost` (the cache answers the others).
    pub link_evaluations: u32,
}

/// What a BCDC plan sweeps: the region (with its exact geometry and row extents), the lane
/// spacing `b` (the robot width), the angle the lanes run at and where the path starts.
#[derive(Clone, Copy, Debug)]
pub struct Sweep<'s> {
    /// The region and its clearance.
    pub space: &'s Space<'s>,
    /// Its row extents.
    pub ext: &'s RowExtents<'s>,
    /// Largest distance between two lanes, px.
    pub b: f32,
    /// Direction of the lanes, radians.
    pub angle: f32,
    /// Start of the path.
    pub start: Point,
}

/// Where a BCDC plan is written: the lanes, their visiting order, and the scratch of the cell
/// tour and its cost cache.
#[derive(Debug)]
pub struct BcdcBuffers<'b> {
    /// Lanes, cell by cell.
    pub segs: &'b mut [Item],
    /// Their visiting order.
    pub visits: &'b mut [Visit],
    /// Scratch (the cells and their graph, the cell tour, then the cost cache: see the module's
    /// Memory).
    pub scratch: &'b mut [u32],
    /// The scratch's nominal length, which the cost cache's slot count is computed from (a
    /// workspace's [`crate::workspace::WorkspaceLayout::scratch_nominal_words`]; a value not
    /// above `scratch.len()`, e.g. 0, means the scratch's own length).
    pub nominal_words: usize,
    /// The words of the layout's full scratch ([`crate::build::Buffers::order_room`]), where
    /// `scratch` is a lean one ([`crate::workspace::WorkspaceLayout::with_lean_scratch`]): a
    /// cost cache whose compact table does not fit `scratch` but would fit the full one is
    /// emulated in fewer slots (the same cell order, or the scratch's capacity error); one the
    /// full scratch would not hold either is the capacity error, as there. A value not above
    /// `scratch.len()` (e.g. 0): the scratch is the full one.
    pub room: usize,
}

/// Decomposes the region into cells for `sweep`, orders the cells, writes every cell's lanes to
/// `bufs.segs` and the visiting order to `bufs.visits`; `link_cost` prices the links between
/// cells (the routed length).
pub fn bcdc_order<F: FnMut(Point, Point) -> f32>(
    sweep: &Sweep,
    bufs: BcdcBuffers,
    link_cost: &mut F,
) -> Result<BcdcResult, CapacityError> {
    let done = bcdc_order_within(sweep, bufs, link_cost, f32::INFINITY, usize::MAX)?;
    // (every bound and estimate is finite: nothing is given up)
    Ok(done.unwrap_or(BcdcResult {
        segments: 0,
        lanes: 0,
        cells: 0,
        cells_with_lanes: 0,
        adjacencies: 0,
        cost: f32::INFINITY,
        link_evaluations: 0,
    }))
}

/// Steps 1 and 2 alone: the lanes of `sweep`'s cells (each cell's spaced to fit it, cell by
/// cell and numbered as [`bcdc_order`] numbers them) into `segs`, with no cell order; returns
/// their number, or `None` where more than `max_cells` cells have lanes. `auto`'s lapped build
/// of BCDC's lanes orders them as its own ([`crate::bcdc::build::build_cells_lapped`]).
pub(crate) fn cell_lanes(
    sweep: &Sweep,
    segs: &mut [Item],
    visits_cap: usize,
    scratch: &mut [u32],
    max_cells: usize,
) -> Result<Option<usize>, CapacityError> {
    if sweep.ext.is_empty() {
        return Ok(Some(0));
    }
    Ok(decompose(sweep, segs, visits_cap, scratch, max_cells)?.map(|(d, _)| d.needed))
}

/// [`bcdc_order`], given up (`None`) as soon as the path is known to be at least `limit` px
/// long: after the decomposition, when its lanes and the turns between the lanes of each cell
/// (by straight line, in the cell's cheapest way) come to `limit`, and after the cell order,
/// when its estimate does. The path drives every lane and, routed, every turn of its cells'
/// ways and every link of the order; completion only adds to them. `auto` weighs BCDC's plan
/// against its own builds this way, without ordering or completing a plan that cannot win.
/// Also given up where more than `max_cells` cells have lanes (the cell order routes links
/// between every pair of nearby cells: on a furnished room's hundreds of cells it takes longer
/// than all of `auto`'s own builds).
pub(crate) fn bcdc_order_within<F: FnMut(Point, Point) -> f32>(
    sweep: &Sweep,
    bufs: BcdcBuffers,
    link_cost: &mut F,
    limit: f32,
    max_cells: usize,
) -> Result<Option<BcdcResult>, CapacityError> {
    let (ext, start) = (sweep.ext, sweep.start);
    let BcdcBuffers { segs, visits, scratch, nominal_words, room } = bufs;
    let mut result = BcdcResult {
        segments: 0,
        lanes: 0,
        cells: 0,
        cells_with_lanes: 0,
        adjacencies: 0,
        cost: 0.0,
        link_evaluations: 0,
    };
    if ext.is_empty() {
        return Ok(Some(result));
    }
    let scratch_len = scratch.len();
    let Some((dec, rest)) = decompose(sweep, segs, visits.len(), scratch, max_cells)? else {
        return Ok(None); // more than `max_cells` cells with lanes
    };
    let Decomposition { cells, adj, needed } = dec;
    let lanes_len: f32 = segs[..needed].iter().map(|s| s.length()).sum();
    let turns: f32 = cells
        .iter()
        .filter(|c| c.lanes > 0)
        .map(|c| c.internal.iter().copied().fold(f32::INFINITY, f32::min))
        .sum();
    if lanes_len + turns >= limit {
        return Ok(None);
    }

    // 3. cell order
    let nc = cells.iter().filter(|c| c.lanes > 0).count();
    let (with_lanes, rest) = split(rest, nc.div_ceil(2), scratch_len)?;
    let with_lanes: &mut [u16] = &mut bytemuck::cast_slice_mut(with_lanes)[..nc];
    for (slot, i) in with_lanes.iter_mut().zip((0..cells.len()).filter(|&i| cells[i].lanes > 0)) {
        *slot = i as u16;
    }
    let (visited, rest) = split(rest, MAX_CELLS.div_ceil(32), scratch_len)?;
    let (steps, rest) = split(rest, nc, scratch_len)?;
    let (links, rest) = split(rest, nc, scratch_len)?;
    let (back, rest) = split(rest, nc, scratch_len)?;
    let ends = Ends { segs: &segs[..needed], start, e: 2 * needed + 1 };
    let used = scratch_len - rest.len();
    let short = |cache: usize| CapacityError {
        buffer: Buffer::Scratch,
        needed: used + cache,
        capacity: scratch_len,
    };
    // the cache's slots those of the nominal scratch (the tour's `Costs`: the same cell order)
    let extra = nominal_words.saturating_sub(scratch_len);
    // what the full scratch has for the cache after the same fixed words
    let cache_room = room.max(scratch_len) - used;
    let mut costs = Costs::new(ends, link_cost, rest, extra, cache_room).map_err(short)?;
    let mut tour = CellTour {
        steps: bytemuck::cast_slice_mut(steps),
        links: bytemuck::cast_slice_mut(links),
        back: bytemuck::cast_slice_mut(back),
        backup: &mut [],
    };
    let ways = CellWays(&cells);
    greedy_priced(&ways, &mut costs, with_lanes, &adj, visited, &mut tour);
    let cost = descend::<f32, _, _>(&ways, &mut costs, &mut tour, &BCDC_SEARCH);
    // an emulated cache that ran out of slots: not the nominal table's cell order
    if let Some(cache) = costs.short_of() {
        return Err(short(cache));
    }
    if cost + lanes_len >= limit {
        return Ok(None);
    }

    // visits: all lanes of a cell consecutive, alternating
    let mut n = 0usize;
    for step in tour.steps.iter() {
        drive(&cells[step.cell as usize], segs, step.way.0, |segment, reversed| {
            visits[n] = Visit::new(segment, reversed);
            n += 1;
        });
    }
    debug_assert_eq!(n, needed);
    result.segments = needed;
    result.lanes = cells.iter().map(|c| c.lanes).sum();
    result.cells = cells.len() as u32;
    result.cells_with_lanes = with_lanes.len() as u32;
    result.adjacencies = adj.len() as u32;
    result.cost = cost + lanes_len;
    result.link_evaluations = costs.calls;
    Ok(Some(result))
}

/// The first `n` words of `scratch` (part of a scratch of `total` words) and the rest, which
/// must still hold the smallest cost cache.
fn split(
    scratch: &mut [u32],
    n: usize,
    total: usize,
) -> Result<(&mut [u32], &mut [u32]), CapacityError> {
    if scratch.len() < n + MIN_CACHE_WORDS {
        let needed = total - scratch.len() + n + MIN_CACHE_WORDS;
        return Err(CapacityError { buffer: Buffer::Scratch, needed, capacity: total });
    }
    Ok(scratch.split_at_mut(n))
}

/// Words of the smallest cost cache ([`crate::tour::costs::Costs::new`]).
const MIN_CACHE_WORDS: usize = 2 * crate::tour::MIN_CACHE_SLOTS;
