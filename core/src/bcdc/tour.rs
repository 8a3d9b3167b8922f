//! Step 3 of BCDC: the cell order, a TSP over cells (greedy, 2-opt, or-opt, corner DP).

use heapless::Vec;

use super::cells::{entry_code, exit_code, Cells};
use super::*;

/// The link-cost cache over the caller's scratch: open addressing, `[key, value bits]` pairs.
pub(super) struct CostCache<'s, 'f, F> {
    pub(super) table: &'s mut [u32],
    pub(super) mask: usize,
    pub(super) cost: &'f mut F,
    pub(super) calls: u32,
}

/// Probes per lookup.
pub(super) const CACHE_PROBES: usize = 8;

impl<'s, 'f, F: FnMut(Point, Point) -> f32> CostCache<'s, 'f, F> {
    pub(super) fn new(scratch: &'s mut [u32], cost: &'f mut F) -> Self {
        let entries = scratch.len() / 2;
        let cap =
            if entries == 0 { 0 } else { 1usize << (usize::BITS - 1 - entries.leading_zeros()) };
        let table = &mut scratch[..2 * cap];
        table.fill(0);
        CostCache { table, mask: cap.wrapping_sub(1), cost, calls: 0 }
    }

    /// Routed cost between points `p` (id `pi`) and `q` (id `qi`), symmetric.
    pub(super) fn get(&mut self, pi: u32, p: Point, qi: u32, q: Point) -> f32 {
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
pub(super) struct Tour<'c> {
    pub(super) cells: &'c Cells,
    pub(super) start: Point,
    /// Cell per position.
    pub(super) order: Vec<u16, MAX_CELLS>,
    /// Orientation per position.
    pub(super) ori: Vec<u8, MAX_CELLS>,
    /// Link cost into each position (from the previous exit, or the start).
    pub(super) link: Vec<f32, MAX_CELLS>,
}

impl Tour<'_> {
    pub(super) fn corner(&self, c: u16, code: u8) -> Point {
        self.cells[c as usize].corners[code as usize]
    }

    pub(super) fn entry(&self, c: u16, o: u8) -> (u32, Point) {
        let code = entry_code(self.cells[c as usize].lanes, o);
        (c as u32 * 4 + code as u32, self.corner(c, code))
    }

    pub(super) fn exit(&self, c: u16, o: u8) -> (u32, Point) {
        let code = exit_code(self.cells[c as usize].lanes, o);
        (c as u32 * 4 + code as u32, self.corner(c, code))
    }

    pub(super) fn internal(&self, c: u16, o: u8) -> f32 {
        self.cells[c as usize].internal[o as usize]
    }

    pub(super) fn rev(&self, c: u16, o: u8) -> u8 {
        self.cells[c as usize].rev[o as usize]
    }

    /// Exit of position `i - 1`, or the start for `i == 0`.
    pub(super) fn exit_before(&self, i: usize) -> (u32, Point) {
        if i == 0 {
            (START_ID, self.start)
        } else {
            self.exit(self.order[i - 1], self.ori[i - 1])
        }
    }

    pub(super) fn len(&self) -> usize {
        self.order.len()
    }

    pub(super) fn total<F: FnMut(Point, Point) -> f32>(
        &mut self,
        cache: &mut CostCache<'_, '_, F>,
    ) -> f32 {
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
pub(super) fn greedy<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn two_opt<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn or_opt<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn move_chain(tour: &mut Tour, i: usize, len: usize, q: usize, reverse: bool) {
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

pub(super) fn tour_links<F: FnMut(Point, Point) -> f32>(
    tour: &mut Tour,
    cache: &mut CostCache<'_, '_, F>,
) -> f32 {
    tour.total(cache)
}

/// Exact best orientations for the current order (dynamic programming over the four corner
/// choices per cell); returns `true` if it changed anything for the better.
pub(super) fn best_orientations<F: FnMut(Point, Point) -> f32>(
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
