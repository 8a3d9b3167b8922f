//! Visiting order of the main segments (paper, section 2.2, graph (14)-(16)).
//!
//! Each main segment has two ends `a` and `b`; the path enters a segment at one end and leaves at
//! the other ("after a node is reached it is mandatory to visit the second node of the
//! segment"). The path is open: it starts at a given point and does not return. The order
//! minimises the total length of the auxiliary segments (start -> first entry, then each exit ->
//! next entry), measured by a caller cost `link_cost(p, q)`, at least the Euclidean distance
//! (in the planner: the straight length, times 1.4 where the straight segment is blocked, see
//! `build::estimated_link_cost`; the auxiliary segments of the path are routed afterwards).
//!
//! # Method
//! 1. Three constructions, the best (by exact cost) is kept:
//!    - *beam order*: lines in beam order (both sweeps tried, by the Euclidean bound), each line's
//!      segments left to right or right to left, whichever starts nearer the current position
//!      (the boustrophedon snake);
//!    - *cell snake*: segments of neighbouring lines that overlap only each other are chained
//!      into cells (as BCDC's cells, but on the paper's beam), each driven as a snake from one of
//!      its four corners; the cells are ordered by a small TSP of their own (greedy, 2-opt with
//!      cell reversal, single-cell moves, an exact corner choice by dynamic programming, and a
//!      bounded iterated local search). Obstacles that split the lines make the beam order cross
//!      them on every line; moves of a few visits cannot turn that into a cell-by-cell order;
//!    - *greedy*: from the current position, the nearest (Euclid) end of an unvisited segment.
//! 2. Local search until no improving move (at most [`MAX_PASSES`] passes): 2-opt on the visit
//!    sequence (reversing a run of visits flips each segment), Or-opt (a chain of 1 to 3 visits
//!    moved elsewhere, either direction) and single segment flips. Candidate moves come from
//!    neighbour lists (the [`NEIGHBOURS`] nearest ends by Euclid); the Euclidean distance is a
//!    lower bound of every link cost, so a move is only priced exactly when its bound says it
//!    might improve.
//! 3. Iterated local search: a bounded number of perturbations (two short adjacent runs of
//!    visits swapped, one maybe reversed), each repaired by the same moves from the ends it
//!    touched and kept only if the total fell (at most `n` extra `link_cost` calls).
//! 4. Exact costs are cached in an open-addressing table in the scratch keyed by the unordered
//!    pair of end ids (`2 * segment + {0: a, 1: b}`, the start is `2 * n`), so each pair is
//!    requested at most once while the table has room. A slot is a value word and a key of
//!    as many bits as the largest key needs; the slot count is that of a *nominal* scratch of
//!    two-word slots (a workspace's `scratch_nominal_words`), so the compact table hits, misses
//!    and evicts as the two-word one and the order is the same (`costs.rs`, `Costs`).
//!
//! The cost is assumed symmetric: `link_cost` is always called with the lower end id first.
//! Non-finite costs (an unreachable pair) count as [`UNREACHABLE_COST`]. The work is bounded
//! (at most [`MAX_PASSES`] passes and 64 applied moves per segment; gains are summed in `f64`, so
//! every accepted move lowers the total) and deterministic.
//!
//! [`improve_order`] runs the same local search on an order built elsewhere;
//! [`order_segments_quick`] leaves out the iterated local searches (of the visits and of the
//! cell tour), for estimates.
//!
//! # Measured (release, thread CPU time, Euclidean cost)
//! - 500 segments of a beam with obstacle gaps: 3-4 ms, 1 830 `link_cost` calls (3.6 per
//!   segment), auxiliary length 29.5 % below greedy nearest neighbour; 4000 segments: about
//!   60 ms, 15 500 calls.
//! - Random segment sets and beams, with and without walls: 22 % below greedy on average, never
//!   above it; on 5-7 segments the exhaustive optimum in 39 of 40 cases (mean gap 0.24 %).

mod beam_order;
pub(crate) mod cell_tour;
mod cells;
pub(crate) mod costs;
mod greedy;
#[cfg(test)]
mod lean_tests;
mod local;
mod neighbours;
mod perturb;
#[cfg(test)]
mod tests;

use beam_order::BeamOrder;
use cells::CellOrder;
use costs::{tour_cost, Costs, Ends};
use greedy::greedy;
use local::{flip_pass, or_opt_pass, two_opt_pass, Active, Tour};
use neighbours::{build_neighbours, Neighbours};
use perturb::perturb;

