//! Bounded scanline flood fill over bit planes.
//!
//! The seed stack is the caller's ([`SeedStack`] over a slice of words: the planner lends it the
//! router's region, idle while the regions are found, so no fill reserves it on the stack).
//! When it overflows the fill does not lose pixels: it finishes what the stack holds, then
//! sweeps the plane for fillable pixels next to marked ones (they can only belong to the
//! component being filled) and resumes from them. The filled set is therefore the same for
//! every capacity; only the work differs.

use crate::grid::bitplane::{words_per_row, BitPlane, BitPlaneMut};
use crate::grid::morph::{last_word_mask, set_run};

/// Which neighbours of a pixel belong to its component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectivity {
    /// The four sharing a side.
    Four,
    /// The eight sharing a side or a corner (the planner's regions: a disc robot passes
    /// diagonally between two c-space pixels that touch at a corner).
    Eight,
}

/// Whether a fill steps diagonally from a filled pixel to a fillable one that touches it at a
/// corner. Side steps always pass; [`Connectivity`] answers for every diagonal alike, a
/// geometric rule (the planner's [`crate::grid::cspace::ClearSteps`]) for each one.
pub trait Corners {
    /// `true` if the fill may step from `from` to its diagonal neighbour `to`.
    fn passes(&self, from: (i32, i32), to: (i32, i32)) -> bool;
}

impl<C: Corners + ?Sized> Corners for &C {
    #[inline]
    fn passes(&self, from: (i32, i32), to: (i32, i32)) -> bool {
        (**self).passes(from, to)
    }
}

impl Corners for Connectivity {
    #[inline]
    fn passes(&self, _: (i32, i32), _: (i32, i32)) -> bool {
        *self == Connectivity::Eight
    }
}

/// Which pixels of a plane a fill fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fill {
    /// The set pixels.
    Set,
    /// The unset pixels (the obstacles of a free-space plane).
    Unset,
}

/// Seeds the planner's fills hold (`u64` words of the workspace lent to [`SeedStack`]).
pub const FLOOD_STACK: usize = 1024;

/// A fill's seed stack over caller memory: one `u64` word per seed (x in the high half, y in the
/// low half).
#[derive(Debug)]
pub struct SeedStack<'a> {
    words: &'a mut [u64],
    len: usize,
}

impl<'a> SeedStack<'a> {
    /// An empty stack holding at most `words.len()` seeds (contents do not matter).
    pub fn new(words: &'a mut [u64]) -> Self {
        SeedStack { words, len: 0 }
    }

    fn clear(&mut self) {
        self.len = 0;
    }

    fn push(&mut self, (x, y): (i32, i32)) -> Result<(), ()> {
        let slot = self.words.get_mut(self.len).ok_or(())?;
        *slot = (u64::from(x as u32) << 32) | u64::from(y as u32);
        self.len += 1;
        Ok(())
    }

    fn pop(&mut self) -> Option<(i32, i32)> {
        self.len = self.len.checked_sub(1)?;
        let v = self.words[self.len];
        Some(((v >> 32) as u32 as i32, v as u32 as i32))
    }

