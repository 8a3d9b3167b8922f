//! The cell-tour engine: a small TSP over *cells*, each driven in one of four ways (entered at
//! one of its corners, which fixes the corner it is left at), with the link costs of the
//! visiting order's [`Costs`] cache.
//!
//! Two planners use it: the ISOC cell snake ([`super::cells`]: segments of neighbouring lines
//! chained into cells) and the BCDC baseline ([`crate::bcdc`]: the boustrophedon cells of its
//! sweep). Each brings its cells as a [`CellSet`] and runs one [`Search`]:
//! - constructions: [`greedy_nearest`] (the corner nearest the current position) and
//!   [`greedy_priced`] (the cheapest link among the nearest cells and the current cell's
//!   neighbours in a cell graph);
//! - moves: [`reverse_runs`] (2-opt: a run of cells driven backwards), [`move_cells`] (a single
//!   cell to its best place and way), [`move_chains`] (Or-opt: a chain of up to three cells
//!   elsewhere, as it is or backwards) and [`best_ways`] (the exact way of every cell for the
//!   sequence, by dynamic programming over the four ways);
//! - [`descend`]: rounds of the moves until a round gains nothing, and [`perturb()`]: an iterated
//!   local search (double bridges) around it.
//!
//! Costs are summed in the search's [`Sum`] type. Where the two searches differ (the sum type,
//! the relocation move, what a reversal does after it improves, whether the way DP applies an
//! equal result), [`Search`] names it: the plans of both planners are the project's reference
//! (the tables of `docs/bench.md`), and each search is kept exactly as it was measured.

use super::perturb::XorShift;
use super::*;

/// One of the four ways to drive a cell (`0..4`): the corner it is entered at, which fixes the
/// corner it is left at (the [`CellSet`] says which).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(transparent)]
pub(crate) struct Way(pub(crate) u8);

impl Way {
    /// The four ways.
    pub(crate) const ALL: [Way; 4] = [Way(0), Way(1), Way(2), Way(3)];
}

/// A position of the cell tour: the cell and the way it is driven.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(crate) struct Step {
    pub(crate) cell: u16,
    pub(crate) way: Way,
    /// Unused (keeps the step four bytes without padding, so steps live in `u32` scratch).
    spare: u8,
}

impl Step {
    pub(crate) fn new(cell: usize, way: Way) -> Step {
        Step { cell: cell as u16, way, spare: 0 }
    }
}

/// The cells a tour orders. Corners are end ids of the [`Costs`] cache's [`Ends`].
pub(crate) trait CellSet {
    /// The end at which cell `c` driven way `w` is entered.
    fn entry(&self, c: usize, w: Way) -> u32;
    /// The end at which cell `c` driven way `w` is left.
    fn exit(&self, c: usize, w: Way) -> u32;
    /// The length driven inside cell `c` driven way `w`, counted in the tour's cost (0: the
    /// search prices the links only).
    fn inner(&self, c: usize, w: Way) -> f32;
    /// The way that drives cell `c` backwards: entered where way `w` leaves it.
    fn backwards(&self, c: usize, w: Way) -> Option<Way>;
}

/// The number type a search sums link costs in.
pub(crate) trait Sum:
    Copy
    + PartialOrd
    + core::ops::Add<Output = Self>
    + core::ops::Sub<Output = Self>
    + core::ops::AddAssign
{
    const ZERO: Self;
    const MAX: Self;
    /// Smallest gain a move must bring ([`EPS`]).
    const EPS: Self;
    fn of(v: f32) -> Self;
}

impl Sum for f32 {
    const ZERO: f32 = 0.0;
    const MAX: f32 = f32::MAX;
    const EPS: f32 = EPS;
    fn of(v: f32) -> f32 {
        v
    }
}

impl Sum for f64 {
    const ZERO: f64 = 0.0;
    const MAX: f64 = f64::MAX;
    const EPS: f64 = EPS64;
    fn of(v: f32) -> f64 {
        f64::from(v)
    }
}

/// After a reversal improved the tour from a start position: go on from the next start, or try
/// further ends from the same start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Rescan {
    NextStart,
    SameStart,
}

/// How cells are moved to other places.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Relocation {
    /// [`move_cells`]: one cell at a time, to its best place and any of its four ways.
    Cells,
    /// [`move_chains`]: chains of up to this many cells, as they are or backwards.
    Chains(usize),
}

