//! The cell snake: segments of neighbouring lines chained into cells, each driven as a snake
//! from one of its corners, and the cells ordered by a small TSP of their own.

use super::cell_tour::{
    descend, greedy_nearest, perturb, ApplyWays, CellSet, CellTour, Relocation, Rescan, Search,
    Step, Way,
};
use super::*;

/// The cell snake's search: at most this many rounds of reversals, moves of single cells (any
/// way) and the way DP, then the iterated local search.
pub(super) const SNAKE_SEARCH: Search = Search {
    rounds: 8,
    rescan: Rescan::NextStart,
    relocation: Relocation::Cells,
    apply_ways: ApplyWays::Always,
};

/// The first and the last segment of a cell (a chain of segments on consecutive lines).
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(super) struct Chain {
    pub(super) head: u16,
    pub(super) tail: u16,
}

/// The cell-snake construction (a boustrophedon over cells, as in BCDC, but on any beam).
/// Segments on neighbouring lines are chained when each overlaps (along the beam direction)
/// exactly one segment of the other line; a chain is a cell, driven as a snake from one of its
/// four corners (first or last segment, either end), which fixes its exit. The cells are
/// ordered by the cell-tour engine ([`super::cell_tour`]): greedy by the nearest corner, then
/// 2-opt with cell reversal, moves of single cells to a better place and corner, an exact corner
/// choice for the whole sequence (dynamic programming over the four corners) and a bounded
/// iterated local search. The beam order snakes whole lines, and so crosses every obstacle that
/// splits them; local moves of a few visits cannot turn that into a cell-by-cell order.
///
/// Scratch (`8 n` words, used before the neighbour lists exist): the links (`2 n`: next
/// segment of the cell, then previous), the cells ([`Chain`]s), their exits (4 per cell) and
/// the tour's steps.
pub(super) struct CellOrder<'s> {
    pub(super) links: &'s [u32],
    pub(super) cells: &'s [Chain],
    pub(super) exits: &'s [u32],
}

impl<'s> CellOrder<'s> {
    /// Builds the cells of the line-sorted `sorted[..n]` (see [`BeamOrder`]) in `scratch`;
    /// returns them and the sequence buffer.
    pub(super) fn new(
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
        let cells: &mut [Chain] = bytemuck::cast_slice_mut(cells);
        let mut c = 0usize;
        for s in 0..n {
            if links[n + s] == NONE {
                let mut t = s;
                while links[t] != NONE {
                    t = links[t] as usize;
                }
                cells[c] = Chain { head: s as u16, tail: t as u16 };
                c += 1;
            }
        }
        let (exits, seq) = rest.split_at_mut(4 * c);
        let links = &*links;
        let mut this = Self { links, cells: &cells[..c], exits: &[] };
        for (k, x) in exits.iter_mut().enumerate() {
            let mut last = 0;
            this.drive(ends, k / 4, Way((k % 4) as u8), |id| last = id);
            *x = last ^ 1;
        }
        this.exits = exits;
        (this, &mut seq[..c])
    }

    /// Calls `visit(entry)` for each segment of cell `c` from corner `w`: each next segment
    /// entered at its end nearer the current exit.
    pub(super) fn drive(&self, ends: &Ends, c: usize, w: Way, mut visit: impl FnMut(u32)) {
        let n = ends.segs.len();
        let mut entry = self.entry(c, w);
        loop {
            visit(entry);
            let seg = (entry / 2) as usize;
            let next = if w.0 < 2 { self.links[seg] } else { self.links[n + seg] };
            if next == NONE {
                return;
            }
            let p = ends.pt(entry ^ 1);
            let (ea, eb) = (2 * next, 2 * next + 1);
            entry = if p.dist2(ends.pt(ea)) <= p.dist2(ends.pt(eb)) { ea } else { eb };
        }
    }

    /// Orders the cells (greedy by the nearest corner, then [`SNAKE_SEARCH`], and with
    /// `thorough` the iterated local search) and writes the visit sequence into `tour`; returns
    /// its exact cost. `seq` holds a word per cell (the steps), `visited` a bit per cell, `back`
    /// a word per cell (the DP's back-pointers); `tour` (at least `2 n + 1` words) is also the
    /// search's scratch.
    pub(super) fn order<F: FnMut(Point, Point) -> f32>(
        &self,
        costs: &mut Costs<F>,
        seq: &mut [u32],
        visited: &mut [u32],
        tour: &mut [u32],
        back: &mut [u32],
        thorough: bool,
    ) -> f64 {
        let ends = costs.ends;
        let nc = self.cells.len();
        {
            let (backup, links) = tour.split_at_mut(nc);
            let mut cells = CellTour {
                steps: bytemuck::cast_slice_mut(&mut seq[..nc]),
                links: bytemuck::cast_slice_mut(&mut links[..nc]),
                back: bytemuck::cast_slice_mut(&mut back[..nc]),
                backup: bytemuck::cast_slice_mut(backup),
            };
            greedy_nearest(self, &ends, nc, visited, &mut cells);
            descend::<f64, _, _>(self, costs, &mut cells, &SNAKE_SEARCH);
            if thorough {
                perturb::<f64, _, _>(self, costs, &mut cells, &SNAKE_SEARCH);
            }
        }
        tour[0] = ends.start_id();
        let mut k = 0usize;
        let steps: &[Step] = bytemuck::cast_slice(&seq[..nc]);
        for s in steps {
            self.drive(&ends, s.cell as usize, s.way, |entry| {
                tour[2 * k + 1] = entry;
                tour[2 * k + 2] = entry ^ 1;
                k += 1;
            });
        }
        f64::from(tour_cost(costs, tour))
    }
}

impl CellSet for CellOrder<'_> {
    /// Corners 0, 1: the first segment's `a`, `b`; 2, 3: the last's.
    #[inline]
    fn entry(&self, c: usize, w: Way) -> u32 {
        let cell = self.cells[c];
        let seg = if w.0 < 2 { cell.head } else { cell.tail };
        2 * u32::from(seg) + u32::from(w.0 & 1)
    }

    #[inline]
    fn exit(&self, c: usize, w: Way) -> u32 {
        self.exits[4 * c + w.0 as usize]
    }

    /// The snake's own links are not priced: only the links between cells are searched.
    #[inline]
    fn inner(&self, _c: usize, _w: Way) -> f32 {
        0.0
    }

    /// The corner whose entry is the exit of corner `w` (the snake driven backwards).
    fn backwards(&self, c: usize, w: Way) -> Option<Way> {
        let x = self.exit(c, w);
        Way::ALL.into_iter().find(|&w2| self.entry(c, w2) == x)
    }
}
