//! Run-length rows: a plane kept as the runs of set pixels of each row, for a controller.
//!
//! The region being covered and the coverable set are written once, in Step A, and only read
//! from then on; they are a few runs a row (640 x 640, 03_001: 1 156 and 981 runs, 7 192 and
//! 6 488 B with their row starts, where a bit plane is 51 200 B).
//! [`WorkspaceLayout::with_run_planes`] keeps them so: Step A builds them as bit planes in the
//! order scratch (idle until the order), then encodes them into their regions
//! ([`RunRows::encode`]); every reader takes a [`Pixels`], so it reads the same pixels from
//! either. The host keeps bit planes (fewer instructions a pixel: its `plan_maps --mcu`, with
//! the run planes and no sure planes, takes 11 % more than with bit planes).
//!
//! [`WorkspaceLayout::with_run_planes`]: crate::workspace::WorkspaceLayout::with_run_planes

use crate::error::{Buffer, CapacityError};
use crate::grid::bitplane::{words_per_row, BitPlane, Pixels};

/// `u64` words of run-length rows of `height` rows and `runs` runs: a `u32` a row for where
/// its runs start, one more for the end, and a `u32` a run.
pub const fn run_rows_words(height: usize, runs: usize) -> usize {
    (height + 1 + runs).div_ceil(2)
}

/// Runs of set bits of `plane`, over every word of each row (padding bits included, as
/// [`RunRows::encode`] keeps them).
pub fn count_runs(plane: &BitPlane) -> usize {
    let mut n = 0;
    for y in 0..plane.height() {
        for_each_run(plane.row(y), |_, _| n += 1);
    }
    n
}

/// Runs of the pixels of `plane` that are *not* set, within its width (padding bits left out):
/// a row's are one more than its set runs within the width, less one for a set run at its start
/// and one for a set run reaching its end. What [`RunRows::encode`] finds in the plane inverted with its
/// padding cleared.
pub fn count_unset_runs(plane: &BitPlane) -> usize {
    let w = plane.width();
    let mut n = 0;
    for y in 0..plane.height() {
        let (mut k, mut at_start, mut at_end) = (0usize, false, false);
        for_each_run(plane.row(y), |a, b| {
            if a >= w {
                return; // in the padding
            }
            k += 1;
            at_start |= a == 0;
            at_end |= b >= w;
        });
        n += k + 1 - usize::from(at_start) - usize::from(at_end);
    }
    n
}

/// Calls `f(start, end)` (end exclusive, in pixels from the row's first) for every run of set
/// bits of `row`, in order; a run may cross words.
fn for_each_run(row: &[u64], mut f: impl FnMut(usize, usize)) {
    let mut open: Option<usize> = None;
    for (wi, &word) in row.iter().enumerate() {
        let base = wi * 64;
        let mut pos = 0usize; // bits of this word already seen
        while pos < 64 {
            let rest = word >> pos;
            match open {
                None => {
                    if rest == 0 {
                        break;
                    }
                    pos += rest.trailing_zeros() as usize;
                    open = Some(base + pos);
                }
                Some(start) => {
                    let ones = (!rest).trailing_zeros() as usize; // 64 - pos at most
                    if pos + ones >= 64 {
                        break; // the run goes on into the next word
                    }
                    pos += ones;
                    f(start, base + pos);
                    open = None;
                }
            }
        }
    }
    if let Some(start) = open {
        f(start, row.len() * 64);
    }
}

/// A plane as run-length rows over caller memory (read-only): where each row's runs start, and
/// each run as `start | end << 16` (pixels, end exclusive, over the row's whole words).
#[derive(Clone, Copy, Debug)]
pub struct RunRows<'a> {
    width: usize,
    height: usize,
    stride: usize,
    /// `starts[y]..starts[y + 1]`: the runs of row `y`.
    starts: &'a [u32],
    runs: &'a [u32],
}