use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::segments::MainSegment;

/// What the visiting order visits: a piece of path entered at one end and left at the other
/// (the graph's segments, eq. 14-16), a main segment or a completion item.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, bytemuck::NoUninit, bytemuck::CheckedBitPattern,
)]
#[repr(C)]
pub struct Item {
    /// First end.
    pub a: Point,
    /// Second end (`a` for a point target).
    pub b: Point,
    /// A lane's main line: its index in the beam (BCDC: the lane's number); 0 for the others.
    /// The constructions of the order group lanes by it.
    pub line: u32,
    /// What it is.
    pub kind: ItemKind,
}

/// What an [`Item`] is.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::NoUninit, bytemuck::CheckedBitPattern,
)]
#[repr(u32)]
pub enum ItemKind {
    /// A main segment (a lane): a piece of a main line inside the region ([`MainSegment`]).
    #[default]
    Lane = 0,
    /// A wall piece: a pass along the region's border, joining two lane ends or cut from the
    /// traced contour (completion).
    Wall = 1,
    /// A point target: a robot position covering a leftover wedge, `a == b` (completion).
    Target = 2,
}

impl Item {
    /// A main segment.
    pub fn lane(s: MainSegment) -> Item {
        Item { a: s.a, b: s.b, line: s.line, kind: ItemKind::Lane }
    }

    /// A wall piece from `a` to `b`.
    pub fn wall(a: Point, b: Point) -> Item {
        Item { a, b, line: 0, kind: ItemKind::Wall }
    }

    /// A point target at `p`.
    pub fn target(p: Point) -> Item {
        Item { a: p, b: p, line: 0, kind: ItemKind::Target }
    }

    /// Where a visit `v` of this item enters and leaves it: `(a, b)`, or `(b, a)` reversed.
    #[inline]
    pub fn ends(&self, v: Visit) -> (Point, Point) {
        if v.reversed() {
            (self.b, self.a)
        } else {
            (self.a, self.b)
        }
    }

    /// Length in px (driven from one end to the other).
    pub fn length(&self) -> f32 {
        self.a.dist(self.b)
    }
}

/// One step of the visiting order: an item and the end it is entered at.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::NoUninit, bytemuck::CheckedBitPattern,
)]
#[repr(C)]
pub struct Visit {
    /// Index of the item in the input slice.
    pub segment: u32,
    /// The end it is entered at (the other is where it is left).
    pub entry: End,
}

/// An end of an [`Item`].
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::NoUninit, bytemuck::CheckedBitPattern,
)]
#[repr(u32)]
pub enum End {
    /// [`Item::a`].
    #[default]
    A = 0,
    /// [`Item::b`].
    B = 1,
}

impl Visit {
    /// Item `segment`, driven `b -> a` if `reversed`.
    pub fn new(segment: u32, reversed: bool) -> Visit {
        Visit { segment, entry: if reversed { End::B } else { End::A } }
    }

    /// `true`: driven `b -> a`.
    pub fn reversed(self) -> bool {
        self.entry == End::B
    }
}

/// Most segments [`order_segments`] accepts (end-pair keys must fit in a `u32`).
pub const MAX_ORDER_SEGMENTS: usize = 32_000;
/// Length of each end's neighbour list.
pub const NEIGHBOURS: usize = 8;
/// Most local-search passes.
pub const MAX_PASSES: usize = 50;
/// The cost of what cannot be had, the one value the whole planner uses: a link whose
/// `link_cost` is not finite (or the router cannot make), a segment a path leaves out, a coverage
/// goal a path misses. Large, so every search avoids it; finite, so sums still compare.
pub const UNREACHABLE_COST: f32 = 1.0e7;
/// Local search: at most this many applied moves per segment (plus 1000).
const MOVES_PER_SEGMENT: u64 = 64;
/// Cache probe length before an entry is evicted.
const MAX_PROBE: usize = 16;
/// Smallest gain (px) a move must bring, in every local search of the order and the cell tour.
const EPS: f32 = 1.0e-3;
const EPS64: f64 = EPS as f64;
const NONE: u32 = u32::MAX;

const fn n_ends(n_segments: usize) -> usize {
    2 * n_segments + 1
}

/// `u32` words of the neighbour lists of one end ([`NEIGHBOURS`] `u16` ids).
const NEIGH_WORDS: usize = NEIGHBOURS / 2;
/// Most cache slots taken, in multiples of the recommended count, when the scratch has room.
pub const CACHE_GROWTH: usize = 8;
/// Fewest cache slots accepted.
pub(crate) const MIN_CACHE_SLOTS: usize = 64;