/// When [`best_ways`] applies the ways it found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ApplyWays {
    /// Always (they are never worse, and may trade equals).
    Always,
    /// Only when they lower the total by at least [`EPS`].
    IfBetter,
}

/// A cell-tour search: its rounds of moves, and the iterated local search around them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Search {
    /// Most rounds of [`descend`] (each: reversals, relocations, the way DP).
    pub(crate) rounds: usize,
    pub(crate) rescan: Rescan,
    pub(crate) relocation: Relocation,
    pub(crate) apply_ways: ApplyWays,
}

/// The memory of a cell tour: the sequence and the cost of the link into each position, the
/// DP's back-pointers, and the perturbation's saved sequence (all at least as long as the
/// number of cells toured).
pub(crate) struct CellTour<'s> {
    pub(crate) steps: &'s mut [Step],
    /// Cost of the link into each position (from the previous exit, or the start).
    pub(crate) links: &'s mut [f32],
    /// [`best_ways`]: per position, the best way of the previous position for each way here.
    pub(crate) back: &'s mut [[Way; 4]],
    /// [`perturb()`]: the sequence before the perturbation.
    pub(crate) backup: &'s mut [Step],
}

impl CellTour<'_> {
    /// Exit before position `j` (the start for `j = 0`).
    #[inline]
    fn exit_before<C: CellSet>(&self, cells: &C, start: u32, j: usize) -> u32 {
        if j == 0 {
            start
        } else {
            let s = self.steps[j - 1];
            cells.exit(s.cell as usize, s.way)
        }
    }

    /// Entry at position `j` (`None` past the end).
    #[inline]
    fn entry_at<C: CellSet>(&self, cells: &C, j: usize) -> Option<u32> {
        self.steps.get(j).map(|s| cells.entry(s.cell as usize, s.way))
    }

    /// Prices the link into every position into `links`; returns the total (links and the
    /// cells' inner lengths).
    pub(crate) fn refresh<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
        &mut self,
        cells: &C,
        costs: &mut Costs<F>,
    ) -> S {
        let start = costs.ends.start_id();
        let mut total = S::ZERO;
        for j in 0..self.steps.len() {
            let (p, e) = (self.exit_before(cells, start, j), self.entry_at(cells, j).unwrap_or(0));
            let c = costs.cost(p, e);
            self.links[j] = c;
            let s = self.steps[j];
            total += S::of(c) + S::of(cells.inner(s.cell as usize, s.way));
        }
        total
    }
}

/// Greedy construction into `tour.steps`: from the current position, the cell whose entry
/// (over its four ways) is nearest by straight line. `visited`: a bit per cell.
pub(crate) fn greedy_nearest<C: CellSet>(
    cells: &C,
    ends: &Ends,
    n_cells: usize,
    visited: &mut [u32],
    tour: &mut CellTour,
) {
    visited.fill(0);
    let mut cur = ends.start_id();
    for slot in tour.steps.iter_mut() {
        let pc = ends.pt(cur);
        let mut best = (f32::MAX, 0usize, Way(0));
        for c in 0..n_cells {
            if (visited[c / 32] >> (c % 32)) & 1 == 1 {
                continue;
            }
            for w in Way::ALL {
                let d = pc.dist2(ends.pt(cells.entry(c, w)));
                if d < best.0 {
                    best = (d, c, w);
                }
            }
        }
        let (_, c, w) = best;
        visited[c / 32] |= 1 << (c % 32);
        *slot = Step::new(c, w);
        cur = cells.exit(c, w);
    }
}

/// Straight-line candidates of [`greedy_priced`] (the current cell's graph neighbours are
/// added).
pub(crate) const PRICED_CANDIDATES: usize = 8;
/// Most graph neighbours [`greedy_priced`] adds.
const PRICED_NEIGHBOURS: usize = 16;

