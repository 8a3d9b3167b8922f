//! Completion as an optimisation (issue 22, item 3): the rounds add items greedily, by gain per
//! detour, and each item's gain is counted against what the path covered when it was chosen;
//! the re-order, the new links and the later items then cover some of it again. So a complete
//! path holds detours that no longer pay: a point target whose pixels the links now reach, a
//! spur into a corner a lap already swept. The prune walks the path and cuts every such detour
//! short (a waypoint between two auxiliary legs replaced by the straight, body-clear leg past
//! it) as long as the path still covers the coverage goal, counted exactly: the coverage of the
//! path is kept in the cover plane and every cut is measured in the rows it touches.

use crate::build::{Buffers, Built, Scene};
use crate::completion::coverage::{
    count_row_span, covered_free, rasterize_leg, rasterize_path, LegCover,
};
use crate::geometry::Point;
use crate::grid::bitplane::BitPlaneMut;
use crate::grid::cspace::Clearance;
use crate::path::{LegKind, Waypoint};

/// A cut must shorten the path by at least this, px (shorter ones are not worth a test).
const PRUNE_MIN_SAVING_PX: f32 = 0.1;
/// Passes over the path that take every cut keeping the goal, after the ordered passes
/// ([`PRUNE_FIRST_RATIO`]), until one makes none (a cut can make the waypoint before it a
/// candidate again: it is tried at once; the later passes catch the detours that a later cut
/// freed).
const PRUNE_PASSES: usize = 3;
/// The coverage above the goal is a budget the cuts spend: a cut that gives up coverable pixels
/// (those no other leg covers, less those its new leg adds) is made, in path order, while the
/// budget lasts, so a cut early in the path that saves little could use up what a later one
/// saving more length per pixel would have needed. The first passes therefore take only the
/// cuts that save at least this many px of length per pixel they give up (a cut that gives up
/// none: any that saves this much), the next [`PRUNE_RATIO_STEP`] times less, before the
/// passes that take any cut ([`PRUNE_PASSES`]): a greedy order by saving per pixel, a band
/// at a time.
const PRUNE_FIRST_RATIO: f32 = 2.0;
/// Each ordered pass asks this many times less saving per pixel than the one before.
const PRUNE_RATIO_STEP: f32 = 4.0;
/// The ordered passes: 2 and 1/2 px per pixel. Measured on the 23 maps of `maps` and
/// `maps/generated` (`plan_maps --fingerprint --approach auto`), every `auto` plan as long or
/// shorter than with the passes in path order alone: these two shortened the paper maps by
/// 0.39 % on average and the furnished ones by 0.43 % for about 1.5 % more instructions; six
/// passes halving from 4 to 1/8 by 0.42 % and 0.57 % for about 7 % more; one at 1/2 by 0.32 %
/// and 0.34 %.
const PRUNE_RATIO_PASSES: usize = 2;
/// A waypoint on a main leg is cut only where both its legs are at most this many robot widths
/// long (lap pieces, short lanes): the pixels a cut may lose are listed one by one.
const PRUNE_MAIN_LEG_WIDTHS: f32 = 4.0;
/// Most pixels a cut may put at stake (covered by the two legs cut, not by the leg that
/// replaces them), listed in the order's scratch (free once the path is built); a cut that
/// puts more at stake is not tried.
const PRUNE_STAKE_PX: usize = 4096;

/// Slots of the table of legs found not clear ([`Blocked`]), after the stake in the order's
/// scratch (where it has room for them).
const PRUNE_BLOCKED_SLOTS: usize = 1024;
/// Scratch words the prune takes when it has them (a lean scratch holds them).
pub(crate) const PRUNE_SCRATCH_WORDS: usize = PRUNE_STAKE_PX + 4 * PRUNE_BLOCKED_SLOTS;

