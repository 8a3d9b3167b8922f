//! Completion as an optimisation (issue 22, item 3): the rounds add items greedily, by gain per
//! detour, and each item's gain is counted against what the path covered when it was chosen;
//! the re-order, the new links and the later items then cover some of it again. So a complete
//! path holds detours that no longer pay: a point target whose pixels the links now reach, a
//! spur into a corner a lap already swept. The prune walks the path and cuts every such detour
//! short (a waypoint between two auxiliary legs replaced by the straight, body-clear leg past
//! it) as long as the path still covers the coverage goal, counted exactly: the coverage of the
//! path is kept in the cover plane and every cut is measured in the rows it touches.

use crate::build::{Buffers, Built, Scene};
use crate::completion::coverage::{covered_free, rasterize_leg_rows, rasterize_path};
use crate::geometry::Point;
use crate::grid::cspace::Clearance;
use crate::path::{LegKind, Waypoint};

/// A cut must shorten the path by at least this, px (shorter ones are not worth a test).
const PRUNE_MIN_SAVING_PX: f32 = 0.5;
/// Passes over the path (a cut can make the waypoint before it a candidate again: it is tried
/// at once; a second pass catches the detours that a later cut freed).
const PRUNE_PASSES: usize = 2;
/// A waypoint on a main leg is cut only where both its legs are at most this many robot widths
/// long (lap pieces, short lanes): a cut redraws the rows its legs span, and a long lane's rows
/// hold most of the path.
const PRUNE_MAIN_LEG_WIDTHS: f32 = 4.0;

/// Cuts the detours of `out[..built.waypoints]` that the coverage goal does not need (see the
/// module docs); returns the path's new figures. Only auxiliary waypoints between two
/// auxiliary legs are cut, so every main segment stays as it is; a cut leg is body-clear
/// (`space.segment_clear`). Leaves the path's coverage in `bufs.cover`.
pub(crate) fn prune(
    scene: &Scene,
    bufs: &mut Buffers,
    mut built: Built,
    out: &mut [Waypoint],
) -> Built {
    let mut n = built.waypoints;
    if n < 3 {
        return built;
    }
    bufs.cover.clear();
    rasterize_path(&mut bufs.cover, out[..n].iter().map(|w| w.p), scene.r);
    let mut covered = covered_free(&scene.coverable, &bufs.cover.view());
    let need = scene.coverable_px as f64 * f64::from(scene.goal_pct) / 100.0 - 0.5;
    if (covered as f64) < need {
        return built; // nothing to spare (the plan reports what it reached)
    }
    // every cut keeps it
    built.goal_sure = true;
    let (w, h) = (scene.coverable.width(), scene.coverable.height());
    let r = scene.r;
    for _ in 0..PRUNE_PASSES {
        let mut cuts = 0usize;
        let mut k = 1usize;
        while k + 1 < n {
            let (p, c, q) = (out[k - 1].p, out[k].p, out[k + 1].p);
            let aux = out[k].leg == LegKind::Auxiliary && out[k + 1].leg == LegKind::Auxiliary;
            let short = p.dist(c).max(c.dist(q)) <= PRUNE_MAIN_LEG_WIDTHS * scene.b;
            let saving = p.dist(c) + c.dist(q) - p.dist(q);
            if !(aux || short) || saving < PRUNE_MIN_SAVING_PX || !scene.space.segment_clear(p, q) {
                k += 1;
                continue;
            }
            // the rows the two legs touch: there the coverage is drawn again without them
            let lo = libm::floorf(p.y.min(c.y).min(q.y) - r - 0.5).max(0.0) as usize;
            let hi =
                (libm::ceilf(p.y.max(c.y).max(q.y) + r) as i64).clamp(0, h as i64 - 1) as usize;
            let x_lo = libm::floorf(p.x.min(c.x).min(q.x) - r - 0.5).max(0.0) as usize;
            let x_hi =
                (libm::ceilf(p.x.max(c.x).max(q.x) + r) as i64).clamp(0, w as i64 - 1) as usize;
            let (wl, wh) = (x_lo / 64, x_hi / 64);
            let before = count_box(scene, bufs, lo, hi, wl, wh);
            redraw_box(scene, bufs, &out[..n], Some(k), lo, hi, wl, wh);
            let after = count_box(scene, bufs, lo, hi, wl, wh);
            let left = covered + after - before;
            if left as f64 >= need {
                // the cut keeps the goal: the plane already holds the new path's coverage
                covered = left;
                if out[k].leg == LegKind::Main {
                    out[k + 1].leg = LegKind::Main;
                }
                out.copy_within(k + 1..n, k);
                n -= 1;
                built.length -= saving;
                cuts += 1;
                // the waypoint before may now be cut too (a spur folds up from its tip)
                if k > 1 {
                    k -= 1;
                }
                // a spur folded to nothing leaves the same point twice
                if k + 1 < n && out[k].p == out[k + 1].p && out[k + 1].leg == LegKind::Auxiliary {
                    out.copy_within(k + 1..n, k);
                    n -= 1;
                }
            } else {
                redraw_box(scene, bufs, &out[..n], None, lo, hi, wl, wh);
                k += 1;
            }
        }
        if cuts == 0 {
            break;
        }
    }
    built.waypoints = n;
    built
}

