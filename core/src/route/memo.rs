//! The routes a router found, kept for the rest of its life (a plan): the planner routes the
//! same pairs of points again and again (a lane's links are routed again once completion items
//! join the tour, and again by each completion variant of the same beam).
//!
//! A table of [`MEMO_SLOTS_PER_POINTS`]-th as many slots as the ring holds points, in sets of
//! [`MEMO_WAYS`]; a slot holds the endpoints' bits, the length (or that there is no route), what
//! the search cost (the class of the cells it expanded) and where the route's inner points start
//! in a ring of points. A route whose points the ring has overwritten since is routed again.
//! A new route takes the slot of its set that is empty or overwritten, else the one whose search
//! was cheaper (the older of two alike), and none when both cost more than [`MEMO_KEEP_MARGIN`]
//! classes above its own: on a furnished plan a few hundred searches round a wall between two
//! lanes' ends expand ten thousand cells each, and a direct-mapped table let cheap routes push
//! them out (furn_01: 724 of 3 488 searches were the same search again). Only routes into a
//! path of [`MAX_ROUTE_POINTS`] points are kept and given back (a smaller path could fail where
//! a full one does not).

use super::*;

/// Points of the ring per slot of the table.
pub(super) const MEMO_SLOTS_PER_POINTS: usize = 4;
/// Fewest and most points of the ring (it holds a route's inner points): a sixteenth of the
/// router's grid cells within these.
const MEMO_MIN_POINTS: usize = 256;
const MEMO_MAX_POINTS: usize = 4096;
/// Slots of a set: a route may be kept in either.
const MEMO_WAYS: usize = 2;
/// A new route takes no slot whose search's cost class is more than this above its own (a
/// class is a power of two of expanded cells: a search four times dearer stays).
const MEMO_KEEP_MARGIN: u64 = 2;
/// `u64` words of a slot: the endpoints' bits, then the length's bits, the start in the ring
/// (20 bits), the search's cost class (4 bits, [`cost_class`]) and the inner point count (8
/// bits; [`UNREACHABLE`]: no route). An empty slot's last word is 0 (a route searched for has a
/// positive length, and a route found unreachable has the count [`UNREACHABLE`]).
const SLOT_WORDS: usize = 3;
/// The inner point count of a slot that keeps that there is no route (a route has at most
/// [`MAX_ROUTE_POINTS`] - 2 inner points).
const UNREACHABLE: u64 = 0xff;
/// Ring positions are counted up to this, then the memo starts afresh (so a position never
/// wraps onto one that a slot still names).
const POSITIONS: u32 = 1 << 20;

/// The cost class of a search that expanded `expanded` cells: the bit length of `expanded + 1`,
/// at most 15.
fn cost_class(expanded: u32) -> u64 {
    u64::from(32 - expanded.saturating_add(1).leading_zeros()).min(15)
}

/// Points of the ring for a grid of `cells` coarse cells.
pub(super) const fn memo_points(cells: usize) -> usize {
    let p = cells / 16;
    if p < MEMO_MIN_POINTS {
        MEMO_MIN_POINTS
    } else if p > MEMO_MAX_POINTS {
        MEMO_MAX_POINTS
    } else {
        p
    }
}

/// `u64` words of the memo for a grid of `cells` coarse cells: the ring (a point a word) and
/// the slots.
pub(super) const fn memo_words(cells: usize) -> usize {
    let points = memo_points(cells);
    points + points / MEMO_SLOTS_PER_POINTS * SLOT_WORDS
}

/// What a slot remembers of a route.
pub(super) enum Kept {
    /// Found: its length, and its inner points' start in the ring and count.
    Route(f32, u32, usize),
    /// No route.
    Unreachable,
}

/// The memo over router scratch.
#[derive(Debug)]
pub(super) struct Memo<'a> {
    slots: &'a mut [u64],
    ring: &'a mut [Point],
    /// Points written to the ring since the memo was emptied (below [`POSITIONS`]).
    head: u32,
}

fn bits(p: Point) -> u64 {
    (u64::from(p.x.to_bits()) << 32) | u64::from(p.y.to_bits())
}

impl<'a> Memo<'a> {
    /// A memo over `words` ([`memo_words`]), emptied.
    pub(super) fn new(words: &'a mut [u64]) -> Self {
        words.fill(0);
        let points = words.len() * MEMO_SLOTS_PER_POINTS / (MEMO_SLOTS_PER_POINTS + SLOT_WORDS);
        let (ring, slots) = words.split_at_mut(points);
        let n = slots.len() / SLOT_WORDS * SLOT_WORDS;
        Memo { slots: &mut slots[..n], ring: bytemuck::cast_slice_mut(ring), head: 0 }
    }

