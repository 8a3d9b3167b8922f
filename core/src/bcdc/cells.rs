//! Steps 1 and 2 of BCDC: the sweep's cells and their adjacency, and each cell's lanes.

use heapless::Vec;

use super::*;
use crate::beam::{for_each_run, region_box, Beam};
use crate::grid::bitplane::BitPlane;
use crate::segments::lane_pieces;
use crate::tour::cell_tour::{CellSet, Way};

/// One cell: slices `first..=last` of the fine sweep, one interval on each.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Cell {
    pub(super) first: u32,
    pub(super) last: u32,
    /// The first slice's side needs no lane (the neighbour's last lane covers it).
    pub(super) open_first: bool,
    /// The last slice's side needs no lane.
    pub(super) open_last: bool,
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
#[derive(Clone, Copy, Debug)]
pub(super) struct Interval {
    pub(super) r0: u16,
    pub(super) r1: u16,
    pub(super) t0: f32,
    pub(super) t1: f32,
    pub(super) cell: u16,
}

pub(super) type Runs = Vec<(Point, Point), MAX_SLICE_RUNS>;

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

pub(super) type Cells = Vec<Cell, MAX_CELLS>;
pub(super) type Adjacency = Vec<(u16, u16), MAX_ADJACENCIES>;

/// The sweep. With `build`, it creates the cells and the adjacency; without, it replays the same
/// labelling (cell ids are given in the same order). Calls `on_interval(slice, cell, runs)` for
/// every interval.
pub(super) fn sweep<F: FnMut(u32, usize, &[(Point, Point)])>(
    region: &BitPlane,
    bx: (f32, f32, f32, f32),
    beam: &Beam,
    mut build: Option<(&mut Cells, &mut Adjacency)>,
    mut on_interval: F,
) -> Result<(), CapacityError> {
    let mut prev: Vec<Interval, MAX_SLICE_INTERVALS> = Vec::new();
    let mut next_cell = 0usize;
    for j in 0..beam.lines {
        let mut cur: Vec<Interval, MAX_SLICE_INTERVALS> = Vec::new();
        let mut runs: Runs = Vec::new();
        // the first of the slice's buffers to run out (needed: at least one more)
        let mut full: Option<CapacityError> = None;
        let over = |buffer, capacity| CapacityError { buffer, needed: capacity + 1, capacity };
        for_each_run(region, bx, beam, j, SAMPLE_STEP, |a, b| {
            let (t0, t1) = (a.dot(beam.dir), b.dot(beam.dir));
            let r = runs.len() as u16;
            if runs.push((a, b)).is_err() {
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
                let (needed, capacity) = (id + 1, MAX_CELLS);
                return Err(CapacityError { buffer: Buffer::BcdcCells, needed, capacity });
            }
            cur[ci].cell = id as u16;
            if let Some((cells, adj)) = build.as_mut() {
                for p in prev.iter().filter(|p| overlaps(&cur[ci], p)) {
                    adj.push((p.cell, id as u16)).map_err(|_| CapacityError {
                        buffer: Buffer::BcdcAdjacencies,
                        needed: MAX_ADJACENCIES + 1,
                        capacity: MAX_ADJACENCIES,
                    })?;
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

/// Steps 1 and 2: the cells (and their adjacency) of the sweep at `sweep_angle`, and their lanes
/// in `segs` (cell by cell, from each cell's `offset`). Returns the number of lanes.
#[allow(clippy::too_many_arguments)]
pub(super) fn decompose(
    space: &Space,
    ext: &RowExtents,
    b: f32,
    sweep_angle: f32,
    segs: &mut [Item],
    visits_cap: usize,
    cells: &mut Cells,
    adj: &mut Adjacency,
) -> Result<usize, CapacityError> {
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
        let capacity = segs.len().min(visits_cap);
        return Err(CapacityError { buffer: Buffer::Items, needed, capacity });
    }
    let mut fill = [0u32; MAX_CELLS];
    sweep(region, bx, &fine, None, |j, c, runs| {
        let cell = &cells[c];
        if let Some(i) = LanePlan::of(cell, max_gap).lane_on(j as i64) {
            for &(a, b) in runs {
                lane_pieces(space, &fine, j, a, b, |a, b| {
                    segs[(cell.offset + fill[c]) as usize] =
                        Item::lane(MainSegment { a, b, line: cell.line0 + i });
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

    Ok(needed)
}

/// The cells of a decomposition as the cell-tour engine sees them: way `w` is the orientation
/// ([`lane_at`]), its corners the lanes' segment ends.
pub(super) struct CellWays<'c>(pub(super) &'c Cells);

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
