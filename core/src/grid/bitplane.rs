//! Bit-packed planes over caller memory: one bit per pixel, rows padded to whole `u64` words.
//!
//! Every per-pixel map the planner keeps (the free space, the configuration space, the covered
//! area, search marks) is a plane, so a 640 x 640 map costs 51 200 bytes a plane.

/// Number of `u64` words per row of a plane `width` pixels wide.
pub const fn words_per_row(width: usize) -> usize {
    width.div_ceil(64)
}

/// Number of `u64` words of a plane of `width` x `height` pixels.
pub const fn plane_words(width: usize, height: usize) -> usize {
    words_per_row(width) * height
}

/// A read-only bit plane.
#[derive(Clone, Copy, Debug)]
pub struct BitPlane<'a> {
    width: usize,
    height: usize,
    stride: usize,
    words: &'a [u64],
}

/// A mutable bit plane.
#[derive(Debug)]
pub struct BitPlaneMut<'a> {
    width: usize,
    height: usize,
    stride: usize,
    words: &'a mut [u64],
}

impl<'a> BitPlane<'a> {
    /// A view of `words` as a `width` x `height` plane; `None` if `words` is too short.
    pub fn new(width: usize, height: usize, words: &'a [u64]) -> Option<Self> {
        let stride = words_per_row(width);
        let need = stride.checked_mul(height)?;
        (words.len() >= need).then(|| Self { width, height, stride, words: &words[..need] })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Words per row.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The bit of pixel `(x, y)`; `false` outside the plane.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        let (x, y) = (x as usize, y as usize);
        (self.words[y * self.stride + x / 64] >> (x % 64)) & 1 == 1
    }

    /// The bits of pixels `x0..x0 + n` of row `y` (bit `i`: pixel `x0 + i`), all inside the
    /// plane, `n` at most 64.
    #[inline]
    pub fn bits(&self, x0: usize, y: usize, n: usize) -> u64 {
        let i = y * self.stride + x0 / 64;
        let sh = x0 % 64;
        let lo = self.words[i] >> sh;
        let v = if sh + n > 64 { lo | (self.words[i + 1] << (64 - sh)) } else { lo };
        if n >= 64 {
            v
        } else {
            v & ((1u64 << n) - 1)
        }
    }

    /// The words of row `y`.
    pub fn row(&self, y: usize) -> &'a [u64] {
        &self.words[y * self.stride..(y + 1) * self.stride]
    }

    /// Word `wi` of row `y` seen from `dx` (-1, 0 or 1) pixels over: bit `b` of the result is
    /// [`Self::get`]`(64 wi + b + dx, y)` (0 outside the plane, padding bits ignored), so
    /// neighbour tests run 64 pixels at a time.
    pub fn shifted_word(&self, y: i32, wi: usize, dx: i32) -> u64 {
        if y < 0 || y as usize >= self.height || wi >= self.stride {
            return 0;
        }
        let row = self.row(y as usize);
        let tail = self.width % 64;
        let word = |i: usize| {
            let w = row[i];
            if i + 1 == self.stride && tail != 0 {
                w & ((1u64 << tail) - 1)
            } else {
                w
            }
        };
        match dx {
            0 => word(wi),
            1 => (word(wi) >> 1) | if wi + 1 < self.stride { word(wi + 1) << 63 } else { 0 },
            -1 => (word(wi) << 1) | if wi > 0 { word(wi - 1) >> 63 } else { 0 },
            _ => 0,
        }
    }

    /// All words.
    pub fn words(&self) -> &'a [u64] {
        self.words
    }

    /// Number of set bits.
    pub fn count_ones(&self) -> u64 {
        self.words.iter().map(|w| u64::from(w.count_ones())).sum()
    }
}

impl<'a> BitPlaneMut<'a> {
    /// A mutable view of `words` as a `width` x `height` plane; `None` if `words` is too short.
    pub fn new(width: usize, height: usize, words: &'a mut [u64]) -> Option<Self> {
        let stride = words_per_row(width);
        let need = stride.checked_mul(height)?;
        if words.len() < need {
            return None;
        }
        Some(Self { width, height, stride, words: &mut words[..need] })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// A read-only view.
    pub fn view(&self) -> BitPlane<'_> {
        BitPlane { width: self.width, height: self.height, stride: self.stride, words: self.words }
    }

    /// The bit of pixel `(x, y)`; `false` outside the plane.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> bool {
        self.view().get(x, y)
    }

    /// Sets the bit of pixel `(x, y)` to `v`; ignored outside the plane.
    #[inline]
    pub fn set(&mut self, x: i32, y: i32, v: bool) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let (x, y) = (x as usize, y as usize);
        let w = &mut self.words[y * self.stride + x / 64];
        let m = 1u64 << (x % 64);
        if v {
            *w |= m
        } else {
            *w &= !m
        }
    }

    /// Clears every bit.
    pub fn clear(&mut self) {
        self.words.fill(0);
    }

    /// The words of row `y`, mutable.
    pub fn row_mut(&mut self, y: usize) -> &mut [u64] {
        &mut self.words[y * self.stride..(y + 1) * self.stride]
    }

    /// All words, mutable.
    pub fn words_mut(&mut self) -> &mut [u64] {
        self.words
    }

    /// Clears the padding bits past `width` in every row, so counts stay exact.
    pub fn mask_padding(&mut self) {
        let rem = self.width % 64;
        if rem == 0 {
            return;
        }
        let mask = (1u64 << rem) - 1;
        for y in 0..self.height {
            let i = y * self.stride + self.stride - 1;
            self.words[i] &= mask;
        }
    }
}

