//! Visiting order of the main segments (paper, section 2.2, graph (14)-(16)).
//!
//! Each main segment has two ends `a` and `b`; the path enters a segment at one end and leaves at
//! the other ("after a node is reached it is mandatory to visit the second node of the
//! segment"). The path is open: it starts at a given point and does not return. The order
//! minimises the total length of the auxiliary segments (start -> first entry, then each exit ->
//! next entry), measured by a caller cost `link_cost(p, q)` (in the planner: the routed length,
//! expensive).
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
//!    requested at most once while the table has room.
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

use core::fmt;

use crate::geometry::Point;

/// The two ends of a main segment and the index of its main line in the beam.
#[derive(Clone, Copy, Debug)]
pub struct SegmentEnds {
    /// First end.
    pub a: Point,
    /// Second end.
    pub b: Point,
    /// Index of its main line in the beam.
    pub line: u32,
}

/// One step of the visiting order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Visit {
    /// Index of the segment in the input slice.
    pub segment: u32,
    /// `true`: driven `b -> a`.
    pub reversed: bool,
}

/// Why no order was produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderError {
    /// The scratch is shorter than [`order_scratch_words`].
    ScratchTooSmall,
    /// `out` holds fewer visits than there are segments.
    OutputTooSmall,
    /// More than [`MAX_ORDER_SEGMENTS`] segments.
    TooManySegments,
}

impl fmt::Display for OrderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            OrderError::ScratchTooSmall => "order scratch too small",
            OrderError::OutputTooSmall => "order output shorter than the segment list",
            OrderError::TooManySegments => "too many segments to order",
        })
    }
}

/// Most segments [`order_segments`] accepts (end-pair keys must fit in a `u32`).
pub const MAX_ORDER_SEGMENTS: usize = 32_000;
/// Length of each end's neighbour list.
pub const NEIGHBOURS: usize = 8;
/// Most local-search passes.
pub const MAX_PASSES: usize = 50;
/// Cost given to a pair whose `link_cost` is not finite.
pub const UNREACHABLE_COST: f32 = 1.0e6;
/// Local search: at most this many applied moves per segment (plus 1000).
const MOVES_PER_SEGMENT: u64 = 64;
/// Cache probe length before an entry is evicted.
const MAX_PROBE: usize = 16;
/// Smallest gain (px) a move must bring.
const EPS: f32 = 1.0e-3;
const EPS64: f64 = EPS as f64;
const NONE: u32 = u32::MAX;

const fn n_ends(n_segments: usize) -> usize {
    2 * n_segments + 1
}

/// `u32` words of the neighbour lists of one end (two `u16` ids a word).
const NEIGH_WORDS: usize = NEIGHBOURS / 2;
/// Most cache slots taken, in multiples of the recommended count, when the scratch has room.
pub const CACHE_GROWTH: usize = 8;
/// Fewest cache slots accepted.
const MIN_CACHE_SLOTS: usize = 64;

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
/// `link_cost(p, q)` is the exact length of the auxiliary segment from `p` to `q` (expensive: a
/// routed path; at least the Euclidean distance). Returns the total auxiliary length (start ->
/// first entry, plus every exit -> next entry).
pub fn order_segments<F: FnMut(Point, Point) -> f32>(
    segs: &[SegmentEnds],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    out: &mut [Visit],
) -> Result<f32, OrderError> {
    order_impl(segs, start, link_cost, scratch, out, Mode::Build)
}

/// [`order_segments`] without the iterated local search phases (the constructions and the
/// descent only): a cheaper order, for comparing orientations.
pub fn order_segments_quick<F: FnMut(Point, Point) -> f32>(
    segs: &[SegmentEnds],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    out: &mut [Visit],
) -> Result<f32, OrderError> {
    order_impl(segs, start, link_cost, scratch, out, Mode::BuildQuick)
}

/// Improves the order given in `visits[..segs.len()]` (every segment exactly once) by the same
/// local search as [`order_segments`], in place; for an order built elsewhere (e.g. items
/// inserted into an existing tour). Returns the total auxiliary length. If `visits` is not a
/// permutation of the segments, it is ignored and the order is built as by [`order_segments`].
pub fn improve_order<F: FnMut(Point, Point) -> f32>(
    segs: &[SegmentEnds],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    visits: &mut [Visit],
) -> Result<f32, OrderError> {
    order_impl(segs, start, link_cost, scratch, visits, Mode::Improve)
}

/// What [`order_impl`] does: build an order (with or without the iterated local searches), or
/// improve the one given.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Build,
    BuildQuick,
    Improve,
}

fn order_impl<F: FnMut(Point, Point) -> f32>(
    segs: &[SegmentEnds],
    start: Point,
    link_cost: &mut F,
    scratch: &mut [u32],
    out: &mut [Visit],
    mode: Mode,
) -> Result<f32, OrderError> {
    let thorough = mode != Mode::BuildQuick;
    let n = segs.len();
    if n > MAX_ORDER_SEGMENTS {
        return Err(OrderError::TooManySegments);
    }
    if out.len() < n {
        return Err(OrderError::OutputTooSmall);
    }
    if scratch.len() < order_min_scratch_words(n) {
        return Err(OrderError::ScratchTooSmall);
    }
    if n == 0 {
        return Ok(0.0);
    }
    let e = n_ends(n);
    let (tp, rest) = scratch.split_at_mut(2 * e);
    let (neigh, rest) = rest.split_at_mut(NEIGH_WORDS * e);
    let (visited, rest) = rest.split_at_mut(n.div_ceil(32));
    let (saved, rest) = rest.split_at_mut(e);
    let (active, rest) = rest.split_at_mut(e.div_ceil(32));
    let mut slots = MIN_CACHE_SLOTS;
    while slots * 4 <= rest.len() && slots < CACHE_GROWTH * cache_slots(n) {
        slots *= 2;
    }
    let cache = &mut rest[..2 * slots];

    let ends = Ends { segs, start, e };
    cache.fill(0);
    let moves = (MOVES_PER_SEGMENT * n as u64 + 1000).min(u64::from(u32::MAX)) as u32;
    let mut ctx = Costs { ends, link: link_cost, cache, calls: 0, moves_left: moves };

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
        let pos = &mut tp[e..];
        let beam = BeamOrder::new(&ends, pos);
        let (cells, seq) = CellOrder::new(&ends, pos, beam.dir, neigh);
        constructed = cells.order(&mut ctx, seq, visited, saved, thorough);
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
    build_neighbours(&ends, tp, neigh);
    let neigh = Neighbours { w: neigh };
    let (tour, pos) = tp.split_at_mut(e);
    if initial {
        tour[0] = ends.start_id();
        for (k, v) in out[..n].iter().enumerate() {
            let entry = 2 * v.segment + u32::from(v.reversed);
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

    for (k, v) in out[..n].iter_mut().enumerate() {
        let entry = ls.t[2 * k + 1];
        *v = Visit { segment: entry / 2, reversed: (entry & 1) == 1 };
    }
    Ok(tour_cost(&mut ctx, ls.t))
}

/// End points by id and their Euclidean distances.
#[derive(Clone, Copy)]
struct Ends<'s> {
    segs: &'s [SegmentEnds],
    start: Point,
    /// Number of ends, the start included (`2 n + 1`).
    e: usize,
}

impl Ends<'_> {
    #[inline]
    fn pt(&self, id: u32) -> Point {
        let id = id as usize;
        if id + 1 == self.e {
            self.start
        } else if (id & 1) == 0 {
            self.segs[id / 2].a
        } else {
            self.segs[id / 2].b
        }
    }

    /// Euclidean lower bound of the link cost.
    #[inline]
    fn lb(&self, i: u32, j: u32) -> f32 {
        libm::sqrtf(self.pt(i).dist2(self.pt(j)))
    }

    fn start_id(&self) -> u32 {
        (self.e - 1) as u32
    }
}

/// Exact-cost cache over the caller's cost function.
struct Costs<'s, F> {
    ends: Ends<'s>,
    link: &'s mut F,
    /// `2 * slots` words: key (`lo * e + hi + 1`, 0 = empty), value (`f32` bits).
    cache: &'s mut [u32],
    /// Calls of `link`.
    calls: u32,
    /// Local-search moves still allowed (a hard bound on the work, whatever the costs).
    moves_left: u32,
}

impl<F: FnMut(Point, Point) -> f32> Costs<'_, F> {
    #[inline]
    fn lb(&self, i: u32, j: u32) -> f32 {
        self.ends.lb(i, j)
    }

    /// Exact cost in `f64`, so gains of a few costs are computed without rounding and an
    /// accepted move always lowers the total.
    #[inline]
    fn c(&mut self, i: u32, j: u32) -> f64 {
        f64::from(self.cost(i, j))
    }

    /// Takes one move from the budget; `false` when it is spent.
    fn spend(&mut self) -> bool {
        if self.moves_left == 0 {
            return false;
        }
        self.moves_left -= 1;
        true
    }

    /// Exact (cached) cost of the link between ends `i` and `j`.
    fn cost(&mut self, i: u32, j: u32) -> f32 {
        if i == j {
            return 0.0;
        }
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        let key = lo * self.ends.e as u32 + hi + 1;
        let slots = self.cache.len() / 2;
        let mask = slots - 1;
        let home = (key.wrapping_mul(0x9E37_79B1) >> 7) as usize & mask;
        let mut free = None;
        for k in 0..MAX_PROBE.min(slots) {
            let s = (home + k) & mask;
            let stored = self.cache[2 * s];
            if stored == key {
                return f32::from_bits(self.cache[2 * s + 1]);
            }
            if stored == 0 {
                free = Some(s);
                break;
            }
        }
        let mut v = (self.link)(self.ends.pt(lo), self.ends.pt(hi));
        self.calls = self.calls.wrapping_add(1);
        if !v.is_finite() {
            v = UNREACHABLE_COST;
        }
        // A full probe run evicts the home slot (the cache stays correct, only slower).
        let s = free.unwrap_or(home);
        self.cache[2 * s] = key;
        self.cache[2 * s + 1] = v.to_bits();
        v
    }
}

