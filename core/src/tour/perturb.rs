//! Iterated local search: double-bridge perturbations of the visit sequence, each repaired
//! by the local search from the ends it touched.

use super::local::{flip_at, try_move_chain, two_opt_node};
use super::*;

/// The perturbations' random numbers: xorshift64, deterministic from its seed.
pub(super) struct XorShift(pub(super) u64);

impl XorShift {
    /// The next number below `m` (> 0).
    pub(super) fn below(&mut self, m: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % m as u64) as usize
    }
}

/// Perturbation rounds: at least this many, and about one per four segments up to the maximum.
pub(super) const PERTURB_MIN_ROUNDS: usize = 16;
pub(super) const PERTURB_MAX_ROUNDS: usize = 400;
/// Largest run of visits a perturbation moves.
pub(super) const PERTURB_SPAN: usize = 8;

/// Iterated local search: swaps two short adjacent runs of visits (a segment-level
/// double bridge), repairs by local search from the ends it touched, keeps the result if the
/// total fell, else restores the saved tour. Deterministic (xorshift with a fixed seed); at most
/// `n` extra `link_cost` calls overall.
pub(super) fn perturb<F: FnMut(Point, Point) -> f32>(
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
