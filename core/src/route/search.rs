//! The A* search on the coarse grid, over a nibble plane and a binary heap in the scratch.

use super::grid::{link, link_cost, local_length, Area, Grid};
use super::path::reconstruct;
use super::*;

impl Router<'_> {
    /// One A* search with `s` px cells over `area` (which holds `a` and `b`); on success fills
    /// `out` and returns the length. With [`Goal::Nearest`] a search that cannot reach `b`
    /// routes to the representative nearest to `b` of the cells it reached instead (none
    /// nearer than `a`: [`RouteError::Unreachable`]).
    #[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
    pub(super) fn search<C: Clearance>(
        &mut self,
        cs: &C,
        (s, area): (usize, Area),
        a: Point,
        b: Point,
        (linked, goal): (bool, Goal),
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        let grid = Grid::new(area, s, a, b);
        // the reached cell nearest to `b`: its distance, index and representative
        let mut nearest = (edist(a, b), usize::MAX, a);
        // the links kept between searches (none: every link is tried)
        let links: &mut [u16] = if linked { &mut *self.links } else { &mut [] };
        let reps: &mut [u8] = if linked { &mut *self.reps } else { &mut [] };
        let nib_words = grid.cells.div_ceil(16);
        let (nib, rest) = self.scratch.split_at_mut(nib_words);
        let (best, heap) = rest.split_at_mut(BEST_SLOTS);
        let heap_len = heap.len().min(self.heap_limit);
        let heap = &mut heap[..heap_len];
        let mut st = Search { nib, best, heap, len: 0, peak: 0 };
        self.stats.searches += 1;
        st.nib.fill(0);
        st.best.fill(0);
        let h0 = HEURISTIC_WEIGHT * edist(a, b);
        st.push(pack(h0, grid.ca, DIR_SOURCE));
        let mut lpath = [0u8; LOCAL_PIXELS];
        let (bx, by) = grid.xy(grid.cb);
        while let Some(e) = st.pop() {
            let (f, c, d) = unpack(e);
            if d == DIR_GOAL {
                self.stats.peak_open = self.stats.peak_open.max(st.peak as u32);
                return reconstruct(cs, &grid, &mut st, (links, reps), c, (a, b), out);
            }
            let prior = st.get(c);
            if !is_open(prior) {
                continue;
            }
            st.set(c, if d == DIR_SOURCE { NIB_SOURCE } else { d as u8 + 1 });
            self.stats.expanded += 1;
            let (cx, cy) = grid.xy(c);
            let Some(rc) = Links::rep_at(&grid, cs, reps, c, || grid.origin_at(cx, cy)) else {
                continue;
            };
            let to_b = edist(rc, b);
            if goal == Goal::Nearest && to_b < nearest.0 {
                nearest = (to_b, c, rc);
            }
            let g = (f - HEURISTIC_WEIGHT * to_b).max(0.0);
            if st.len + 10 > st.heap.len() {
                st.compact(&grid);
                if st.len + 10 > st.heap.len() {
                    self.stats.peak_open = self.stats.peak_open.max(st.peak as u32);
                    let (needed, capacity) = (st.len + 10, st.heap.len());
                    let e = CapacityError { buffer: Buffer::RouteSearch, needed, capacity };
                    return Err(RouteError::Capacity(e));
                }
            }
            if (cx - bx).abs() <= 1 && (cy - by).abs() <= 1 {
                if let Some(w) = grid.window(rc, b, c, grid.cb) {
                    if let Some(lc) = link_cost(cs, rc, b, w, &mut lpath) {
                        st.push(pack(g + lc, c, DIR_GOAL));
                    }
                }
            }
            // Neighbour cells and whether all their pixels are free (lazily: 0 unknown, 1 full,
            // 2 not full). A chord inside a fully free box (two cells side by side, or the 2 x 2
            // block of a diagonal move) is clear without sampling it.
            let mut nbr = [usize::MAX; 8];
            for (dir, &(dx, dy)) in DIRS.iter().enumerate() {
                let (nx, ny) = (cx + dx, cy + dy);
                if nx >= 0 && ny >= 0 && nx < grid.gw as i32 && ny < grid.gh as i32 {
                    nbr[dir] = ny as usize * grid.gw + nx as usize;
                }
            }
            // Side cells of diagonal moves are the orthogonal neighbours; their fullness is
            // cached in the nibble while they are open.
            let mut full = [0u8; 8];
            let mut is_full = |st: &mut Search, dir: usize| {
                if full[dir] == 0 {
                    let n = nbr[dir];
                    let f = if n == usize::MAX {
                        false
                    } else {
                        match st.get(n) {
                            NIB_OPEN_FULL => true,
                            NIB_OPEN_PARTIAL | NIB_BLOCKED => false,
                            0 => {
                                let f = grid.full(cs, n);
                                if f {
                                    st.set(n, NIB_OPEN_FULL);
                                }
                                f
                            }
                            _ => grid.full(cs, n),
                        }
                    };
                    full[dir] = if f { 1 } else { 2 };
                }
                full[dir] == 1
            };
            let mut full_c = match prior {
                NIB_OPEN_FULL => Some(true),
                NIB_OPEN_PARTIAL => Some(false),
                _ => None,
            };
            let keep_c = !links.is_empty() && c != grid.ca && c != grid.cb;
            for (dir, &n) in nbr.iter().enumerate() {
                if n == usize::MAX {
                    continue;
                }
                let state = st.get(n);
                if !is_open(state) {
                    continue;
                }
                let (dx, dy) = DIRS[dir];
                let origin = || grid.origin_at(cx + dx, cy + dy);
                let Some(rn) = Links::rep_at(&grid, cs, reps, n, origin) else {
                    st.set(n, NIB_BLOCKED);
                    continue;
                };
                let keep = keep_c && n != grid.ca && n != grid.cb;
                let known = if keep { Links::get(links, c, dir) } else { Links::UNKNOWN };
                let lc = match known {
                    Links::CLEAR => Some(edist(rc, rn)),
                    Links::NONE => None,
                    Links::LOCAL => grid
                        .window(rc, rn, c, n)
                        .and_then(|w| local_length(cs, rc, rn, w, &mut lpath)),
                    _ => {
                        let full_n = is_full(&mut st, dir);
                        if !full_n {
                            st.set(n, NIB_OPEN_PARTIAL);
                        }
                        let fc = *full_c.get_or_insert_with(|| grid.full(cs, c));
                        let inside_free_box = fc
                            && full_n
                            && ((dir & 1) == 0
                                || (is_full(&mut st, (dir + 7) % 8)
                                    && is_full(&mut st, (dir + 1) % 8)));
                        let (state, lc) = if inside_free_box {
                            (Links::CLEAR, Some(edist(rc, rn)))
                        } else {
                            match grid.window(rc, rn, c, n) {
                                None => (Links::NONE, None),
                                Some(w) => link(cs, rc, rn, w, &mut lpath),
                            }
                        };
                        if keep {
                            Links::set(links, c, dir, state);
                        }
                        lc
                    }
                };
                if let Some(lc) = lc {
                    let f = g + lc + HEURISTIC_WEIGHT * edist(rn, b);
                    if st.worth_pushing(n, f) {
                        st.push(pack(f, n, (dir as u32 + 4) % 8));
                    }
                }
            }
        }
        self.stats.peak_open = self.stats.peak_open.max(st.peak as u32);
        if nearest.1 != usize::MAX {
            // the goal is the nearest cell's representative, which ends its own chain
            let (_, c, rc) = nearest;
            return reconstruct(cs, &grid, &mut st, (links, reps), c, (a, rc), out);
        }
        Err(RouteError::Unreachable)
    }
}

