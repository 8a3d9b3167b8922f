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
//!    (cached in the caller's scratch, straight-line lower bounds to skip hopeless moves).
//!
//! All lanes of a cell are consecutive in the visiting order.
//!
//! # Output
//! Lanes are written cell by cell, each lane in order along the slice (a lane crossing a gap of
//! the region narrower than [`TOPOLOGY_GAP`] is several segments). `MainSegment::line` numbers
//! the lanes: a cell's lanes get consecutive numbers, and consecutive cells are one number apart,
//! so `line + 1` is the next lane of the same cell (as neighbouring main lines are for ISOC).
//!
//! # Memory
//! Cells, adjacency and the tour are fixed-capacity ([`MAX_CELLS`], [`MAX_ADJACENCIES`],
//! [`MAX_SLICE_INTERVALS`]); the link-cost cache uses the caller's `scratch` (two `u32` per
//! entry, any length; none at all only makes it slower).

use core::fmt;

pub(crate) mod build;

use heapless::Vec;

use crate::beam::{for_each_run, region_box, Beam, RowExtents};
use crate::geometry::Point;
use crate::grid::bitplane::BitPlane;
use crate::grid::cspace::Space;
use crate::segments::{lane_pieces, MainSegment, CUT_STEP};
use crate::tour::Visit;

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
/// Greedy construction: candidate cells by straight-line distance (adjacent cells are added).
const NEAREST_CANDIDATES: usize = 8;
/// Longest chain of cells or-opt moves.
pub const OR_OPT_CHAIN: usize = 3;
/// Rounds of local search.
const MAX_ROUNDS: usize = 40;
/// Improvements smaller than this (px) are ignored.
const EPS: f32 = 1e-3;
/// Corner id of the start point in the cost cache.
const START_ID: u32 = (MAX_CELLS * 4) as u32;

/// Why BCDC failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BcdcError {
    /// The decomposition has more than [`MAX_CELLS`] cells.
    TooManyCells,
    /// The cell graph has more than [`MAX_ADJACENCIES`] edges.
    TooManyAdjacencies,
    /// A slice meets the region in more than [`MAX_SLICE_INTERVALS`] intervals or
    /// [`MAX_SLICE_RUNS`] runs.
    TooManyIntervals,
    /// `segs` or `visits` cannot hold the lanes.
    SegmentsFull {
        /// Lanes needed.
        needed: usize,
        /// Capacity given.
        capacity: usize,
    },
}

impl fmt::Display for BcdcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BcdcError::TooManyCells => write!(f, "more than {MAX_CELLS} cells"),
            BcdcError::TooManyAdjacencies => {
                write!(f, "more than {MAX_ADJACENCIES} cell adjacencies")
            }
            BcdcError::TooManyIntervals => {
                write!(f, "a slice has more than {MAX_SLICE_INTERVALS} intervals")
            }
            BcdcError::SegmentsFull { needed, capacity } => {
                write!(f, "{needed} lanes do not fit the {capacity} segment slots")
            }
        }
    }
}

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

/// One cell: slices `first..=last` of the fine sweep, one interval on each.
#[derive(Clone, Copy, Debug, Default)]
struct Cell {
    first: u32,
    last: u32,
    /// The first slice's side needs no lane (the neighbour's last lane covers it).
    open_first: bool,
    /// The last slice's side needs no lane.
    open_last: bool,
    /// Lanes; their segments (`nsegs`, lane by lane, each in order along the slice) start at
    /// `offset` in `segs`.
    lanes: u32,
    nsegs: u32,
    offset: u32,
    /// Corners: first lane's a, first lane's b, last lane's a, last lane's b.
    corners: [Point; 4],
    /// `line` of the cell's first lane (the others follow).
    line0: u32,
    /// Summed turn lengths between the lanes, per orientation.
    internal: [f32; 4],
    /// Orientation that drives the cell backwards, per orientation.
    rev: [u8; 4],
}

/// Lane positions of a cell: lane `i` (for `i0 <= i <= i1`) lies on slice `lo + round(i * span /
/// gaps)`.
#[derive(Clone, Copy, Debug)]
struct LanePlan {
    lo: i64,
    span: i64,
    gaps: i64,
    i0: i64,
    i1: i64,
}

impl LanePlan {
    fn of(c: &Cell, max_gap: i64) -> LanePlan {
        let lo = c.first as i64 - c.open_first as i64;
        let hi = c.last as i64 + c.open_last as i64;
        let span = hi - lo;
        let gaps = if span == 0 { 0 } else { (span + max_gap - 1) / max_gap };
        LanePlan { lo, span, gaps, i0: c.open_first as i64, i1: gaps - c.open_last as i64 }
    }

    fn count(&self) -> u32 {
        (self.i1 - self.i0 + 1).max(0) as u32
    }

    fn slice(&self, i: i64) -> i64 {
        if self.gaps == 0 {
            self.lo
        } else {
            self.lo + (i * self.span + self.gaps / 2) / self.gaps
        }
    }

    /// The lane number (from 0) on slice `j`, if any.
    fn lane_on(&self, j: i64) -> Option<u32> {
        let base = if self.span == 0 { 0 } else { (j - self.lo) * self.gaps / self.span };
        (base.max(self.i0)..=(base + 1).min(self.i1))
            .find(|&i| self.slice(i) == j)
            .map(|i| (i - self.i0) as u32)
    }
}

/// An interval of a slice: runs `r0..r1` of the slice, from `t0` to `t1` along the slice.
#[derive(Clone, Copy, Debug)]
struct Interval {
    r0: u16,
    r1: u16,
    t0: f32,
    t1: f32,
    cell: u16,
}

type Runs = Vec<(Point, Point), MAX_SLICE_RUNS>;

fn overlaps(p: &Interval, q: &Interval) -> bool {
    p.t0 <= q.t1 && q.t0 <= p.t1
}

/// `true` if the intervals `by` (in order along the slice) cover `iv` up to gaps and overhangs of
/// [`CONTAIN_TOL`].
fn covered_by<'a>(iv: &Interval, by: impl Iterator<Item = &'a Interval>) -> bool {
    let mut reach = iv.t0;
    for p in by {
        if p.t0 > reach + CONTAIN_TOL {
            return false;
        }
        reach = reach.max(p.t1);
    }
    reach >= iv.t1 - CONTAIN_TOL
}

type Cells = Vec<Cell, MAX_CELLS>;
type Adjacency = Vec<(u16, u16), MAX_ADJACENCIES>;