impl<'a> RunRows<'a> {
    /// The runs of `plane`, encoded into `words`; a [`CapacityError`] of `buffer` (in `u64`
    /// words, [`run_rows_words`]) if they do not fit.
    pub fn encode(
        plane: &BitPlane,
        words: &'a mut [u64],
        buffer: Buffer,
    ) -> Result<RunRows<'a>, CapacityError> {
        let (width, height) = (plane.width(), plane.height());
        let runs = count_runs(plane);
        let needed = run_rows_words(height, runs);
        CapacityError::check(buffer, needed, words.len())?;
        let ints: &mut [u32] = bytemuck::cast_slice_mut(&mut words[..needed]);
        let (starts, rest) = ints.split_at_mut(height + 1);
        let mut n = 0usize;
        for (y, start) in starts.iter_mut().enumerate().take(height) {
            *start = n as u32;
            for_each_run(plane.row(y), |a, b| {
                rest[n] = a as u32 | (b as u32) << 16;
                n += 1;
            });
        }
        starts[height] = n as u32;
        let stride = words_per_row(width);
        Ok(RunRows { width, height, stride, starts, runs: &rest[..n] })
    }

    /// The runs of row `y`.
    #[inline]
    fn row(&self, y: usize) -> &'a [u32] {
        &self.runs[self.starts[y] as usize..self.starts[y + 1] as usize]
    }

    /// The bits of pixels `lo..hi` of row `y` (at most 64, bit 0 = pixel `lo`). Not inlined: a
    /// reader of a [`Plane`] keeps one call here, not this loop beside the bit plane's load (the
    /// Cortex-M frames, 1 KiB at most).
    #[inline(never)]
    fn span(&self, y: usize, lo: usize, hi: usize) -> u64 {
        let row = self.row(y);
        let mut i = row.partition_point(|&r| (r >> 16) as usize <= lo);
        let mut bits = 0u64;
        while let Some(&r) = row.get(i) {
            let (a, b) = ((r & 0xffff) as usize, (r >> 16) as usize);
            if a >= hi {
                break;
            }
            let (a, b) = (a.max(lo) - lo, b.min(hi) - lo);
            let upto = if b >= 64 { u64::MAX } else { (1u64 << b) - 1 };
            bits |= upto & !((1u64 << a) - 1);
            i += 1;
        }
        bits
    }

    /// Whether every pixel of `lo..hi` of row `y` is set (`lo < hi`): one run holds them.
    #[inline]
    pub fn all_set(&self, y: usize, lo: usize, hi: usize) -> bool {
        let row = self.row(y);
        let i = row.partition_point(|&r| (r >> 16) as usize <= lo);
        row.get(i).is_some_and(|&r| (r & 0xffff) as usize <= lo && (r >> 16) as usize >= hi)
    }

    /// The first and the last pixel of `lo..hi` of row `y` that is not set (`lo < hi`), or
    /// `None` when all are. The runs are maximal (two runs of a row never touch), so the end of
    /// the run holding `lo` is not set, nor is the pixel before the run holding `hi - 1`.
    #[inline]
    pub fn unset_span(&self, y: usize, lo: usize, hi: usize) -> Option<(usize, usize)> {
        let row = self.row(y);
        let i = row.partition_point(|&r| (r >> 16) as usize <= lo);
        let first = match row.get(i) {
            Some(&r) if (r & 0xffff) as usize <= lo => {
                let end = (r >> 16) as usize;
                if end >= hi {
                    return None; // one run holds all of them
                }
                end
            }
            _ => lo,
        };
        let last = hi - 1;
        // the run holding `hi - 1` is at `i` or a few after it (a short walk, not a search)
        let mut j = i;
        while row.get(j).is_some_and(|&r| (r >> 16) as usize <= last) {
            j += 1;
        }
        let last = match row.get(j) {
            // the run starts after `lo` (else it would hold all of them: returned above)
            Some(&r) if (r & 0xffff) as usize <= last => (r & 0xffff) as usize - 1,
            _ => last,
        };
        Some((first, last))
    }

    /// Where the runs are (the router's cache key: the memory does not change while it lives).
    pub fn identity(&self) -> usize {
        self.runs.as_ptr() as usize
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.runs.len()
    }
}

