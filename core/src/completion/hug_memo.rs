//! The border laps' hug memo (issue 22, item 4): what the hug of each lap stretch found
//! ([`super::laps`]: its move outwards onto the clearance boundary, a bisection of clearance
//! tests), kept for the plan's later lapped builds, which hug the same stretches.

use crate::build::Buffers;
use crate::completion::laps::{LapSet, HUG_MAX_PX, HUG_STEPS};
use crate::tour::Visit;

/// What [`super::laps`]' hug found for one stretch, short of the cheap geometry: [`HUG_UNREACHABLE`]
/// (the stretch itself does not fit), else its move outwards in units of 1 / [`HUG_CODE_SCALE`]
/// px (0 where it is not moved). The bisection halves `0..`[`HUG_MAX_PX`] [`HUG_STEPS`] times
/// from dyadic ends, so every move it finds is a multiple of `HUG_MAX_PX / 2^HUG_STEPS`
/// = 1 / 512 px below 2 px, exactly: the code is exact, and [`hug_code`] checks it is.
pub(super) type HugCode = u16;
/// Moves a [`HugCode`] tells: `0..HUG_MOVES`.
pub(super) const HUG_MOVES: HugCode = 1 << HUG_STEPS;
/// [`HugCode`] of a stretch that does not fit.
pub(super) const HUG_UNREACHABLE: HugCode = HUG_MOVES;
/// [`HugCode`] slot of a stretch not hugged yet ([`HugMemo`]).
const HUG_UNKNOWN: HugCode = HUG_MOVES + 1;
/// Values of a [`HugCode`] slot: three slots a `u32` (`1026^3 < 2^32`).
const HUG_CODES: u32 = HUG_UNKNOWN as u32 + 1;
/// [`HugCode`] slots a word of the memo holds.
const HUG_SLOTS_PER_WORD: usize = 3;
/// Units of a [`HugCode`] per px: 2^[`HUG_STEPS`] / [`HUG_MAX_PX`].
pub(super) const HUG_CODE_SCALE: f32 = (1u32 << HUG_STEPS) as f32 / HUG_MAX_PX;

/// The [`HugCode`] of the move `lo`, if it gives back `lo` bit for bit.
pub(super) fn hug_code(lo: f32) -> Option<HugCode> {
    let k = lo * HUG_CODE_SCALE;
    let code = k as HugCode;
    let exact = k < f32::from(HUG_MOVES) && (f32::from(code) / HUG_CODE_SCALE) == lo;
    exact.then_some(code)
}

/// Whether the plan's hugs are kept for its later lapped builds. Every lapped build laps the
/// same boundary pieces cut into the same stretches (they depend on the region and its
/// boundary alone, not on the beam), and the lap along the outer contour hugs a subset of
/// them: each stretch's [`HugCode`] is kept the first time it is found, three a
/// [`Visit::segment`] word of `bufs.saved` (`auto`'s kept lane orders, idle once its lapped
/// builds start: [`start_hug_memo`]), and found again from it after that: the same laps, with a
/// tenth of the clearance tests. Stretches past the words' room are hugged each time. How many
/// pieces a set's fine laps need is the same in every build too: counted once, it decides at
/// once where a build's room is short of them ([`super::laps::add_laps`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum HugMemo {
    /// `bufs.saved` holds something else: every stretch is hugged.
    #[default]
    Off,
    /// `bufs.saved` holds the memo; and how many pieces the fine laps need, where counted.
    On(LapNeeds),
}

/// Pieces the fine laps of each [`LapSet`] need (`None`: not counted yet).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LapNeeds {
    all: Option<usize>,
    outer: Option<usize>,
}

impl LapNeeds {
    pub(super) fn of(self, set: LapSet) -> Option<usize> {
        match set {
            LapSet::All => self.all,
            LapSet::Outer => self.outer,
        }
    }

    pub(super) fn keep(&mut self, set: LapSet, pieces: usize) {
        match set {
            LapSet::All => self.all = Some(pieces),
            LapSet::Outer => self.outer = Some(pieces),
        }
    }
}

/// Starts the hug memo in `bufs.saved` (which nothing else may use from here to the end of
/// the plan, or until [`HugMemo::Off`] is set again): every slot unknown.
pub(crate) fn start_hug_memo(bufs: &mut Buffers) {
    for v in bufs.saved.iter_mut() {
        *v = Visit::new(HUG_UNKNOWN_WORD, false);
    }
    bufs.hugs = HugMemo::On(LapNeeds::default());
}

/// A memo word of three unknown slots.
const HUG_UNKNOWN_WORD: u32 = {
    let unknown = HUG_UNKNOWN as u32;
    unknown + HUG_CODES * (unknown + HUG_CODES * unknown)
};

/// The place value of slot `i % 3` in its word.
fn slot_unit(i: usize) -> u32 {
    [1, HUG_CODES, HUG_CODES * HUG_CODES][i % HUG_SLOTS_PER_WORD]
}

/// The kept [`HugCode`] of stretch `i`, if any.
pub(super) fn memo_get(saved: &[Visit], i: usize) -> Option<HugCode> {
    let word = saved.get(i / HUG_SLOTS_PER_WORD)?.segment;
    let code = (word / slot_unit(i) % HUG_CODES) as HugCode;
    (code != HUG_UNKNOWN).then_some(code)
}

/// Keeps `code` as stretch `i`'s (if there is room) in place of its unknown.
pub(super) fn memo_put(saved: &mut [Visit], i: usize, code: HugCode) {
    if let Some(v) = saved.get_mut(i / HUG_SLOTS_PER_WORD) {
        let unit = slot_unit(i);
        let old = v.segment / unit % HUG_CODES;
        v.segment = v.segment - old * unit + u32::from(code) * unit;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec;

    #[test]
    fn the_hug_memo_keeps_each_code_in_its_slot() {
        let mut saved = vec![Visit::new(HUG_UNKNOWN_WORD, false); 3];
        let codes = [0, 1023, HUG_UNREACHABLE, 517, 1, 0, 999, HUG_UNREACHABLE];
        for (i, &c) in codes.iter().enumerate() {
            assert_eq!(memo_get(&saved, i), None);
            memo_put(&mut saved, i, c);
        }
        // past the room: not kept, and nothing else changed
        memo_put(&mut saved, 9, 5);
        assert_eq!(memo_get(&saved, 9), None);
        for (i, &c) in codes.iter().enumerate() {
            assert_eq!(memo_get(&saved, i), Some(c), "slot {i}");
        }
        assert_eq!(memo_get(&saved, 8), None);
        // every move the bisection can find has its exact code
        for k in 0..HUG_MOVES {
            let lo = f32::from(k) * HUG_MAX_PX / f32::from(HUG_MOVES);
            assert_eq!(hug_code(lo), Some(k));
        }
        assert_eq!(hug_code(0.3), None);
    }
}