/// The sweep. With `build`, it creates the cells and the adjacency; without, it replays the same
/// labelling (cell ids are given in the same order). Calls `on_interval(slice, cell, runs)` for
/// every interval.
fn sweep<F: FnMut(u32, usize, &[(Point, Point)])>(
    region: &BitPlane,
    bx: (f32, f32, f32, f32),
    beam: &Beam,
    mut build: Option<(&mut Cells, &mut Adjacency)>,
    mut on_interval: F,
) -> Result<(), BcdcError> {
    let mut prev: Vec<Interval, MAX_SLICE_INTERVALS> = Vec::new();
    let mut next_cell = 0usize;
    for j in 0..beam.lines {
        let mut cur: Vec<Interval, MAX_SLICE_INTERVALS> = Vec::new();
        let mut runs: Runs = Vec::new();
        let mut full = false;
        for_each_run(region, bx, beam, j, SAMPLE_STEP, |a, b| {
            let (t0, t1) = (a.dot(beam.dir), b.dot(beam.dir));
            let r = runs.len() as u16;
            full |= runs.push((a, b)).is_err();
            match cur.last_mut() {
                Some(iv) if t0 - iv.t1 <= TOPOLOGY_GAP => {
                    iv.t1 = t1;
                    iv.r1 = r + 1;
                }
                _ => full |= cur.push(Interval { r0: r, r1: r + 1, t0, t1, cell: 0 }).is_err(),
            }
        });
        if full {
            return Err(BcdcError::TooManyIntervals);
        }
        // overlap degrees and (for degree 1) the partner
        let mut cur_deg = [0u16; MAX_SLICE_INTERVALS];
        let mut cur_partner = [0u16; MAX_SLICE_INTERVALS];
        let mut prev_deg = [0u16; MAX_SLICE_INTERVALS];
        for (ci, c) in cur.iter().enumerate() {
            for (pi, p) in prev.iter().enumerate() {
                if overlaps(c, p) {
                    cur_deg[ci] += 1;
                    cur_partner[ci] = pi as u16;
                    prev_deg[pi] += 1;
                }
            }
        }
        let continues = |ci: usize| cur_deg[ci] == 1 && prev_deg[cur_partner[ci] as usize] == 1;
        let mut opened_open = [false; MAX_SLICE_INTERVALS];
        for ci in 0..cur.len() {
            if continues(ci) {
                cur[ci].cell = prev[cur_partner[ci] as usize].cell;
                continue;
            }
            let id = next_cell;
            next_cell += 1;
            if id >= MAX_CELLS {
                return Err(BcdcError::TooManyCells);
            }
            cur[ci].cell = id as u16;
            if let Some((cells, adj)) = build.as_mut() {
                for p in prev.iter().filter(|p| overlaps(&cur[ci], p)) {
                    adj.push((p.cell, id as u16)).map_err(|_| BcdcError::TooManyAdjacencies)?;
                }
                // open side: the previous slice's overlapping intervals cover this one
                let open = cur_deg[ci] > 0
                    && covered_by(&cur[ci], prev.iter().filter(|p| overlaps(&cur[ci], p)));
                opened_open[ci] = open;
                let _ = cells.push(Cell { first: j, last: j, open_first: open, ..Cell::default() });
            }
        }
        if let Some((cells, _)) = build.as_mut() {
            for (pi, p) in prev.iter().enumerate() {
                let continued = prev_deg[pi] == 1
                    && cur.iter().enumerate().any(|(ci, c)| continues(ci) && c.cell == p.cell);
                if continued || prev_deg[pi] == 0 {
                    continue;
                }
                let any_open =
                    cur.iter().enumerate().any(|(ci, c)| opened_open[ci] && overlaps(c, p));
                cells[p.cell as usize].open_last =
                    !any_open && covered_by(p, cur.iter().filter(|c| overlaps(c, p)));
            }
            for c in cur.iter() {
                cells[c.cell as usize].last = j;
            }
        }
        for c in cur.iter() {
            on_interval(j, c.cell as usize, &runs[c.r0 as usize..c.r1 as usize]);
        }
        prev = cur;
    }
    Ok(())
}

/// Traversal of a cell of `n` lanes in orientation `o` (bit 0: from the last lane, bit 1: the
/// first lane driven b to a): the `k`-th lane driven and whether it is reversed.
fn lane_at(n: u32, o: u8, k: u32) -> (u32, bool) {
    let idx = if o & 1 == 1 { n - 1 - k } else { k };
    let rev = ((o >> 1) & 1 == 1) ^ (k & 1 == 1);
    (idx, rev)
}

/// Corner code (0..4) of lane `idx` end `b`.
fn corner_code(idx: u32, end_b: bool) -> u8 {
    (if idx == 0 { 0 } else { 2 }) + end_b as u8
}

fn entry_code(n: u32, o: u8) -> u8 {
    let (idx, rev) = lane_at(n, o, 0);
    corner_code(idx, rev)
}

fn exit_code(n: u32, o: u8) -> u8 {
    let (idx, rev) = lane_at(n, o, n - 1);
    corner_code(idx, !rev)
}

/// Calls `f(segment, reversed)` for the segments of `cell` in the order orientation `o` drives
/// them: lane by lane (the lanes of a cell are told apart by their `line`), alternating.
fn drive(cell: &Cell, segs: &[MainSegment], o: u8, mut f: impl FnMut(u32, bool)) {
    let (start, end) = (cell.offset as usize, (cell.offset + cell.nsegs) as usize);
    let backwards = o & 1 == 1;
    let mut i = if backwards { end } else { start };
    for k in 0..cell.lanes {
        let (s, e) = if backwards {
            let e = i;
            let mut s = e - 1;
            while s > start && segs[s - 1].line == segs[e - 1].line {
                s -= 1;
            }
            i = s;
            (s, e)
        } else {
            let s = i;
            let mut e = s + 1;
            while e < end && segs[e].line == segs[s].line {
                e += 1;
            }
            i = e;
            (s, e)
        };
        if ((o >> 1) & 1 == 1) ^ (k & 1 == 1) {
            (s..e).rev().for_each(|x| f(x as u32, true));
        } else {
            (s..e).for_each(|x| f(x as u32, false));
        }
    }
}

/// The link-cost cache over the caller's scratch: open addressing, `[key, value bits]` pairs.
struct CostCache<'s, 'f, F> {
    table: &'s mut [u32],
    mask: usize,
    cost: &'f mut F,
    calls: u32,
}

/// Probes per lookup.
const CACHE_PROBES: usize = 8;

impl<'s, 'f, F: FnMut(Point, Point) -> f32> CostCache<'s, 'f, F> {
    fn new(scratch: &'s mut [u32], cost: &'f mut F) -> Self {
        let entries = scratch.len() / 2;
        let cap =
            if entries == 0 { 0 } else { 1usize << (usize::BITS - 1 - entries.leading_zeros()) };
        let table = &mut scratch[..2 * cap];
        table.fill(0);
        CostCache { table, mask: cap.wrapping_sub(1), cost, calls: 0 }
    }

