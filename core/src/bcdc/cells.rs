//! Steps 1 and 2 of BCDC: the sweep's cells and their adjacency, and each cell's lanes.
//!
//! Memory: every buffer is carved from the caller's `u32` scratch ([`Stack`]), none from the
//! stack frame (the Cortex-M budget of 1 KiB a frame): the cells and the adjacency stay for the
//! cell tour, a slice's intervals and runs and the per-cell lane counters are lent for the sweep
//! only.

use super::slices::slice_runs;
use super::*;
use crate::beam::{region_box, Beam};
use crate::grid::bitplane::Pixels;
use crate::grid::obstacles::{lend_piece_intervals, PIECE_INTERVAL_WORDS};
use crate::segments::lane_pieces;
use crate::tour::cell_tour::{CellSet, Way};

/// One cell: slices `first..=last` of the fine sweep, one interval on each.
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(super) struct Cell {
    pub(super) first: u32,
    pub(super) last: u32,
    /// The first slice's side needs no lane (the neighbour's last lane covers it): 0 or 1.
    pub(super) open_first: u8,
    /// The last slice's side needs no lane: 0 or 1.
    pub(super) open_last: u8,
    pub(super) _pad: [u8; 2],
    /// Lanes; their segments (`nsegs`, lane by lane, each in order along the slice) start at
    /// `offset` in `segs`.
    pub(super) lanes: u32,
    pub(super) nsegs: u32,
    pub(super) offset: u32,
    /// Corners, as end ids of the lanes' segments (`2 * segment + {0: a, 1: b}`): first lane's
    /// a, first lane's b, last lane's a, last lane's b.
    pub(super) corners: [u32; 4],
    /// `line` of the cell's first lane (the others follow).
    pub(super) line0: u32,
    /// Summed turn lengths between the lanes, per orientation.
    pub(super) internal: [f32; 4],
    /// Orientation that drives the cell backwards, per orientation.
    pub(super) rev: [u8; 4],
}

/// `u32` words of one [`Cell`].
pub(super) const CELL_WORDS: usize = core::mem::size_of::<Cell>() / 4;
const _: () = assert!(core::mem::size_of::<Cell>() == 4 * CELL_WORDS);

/// A fixed-capacity list in caller memory (a `heapless::Vec` that does not live in the frame).
#[derive(Debug)]
pub(super) struct Stack<'a, T> {
    buf: &'a mut [T],
    len: usize,
}

impl<'a, T: Copy> Stack<'a, T> {
    pub(super) fn new(buf: &'a mut [T]) -> Self {
        Stack { buf, len: 0 }
    }

    /// Appends `v`; `Err` when full.
    pub(super) fn push(&mut self, v: T) -> Result<(), T> {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = v;
                self.len += 1;
                Ok(())
            }
            None => Err(v),
        }
    }

    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    pub(super) fn last_mut(&mut self) -> Option<&mut T> {
        self.len.checked_sub(1).map(|i| &mut self.buf[i])
    }
}

impl<T> core::ops::Deref for Stack<'_, T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.buf[..self.len]
    }
}

impl<T> core::ops::DerefMut for Stack<'_, T> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.buf[..self.len]
    }
}

/// The first `n` words of `words` (a [`Buffer::Scratch`] shortfall when it holds fewer) and
/// the rest.
pub(super) fn take(
    words: &mut [u32],
    n: usize,
    total: usize,
) -> Result<(&mut [u32], &mut [u32]), CapacityError> {
    if words.len() < n {
        let needed = total - words.len() + n;
        return Err(CapacityError { buffer: Buffer::Scratch, needed, capacity: total });
    }
    Ok(words.split_at_mut(n))
}

/// Lane positions of a cell: lane `i` (for `i0 <= i <= i1`) lies on slice `lo + round(i * span /
/// gaps)`.
#[derive(Clone, Copy, Debug)]
pub(super) struct LanePlan {
    pub(super) lo: i64,
    pub(super) span: i64,
    pub(super) gaps: i64,
    pub(super) i0: i64,
    pub(super) i1: i64,
}

impl LanePlan {
    pub(super) fn of(c: &Cell, max_gap: i64) -> LanePlan {
        let lo = c.first as i64 - c.open_first as i64;
        let hi = c.last as i64 + c.open_last as i64;
        let span = hi - lo;
        let gaps = if span == 0 { 0 } else { (span + max_gap - 1) / max_gap };
        LanePlan { lo, span, gaps, i0: c.open_first as i64, i1: gaps - c.open_last as i64 }
    }