/// Cache slots of the recommended scratch: the power of two at or above `2 (2 n + 1)` (the
/// local search prices about two pairs per end).
const fn cache_slots(n_segments: usize) -> usize {
    let want = 2 * n_ends(n_segments);
    let mut s = MIN_CACHE_SLOTS;
    while s < want {
        s *= 2;
    }
    s
}

/// Words of everything but the cache: tour and positions, neighbour lists, visited bits, the
/// saved tour and the active-end bits of the perturbation phase.
const fn fixed_words(n_segments: usize) -> usize {
    let e = n_ends(n_segments);
    3 * e + NEIGH_WORDS * e + n_segments.div_ceil(32) + e.div_ceil(32)
}

/// Number of `u32` words of scratch [`order_segments`] should get for `n_segments` segments:
/// about `7 (2 n + 1)` words plus a cost cache of 2 words per slot, the power of two at or above
/// `2 (2 n + 1)` slots (500 segments: 43.6 KiB; 1668: 155.9 KiB; 4000: 348.2 KiB).
pub const fn order_scratch_words(n_segments: usize) -> usize {
    fixed_words(n_segments) + 2 * cache_slots(n_segments)
}

/// Slots of the cost cache for `n_segments` segments in `rest_words` words of two-word slots
/// (the *nominal* words, see [`costs::Costs`]): the largest power of two of slots that fits,
/// from [`MIN_CACHE_SLOTS`] up to [`CACHE_GROWTH`] times the recommended count; 0 if fewer than
/// [`MIN_CACHE_SLOTS`] fit.
pub(crate) const fn cache_slots_for(n_segments: usize, rest_words: usize) -> usize {
    if rest_words < 2 * MIN_CACHE_SLOTS {
        return 0;
    }
    let mut slots = MIN_CACHE_SLOTS;
    while slots * 4 <= rest_words && slots < CACHE_GROWTH * cache_slots(n_segments) {
        slots *= 2;
    }
    slots
}

/// Bits of a cache key for `e` ends: those of the largest key, `lo * e + hi + 1 = e (e - 1)`
/// (`lo = e - 2`, `hi = e - 1`; at most 32 bits, [`MAX_ORDER_SEGMENTS`]).
pub(crate) const fn key_bits(e: usize) -> u32 {
    let largest = (e as u64) * (e as u64).saturating_sub(1);
    let bits = u64::BITS - largest.leading_zeros();
    if bits == 0 {
        1
    } else {
        bits
    }
}

/// `u32` words the compact cache of `slots` slots takes for `e` ends: a value word a slot, then
/// the keys ([`key_bits`] a slot, in whole words, and a word of padding).
pub(crate) const fn cache_words(slots: usize, e: usize) -> usize {
    slots + (slots * key_bits(e) as usize).div_ceil(32) + 1
}

/// `u32` words an order of up to `max_segments` segments takes of a scratch whose *nominal*
/// length is `nominal_words` (the cache's slot count is that scratch's, [`cache_slots_for`];
/// the slots are stored compact, [`cache_words`]): the most over every segment count (a
/// smaller order leaves more words to the cache, up to [`CACHE_GROWTH`] times its recommended
/// count), so that no order within the nominal scratch runs short. A workspace's scratch is
/// this ([`crate::workspace::WorkspaceLayout::scratch_words`]); 0 where the nominal scratch
/// holds no order.
pub const fn order_scratch_words_within(max_segments: usize, nominal_words: usize) -> usize {
    most_order_words(max_segments, nominal_words, false)
}

/// [`order_scratch_words_within`] with each order's nominal cost cache emulated in half its
/// slots (`costs.rs`, `Costs`: a table smaller than its slot count), or compact where the
/// emulation is not offered: a lean scratch's words for the orders
/// ([`crate::workspace::WorkspaceLayout::with_lean_scratch`]). An order whose keys outgrow the
/// emulated slots fails with the capacity error of [`Buffer::Scratch`], never another order.
pub const fn order_scratch_words_lean(max_segments: usize, nominal_words: usize) -> usize {
    most_order_words(max_segments, nominal_words, true)
}