/// Greedy construction into `tour.steps` over the cells `toured`: from the current position,
/// the cheapest next cell and way (link plus inner length, priced) among the
/// [`PRICED_CANDIDATES`] nearest unvisited cells and the unvisited neighbours of the current
/// cell in the graph `edges`. `visited`: a bit per cell of the set (`edges` may name cells not
/// toured). Leaves `tour.links` set.
pub(crate) fn greedy_priced<C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    toured: &[u16],
    edges: &[[u16; 2]],
    visited: &mut [u32],
    tour: &mut CellTour,
) {
    // cells not toured count as visited
    visited.fill(u32::MAX);
    for &c in toured {
        visited[c as usize / 32] &= !(1 << (c % 32));
    }
    let is_visited = |v: &[u32], c: u16| (v[c as usize / 32] >> (c % 32)) & 1 == 1;
    let ends = costs.ends;
    let mut cur = ends.start_id();
    let mut cur_cell: Option<u16> = None;
    for k in 0..toured.len() {
        let pc = ends.pt(cur);
        let mut cand: heapless::Vec<(f32, u16), { PRICED_CANDIDATES + PRICED_NEIGHBOURS }> =
            heapless::Vec::new();
        for &c in toured.iter().filter(|&&c| !is_visited(visited, c)) {
            let d = Way::ALL
                .iter()
                .map(|&w| pc.dist(ends.pt(cells.entry(c as usize, w))))
                .fold(f32::MAX, f32::min);
            if cand.len() < PRICED_CANDIDATES {
                let _ = cand.push((d, c));
            } else if let Some(w) = cand.iter_mut().max_by(|x, y| x.0.total_cmp(&y.0)) {
                if d < w.0 {
                    *w = (d, c);
                }
            }
        }
        if let Some(cc) = cur_cell {
            for &[p, q] in edges {
                let other = if p == cc {
                    q
                } else if q == cc {
                    p
                } else {
                    continue;
                };
                if !is_visited(visited, other)
                    && !cand.iter().any(|x| x.1 == other)
                    && cand.push((0.0, other)).is_err()
                {
                    break;
                }
            }
        }
        let (_, c, w, l) = cheapest_way(cells, costs, cur, pc, &cand);
        visited[c as usize / 32] |= 1 << (c % 32);
        tour.steps[k] = Step::new(c as usize, w);
        tour.links[k] = l;
        cur = cells.exit(c as usize, w);
        cur_cell = Some(c);
    }
}

/// [`greedy_priced`]'s step: the cheapest (cell, way) of the candidates `cand` from end `cur`
/// at `pc`, as (priced length, cell, way, link). A function of its own (not inlined): its
/// option list (768 B) stays out of the caller's frame (the Cortex-M budget of 1 KiB a frame).
#[inline(never)]
fn cheapest_way<C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    cur: u32,
    pc: Point,
    cand: &[(f32, u16)],
) -> (f32, u16, Way, f32) {
    let ends = costs.ends;
    // (cell, way) by straight-line lower bound, priced cheapest first
    let mut options: heapless::Vec<
        (f32, u16, Way),
        { 4 * (PRICED_CANDIDATES + PRICED_NEIGHBOURS) },
    > = heapless::Vec::new();
    for &(_, c) in cand.iter() {
        for w in Way::ALL {
            let e = ends.pt(cells.entry(c as usize, w));
            let _ = options.push((pc.dist(e) + cells.inner(c as usize, w), c, w));
        }
    }
    options.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    // the first option stands unless a cheaper one is found (costs may be huge)
    let (_, c0, w0) = options[0];
    let mut best = (f32::MAX, c0, w0, f32::MAX);
    for &(lb, c, w) in options.iter() {
        if lb >= best.0 {
            break;
        }
        let l = costs.cost(cur, cells.entry(c as usize, w));
        let v = l + cells.inner(c as usize, w);
        if v < best.0 {
            best = (v, c, w, l);
        }
    }
    if best.3 == f32::MAX {
        best.3 = costs.cost(cur, cells.entry(c0 as usize, w0));
    }
    best
}