/// Where a search ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Goal {
    /// At its goal, or nowhere.
    Exact,
    /// At its goal, or as near to it as the cells it reached go.
    Nearest,
}

/// Packs a heap entry: priority bits (non-negative `f32`, so bit order is numeric order) in the
/// high word, then the cell index and a 4-bit direction code.
pub(super) fn pack(f: f32, cell: usize, dir: u32) -> u64 {
    (u64::from(f.max(0.0).to_bits()) << 32) | ((cell as u64) << 4) | u64::from(dir)
}

pub(super) fn unpack(e: u64) -> (f32, usize, u32) {
    (f32::from_bits((e >> 32) as u32), ((e as u32) >> 4) as usize, (e as u32) & 15)
}

/// Nibble plane and binary min-heap over the scratch.
pub(super) struct Search<'s> {
    pub(super) nib: &'s mut [u64],
    /// Lossy table: `(cell + 1) << 32 | f bits` of a pushed entry (0 = empty).
    pub(super) best: &'s mut [u64],
    pub(super) heap: &'s mut [u64],
    pub(super) len: usize,
    pub(super) peak: usize,
}

impl Search<'_> {
    /// `false` if an entry of `cell` with priority at most `f` is known to be in the heap (it
    /// stays there until the cell closes: compaction keeps each open cell's best entry).
    #[inline]
    pub(super) fn worth_pushing(&mut self, cell: usize, f: f32) -> bool {
        // (the table is `BEST_SLOTS` long, a power of two: the remainder is a mask)
        debug_assert_eq!(self.best.len(), BEST_SLOTS);
        let slot = ((cell as u32).wrapping_mul(0x9E37_79B1) >> 24) as usize % BEST_SLOTS;
        let e = self.best[slot];
        if (e >> 32) as usize == cell + 1 && f32::from_bits(e as u32) <= f {
            return false;
        }
        self.best[slot] = ((cell as u64 + 1) << 32) | u64::from(f.to_bits());
        true
    }

    #[inline]
    pub(super) fn get(&self, c: usize) -> u8 {
        ((self.nib[c / 16] >> ((c % 16) * 4)) & 15) as u8
    }

    #[inline]
    pub(super) fn set(&mut self, c: usize, v: u8) {
        let sh = (c % 16) * 4;
        let w = &mut self.nib[c / 16];
        *w = (*w & !(15 << sh)) | (u64::from(v) << sh);
    }

    #[inline]
    pub(super) fn push(&mut self, e: u64) {
        if self.len >= self.heap.len() {
            return; // callers keep headroom; never reached
        }
        let mut i = self.len;
        self.len += 1;
        self.peak = self.peak.max(self.len);
        // (over the live entries: every index below is under `len`, so no bound is tested)
        let heap = &mut self.heap[..self.len];
        while i > 0 {
            let p = (i - 1) / 2;
            if heap[p] <= e {
                break;
            }
            heap[i] = heap[p];
            i = p;
        }
        heap[i] = e;
    }

    pub(super) fn pop(&mut self) -> Option<u64> {
        if self.len == 0 {
            return None;
        }
        let top = self.heap[0];
        self.len -= 1;
        let e = self.heap[self.len];
        let n = self.len;
        // (over the entries left: `l < n` and `r < n` are tested, so no bound is)
        let heap = &mut self.heap[..n];
        let mut i = 0;
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && heap[r] < heap[l] { r } else { l };
            if heap[c] >= e {
                break;
            }
            heap[i] = heap[c];
            i = c;
        }
        if n > 0 {
            heap[i] = e;
        }
        Some(top)
    }

    /// Drops entries of closed or blocked cells and duplicates (keeps each open cell's best entry
    /// and the best goal entry), then rebuilds the heap (a sorted array is a heap).
    pub(super) fn compact(&mut self, grid: &Grid) {
        let n = self.len;
        let key = |e: &u64| {
            let (_, c, d) = unpack(*e);
            let c = if d == DIR_GOAL { grid.cells } else { c };
            ((c as u64) << 32) | (e >> 32)
        };
        self.heap[..n].sort_unstable_by_key(key);
        let mut w = 0;
        let mut prev_cell = usize::MAX;
        for i in 0..n {
            let e = self.heap[i];
            let (_, c, d) = unpack(e);
            let cell = if d == DIR_GOAL { grid.cells } else { c };
            if cell == prev_cell {
                continue;
            }
            prev_cell = cell;
            if d != DIR_GOAL && !is_open(self.get(c)) {
                continue;
            }
            self.heap[w] = e;
            w += 1;
        }
        self.len = w;
        self.heap[..w].sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pop gives the least entry held, whatever the order of pushes and pops, against a
    /// plain array scanned for its least.
    #[test]
    fn pops_give_the_least_entry() {
        let mut heap = [0u64; 300];
        let mut st = Search { nib: &mut [], best: &mut [], heap: &mut heap, len: 0, peak: 0 };
        let mut held = [0u64; 300];
        let mut n = 0;
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % 1000 // repeated keys too
        };
        for round in 0..60 {
            for _ in 0..(round % 7) + 3 {
                let e = next();
                st.push(e);
                held[n] = e;
                n += 1;
            }
            for _ in 0..(round % 9) + 1 {
                let Some(e) = st.pop() else {
                    assert_eq!(n, 0);
                    break;
                };
                let k = (0..n).min_by_key(|&k| held[k]).unwrap();
                assert_eq!(e, held[k]);
                n -= 1;
                held[k] = held[n];
            }
        }
        while let Some(e) = st.pop() {
            let k = (0..n).min_by_key(|&k| held[k]).unwrap();
            assert_eq!(e, held[k]);
            n -= 1;
            held[k] = held[n];
        }
        assert_eq!((st.len, n), (0, 0));
    }
}