/// The legs `p`-`q` a pass found not clear: a later pass meets most of the same waypoints
/// between the same neighbours (the passes after the first exist for the few that a cut
/// freed), and the clearance test is pure, so a leg found here fails again and its cut is not
/// tried (nor its stake listed: a cut needs both). Direct-mapped over the legs' end bits, a
/// slot the four `f32`s' bits (an empty slot is all zero bits: the leg from the map's corner to
/// itself, which is not clear either, as the outside of the map is an obstacle).
struct Blocked<'s> {
    slots: &'s mut [u32],
}

impl Blocked<'_> {
    fn slot(&self, p: Point, q: Point) -> Option<usize> {
        let n = self.slots.len() / 4;
        let bits = [p.x.to_bits(), p.y.to_bits(), q.x.to_bits(), q.y.to_bits()];
        let h = bits.iter().fold(0x9E37_79B9u32, |h, &b| (h ^ b).wrapping_mul(0x0100_0193));
        (n > 0).then(|| (h as usize % n) * 4)
    }

    fn holds(&self, p: Point, q: Point) -> bool {
        let bits = [p.x.to_bits(), p.y.to_bits(), q.x.to_bits(), q.y.to_bits()];
        self.slot(p, q).is_some_and(|i| self.slots[i..i + 4] == bits)
    }

    fn keep(&mut self, p: Point, q: Point) {
        if let Some(i) = self.slot(p, q) {
            self.slots[i..i + 4].copy_from_slice(&[
                p.x.to_bits(),
                p.y.to_bits(),
                q.x.to_bits(),
                q.y.to_bits(),
            ]);
        }
    }
}

/// The pixels a cut puts at stake, `x | y << 16` each.
struct Stake<'s> {
    px: &'s mut [u32],
    len: usize,
}

impl Stake<'_> {
    fn push(&mut self, x: usize, y: usize) -> bool {
        match self.px.get_mut(self.len) {
            Some(slot) => {
                *slot = x as u32 | (y as u32) << 16;
                self.len += 1;
                true
            }
            None => false,
        }
    }

    fn iter(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.px[..self.len].iter().map(|&v| ((v & 0xffff) as usize, (v >> 16) as usize))
    }

    /// Drops the pixels `covered` says are covered.
    fn retain_uncovered(&mut self, mut covered: impl FnMut(usize, usize) -> bool) {
        let mut kept = 0;
        for i in 0..self.len {
            let v = self.px[i];
            if !covered((v & 0xffff) as usize, (v >> 16) as usize) {
                self.px[kept] = v;
                kept += 1;
            }
        }
        self.len = kept;
    }
}