/// Covered coverable pixels of the cover plane in rows `lo..=hi`, words `wl..=wh`.
fn count_box(scene: &Scene, bufs: &Buffers, lo: usize, hi: usize, wl: usize, wh: usize) -> u64 {
    let cover = bufs.cover.view();
    let mut n = 0u64;
    for y in lo..=hi {
        let (f, c) = (scene.coverable.row(y), cover.row(y));
        for i in wl..=wh {
            n += u64::from((f[i] & c[i]).count_ones());
        }
    }
    n
}

/// Draws the coverage of `path` again in rows `lo..=hi`, words `wl..=wh` (cleared first; legs
/// reaching into the box are drawn over their whole rows, which outside the box only sets
/// pixels the plane already holds); with `skip = Some(k)`, as if waypoint `k` were cut.
#[allow(clippy::too_many_arguments)]
fn redraw_box(
    scene: &Scene,
    bufs: &mut Buffers,
    path: &[Waypoint],
    skip: Option<usize>,
    lo: usize,
    hi: usize,
    wl: usize,
    wh: usize,
) {
    for y in lo..=hi {
        bufs.cover.row_mut(y)[wl..=wh].fill(0);
    }
    let r = scene.r;
    let (y_lo, y_hi) = (lo as f32 - r - 1.0, hi as f32 + r + 1.0);
    let (x_lo, x_hi) = ((wl * 64) as f32 - r - 1.0, ((wh + 1) * 64) as f32 + r + 1.0);
    let mut draw = |a: Point, b: Point| {
        let outside = a.y.max(b.y) < y_lo
            || a.y.min(b.y) > y_hi
            || a.x.max(b.x) < x_lo
            || a.x.min(b.x) > x_hi;
        if !outside {
            rasterize_leg_rows(&mut bufs.cover, a, b, r, lo, hi);
        }
    };
    let mut prev = path[0].p;
    draw(prev, prev);
    for (i, wp) in path.iter().enumerate().skip(1) {
        if skip == Some(i) {
            continue;
        }
        draw(prev, wp.p);
        prev = wp.p;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::beam::{RowExtents, RowSpan};
    use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
    use crate::grid::cspace::{build_cspace, testing::Storage};
    use crate::path::Shortfall;
    use crate::route::{route_scratch_words, Router};
    use crate::tour::{Item, Visit};
    use std::vec;

    /// An 80 x 48 room (the map's outside is the wall), a lane along its middle and a detour
    /// off it to `(40, 30)` on the way back: the detour is cut exactly when the coverable set
    /// does not need the pixels only it covers.
    fn pruned(coverable_is_lane_only: bool) -> (Built, std::vec::Vec<Waypoint>, u64, u64) {
        let (w, h, r) = (80usize, 48usize, 8.5f32);
        let mut free_w = vec![u64::MAX; plane_words(w, h)];
        let mut free_m = BitPlaneMut::new(w, h, &mut free_w).unwrap();
        free_m.mask_padding();
        let free = BitPlane::new(w, h, &free_w).unwrap();
        let mut cs_w = vec![0u64; plane_words(w, h)];
        let mut cs_m = BitPlaneMut::new(w, h, &mut cs_w).unwrap();
        assert!(build_cspace(&free, r, &mut cs_m) > 0);
        let region = BitPlane::new(w, h, &cs_w).unwrap();
        let mut st = Storage::new(&free);
        let space = st.space(&free, region, r);
        let mut spans = vec![RowSpan::default(); h];
        let ext = RowExtents::compute(&region, &mut spans);
        let wp = |x: f32, y: f32, leg| Waypoint { p: Point::new(x, y), leg };
        let mut path = vec![
            wp(12.0, 20.0, LegKind::Auxiliary),
            wp(68.0, 20.0, LegKind::Main),
            wp(40.0, 30.0, LegKind::Auxiliary),
            wp(12.0, 20.0, LegKind::Auxiliary),
        ];
        // the coverable set: what the lane covers, or what the whole path covers
        let mut cov_w = vec![0u64; plane_words(w, h)];
        let mut cov_m = BitPlaneMut::new(w, h, &mut cov_w).unwrap();
        let reach = if coverable_is_lane_only { 2 } else { path.len() };
        rasterize_path(&mut cov_m, path[..reach].iter().map(|w| w.p), r);
        let coverable = BitPlane::new(w, h, &cov_w).unwrap();
        let coverable_px = covered_free(&coverable, &coverable);
        let scene = Scene {
            coverable,
            coverable_px,
            region,
            space,
            ext,
            border: &[],
            r,
            b: 2.0 * r,
            start: path[0].p,
            goal_pct: 100.0,
            turn_cost: 0.0,
        };
        let mut scratch_w = vec![0u64; plane_words(w, h)];
        let mut route_w = vec![0u64; route_scratch_words(w, h)];
        let (mut segs, mut visits, mut saved) =
            (vec![Item::default(); 4], vec![Visit::default(); 4], vec![Visit::default(); 4]);
        let mut order_scratch = vec![0u32; 64];
        let mut bufs = Buffers {
            cover: BitPlaneMut::new(w, h, &mut scratch_w).unwrap(),
            router: Router::new(w, h, &mut route_w).unwrap(),
            segs: &mut segs,
            visits: &mut visits,
            saved: &mut saved,
            order_scratch: &mut order_scratch,
            shortfall: Shortfall::default(),
        };
        let length = path.windows(2).map(|p| p[0].p.dist(p[1].p)).sum();
        let built = Built { waypoints: path.len(), length, ..Built::default() };
        let built = prune(&scene, &mut bufs, built, &mut path);
        // the plane holds the pruned path's coverage, as drawn from scratch
        let kept = covered_free(&scene.coverable, &bufs.cover.view());
        bufs.cover.clear();
        rasterize_path(&mut bufs.cover, path[..built.waypoints].iter().map(|w| w.p), r);
        assert_eq!(kept, covered_free(&scene.coverable, &bufs.cover.view()));
        (built, path, kept, coverable_px)
    }

    #[test]
    fn a_detour_the_goal_does_not_need_is_cut() {
        let (built, path, covered, coverable) = pruned(true);
        assert_eq!(built.waypoints, 3, "{:?}", &path[..built.waypoints]);
        assert_eq!(path[1].p, Point::new(68.0, 20.0));
        assert_eq!(path[2].p, Point::new(12.0, 20.0));
        assert!((built.length - 112.0).abs() < 1e-3, "{}", built.length);
        assert_eq!(covered, coverable);
        assert!(built.goal_sure);
    }

    #[test]
    fn a_detour_the_goal_needs_is_kept() {
        let (built, path, covered, coverable) = pruned(false);
        assert_eq!(built.waypoints, 4, "{:?}", &path[..built.waypoints]);
        assert_eq!(path[2].p, Point::new(40.0, 30.0));
        assert_eq!(covered, coverable);
    }
}