    pub(super) fn count(&self) -> u32 {
        (self.i1 - self.i0 + 1).max(0) as u32
    }

    pub(super) fn slice(&self, i: i64) -> i64 {
        if self.gaps == 0 {
            self.lo
        } else {
            self.lo + (i * self.span + self.gaps / 2) / self.gaps
        }
    }

    /// The lane number (from 0) on slice `j`, if any.
    pub(super) fn lane_on(&self, j: i64) -> Option<u32> {
        let base = if self.span == 0 { 0 } else { (j - self.lo) * self.gaps / self.span };
        (base.max(self.i0)..=(base + 1).min(self.i1))
            .find(|&i| self.slice(i) == j)
            .map(|i| (i - self.i0) as u32)
    }
}

/// An interval of a slice: runs `r0..r1` of the slice, from `t0` to `t1` along the slice.
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(super) struct Interval {
    pub(super) r0: u16,
    pub(super) r1: u16,
    pub(super) t0: f32,
    pub(super) t1: f32,
    pub(super) cell: u32,
}

/// `u32` words of a slice's buffers: two slices' intervals, the overlap degrees and partners,
/// the flags of the cells opened on the slice, the slice's runs.
pub(super) const SLICE_WORDS: usize =
    2 * MAX_SLICE_INTERVALS * (core::mem::size_of::<Interval>() / 4)
        + 3 * MAX_SLICE_INTERVALS / 2
        + MAX_SLICE_INTERVALS / 4
        + MAX_SLICE_RUNS * RUN_WORDS;

/// `u32` words of one run (its two ends).
const RUN_WORDS: usize = core::mem::size_of::<[Point; 2]>() / 4;

/// The sweep's buffers for one slice and the one before, lent from the scratch.
pub(super) struct SliceBufs<'a> {
    prev: Stack<'a, Interval>,
    cur: Stack<'a, Interval>,
    cur_deg: &'a mut [u16],
    cur_partner: &'a mut [u16],
    prev_deg: &'a mut [u16],
    opened_open: &'a mut [u8],
    runs: Stack<'a, [Point; 2]>,
}

impl<'a> SliceBufs<'a> {
    /// Carved from the front of `words` ([`SLICE_WORDS`]); `total` is the whole scratch (for
    /// the shortfall).
    pub(super) fn carve(words: &'a mut [u32], total: usize) -> Result<Self, CapacityError> {
        let iw = MAX_SLICE_INTERVALS * (core::mem::size_of::<Interval>() / 4);
        let (w, _) = take(words, SLICE_WORDS, total)?;
        let (prev, w) = w.split_at_mut(iw);
        let (cur, w) = w.split_at_mut(iw);
        let (runs, w) = w.split_at_mut(MAX_SLICE_RUNS * RUN_WORDS);
        let (degs, flags) = w.split_at_mut(3 * MAX_SLICE_INTERVALS / 2);
        let degs: &mut [u16] = bytemuck::cast_slice_mut(degs);
        let (cur_deg, degs) = degs.split_at_mut(MAX_SLICE_INTERVALS);
        let (cur_partner, prev_deg) = degs.split_at_mut(MAX_SLICE_INTERVALS);
        Ok(SliceBufs {
            prev: Stack::new(bytemuck::cast_slice_mut(prev)),
            cur: Stack::new(bytemuck::cast_slice_mut(cur)),
            cur_deg,
            cur_partner,
            prev_deg,
            opened_open: bytemuck::cast_slice_mut(flags),
            runs: Stack::new(bytemuck::cast_slice_mut(runs)),
        })
    }
}

pub(super) fn overlaps(p: &Interval, q: &Interval) -> bool {
    p.t0 <= q.t1 && q.t0 <= p.t1
}

/// `true` if the intervals `by` (in order along the slice) cover `iv` up to gaps and overhangs of
/// [`CONTAIN_TOL`].
pub(super) fn covered_by<'a>(iv: &Interval, by: impl Iterator<Item = &'a Interval>) -> bool {
    let mut reach = iv.t0;
    for p in by {
        if p.t0 > reach + CONTAIN_TOL {
            return false;
        }
        reach = reach.max(p.t1);
    }
    reach >= iv.t1 - CONTAIN_TOL
}

/// The cells of a decomposition (in caller memory).
pub(super) type Cells<'a> = Stack<'a, Cell>;
/// Its adjacency: (cell closed, cell opened) pairs.
pub(super) type Adjacency<'a> = Stack<'a, [u16; 2]>;

