//! Cut lanes kept for the rest of a plan, in memory the plan holds but does not use.
//!
//! `auto` cuts the same beam at the same clearance several times: its first stage cuts the
//! beams its estimates ranked best, its second stage cuts the finalists again (their orders
//! are kept, their lanes were not), and the final build cuts the winner and the runner-up
//! again (03_001: 14 cuts, 8 different). A cut depends on the scene (which no construction
//! changes), the beam's angle and kind and the clearance alone, and writes nothing else
//! anyone reads afterwards (the order scratch and the covered-area plane it borrows are
//! scratch to their next user), so the lanes kept from a first cut are the lanes a second cut
//! would make, item for item: a cut found here is copied, not made.
//!
//! # Memory
//! The boundary pieces' region past the pieces the region has (idle for the whole plan: the
//! host's layout budgets the pieces, a controller's counts them and leaves none). Each kept
//! cut is a header item (its key and lane count) and its lanes, one after the other, then an
//! end header (count 0) where room is left. Cuts are kept in the order they are made while
//! they fit and never replaced (the first are the estimates', among them the beams built in
//! full; keeping only the full builds' cuts measured no better: 01_001 939.0 M instructions
//! against 931.5 M, 03_001 2018.2 M against 2023.1 M).

use crate::build::BeamKind;
use crate::geometry::Point;
use crate::tour::Item;

/// What a cut depends on besides the scene: the angle's and the clearance's bits and the
/// beam's kind.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneKey {
    pub(crate) angle: f32,
    pub(crate) beam: BeamKind,
    pub(crate) clearance: f32,
}

impl LaneKey {
    /// The header item of a cut of `n` lanes under this key (`n` 0: the end).
    fn header(self, n: usize) -> Item {
        let beam = match self.beam {
            BeamKind::Uniform => 1,
            BeamKind::Anchored => 2,
            BeamKind::Cells => 3,
        };
        Item {
            a: Point::new(self.angle, self.clearance),
            b: Point::new(f32::from_bits(beam), 0.0),
            line: n as u32,
            ..Item::default()
        }
    }

    /// Whether `h` is this key's header (bit for bit: angles and radii compare by their bits).
    fn heads(self, h: &Item) -> bool {
        let k = self.header(0);
        h.a.x.to_bits() == k.a.x.to_bits()
            && h.a.y.to_bits() == k.a.y.to_bits()
            && h.b.x.to_bits() == k.b.x.to_bits()
    }
}

/// The kept cuts, over the idle items (see the module docs).
#[derive(Debug)]
pub(crate) struct LaneMemo<'a> {
    items: &'a mut [Item],
}

impl<'a> LaneMemo<'a> {
    /// An empty memo over `items` (none: nothing is kept).
    pub(crate) fn new(items: &'a mut [Item]) -> Self {
        if let Some(end) = items.first_mut() {
            *end = Item { line: 0, ..Item::default() };
        }
        LaneMemo { items }
    }

    /// The kept cut of `key` into `segs` (its first lanes' worth): its lane count, or `None`
    /// if it is not kept (or `segs` cannot hold it, as a cut would fail then).
    pub(crate) fn get(&self, key: LaneKey, segs: &mut [Item]) -> Option<usize> {
        let at = self.find(key).ok()?;
        let n = self.items[at].line as usize;
        segs.get_mut(..n)?.copy_from_slice(&self.items[at + 1..at + 1 + n]);
        Some(n)
    }

    /// Where the cut of `key` is kept (its header's index), or where the kept cuts end.
    fn find(&self, key: LaneKey) -> Result<usize, usize> {
        let mut at = 0;
        while let Some(h) = self.items.get(at) {
            let n = h.line as usize;
            if n == 0 {
                break;
            }
            if key.heads(h) {
                return Ok(at);
            }
            at += 1 + n;
        }
        Err(at)
    }

    /// Keeps the cut `lanes` of `key` where it fits after those kept (else nothing).
    pub(crate) fn put(&mut self, key: LaneKey, lanes: &[Item]) {
        let n = lanes.len();
        if n == 0 {
            return;
        }
        let Err(at) = self.find(key) else {
            return; // (kept already)
        };
        if at + 1 + n > self.items.len() {
            return;
        }
        self.items[at] = key.header(n);
        self.items[at + 1..at + 1 + n].copy_from_slice(lanes);
        if let Some(end) = self.items.get_mut(at + 1 + n) {
            *end = Item { line: 0, ..Item::default() };
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use std::vec;
    use std::vec::Vec;

    fn lane(i: u32) -> Item {
        Item {
            a: Point::new(i as f32, 1.0),
            b: Point::new(i as f32, 9.0),
            line: i,
            ..Item::default()
        }
    }

    fn key(angle: f32, beam: BeamKind) -> LaneKey {
        LaneKey { angle, beam, clearance: 8.5 }
    }

    #[test]
    fn kept_cuts_come_back_item_for_item() {
        let mut room = vec![lane(99); 12];
        let mut memo = LaneMemo::new(&mut room);
        let mut segs = vec![Item::default(); 8];
        let (k1, k2, k3) = (
            key(0.5, BeamKind::Uniform),
            key(0.5, BeamKind::Anchored),
            key(1.5, BeamKind::Uniform),
        );
        assert_eq!(memo.get(k1, &mut segs), None, "nothing kept yet");
        let first: Vec<Item> = (0..4).map(lane).collect();
        memo.put(k1, &first);
        let second: Vec<Item> = (10..15).map(lane).collect();
        memo.put(k2, &second);
        // 1 + 4 + 1 + 5 = 11 of 12 items: a third cut of 3 does not fit
        memo.put(k3, &[lane(20), lane(21), lane(22)]);
        assert_eq!(memo.get(k1, &mut segs), Some(4));
        assert_eq!(segs[..4], first[..]);
        assert_eq!(memo.get(k2, &mut segs), Some(5));
        assert_eq!(segs[..5], second[..]);
        assert_eq!(memo.get(k3, &mut segs), None);
        // another clearance is another cut
        assert_eq!(memo.get(LaneKey { clearance: 17.0, ..k1 }, &mut segs), None);
        // a buffer too small for the kept cut is not written
        let mut small = vec![Item::default(); 3];
        assert_eq!(memo.get(k1, &mut small), None);
        assert_eq!(small, vec![Item::default(); 3]);
    }

    #[test]
    fn no_room_keeps_nothing() {
        let mut memo = LaneMemo::new(&mut []);
        memo.put(key(0.0, BeamKind::Uniform), &[lane(1)]);
        let mut segs = vec![Item::default(); 2];
        assert_eq!(memo.get(key(0.0, BeamKind::Uniform), &mut segs), None);
        // a cut that exactly fills the room leaves no end header, and is found
        let mut room = vec![lane(99); 3];
        let mut memo = LaneMemo::new(&mut room);
        memo.put(key(0.0, BeamKind::Uniform), &[lane(1), lane(2)]);
        assert_eq!(memo.get(key(0.0, BeamKind::Uniform), &mut segs), Some(2));
        assert_eq!(memo.get(key(1.0, BeamKind::Uniform), &mut segs), None);
    }
}