/// Total exact cost of a tour (`t[0]` is the start, then entry/exit pairs).
fn tour_cost<F: FnMut(Point, Point) -> f32>(ctx: &mut Costs<F>, t: &[u32]) -> f32 {
    let mut total = 0.0f64;
    for k in 0..(t.len() - 1) / 2 {
        total += f64::from(ctx.cost(t[2 * k], t[2 * k + 1]));
    }
    total as f32
}

/// Neighbour lists: the [`NEIGHBOURS`] nearest ends of every end (itself and its segment mate
/// excluded), nearest first, packed as [`Neighbours`]; found through a uniform grid of about
/// `e / 2` cells built in `buf` (at least `2 e` words).
fn build_neighbours(ends: &Ends, buf: &mut [u32], neigh: &mut [u32]) {
    let e = ends.e;
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for id in 0..e as u32 {
        let p = ends.pt(id);
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let mut g = 1usize;
    while 2 * g * g < e {
        g += 1;
    }
    while g > 1 && g * g + 1 > e {
        g -= 1; // the grid and the sorted ids must fit in `buf` (2 e words)
    }
    let cw = ((x1 - x0) / g as f32).max(1e-3);
    let ch = ((y1 - y0) / g as f32).max(1e-3);
    let cell_of = |p: Point| {
        let cx = (((p.x - x0) / cw).max(0.0) as usize).min(g - 1);
        let cy = (((p.y - y0) / ch).max(0.0) as usize).min(g - 1);
        (cx, cy)
    };
    // Counting sort of the ends by cell: `start[c]..start[c + 1]` index `items`
    // (g * g + 1 + e <= 2 e words).
    let (start, items) = buf.split_at_mut(g * g + 1);
    let items = &mut items[..e];
    start.fill(0);
    for id in 0..e as u32 {
        let (cx, cy) = cell_of(ends.pt(id));
        start[cy * g + cx + 1] += 1;
    }
    for c in 0..g * g {
        start[c + 1] += start[c];
    }
    for id in 0..e as u32 {
        let (cx, cy) = cell_of(ends.pt(id));
        let c = cy * g + cx;
        items[start[c] as usize] = id; // start[c]: next free slot of cell c in this pass
        start[c] += 1;
    }
    for c in (1..=g * g).rev() {
        start[c] = start[c - 1];
    }
    start[0] = 0;
    let cell_min = cw.min(ch);
    for q in 0..e as u32 {
        let pq = ends.pt(q);
        let mate = if q == ends.start_id() { NONE } else { q ^ 1 };
        let mut best = [(f32::MAX, NONE); NEIGHBOURS];
        let mut count = 0;
        let (qx, qy) = cell_of(pq);
        let mut r = 0usize;
        loop {
            let (ylo, yhi) = (qy.saturating_sub(r), (qy + r).min(g - 1));
            let (xlo, xhi) = (qx.saturating_sub(r), (qx + r).min(g - 1));
            for cy in ylo..=yhi {
                // Ring cells only: whole edge rows, else the two edge columns (when in the grid).
                let edge_row = cy + r == qy || cy == qy + r;
                let (left, right) = (qx.checked_sub(r), (qx + r < g).then_some(qx + r));
                let mut visit = |cx: usize| {
                    let c = cy * g + cx;
                    for &id in &items[start[c] as usize..start[c + 1] as usize] {
                        if id == q || id == mate {
                            continue;
                        }
                        let d = pq.dist2(ends.pt(id));
                        if count < NEIGHBOURS {
                            best[count] = (d, id);
                            count += 1;
                        } else if d < best[NEIGHBOURS - 1].0 {
                            best[NEIGHBOURS - 1] = (d, id);
                        } else {
                            continue;
                        }
                        let mut k = count - 1;
                        while k > 0 && best[k].0 < best[k - 1].0 {
                            best.swap(k, k - 1);
                            k -= 1;
                        }
                    }
                };
                if edge_row {
                    (xlo..=xhi).for_each(&mut visit);
                } else {
                    if let Some(l) = left {
                        visit(l);
                    }
                    if let Some(rc) = right.filter(|&rc| Some(rc) != left) {
                        visit(rc);
                    }
                }
            }
            let reach = r as f32 * cell_min;
            if (count == NEIGHBOURS && best[NEIGHBOURS - 1].0 <= reach * reach) || r >= g {
                break;
            }
            r += 1;
        }
        let row = &mut neigh[q as usize * NEIGH_WORDS..(q as usize + 1) * NEIGH_WORDS];
        for (k, slot) in row.iter_mut().enumerate() {
            *slot = (best[2 * k].1 & 0xFFFF) | ((best[2 * k + 1].1 & 0xFFFF) << 16);
        }
    }
}

/// Neighbour lists packed two `u16` end ids a word (`0xFFFF`: none).
struct Neighbours<'s> {
    w: &'s [u32],
}

impl Neighbours<'_> {
    /// The neighbours of end `q`, nearest first.
    #[inline]
    fn of(&self, q: u32) -> impl Iterator<Item = u32> + '_ {
        let row = &self.w[q as usize * NEIGH_WORDS..(q as usize + 1) * NEIGH_WORDS];
        row.iter().flat_map(|&w| [w & 0xFFFF, w >> 16]).take_while(|&id| id != 0xFFFF)
    }
}

/// The beam-order construction: segments sorted by line, then along the beam direction (the
/// sorted indices live in a caller buffer), and the sweep (first or last line first) with the
/// smaller Euclidean length.
struct BeamOrder {
    dir: Point,
    descending: bool,
}

impl BeamOrder {
    /// Sorts the segments into `buf[..n]` and picks the sweep.
    fn new(ends: &Ends, buf: &mut [u32]) -> Self {
        let segs = ends.segs;
        let n = segs.len();
        // Beam direction: the segments' directions, made to agree with the first one.
        let mut dir = Point::new(0.0, 0.0);
        for s in segs {
            let d = s.b.sub(s.a);
            dir = if d.dot(dir) < 0.0 { dir.sub(d) } else { dir.add(d) };
        }
        if dir.dot(dir) <= 0.0 {
            dir = Point::new(1.0, 0.0);
        }
        let proj = |i: u32| {
            let s = &segs[i as usize];
            s.a.add(s.b).scale(0.5).dot(dir)
        };
        let order = &mut buf[..n];
        for (i, o) in order.iter_mut().enumerate() {
            *o = i as u32;
        }
        order.sort_unstable_by(|&i, &j| {
            let (li, lj) = (segs[i as usize].line, segs[j as usize].line);
            li.cmp(&lj).then(proj(i).total_cmp(&proj(j))).then(i.cmp(&j))
        });
        let mut best = (f32::MAX, false);
        for descending in [false, true] {
            let mut len = 0.0f32;
            Self { dir, descending }.walk(ends, buf, |p, q, _| len += ends.lb(p, q));
            if len < best.0 {
                best = (len, descending);
            }
        }
        Self { dir, descending: best.1 }
    }

    /// Walks the lines of `buf[..n]` in sweep order, each in the direction whose first entry is
    /// nearer the current position; calls `visit(previous exit, entry, k)` for the k-th visit.
    fn walk(&self, ends: &Ends, buf: &[u32], mut visit: impl FnMut(u32, u32, usize)) {
        let segs = ends.segs;
        let n = segs.len();
        let order = &buf[..n];
        let dir = self.dir;
        let mut cur = ends.start_id();
        let mut k = 0usize;
        // Line groups: `[lo, hi)` runs of equal `line`, taken from either end.
        let line = |k: usize| segs[order[k] as usize].line;
        let mut done = 0usize;
        while done < n {
            let (lo, hi) = if self.descending {
                let hi = n - done;
                let mut lo = hi - 1;
                while lo > 0 && line(lo - 1) == line(hi - 1) {
                    lo -= 1;
                }
                (lo, hi)
            } else {
                let lo = done;
                let mut hi = lo + 1;
                while hi < n && line(hi) == line(lo) {
                    hi += 1;
                }
                (lo, hi)
            };
            done += hi - lo;
            // Entry of a segment driven along +dir is its end with the smaller projection.
            let entry = |i: u32, forward: bool| {
                let s = &segs[i as usize];
                let a_first = s.a.dot(dir) <= s.b.dot(dir);
                if a_first == forward {
                    2 * i
                } else {
                    2 * i + 1
                }
            };
            let pc = ends.pt(cur);
            let forward = pc.dist2(ends.pt(entry(order[lo], true)))
                <= pc.dist2(ends.pt(entry(order[hi - 1], false)));
            for step in 0..hi - lo {
                let i = if forward { order[lo + step] } else { order[hi - 1 - step] };
                let en = entry(i, forward);
                visit(cur, en, k);
                cur = en ^ 1;
                k += 1;
            }
        }
    }
}