    /// Forgets every route.
    pub(super) fn clear(&mut self) {
        self.slots.fill(0);
        self.head = 0;
    }

    /// The first word of the set of `a`-`b` (`None`: no sets).
    fn set_of(&self, a: Point, b: Point) -> Option<usize> {
        let h = bits(a).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ bits(b).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let n = self.slots.len() / (SLOT_WORDS * MEMO_WAYS);
        (n > 0).then(|| ((h >> 32) as usize % n) * SLOT_WORDS * MEMO_WAYS)
    }

    /// The start in the ring of the slot whose last word is `tag`.
    fn start(tag: u64) -> u32 {
        ((tag >> 12) & 0xf_ffff) as u32
    }

    /// `false` for an empty slot and for a route whose points the ring has overwritten since
    /// (its points are intact while at most the ring's length were written from their start).
    fn live(&self, tag: u64) -> bool {
        tag != 0
            && (tag & 0xff == UNREACHABLE
                || (self.head - Self::start(tag)) as usize <= self.ring.len())
    }

    /// What is kept of the route `a`-`b`, if anything.
    pub(super) fn get(&self, a: Point, b: Point) -> Option<Kept> {
        let set = self.set_of(a, b)?;
        let (ka, kb) = (bits(a), bits(b));
        let s = self.slots[set..set + SLOT_WORDS * MEMO_WAYS]
            .chunks_exact(SLOT_WORDS)
            .find(|s| s[2] != 0 && s[0] == ka && s[1] == kb)?;
        if !self.live(s[2]) {
            return None;
        }
        let inner = s[2] & 0xff;
        if inner == UNREACHABLE {
            return Some(Kept::Unreachable);
        }
        Some(Kept::Route(f32::from_bits((s[2] >> 32) as u32), Self::start(s[2]), inner as usize))
    }

    /// The first word of the slot of its set that the route `a`-`b`, whose search had cost
    /// class `class`, takes, if any: its own, else an empty or overwritten one, else the
    /// cheaper search's (the older of two alike) unless it is more than [`MEMO_KEEP_MARGIN`]
    /// classes dearer.
    fn victim(&self, a: Point, b: Point, class: u64) -> Option<usize> {
        let set = self.set_of(a, b)?;
        let (ka, kb) = (bits(a), bits(b));
        let mut pick: Option<(u64, u32, usize)> = None; // (class + 1 or 0, age, first word)
        for w in 0..MEMO_WAYS {
            let i = set + w * SLOT_WORDS;
            let s = &self.slots[i..i + SLOT_WORDS];
            if s[2] != 0 && s[0] == ka && s[1] == kb {
                return Some(i);
            }
            let rank = if self.live(s[2]) { ((s[2] >> 8) & 0xf) + 1 } else { 0 };
            let age = self.head.wrapping_sub(Self::start(s[2]));
            if pick.is_none_or(|(r, g, _)| rank < r || (rank == r && age > g)) {
                pick = Some((rank, age, i));
            }
        }
        let (rank, _, i) = pick?;
        (rank <= class + 1 + MEMO_KEEP_MARGIN).then_some(i)
    }

    /// Inner point `k` of a route kept from `start`.
    pub(super) fn point(&self, start: u32, k: usize) -> Point {
        self.ring[(start as usize + k) % self.ring.len()]
    }