/// 2-opt on the cell sequence: reverses runs of cells (each driven backwards, when every cell
/// of the run can be) where that lowers the total by at least [`EPS`] (straight-line bounds
/// before priced costs). `tour.links` as [`CellTour::refresh`] leaves them, kept up to date.
/// Returns `true` if it changed the tour.
pub(crate) fn reverse_runs<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
    rescan: Rescan,
) -> bool {
    let nc = tour.steps.len();
    let start = costs.ends.start_id();
    let mut improved = false;
    for i in 0..nc {
        let mut j = i + 1;
        while j < nc {
            let p = tour.exit_before(cells, start, i);
            let si = tour.steps[i];
            let ei = cells.entry(si.cell as usize, si.way);
            let sj = tour.steps[j];
            let xj = cells.exit(sj.cell as usize, sj.way);
            let nx = tour.entry_at(cells, j + 1);
            j += 1;
            // after the reversal: p -> exit of j (now its entry), entry of i (now its exit)
            // -> next
            let old = S::of(tour.links[i]) + nx.map_or(S::ZERO, |_| S::of(tour.links[j]));
            // the straight-line bounds, the second only if the first leaves room
            let (pp, pei) = (costs.ends.pt(p), costs.ends.pt(ei));
            let lb1 = S::of(libm::sqrtf(pp.dist2(costs.ends.pt(xj))));
            if lb1 >= old - S::EPS {
                continue;
            }
            let lb = lb1 + nx.map_or(S::ZERO, |q| S::of(libm::sqrtf(pei.dist2(costs.ends.pt(q)))));
            if lb >= old - S::EPS {
                continue;
            }
            let new = S::of(costs.cost(p, xj)) + nx.map_or(S::ZERO, |q| S::of(costs.cost(ei, q)));
            let run = &mut tour.steps[i..j];
            if new >= old - S::EPS
                || !run.iter().all(|s| cells.backwards(s.cell as usize, s.way).is_some())
            {
                continue;
            }
            run.reverse();
            for s in run.iter_mut() {
                s.way = cells.backwards(s.cell as usize, s.way).unwrap_or(s.way);
            }
            tour.refresh::<S, C, F>(cells, costs);
            improved = true;
            if rescan == Rescan::NextStart {
                break;
            }
        }
    }
    improved
}

/// Moves single cells to the place and way that lowers the total most, by at least [`EPS`]
/// (each better candidate by [`EPS`] more; straight-line bounds before priced costs).
/// `tour.links` kept up to date. Returns `true` if it changed the tour.
pub(crate) fn move_cells<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
) -> bool {
    let nc = tour.steps.len();
    let start = costs.ends.start_id();
    let mut improved = false;
    for j in 0..nc {
        let c = tour.steps[j].cell as usize;
        let p = tour.exit_before(cells, start, j);
        let nx = tour.entry_at(cells, j + 1);
        // saving of taking cell j out
        let gain = S::of(tour.links[j])
            + nx.map_or(S::ZERO, |q| S::of(tour.links[j + 1]) - S::of(costs.cost(p, q)));
        let mut best: Option<(S, usize, Way)> = None;
        // the cell's four ways, their ends and points looked up once
        let ways: [(u32, u32, Point, Point); 4] = core::array::from_fn(|w| {
            let (e2, x2) = (cells.entry(c, Way(w as u8)), cells.exit(c, Way(w as u8)));
            (e2, x2, costs.ends.pt(e2), costs.ends.pt(x2))
        });
        for g in 0..=nc {
            if g == j || g == j + 1 {
                continue;
            }
            let gp = tour.exit_before(cells, start, g);
            let gn = tour.entry_at(cells, g);
            let (pgp, pgn) = (costs.ends.pt(gp), gn.map(|q| costs.ends.pt(q)));
            let base = gn.map_or(S::ZERO, |_| S::of(tour.links[g]));
            for (w2, &(e2, x2, pe2, px2)) in ways.iter().enumerate() {
                let bar = best.map_or(gain, |b| b.0);
                // the straight-line bounds, the second only if the first leaves room
                let lb1 = S::of(libm::sqrtf(pgp.dist2(pe2)));
                if lb1 - base >= bar - S::EPS {
                    continue;
                }
                let lb = lb1 + pgn.map_or(S::ZERO, |q| S::of(libm::sqrtf(px2.dist2(q))));
                if lb - base >= bar - S::EPS {
                    continue;
                }
                let add = S::of(costs.cost(gp, e2))
                    + gn.map_or(S::ZERO, |q| S::of(costs.cost(x2, q)))
                    - base;
                if add < bar - S::EPS {
                    best = Some((add, g, Way(w2 as u8)));
                }
            }
        }
        if let Some((_, g, w2)) = best {
            move_run(tour, j, 1, g);
            let to = if g < j { g } else { g - 1 };
            tour.steps[to] = Step::new(c, w2);
            tour.refresh::<S, C, F>(cells, costs);
            improved = true;
        }
    }
    improved
}