/// Improvement passes of the cell tour (each: reversals, moves of single cells, then the
/// corner DP).
const CELL_PASSES: usize = 8;
/// Perturbation rounds of the cell tour: this divided by the squared number of cells...
const CELL_WORK: usize = 5_000;
/// ... and at most this many, and this many per cell (a few cells have few rearrangements).
const CELL_MAX_ROUNDS: usize = 300;
const CELL_ROUNDS_PER_CELL: usize = 8;

/// The cell-snake construction (a boustrophedon over cells, as in BCDC, but on any beam).
/// Segments on neighbouring lines are chained when each overlaps (along the beam direction)
/// exactly one segment of the other line; a chain is a cell, driven as a snake from one of its
/// four corners (first or last segment, either end), which fixes its exit. The cells are
/// ordered as a small TSP: greedy by the nearest corner, then 2-opt with cell reversal, moves of
/// single cells to a better place and corner, an exact corner choice for the whole sequence
/// (dynamic programming over the four corners) and a bounded iterated local search. The beam order snakes whole lines, and so crosses every obstacle that
/// splits them; local moves of a few visits cannot turn that into a cell-by-cell order.
///
/// Scratch (`8 n` words, used before the neighbour lists exist): the links (`2 n`: next
/// segment of the cell, then previous), the cells (`head | tail << 16`), their exits (4 per
/// cell) and the sequence (`cell | corner << 16 | dp back-pointers << 18`).
struct CellOrder<'s> {
    links: &'s [u32],
    cells: &'s [u32],
    exits: &'s [u32],
}

impl<'s> CellOrder<'s> {
    /// Builds the cells of the line-sorted `sorted[..n]` (see [`BeamOrder`]) in `scratch`;
    /// returns them and the sequence buffer.
    fn new(
        ends: &Ends,
        sorted: &[u32],
        dir: Point,
        scratch: &'s mut [u32],
    ) -> (Self, &'s mut [u32]) {
        let segs = ends.segs;
        let n = segs.len();
        let (links, rest) = scratch.split_at_mut(2 * n);
        links.fill(NONE);
        let span = |i: u32| {
            let s = &segs[i as usize];
            let (p, q) = (s.a.dot(dir), s.b.dot(dir));
            if p <= q {
                (p, q)
            } else {
                (q, p)
            }
        };
        let overlaps = |i: u32, j: u32| {
            let ((a0, a1), (b0, b1)) = (span(i), span(j));
            a1.min(b1) > a0.max(b0)
        };
        let line = |k: usize| segs[sorted[k] as usize].line;
        // the only overlapping segment of `i` among `group`, if exactly one
        let only = |i: u32, group: &[u32]| {
            let mut found = NONE;
            for &j in group {
                if overlaps(i, j) {
                    if found != NONE {
                        return NONE;
                    }
                    found = j;
                }
            }
            found
        };
        let mut lo = 0usize;
        while lo < n {
            let mut hi = lo + 1;
            while hi < n && line(hi) == line(lo) {
                hi += 1;
            }
            let mut next = hi;
            while next < n && line(next) == line(hi) {
                next += 1;
            }
            if hi < n && line(hi) == line(lo) + 1 {
                let (g1, g2) = (&sorted[lo..hi], &sorted[hi..next]);
                for &i in g1 {
                    let j = only(i, g2);
                    if j != NONE && only(j, g1) == i {
                        links[i as usize] = j;
                        links[n + j as usize] = i;
                    }
                }
            }
            lo = hi;
        }
        let (cells, rest) = rest.split_at_mut(n);
        let mut c = 0usize;
        for s in 0..n {
            if links[n + s] == NONE {
                let mut t = s;
                while links[t] != NONE {
                    t = links[t] as usize;
                }
                cells[c] = s as u32 | (t as u32) << 16;
                c += 1;
            }
        }
        let (exits, seq) = rest.split_at_mut(4 * c);
        let links = &*links;
        let mut this = Self { links, cells: &cells[..c], exits: &[] };
        for (k, x) in exits.iter_mut().enumerate() {
            let mut last = 0;
            this.drive(ends, k / 4, (k % 4) as u32, |id| last = id);
            *x = last ^ 1;
        }
        this.exits = exits;
        (this, &mut seq[..c])
    }

    /// Entry end of cell `c` at corner `o` (0, 1: first segment's `a`, `b`; 2, 3: last's).
    fn entry(&self, c: usize, o: u32) -> u32 {
        let cell = self.cells[c];
        let seg = if o < 2 { cell & 0xFFFF } else { cell >> 16 };
        2 * seg + (o & 1)
    }

    fn exit(&self, c: usize, o: u32) -> u32 {
        self.exits[4 * c + o as usize]
    }

    /// Calls `visit(entry)` for each segment of cell `c` from corner `o`: each next segment
    /// entered at its end nearer the current exit.
    fn drive(&self, ends: &Ends, c: usize, o: u32, mut visit: impl FnMut(u32)) {
        let n = ends.segs.len();
        let mut entry = self.entry(c, o);
        loop {
            visit(entry);
            let seg = (entry / 2) as usize;
            let next = if o < 2 { self.links[seg] } else { self.links[n + seg] };
            if next == NONE {
                return;
            }
            let p = ends.pt(entry ^ 1);
            let (ea, eb) = (2 * next, 2 * next + 1);
            entry = if p.dist2(ends.pt(ea)) <= p.dist2(ends.pt(eb)) { ea } else { eb };
        }
    }