/// The most words an order of up to `max_segments` segments takes of a scratch of nominal
/// length `nominal_words`, over every segment count: its fixed words and its cost cache,
/// compact, or (`lean`) emulated in half its slots where the emulation is offered.
const fn most_order_words(max_segments: usize, nominal_words: usize, lean: bool) -> usize {
    let mut most = 0;
    let mut n = 1;
    while n <= max_segments {
        let fixed = fixed_words(n);
        if fixed > nominal_words {
            break;
        }
        let slots = cache_slots_for(n, nominal_words - fixed);
        if slots == 0 {
            break;
        }
        let e = n_ends(n);
        let emulated = if lean && slots / 2 >= MIN_CACHE_SLOTS {
            costs::sparse_cache_words(slots / 2, e)
        } else {
            None
        };
        let cache = match emulated {
            Some(words) => words,
            None => cache_words(slots, e),
        };
        if fixed + cache > most {
            most = fixed + cache;
        }
        n += 1;
    }
    most
}

/// Fewest `u32` words [`order_segments`] accepts: a 64-slot cache. Between this and
/// [`order_scratch_words`] the cache takes what is left (the largest power of two of slots that
/// fits): a smaller cache only means more repeated `link_cost` calls. More scratch than
/// [`order_scratch_words`] grows the cache up to [`CACHE_GROWTH`] times its recommended size
/// (the cell tour prices many corner pairs).
pub const fn order_min_scratch_words(n_segments: usize) -> usize {
    fixed_words(n_segments) + 2 * MIN_CACHE_SLOTS
}

/// Computes the visiting order of `segs` from `start` into `out[..segs.len()]`.
///
/// `link_cost(p, q)` is the length of the auxiliary segment from `p` to `q` (maybe expensive, a
/// routed path; at least the Euclidean distance, which bounds every move). Returns the total
/// auxiliary length (start -> first entry, plus every exit -> next entry).
pub fn order_segments<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    out: &mut [Visit],
) -> Result<f32, CapacityError> {
    order_impl(segs, start, link_cost, scratch, 0, out, Mode::Build)
}

/// [`order_segments`] without the iterated local search phases (the constructions and the
/// descent only): a cheaper order, for comparing orientations.
pub fn order_segments_quick<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    out: &mut [Visit],
) -> Result<f32, CapacityError> {
    order_impl(segs, start, link_cost, scratch, 0, out, Mode::BuildQuick)
}

/// Improves the order given in `visits[..segs.len()]` (every segment exactly once) by the same
/// local search as [`order_segments`], in place; for an order built elsewhere (e.g. items
/// inserted into an existing tour). Returns the total auxiliary length. If `visits` is not a
/// permutation of the segments, it is ignored and the order is built as by [`order_segments`].
pub fn improve_order<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    visits: &mut [Visit],
) -> Result<f32, CapacityError> {
    order_impl(segs, start, link_cost, scratch, 0, visits, Mode::Improve)
}

/// [`order_segments`] (and its quick form, or [`improve_order`] in `out`, as `mode` says) in a
/// scratch whose cache is sized as in one of `nominal_words` words (at least `scratch.len()`;
/// a workspace's [`crate::workspace::WorkspaceLayout::scratch_nominal_words`]): the order is the
/// one that scratch would give, in fewer words (`costs.rs`, `Costs`: compact slots).
pub(crate) fn order_in<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    nominal_words: usize,
    out: &mut [Visit],
    mode: Mode,
) -> Result<f32, CapacityError> {
    let extra = nominal_words.saturating_sub(scratch.len());
    order_impl(segs, start, link_cost, scratch, extra, out, mode)
}

/// What [`order_impl`] does: build an order (with or without the iterated local searches), or
/// improve the one given.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    Build,
    BuildQuick,
    Improve,
}

