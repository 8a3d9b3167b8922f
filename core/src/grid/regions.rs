//! Regions of the configuration space and the speck filter.
//!
//! The c-space may fall apart into disconnected regions; the planner covers the one that holds
//! the start and reports the free area only the others could reach as unreachable. Which
//! pixels touching at a corner are joined is the caller's [`Corners`]: the planner joins them
//! where the diagonal step is exactly clear ([`crate::grid::cspace::ClearSteps`]), so that no
//! part of its region lies beyond a pinch its paths cannot pass; [`Eight`] joins them all. Tiny obstacle specks (camera noise) would each punch a hole into the c-space and
//! multiply the main segments, so [`remove_specks`] can turn obstacle components below a given
//! area into free space first.

use crate::grid::bitplane::{BitPlane, BitPlaneMut};
use crate::grid::flood::{flood_plane, Connectivity::Eight, Corners, Fill, SeedStack};

/// Most regions tracked individually (the largest ones are kept).
pub const MAX_REGIONS: usize = 64;
/// Largest speck area the filter accepts, in pixels.
pub const MAX_SPECK_AREA: u32 = 4096;

/// One connected region of the c-space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// A pixel of the region: its top-most, then left-most pixel.
    pub seed: (i32, i32),
    /// Number of c-space pixels.
    pub area: u64,
}

/// Summary of the c-space's regions.
#[derive(Clone, Debug, Default)]
pub struct Regions {
    /// The largest regions, largest first (at most [`MAX_REGIONS`]).
    pub largest: heapless::Vec<Region, MAX_REGIONS>,
    /// Total number of regions.
    pub count: u32,
}

/// Enumerates the regions of `cspace` (joined at corners where `corners` passes), using
/// `visited` as scratch (cleared first) and `stack` for the fills' seeds.
pub fn find_regions<C: Corners>(
    cspace: &BitPlane,
    corners: &C,
    visited: &mut BitPlaneMut,
    stack: &mut SeedStack,
) -> Regions {
    let mut out = Regions::default();
    out.count =
        for_each_region(cspace, corners, visited, stack, |r| insert_largest(&mut out.largest, r));
    out
}

/// The largest region of `cspace` (the first found of the largest area, as
/// [`Regions::largest`]'s first) and the number of regions, without a list (the planner's:
/// [`Regions`] is 1 KiB).
pub fn largest_region<C: Corners>(
    cspace: &BitPlane,
    corners: &C,
    visited: &mut BitPlaneMut,
    stack: &mut SeedStack,
) -> (Option<Region>, u32) {
    let mut best: Option<Region> = None;
    let count = for_each_region(cspace, corners, visited, stack, |r| {
        if best.is_none_or(|b| r.area > b.area) {
            best = Some(r);
        }
    });
    (best, count)
}

/// Calls `f` with every region of `cspace` (joined at corners where `corners` passes) in scan
/// order of their seeds; returns how many there are. `visited` is scratch (cleared first),
/// `stack` holds the fills' seeds.
pub fn for_each_region<C: Corners, F: FnMut(Region)>(
    cspace: &BitPlane,
    corners: &C,
    visited: &mut BitPlaneMut,
    stack: &mut SeedStack,
    mut f: F,
) -> u32 {
    visited.clear();
    let mut count = 0;
    for y in 0..cspace.height() {
        let row = cspace.row(y);
        for (wi, &word) in row.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let x = (wi * 64 + bits.trailing_zeros() as usize) as i32;
                bits &= bits - 1;
                if visited.get(x, y as i32) {
                    continue;
                }
                let area = flood_plane(
                    cspace,
                    Fill::Set,
                    visited,
                    stack,
                    (x, y as i32),
                    corners,
                    |_, _, _| {},
                );
                count += 1;
                f(Region { seed: (x, y as i32), area });
            }
        }
    }
    count
}