    /// Orders the cells into `seq` (greedy, then improved) and writes the visit sequence into
    /// `tour`; returns its exact cost. `visited` holds at least one bit per cell; `tour` (at
    /// least `2 n + 1` words) is also the search's scratch.
    fn order<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
        visited: &mut [u32],
        tour: &mut [u32],
        thorough: bool,
    ) -> f64 {
        let ends = ctx.ends;
        let nc = self.cells.len();
        visited.fill(0);
        let mut cur = ends.start_id();
        for slot in seq.iter_mut() {
            let pc = ends.pt(cur);
            let mut best = (f32::MAX, 0usize, 0u32);
            for c in 0..nc {
                if (visited[c / 32] >> (c % 32)) & 1 == 1 {
                    continue;
                }
                for o in 0..4 {
                    let d = pc.dist2(ends.pt(self.entry(c, o)));
                    if d < best.0 {
                        best = (d, c, o);
                    }
                }
            }
            let (_, c, o) = best;
            visited[c / 32] |= 1 << (c % 32);
            *slot = c as u32 | o << 16;
            cur = self.exit(c, o);
        }
        {
            let (backup, linkc) = tour.split_at_mut(nc);
            let linkc = &mut linkc[..nc];
            self.descend(ctx, seq, linkc);
            if thorough {
                self.perturb(ctx, seq, backup, linkc);
            }
        }
        tour[0] = ends.start_id();
        let mut k = 0usize;
        for &v in seq.iter() {
            self.drive(&ends, cell_of(v), corner_of(v), |entry| {
                tour[2 * k + 1] = entry;
                tour[2 * k + 2] = entry ^ 1;
                k += 1;
            });
        }
        f64::from(tour_cost(ctx, tour))
    }

    /// Exit before position `j` of `seq` (the start for `j = 0`).
    fn exit_before(
        &self,
        ctx: &Costs<impl FnMut(Point, Point) -> f32>,
        seq: &[u32],
        j: usize,
    ) -> u32 {
        if j == 0 {
            ctx.ends.start_id()
        } else {
            self.exit(cell_of(seq[j - 1]), corner_of(seq[j - 1]))
        }
    }

    /// Entry at position `j` of `seq` (`None` past the end).
    fn entry_at(&self, seq: &[u32], j: usize) -> Option<u32> {
        seq.get(j).map(|&v| self.entry(cell_of(v), corner_of(v)))
    }

    /// `linkc[j]`: exact cost of the link into the cell at position `j`; returns the total.
    fn refresh<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &[u32],
        linkc: &mut [u32],
    ) -> f64 {
        let mut total = 0.0f64;
        for (j, slot) in linkc[..seq.len()].iter_mut().enumerate() {
            let (p, e) = (self.exit_before(ctx, seq, j), self.entry_at(seq, j).unwrap_or(0));
            let c = ctx.cost(p, e);
            *slot = c.to_bits();
            total += f64::from(c);
        }
        total
    }

    /// Local search on the cell sequence until no move improves (at most [`CELL_PASSES`]).
    fn descend<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
        linkc: &mut [u32],
    ) -> f64 {
        let mut total = self.refresh(ctx, seq, linkc);
        for _ in 0..CELL_PASSES {
            let before = total;
            self.reverse_pass(ctx, seq, linkc);
            self.move_pass(ctx, seq, linkc);
            self.corner_dp(ctx, seq);
            total = self.refresh(ctx, seq, linkc);
            if total >= before - EPS64 {
                break;
            }
        }
        total
    }

    /// Iterated local search on the cell sequence: a double bridge (two neighbouring runs of
    /// cells swapped), then [`Self::descend`]; kept if the total fell, else undone (`backup`
    /// holds the sequence meanwhile). The number of rounds shrinks with the square of the
    /// number of cells, so the work stays bounded. Deterministic (xorshift, fixed seed).
    fn perturb<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
        backup: &mut [u32],
        linkc: &mut [u32],
    ) {
        let nc = seq.len();
        if nc < 3 {
            return;
        }
        let rounds = (CELL_WORK / (nc * nc)).min(CELL_MAX_ROUNDS).min(CELL_ROUNDS_PER_CELL * nc);
        let backup = &mut backup[..nc];
        let mut best = self.refresh(ctx, seq, linkc);
        let mut rng = XorShift(0x2545_F491_4F6C_DD1Du64 ^ nc as u64);
        let mut next = |m: usize| rng.below(m);
        for _ in 0..rounds {
            backup.copy_from_slice(seq);
            // runs [i, j) and [j, k) swapped
            let i = next(nc - 1);
            let j = i + 1 + next(nc - 1 - i);
            let k = j + 1 + next(nc - j);
            seq[i..k].rotate_left(j - i);
            let cost = self.descend(ctx, seq, linkc);
            if cost < best - EPS64 {
                best = cost;
            } else {
                seq.copy_from_slice(backup);
            }
        }
        self.refresh(ctx, seq, linkc);
    }

    /// The corner of cell `c` whose entry is the exit of corner `o` (the snake driven
    /// backwards), if there is one.
    fn reversed(&self, c: usize, o: u32) -> Option<u32> {
        let x = self.exit(c, o);
        (0..4).find(|&o2| self.entry(c, o2) == x)
    }

    /// 2-opt on the cell sequence: reverses runs of cells (each driven backwards) where that
    /// lowers the total (Euclidean bounds before exact costs); `linkc` as [`Self::refresh`]
    /// leaves it, kept up to date.
    fn reverse_pass<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
        linkc: &mut [u32],
    ) {
        let nc = seq.len();
        for i in 0..nc {
            let p = self.exit_before(ctx, seq, i);
            let ei = self.entry(cell_of(seq[i]), corner_of(seq[i]));
            let (pp, pei) = (ctx.ends.pt(p), ctx.ends.pt(ei));
            for j in i + 1..nc {
                let xj = self.exit(cell_of(seq[j]), corner_of(seq[j]));
                let nx = self.entry_at(seq, j + 1);
                // after the reversal: p -> exit of j (now its entry), entry of i (now its
                // exit) -> next
                let old = link_at(linkc, i) + nx.map_or(0.0, |_| link_at(linkc, j + 1));
                // the Euclidean bounds of `ctx.lb`, the second only if the first leaves room
                let lb1 = f64::from(libm::sqrtf(pp.dist2(ctx.ends.pt(xj))));
                if lb1 >= old - EPS64 {
                    continue;
                }
                let lb =
                    lb1 + nx.map_or(0.0, |q| f64::from(libm::sqrtf(pei.dist2(ctx.ends.pt(q)))));
                if lb >= old - EPS64 {
                    continue;
                }
                let new = ctx.c(p, xj) + nx.map_or(0.0, |q| ctx.c(ei, q));
                if new >= old - EPS64
                    || !seq[i..=j]
                        .iter()
                        .all(|&v| self.reversed(cell_of(v), corner_of(v)).is_some())
                {
                    continue;
                }
                seq[i..=j].reverse();
                for v in &mut seq[i..=j] {
                    let (c, o) = (cell_of(*v), corner_of(*v));
                    *v = c as u32 | self.reversed(c, o).unwrap_or(o) << 16;
                }
                self.refresh(ctx, seq, linkc);
                break;
            }
        }
    }

    /// Moves single cells to the place and corner that lowers the total most (Euclidean bounds
    /// before exact costs); `linkc` kept up to date.
    fn move_pass<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
        linkc: &mut [u32],
    ) {
        let nc = seq.len();
        for j in 0..nc {
            let c = cell_of(seq[j]);
            let p = self.exit_before(ctx, seq, j);
            let nx = self.entry_at(seq, j + 1);
            // saving of taking cell j out
            let gain = link_at(linkc, j) + nx.map_or(0.0, |q| link_at(linkc, j + 1) - ctx.c(p, q));
            let mut best: Option<(f64, usize, u32)> = None;
            // the cell's four corners, their ends and points looked up once
            let corners: [(u32, u32, Point, Point); 4] = core::array::from_fn(|o| {
                let (e2, x2) = (self.entry(c, o as u32), self.exit(c, o as u32));
                (e2, x2, ctx.ends.pt(e2), ctx.ends.pt(x2))
            });
            #[allow(clippy::needless_range_loop)] // g == nc is the append position
            for g in 0..=nc {
                if g == j || g == j + 1 {
                    continue;
                }
                let gp = self.exit_before(ctx, seq, g);
                let gn = self.entry_at(seq, g);
                let (pgp, pgn) = (ctx.ends.pt(gp), gn.map(|q| ctx.ends.pt(q)));
                let base = gn.map_or(0.0, |_| link_at(linkc, g));
                for (o2, &(e2, x2, pe2, px2)) in corners.iter().enumerate() {
                    let o2 = o2 as u32;
                    let bar = best.map_or(gain, |b| b.0);
                    // the Euclidean bounds of `ctx.lb`, the second only if the first leaves
                    // room (both are non-negative)
                    let lb1 = f64::from(libm::sqrtf(pgp.dist2(pe2)));
                    if lb1 - base >= bar - EPS64 {
                        continue;
                    }
                    let lb = lb1 + pgn.map_or(0.0, |q| f64::from(libm::sqrtf(px2.dist2(q))));
                    if lb - base >= bar - EPS64 {
                        continue;
                    }
                    let add = ctx.c(gp, e2) + gn.map_or(0.0, |q| ctx.c(x2, q)) - base;
                    if add < bar - EPS64 {
                        best = Some((add, g, o2));
                    }
                }
            }
            if let Some((_, g, o2)) = best {
                let v = c as u32 | o2 << 16;
                if g < j {
                    seq.copy_within(g..j, g + 1);
                    seq[g] = v;
                } else {
                    seq.copy_within(j + 1..g, j);
                    seq[g - 1] = v;
                }
                self.refresh(ctx, seq, linkc);
            }
        }
    }

    /// Exact corner choice for the cell sequence: dynamic programming over the four corners of
    /// each cell (a link is priced only when its Euclidean bound could beat the best so far).
    fn corner_dp<F: FnMut(Point, Point) -> f32>(&self, ctx: &mut Costs<F>, seq: &mut [u32]) {
        if seq.is_empty() {
            return;
        }
        let start = ctx.ends.start_id();
        let c0 = cell_of(seq[0]);
        let mut d = [0f64; 4];
        for (o, v) in d.iter_mut().enumerate() {
            *v = ctx.c(start, self.entry(c0, o as u32));
        }
        for j in 1..seq.len() {
            let (cp, c) = (cell_of(seq[j - 1]), cell_of(seq[j]));
            let mut nd = [f64::MAX; 4];
            let mut back = 0u32;
            for (o, slot) in nd.iter_mut().enumerate() {
                let e = self.entry(c, o as u32);
                for (op, &dp) in d.iter().enumerate() {
                    let x = self.exit(cp, op as u32);
                    if dp + f64::from(ctx.lb(x, e)) >= *slot {
                        continue;
                    }
                    let v = dp + ctx.c(x, e);
                    if v < *slot {
                        *slot = v;
                        back = (back & !(3 << (2 * o))) | (op as u32) << (2 * o);
                    }
                }
            }
            seq[j] = (seq[j] & 0x3_FFFF) | back << 18;
            d = nd;
        }
        let mut o = (0..4u32).fold(0u32, |b, o| if d[o as usize] < d[b as usize] { o } else { b });
        for j in (0..seq.len()).rev() {
            let back = seq[j] >> 18;
            seq[j] = cell_of(seq[j]) as u32 | o << 16;
            o = (back >> (2 * o)) & 3;
        }
    }
}

/// The perturbations' random numbers: xorshift64, deterministic from its seed.
struct XorShift(u64);

impl XorShift {
    /// The next number below `m` (> 0).
    fn below(&mut self, m: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % m as u64) as usize
    }
}

/// The link cost [`CellOrder::refresh`] stored at position `j`.
fn link_at(linkc: &[u32], j: usize) -> f64 {
    f64::from(f32::from_bits(linkc[j]))
}

/// Cell index of a cell-sequence word.
fn cell_of(v: u32) -> usize {
    (v & 0xFFFF) as usize
}

/// Corner of a cell-sequence word.
fn corner_of(v: u32) -> u32 {
    (v >> 16) & 3
}

