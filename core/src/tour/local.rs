//! Local search on the visit sequence: 2-opt, Or-opt and segment flips on neighbour lists.

use super::*;

/// The visit sequence as end ids (`t[0]` the start, then entry/exit pairs) and each end's
/// position. Links join `t[2k]` and `t[2k + 1]`.
pub(super) struct Tour<'s> {
    pub(super) t: &'s mut [u32],
    pub(super) pos: &'s mut [u32],
}

impl Tour<'_> {
    /// Position of the link partner of position `i` (`None` past the last exit).
    #[inline]
    pub(super) fn partner(&self, i: usize) -> Option<usize> {
        if (i & 1) == 0 {
            (i + 1 < self.t.len()).then_some(i + 1)
        } else {
            Some(i - 1)
        }
    }

    pub(super) fn reverse(&mut self, lo: usize, hi: usize) {
        self.t[lo..=hi].reverse();
        self.reindex(lo, hi);
    }

    pub(super) fn reindex(&mut self, lo: usize, hi: usize) {
        for i in lo..=hi {
            self.pos[self.t[i] as usize] = i as u32;
        }
    }
}

/// One pass of 2-opt moves (segment flips included) driven by the neighbour lists.
pub(super) fn two_opt_pass<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn two_opt_node<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn or_opt_pass<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn try_move_chain<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn flip_pass<F: FnMut(Point, Point) -> f32>(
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
pub(super) fn flip_at<F: FnMut(Point, Point) -> f32>(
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
pub(super) struct Active<'s> {
    pub(super) bits: &'s mut [u32],
    pub(super) cursor: usize,
}

impl Active<'_> {
    #[inline]
    pub(super) fn mark(&mut self, id: u32) {
        self.bits[id as usize / 32] |= 1 << (id % 32);
    }

    pub(super) fn clear(&mut self) {
        self.bits.fill(0);
        self.cursor = 0;
    }

    /// Takes an active end (`None` when there is none).
    pub(super) fn pop(&mut self) -> Option<u32> {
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
