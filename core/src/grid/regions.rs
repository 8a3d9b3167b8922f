//! Regions of the configuration space and the speck filter.
//!
//! The c-space may fall apart into disconnected regions (8-connected); the planner covers the
//! one that holds the start and reports the free area only the others could reach as
//! unreachable. Tiny obstacle specks (camera noise) would each punch a hole into the c-space and
//! multiply the main segments, so [`remove_specks`] can turn obstacle components below a given
//! area into free space first.

use crate::grid::bitplane::{BitPlane, BitPlaneMut};
use crate::grid::flood::flood_plane;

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

/// Enumerates the 8-connected regions of `cspace`, using `visited` as scratch (cleared first).
pub fn find_regions(cspace: &BitPlane, visited: &mut BitPlaneMut) -> Regions {
    visited.clear();
    let mut out = Regions::default();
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
                let area = flood_plane(cspace, false, visited, (x, y as i32), true, |_, _, _| {});
                out.count += 1;
                insert_largest(&mut out.largest, Region { seed: (x, y as i32), area });
            }
        }
    }
    out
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

/// Copies into `out` the region of `cspace` that holds `seed` (cleared first); returns its area.
pub fn extract_region(cspace: &BitPlane, seed: (i32, i32), out: &mut BitPlaneMut) -> u64 {
    out.clear();
    flood_plane(cspace, false, out, seed, true, |_, _, _| {})
}

/// Turns every 8-connected obstacle component of fewer than `min_area` pixels into free space.
/// `visited` is scratch. Returns the number of components removed.
pub fn remove_specks(free: &mut BitPlaneMut, min_area: u32, visited: &mut BitPlaneMut) -> u32 {
    if min_area == 0 {
        return 0;
    }
    let min_area = min_area.min(MAX_SPECK_AREA);
    visited.clear();
    let (w, h) = (free.width() as i32, free.height() as i32);
    let mut removed = 0;
    // Spans of the current component, kept while it is small enough to be a speck.
    let mut spans: heapless::Vec<(i32, i32, i32), { MAX_SPECK_AREA as usize }> =
        heapless::Vec::new();
    for y in 0..h {
        for x in 0..w {
            if free.get(x, y) || visited.get(x, y) {
                continue;
            }
            spans.clear();
            let mut too_many = false;
            let view = free.view();
            let area = flood_plane(&view, true, visited, (x, y), true, |sy, x0, x1| {
                if spans.push((sy, x0, x1)).is_err() {
                    too_many = true;
                }
            });
            if area < u64::from(min_area) && !too_many {
                for &(sy, x0, x1) in &spans {
                    for sx in x0..=x1 {
                        free.set(sx, sy, true);
                    }
                }
                removed += 1;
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
        let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
        let mut visited = BitPlaneMut::new(w, h, &mut vw).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let wall = x == 20;
                let speck = (x == 5 || x == 6) && y == 5;
                free.set(x, y, !(wall || speck));
            }
        }
        assert_eq!(remove_specks(&mut free, 10, &mut visited), 1);
        assert!(free.get(5, 5) && free.get(6, 5));
        assert!(!free.get(20, 10));
        let regions = find_regions(&free.view(), &mut visited);
        assert_eq!(regions.count, 2);
        assert_eq!(regions.largest[0].area, 20 * 30);
    }
}