fn order_impl<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    nominal_extra: usize,
    out: &mut [Visit],
    mode: Mode,
) -> Result<f32, CapacityError> {
    let thorough = mode != Mode::BuildQuick;
    let n = segs.len();
    CapacityError::check(Buffer::OrderSegments, n, MAX_ORDER_SEGMENTS)?;
    CapacityError::check(Buffer::Visits, n, out.len())?;
    let scratch_len = scratch.len();
    let e = n_ends(n);
    // the nominal scratch holds the smallest cache of two-word slots, the scratch itself the
    // fixed words and that cache compact
    CapacityError::check(Buffer::Scratch, order_min_scratch_words(n), scratch_len + nominal_extra)?;
    let least = fixed_words(n) + cache_words(MIN_CACHE_SLOTS, e);
    CapacityError::check(Buffer::Scratch, least, scratch_len)?;
    if n == 0 {
        return Ok(0.0);
    }
    let (tp, rest) = scratch.split_at_mut(2 * e);
    let (neigh, rest) = rest.split_at_mut(NEIGH_WORDS * e);
    let (visited, rest) = rest.split_at_mut(n.div_ceil(32));
    let (saved, rest) = rest.split_at_mut(e);
    let (active, rest) = rest.split_at_mut(e.div_ceil(32));
    let ends = Ends { segs, start, e };
    let fixed = scratch_len - rest.len();
    let short = |cache: usize| CapacityError {
        buffer: Buffer::Scratch,
        needed: fixed + cache,
        capacity: scratch_len,
    };
    // (the emulated table only where the compact one does not fit: a lean scratch, as a
    // workspace's scratch holds every order of its item slots compact)
    let mut ctx = Costs::new(ends, link_cost, rest, nominal_extra, usize::MAX).map_err(short)?;
    ctx.moves_left = (MOVES_PER_SEGMENT * n as u64 + 1000).min(u64::from(u32::MAX)) as u32;

    let initial = mode == Mode::Improve && {
        // A valid permutation? (visited bits as the check marks)
        visited.fill(0);
        out[..n].iter().all(|v| {
            let s = v.segment as usize;
            let fresh = s < n && (visited[s / 32] >> (s % 32)) & 1 == 0;
            if fresh {
                visited[s / 32] |= 1 << (s % 32);
            }
            fresh
        })
    };
    // Beam order (its sort buffer in `pos`) and cell snake (its scratch where the neighbour
    // lists go next): the cheaper one into `saved`.
    let mut constructed = f64::MAX;
    if !initial {
        // the tour words are free until the neighbour search: the cell tour's DP back-pointers
        let (back, pos) = tp.split_at_mut(e);
        let beam = BeamOrder::new(&ends, pos);
        let (cells, seq) = CellOrder::new(&ends, pos, beam.dir, neigh);
        constructed = cells.order(&mut ctx, seq, visited, saved, back, thorough);
        let mut beam_cost = 0.0f64;
        beam.walk(&ends, pos, |prev, entry, _| beam_cost += ctx.c(prev, entry));
        if beam_cost < constructed {
            constructed = beam_cost;
            saved[0] = ends.start_id();
            beam.walk(&ends, pos, |_, entry, k| {
                saved[2 * k + 1] = entry;
                saved[2 * k + 2] = entry ^ 1;
            });
        }
    }
    // The grid of the neighbour search lives in the tour and position words until then.
    let neigh: &mut [u16] = bytemuck::cast_slice_mut(neigh);
    build_neighbours(&ends, tp, neigh);
    let neigh = Neighbours { ids: neigh };
    let (tour, pos) = tp.split_at_mut(e);
    if initial {
        tour[0] = ends.start_id();
        for (k, v) in out[..n].iter().enumerate() {
            let entry = 2 * v.segment + u32::from(v.reversed());
            tour[2 * k + 1] = entry;
            tour[2 * k + 2] = entry ^ 1;
        }
    } else {
        // greedy (into `tour`) against the better construction
        let greedy_cost = greedy(&mut ctx, &neigh, visited, tour);
        if constructed < f64::from(greedy_cost) {
            tour.copy_from_slice(saved);
        }
    }
    for (i, &id) in tour.iter().enumerate() {
        pos[id as usize] = i as u32;
    }

    let mut ls = Tour { t: tour, pos };
    let mut act = Active { bits: active, cursor: 0 };
    for _ in 0..MAX_PASSES {
        let mut improved = two_opt_pass(&mut ctx, &mut ls, &neigh, &mut act);
        improved |= or_opt_pass(&mut ctx, &mut ls, &neigh, &mut act);
        improved |= flip_pass(&mut ctx, &mut ls, &mut act);
        if !improved {
            break;
        }
    }
    if thorough {
        perturb(&mut ctx, &mut ls, &neigh, &mut act, saved);
    }

    let total = tour_cost(&mut ctx, ls.t);
    // an emulated cache that ran out of slots: not the nominal table's order
    if let Some(cache) = ctx.short_of() {
        return Err(short(cache));
    }
    for (k, v) in out[..n].iter_mut().enumerate() {
        let entry = ls.t[2 * k + 1];
        *v = Visit::new(entry / 2, (entry & 1) == 1);
    }
    Ok(total)
}
