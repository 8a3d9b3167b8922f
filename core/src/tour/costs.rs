//! End points by id and the cache of exact link costs.

use super::*;

/// End points by id and their Euclidean distances.
#[derive(Clone, Copy)]
pub(super) struct Ends<'s> {
    pub(super) segs: &'s [SegmentEnds],
    pub(super) start: Point,
    /// Number of ends, the start included (`2 n + 1`).
    pub(super) e: usize,
}

impl Ends<'_> {
    #[inline]
    pub(super) fn pt(&self, id: u32) -> Point {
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
    pub(super) fn lb(&self, i: u32, j: u32) -> f32 {
        libm::sqrtf(self.pt(i).dist2(self.pt(j)))
    }

    pub(super) fn start_id(&self) -> u32 {
        (self.e - 1) as u32
    }
}

/// Exact-cost cache over the caller's cost function.
pub(super) struct Costs<'s, F> {
    pub(super) ends: Ends<'s>,
    pub(super) link: &'s mut F,
    /// `2 * slots` words: key (`lo * e + hi + 1`, 0 = empty), value (`f32` bits).
    pub(super) cache: &'s mut [u32],
    /// Calls of `link`.
    pub(super) calls: u32,
    /// Local-search moves still allowed (a hard bound on the work, whatever the costs).
    pub(super) moves_left: u32,
}

impl<F: FnMut(Point, Point) -> f32> Costs<'_, F> {
    #[inline]
    pub(super) fn lb(&self, i: u32, j: u32) -> f32 {
        self.ends.lb(i, j)
    }

    /// Exact cost in `f64`, so gains of a few costs are computed without rounding and an
    /// accepted move always lowers the total.
    #[inline]
    pub(super) fn c(&mut self, i: u32, j: u32) -> f64 {
        f64::from(self.cost(i, j))
    }

    /// Takes one move from the budget; `false` when it is spent.
    pub(super) fn spend(&mut self) -> bool {
        if self.moves_left == 0 {
            return false;
        }
        self.moves_left -= 1;
        true
    }

    /// Exact (cached) cost of the link between ends `i` and `j`.
    pub(super) fn cost(&mut self, i: u32, j: u32) -> f32 {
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
pub(super) fn tour_cost<F: FnMut(Point, Point) -> f32>(ctx: &mut Costs<F>, t: &[u32]) -> f32 {
    let mut total = 0.0f64;
    for k in 0..(t.len() - 1) / 2 {
        total += f64::from(ctx.cost(t[2 * k], t[2 * k + 1]));
    }
    total as f32
}