impl Pixels for RunRows<'_> {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn stride(&self) -> usize {
        self.stride
    }
    #[inline(never)] // as `span`
    fn get(&self, x: i32, y: i32) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        let (x, row) = (x as usize, self.row(y as usize));
        let i = row.partition_point(|&r| (r >> 16) as usize <= x);
        row.get(i).is_some_and(|&r| (r & 0xffff) as usize <= x)
    }
    #[inline]
    fn bits(&self, x0: usize, y: usize, n: usize) -> u64 {
        self.span(y, x0, x0 + n)
    }
    #[inline]
    fn word(&self, y: usize, wi: usize) -> u64 {
        self.span(y, wi * 64, wi * 64 + 64)
    }
    fn count_and(&self, other: &BitPlane) -> u64 {
        let mut n = 0u64;
        for y in 0..self.height {
            let words = other.row(y);
            for &r in self.row(y) {
                let (a, b) = ((r & 0xffff) as usize, (r >> 16) as usize);
                for (wi, &w) in words.iter().enumerate().take(b.div_ceil(64)).skip(a / 64) {
                    let (lo, hi) = (a.max(wi * 64) - wi * 64, b.min(wi * 64 + 64) - wi * 64);
                    let upto = if hi >= 64 { u64::MAX } else { (1u64 << hi) - 1 };
                    n += u64::from((w & upto & !((1u64 << lo) - 1)).count_ones());
                }
            }
        }
        n
    }
}