/// Greedy construction into `tour`: from the current position, the nearest (Euclid) end of an
/// unvisited segment, from the neighbour list, else by a scan of the unvisited segments (whole
/// visited words skipped). Only the chosen links are priced; returns the exact cost.
fn greedy<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    neigh: &Neighbours,
    visited: &mut [u32],
    tour: &mut [u32],
) -> f32 {
    let n = ctx.ends.segs.len();
    visited.fill(0);
    let is_visited = |v: &[u32], id: u32| (v[(id / 2) as usize / 32] >> ((id / 2) % 32)) & 1 == 1;
    let mut cur = ctx.ends.start_id();
    tour[0] = cur;
    let mut total = 0.0f64;
    for k in 0..n {
        let near = neigh.of(cur).find(|&c| c != ctx.ends.start_id() && !is_visited(visited, c));
        let c = near.unwrap_or_else(|| {
            let pc = ctx.ends.pt(cur);
            let mut best = (f32::MAX, NONE);
            for (wi, &w) in visited.iter().enumerate() {
                let mut free = !w;
                while free != 0 {
                    let seg = wi * 32 + free.trailing_zeros() as usize;
                    free &= free - 1;
                    if seg >= n {
                        break;
                    }
                    for id in [2 * seg as u32, 2 * seg as u32 + 1] {
                        let d = pc.dist2(ctx.ends.pt(id));
                        if d < best.0 {
                            best = (d, id);
                        }
                    }
                }
            }
            best.1
        });
        total += ctx.c(cur, c);
        tour[2 * k + 1] = c;
        tour[2 * k + 2] = c ^ 1;
        visited[(c / 2) as usize / 32] |= 1 << ((c / 2) % 32);
        cur = c ^ 1;
    }
    total as f32
}

/// The visit sequence as end ids (`t[0]` the start, then entry/exit pairs) and each end's
/// position. Links join `t[2k]` and `t[2k + 1]`.
struct Tour<'s> {
    t: &'s mut [u32],
    pos: &'s mut [u32],
}

impl Tour<'_> {
    /// Position of the link partner of position `i` (`None` past the last exit).
    #[inline]
    fn partner(&self, i: usize) -> Option<usize> {
        if (i & 1) == 0 {
            (i + 1 < self.t.len()).then_some(i + 1)
        } else {
            Some(i - 1)
        }
    }

    fn reverse(&mut self, lo: usize, hi: usize) {
        self.t[lo..=hi].reverse();
        self.reindex(lo, hi);
    }

    fn reindex(&mut self, lo: usize, hi: usize) {
        for i in lo..=hi {
            self.pos[self.t[i] as usize] = i as u32;
        }
    }
}

/// One pass of 2-opt moves (segment flips included) driven by the neighbour lists.
fn two_opt_pass<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    neigh: &Neighbours,
    act: &mut Active,
) -> bool {
    let mut improved = false;
    for a in 0..ctx.ends.e as u32 {
        improved |= two_opt_node(ctx, tour, neigh, a, act);
    }
    improved
}

/// 2-opt moves that give end `a` a new link partner among its neighbours, applied while they
/// improve. The ends of changed links are marked active.
fn two_opt_node<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    neigh: &Neighbours,
    a: u32,
    act: &mut Active,
) -> bool {
    let mut improved = false;
    'again: loop {
        let i = tour.pos[a as usize] as usize;
        let Some(pi) = tour.partner(i) else { break };
        let pa = tour.t[pi];
        let d_a = ctx.c(a, pa);
        for c in neigh.of(a) {
            let lb_ac = f64::from(ctx.lb(a, c));
            if lb_ac >= d_a - EPS64 {
                break;
            }
            let j = tour.pos[c as usize] as usize;
            if (j & 1) != (i & 1) {
                continue;
            }
            let pj = tour.partner(j);
            let pc = pj.map(|p| tour.t[p]);
            let d_c = pc.map_or(0.0, |pc| ctx.c(c, pc));
            let lb_new = lb_ac + pc.map_or(0.0, |pc| f64::from(ctx.lb(pa, pc)));
            if d_a + d_c - lb_new <= EPS64 {
                continue;
            }
            let new = ctx.c(a, c) + pc.map_or(0.0, |pc| ctx.c(pa, pc));
            if d_a + d_c - new > EPS64 {
                if !ctx.spend() {
                    return improved;
                }
                let (lo, hi) =
                    if (i & 1) == 0 { (i.min(j) + 1, i.max(j)) } else { (i.min(j), i.max(j) - 1) };
                tour.reverse(lo, hi);
                for id in [a, pa, c] {
                    act.mark(id);
                }
                if let Some(pc) = pc {
                    act.mark(pc);
                }
                improved = true;
                continue 'again;
            }
        }
        break;
    }
    improved
}

/// One pass of Or-opt moves: chains of 1 to 3 visits moved next to a neighbour of one of their
/// ends, in either direction.
fn or_opt_pass<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    neigh: &Neighbours,
    act: &mut Active,
) -> bool {
    let e = ctx.ends.e;
    let n = (e - 1) / 2;
    let mut improved = false;
    for len in 1..=3usize {
        if len > n {
            break;
        }
        let mut k = 1;
        while k + len - 1 <= n {
            if try_move_chain(ctx, tour, neigh, 2 * k - 1, len, act) {
                improved = true;
            }
            k += 1;
        }
    }
    improved
}

/// Tries to move the chain of `len` visits starting at position `p`; applies the first
/// improving insertion found.
fn try_move_chain<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    neigh: &Neighbours,
    p: usize,
    len: usize,
    act: &mut Active,
) -> bool {
    let last = tour.t.len() - 1;
    let q = p + 2 * len - 1;
    let (u, v) = (tour.t[p], tour.t[q]);
    let prev = tour.t[p - 1];
    let next = (q < last).then(|| tour.t[q + 1]);
    let d_prev = ctx.c(prev, u);
    let d_next = next.map_or(0.0, |x| ctx.c(v, x));
    let rem_ub = d_prev + d_next - next.map_or(0.0, |x| f64::from(ctx.lb(prev, x)));
    if rem_ub <= EPS64 {
        return false;
    }
    let mut rem_exact: Option<f64> = None;
    for (w, w_other) in [(u, v), (v, u)] {
        for c in neigh.of(w) {
            if f64::from(ctx.lb(w, c)) >= rem_ub - EPS64 {
                break;
            }
            let jc = tour.pos[c as usize] as usize;
            if (p..=q).contains(&jc) {
                continue;
            }
            // Insertion link (X, Y) = (t[jx], t[jx + 1]); c is X (even) or Y (odd).
            let jx = if (jc & 1) == 0 { jc } else { jc - 1 };
            if jx == p - 1 || jx == q {
                continue;
            }
            let x = tour.t[jx];
            let y = (jx < last).then(|| tour.t[jx + 1]);
            // Chain ends adjacent to X and to Y.
            let (first, lastn) = if (jc & 1) == 0 { (w, w_other) } else { (w_other, w) };
            let d_xy = y.map_or(0.0, |y| ctx.c(x, y));
            let ins_lb =
                f64::from(ctx.lb(x, first)) + y.map_or(0.0, |y| f64::from(ctx.lb(lastn, y))) - d_xy;
            if rem_ub - ins_lb <= EPS64 {
                continue;
            }
            let rem = match rem_exact {
                Some(r) => r,
                None => {
                    let r = d_prev + d_next - next.map_or(0.0, |x| ctx.c(prev, x));
                    rem_exact = Some(r);
                    r
                }
            };
            if rem - ins_lb <= EPS64 {
                continue;
            }
            let ins = ctx.c(x, first) + y.map_or(0.0, |y| ctx.c(lastn, y)) - d_xy;
            if rem - ins > EPS64 {
                if !ctx.spend() {
                    return false;
                }
                for id in [prev, u, v, x] {
                    act.mark(id);
                }
                for id in [next, y].into_iter().flatten() {
                    act.mark(id);
                }
                let reversed = first != u;
                let m = 2 * len;
                if jx > q {
                    tour.t[p..=jx].rotate_left(m);
                    if reversed {
                        tour.t[jx + 1 - m..=jx].reverse();
                    }
                    tour.reindex(p, jx);
                } else {
                    tour.t[jx + 1..=q].rotate_right(m);
                    if reversed {
                        tour.t[jx + 1..=jx + m].reverse();
                    }
                    tour.reindex(jx + 1, q);
                }
                return true;
            }
        }
    }
    false
}

/// One pass of single segment flips.
fn flip_pass<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    act: &mut Active,
) -> bool {
    let last = tour.t.len() - 1;
    let mut improved = false;
    let mut p = 1;
    while p < last {
        improved |= flip_at(ctx, tour, p, act);
        p += 2;
    }
    improved
}

/// Flips the visit at positions `p`, `p + 1` (`p` odd) if that improves.
fn flip_at<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    p: usize,
    act: &mut Active,
) -> bool {
    let last = tour.t.len() - 1;
    let (prev, en, ex) = (tour.t[p - 1], tour.t[p], tour.t[p + 1]);
    let next = (p + 1 < last).then(|| tour.t[p + 2]);
    let old = ctx.c(prev, en) + next.map_or(0.0, |x| ctx.c(ex, x));
    let lb = f64::from(ctx.lb(prev, ex)) + next.map_or(0.0, |x| f64::from(ctx.lb(en, x)));
    if old - lb > EPS64 {
        let new = ctx.c(prev, ex) + next.map_or(0.0, |x| ctx.c(en, x));
        if old - new > EPS64 && ctx.spend() {
            tour.reverse(p, p + 1);
            for id in [prev, en, ex].into_iter().chain(next) {
                act.mark(id);
            }
            return true;
        }
    }
    false
}

/// Ends whose neighbourhood changed (bits over end ids), scanned round-robin.
struct Active<'s> {
    bits: &'s mut [u32],
    cursor: usize,
}