fn insert_largest(list: &mut heapless::Vec<Region, MAX_REGIONS>, r: Region) {
    let pos = list.iter().position(|o| o.area < r.area).unwrap_or(list.len());
    if pos >= MAX_REGIONS {
        return;
    }
    if list.is_full() {
        list.pop();
    }
    let _ = list.insert(pos, r);
}

/// Copies into `out` the region of `cspace` (joined at corners where `corners` passes) that
/// holds `seed` (cleared first); returns its area. `stack` holds the fill's seeds.
pub fn extract_region<C: Corners>(
    cspace: &BitPlane,
    corners: &C,
    seed: (i32, i32),
    out: &mut BitPlaneMut,
    stack: &mut SeedStack,
) -> u64 {
    out.clear();
    flood_plane(cspace, Fill::Set, out, stack, seed, corners, |_, _, _| {})
}

/// Turns every 8-connected obstacle component of fewer than `min_area` pixels into free space.
/// `visited` and `specks` are scratch planes of the map's size, `stack` holds the fills' seeds.
/// Returns the number of components removed.
///
/// Each component is filled once into `visited` to learn its area; a small one is filled again
/// into `specks`, and all of them are freed at the end. Freeing them then rather than at once
/// finds the same components: two 8-connected obstacle components never touch, so freeing one
/// changes no other. No span list is kept: a speck can be as large as [`MAX_SPECK_AREA`]
/// pixels, and its spans would need 48 KiB.
pub fn remove_specks(
    free: &mut BitPlaneMut,
    min_area: u32,
    visited: &mut BitPlaneMut,
    specks: &mut BitPlaneMut,
    stack: &mut SeedStack,
) -> u32 {
    if min_area == 0 {
        return 0;
    }
    let min_area = min_area.min(MAX_SPECK_AREA);
    visited.clear();
    specks.clear();
    let (w, h) = (free.width() as i32, free.height() as i32);
    let view = free.view();
    let mut removed = 0;
    for y in 0..h {
        for x in 0..w {
            if view.get(x, y) || visited.get(x, y) {
                continue;
            }
            let area = flood_plane(&view, Fill::Unset, visited, stack, (x, y), Eight, |_, _, _| {});
            if area < u64::from(min_area) {
                flood_plane(&view, Fill::Unset, specks, stack, (x, y), Eight, |_, _, _| {});
                removed += 1;
            }
        }
    }
    if removed > 0 {
        for y in 0..free.height() {
            for (f, s) in free.row_mut(y).iter_mut().zip(specks.view().row(y)) {
                *f |= *s;
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    #[test]
    fn specks_removed_walls_kept() {
        let (w, h) = (40usize, 30usize);
        let mut fw = vec![0u64; plane_words(w, h)];
        let mut vw = vec![0u64; plane_words(w, h)];
        let mut sw = vec![0u64; plane_words(w, h)];
        let mut seeds = vec![0u64; crate::grid::flood::FLOOD_STACK];
        let mut stack = SeedStack::new(&mut seeds);
        let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
        let mut visited = BitPlaneMut::new(w, h, &mut vw).unwrap();
        let mut specks = BitPlaneMut::new(w, h, &mut sw).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let wall = x == 20;
                let speck = (x == 5 || x == 6) && y == 5;
                free.set(x, y, !(wall || speck));
            }
        }
        assert_eq!(remove_specks(&mut free, 10, &mut visited, &mut specks, &mut stack), 1);
        assert!(free.get(5, 5) && free.get(6, 5));
        assert!(!free.get(20, 10));
        let regions = find_regions(&free.view(), &Eight, &mut visited, &mut stack);
        assert_eq!(regions.count, 2);
        assert_eq!(regions.largest[0].area, 20 * 30);
        let (largest, count) = largest_region(&free.view(), &Eight, &mut visited, &mut stack);
        assert_eq!((largest, count), (Some(regions.largest[0]), regions.count));
    }

    /// The filter against a plain reference (8-connected labelling with a queue, every small
    /// component freed) on seeded noise with components of every size, the largest past
    /// [`MAX_SPECK_AREA`] and past the fill's seed stack.
    #[test]
    fn specks_match_a_reference_labelling() {
        let (w, h) = (301usize, 157usize);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (density, min_area) in [(20u64, 3u32), (45, 12), (55, 200), (60, 5000)] {
            let obstacle: std::vec::Vec<bool> =
                (0..w * h).map(|_| rand() % 100 < density).collect();
            // reference
            let mut want = obstacle.clone();
            let mut seen = vec![false; w * h];
            for start in 0..w * h {
                if !obstacle[start] || seen[start] {
                    continue;
                }
                let mut comp = std::vec![start];
                seen[start] = true;
                let mut k = 0;
                while k < comp.len() {
                    let (x, y) = ((comp[k] % w) as i32, (comp[k] / w) as i32);
                    k += 1;
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let (nx, ny) = (x + dx, y + dy);
                            if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                                continue;
                            }
                            let j = ny as usize * w + nx as usize;
                            if obstacle[j] && !seen[j] {
                                seen[j] = true;
                                comp.push(j);
                            }
                        }
                    }
                }
                if comp.len() < min_area.min(MAX_SPECK_AREA) as usize {
                    comp.iter().for_each(|&j| want[j] = false);
                }
            }
            let mut fw = vec![0u64; plane_words(w, h)];
            let mut vw = vec![0u64; plane_words(w, h)];
            let mut sw = vec![0u64; plane_words(w, h)];
            let mut seeds = vec![0u64; crate::grid::flood::FLOOD_STACK];
            let mut stack = SeedStack::new(&mut seeds);
            let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
            let mut visited = BitPlaneMut::new(w, h, &mut vw).unwrap();
            let mut specks = BitPlaneMut::new(w, h, &mut sw).unwrap();
            for (j, &o) in obstacle.iter().enumerate() {
                free.set((j % w) as i32, (j / w) as i32, !o);
            }
            let removed = remove_specks(&mut free, min_area, &mut visited, &mut specks, &mut stack);
            let got: std::vec::Vec<bool> =
                (0..w * h).map(|j| !free.get((j % w) as i32, (j / w) as i32)).collect();
            assert!(got == want, "density {density}, min_area {min_area}");
            let freed = obstacle.iter().zip(&want).filter(|(a, b)| **a && !**b).count();
            assert!(removed > 0 || freed == 0, "density {density}: nothing removed");
        }
    }

    /// Distance², in `f64`, from the segment `a`-`b` to the unit square of pixel `(ox, oy)`:
    /// zero if they meet, else the least of the ends' distances to the square and the
    /// square's corners' distances to the segment (two convex sets apart).
    fn seg_square_d2(a: (f64, f64), b: (f64, f64), ox: i32, oy: i32) -> f64 {
        let (x0, y0, x1, y1) = (ox as f64, oy as f64, ox as f64 + 1.0, oy as f64 + 1.0);
        let pt_sq = |p: (f64, f64)| {
            let gx = (x0 - p.0).max(p.0 - x1).max(0.0);
            let gy = (y0 - p.1).max(p.1 - y1).max(0.0);
            gx * gx + gy * gy
        };
        let pt_seg = |p: (f64, f64)| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let (qx, qy) = (a.0 + t * dx - p.0, a.1 + t * dy - p.1);
            qx * qx + qy * qy
        };
        // the segment crosses the square if a fine walk along it enters it (the test's maps
        // are small; the walk is only a cross-check of "meets")
        let meets = (0..=1000).any(|k| {
            let t = k as f64 / 1000.0;
            pt_sq((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))) == 0.0
        });
        if meets {
            return 0.0;
        }
        let corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)];
        corners.iter().map(|&c| pt_seg(c)).fold(pt_sq(a).min(pt_sq(b)), f64::min)
    }

    /// The region of clear steps against a plain reference: a queue over the c-space's
    /// pixels, side steps always, a diagonal step where a side pixel is in the c-space or the
    /// centres' segment keeps `r` from every obstacle square (measured in `f64`), on seeded
    /// noise at three radii, with a seed stack of every size down to one seed (the fill's
    /// overflow repair asks the same corners). Pinches must occur (some diagonal refused) and
    /// the 8-connected region must be larger somewhere, or the test proves nothing.
    #[test]
    fn clear_steps_match_a_reference_search() {
        use crate::grid::cspace::testing::Storage;
        use crate::grid::cspace::{build_cspace, ClearSteps};
        let (w, h) = (61usize, 47usize);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut refused, mut smaller) = (0usize, 0usize);
        let radii = [2.5f32, 3.5, 1.5, 2.0, 4.5, 8.5];
        for (density, r) in [2u64, 3, 4, 6].into_iter().flat_map(|d| radii.map(|r| (d, r))) {
            let mut fw = vec![0u64; plane_words(w, h)];
            let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    free.set(x, y, rand() % 100 >= density);
                }
            }
            let free = free.view();
            let mut cw = vec![0u64; plane_words(w, h)];
            let mut csm = BitPlaneMut::new(w, h, &mut cw).unwrap();
            build_cspace(&free, r, &mut csm);
            let cs = csm.view();
            let mut storage = Storage::new(&free);
            let space = storage.space(&free, cs, r);
            let steps = ClearSteps { cspace: &cs, obstacles: &space.obstacles, clearance: r };
            let obst: std::vec::Vec<(i32, i32)> = (0..h as i32)
                .flat_map(|y| (0..w as i32).map(move |x| (x, y)))
                .filter(|&(x, y)| !free.get(x, y))
                .collect();
            let clear = |(ax, ay): (i32, i32), (bx, by): (i32, i32)| {
                let a = (ax as f64 + 0.5, ay as f64 + 0.5);
                let b = (bx as f64 + 0.5, by as f64 + 0.5);
                let r2 = f64::from(r) * f64::from(r);
                obst.iter().all(|&(ox, oy)| seg_square_d2(a, b, ox, oy) >= r2)
            };
            let Some(seed) = (0..h as i32)
                .flat_map(|y| (0..w as i32).map(move |x| (x, y)))
                .find(|&(x, y)| cs.get(x, y))
            else {
                continue;
            };
            // the reference
            let mut want = vec![false; w * h];
            let mut queue = std::vec![seed];
            want[seed.1 as usize * w + seed.0 as usize] = true;
            while let Some((x, y)) = queue.pop() {
                for (dx, dy) in
                    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
                {
                    let (nx, ny) = (x + dx, y + dy);
                    if !cs.get(nx, ny) || want[ny as usize * w + nx as usize] {
                        continue;
                    }
                    let corner = dx != 0 && dy != 0 && !cs.get(nx, y) && !cs.get(x, ny);
                    if corner && !clear((x, y), (nx, ny)) {
                        refused += 1;
                        continue;
                    }
                    want[ny as usize * w + nx as usize] = true;
                    queue.push((nx, ny));
                }
            }
            let n_want = want.iter().filter(|&&v| v).count() as u64;
            for capacity in [1usize, 2, 5, 1024] {
                let mut seeds = vec![0u64; capacity];
                let mut stack = SeedStack::new(&mut seeds);
                let mut ow = vec![0u64; plane_words(w, h)];
                let mut out = BitPlaneMut::new(w, h, &mut ow).unwrap();
                let area = extract_region(&cs, &steps, seed, &mut out, &mut stack);
                assert_eq!(area, n_want, "r {r}, stack {capacity}");
                for (j, &v) in want.iter().enumerate() {
                    let (x, y) = ((j % w) as i32, (j / w) as i32);
                    assert_eq!(out.get(x, y), v, "r {r}, stack {capacity}, at {x},{y}");
                }
                let eight = extract_region(&cs, &Eight, seed, &mut out, &mut stack);
                if capacity == 1024 && eight > area {
                    smaller += 1;
                }
            }
        }
        assert!(refused > 0 && smaller > 0, "no pinch: refused {refused}, smaller {smaller}");
    }
}