/// Cuts the detours of `out[..built.waypoints]` that the coverage goal does not need (see the
/// module docs); returns the path's new figures. A cut replaces a waypoint by the straight,
/// body-clear leg (`space.segment_clear`) past it: any waypoint between two auxiliary legs,
/// and one on a main leg where both its legs are short ([`PRUNE_MAIN_LEG_WIDTHS`]). Leaves the
/// path's coverage of the coverable pixels in `bufs.cover`.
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
    // whole pixels: the goal is a promise (coverage_pct >= goal), not a rounding of it
    let need = libm::ceil(scene.coverable_px as f64 * f64::from(scene.goal_pct) / 100.0 - 1e-9);
    if (covered as f64) < need {
        return built; // nothing to spare (the plan reports what it reached)
    }
    // every cut keeps it
    built.goal_sure = true;
    let room = bufs.order_scratch.len().min(PRUNE_STAKE_PX);
    let (stake_px, rest) = bufs.order_scratch.split_at_mut(room);
    let mut stake = Stake { px: stake_px, len: 0 };
    let table = rest.len().min(4 * PRUNE_BLOCKED_SLOTS);
    let slots = &mut rest[..table];
    slots.fill(0);
    let mut blocked = Blocked { slots };
    for pass in 0..PRUNE_RATIO_PASSES + PRUNE_PASSES {
        // the least saving per pixel given up in this pass (0: any cut that keeps the goal)
        let ratio = match pass < PRUNE_RATIO_PASSES {
            true => (0..pass).fold(PRUNE_FIRST_RATIO, |r, _| r / PRUNE_RATIO_STEP),
            false => 0.0,
        };
        let mut cuts = 0usize;
        let mut k = 1usize;
        while k + 1 < n {
            let (p, c, q) = (out[k - 1].p, out[k].p, out[k + 1].p);
            let aux = out[k].leg == LegKind::Auxiliary && out[k + 1].leg == LegKind::Auxiliary;
            let short = p.dist(c).max(c.dist(q)) <= PRUNE_MAIN_LEG_WIDTHS * scene.b;
            let saving = p.dist(c) + c.dist(q) - p.dist(q);
            // (the tests have no side effects a cut not made keeps: the clearance test, which
            // fails at most bends a route needs, before the goal's scan of every leg)
            let clear = |blocked: &mut Blocked| {
                let clear = scene.space.segment_clear(p, q);
                if !clear {
                    blocked.keep(p, q);
                }
                clear
            };
            let cut = (aux || short)
                && saving >= PRUNE_MIN_SAVING_PX.max(ratio)
                && !blocked.holds(p, q)
                && at_stake(scene, p, c, q, &mut stake)
                && clear(&mut blocked)
                && keeps_goal(scene, &bufs.cover, &out[..n], k, &mut stake, (covered, need), ratio);
            if !cut {
                k += 1;
                continue;
            }
            // the pixels lost leave the plane, the new leg's are drawn: only the rows of both
            // change, so the count changes by theirs (the same count as the whole plane's)
            let leg = LegCover::new(p, q, scene.r, scene.coverable.height());
            let rows = stake.iter().fold((leg.y0, leg.y1), |(a, b), (_, y)| (a.min(y), b.max(y)));
            let before = covered_rows(scene, &bufs.cover, rows);
            for (x, y) in stake.iter() {
                bufs.cover.row_mut(y)[x / 64] &= !(1u64 << (x % 64));
            }
            rasterize_leg(&mut bufs.cover, p, q, scene.r);
            covered = covered - before + covered_rows(scene, &bufs.cover, rows);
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
        }
        if cuts == 0 && pass >= PRUNE_RATIO_PASSES {
            break;
        }
    }
    built.waypoints = n;
    built
}