/// What a sweep does beside labelling the intervals.
pub(super) enum Build<'x, 'a> {
    /// Count the cells and the adjacencies.
    Count { cells: &'x mut usize, adjacencies: &'x mut usize },
    /// Create the cells and the adjacency.
    Cells(&'x mut Cells<'a>, &'x mut Adjacency<'a>),
    /// Replay the labelling (cell ids are given in the same order).
    Replay,
}

/// The sweep: labels every interval of every slice with its cell and, as `build` says, counts
/// or creates the cells and the adjacency. Calls `on_run(slice, cell, a, b)` for every run of
/// the region on a slice, with the cell of its interval.
pub(super) fn sweep<F: FnMut(u32, usize, Point, Point)>(
    region: &impl Pixels,
    bx: (f32, f32, f32, f32),
    beam: &Beam,
    bufs: &mut SliceBufs,
    mut build: Build,
    mut on_run: F,
) -> Result<(), CapacityError> {
    let SliceBufs { prev, cur, cur_deg, cur_partner, prev_deg, opened_open, runs } = bufs;
    prev.clear();
    let mut next_cell = 0usize;
    for j in 0..beam.lines {
        cur.clear();
        runs.clear();
        // the first of the slice's buffers to run out (needed: at least one more)
        let mut full: Option<CapacityError> = None;
        let over = |buffer, capacity| CapacityError { buffer, needed: capacity + 1, capacity };
        slice_runs(region, bx, beam, j, SAMPLE_STEP, |a, b| {
            let (t0, t1) = (a.dot(beam.dir), b.dot(beam.dir));
            let r = runs.len() as u16;
            if runs.push([a, b]).is_err() {
                full.get_or_insert(over(Buffer::BcdcSliceRuns, MAX_SLICE_RUNS));
            }
            match cur.last_mut() {
                Some(iv) if t0 - iv.t1 <= TOPOLOGY_GAP => {
                    iv.t1 = t1;
                    iv.r1 = r + 1;
                }
                _ => {
                    if cur.push(Interval { r0: r, r1: r + 1, t0, t1, cell: 0 }).is_err() {
                        full.get_or_insert(over(Buffer::BcdcSliceIntervals, MAX_SLICE_INTERVALS));
                    }
                }
            }
        });
        if let Some(e) = full {
            return Err(e);
        }
        // overlap degrees and (for degree 1) the partner
        let n = cur.len();
        cur_deg[..n].fill(0);
        cur_partner[..n].fill(0);
        prev_deg[..prev.len()].fill(0);
        opened_open[..n].fill(0);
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
        for ci in 0..n {
            if continues(ci) {
                cur[ci].cell = prev[cur_partner[ci] as usize].cell;
                continue;
            }
            let id = next_cell;
            next_cell += 1;
            if id >= MAX_CELLS {
                let (needed, capacity) = (id + 1, MAX_CELLS);
                return Err(CapacityError { buffer: Buffer::BcdcCells, needed, capacity });
            }
            cur[ci].cell = id as u32;
            let adjacent = prev.iter().filter(|p| overlaps(&cur[ci], p));
            match &mut build {
                Build::Count { cells, adjacencies } => {
                    **cells += 1;
                    **adjacencies += adjacent.count();
                    if **adjacencies > MAX_ADJACENCIES {
                        return Err(CapacityError {
                            buffer: Buffer::BcdcAdjacencies,
                            needed: MAX_ADJACENCIES + 1,
                            capacity: MAX_ADJACENCIES,
                        });
                    }
                }
                Build::Cells(cells, adj) => {
                    for p in adjacent {
                        adj.push([p.cell as u16, id as u16]).map_err(|_| CapacityError {
                            buffer: Buffer::BcdcAdjacencies,
                            needed: MAX_ADJACENCIES + 1,
                            capacity: MAX_ADJACENCIES,
                        })?;
                    }
                    // open side: the previous slice's overlapping intervals cover this one
                    let open = cur_deg[ci] > 0
                        && covered_by(&cur[ci], prev.iter().filter(|p| overlaps(&cur[ci], p)));
                    opened_open[ci] = open as u8;
                    let cell =
                        Cell { first: j, last: j, open_first: open as u8, ..Cell::default() };
                    cells.push(cell).map_err(|_| CapacityError {
                        buffer: Buffer::BcdcCells,
                        needed: id + 1,
                        capacity: cells.len(),
                    })?;
                }
                Build::Replay => {}
            }
        }
        if let Build::Cells(cells, _) = &mut build {
            for (pi, p) in prev.iter().enumerate() {
                let continued = prev_deg[pi] == 1
                    && cur.iter().enumerate().any(|(ci, c)| continues(ci) && c.cell == p.cell);
                if continued || prev_deg[pi] == 0 {
                    continue;
                }
                let any_open =
                    cur.iter().enumerate().any(|(ci, c)| opened_open[ci] != 0 && overlaps(c, p));
                cells[p.cell as usize].open_last =
                    (!any_open && covered_by(p, cur.iter().filter(|c| overlaps(c, p)))) as u8;
            }
            for c in cur.iter() {
                cells[c.cell as usize].last = j;
            }
        }
        for c in cur.iter() {
            for &[a, b] in &runs[c.r0 as usize..c.r1 as usize] {
                on_run(j, c.cell as usize, a, b);
            }
        }
        core::mem::swap(prev, cur);
    }
    Ok(())
}