    fn is_full(&self) -> bool {
        self.len >= self.words.len()
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Fills the component of `seed` (`connectivity`) made of pixels where `inside` holds and the
/// mark is unset, setting their marks. `on_span(y, x0, x1)` sees every filled run. Returns the
/// number of pixels filled (0 if the seed is not fillable). `stack` holds the seeds (cleared
/// first; a stack without room fills nothing).
pub fn flood<I, S>(
    inside: I,
    mark: &mut BitPlaneMut,
    stack: &mut SeedStack,
    seed: (i32, i32),
    connectivity: Connectivity,
    mut on_span: S,
) -> u64
where
    I: Fn(i32, i32) -> bool,
    S: FnMut(i32, i32, i32),
{
    let (w, h) = (mark.width() as i32, mark.height() as i32);
    let fillable = |m: &BitPlaneMut, x: i32, y: i32| {
        x >= 0 && y >= 0 && x < w && y < h && !m.get(x, y) && inside(x, y)
    };
    if !fillable(mark, seed.0, seed.1) {
        return 0;
    }
    stack.clear();
    if stack.push(seed).is_err() {
        return 0;
    }
    let mut area = 0u64;
    // once a seed was lost, the fill ends only when a repair sweep finds nothing more (a sweep
    // stops when the stack is full, and the seeds it pushed may all lead to dead ends)
    let mut overflowed = false;
    loop {
        while let Some((sx, y)) = stack.pop() {
            if !fillable(mark, sx, y) {
                continue;
            }
            let mut l = sx;
            while fillable(mark, l - 1, y) {
                l -= 1;
            }
            let mut r = sx;
            while fillable(mark, r + 1, y) {
                r += 1;
            }
            for x in l..=r {
                mark.set(x, y, true);
            }
            area += (r - l + 1) as u64;
            on_span(y, l, r);
            let (a, b) = match connectivity {
                Connectivity::Eight => (l - 1, r + 1),
                Connectivity::Four => (l, r),
            };
            for ny in [y - 1, y + 1] {
                let mut x = a;
                while x <= b {
                    if fillable(mark, x, ny) {
                        if stack.push((x, ny)).is_err() {
                            overflowed = true;
                        }
                        while x <= b && fillable(mark, x, ny) {
                            x += 1;
                        }
                    } else {
                        x += 1;
                    }
                }
            }
        }
        if !overflowed {
            return area;
        }
        // Repair sweep: fillable pixels adjacent to marks belong to this component.
        push_repair_seeds(&fillable, mark, &connectivity, stack);
        if stack.is_empty() {
            return area;
        }
    }
}

/// Word-level scanline fill: like [`flood`] for the pixels of `inside` that `fill` says, with
/// spans found by bit scanning; a diagonal step is taken where `corners` passes it.
///
/// Only a span's two ends can need one: a diagonal neighbour of a pixel inside the span is a
/// side neighbour of the span's next pixel, and beyond an end the row holds no fillable pixel.
pub fn flood_plane<C, S>(
    inside: &BitPlane,
    fill: Fill,
    mark: &mut BitPlaneMut,
    stack: &mut SeedStack,
    seed: (i32, i32),
    corners: C,
    mut on_span: S,
) -> u64
where
    C: Corners,
    S: FnMut(i32, i32, i32),
{
    let (w, h) = (mark.width(), mark.height());
    let n = words_per_row(w);
    let last = last_word_mask(w);
    let flip = match fill {
        Fill::Unset => u64::MAX,
        Fill::Set => 0,
    };
    let fill_word = |m: &BitPlaneMut, y: usize, wi: usize| -> u64 {
        let v = (inside.row(y)[wi] ^ flip) & !m.view().row(y)[wi];
        if wi == n - 1 {
            v & last
        } else {
            v
        }
    };
    let fillable = |m: &BitPlaneMut, x: i32, y: i32| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && (fill_word(m, y as usize, x as usize / 64) >> (x as usize % 64)) & 1 == 1
    };
    if !fillable(mark, seed.0, seed.1) {
        return 0;
    }
    stack.clear();
    if stack.push(seed).is_err() {
        return 0;
    }
    let mut area = 0u64;
    // once a seed was lost, the fill ends only when a repair sweep finds nothing more (a sweep
    // stops when the stack is full, and the seeds it pushed may all lead to dead ends)
    let mut overflowed = false;
    loop {
        while let Some((sx, y)) = stack.pop() {
            if !fillable(mark, sx, y) {
                continue;
            }
            let yu = y as usize;
            // extend right
            let (mut wi, mut b) = (sx as usize / 64, sx as usize % 64);
            let r = loop {
                let ones = (fill_word(mark, yu, wi) >> b).trailing_ones() as usize;
                if ones < 64 - b || wi + 1 >= n {
                    break wi * 64 + b + ones - 1;
                }
                wi += 1;
                b = 0;
            };
            // extend left
            let (mut wi, mut b) = (sx as usize / 64, sx as usize % 64);
            let l = loop {
                let ones = (fill_word(mark, yu, wi) << (63 - b)).leading_ones() as usize;
                if ones < b + 1 || wi == 0 {
                    break wi * 64 + b + 1 - ones;
                }
                wi -= 1;
                b = 63;
            };
            set_run(mark.row_mut(yu), w, l as i32, r as i32);
            area += (r - l + 1) as u64;
            on_span(y, l as i32, r as i32);
            for ny in [y - 1, y + 1] {
                if ny < 0 || ny as usize >= h {
                    continue;
                }
                let nyu = ny as usize;
                // the span's ends step diagonally where the corner passes (asked only of a
                // fillable neighbour: a geometric rule may cost a segment test)
                let (li, ri) = (l as i32, r as i32);
                let a =
                    if l > 0 && fillable(mark, li - 1, ny) && corners.passes((li, y), (li - 1, ny))
                    {
                        l - 1
                    } else {
                        l
                    };
                let bb = if r + 1 < w
                    && fillable(mark, ri + 1, ny)
                    && corners.passes((ri, y), (ri + 1, ny))
                {
                    r + 1
                } else {
                    r
                };
                let mut carry = 0u64;
                for wi in a / 64..=bb / 64 {
                    let mut m = u64::MAX;
                    if wi == a / 64 {
                        m &= u64::MAX << (a % 64);
                    }
                    if wi == bb / 64 {
                        m &= u64::MAX >> (63 - bb % 64);
                    }
                    let f = fill_word(mark, nyu, wi) & m;
                    let mut starts = f & !((f << 1) | carry);
                    carry = f >> 63;
                    while starts != 0 {
                        let x = (wi * 64 + starts.trailing_zeros() as usize) as i32;
                        starts &= starts - 1;
                        if stack.push((x, ny)).is_err() {
                            overflowed = true;
                        }
                    }
                }
            }
        }
        if !overflowed {
            return area;
        }
        // Repair sweep: fillable pixels adjacent to marks belong to this component.
        push_repair_seeds(&fillable, mark, &corners, stack);
        if stack.is_empty() {
            return area;
        }
    }
}

/// The overflow repair of both fills: pushes (up to the stack's capacity) every fillable pixel
/// next to a marked one (at a corner: where `corners` passes the step); after an overflow those
/// can only belong to the component being filled.
fn push_repair_seeds<F: Fn(&BitPlaneMut, i32, i32) -> bool, C: Corners>(
    fillable: &F,
    mark: &BitPlaneMut,
    corners: &C,
    stack: &mut SeedStack,
) {
    let (w, h) = (mark.width() as i32, mark.height() as i32);
    for y in 0..h {
        for x in 0..w {
            if stack.is_full() {
                return;
            }
            if !fillable(mark, x, y) {
                continue;
            }
            let touches = mark.get(x - 1, y)
                || mark.get(x + 1, y)
                || mark.get(x, y - 1)
                || mark.get(x, y + 1)
                || [(-1, -1), (1, -1), (-1, 1), (1, 1)].iter().any(|&(dx, dy)| {
                    mark.get(x + dx, y + dy) && corners.passes((x + dx, y + dy), (x, y))
                });
            if touches {
                let _ = stack.push((x, y));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    #[test]
    fn fills_spiral_even_when_stack_overflows() {
        // A comb: many teeth force many seeds.
        let (w, h) = (300usize, 300usize);
        let inside = |x: i32, y: i32| y == 0 || (x % 2 == 0);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut mark = BitPlaneMut::new(w, h, &mut words).unwrap();
        let mut seeds = vec![0u64; FLOOD_STACK];
        let area = flood(
            inside,
            &mut mark,
            &mut SeedStack::new(&mut seeds),
            (0, 0),
            Connectivity::Four,
            |_, _, _| {},
        );
        let want = (w as u64) + (w as u64 / 2) * (h as u64 - 1);
        assert_eq!(area, want);
        assert_eq!(mark.view().count_ones(), want);
    }

    #[test]
    fn word_fill_matches_pixel_fill() {
        let (w, h) = (150usize, 90usize);
        let mut iw = vec![0u64; plane_words(w, h)];
        let mut inside = BitPlaneMut::new(w, h, &mut iw).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let v = ((x * 7 + y * 13) % 11) > 3 || (x + y) % 17 == 0;
                inside.set(x, y, v);
            }
        }
        for connectivity in [Connectivity::Four, Connectivity::Eight] {
            for fill in [Fill::Set, Fill::Unset] {
                let invert = fill == Fill::Unset;
                let mut a = vec![0u64; plane_words(w, h)];
                let mut b = vec![0u64; plane_words(w, h)];
                let mut ma = BitPlaneMut::new(w, h, &mut a).unwrap();
                let mut mb = BitPlaneMut::new(w, h, &mut b).unwrap();
                let view = inside.view();
                let seed =
                    (0..w as i32).find(|&x| view.get(x, 5) != invert).map(|x| (x, 5)).unwrap();
                let mut seeds = vec![0u64; FLOOD_STACK];
                let mut st = SeedStack::new(&mut seeds);
                let na = flood(
                    |x, y| view.get(x, y) != invert,
                    &mut ma,
                    &mut st,
                    seed,
                    connectivity,
                    |_, _, _| {},
                );
                let nb =
                    flood_plane(&view, fill, &mut mb, &mut st, seed, connectivity, |_, _, _| {});
                assert_eq!(na, nb);
                assert_eq!(a, b);
            }
        }
    }

    #[test]
    fn eight_connectivity_crosses_diagonals() {
        let (w, h) = (10usize, 10usize);
        let inside = |x: i32, y: i32| x == y;
        let mut words = vec![0u64; plane_words(w, h)];
        let mut mark = BitPlaneMut::new(w, h, &mut words).unwrap();
        let mut seeds = vec![0u64; FLOOD_STACK];
        let mut st = SeedStack::new(&mut seeds);
        assert_eq!(flood(inside, &mut mark, &mut st, (0, 0), Connectivity::Four, |_, _, _| {}), 1);
        mark.clear();
        assert_eq!(
            flood(inside, &mut mark, &mut st, (0, 0), Connectivity::Eight, |_, _, _| {}),
            10
        );
    }
}