    /// Routed cost between points `p` (id `pi`) and `q` (id `qi`), symmetric.
    fn get(&mut self, pi: u32, p: Point, qi: u32, q: Point) -> f32 {
        let (lo, hi, a, b) = if pi <= qi { (pi, qi, p, q) } else { (qi, pi, q, p) };
        if self.table.is_empty() {
            self.calls += 1;
            return (self.cost)(a, b);
        }
        let key = (lo << 13 | hi) + 1;
        let h = (key.wrapping_mul(0x9e37_79b1) as usize) & self.mask;
        let mut slot = h;
        for i in 0..CACHE_PROBES {
            let s = (h + i) & self.mask;
            let k = self.table[2 * s];
            if k == key {
                return f32::from_bits(self.table[2 * s + 1]);
            }
            if k == 0 {
                slot = s;
                break;
            }
        }
        self.calls += 1;
        let v = (self.cost)(a, b);
        self.table[2 * slot] = key;
        self.table[2 * slot + 1] = v.to_bits();
        v
    }
}

/// The cells with lanes, their corner points, and the tour over them.
struct Tour<'c> {
    cells: &'c Cells,
    start: Point,
    /// Cell per position.
    order: Vec<u16, MAX_CELLS>,
    /// Orientation per position.
    ori: Vec<u8, MAX_CELLS>,
    /// Link cost into each position (from the previous exit, or the start).
    link: Vec<f32, MAX_CELLS>,
}

impl Tour<'_> {
    fn corner(&self, c: u16, code: u8) -> Point {
        self.cells[c as usize].corners[code as usize]
    }

    fn entry(&self, c: u16, o: u8) -> (u32, Point) {
        let code = entry_code(self.cells[c as usize].lanes, o);
        (c as u32 * 4 + code as u32, self.corner(c, code))
    }

    fn exit(&self, c: u16, o: u8) -> (u32, Point) {
        let code = exit_code(self.cells[c as usize].lanes, o);
        (c as u32 * 4 + code as u32, self.corner(c, code))
    }

    fn internal(&self, c: u16, o: u8) -> f32 {
        self.cells[c as usize].internal[o as usize]
    }

    fn rev(&self, c: u16, o: u8) -> u8 {
        self.cells[c as usize].rev[o as usize]
    }

    /// Exit of position `i - 1`, or the start for `i == 0`.
    fn exit_before(&self, i: usize) -> (u32, Point) {
        if i == 0 {
            (START_ID, self.start)
        } else {
            self.exit(self.order[i - 1], self.ori[i - 1])
        }
    }

    fn len(&self) -> usize {
        self.order.len()
    }

    fn total<F: FnMut(Point, Point) -> f32>(&mut self, cache: &mut CostCache<'_, '_, F>) -> f32 {
        let mut t = 0.0;
        for i in 0..self.len() {
            let (pi, p) = self.exit_before(i);
            let (qi, q) = self.entry(self.order[i], self.ori[i]);
            let l = cache.get(pi, p, qi, q);
            self.link[i] = l;
            t += l + self.internal(self.order[i], self.ori[i]);
        }
        t
    }
}

/// Greedy construction from the start: the cheapest next cell among the nearest unvisited ones
/// and the unvisited neighbours (in the adjacency graph) of the current cell.
fn greedy<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    adj: &Adjacency,
    with_lanes: &[u16],
    cache: &mut CostCache<'_, '_, F>,
) {
    let mut visited = [false; MAX_CELLS];
    let mut cur: (u32, Point) = (START_ID, tour.start);
    let mut cur_cell: Option<u16> = None;
    for _ in 0..with_lanes.len() {
        let mut cand: Vec<(f32, u16), { NEAREST_CANDIDATES + 16 }> = Vec::new();
        for &c in with_lanes.iter().filter(|&&c| !visited[c as usize]) {
            let d = (0..4).map(|code| cur.1.dist(tour.corner(c, code))).fold(f32::MAX, f32::min);
            if cand.len() < NEAREST_CANDIDATES {
                let _ = cand.push((d, c));
            } else if let Some(w) = cand.iter_mut().max_by(|x, y| x.0.total_cmp(&y.0)) {
                if d < w.0 {
                    *w = (d, c);
                }
            }
        }
        if let Some(cc) = cur_cell {
            for &(p, q) in adj.iter() {
                let other = if p == cc {
                    q
                } else if q == cc {
                    p
                } else {
                    continue;
                };
                if tour.cells[other as usize].lanes > 0
                    && !visited[other as usize]
                    && !cand.iter().any(|x| x.1 == other)
                    && cand.push((0.0, other)).is_err()
                {
                    break;
                }
            }
        }
        // (cell, orientation) by straight-line lower bound, evaluated cheapest first
        let mut options: Vec<(f32, u16, u8), { 4 * (NEAREST_CANDIDATES + 16) }> = Vec::new();
        for &(_, c) in cand.iter() {
            for o in 0..4u8 {
                let _ = options.push((cur.1.dist(tour.entry(c, o).1) + tour.internal(c, o), c, o));
            }
        }
        options.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        // the first option stands unless a cheaper one is found (costs may be infinite)
        let (_, c0, o0) = options[0];
        let mut best = (f32::MAX, c0, o0, f32::MAX);
        for &(lb, c, o) in options.iter() {
            if lb >= best.0 {
                break;
            }
            let (qi, q) = tour.entry(c, o);
            let l = cache.get(cur.0, cur.1, qi, q);
            let v = l + tour.internal(c, o);
            if v < best.0 {
                best = (v, c, o, l);
            }
        }
        if best.3 == f32::MAX {
            let (qi, q) = tour.entry(c0, o0);
            best.3 = cache.get(cur.0, cur.1, qi, q);
        }
        let (_, c, o, l) = best;
        visited[c as usize] = true;
        let _ = tour.order.push(c);
        let _ = tour.ori.push(o);
        let _ = tour.link.push(l);
        cur = tour.exit(c, o);
        cur_cell = Some(c);
    }
}

/// 2-opt with reversal of the cells in between; returns `true` on an improvement.
fn two_opt<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    cache: &mut CostCache<'_, '_, F>,
) -> bool {
    let m = tour.len();
    let mut improved = false;
    for i in 0..m {
        for j in i + 1..m {
            let (pi, p) = tour.exit_before(i);
            // after reversal: position i is cell j reversed, position j is cell i reversed
            let (ci, oi) = (tour.order[i], tour.ori[i]);
            let (cj, oj) = (tour.order[j], tour.ori[j]);
            let (ni, n_in) = tour.entry(cj, tour.rev(cj, oj));
            let (xi, x_out) = tour.exit(ci, tour.rev(ci, oi));
            let old = tour.link[i] + if j + 1 < m { tour.link[j + 1] } else { 0.0 };
            let next = (j + 1 < m).then(|| tour.entry(tour.order[j + 1], tour.ori[j + 1]));
            let lb = p.dist(n_in) + next.map_or(0.0, |(_, q)| x_out.dist(q));
            if lb >= old - EPS {
                continue;
            }
            let new_in = cache.get(pi, p, ni, n_in);
            let new_out = next.map_or(0.0, |(qi, q)| cache.get(xi, x_out, qi, q));
            if new_in + new_out < old - EPS {
                tour.order[i..=j].reverse();
                tour.ori[i..=j].reverse();
                for k in i..=j {
                    tour.ori[k] = tour.rev(tour.order[k], tour.ori[k]);
                }
                tour.link[i + 1..=j].reverse();
                tour.link[i] = new_in;
                if j + 1 < m {
                    tour.link[j + 1] = new_out;
                }
                improved = true;
            }
        }
    }
    improved
}