/// Traversal of a cell of `n` lanes in orientation `o` (bit 0: from the last lane, bit 1: the
/// first lane driven b to a): the `k`-th lane driven and whether it is reversed.
pub(super) fn lane_at(n: u32, o: u8, k: u32) -> (u32, bool) {
    let idx = if o & 1 == 1 { n - 1 - k } else { k };
    let rev = ((o >> 1) & 1 == 1) ^ (k & 1 == 1);
    (idx, rev)
}

/// Corner code (0..4) of lane `idx` end `b`.
pub(super) fn corner_code(idx: u32, end_b: bool) -> u8 {
    (if idx == 0 { 0 } else { 2 }) + end_b as u8
}

pub(super) fn entry_code(n: u32, o: u8) -> u8 {
    let (idx, rev) = lane_at(n, o, 0);
    corner_code(idx, rev)
}

pub(super) fn exit_code(n: u32, o: u8) -> u8 {
    let (idx, rev) = lane_at(n, o, n - 1);
    corner_code(idx, !rev)
}

/// Calls `f(segment, reversed)` for the segments of `cell` in the order orientation `o` drives
/// them: lane by lane (the lanes of a cell are told apart by their `line`), alternating.
pub(super) fn drive(cell: &Cell, segs: &[Item], o: u8, mut f: impl FnMut(u32, bool)) {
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

/// A decomposition: the cells (with their lanes in `segs`) and the adjacency, in the front of
/// the scratch it was given.
pub(super) struct Decomposition<'a> {
    pub(super) cells: Cells<'a>,
    pub(super) adj: Adjacency<'a>,
    /// Lane segments written.
    pub(super) needed: usize,
}

