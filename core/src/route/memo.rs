//! The routes a router found, kept for the rest of its life (a plan): the planner routes the
//! same pairs of points again and again (a lane's links are routed again once completion items
//! join the tour, and again by each completion variant of the same beam).
//!
//! A direct-mapped table of [`MEMO_SLOTS_PER_POINTS`]-th as many slots as the ring holds
//! points; a slot holds the endpoints' bits, the length (or that there is no route) and where
//! the route's inner points start in a ring of points. A route whose points the ring has
//! overwritten since is routed again. Only routes into a path of [`MAX_ROUTE_POINTS`] points
//! are kept and given back (a smaller path could fail where a full one does not).

use super::*;

/// Points of the ring per slot of the table.
pub(super) const MEMO_SLOTS_PER_POINTS: usize = 4;
/// Fewest and most points of the ring (it holds a route's inner points): a sixteenth of the
/// router's grid cells within these.
const MEMO_MIN_POINTS: usize = 256;
const MEMO_MAX_POINTS: usize = 4096;
/// `u64` words of a slot: the endpoints' bits, then the length's bits, the start in the ring
/// (24 bits) and the inner point count (8 bits; [`UNREACHABLE`]: no route). An empty slot's
/// last word is 0 (a route searched for has a positive length).
const SLOT_WORDS: usize = 3;
/// The inner point count of a slot that keeps that there is no route (a route has at most
/// [`MAX_ROUTE_POINTS`] - 2 inner points).
const UNREACHABLE: u64 = 0xff;
/// Ring positions are counted up to this, then the memo starts afresh (so a position never
/// wraps onto one that a slot still names).
const POSITIONS: u32 = 1 << 24;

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

    /// The first word of the slot of `a`-`b` (`None`: no slots).
    fn slot(&self, a: Point, b: Point) -> Option<usize> {
        let h = bits(a).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ bits(b).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let n = self.slots.len() / SLOT_WORDS;
        (n > 0).then(|| ((h >> 32) as usize % n) * SLOT_WORDS)
    }

    /// What is kept of the route `a`-`b`, if anything.
    pub(super) fn get(&self, a: Point, b: Point) -> Option<Kept> {
        let i = self.slot(a, b)?;
        let s = &self.slots[i..i + SLOT_WORDS];
        if s[2] == 0 || s[0] != bits(a) || s[1] != bits(b) {
            return None;
        }
        let inner = s[2] & 0xff;
        if inner == UNREACHABLE {
            return Some(Kept::Unreachable);
        }
        let start = ((s[2] >> 8) & 0xff_ffff) as u32;
        // its points are intact while at most the ring's length were written from their start
        if (self.head - start) as usize > self.ring.len() {
            return None;
        }
        Some(Kept::Route(f32::from_bits((s[2] >> 32) as u32), start, inner as usize))
    }

    /// Inner point `k` of a route kept from `start`.
    pub(super) fn point(&self, start: u32, k: usize) -> Point {
        self.ring[(start as usize + k) % self.ring.len()]
    }

    /// Keeps the route `a`-`b`: `Some` its length and points (both ends included), `None`: no
    /// route.
    pub(super) fn put(&mut self, a: Point, b: Point, found: Option<(f32, &[Point])>) {
        let tag = match found {
            None => UNREACHABLE,
            Some((len, points)) => {
                let inner = &points[1..points.len() - 1];
                if inner.len() > self.ring.len() || inner.len() as u64 >= UNREACHABLE || len <= 0.0
                {
                    return;
                }
                if self.head + inner.len() as u32 >= POSITIONS {
                    self.clear();
                }
                let start = self.head;
                for (k, &p) in inner.iter().enumerate() {
                    let at = (start as usize + k) % self.ring.len();
                    self.ring[at] = p;
                }
                self.head = start + inner.len() as u32;
                (u64::from(len.to_bits()) << 32) | u64::from(start) << 8 | inner.len() as u64
            }
        };
        let Some(i) = self.slot(a, b) else { return };
        let s = &mut self.slots[i..i + SLOT_WORDS];
        s[0] = bits(a);
        s[1] = bits(b);
        s[2] = tag;
    }
}
