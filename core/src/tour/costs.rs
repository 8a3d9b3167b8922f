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
///
/// # A table smaller than its slot count (a controller's scratch)
/// Where the words given do not hold the compact table of the nominal slot count (a layout
/// whose scratch is smaller than its nominal one, [`crate::workspace::WorkspaceLayout::with_lean_scratch`]),
/// the nominal table is *emulated* in fewer physical slots ([`sparse_cache_words`]): a physical
/// slot holds a nominal slot's key, its distance from the key's home (below [`MAX_PROBE`]) and
/// its value, filed by open addressing from the nominal slot's own number. Every nominal slot
/// then reads as it would in the nominal table, so every lookup hits, misses and evicts as
/// there: the same orders. A table whose keys outgrow the physical slots (one is kept empty)
/// stops caching and the order fails with the [`crate::error::Buffer::Scratch`] capacity error
/// of the nominal table's words ([`Self::short_of`]): never a different order.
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
    /// Slots of the nominal table (a power of two): [`Self::values`]' length, or more where
    /// the table is emulated in fewer physical slots ([`Self::sparse`]).
    nominal_slots: usize,
    /// The nominal table emulated in `values.len()` physical slots (a physical slot's key
    /// holds the nominal key and, above its [`key_bits`], the distance from its home).
    sparse: Option<Sparse>,
}

/// The emulated table's book-keeping ([`Costs`], "A table smaller than its slot count").
#[derive(Clone, Copy)]
struct Sparse {
    /// Bits of the nominal key (below the home distance).
    key_bits: u32,
    /// Physical slots in use (at most `values.len() - 1`: one stays empty, ending every probe).
    used: usize,
    /// Words the nominal compact table needs ([`cache_words`]), when a key found no physical
    /// slot (the order is then given up).
    short: Option<usize>,
}

/// Bits of a physical slot's distance from its key's home in the emulated table (below
/// [`MAX_PROBE`]).
const HOME_DISTANCE_BITS: u32 = 4;
const _: () = assert!(MAX_PROBE <= 1 << HOME_DISTANCE_BITS);

/// `u32` words the emulated table of `slots` physical slots takes for `e` ends (a value word a
/// slot, then the keys with their home distances, a word of padding); `None` where a key and
/// its distance exceed 32 bits (the emulation is not offered: the order needs the compact
/// table).
pub(crate) const fn sparse_cache_words(slots: usize, e: usize) -> Option<usize> {
    let bits = key_bits(e) + HOME_DISTANCE_BITS;
    if bits > 32 {
        return None;
    }
    Some(slots + (slots * bits as usize).div_ceil(32) + 1)
}

/// Home slot of `key` in a table of `mask + 1` slots.
#[inline]
fn home_of(key: u32, mask: usize) -> usize {
    (key.wrapping_mul(0x9E37_79B1) >> 7) as usize & mask
}

impl<'s, F: FnMut(Point, Point) -> f32> Costs<'s, F> {
    /// The cache over `scratch` for the ends of `n` segments, its slot count that of a scratch
    /// of `scratch.len() + nominal_extra` words of two-word slots ([`cache_slots_for`]: the
    /// largest power of two that fits, at most [`CACHE_GROWTH`] times the recommended count),
    /// stored compact ([`cache_words`]), or emulated in fewer slots where the compact table
    /// does not fit `scratch` but does fit `room` (a lean scratch: `room` is what the layout's
    /// full scratch has for the cache at this step, so that a lean scratch emulates exactly the
    /// tables a full one holds, and fails where the full one fails; `room` not above
    /// `scratch.len()`, e.g. 0, never emulates; `usize::MAX` where the full scratch is sized to
    /// hold every table it is asked for). No move budget ([`Self::moves_left`]: set it).
    /// `Err(words)`: the cache words it needs and `scratch` does not hold (the nominal scratch
    /// holds fewer than [`MIN_CACHE_SLOTS`] two-word slots, or `scratch` holds neither the
    /// compact table nor, within `room`, an emulated one of [`MIN_CACHE_SLOTS`] slots).
    pub(crate) fn new(
        ends: Ends<'s>,
        link: &'s mut F,
        scratch: &'s mut [u32],
        nominal_extra: usize,
        room: usize,
    ) -> Result<Self, usize> {
        let slots = cache_slots_for(ends.segs.len(), scratch.len() + nominal_extra);
        if slots == 0 {
            return Err(2 * MIN_CACHE_SLOTS);
        }
        let words = cache_words(slots, ends.e);
        let mut bits = key_bits(ends.e);
        let (physical, sparse) = if words <= scratch.len() {
            (slots, None)
        } else if words > room {
            return Err(words); // the full scratch would not hold it either
        } else {
            // the nominal table emulated in the most physical slots that fit (fewer than its own)
            let mut physical = slots / 2;
            while physical >= MIN_CACHE_SLOTS {
                match sparse_cache_words(physical, ends.e) {
                    Some(w) if w <= scratch.len() => break,
                    Some(_) => physical /= 2,
                    None => return Err(words),
                }
            }
            if physical < MIN_CACHE_SLOTS {
                return Err(words);
            }
            let sparse = Sparse { key_bits: bits, used: 0, short: None };
            bits += HOME_DISTANCE_BITS;
            (physical, Some(sparse))
        };
        let used = physical + (physical * bits as usize).div_ceil(32) + 1;
        let (values, keys) = scratch[..used].split_at_mut(physical);
        keys.fill(0); // every slot empty (a value is read only under its key)
        let key_mask = (1u64 << bits) - 1;
        Ok(Costs {
            ends,
            link,
            values,
            keys,
            key_bits: bits,
            key_mask,
            calls: 0,
            moves_left: 0,
            nominal_slots: slots,
            sparse,
        })
    }