/// Steps 1 and 2: the cells (and their adjacency) of the sweep at `sweep_angle`, and their lanes
/// in `segs` (cell by cell, from each cell's `offset`). The cells and the adjacency are made in
/// the front of `scratch` (returned with the rest); the sweep borrows what follows them.
/// `None` as soon as more than `max_cells` cells are found to have lanes (the rest of their
/// lanes is then neither cut nor written: `auto` gives such a plan up).
pub(super) fn decompose<'a>(
    sweep_of: &Sweep,
    segs: &mut [Item],
    visits_cap: usize,
    scratch: &'a mut [u32],
    max_cells: usize,
) -> Result<Option<(Decomposition<'a>, &'a mut [u32])>, CapacityError> {
    let (space, ext, b, sweep_angle) = (sweep_of.space, sweep_of.ext, sweep_of.b, sweep_of.angle);
    let total = scratch.len();
    let region = &space.region;
    let bx = region_box(ext);
    let fine = Beam::new(ext, sweep_angle, SLICE_STEP);
    // lanes at most b apart: at most this many slices
    let max_gap = (libm::floorf(b / fine.spacing) as i64).max(1);

    // 1. decomposition: count the cells and the edges, then make them
    let (mut n_cells, mut n_adj) = (0usize, 0usize);
    {
        let mut bufs = SliceBufs::carve(scratch, total)?;
        let count = Build::Count { cells: &mut n_cells, adjacencies: &mut n_adj };
        sweep(region, bx, &fine, &mut bufs, count, |_, _, _, _| {})?;
    }
    let (cell_words, rest) = take(scratch, n_cells * CELL_WORDS, total)?;
    let (adj_words, rest) = take(rest, n_adj, total)?;
    let mut cells = Cells::new(bytemuck::cast_slice_mut(cell_words));
    let mut adj = Adjacency::new(bytemuck::cast_slice_mut(adj_words));
    let needed = {
        let (lane_words, lent) = take(rest, n_cells, total)?;
        // the exact test's scratch of `lane_pieces`, then the sweep's buffers
        let needed = total - lent.len() + PIECE_INTERVAL_WORDS;
        let (intervals, lent) = lend_piece_intervals(lent).ok_or(CapacityError {
            buffer: Buffer::Scratch,
            needed,
            capacity: total,
        })?;
        let mut bufs = SliceBufs::carve(lent, total)?;
        sweep(region, bx, &fine, &mut bufs, Build::Cells(&mut cells, &mut adj), |_, _, _, _| {})?;

        // 2. lanes: count their body-clear pieces, then write them cell by cell. A lane whose
        // slice is nowhere body-clear has no piece: the cell counts only the lanes that have one
        // (`lanes`), its segments keep the lane numbers of the plan (`line0 + i`).
        let last_lane = &mut *lane_words;
        last_lane.fill(u32::MAX);
        let mut with_lanes = 0usize;
        sweep(region, bx, &fine, &mut bufs, Build::Replay, |j, c, a, b| {
            let cell = &mut cells[c];
            if with_lanes > max_cells {
                return; // given up: the count is all that is asked
            }
            if let Some(i) = LanePlan::of(cell, max_gap).lane_on(j as i64) {
                let before = cell.nsegs;
                lane_pieces(space, &fine, j, a, b, intervals, |_, _| cell.nsegs += 1);
                if cell.nsegs > before && last_lane[c] != i {
                    last_lane[c] = i;
                    with_lanes += usize::from(cell.lanes == 0);
                    cell.lanes += 1;
                }
            }
        })?;
        if with_lanes > max_cells {
            return Ok(None);
        }
        let (mut total_segs, mut line) = (0u32, 0u32);
        for c in cells.iter_mut() {
            c.offset = total_segs;
            total_segs += c.nsegs;
            c.line0 = line;
            line += LanePlan::of(c, max_gap).count() + 1;
        }
        let needed = total_segs as usize;
        if needed > segs.len() || needed > visits_cap {
            let capacity = segs.len().min(visits_cap);
            return Err(CapacityError { buffer: Buffer::Items, needed, capacity });
        }
        let fill = last_lane;
        fill.fill(0);
        sweep(region, bx, &fine, &mut bufs, Build::Replay, |j, c, a, b| {
            let cell = &cells[c];
            if let Some(i) = LanePlan::of(cell, max_gap).lane_on(j as i64) {
                lane_pieces(space, &fine, j, a, b, intervals, |a, b| {
                    segs[(cell.offset + fill[c]) as usize] =
                        Item::lane(MainSegment { a, b, line: cell.line0 + i });
                    fill[c] += 1;
                });
            }
        })?;
        needed
    };
    for c in cells.iter_mut() {
        if c.lanes == 0 {
            continue;
        }
        let block = &segs[c.offset as usize..(c.offset + c.nsegs) as usize];
        let first_line = block[0].line;
        let last_line = block[block.len() - 1].line;
        let first_end = block.iter().rposition(|s| s.line == first_line).unwrap_or(0);
        let last_start = block.iter().position(|s| s.line == last_line).unwrap_or(0);
        let end = |k: usize, b: u32| 2 * (c.offset + k as u32) + b;
        c.corners = [end(0, 0), end(first_end, 1), end(last_start, 0), end(block.len() - 1, 1)];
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

    Ok(Some((Decomposition { cells, adj, needed }, rest)))
}

/// The cells of a decomposition as the cell-tour engine sees them: way `w` is the orientation
/// ([`lane_at`]), its corners the lanes' segment ends.
pub(super) struct CellWays<'c>(pub(super) &'c [Cell]);

impl CellSet for CellWays<'_> {
    #[inline]
    fn entry(&self, c: usize, w: Way) -> u32 {
        let cell = &self.0[c];
        cell.corners[entry_code(cell.lanes, w.0) as usize]
    }

    #[inline]
    fn exit(&self, c: usize, w: Way) -> u32 {
        let cell = &self.0[c];
        cell.corners[exit_code(cell.lanes, w.0) as usize]
    }

    #[inline]
    fn inner(&self, c: usize, w: Way) -> f32 {
        self.0[c].internal[w.0 as usize]
    }

    #[inline]
    fn backwards(&self, c: usize, w: Way) -> Option<Way> {
        Some(Way(self.0[c].rev[w.0 as usize]))
    }
}