/// Or-opt: moves a chain of up to [`OR_OPT_CHAIN`] cells elsewhere, either way round.
fn or_opt<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    cache: &mut CostCache<'_, '_, F>,
) -> bool {
    let m = tour.len();
    let mut improved = false;
    for len in 1..=OR_OPT_CHAIN.min(m.saturating_sub(1)) {
        let mut i = 0;
        while i + len <= m {
            let e = i + len; // chain is i..e
                             // removal: link into i, link into e (if any), replaced by prev(i) -> entry(e)
            let (pi, p) = tour.exit_before(i);
            let after = (e < m).then(|| tour.entry(tour.order[e], tour.ori[e]));
            let bridge_lb = after.map_or(0.0, |(_, q)| p.dist(q));
            let removed = tour.link[i] + if e < m { tour.link[e] } else { 0.0 };
            if removed - bridge_lb <= EPS {
                i += 1;
                continue;
            }
            let mut bridge: Option<f32> = None;
            let (fc, fo) = (tour.order[i], tour.ori[i]);
            let (lc_, lo_) = (tour.order[e - 1], tour.ori[e - 1]);
            // chain ends, forward and reversed: (entry, exit)
            let fwd = (tour.entry(fc, fo), tour.exit(lc_, lo_));
            let bwd = (tour.entry(lc_, tour.rev(lc_, lo_)), tour.exit(fc, tour.rev(fc, fo)));
            let mut best: Option<(f32, usize, bool, f32, f32)> = None;
            // insert between positions q-1 and q of the tour without the chain (q in 0..=m, q
            // not inside i..=e)
            for q in (0..=m).filter(|&q| q <= i || q > e) {
                let (ai, a) = if q == 0 {
                    (START_ID, tour.start)
                } else {
                    tour.exit(tour.order[q - 1], tour.ori[q - 1])
                };
                let b = (q < m).then(|| tour.entry(tour.order[q], tour.ori[q]));
                let old_link = if q < m { tour.link[q] } else { 0.0 };
                if q == i {
                    continue; // same place (or only the direction changes, done by 2-opt)
                }
                for (dir, ((ei, ep), (xi, xp))) in [(false, fwd), (true, bwd)] {
                    let lb = a.dist(ep) + b.map_or(0.0, |(_, bp)| xp.dist(bp)) - old_link;
                    let bridge_v = bridge.unwrap_or(bridge_lb);
                    if bridge_v - removed + lb >= -EPS
                        || best.is_some_and(|bb| bridge_v - removed + lb >= bb.0)
                    {
                        continue;
                    }
                    let bv = match bridge {
                        Some(v) => v,
                        None => {
                            let v = after.map_or(0.0, |(qi, qp)| cache.get(pi, p, qi, qp));
                            bridge = Some(v);
                            v
                        }
                    };
                    let l_in = cache.get(ai, a, ei, ep);
                    let l_out = b.map_or(0.0, |(bi, bp)| cache.get(xi, xp, bi, bp));
                    let delta = bv - removed + l_in + l_out - old_link;
                    if delta < -EPS && best.is_none_or(|bb| delta < bb.0) {
                        best = Some((delta, q, dir, l_in, l_out));
                    }
                }
            }
            if let Some((_, q, dir, _, _)) = best {
                move_chain(tour, i, len, q, dir);
                improved = true;
                // links are recomputed by the caller's next total(); keep them valid now
                let _ = tour_links(tour, cache);
            } else {
                i += 1;
            }
        }
    }
    improved
}

/// Moves the chain `i..i+len` to before position `q` (of the tour before the move), reversed
/// if `reverse`.
fn move_chain(tour: &mut Tour, i: usize, len: usize, q: usize, reverse: bool) {
    let mut chain: Vec<(u16, u8), OR_OPT_CHAIN> = Vec::new();
    for k in i..i + len {
        let _ = chain.push((tour.order[k], tour.ori[k]));
    }
    if reverse {
        chain.reverse();
        for x in chain.iter_mut() {
            x.1 = tour.rev(x.0, x.1);
        }
    }
    let m = tour.len();
    let mut order: Vec<u16, MAX_CELLS> = Vec::new();
    let mut ori: Vec<u8, MAX_CELLS> = Vec::new();
    for k in 0..=m {
        if k == q {
            for &(c, o) in chain.iter() {
                let _ = order.push(c);
                let _ = ori.push(o);
            }
        }
        if k < m && !(i..i + len).contains(&k) {
            let _ = order.push(tour.order[k]);
            let _ = ori.push(tour.ori[k]);
        }
    }
    tour.order = order;
    tour.ori = ori;
}

fn tour_links<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    cache: &mut CostCache<'_, '_, F>,
) -> f32 {
    tour.total(cache)
}

/// Exact best orientations for the current order (dynamic programming over the four corner
/// choices per cell); returns `true` if it changed anything for the better.
fn best_orientations<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    cache: &mut CostCache<'_, '_, F>,
) -> bool {
    let m = tour.len();
    if m == 0 {
        return false;
    }
    let before = tour.total(cache);
    // back[i][o]: best orientation of position i-1 given o at i
    let mut back = [[0u8; 4]; MAX_CELLS];
    let mut acc = [0f32; 4];
    let c0 = tour.order[0];
    for o in 0..4u8 {
        let (qi, q) = tour.entry(c0, o);
        acc[o as usize] = cache.get(START_ID, tour.start, qi, q) + tour.internal(c0, o);
    }
    for (i, back_i) in back.iter_mut().enumerate().take(m).skip(1) {
        let (cp, c) = (tour.order[i - 1], tour.order[i]);
        let mut nacc = [f32::MAX; 4];
        for o in 0..4u8 {
            let (qi, q) = tour.entry(c, o);
            for po in 0..4u8 {
                let (pi, p) = tour.exit(cp, po);
                if acc[po as usize] + p.dist(q) >= nacc[o as usize] {
                    continue;
                }
                let v = acc[po as usize] + cache.get(pi, p, qi, q);
                if v < nacc[o as usize] {
                    nacc[o as usize] = v;
                    back_i[o as usize] = po;
                }
            }
            nacc[o as usize] += tour.internal(c, o);
        }
        acc = nacc;
    }
    let mut o = (0..4u8).min_by(|&x, &y| acc[x as usize].total_cmp(&acc[y as usize])).unwrap_or(0);
    if acc[o as usize] >= before - EPS {
        return false;
    }
    for i in (0..m).rev() {
        tour.ori[i] = o;
        o = back[i][o as usize];
    }
    tour.total(cache);
    true
}