/// Or-opt on the cell sequence: moves a chain of up to `longest` cells elsewhere, as it is or
/// backwards, where that lowers the total by at least [`EPS`] (straight-line bounds before
/// priced costs, the bridge priced once). `tour.links` kept up to date. Returns `true` if it
/// changed the tour.
pub(crate) fn move_chains<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
    longest: usize,
) -> bool {
    let m = tour.steps.len();
    let start = costs.ends.start_id();
    let ends = costs.ends;
    let mut improved = false;
    for len in 1..=longest.min(m.saturating_sub(1)) {
        let mut i = 0;
        while i + len <= m {
            // the chain is i..e; removing it replaces the links into i and e by p -> entry(e)
            let e = i + len;
            let p = tour.exit_before(cells, start, i);
            let after = tour.entry_at(cells, e);
            let bridge_lb = after.map_or(S::ZERO, |q| S::of(ends.pt(p).dist(ends.pt(q))));
            let removed = S::of(tour.links[i]) + if e < m { S::of(tour.links[e]) } else { S::ZERO };
            if removed - bridge_lb <= S::EPS {
                i += 1;
                continue;
            }
            let mut bridge: Option<S> = None;
            let (first, last) = (tour.steps[i], tour.steps[e - 1]);
            let back = |s: Step| cells.backwards(s.cell as usize, s.way).unwrap_or(s.way);
            // chain ends, as it is and backwards: (entry, exit)
            let fwd = (
                cells.entry(first.cell as usize, first.way),
                cells.exit(last.cell as usize, last.way),
            );
            let bwd = (
                cells.entry(last.cell as usize, back(last)),
                cells.exit(first.cell as usize, back(first)),
            );
            let mut best: Option<(S, usize, bool)> = None;
            // insert before position q of the tour (q in 0..=m, not inside i..=e)
            for q in (0..=m).filter(|&q| q <= i || q > e) {
                if q == i {
                    continue; // the same place (or only the direction changes: reversals)
                }
                let a = tour.exit_before(cells, start, q);
                let b = tour.entry_at(cells, q);
                let old_link = if q < m { S::of(tour.links[q]) } else { S::ZERO };
                let (pa, pb) = (ends.pt(a), b.map(|b| ends.pt(b)));
                for (backwards, (en, ex)) in [(false, fwd), (true, bwd)] {
                    let lb = S::of(pa.dist(ends.pt(en)))
                        + pb.map_or(S::ZERO, |pb| S::of(ends.pt(ex).dist(pb)))
                        - old_link;
                    let bridge_v = bridge.unwrap_or(bridge_lb);
                    if bridge_v - removed + lb >= S::ZERO - S::EPS
                        || best.is_some_and(|bb| bridge_v - removed + lb >= bb.0)
                    {
                        continue;
                    }
                    let bv = match bridge {
                        Some(v) => v,
                        None => {
                            let v = after.map_or(S::ZERO, |q| S::of(costs.cost(p, q)));
                            bridge = Some(v);
                            v
                        }
                    };
                    let l_in = S::of(costs.cost(a, en));
                    let l_out = b.map_or(S::ZERO, |b| S::of(costs.cost(ex, b)));
                    let delta = bv - removed + l_in + l_out - old_link;
                    if delta < S::ZERO - S::EPS && best.is_none_or(|bb| delta < bb.0) {
                        best = Some((delta, q, backwards));
                    }
                }
            }
            if let Some((_, q, backwards)) = best {
                let to = move_run(tour, i, len, q);
                if backwards {
                    let chain = &mut tour.steps[to..to + len];
                    chain.reverse();
                    for s in chain.iter_mut() {
                        s.way = back(*s);
                    }
                }
                tour.refresh::<S, C, F>(cells, costs);
                improved = true;
            } else {
                i += 1;
            }
        }
    }
    improved
}

/// Moves the run `i..i + len` of steps to before position `q` (of the sequence before the move,
/// not inside the run); returns the run's new first position.
fn move_run(tour: &mut CellTour, i: usize, len: usize, q: usize) -> usize {
    if q <= i {
        tour.steps[q..i + len].rotate_right(len);
        q
    } else {
        tour.steps[i..q].rotate_left(len);
        q - len
    }
}