    /// Slots of the (nominal) table (a power of two).
    pub(crate) fn slots(&self) -> usize {
        self.nominal_slots
    }

    /// The words of the nominal compact table, if the emulated one ran out of physical slots
    /// (the order must then fail: its later lookups were not the nominal table's).
    pub(crate) fn short_of(&self) -> Option<usize> {
        self.sparse.and_then(|s| s.short)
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
        if self.sparse.is_some() {
            return self.cost_emulated(lo, hi, key);
        }
        let slots = self.slots();
        let mask = slots - 1;
        let home = home_of(key, mask);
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

impl<F: FnMut(Point, Point) -> f32> Costs<'_, F> {
    /// [`Self::cost`] in the emulated table: the nominal table's probe run, each nominal slot
    /// read from its physical slot ([`Self::nominal_at`]).
    #[inline(never)]
    fn cost_emulated(&mut self, lo: u32, hi: u32, key: u32) -> f32 {
        let slots = self.nominal_slots;
        let mask = slots - 1;
        let home = home_of(key, mask);
        let mut free = None;
        for k in 0..MAX_PROBE.min(slots) {
            let s = (home + k) & mask;
            match self.nominal_at(s) {
                (q, Some(stored)) if stored == key => return f32::from_bits(self.values[q]),
                (_, Some(_)) => {}
                (_, None) => {
                    free = Some(s);
                    break;
                }
            }
        }
        let mut v = (self.link)(self.ends.pt(lo), self.ends.pt(hi));
        self.calls = self.calls.wrapping_add(1);
        if !v.is_finite() {
            v = UNREACHABLE_COST;
        }
        // a full probe run evicts the home slot, as in the nominal table
        let s = free.unwrap_or(home);
        let (q, stored) = self.nominal_at(s);
        let Some(mut sparse) = self.sparse else { return v };
        if stored.is_none() {
            if sparse.used + 2 > self.values.len() {
                // no physical slot left (one stays empty): the nominal table's words
                sparse.short = Some(cache_words(slots, self.ends.e));
                self.sparse = Some(sparse);
                return v;
            }
            sparse.used += 1;
            self.sparse = Some(sparse);
        }
        let distance = ((s.wrapping_sub(home)) & mask) as u32;
        self.set_key(q, key | distance << sparse.key_bits);
        self.values[q] = v.to_bits();
        v
    }

    /// The physical slot of nominal slot `s` and the key it holds (`None`: empty; the physical
    /// slot is then where it would go). Physical slots are filed by linear probing from `s`'s
    /// own number; an entry's nominal slot is its key's home plus its distance.
    #[inline]
    fn nominal_at(&self, s: usize) -> (usize, Option<u32>) {
        let Some(sparse) = self.sparse else { return (s, None) };
        let (mask, pmask) = (self.nominal_slots - 1, self.values.len() - 1);
        let key_mask = (1u32 << sparse.key_bits) - 1;
        let mut q = s & pmask;
        loop {
            let entry = self.key_at(q);
            if entry == 0 {
                return (q, None);
            }
            let key = entry & key_mask;
            let distance = (entry >> sparse.key_bits) as usize;
            if (home_of(key, mask) + distance) & mask == s {
                return (q, Some(key));
            }
            q = (q + 1) & pmask;
        }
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