/// Steps 1 and 2: the cells (and their adjacency) of the sweep at `sweep_angle`, and their lanes
/// in `segs` (cell by cell, from each cell's `offset`). Returns the number of lanes.
#[allow(clippy::too_many_arguments)]
fn decompose(
    space: &Space,
    ext: &RowExtents,
    b: f32,
    sweep_angle: f32,
    segs: &mut [MainSegment],
    visits_cap: usize,
    cells: &mut Cells,
    adj: &mut Adjacency,
) -> Result<usize, BcdcError> {
    let region = &space.region;
    let bx = region_box(ext);
    let fine = Beam::new(ext, sweep_angle, SLICE_STEP);
    // lanes at most b apart: at most this many slices
    let max_gap = (libm::floorf(b / fine.spacing) as i64).max(1);

    // 1. decomposition
    sweep(region, bx, &fine, Some((&mut *cells, &mut *adj)), |_, _, _| {})?;

    // 2. lanes: count their body-clear pieces, then write them cell by cell. A lane whose
    // slice is nowhere body-clear has no piece: the cell counts only the lanes that have one
    // (`lanes`), its segments keep the lane numbers of the plan (`line0 + i`).
    let mut last_lane = [u32::MAX; MAX_CELLS];
    sweep(region, bx, &fine, None, |j, c, runs| {
        let cell = &mut cells[c];
        if let Some(i) = LanePlan::of(cell, max_gap).lane_on(j as i64) {
            let before = cell.nsegs;
            for &(a, b) in runs {
                lane_pieces(space, &fine, j, a, b, |_, _| cell.nsegs += 1);
            }
            if cell.nsegs > before && last_lane[c] != i {
                last_lane[c] = i;
                cell.lanes += 1;
            }
        }
    })?;
    let (mut total, mut line) = (0u32, 0u32);
    for c in cells.iter_mut() {
        c.offset = total;
        total += c.nsegs;
        c.line0 = line;
        line += LanePlan::of(c, max_gap).count() + 1;
    }
    let needed = total as usize;
    if needed > segs.len() || needed > visits_cap {
        return Err(BcdcError::SegmentsFull { needed, capacity: segs.len().min(visits_cap) });
    }
    let mut fill = [0u32; MAX_CELLS];
    sweep(region, bx, &fine, None, |j, c, runs| {
        let cell = &cells[c];
        if let Some(i) = LanePlan::of(cell, max_gap).lane_on(j as i64) {
            for &(a, b) in runs {
                lane_pieces(space, &fine, j, a, b, |a, b| {
                    segs[(cell.offset + fill[c]) as usize] =
                        MainSegment { a, b, line: cell.line0 + i };
                    fill[c] += 1;
                });
            }
        }
    })?;
    for c in cells.iter_mut() {
        if c.lanes == 0 {
            continue;
        }
        let block = &segs[c.offset as usize..(c.offset + c.nsegs) as usize];
        let first_line = block[0].line;
        let last_line = block[block.len() - 1].line;
        let first_end = block.iter().rposition(|s| s.line == first_line).unwrap_or(0);
        let last_start = block.iter().position(|s| s.line == last_line).unwrap_or(0);
        c.corners = [block[0].a, block[first_end].b, block[last_start].a, block[block.len() - 1].b];
        for o in 0..4u8 {
            let mut t = 0.0;
            let mut prev: Option<Point> = None;
            drive(c, segs, o, |x, rev| {
                let s = segs[x as usize];
                let (en, ex) = if rev { (s.b, s.a) } else { (s.a, s.b) };
                if let Some(p) = prev {
                    t += p.dist(en);
                }
                prev = Some(ex);
            });
            c.internal[o as usize] = t;
            let (e, x) = (entry_code(c.lanes, o), exit_code(c.lanes, o));
            c.rev[o as usize] = (0..4u8)
                .find(|&r| entry_code(c.lanes, r) == x && exit_code(c.lanes, r) == e)
                .unwrap_or(o);
        }
    }

    Ok(needed)
}