/// Read access to a plane's pixels, whatever holds them: a [`BitPlane`], run-length rows
/// ([`crate::grid::runrows::RunRows`]) or either ([`crate::grid::runrows::Plane`]). The readers
/// of the region and of the coverable set take any of them, so a controller keeps those planes
/// as runs (a few KiB) and the host as bits, and both read the same pixels.
pub trait Pixels {
    /// Width in pixels.
    fn width(&self) -> usize;
    /// Height in pixels.
    fn height(&self) -> usize;
    /// Words per row ([`words_per_row`] of the width).
    fn stride(&self) -> usize {
        words_per_row(self.width())
    }
    /// The bit of pixel `(x, y)`; `false` outside the plane.
    fn get(&self, x: i32, y: i32) -> bool;
    /// The bits of pixels `x0..x0 + n` of row `y` (bit `i`: pixel `x0 + i`), all inside the
    /// plane, `n` at most 64.
    fn bits(&self, x0: usize, y: usize, n: usize) -> u64;
    /// Word `wi` of row `y` as a bit plane stores it (padding bits included), `y` and `wi`
    /// inside the plane.
    fn word(&self, y: usize, wi: usize) -> u64;
    /// Word `wi` of row `y` seen from `dx` (-1, 0 or 1) pixels over ([`BitPlane::shifted_word`]:
    /// 0 outside the plane, padding bits ignored).
    fn shifted_word(&self, y: i32, wi: usize, dx: i32) -> u64 {
        let stride = self.stride();
        if y < 0 || y as usize >= self.height() || wi >= stride {
            return 0;
        }
        let y = y as usize;
        let tail = self.width() % 64;
        let word = |i: usize| {
            let w = self.word(y, i);
            if i + 1 == stride && tail != 0 {
                w & ((1u64 << tail) - 1)
            } else {
                w
            }
        };
        match dx {
            0 => word(wi),
            1 => (word(wi) >> 1) | if wi + 1 < stride { word(wi + 1) << 63 } else { 0 },
            -1 => (word(wi) << 1) | if wi > 0 { word(wi - 1) >> 63 } else { 0 },
            _ => 0,
        }
    }
    /// Set bits of `self & other` over every word (padding included), `other` of the same size.
    fn count_and(&self, other: &BitPlane) -> u64;
}

impl Pixels for BitPlane<'_> {
    #[inline]
    fn width(&self) -> usize {
        self.width
    }
    #[inline]
    fn height(&self) -> usize {
        self.height
    }
    #[inline]
    fn stride(&self) -> usize {
        self.stride
    }
    #[inline]
    fn get(&self, x: i32, y: i32) -> bool {
        BitPlane::get(self, x, y)
    }
    #[inline]
    fn bits(&self, x0: usize, y: usize, n: usize) -> u64 {
        BitPlane::bits(self, x0, y, n)
    }
    #[inline]
    fn word(&self, y: usize, wi: usize) -> u64 {
        self.words[y * self.stride + wi]
    }
    #[inline]
    fn shifted_word(&self, y: i32, wi: usize, dx: i32) -> u64 {
        BitPlane::shifted_word(self, y, wi, dx)
    }
    fn count_and(&self, other: &BitPlane) -> u64 {
        self.words.iter().zip(other.words).map(|(f, c)| u64::from((f & c).count_ones())).sum()
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec;

    /// Fills `words` with xorshift64 words from `seed` (padding bits included).
    fn random_words(seed: &mut u64, words: &mut [u64]) {
        for w in words.iter_mut() {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            *w = *seed;
        }
    }

    #[test]
    fn shifted_word_matches_get() {
        let mut seed = 0x1234_5678_9abc_def0u64;
        for width in [1usize, 5, 63, 64, 65, 127, 128, 130] {
            let height = 4;
            // every bit random, padding included (shifted_word must ignore it, as get does)
            let mut words = vec![0u64; plane_words(width, height)];
            random_words(&mut seed, &mut words);
            let p = BitPlane::new(width, height, &words).unwrap();
            for y in -1..=height as i32 {
                for wi in 0..p.stride() {
                    for dx in -1..=1 {
                        let w = p.shifted_word(y, wi, dx);
                        for b in 0..64 {
                            let x = (wi * 64 + b) as i32 + dx;
                            let expect = p.get(x, y) && (wi * 64 + b) < width;
                            let got = (w >> b) & 1 == 1;
                            assert_eq!(
                                got && (wi * 64 + b) < width,
                                expect,
                                "w {width} y {y} wi {wi} dx {dx} b {b}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bits_match_get() {
        let mut seed = 0x0fed_cba9_8765_4321u64;
        for width in [1usize, 16, 63, 64, 65, 130, 200] {
            let height = 3;
            let mut words = vec![0u64; plane_words(width, height)];
            random_words(&mut seed, &mut words);
            let p = BitPlane::new(width, height, &words).unwrap();
            for y in 0..height {
                for x0 in 0..width {
                    for n in 1..=(width - x0).min(64) {
                        let m = p.bits(x0, y, n);
                        for i in 0..64 {
                            let want = i < n && p.get((x0 + i) as i32, y as i32);
                            assert_eq!(
                                m >> i & 1 == 1,
                                want,
                                "w {width} y {y} x0 {x0} n {n} i {i}"
                            );
                        }
                    }
                }
            }
        }
    }
}
