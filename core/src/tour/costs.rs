//! End points by id and the cache of exact link costs.

use super::*;

/// End points by id and their Euclidean distances.
#[derive(Clone, Copy)]
pub(crate) struct Ends<'s> {
    pub(crate) segs: &'s [Item],
    pub(crate) start: Point,
    /// Number of ends, the start included (`2 n + 1`).
    pub(crate) e: usize,
}

impl Ends<'_> {
    #[inline]
    pub(crate) fn pt(&self, id: u32) -> Point {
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
    pub(crate) fn lb(&self, i: u32, j: u32) -> f32 {
        libm::sqrtf(self.pt(i).dist2(self.pt(j)))
    }

    pub(crate) fn start_id(&self) -> u32 {
        (self.e - 1) as u32
    }
}

/// Exact-cost cache over the caller's cost function.
pub(crate) struct Costs<'s, F> {
    pub(crate) ends: Ends<'s>,
    pub(crate) link: &'s mut F,
    /// `2 * slots` words: key (`lo * e + hi + 1`, 0 = empty), value (`f32` bits).
    pub(crate) cache: &'s mut [u32],
    /// Calls of `link`.
    pub(crate) calls: u32,
    /// Local-search moves still allowed (a hard bound on the work, whatever the costs).
    pub(crate) moves_left: u32,
}

impl<'s, F: FnMut(Point, Point) -> f32> Costs<'s, F> {
    /// The cache over `scratch` for the ends of `n` segments: the largest power of two of slots
    /// that fits, at most [`CACHE_GROWTH`] times the recommended count; `None` if `scratch`
    /// holds fewer than [`MIN_CACHE_SLOTS`] slots. No move budget ([`Self::moves_left`]: set it).
    pub(crate) fn new(ends: Ends<'s>, link: &'s mut F, scratch: &'s mut [u32]) -> Option<Self> {
        if scratch.len() < 2 * MIN_CACHE_SLOTS {
            return None;
        }
        let n = ends.segs.len();
        let mut slots = MIN_CACHE_SLOTS;
        while slots * 4 <= scratch.len() && slots < CACHE_GROWTH * cache_slots(n) {
            slots *= 2;
        }
        let cache = &mut scratch[..2 * slots];
        cache.fill(0);
        Some(Costs { ends, link, cache, calls: 0, moves_left: 0 })
    }

    #[inline]
    pub(crate) fn lb(&self, i: u32, j: u32) -> f32 {
        self.ends.lb(i, j)
    }

    /// Exact cost in `f64`, so gains of a few costs are computed without rounding and an
    /// accepted move always lowers the total.
    #[inline]
    pub(crate) fn c(&mut self, i: u32, j: u32) -> f64 {
        f64::from(self.cost(i, j))
    }

    /// Takes one move from the budget; `false` when it is spent.
    pub(crate) fn spend(&mut self) -> bool {
        if self.moves_left == 0 {
            return false;
        }
        self.moves_left -= 1;
        true
    }

    /// Exact (cached) cost of the link between ends `i` and `j`.
    pub(crate) fn cost(&mut self, i: u32, j: u32) -> f32 {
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
pub(crate) fn tour_cost<F: FnMut(Point, Point) -> f32>(ctx: &mut Costs<F>, t: &[u32]) -> f32 {
    let mut total = 0.0f64;
    for k in 0..(t.len() - 1) / 2 {
        total += f64::from(ctx.cost(t[2 * k], t[2 * k + 1]));
    }
    total as f32
}