/// Decomposes `region` into cells for a sweep whose lanes run at `sweep_angle`, orders the cells,
/// writes every cell's lanes to `segs` and the visiting order to `visits`.
#[allow(clippy::too_many_arguments)]
pub fn bcdc_order<F: FnMut(Point, Point) -> f32>(
    space: &Space,
    ext: &RowExtents,
    b: f32,
    sweep_angle: f32,
    start: Point,
    segs: &mut [MainSegment],
    visits: &mut [Visit],
    scratch: &mut [u32],
    link_cost: &mut F,
) -> Result<BcdcResult, BcdcError> {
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
        return Ok(result);
    }
    let mut cells: Cells = Vec::new();
    let mut adj: Adjacency = Vec::new();
    let needed = decompose(space, ext, b, sweep_angle, segs, visits.len(), &mut cells, &mut adj)?;

    // 3. cell order
    let with_lanes: Vec<u16, MAX_CELLS> =
        cells.iter().enumerate().filter(|(_, c)| c.lanes > 0).map(|(i, _)| i as u16).collect();
    let mut cache = CostCache::new(scratch, link_cost);
    let mut tour =
        Tour { cells: &cells, start, order: Vec::new(), ori: Vec::new(), link: Vec::new() };
    greedy(&mut tour, &adj, &with_lanes, &mut cache);
    let mut cost = tour.total(&mut cache);
    for _ in 0..MAX_ROUNDS {
        let mut improved = two_opt(&mut tour, &mut cache);
        improved |= or_opt(&mut tour, &mut cache);
        improved |= best_orientations(&mut tour, &mut cache);
        let now = tour.total(&mut cache);
        if !improved || now >= cost - EPS {
            cost = cost.min(now);
            break;
        }
        cost = now;
    }
    let lanes_len: f32 = segs[..needed].iter().map(|s| s.length()).sum();

    // visits: all lanes of a cell consecutive, alternating
    let mut n = 0usize;
    for (pos, &c) in tour.order.iter().enumerate() {
        drive(&cells[c as usize], segs, tour.ori[pos], |segment, reversed| {
            visits[n] = Visit { segment, reversed };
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
    result.link_evaluations = cache.calls;
    Ok(result)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::{plane_words, BitPlaneMut};
    use crate::grid::cspace::testing::{region_space, Storage};
    use core::f32::consts::PI;
    use std::vec;
    use std::vec::Vec as StdVec;

    fn plane(w: usize, h: usize, f: impl Fn(i32, i32) -> bool) -> StdVec<u64> {
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                p.set(x, y, f(x, y));
            }
        }
        words
    }

    struct Out {
        res: BcdcResult,
        segs: StdVec<MainSegment>,
        visits: StdVec<Visit>,
    }

    fn run(words: &[u64], w: usize, h: usize, b: f32, angle: f32, start: Point) -> Out {
        let region = BitPlane::new(w, h, words).unwrap();
        let mut buf = vec![0u32; h];
        let ext = RowExtents::compute(&region, &mut buf);
        let mut segs = vec![MainSegment::default(); 4096];
        let mut visits = vec![Visit::default(); 4096];
        let mut scratch = vec![0u32; 1 << 14];
        let mut cost = |p: Point, q: Point| p.dist(q);
        let mut st = Storage::new(&region);
        let space = region_space(&mut st, region);
        let res = bcdc_order(
            &space,
            &ext,
            b,
            angle,
            start,
            &mut segs,
            &mut visits,
            &mut scratch,
            &mut cost,
        )
        .unwrap();
        segs.truncate(res.segments);
        visits.truncate(res.segments);
        Out { res, segs, visits }
    }

    /// Rectangle 10..190 x 10..110 with the square hole 80..120 x 40..80.
    fn ring(x: i32, y: i32) -> bool {
        (10..190).contains(&x)
            && (10..110).contains(&y)
            && !((80..120).contains(&x) && (40..80).contains(&y))
    }

    #[test]
    fn rectangle_with_a_hole_has_four_cells() {
        for angle in [0.0, PI / 2.0] {
            let words = plane(200, 120, ring);
            let out = run(&words, 200, 120, 17.0, angle, Point::new(11.0, 11.0));
            assert_eq!(out.res.cells, 4, "angle {angle}: {:?}", out.res);
            assert_eq!(out.res.adjacencies, 4, "angle {angle}");
            assert_eq!(out.res.cells_with_lanes, 4);
        }
    }

    #[test]
    fn pixel_staircase_parallel_to_the_slice_makes_no_cells() {
        // a square turned by 45 degrees, swept along its sides: one cell, lanes about b apart
        let (w, h) = (200usize, 200usize);
        let f = |x: i32, y: i32| (x - 100).abs() + (y - 100).abs() < 80;
        let words = plane(w, h, f);
        for angle in [PI / 4.0, 3.0 * PI / 4.0] {
            let out = run(&words, w, h, 17.0, angle, Point::new(100.0, 25.0));
            assert!(out.res.cells <= 3, "angle {angle}: {:?}", out.res);
            // side 80 * sqrt 2 = 113 px: 8 gaps of at most 17 px
            assert!((8..=10).contains(&out.res.lanes), "angle {angle}: {:?}", out.res);
        }
    }

    #[test]
    fn lanes_cover_the_region() {
        // a rectangle with a square hole and a round hole, lanes at an odd angle too
        let (w, h) = (220usize, 160usize);
        let f = |x: i32, y: i32| {
            let round = (x - 160) * (x - 160) + (y - 100) * (y - 100) < 22 * 22;
            (8..212).contains(&x)
                && (8..152).contains(&y)
                && !((50..90).contains(&x) && (40..70).contains(&y))
                && !round
        };
        let words = plane(w, h, f);
        for angle in [0.0, PI / 2.0, 0.3] {
            let out = run(&words, w, h, 17.0, angle, Point::new(9.0, 9.0));
            let r = 8.5 + 0.75;
            let (mut total, mut near) = (0, 0);
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    if !f(x, y) {
                        continue;
                    }
                    total += 1;
                    let c = Point::pixel_centre(x as usize, y as usize);
                    if out
                        .segs
                        .iter()
                        .any(|s| crate::geometry::dist_point_segment(c, s.a, s.b) <= r)
                    {
                        near += 1;
                    }
                }
            }
            // the ISOC beam at the same angle, for reference: the same slivers at slanted walls
            let region = BitPlane::new(w, h, &words).unwrap();
            let mut buf = vec![0u32; h];
            let ext = RowExtents::compute(&region, &mut buf);
            let mut isoc = vec![MainSegment::default(); 4096];
            let mut st = Storage::new(&region);
            let space = region_space(&mut st, region);
            let k = crate::segments::cut_main_segments(
                &space,
                &ext,
                &Beam::new(&ext, angle, 17.0),
                &mut isoc,
            )
            .unwrap();
            let mut near_isoc = 0;
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    let c = Point::pixel_centre(x as usize, y as usize);
                    if f(x, y)
                        && isoc[..k]
                            .iter()
                            .any(|s| crate::geometry::dist_point_segment(c, s.a, s.b) <= r)
                    {
                        near_isoc += 1;
                    }
                }
            }
            let share = near as f64 / total as f64;
            std::println!("angle {angle}: bcdc {near}, isoc {near_isoc} of {total}");
            assert!(
                share > 0.99 && near + total / 500 >= near_isoc,
                "angle {angle}: {near} (isoc {near_isoc}) of {total}"
            );
            // every lane inside the region
            let region = BitPlane::new(w, h, &words).unwrap();
            for s in &out.segs {
                let n = (s.length() * 2.0) as usize + 1;
                for i in 0..=n {
                    let (x, y) = s.a.lerp(s.b, i as f32 / n as f32).pixel();
                    assert!(region.get(x, y), "lane {s:?} leaves the region");
                }
            }
        }
    }

    #[test]
    fn order_visits_every_cell_once_with_alternating_lanes() {
        let (w, h) = (300usize, 200usize);
        // several holes: many cells
        let f = |x: i32, y: i32| {
            let hole = |cx: i32, cy: i32, r: i32| (x - cx) * (x - cx) + (y - cy) * (y - cy) < r * r;
            (5..295).contains(&x)
                && (5..195).contains(&y)
                && !hole(60, 60, 20)
                && !hole(150, 120, 30)
                && !hole(240, 50, 15)
                && !hole(230, 150, 25)
                && !((100..110).contains(&x) && (5..90).contains(&y))
        };
        let words = plane(w, h, f);
        for angle in [0.0, PI / 2.0] {
            let out = run(&words, w, h, 17.0, angle, Point::new(6.0, 6.0));
            assert!(out.res.cells >= 8, "{:?}", out.res);
            // every lane exactly once
            let mut seen = vec![false; out.res.segments];
            for v in &out.visits {
                assert!(!seen[v.segment as usize]);
                seen[v.segment as usize] = true;
            }
            assert!(seen.iter().all(|&s| s));
            // the cells' lane blocks, from the decomposition itself
            let region = BitPlane::new(w, h, &words).unwrap();
            let mut buf = vec![0u32; h];
            let ext = RowExtents::compute(&region, &mut buf);
            let mut segs = vec![MainSegment::default(); 4096];
            let (mut cells, mut adj) = (Cells::new(), Adjacency::new());
            let mut st = Storage::new(&region);
            let space = region_space(&mut st, region);
            let n = decompose(&space, &ext, 17.0, angle, &mut segs, 4096, &mut cells, &mut adj)
                .unwrap();
            assert_eq!(n, out.res.segments);
            assert!(segs[..n]
                .iter()
                .zip(&out.segs)
                .all(|(p, q)| p.a == q.a && p.b == q.b && p.line == q.line));
            let cell_of = |seg: u32| {
                cells.iter().position(|c| (c.offset..c.offset + c.nsegs).contains(&seg)).unwrap()
            };
            let line = |v: &Visit| out.segs[v.segment as usize].line;
            let mut entered = vec![0; cells.len()];
            let mut k = 0;
            while k < out.visits.len() {
                let c = cell_of(out.visits[k].segment);
                entered[c] += 1;
                let block = &out.visits[k..k + cells[c].nsegs as usize];
                let mut lanes = 1;
                for pair in block.windows(2) {
                    assert_eq!(cell_of(pair[1].segment), c, "lanes of cell {c} not consecutive");
                    if line(&pair[0]) == line(&pair[1]) {
                        // pieces of one lane: same direction, in order
                        assert_eq!(pair[0].reversed, pair[1].reversed);
                        let step = pair[1].segment as i64 - pair[0].segment as i64;
                        assert_eq!(step, if pair[0].reversed { -1 } else { 1 });
                    } else {
                        lanes += 1;
                        assert_eq!((line(&pair[1]) as i64 - line(&pair[0]) as i64).abs(), 1);
                        assert_ne!(
                            pair[0].reversed, pair[1].reversed,
                            "lanes of cell {c} do not alternate"
                        );
                    }
                }
                assert_eq!(lanes, cells[c].lanes, "cell {c} skips a lane");
                k += block.len();
            }
            for (c, &e) in entered.iter().enumerate() {
                assert_eq!(e, (cells[c].lanes > 0) as i32, "cell {c} entered {e} times");
            }
            let runs = entered.iter().sum::<i32>() as u32;
            assert_eq!(runs, out.res.cells_with_lanes, "angle {angle}");
        }
    }

    #[test]
    fn lane_plan_spacing() {
        for (first, last, of, ol) in [
            (0u32, 0u32, false, false),
            (0, 40, false, false),
            (5, 5, true, false),
            (3, 60, true, true),
            (0, 17, true, true),
            (0, 100, false, true),
        ] {
            let c = Cell { first, last, open_first: of, open_last: ol, ..Cell::default() };
            let p = LanePlan::of(&c, 17);
            let mut lanes = StdVec::new();
            for j in first..=last {
                if let Some(i) = p.lane_on(j as i64) {
                    assert_eq!(i as usize, lanes.len());
                    lanes.push(j as i64);
                }
            }
            assert_eq!(lanes.len() as u32, p.count());
            // gaps between lanes, and to the walls / neighbour lanes, at most 17 slices
            let lo = if of { first as i64 - 1 } else { first as i64 };
            let hi = if ol { last as i64 + 1 } else { last as i64 };
            let mut ends = StdVec::new();
            if of {
                ends.push(lo);
            }
            ends.extend(lanes.iter().copied());
            if ol {
                ends.push(hi);
            }
            if !of {
                assert_eq!(ends.first(), Some(&lo));
            }
            if !ol {
                assert_eq!(ends.last(), Some(&hi));
            }
            for w in ends.windows(2) {
                assert!(w[1] - w[0] <= 17 && w[1] > w[0], "{first}..{last}: {ends:?}");
            }
        }
    }

    /// End to end on the ten maps of `maps/` (release: `cargo test -p isoc-core --release
    /// --lib bcdc::tests::maps_end -- --ignored --nocapture`): BCDC through `plan` (coverage
    /// at least 99.5 %, nothing skipped), its length against `auto`'s. Environment: `BCDC_MAP`
    /// (name filter), `BCDC_ANGLES` (comma-separated forced BCDC angles, degrees),
    /// `BCDC_NO_AUTO`, `BCDC_AUTO_ANGLE` (force ISOC's angle), `BCDC_DUMP` (directory for PNG
    /// pictures: covered grey, uncovered red, lanes blue, links green).
    #[test]
    #[ignore]
    fn maps_end_to_end() {
        use crate::plan::{plan, Approach, PlanParams, Waypoint};
        use crate::workspace::{Workspace, WorkspaceLayout};
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
        let mut maps: StdVec<_> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        maps.retain(|p| p.extension().is_some_and(|e| e == "png"));
        maps.sort();
        let only = std::env::var("BCDC_MAP").ok();
        let angles: StdVec<Option<f32>> = match std::env::var("BCDC_ANGLES") {
            Ok(v) => v.split(',').map(|a| Some(a.parse().unwrap())).collect(),
            Err(_) => vec![None],
        };
        let (mut sum_b, mut sum_a) = (0.0, 0.0);
        let mut failures: StdVec<std::string::String> = StdVec::new();
        for path in maps {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
                continue;
            }
            let img = image::open(&path).unwrap().to_luma8();
            let (w, h) = (img.width() as usize, img.height() as usize);
            let mut words = vec![0u64; plane_words(w, h)];
            let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
            for (x, y, px) in img.enumerate_pixels() {
                p.set(x as i32, y as i32, px.0[0] >= 128);
            }
            let map = BitPlane::new(w, h, &words).unwrap();
            let layout = WorkspaceLayout::for_map(w, h, 17.0);
            let mut ww = vec![0u64; layout.words];
            let mut segs = vec![MainSegment::default(); layout.segments];
            let mut visits = vec![Visit::default(); layout.segments];
            let mut ints = vec![0u32; layout.ints];
            let mut out = vec![Waypoint::default(); layout.max_waypoints];
            let mut lens = StdVec::new();
            let mut runs: StdVec<(Approach, Option<f32>)> =
                angles.iter().map(|&a| (Approach::Bcdc, a)).collect();
            if std::env::var("BCDC_NO_AUTO").is_err() {
                // BCDC_AUTO_ANGLE: ISOC at a forced angle (e.g. BCDC's) instead of auto's choice
                let forced = std::env::var("BCDC_AUTO_ANGLE").ok().map(|a| a.parse().unwrap());
                runs.push((Approach::Auto, forced));
            }
            for (approach, angle_deg) in runs {
                let mut ws =
                    Workspace::new(&layout, &mut ww, &mut segs, &mut visits, &mut ints).unwrap();
                let params = PlanParams { approach, angle_deg, ..PlanParams::default() };
                let t = std::time::Instant::now();
                let s = plan(&map, &params, &mut ws, &mut out).expect("plan");
                let ms = t.elapsed().as_secs_f64() * 1e3;
                std::println!(
                    "{name:<18} {:<5} angle {:6.1} len {:8.0} main {:7.0} aux {:7.0} cov {:6.2} % lanes {:4} targets {:4} skipped {} {:7.0} ms",
                    approach.name(),
                    s.angle_rad.to_degrees(),
                    s.stats.length_px,
                    s.stats.main_length_px,
                    s.stats.aux_length_px,
                    s.stats.coverage_pct,
                    s.stats.main_segments,
                    s.stats.extra_targets,
                    s.stats.skipped,
                    ms
                );
                if s.stats.coverage_pct < 99.5 || s.stats.skipped > 0 {
                    failures.push(std::format!(
                        "{name} {}: coverage {} skipped {}",
                        approach.name(),
                        s.stats.coverage_pct,
                        s.stats.skipped
                    ));
                }
                lens.push(s.stats.length_px);
                if let Ok(dir) = std::env::var("BCDC_DUMP") {
                    // picture: obstacles black, covered grey, uncovered coverable red, path blue
                    use crate::completion::coverage::{
                        coverable_in_place, rasterize_path, staircase_ripple,
                    };
                    let mut cw = vec![0u64; plane_words(w, h)];
                    let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
                    crate::grid::cspace::build_cspace(&map, 8.5, &mut cs);
                    let mut rw = vec![0u64; plane_words(w, h)];
                    let mut reg = BitPlaneMut::new(w, h, &mut rw).unwrap();
                    let (sx, sy) = s.start.pixel();
                    crate::grid::regions::extract_region(&cs.view(), (sx, sy), &mut reg);
                    let ripple = staircase_ripple(8.5);
                    crate::grid::cspace::build_cspace(&map, 8.5 + ripple, &mut cs);
                    for (c, r) in cw.iter_mut().zip(&rw) {
                        *c &= *r;
                    }
                    let mut fw = words.clone();
                    let mut coverable = BitPlaneMut::new(w, h, &mut fw).unwrap();
                    let robust = BitPlane::new(w, h, &cw).unwrap();
                    let region = BitPlane::new(w, h, &rw).unwrap();
                    coverable_in_place(&mut coverable, &region, &robust, 8.5, ripple);
                    let mut kw = vec![0u64; plane_words(w, h)];
                    let mut cover = BitPlaneMut::new(w, h, &mut kw).unwrap();
                    rasterize_path(&mut cover, out[..s.waypoints].iter().map(|w| w.p), 8.5);
                    let mut img = image::RgbImage::new(w as u32, h as u32);
                    for y in 0..h {
                        for x in 0..w {
                            let coverable = coverable.get(x as i32, y as i32);
                            let c = if !map.get(x as i32, y as i32) {
                                [0, 0, 0]
                            } else if coverable && !cover.get(x as i32, y as i32) {
                                [255, 0, 0]
                            } else if cover.get(x as i32, y as i32) {
                                [210, 210, 210]
                            } else {
                                [255, 255, 255]
                            };
                            img.put_pixel(x as u32, y as u32, image::Rgb(c));
                        }
                    }
                    for pair in out[..s.waypoints].windows(2) {
                        let n = (pair[0].p.dist(pair[1].p) * 2.0) as usize + 1;
                        for i in 0..=n {
                            let q = pair[0].p.lerp(pair[1].p, i as f32 / n as f32);
                            let col = if pair[1].leg == crate::plan::LegKind::Main {
                                [0, 0, 255]
                            } else {
                                [0, 160, 0]
                            };
                            img.put_pixel(
                                (q.x as u32).min(w as u32 - 1),
                                (q.y as u32).min(h as u32 - 1),
                                image::Rgb(col),
                            );
                        }
                    }
                    img.save(std::format!("{dir}/{name}-{}.png", approach.name())).unwrap();
                }
            }
            if lens.len() >= 2 {
                let a = lens[lens.len() - 1];
                let b = lens[..lens.len() - 1].iter().copied().fold(f32::MAX, f32::min);
                std::println!("{name:<18} auto / bcdc = {:.3}", a / b);
                sum_b += b;
                sum_a += a;
            }
        }
        if sum_b > 0.0 {
            std::println!("total: bcdc {sum_b:.0} auto {sum_a:.0} ratio {:.3}", sum_a / sum_b);
        }
        assert!(failures.is_empty(), "{failures:?}");
    }

    /// Decomposition figures and timings on the maps (release, `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn maps_decomposition_stats() {
        use crate::route::{route_scratch_words, Router};
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
        let mut maps: StdVec<_> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        maps.retain(|p| p.extension().is_some_and(|e| e == "png"));
        maps.sort();
        for path in maps {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            let img = image::open(&path).unwrap().to_luma8();
            let (w, h) = (img.width() as usize, img.height() as usize);
            let mut words = vec![0u64; plane_words(w, h)];
            let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
            for (x, y, px) in img.enumerate_pixels() {
                p.set(x as i32, y as i32, px.0[0] >= 128);
            }
            let map = BitPlane::new(w, h, &words).unwrap();
            let mut cw = vec![0u64; plane_words(w, h)];
            let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
            crate::grid::cspace::build_cspace(&map, 8.5, &mut cs);
            let mut rw = vec![0u64; plane_words(w, h)];
            let mut reg = BitPlaneMut::new(w, h, &mut rw).unwrap();
            let regions = crate::grid::regions::find_regions(&cs.view(), &mut reg);
            let seed = regions.largest[0].seed;
            crate::grid::regions::extract_region(&cs.view(), seed, &mut reg);
            let region = reg.view();
            let mut buf = vec![0u32; h];
            let ext = RowExtents::compute(&region, &mut buf);
            let layout = crate::workspace::WorkspaceLayout::for_map(w, h, 17.0);
            let mut segs = vec![MainSegment::default(); layout.segments];
            let mut visits = vec![Visit::default(); layout.segments];
            let mut scratch = vec![0u32; layout.ints - h];
            let mut route_words = vec![0u64; route_scratch_words(w, h)];
            let mut st = Storage::new(&map);
            let space = st.space(&map, region, 8.5);
            for deg in [0.0f32, 90.0] {
                let t = std::time::Instant::now();
                let (mut cells, mut adj) = (Cells::new(), Adjacency::new());
                decompose(
                    &space,
                    &ext,
                    17.0,
                    deg.to_radians(),
                    &mut segs,
                    visits.len(),
                    &mut cells,
                    &mut adj,
                )
                .unwrap();
                let t_dec = t.elapsed().as_secs_f64() * 1e3;
                let mut router = Router::new(w, h, &mut route_words).unwrap();
                let mut cost = |p: Point, q: Point| router.distance(&space, p, q).unwrap_or(1.0e7);
                let start = Point::pixel_centre(seed.0 as usize, seed.1 as usize);
                let t = std::time::Instant::now();
                let r = bcdc_order(
                    &space,
                    &ext,
                    17.0,
                    deg.to_radians(),
                    start,
                    &mut segs,
                    &mut visits,
                    &mut scratch,
                    &mut cost,
                )
                .unwrap();
                let t_all = t.elapsed().as_secs_f64() * 1e3;
                std::println!(
                    "{name:<18} {deg:4.0} deg: cells {:4} with lanes {:4} adjacencies {:4} lanes {:4} links {:6} est {:7.0} px, decompose {t_dec:6.1} ms, all {t_all:7.1} ms (cache {} entries)",
                    r.cells, r.cells_with_lanes, r.adjacencies, r.segments, r.link_evaluations, r.cost, scratch.len() / 2
                );
            }
        }
    }
}