/// The pixels cutting `c` from `p`-`c`-`q` puts at stake into `stake`: coverable pixels the
/// legs `p`-`c` and `c`-`q` cover and `p`-`q` does not. `false` if there are more than
/// [`PRUNE_STAKE_PX`].
fn at_stake(scene: &Scene, p: Point, c: Point, q: Point, stake: &mut Stake) -> bool {
    stake.len = 0;
    let h = scene.coverable.height();
    let w = scene.coverable.width() as i32;
    let new = LegCover::new(p, q, scene.r, h);
    let first = LegCover::new(p, c, scene.r, h);
    for (leg, second) in [(first, false), (LegCover::new(c, q, scene.r, h), true)] {
        for y in leg.y0..=leg.y1 {
            let Some((x0, x1)) = leg.row_span(y) else { continue };
            let row = |wi: usize| scene.coverable.word(y, wi);
            let new_span = if y >= new.y0 && y <= new.y1 { new.row_span(y) } else { None };
            let first_span =
                if second && y >= first.y0 && y <= first.y1 { first.row_span(y) } else { None };
            let (x0, x1) = (x0.max(0), x1.min(w - 1));
            if x0 > x1 {
                continue;
            }
            // a word at a time: the coverable pixels of the leg's span, less those listed with
            // the first leg or still covered by the new one
            for wi in x0 as usize / 64..=x1 as usize / 64 {
                let mut bits = span_bits(Some((x0, x1)), wi)
                    & !span_bits(first_span, wi)
                    & !span_bits(new_span, wi)
                    & row(wi);
                while bits != 0 {
                    let x = wi * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if !stake.push(x, y) {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// The bits of word `wi` of a row (pixels `64 wi..64 wi + 64`) inside `span` (`a..=b`; none
/// for `None`).
fn span_bits(span: Option<(i32, i32)>, wi: usize) -> u64 {
    let Some((a, b)) = span else { return 0 };
    let lo = (wi * 64) as i32;
    let (a, b) = (a.max(lo), b.min(lo + 63));
    if a > b {
        return 0;
    }
    let ones = match (b - a + 1) as u32 {
        64 => u64::MAX,
        n => (1u64 << n) - 1,
    };
    ones << (a - lo) as u32
}

/// `true` if the path `path` without its waypoint `k` still covers `need` pixels (of `covered`
/// now) and, with `ratio` > 0, the cut saves at least `ratio` px of length per pixel it gives up:
/// of the pixels at stake, those no other leg covers are lost, less those the new leg adds.
/// Leaves only the lost pixels in `stake`.
fn keeps_goal(
    scene: &Scene,
    cover: &BitPlaneMut,
    path: &[Waypoint],
    k: usize,
    stake: &mut Stake,
    (covered, need): (u64, f64),
    ratio: f32,
) -> bool {
    let (p, q) = (path[k - 1].p, path[k + 1].p);
    // what the new leg adds, counted only when the loss needs it
    let gain = || new_cover(scene, cover, p, q);
    if stake.len == 0 {
        return (covered as f64) >= need || ((covered + gain()) as f64) >= need;
    }
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (usize::MAX, 0, usize::MAX, 0);
    for (x, y) in stake.iter() {
        (x_lo, x_hi, y_lo, y_hi) = (x_lo.min(x), x_hi.max(x), y_lo.min(y), y_hi.max(y));
    }
    let r = scene.r + 1.0;
    let (bx0, bx1) = (x_lo as f32 - r, x_hi as f32 + 1.0 + r);
    let (by0, by1) = (y_lo as f32 - r, y_hi as f32 + 1.0 + r);
    let h = scene.coverable.height();
    let mut prev = path[0].p;
    for (i, wp) in path.iter().enumerate() {
        // the legs into and out of waypoint k are the ones cut (leg i ends at waypoint i)
        let (a, b) = (prev, wp.p);
        prev = b;
        if i == k || i == k + 1 {
            continue;
        }
        if a.x.max(b.x) < bx0 || a.x.min(b.x) > bx1 || a.y.max(b.y) < by0 || a.y.min(b.y) > by1 {
            continue;
        }
        let leg = LegCover::new(a, b, scene.r, h);
        // the pixels at stake come row by row: each row's span is cut once
        let mut row = (usize::MAX, None);
        stake.retain_uncovered(|x, y| {
            if row.0 != y {
                row = (y, if y >= leg.y0 && y <= leg.y1 { leg.row_span(y) } else { None });
            }
            row.1.is_some_and(|(x0, x1)| x0 <= x as i32 && x as i32 <= x1)
        });
        if stake.len == 0 {
            break;
        }
    }
    let left = covered - stake.len as u64;
    if ratio > 0.0 {
        let saving = path[k - 1].p.dist(path[k].p) + path[k].p.dist(q) - p.dist(q);
        // what the new leg adds can only help: counted only where the cut needs it
        if saving >= ratio * stake.len as f32 && (left as f64) >= need {
            return true;
        }
        let gain = gain();
        let lost = (stake.len as u64).saturating_sub(gain);
        return (lost == 0 || saving >= ratio * lost as f32) && ((left + gain) as f64) >= need;
    }
    (left as f64) >= need || ((left + gain()) as f64) >= need
}

/// Coverable pixels `cover` holds in the rows `rows.0..=rows.1` (of the plane).
fn covered_rows(scene: &Scene, cover: &BitPlaneMut, rows: (usize, usize)) -> u64 {
    let view = cover.view();
    let last = rows.1.min(scene.coverable.height() - 1);
    let row = |y: usize| {
        let free = move |wi| scene.coverable.word(y, wi);
        view.row(y).iter().enumerate().map(move |(wi, c)| u64::from((free(wi) & c).count_ones()))
    };
    (rows.0..=last).flat_map(row).sum()
}

/// Coverable pixels the leg `p`-`q` covers that `cover` does not hold yet (as
/// [`rasterize_leg`] would draw them).
fn new_cover(scene: &Scene, cover: &BitPlaneMut, p: Point, q: Point) -> u64 {
    let leg = LegCover::new(p, q, scene.r, scene.coverable.height());
    let w = scene.coverable.width();
    let view = cover.view();
    let mut n = 0u64;
    for y in leg.y0..=leg.y1 {
        let Some((x0, x1)) = leg.row_span(y) else { continue };
        let free = |wi| scene.coverable.word(y, wi);
        n += u64::from(count_row_span(free, view.row(y), w, x0, x1));
    }
    n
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

    /// Step A of an 80 x 48 room (the map's outside is the wall) with the robot of 17 px, and
    /// the prune of `path` in it, the coverable set `cov_w` (a plane's words), the goal
    /// `goal_pct`. Returns the pruned path's figures, the path, its count of covered coverable
    /// pixels and the count of coverable ones.
    fn prune_in_room(
        mut path: std::vec::Vec<Waypoint>,
        cov_w: &[u64],
        goal_pct: f32,
    ) -> (Built, std::vec::Vec<Waypoint>, u64, u64) {
        let (w, h, r) = (ROOM.0, ROOM.1, 8.5f32);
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
        let coverable = BitPlane::new(w, h, cov_w).unwrap();
        let coverable_px = covered_free(&coverable, &coverable);
        let scene = Scene {
            coverable: coverable.into(),
            coverable_px,
            region: region.into(),
            space,
            ext,
            border: &[],
            r,
            b: 2.0 * r,
            start: path[0].p,
            goal_pct,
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
            order_nominal: 64,
            order_room: 64,
            shortfall: Shortfall::default(),
            hugs: crate::completion::hug_memo::HugMemo::Off,
            lanes_kept: crate::lane_memo::LaneMemo::new(&mut []),
        };
        let length = path_length(&path);
        let built = Built { waypoints: path.len(), length, ..Built::default() };
        let built = prune(&scene, &mut bufs, built, &mut path);
        // the plane holds the pruned path's coverage, as drawn from scratch
        let kept = covered_free(&scene.coverable, &bufs.cover.view());
        bufs.cover.clear();
        rasterize_path(&mut bufs.cover, path[..built.waypoints].iter().map(|w| w.p), r);
        assert_eq!(kept, covered_free(&scene.coverable, &bufs.cover.view()));
        assert!((built.length - path_length(&path[..built.waypoints])).abs() < 1e-3);
        (built, path, kept, coverable_px)
    }

    /// The room of [`prune_in_room`], px.
    const ROOM: (usize, usize) = (80, 48);

    fn path_length(path: &[Waypoint]) -> f32 {
        path.windows(2).map(|p| p[0].p.dist(p[1].p)).sum()
    }

    fn wp(x: f32, y: f32, leg: LegKind) -> Waypoint {
        Waypoint { p: Point::new(x, y), leg }
    }

    /// The words of a plane of the room holding what `path` covers.
    fn cover_of(path: &[Waypoint]) -> std::vec::Vec<u64> {
        let mut words = vec![0u64; plane_words(ROOM.0, ROOM.1)];
        let mut plane = BitPlaneMut::new(ROOM.0, ROOM.1, &mut words).unwrap();
        rasterize_path(&mut plane, path.iter().map(|w| w.p), 8.5);
        words
    }

    /// A lane along the room's middle and a detour off it to `(40, 30)` on the way back: the
    /// detour is cut exactly when the coverable set does not need the pixels only it covers.
    fn pruned(coverable_is_lane_only: bool) -> (Built, std::vec::Vec<Waypoint>, u64, u64) {
        let path = vec![
            wp(12.0, 20.0, LegKind::Auxiliary),
            wp(68.0, 20.0, LegKind::Main),
            wp(40.0, 30.0, LegKind::Auxiliary),
            wp(12.0, 20.0, LegKind::Auxiliary),
        ];
        // the coverable set: what the lane covers, or what the whole path covers
        let reach = if coverable_is_lane_only { 2 } else { path.len() };
        let cov_w = cover_of(&path[..reach]);
        prune_in_room(path, &cov_w, 100.0)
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

    /// Two detours on the way back, each the only leg over four coverable pixels (at its tip),
    /// and a goal that lets four go: the first, a bump to `(56, 25)`, saves 2 px if cut, the
    /// later one, a spike to `(30, 38)`, far more. In path order alone the bump would spend the
    /// budget; the ordered passes cut the spike (more length per pixel given up) and keep
    /// the bump.
    #[test]
    fn the_cut_saving_more_per_pixel_goes_first() {
        let path = vec![
            wp(12.0, 20.0, LegKind::Auxiliary),
            wp(68.0, 20.0, LegKind::Main),
            wp(56.0, 25.0, LegKind::Auxiliary),
            wp(44.0, 20.0, LegKind::Auxiliary),
            wp(30.0, 38.0, LegKind::Auxiliary),
            wp(16.0, 20.0, LegKind::Auxiliary),
        ];
        let (bump, spike) = (2, 4);
        let words = plane_words(ROOM.0, ROOM.1);
        // the pixels only the detour to waypoint k covers (the path without it does not)
        let only = |k: usize| {
            let mut without = path.clone();
            without.remove(k);
            let (all, rest) = (cover_of(&path), cover_of(&without));
            (0..words).map(|i| all[i] & !rest[i]).collect::<std::vec::Vec<u64>>()
        };
        // the last four of them in scan order: those at the tip
        let tip = |k: usize| {
            let mut bits = only(k);
            let mut left = 4;
            for word in bits.iter_mut().rev() {
                let mut keep = 0u64;
                while *word != 0 && left > 0 {
                    let top = 63 - word.leading_zeros();
                    keep |= 1u64 << top;
                    *word &= !(1u64 << top);
                    left -= 1;
                }
                *word = keep;
            }
            assert_eq!(left, 0, "the detour to {k} covers four pixels of its own");
            bits
        };
        let lane = cover_of(&path[..2]);
        let (tb, ts) = (tip(bump), tip(spike));
        assert!((0..words).all(|i| tb[i] & ts[i] == 0 && lane[i] & (tb[i] | ts[i]) == 0));
        let cov_w: std::vec::Vec<u64> = (0..words).map(|i| lane[i] | tb[i] | ts[i]).collect();
        let coverable = BitPlane::new(ROOM.0, ROOM.1, &cov_w).unwrap();
        let px = covered_free(&coverable, &coverable) as f32;
        // the goal lets four pixels go (half a pixel below, against the rounding of the goal)
        let goal = 100.0 * (px - 4.5) / px;
        let full = path_length(&path);
        let (built, out, covered, coverable_px) = prune_in_room(path.clone(), &cov_w, goal);
        let out = &out[..built.waypoints];
        assert!(out.iter().any(|w| w.p == path[bump].p), "the bump is kept: {out:?}");
        assert!(out.iter().all(|w| w.p != path[spike].p), "the spike is cut: {out:?}");
        assert_eq!(covered, coverable_px - 4);
        // the spike's own saving, at least (the bump alone would save 2 px)
        let spike_saving =
            path[3].p.dist(path[4].p) + path[4].p.dist(path[5].p) - path[3].p.dist(path[5].p);
        assert!(built.length <= full - spike_saving + 1e-3, "{} of {full}", built.length);
    }
}