/// A read-only plane of the scene: bits (the host's layout) or run-length rows (a controller's,
/// [`crate::workspace::WorkspaceLayout::with_run_planes`]); the same pixels either way.
#[derive(Clone, Copy, Debug)]
pub enum Plane<'a> {
    /// A bit plane.
    Bits(BitPlane<'a>),
    /// Run-length rows.
    Runs(RunRows<'a>),
}

impl Plane<'_> {
    /// The bit of pixel `(x, y)`; `false` outside the plane ([`Pixels::get`], here so that a
    /// reader of a scene's plane needs no import).
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> bool {
        Pixels::get(self, x, y)
    }

    /// Word `wi` of row `y` ([`Pixels::word`]).
    #[inline]
    pub fn word(&self, y: usize, wi: usize) -> u64 {
        Pixels::word(self, y, wi)
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> usize {
        Pixels::width(self)
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> usize {
        Pixels::height(self)
    }

    /// Where the pixels are (the router's cache key).
    pub fn identity(&self) -> usize {
        match self {
            Plane::Bits(p) => p.words().as_ptr() as usize,
            Plane::Runs(r) => r.identity(),
        }
    }
}

impl<'a> From<BitPlane<'a>> for Plane<'a> {
    fn from(p: BitPlane<'a>) -> Self {
        Plane::Bits(p)
    }
}

impl Pixels for Plane<'_> {
    #[inline]
    fn width(&self) -> usize {
        match self {
            Plane::Bits(p) => BitPlane::width(p),
            Plane::Runs(r) => r.width,
        }
    }
    #[inline]
    fn height(&self) -> usize {
        match self {
            Plane::Bits(p) => BitPlane::height(p),
            Plane::Runs(r) => r.height,
        }
    }
    #[inline]
    fn stride(&self) -> usize {
        match self {
            Plane::Bits(p) => BitPlane::stride(p),
            Plane::Runs(r) => r.stride,
        }
    }
    #[inline]
    fn get(&self, x: i32, y: i32) -> bool {
        match self {
            Plane::Bits(p) => BitPlane::get(p, x, y),
            Plane::Runs(r) => Pixels::get(r, x, y),
        }
    }
    #[inline]
    fn bits(&self, x0: usize, y: usize, n: usize) -> u64 {
        match self {
            Plane::Bits(p) => BitPlane::bits(p, x0, y, n),
            Plane::Runs(r) => Pixels::bits(r, x0, y, n),
        }
    }
    #[inline]
    fn word(&self, y: usize, wi: usize) -> u64 {
        match self {
            Plane::Bits(p) => Pixels::word(p, y, wi),
            Plane::Runs(r) => r.word(y, wi),
        }
    }
    #[inline]
    fn shifted_word(&self, y: i32, wi: usize, dx: i32) -> u64 {
        match self {
            Plane::Bits(p) => BitPlane::shifted_word(p, y, wi, dx),
            Plane::Runs(r) => Pixels::shifted_word(r, y, wi, dx),
        }
    }
    fn count_and(&self, other: &BitPlane) -> u64 {
        match self {
            Plane::Bits(p) => Pixels::count_and(p, other),
            Plane::Runs(r) => r.count_and(other),
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    /// Words with runs of every length, from xorshift64 bits kept or flipped in long stretches.
    fn runs_words(seed: &mut u64, words: &mut [u64]) {
        for w in words.iter_mut() {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            *w = match *seed % 4 {
                0 => 0,
                1 => u64::MAX,
                2 => *seed,
                _ => *seed & (*seed >> 3) & (*seed >> 7),
            };
        }
    }

    #[test]
    fn runs_read_as_the_bits() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for width in [1usize, 5, 63, 64, 65, 127, 128, 130, 200] {
            let height = 5;
            let mut words = vec![0u64; plane_words(width, height)];
            runs_words(&mut seed, &mut words);
            let bits = BitPlane::new(width, height, &words).unwrap();
            let runs = count_runs(&bits);
            let mut store = vec![0u64; run_rows_words(height, runs)];
            let rr = RunRows::encode(&bits, &mut store, Buffer::RegionPlane).unwrap();
            assert_eq!(rr.runs(), runs);
            let plane = Plane::Runs(rr);
            for y in 0..height {
                for wi in 0..bits.stride() {
                    assert_eq!(plane.word(y, wi), Pixels::word(&bits, y, wi), "w {width} y {y}");
                }
                for x0 in 0..width {
                    for n in 1..=(width - x0).min(64) {
                        assert_eq!(plane.bits(x0, y, n), bits.bits(x0, y, n), "w {width} y {y}");
                    }
                }
            }
            for y in -1..=height as i32 {
                for x in -1..=width as i32 {
                    assert_eq!(plane.get(x, y), bits.get(x, y), "w {width} ({x}, {y})");
                }
                for wi in 0..bits.stride() {
                    for dx in -1..=1 {
                        let (a, b) = (plane.shifted_word(y, wi, dx), bits.shifted_word(y, wi, dx));
                        assert_eq!(a, b, "w {width} y {y} wi {wi} dx {dx}");
                    }
                }
            }
            // the runs of the unset pixels: those of the plane inverted, padding cleared
            let mask = crate::grid::morph::last_word_mask(width);
            let mut inverted: std::vec::Vec<u64> = words.iter().map(|w| !w).collect();
            for row in inverted.chunks_mut(bits.stride()) {
                *row.last_mut().unwrap() &= mask;
            }
            let inverted = BitPlane::new(width, height, &inverted).unwrap();
            assert_eq!(count_unset_runs(&bits), count_runs(&inverted), "w {width}");
            let mut store = vec![0u64; run_rows_words(height, count_runs(&inverted))];
            let unset = RunRows::encode(&inverted, &mut store, Buffer::SurePlanes).unwrap();
            for y in 0..height {
                for lo in 0..width {
                    for hi in lo + 1..=width {
                        let all = (lo..hi).all(|x| bits.get(x as i32, y as i32));
                        assert_eq!(rr.all_set(y, lo, hi), all, "w {width} y {y} {lo}..{hi}");
                        let mut unset_px = (lo..hi).filter(|&x| !bits.get(x as i32, y as i32));
                        let first = unset_px.next();
                        let span = first.map(|f| (f, unset_px.next_back().unwrap_or(f)));
                        assert_eq!(rr.unset_span(y, lo, hi), span, "w {width} y {y} {lo}..{hi}");
                        let none = (lo..hi).all(|x| !bits.get(x as i32, y as i32));
                        assert_eq!(unset.all_set(y, lo, hi), none, "w {width} y {y} {lo}..{hi}");
                    }
                }
            }
            let mut other = vec![0u64; plane_words(width, height)];
            runs_words(&mut seed, &mut other);
            let other = BitPlane::new(width, height, &other).unwrap();
            assert_eq!(plane.count_and(&other), bits.count_and(&other), "w {width}");
        }
    }

    #[test]
    fn too_few_words_is_a_capacity_error() {
        let (width, height) = (130usize, 3usize);
        let words = vec![0x5555_5555_5555_5555u64; plane_words(width, height)];
        let bits = BitPlane::new(width, height, &words).unwrap();
        let needed = run_rows_words(height, count_runs(&bits));
        let mut store = vec![0u64; needed - 1];
        let e = RunRows::encode(&bits, &mut store, Buffer::FreePlane).unwrap_err();
        assert_eq!((e.buffer, e.needed, e.capacity), (Buffer::FreePlane, needed, needed - 1));
    }
}