/// The exact way of every cell for the sequence: dynamic programming over the four ways of
/// each cell (a link is priced only when its straight-line bound could beat the best so far).
/// Returns `true` if it changed the tour for the better.
pub(crate) fn best_ways<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
    apply: ApplyWays,
) -> bool {
    let m = tour.steps.len();
    if m == 0 {
        return false;
    }
    let before = tour.refresh::<S, C, F>(cells, costs);
    let start = costs.ends.start_id();
    let c0 = tour.steps[0].cell as usize;
    let mut d = [S::ZERO; 4];
    for (w, v) in d.iter_mut().enumerate() {
        let w = Way(w as u8);
        *v = S::of(costs.cost(start, cells.entry(c0, w))) + S::of(cells.inner(c0, w));
    }
    for j in 1..m {
        let (cp, c) = (tour.steps[j - 1].cell as usize, tour.steps[j].cell as usize);
        let mut nd = [S::MAX; 4];
        let mut back = [Way(0); 4];
        for (w, slot) in nd.iter_mut().enumerate() {
            let e = cells.entry(c, Way(w as u8));
            for (wp, &dp) in d.iter().enumerate() {
                let x = cells.exit(cp, Way(wp as u8));
                if dp + S::of(costs.ends.lb(x, e)) >= *slot {
                    continue;
                }
                let v = dp + S::of(costs.cost(x, e));
                if v < *slot {
                    *slot = v;
                    back[w] = Way(wp as u8);
                }
            }
            *slot += S::of(cells.inner(c, Way(w as u8)));
        }
        tour.back[j] = back;
        d = nd;
    }
    let mut w = (0..4).fold(0usize, |b, w| if d[w] < d[b] { w } else { b });
    let better = d[w] < before - S::EPS;
    if apply == ApplyWays::IfBetter && !better {
        return false;
    }
    for j in (0..m).rev() {
        tour.steps[j].way = Way(w as u8);
        w = tour.back[j][w].0 as usize;
    }
    tour.refresh::<S, C, F>(cells, costs);
    better
}

/// Rounds of the search's moves (reversals, relocations, the way DP) until a round lowers the
/// total by less than [`EPS`], at most `search.rounds`; returns the total.
pub(crate) fn descend<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
    search: &Search,
) -> S {
    let mut total = tour.refresh::<S, C, F>(cells, costs);
    for _ in 0..search.rounds {
        let before = total;
        reverse_runs::<S, C, F>(cells, costs, tour, search.rescan);
        match search.relocation {
            Relocation::Cells => move_cells::<S, C, F>(cells, costs, tour),
            Relocation::Chains(longest) => move_chains::<S, C, F>(cells, costs, tour, longest),
        };
        best_ways::<S, C, F>(cells, costs, tour, search.apply_ways);
        total = tour.refresh::<S, C, F>(cells, costs);
        if total >= before - S::EPS {
            break;
        }
    }
    total
}

/// Perturbation rounds of [`perturb()`]: this divided by the squared number of cells...
pub(crate) const PERTURB_WORK: usize = 5_000;
/// ... and at most this many, and this many per cell (a few cells have few rearrangements).
pub(crate) const PERTURB_MAX_ROUNDS: usize = 300;
pub(crate) const PERTURB_ROUNDS_PER_CELL: usize = 8;

/// Iterated local search on the cell sequence: a double bridge (two neighbouring runs of cells
/// swapped), then [`descend`]; kept if the total fell, else undone (`tour.backup` holds the
/// sequence meanwhile). The number of rounds shrinks with the square of the number of cells,
/// so the work stays bounded. Deterministic (xorshift, fixed seed).
pub(crate) fn perturb<S: Sum, C: CellSet, F: FnMut(Point, Point) -> f32>(
    cells: &C,
    costs: &mut Costs<F>,
    tour: &mut CellTour,
    search: &Search,
) {
    let nc = tour.steps.len();
    if nc < 3 {
        return;
    }
    let rounds =
        (PERTURB_WORK / (nc * nc)).min(PERTURB_MAX_ROUNDS).min(PERTURB_ROUNDS_PER_CELL * nc);
    let mut best = tour.refresh::<S, C, F>(cells, costs);
    let mut rng = XorShift(0x2545_F491_4F6C_DD1Du64 ^ nc as u64);
    let mut next = |m: usize| rng.below(m);
    for _ in 0..rounds {
        tour.backup[..nc].copy_from_slice(tour.steps);
        // runs [i, j) and [j, k) swapped
        let i = next(nc - 1);
        let j = i + 1 + next(nc - 1 - i);
        let k = j + 1 + next(nc - j);
        tour.steps[i..k].rotate_left(j - i);
        let cost = descend::<S, C, F>(cells, costs, tour, search);
        if cost < best - S::EPS {
            best = cost;
        } else {
            tour.steps.copy_from_slice(&tour.backup[..nc]);
        }
    }
    tour.refresh::<S, C, F>(cells, costs);
}
