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

/// Exact-cost cache over the caller's cost function: an open-addressing table of
/// [`Costs::slots`] slots, each a key (the unordered pair of end ids, `lo * e + hi + 1`, 0 =
/// empty) and a value (the cost's `f32` bits).
///
/// # Compact slots, the same table
/// A slot is stored in [`key_bits`] bits of key (as many as the largest key `e (e - 1)` needs:
/// 23 for the 2 225 ends of 03_001's largest order, 20 for 1 000 ends) and 32 of value, keys and
/// values apart ([`cache_words`]): 52 to 55 bits where a slot of two words took 64. The slot **count** is not taken from the words given but from the *nominal*
/// scratch, the one that would hold two words a slot ([`cache_slots_for`] of the given words
/// plus `nominal_extra`): the same count as the two-word table the order was first measured
/// with, the same home slot and probe run for every key, so the same lookups hit, miss and
/// evict. The order's work is bounded by its calls of the link cost (the perturbation phase
/// stops after `n` of them, and a call is a miss), so equal hits and misses mean equal orders:
/// the compact table changes no plan, by construction, only the bytes it takes.
pub(crate) struct Costs<'s, F> {
    pub(crate) ends: Ends<'s>,
    pub(crate) link: &'s mut F,
    /// The values: `f32` bits, one word a slot (meaningful where the key is not 0).
    values: &'s mut [u32],
    /// The keys, [`Self::key_bits`] bits a slot from bit 0 of word 0 up (0 = empty), and a
    /// word of padding (a key is read as the two words it starts in).
    keys: &'s mut [u32],
    /// Bits of a key ([`key_bits`]).
    key_bits: u32,
    /// The mask of a key's bits.
    key_mask: u64,
    /// Calls of `link`.
    pub(crate) calls: u32,
    /// Local-search moves still allowed (a hard bound on the work, whatever the costs).
    pub(crate) moves_left: u32,
}

impl<'s, F: FnMut(Point, Point) -> f32> Costs<'s, F> {
    /// The cache over `scratch` for the ends of `n` segments, its slot count that of a scratch
    /// of `scratch.len() + nominal_extra` words of two-word slots ([`cache_slots_for`]: the
    /// largest power of two that fits, at most [`CACHE_GROWTH`] times the recommended count),
    /// stored compact ([`cache_words`]). No move budget ([`Self::moves_left`]: set it).
    /// `Err(words)`: the cache words it needs and `scratch` does not hold (the nominal scratch
    /// holds fewer than [`MIN_CACHE_SLOTS`] two-word slots, or `scratch` not the compact table).
    pub(crate) fn new(
        ends: Ends<'s>,
        link: &'s mut F,
        scratch: &'s mut [u32],
        nominal_extra: usize,
    ) -> Result<Self, usize> {
        let slots = cache_slots_for(ends.segs.len(), scratch.len() + nominal_extra);
        if slots == 0 {
            return Err(2 * MIN_CACHE_SLOTS);
        }
        let words = cache_words(slots, ends.e);
        if words > scratch.len() {
            return Err(words);
        }
        let (values, keys) = scratch[..words].split_at_mut(slots);
        keys.fill(0); // every slot empty (a value is read only under its key)
        let bits = key_bits(ends.e);
        let key_mask = (1u64 << bits) - 1;
        Ok(Costs { ends, link, values, keys, key_bits: bits, key_mask, calls: 0, moves_left: 0 })
    }

    /// Slots of the table (a power of two).
    pub(crate) fn slots(&self) -> usize {
        self.values.len()
    }

    /// The word and bit where slot `s`'s key starts.
    #[inline]
    fn key_place(&self, s: usize) -> (usize, u32) {
        let bit = s * self.key_bits as usize;
        (bit >> 5, (bit & 31) as u32)
    }

    /// The key stored in slot `s` (0: empty).
    #[inline]
    fn key_at(&self, s: usize) -> u32 {
        let (w, shift) = self.key_place(s);
        let pair = u64::from(self.keys[w]) | u64::from(self.keys[w + 1]) << 32;
        ((pair >> shift) & self.key_mask) as u32
    }

    /// Stores `key` in slot `s`.
    #[inline]
    fn set_key(&mut self, s: usize, key: u32) {
        let (w, shift) = self.key_place(s);
        let pair = u64::from(self.keys[w]) | u64::from(self.keys[w + 1]) << 32;
        let pair = (pair & !(self.key_mask << shift)) | (u64::from(key) & self.key_mask) << shift;
        self.keys[w] = pair as u32;
        self.keys[w + 1] = (pair >> 32) as u32;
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
        let slots = self.slots();
        let mask = slots - 1;
        let home = (key.wrapping_mul(0x9E37_79B1) >> 7) as usize & mask;
        let mut free = None;
        for k in 0..MAX_PROBE.min(slots) {
            let s = (home + k) & mask;
            let stored = self.key_at(s);
            if stored == key {
                return f32::from_bits(self.values[s]);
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
        self.set_key(s, key);
        self.values[s] = v.to_bits();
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
