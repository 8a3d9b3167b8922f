//! The cell snake: segments of neighbouring lines chained into cells, each driven as a snake
//! from one of its corners, and the cells ordered by a small TSP of their own.

use super::perturb::XorShift;
use super::*;

/// Improvement passes of the cell tour (each: reversals, moves of single cells, then the
/// corner DP).
pub(super) const CELL_PASSES: usize = 8;
/// Perturbation rounds of the cell tour: this divided by the squared number of cells...
pub(super) const CELL_WORK: usize = 5_000;
/// ... and at most this many, and this many per cell (a few cells have few rearrangements).
pub(super) const CELL_MAX_ROUNDS: usize = 300;
pub(super) const CELL_ROUNDS_PER_CELL: usize = 8;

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
pub(super) struct CellOrder<'s> {
    pub(super) links: &'s [u32],
    pub(super) cells: &'s [u32],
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
    pub(super) fn entry(&self, c: usize, o: u32) -> u32 {
        let cell = self.cells[c];
        let seg = if o < 2 { cell & 0xFFFF } else { cell >> 16 };
        2 * seg + (o & 1)
    }

    pub(super) fn exit(&self, c: usize, o: u32) -> u32 {
        self.exits[4 * c + o as usize]
    }

    /// Calls `visit(entry)` for each segment of cell `c` from corner `o`: each next segment
    /// entered at its end nearer the current exit.
    pub(super) fn drive(&self, ends: &Ends, c: usize, o: u32, mut visit: impl FnMut(u32)) {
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
    pub(super) fn order<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn exit_before(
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
    pub(super) fn entry_at(&self, seq: &[u32], j: usize) -> Option<u32> {
        seq.get(j).map(|&v| self.entry(cell_of(v), corner_of(v)))
    }

    /// `linkc[j]`: exact cost of the link into the cell at position `j`; returns the total.
    pub(super) fn refresh<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn descend<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn perturb<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn reversed(&self, c: usize, o: u32) -> Option<u32> {
        let x = self.exit(c, o);
        (0..4).find(|&o2| self.entry(c, o2) == x)
    }

    /// 2-opt on the cell sequence: reverses runs of cells (each driven backwards) where that
    /// lowers the total (Euclidean bounds before exact costs); `linkc` as [`Self::refresh`]
    /// leaves it, kept up to date.
    pub(super) fn reverse_pass<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn move_pass<F: FnMut(Point, Point) -> f32>(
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
    pub(super) fn corner_dp<F: FnMut(Point, Point) -> f32>(
        &self,
        ctx: &mut Costs<F>,
        seq: &mut [u32],
    ) {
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

/// The link cost [`CellOrder::refresh`] stored at position `j`.
pub(super) fn link_at(linkc: &[u32], j: usize) -> f64 {
    f64::from(f32::from_bits(linkc[j]))
}

/// Cell index of a cell-sequence word.
pub(super) fn cell_of(v: u32) -> usize {
    (v & 0xFFFF) as usize
}

/// Corner of a cell-sequence word.
pub(super) fn corner_of(v: u32) -> u32 {
    (v >> 16) & 3
}