impl Active<'_> {
    #[inline]
    fn mark(&mut self, id: u32) {
        self.bits[id as usize / 32] |= 1 << (id % 32);
    }

    fn clear(&mut self) {
        self.bits.fill(0);
        self.cursor = 0;
    }

    /// Takes an active end (`None` when there is none).
    fn pop(&mut self) -> Option<u32> {
        let n = self.bits.len();
        for k in 0..=n {
            let wi = (self.cursor + k) % n;
            let w = self.bits[wi];
            if w != 0 {
                let b = w.trailing_zeros();
                self.bits[wi] &= !(1 << b);
                self.cursor = wi;
                return Some(wi as u32 * 32 + b);
            }
        }
        None
    }
}

/// Perturbation rounds: at least this many, and about one per four segments up to the maximum.
const PERTURB_MIN_ROUNDS: usize = 16;
const PERTURB_MAX_ROUNDS: usize = 400;
/// Largest run of visits a perturbation moves.
const PERTURB_SPAN: usize = 8;

/// Iterated local search: swaps two short adjacent runs of visits (a segment-level
/// double bridge), repairs by local search from the ends it touched, keeps the result if the
/// total fell, else restores the saved tour. Deterministic (xorshift with a fixed seed); at most
/// `n` extra `link_cost` calls overall.
fn perturb<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    tour: &mut Tour,
    neigh: &Neighbours,
    act: &mut Active,
    saved: &mut [u32],
) {
    let e = tour.t.len();
    let n = (e - 1) / 2;
    if n < 4 {
        return;
    }
    let rounds = (n / 4).clamp(PERTURB_MIN_ROUNDS, PERTURB_MAX_ROUNDS);
    let call_budget = ctx.calls.saturating_add(n as u32);
    let mut best = f64::from(tour_cost(ctx, tour.t));
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15u64 ^ n as u64);
    let mut next = |m: usize| rng.below(m);
    for _ in 0..rounds {
        if ctx.calls >= call_budget || ctx.moves_left == 0 {
            break;
        }
        saved.copy_from_slice(tour.t);
        act.clear();
        // Visits c1 .. c1 + lb (run B) and the lc after them (run C) become C then B.
        let lb = 1 + next(PERTURB_SPAN.min(n - 2));
        let lc = 1 + next(PERTURB_SPAN.min(n - 1 - lb));
        let c1 = 1 + next(n + 1 - lb - lc);
        let c3 = c1 + lb + lc;
        let (lo, hi) = (2 * c1 - 1, 2 * c3 - 2);
        tour.t[lo..=hi].rotate_left(2 * lb);
        if next(2) == 1 {
            tour.t[lo..lo + 2 * lc].reverse(); // and run C reversed
        }
        tour.reindex(lo, hi);
        for p in [lo - 1, lo, lo + 2 * lc - 1, lo + 2 * lc, hi, hi + 1] {
            if p < e {
                act.mark(tour.t[p]);
            }
        }
        // Local repair from the touched ends.
        while let Some(a) = act.pop() {
            if ctx.moves_left == 0 {
                break;
            }
            two_opt_node(ctx, tour, neigh, a, act);
            let i = tour.pos[a as usize] as usize;
            if i == 0 {
                continue;
            }
            let first = if (i & 1) == 1 { i } else { i - 1 };
            flip_at(ctx, tour, first, act);
            for len in 1..=3usize {
                // chains starting at a's visit, and ending at it
                let i = tour.pos[a as usize] as usize;
                let first = if (i & 1) == 1 { i } else { i - 1 };
                if first + 2 * len - 1 < e && try_move_chain(ctx, tour, neigh, first, len, act) {
                    break;
                }
                let last_of = first + 1;
                if last_of + 1 >= 2 * len && last_of + 1 - 2 * len >= 1 {
                    let p = last_of + 1 - 2 * len;
                    if try_move_chain(ctx, tour, neigh, p, len, act) {
                        break;
                    }
                }
            }
        }
        let cost = f64::from(tour_cost(ctx, tour.t));
        if cost < best - EPS64 {
            best = cost;
        } else {
            tour.t.copy_from_slice(saved);
            tour.reindex(0, e - 1);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::collections::HashSet;
    use std::vec;
    use std::vec::Vec;

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn f(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
        }
    }

    fn euclid(p: Point, q: Point) -> f32 {
        p.dist(q)
    }

    /// Shortest path around vertical walls `(x, y0, y1)`: through the nearer end of the first
    /// wall crossed (symmetric, never below Euclid).
    fn wall_cost(walls: &[(f32, f32, f32)], p: Point, q: Point) -> f32 {
        for &(x, y0, y1) in walls {
            if (p.x - x) * (q.x - x) < 0.0 {
                let t = (x - p.x) / (q.x - p.x);
                let y = p.y + (q.y - p.y) * t;
                if y >= y0 && y <= y1 {
                    let up = Point::new(x, y0 - 1.0);
                    let down = Point::new(x, y1 + 1.0);
                    return (p.dist(up) + up.dist(q)).min(p.dist(down) + down.dist(q));
                }
            }
        }
        p.dist(q)
    }

    fn run<F: FnMut(Point, Point) -> f32>(
        segs: &[SegmentEnds],
        start: Point,
        cost: &mut F,
    ) -> (f32, Vec<Visit>) {
        let mut scratch = vec![0u32; order_scratch_words(segs.len())];
        let mut out = vec![Visit { segment: 0, reversed: false }; segs.len()];
        let total = order_segments(segs, start, cost, &mut scratch, &mut out).unwrap();
        (total, out)
    }

    /// Asserts every segment is visited once and the returned total matches the order.
    fn check<F: FnMut(Point, Point) -> f32>(
        segs: &[SegmentEnds],
        start: Point,
        visits: &[Visit],
        total: f32,
        cost: &mut F,
    ) {
        let mut seen = vec![false; segs.len()];
        for v in visits {
            assert!(!seen[v.segment as usize], "segment {} twice", v.segment);
            seen[v.segment as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let recomputed = aux_length(segs, start, visits, cost);
        assert!(
            (recomputed - total).abs() <= 1e-3 * recomputed.max(1.0),
            "{recomputed} vs {total}"
        );
    }

    fn ends_of(s: &SegmentEnds, v: &Visit) -> (Point, Point) {
        if v.reversed {
            (s.b, s.a)
        } else {
            (s.a, s.b)
        }
    }

    fn aux_length<F: FnMut(Point, Point) -> f32>(
        segs: &[SegmentEnds],
        start: Point,
        visits: &[Visit],
        cost: &mut F,
    ) -> f32 {
        let mut cur = start;
        let mut total = 0.0f64;
        for v in visits {
            let (en, ex) = ends_of(&segs[v.segment as usize], v);
            total += f64::from(cost(cur, en));
            cur = ex;
        }
        total as f32
    }

    /// Reference greedy nearest neighbour with exact costs over all unvisited ends.
    fn greedy_reference<F: FnMut(Point, Point) -> f32>(
        segs: &[SegmentEnds],
        start: Point,
        cost: &mut F,
    ) -> f32 {
        let mut left: Vec<usize> = (0..segs.len()).collect();
        let mut cur = start;
        let mut total = 0.0f64;
        while !left.is_empty() {
            let mut best = (f32::MAX, 0, false);
            for (k, &i) in left.iter().enumerate() {
                for rev in [false, true] {
                    let en = if rev { segs[i].b } else { segs[i].a };
                    let c = cost(cur, en);
                    if c < best.0 {
                        best = (c, k, rev);
                    }
                }
            }
            let i = left.swap_remove(best.1);
            total += f64::from(best.0);
            cur = if best.2 { segs[i].a } else { segs[i].b };
        }
        total as f32
    }

    /// A beam-like set: `lines` horizontal lines `gap` apart over [0, width], each split into
    /// 1 to 4 segments by random gaps (obstacles); input order shuffled.
    fn beam(rng: &mut Rng, lines: usize, gap: f32, width: f32) -> Vec<SegmentEnds> {
        let mut segs = Vec::new();
        for k in 0..lines {
            let y = 10.0 + k as f32 * gap;
            let cuts = (rng.next() % 4) as usize;
            let mut xs = vec![0.0f32, width];
            for _ in 0..cuts {
                let x = rng.f(0.1 * width, 0.9 * width);
                xs.push(x);
                xs.push(x + rng.f(5.0, 0.15 * width));
            }
            xs.sort_by(f32::total_cmp);
            for pair in xs.chunks(2) {
                if pair[1] - pair[0] > 2.0 {
                    let (a, b) = (Point::new(pair[0], y), Point::new(pair[1], y));
                    segs.push(if rng.next() & 1 == 0 {
                        SegmentEnds { a, b, line: k as u32 }
                    } else {
                        SegmentEnds { a: b, b: a, line: k as u32 }
                    });
                }
            }
        }
        for i in (1..segs.len()).rev() {
            let j = (rng.next() % (i as u64 + 1)) as usize;
            segs.swap(i, j);
        }
        segs
    }

    fn random_segments(rng: &mut Rng, n: usize) -> Vec<SegmentEnds> {
        (0..n)
            .map(|i| {
                let a = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
                let b = a.add(Point::new(rng.f(-40.0, 40.0), rng.f(-40.0, 40.0)));
                SegmentEnds { a, b, line: i as u32 }
            })
            .collect()
    }

    #[test]
    fn parallel_beam_is_the_snake() {
        // 30 parallel segments 10 px apart, given out of order and in mixed directions.
        let mut rng = Rng(7);
        let mut segs: Vec<SegmentEnds> = (0..30)
            .map(|k| {
                let (a, b) = (Point::new(0.0, 10.0 * k as f32), Point::new(200.0, 10.0 * k as f32));
                if k % 3 == 0 {
                    SegmentEnds { a: b, b: a, line: k }
                } else {
                    SegmentEnds { a, b, line: k }
                }
            })
            .collect();
        for i in (1..segs.len()).rev() {
            let j = (rng.next() % (i as u64 + 1)) as usize;
            segs.swap(i, j);
        }
        let start = Point::new(-5.0, 0.0);
        let (total, visits) = run(&segs, start, &mut euclid);
        check(&segs, start, &visits, total, &mut euclid);
        // Minimum: 5 px to the first end, then 29 rungs of 10 px.
        assert!((total - 295.0).abs() < 1e-3, "total {total}");
        let mut cur = start;
        for (k, v) in visits.iter().enumerate() {
            let s = &segs[v.segment as usize];
            assert_eq!(s.line, k as u32, "line order");
            let (en, ex) = ends_of(s, v);
            assert!((en.dist(cur) - if k == 0 { 5.0 } else { 10.0 }).abs() < 1e-3);
            // snake: even lines left to right, odd lines right to left
            assert_eq!(en.x < ex.x, (k & 1) == 0);
            cur = ex;
        }
    }

    #[test]
    fn beats_greedy() {
        let mut rng = Rng(0xDEAD_BEEF);
        let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0), (500.0, 0.0, 260.0)];
        let mut sum_ours = 0.0f64;
        let mut sum_greedy = 0.0f64;
        for trial in 0..24 {
            let segs = match trial % 3 {
                0 => random_segments(&mut rng, 60 + 10 * trial),
                1 => beam(&mut rng, 40, 8.0, 600.0),
                _ => beam(&mut rng, 25, 15.0, 600.0),
            };
            let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 400.0));
            let with_walls = (trial & 1) == 1;
            let mut cost = |p: Point, q: Point| {
                if with_walls {
                    wall_cost(&walls, p, q)
                } else {
                    p.dist(q)
                }
            };
            let (ours, visits) = run(&segs, start, &mut cost);
            check(&segs, start, &visits, ours, &mut cost);
            let greedy = greedy_reference(&segs, start, &mut cost);
            assert!(ours <= greedy + 1e-2, "trial {trial}: ours {ours} > greedy {greedy}");
            sum_ours += f64::from(ours);
            sum_greedy += f64::from(greedy);
        }
        let gain = 1.0 - sum_ours / sum_greedy;
        std::println!("mean auxiliary length {:.1}% below greedy", 100.0 * gain);
        assert!(gain > 0.08, "only {:.1}% better than greedy", 100.0 * gain);
    }

    /// Exhaustive optimum of a small instance (every permutation and orientation).
    fn brute_force<F: FnMut(Point, Point) -> f32>(
        segs: &[SegmentEnds],
        start: Point,
        cost: &mut F,
    ) -> f32 {
        fn rec<F: FnMut(Point, Point) -> f32>(
            segs: &[SegmentEnds],
            cur: Point,
            used: &mut Vec<bool>,
            acc: f32,
            best: &mut f32,
            cost: &mut F,
        ) {
            if acc >= *best {
                return;
            }
            if used.iter().all(|&u| u) {
                *best = acc;
                return;
            }
            for i in 0..segs.len() {
                if used[i] {
                    continue;
                }
                used[i] = true;
                for (en, ex) in [(segs[i].a, segs[i].b), (segs[i].b, segs[i].a)] {
                    rec(segs, ex, used, acc + cost(cur, en), best, cost);
                }
                used[i] = false;
            }
        }
        let mut best = f32::MAX;
        rec(segs, start, &mut vec![false; segs.len()], 0.0, &mut best, cost);
        best
    }

    /// On small instances the order is optimal or close to it.
    #[test]
    fn near_optimal_on_small_instances() {
        let mut rng = Rng(2024);
        let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
        let (mut sum_gap, mut worst, mut optimal) = (0.0f64, 0.0f32, 0);
        let trials = 40;
        for trial in 0..trials {
            let n = 5 + trial % 3;
            let segs = random_segments(&mut rng, n);
            let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
            let mut cost = |p: Point, q: Point| {
                if trial % 2 == 0 {
                    p.dist(q)
                } else {
                    wall_cost(&walls, p, q)
                }
            };
            let (ours, _) = run(&segs, start, &mut cost);
            let best = brute_force(&segs, start, &mut cost);
            assert!(ours >= best - 1e-2);
            let gap = ours / best - 1.0;
            sum_gap += f64::from(gap);
            worst = worst.max(gap);
            if gap < 1e-4 {
                optimal += 1;
            }
        }
        std::println!(
            "small instances: {optimal}/{trials} optimal, mean gap {:.2}%, worst {:.2}%",
            100.0 * sum_gap / f64::from(trials as u32),
            100.0 * worst
        );
        assert!(sum_gap / (trials as f64) < 0.02, "mean gap {}", sum_gap / trials as f64);
        assert!(optimal >= trials / 2, "{optimal} optimal");
    }

    #[test]
    fn costs_are_cached() {
        let mut rng = Rng(99);
        let segs = beam(&mut rng, 40, 10.0, 500.0);
        let n = segs.len();
        let start = Point::new(0.0, 0.0);
        let mut asked: HashSet<(u32, u32, u32, u32)> = HashSet::new();
        let mut calls = 0usize;
        let mut dup = 0usize;
        let mut cost = |p: Point, q: Point| {
            calls += 1;
            let k = (p.x.to_bits(), p.y.to_bits(), q.x.to_bits(), q.y.to_bits());
            let r = (q.x.to_bits(), q.y.to_bits(), p.x.to_bits(), p.y.to_bits());
            if !asked.insert(k) || asked.contains(&r) && k != r {
                dup += 1;
            }
            p.dist(q)
        };
        // scratch with room for the grown cache: the cell tour prices many corner pairs, and
        // with the recommended scratch the table fills (which only costs repeated calls)
        let mut scratch = vec![0u32; order_scratch_words(CACHE_GROWTH * n)];
        let mut visits = vec![Visit { segment: 0, reversed: false }; n];
        let total = order_segments(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
        assert_eq!(dup, 0, "a pair was priced twice");
        // Far fewer calls than pairs of ends ((2n+1)^2 / 2).
        assert!(calls < 30 * n, "{calls} calls for {n} segments");
        assert!(calls >= n, "every link of the result is priced");
        check(&segs, start, &visits, total, &mut euclid);
    }

    #[test]
    fn scratch_sizes() {
        assert_eq!(order_scratch_words(500) * 4, 44_604);
        assert_eq!(order_scratch_words(1668) * 4, 159_604);
        assert_eq!(order_scratch_words(4000) * 4, 356_604);
        assert!(order_min_scratch_words(500) < order_scratch_words(500));
        // A smaller cache still works (more repeated calls), down to the minimum.
        let mut rng = Rng(3);
        let segs = beam(&mut rng, 30, 10.0, 300.0);
        let start = Point::new(0.0, 0.0);
        let mut out = vec![Visit { segment: 0, reversed: false }; segs.len()];
        let mut full = vec![0u32; order_scratch_words(segs.len())];
        let t_full = order_segments(&segs, start, &mut euclid, &mut full, &mut out).unwrap();
        let mut small = vec![0u32; order_min_scratch_words(segs.len())];
        let t_small = order_segments(&segs, start, &mut euclid, &mut small, &mut out).unwrap();
        check(&segs, start, &out, t_small, &mut euclid);
        assert!((t_small - t_full).abs() < 1e-3, "{t_small} vs {t_full}");
    }

    #[test]
    fn errors_and_edge_cases() {
        let segs = [
            SegmentEnds { a: Point::new(0.0, 0.0), b: Point::new(10.0, 0.0), line: 0 },
            SegmentEnds { a: Point::new(10.0, 5.0), b: Point::new(0.0, 5.0), line: 1 },
        ];
        let start = Point::new(12.0, 0.0);
        let mut out = [Visit { segment: 9, reversed: false }; 2];
        let mut small = vec![0u32; order_min_scratch_words(2) - 1];
        assert_eq!(
            order_segments(&segs, start, &mut euclid, &mut small, &mut out),
            Err(OrderError::ScratchTooSmall)
        );
        let mut scratch = vec![0u32; order_scratch_words(2)];
        assert_eq!(
            order_segments(&segs, start, &mut euclid, &mut scratch, &mut out[..1]),
            Err(OrderError::OutputTooSmall)
        );
        assert_eq!(order_segments(&[], start, &mut euclid, &mut scratch, &mut []), Ok(0.0));
        let total = order_segments(&segs, start, &mut euclid, &mut scratch, &mut out).unwrap();
        // start (12,0) -> b of 0 (2 px), drive to (0,0), up to (0,5) = a... of segment 1 is
        // (10,5): enter at b (0,5): 5 px.
        assert!((total - 7.0).abs() < 1e-4, "{total}");
        assert_eq!(out[0], Visit { segment: 0, reversed: true });
        assert_eq!(out[1], Visit { segment: 1, reversed: true });
        // One segment, and degenerate (point) segments.
        let one = [SegmentEnds { a: Point::new(3.0, 4.0), b: Point::new(3.0, 4.0), line: 0 }];
        let mut o1 = [Visit { segment: 9, reversed: false }];
        let t = order_segments(&one, Point::new(0.0, 0.0), &mut euclid, &mut scratch, &mut o1);
        assert_eq!(t, Ok(5.0));
        assert_eq!(o1[0].segment, 0);
        // Unreachable pairs (infinite cost) are avoided when possible, never break the order.
        let mut inf =
            |p: Point, q: Point| if p.x > 11.0 || q.x > 11.0 { f32::INFINITY } else { p.dist(q) };
        let t = order_segments(&segs, start, &mut inf, &mut scratch, &mut out).unwrap();
        assert!((UNREACHABLE_COST..2.0 * UNREACHABLE_COST).contains(&t));
    }

    /// The grid neighbour lists hold the true nearest ends (brute force), also with duplicate
    /// points and a degenerate (collinear) layout.
    #[test]
    fn neighbour_lists_are_exact() {
        let mut rng = Rng(5);
        for layout in 0..3 {
            let mut segs = random_segments(&mut rng, 150);
            if layout == 1 {
                for s in segs.iter_mut().take(40) {
                    s.a = Point::new(100.0, 100.0); // many coincident ends
                }
            }
            if layout == 2 {
                for s in segs.iter_mut() {
                    s.a.y = 50.0; // all on two horizontal lines
                    s.b.y = 50.0 + (s.b.x as i32 % 2) as f32;
                }
            }
            let start = Point::new(300.0, 300.0);
            let ends = Ends { segs: &segs, start, e: 2 * segs.len() + 1 };
            let mut buf = vec![0u32; 2 * ends.e];
            let mut words = vec![0u32; NEIGH_WORDS * ends.e];
            build_neighbours(&ends, &mut buf, &mut words);
            let neigh = Neighbours { w: &words };
            for q in 0..ends.e as u32 {
                let mate = if q == ends.start_id() { NONE } else { q ^ 1 };
                let mut all: Vec<f32> = (0..ends.e as u32)
                    .filter(|&j| j != q && j != mate)
                    .map(|j| ends.pt(q).dist2(ends.pt(j)))
                    .collect();
                all.sort_by(f32::total_cmp);
                let row: Vec<u32> = neigh.of(q).collect();
                let got: Vec<f32> = row.iter().map(|&j| ends.pt(q).dist2(ends.pt(j))).collect();
                assert_eq!(&got[..], &all[..NEIGHBOURS], "layout {layout}, end {q}");
                let mut ids = row.to_vec();
                ids.sort();
                ids.dedup();
                assert_eq!(ids.len(), NEIGHBOURS, "duplicate neighbour");
            }
        }
    }

    /// Unreachable pairs, coincident ends and adversarial costs: the order stays valid and the
    /// search terminates.
    #[test]
    fn adversarial_costs_terminate() {
        let mut rng = Rng(31);
        let mut segs = random_segments(&mut rng, 120);
        for s in segs.iter_mut().take(30) {
            s.a = Point::new(10.0, 10.0);
            s.b = Point::new(10.0, 10.0);
        }
        let start = Point::new(0.0, 0.0);
        let mut cost = |p: Point, q: Point| {
            let h = (p.x.to_bits() ^ q.x.to_bits().rotate_left(7) ^ q.y.to_bits()) % 5;
            match h {
                0 => f32::INFINITY,
                1 => f32::NAN,
                _ => p.dist(q) * (1.0 + h as f32),
            }
        };
        let (total, visits) = run(&segs, start, &mut cost);
        let mut seen = vec![false; segs.len()];
        for v in &visits {
            assert!(!core::mem::replace(&mut seen[v.segment as usize], true));
        }
        assert!(seen.iter().all(|&x| x));
        assert!(total.is_finite() && total > 0.0);
    }

    #[test]
    fn quick_order_is_valid_and_near_the_thorough_one() {
        let mut rng = Rng(23);
        let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
        let mut cost = |p: Point, q: Point| wall_cost(&walls, p, q);
        let (mut quick_sum, mut full_sum) = (0.0, 0.0);
        for trial in 0..6 {
            let segs = if trial % 2 == 0 {
                beam(&mut rng, 30, 10.0, 500.0)
            } else {
                random_segments(&mut rng, 80)
            };
            let n = segs.len();
            let start = Point::new(0.0, 0.0);
            let mut scratch = vec![0u32; order_scratch_words(n)];
            let mut visits = vec![Visit { segment: 0, reversed: false }; n];
            let quick =
                order_segments_quick(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
            check(&segs, start, &visits, quick, &mut cost);
            let full = order_segments(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
            check(&segs, start, &visits, full, &mut cost);
            quick_sum += quick;
            full_sum += full;
        }
        // the search phases pay for themselves, and the quick order is still a good one
        assert!(full_sum <= quick_sum, "{full_sum} vs {quick_sum}");
        assert!(quick_sum <= 1.1 * full_sum, "{full_sum} vs {quick_sum}");
    }

    #[test]
    fn improve_order_improves_a_given_order() {
        let mut rng = Rng(11);
        let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
        let mut cost = |p: Point, q: Point| wall_cost(&walls, p, q);
        for trial in 0..6 {
            let segs = if trial % 2 == 0 {
                beam(&mut rng, 30, 10.0, 500.0)
            } else {
                random_segments(&mut rng, 80)
            };
            let n = segs.len();
            let start = Point::new(0.0, 0.0);
            // Input order: as given, every other segment reversed (a poor tour).
            let mut visits: Vec<Visit> =
                (0..n as u32).map(|i| Visit { segment: i, reversed: i % 2 == 1 }).collect();
            let before = aux_length(&segs, start, &visits, &mut cost);
            let mut scratch = vec![0u32; order_scratch_words(n)];
            let after = improve_order(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
            check(&segs, start, &visits, after, &mut cost);
            assert!(after < 0.8 * before, "trial {trial}: {before} -> {after}");
        }
        // Not a permutation: built from scratch instead (still valid, no panic).
        let segs = beam(&mut rng, 10, 10.0, 200.0);
        let mut visits = vec![Visit { segment: 0, reversed: false }; segs.len()];
        let mut scratch = vec![0u32; order_scratch_words(segs.len())];
        let t = improve_order(&segs, Point::new(0.0, 0.0), &mut euclid, &mut scratch, &mut visits);
        check(&segs, Point::new(0.0, 0.0), &visits, t.unwrap(), &mut euclid);
    }

    /// Every size from 0 to 40 segments, beams and random sets, plain and walled costs, fresh
    /// and improved orders: always a valid order whose total matches its links.
    #[test]
    fn every_small_size_is_valid() {
        let mut rng = Rng(123);
        let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
        for n in 0..=40usize {
            for variant in 0..4 {
                let segs = if variant < 2 {
                    random_segments(&mut rng, n)
                } else {
                    let mut b = beam(&mut rng, n.div_ceil(2).max(1), 9.0, 400.0);
                    b.truncate(n);
                    b
                };
                let n = segs.len();
                let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
                let mut cost = |p: Point, q: Point| {
                    if variant % 2 == 0 {
                        p.dist(q)
                    } else {
                        wall_cost(&walls, p, q)
                    }
                };
                let (total, visits) = run(&segs, start, &mut cost);
                check(&segs, start, &visits, total, &mut cost);
                let mut again = visits.clone();
                again.reverse();
                let mut scratch = vec![0u32; order_min_scratch_words(n)];
                let t = improve_order(&segs, start, &mut cost, &mut scratch, &mut again).unwrap();
                check(&segs, start, &again, t, &mut cost);
            }
        }
    }

    /// Timing in thread CPU time (run with `--release --ignored --nocapture`).
    #[test]
    #[ignore]
    fn timing() {
        let mut rng = Rng(4242);
        for (lines, gap, width) in [(200usize, 3.0f32, 640.0f32), (1600, 2.5, 4000.0)] {
            let segs = beam(&mut rng, lines, gap, width);
            let start = Point::new(0.0, 0.0);
            let mut calls = 0usize;
            let mut cost = |p: Point, q: Point| {
                calls += 1;
                p.dist(q)
            };
            // CPU time is accounted at scheduler ticks: repeat small cases for a stable mean.
            let reps = if segs.len() < 1000 { 20 } else { 2 };
            let t = crate::route::tests::cpu_ns();
            let (mut total, mut visits) = run(&segs, start, &mut cost);
            for _ in 1..reps {
                (total, visits) = run(&segs, start, &mut cost);
            }
            let dt = std::time::Duration::from_nanos(crate::route::tests::cpu_ns() - t) / reps;
            calls /= reps as usize;
            check(&segs, start, &visits, total, &mut euclid);
            let g = greedy_reference(&segs, start, &mut euclid);
            std::println!(
                "{} segments: {:?}, {} link_cost calls, aux {:.0} vs greedy {:.0} ({:.1}% less)",
                segs.len(),
                dt,
                calls,
                total,
                g,
                100.0 * (1.0 - total / g)
            );
        }
    }
}