    /// Keeps the route `a`-`b`, whose search (or searches) expanded `expanded` cells: `Some`
    /// its length and points (both ends included), `None`: no route.
    pub(super) fn put(
        &mut self,
        a: Point,
        b: Point,
        found: Option<(f32, &[Point])>,
        expanded: u32,
    ) {
        let class = cost_class(expanded);
        let Some(i) = self.victim(a, b, class) else { return };
        let tag = match found {
            None => {
                if self.head >= POSITIONS {
                    self.clear();
                }
                u64::from(self.head) << 12 | class << 8 | UNREACHABLE
            }
            Some((len, points)) => {
                let inner = &points[1..points.len() - 1];
                if inner.len() > self.ring.len() || inner.len() as u64 >= UNREACHABLE || len <= 0.0
                {
                    return;
                }
                if self.head + inner.len() as u32 >= POSITIONS {
                    self.clear(); // (the slot `i` is then empty: it stays the one to take)
                }
                let start = self.head;
                for (k, &p) in inner.iter().enumerate() {
                    let at = (start as usize + k) % self.ring.len();
                    self.ring[at] = p;
                }
                self.head = start + inner.len() as u32;
                (u64::from(len.to_bits()) << 32)
                    | u64::from(start) << 12
                    | class << 8
                    | inner.len() as u64
            }
        };
        let s = &mut self.slots[i..i + SLOT_WORDS];
        s[0] = bits(a);
        s[1] = bits(b);
        s[2] = tag;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points `(x, 0.5)` whose routes to `b` share the set of `(first, 0.5)`-`b`.
    fn same_set(memo: &Memo, b: Point, want: usize) -> [Point; 3] {
        let a0 = Point::new(0.5, 0.5);
        let set = memo.set_of(a0, b).unwrap();
        let mut found = [a0; 3];
        let mut n = 1;
        let mut x = 1.5;
        while n < want {
            let p = Point::new(x, 0.5);
            if memo.set_of(p, b) == Some(set) {
                found[n] = p;
                n += 1;
            }
            x += 1.0;
        }
        found
    }

    fn route_len(memo: &Memo, a: Point, b: Point) -> Option<f32> {
        match memo.get(a, b)? {
            Kept::Route(len, ..) => Some(len),
            Kept::Unreachable => None,
        }
    }

    #[test]
    fn a_dear_search_stays_when_cheap_ones_share_its_set() {
        let mut words = [0u64; 64];
        let mut memo = Memo::new(&mut words);
        let b = Point::new(9.5, 9.5);
        let [dear, cheap, cheaper] = same_set(&memo, b, 3);
        let mid = Point::new(5.5, 2.5);
        memo.put(dear, b, Some((30.0, &[dear, mid, b])), 10_000);
        memo.put(cheap, b, Some((20.0, &[cheap, mid, b])), 3);
        // both ways taken: the third, as cheap, takes the cheaper (older) one's slot
        memo.put(cheaper, b, Some((10.0, &[cheaper, mid, b])), 3);
        assert_eq!(route_len(&memo, dear, b), Some(30.0));
        assert!(memo.get(cheap, b).is_none());
        assert_eq!(route_len(&memo, cheaper, b), Some(10.0));
        // a route found again replaces its own slot
        memo.put(cheaper, b, None, 3);
        assert!(matches!(memo.get(cheaper, b), Some(Kept::Unreachable)));
        assert_eq!(route_len(&memo, dear, b), Some(30.0));
    }

    #[test]
    fn a_dear_search_gives_way_once_its_points_are_overwritten() {
        let mut words = [0u64; 64];
        let mut memo = Memo::new(&mut words);
        let ring = memo.ring.len();
        let b = Point::new(9.5, 9.5);
        let [dear, dear2, cheap] = same_set(&memo, b, 3);
        let mid = Point::new(5.5, 2.5);
        memo.put(dear, b, Some((30.0, &[dear, mid, b])), 10_000);
        memo.put(dear2, b, Some((40.0, &[dear2, mid, b])), 8_000);
        // a search more than four times cheaper takes no slot of dearer ones while they live
        memo.put(cheap, b, Some((10.0, &[cheap, mid, b])), 1);
        assert!(memo.get(cheap, b).is_none());
        assert_eq!(route_len(&memo, dear, b), Some(30.0));
        assert_eq!(route_len(&memo, dear2, b), Some(40.0));
        // other sets' routes overwrite the ring
        let other = (0..)
            .map(|k| Point::new(0.5, 1.5 + k as f32))
            .find(|&p| memo.set_of(p, b) != memo.set_of(dear, b))
            .unwrap();
        let mut long = [mid; MAX_ROUTE_POINTS];
        long[0] = other;
        let n = ring.min(MAX_ROUTE_POINTS - 2) + 2;
        long[n - 1] = b;
        memo.put(other, b, Some((50.0, &long[..n])), 10_000);
        assert!(memo.get(dear, b).is_none());
        memo.put(cheap, b, Some((10.0, &[cheap, mid, b])), 1);
        assert_eq!(route_len(&memo, cheap, b), Some(10.0));
    }

    #[test]
    fn cost_classes_are_powers_of_two_of_the_cells_expanded() {
        assert_eq!(cost_class(0), 1);
        assert_eq!(cost_class(1), 2);
        assert_eq!(cost_class(3), 3);
        assert_eq!(cost_class(10_000), 14);
        assert_eq!(cost_class(u32::MAX), 15);
    }
}
