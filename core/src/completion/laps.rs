//! Border laps (issue 22): one lap along the region's c-space edge and one around each of its
//! holes, the peer's move. Lanes one width apart that run into a wall leave the band along it
//! uncovered, and its first pixel rows are covered only from within a pixel of the edge: point
//! targets reach them one detour at a time, a lap sweeps the whole band in one pass. The lap is
//! the chain of the region's boundary pieces ([`crate::completion::boundary`], traced once per
//! plan), each already body-clear; the lanes of a lapped build end inside the band the lap
//! sweeps ([`crate::build::LaneEnds::InsideLaps`]), and completion adds only what lap and lanes
//! both miss.

use crate::build::{Buffers, Scene, LAP_INSET_WIDTHS};
use crate::completion::coverage::rasterize_path;
use crate::completion::hug_memo::{
    hug_code, memo_get, memo_put, HugCode, HugMemo, HUG_CODE_SCALE, HUG_UNREACHABLE,
};
use crate::error::{Buffer, CapacityError};
use crate::geometry::{dist2_point_segment, Point};
use crate::grid::cspace::{Clearance, Space};
use crate::tour::{Item, Visit};

/// How far a lap piece may be moved outwards onto the exact clearance boundary, px: a boundary
/// piece is a chord of border pixel centres within a pixel of them
/// ([`crate::completion::boundary`]), so it lies up to about a pixel and a half inside the
/// boundary.
pub(super) const HUG_MAX_PX: f32 = 2.0;
/// Halvings of the outward move's interval: [`HUG_MAX_PX`] / 2^10, 0.002 px.
pub(super) const HUG_STEPS: u32 = 10;
/// How far off a piece's midpoint the region is probed for its outside, px.
const OUTSIDE_PROBE_PX: f32 = 1.5;

/// `piece` moved sideways towards the outside of the region as far as it stays clear (to
/// within [`HUG_MAX_PX`] / 2^[`HUG_STEPS`] of the exact clearance boundary): a lap on the
/// boundary itself covers the wall's pixels that a chord of pixel centres misses by a sliver
/// each (the teeth of a staircase wall). Its ends stay on region pixels, in sight of their
/// centres (where the router reaches them). Unchanged where the outside is not clear-cut (both
/// or neither side of the piece in the region); `None` where even the piece itself has an end
/// the router cannot reach (a stretch cut from a chord of pixel centres may end off the
/// region's pixels).
///
/// `known`: the [`HugCode`] an earlier hug of the same stretch returned ([`HugMemo`]): its
/// clearance tests (the piece's fit and the bisection, nearly all of the work) are not made
/// again, the rest is, the same as the first time. Returns the hugged piece and its code
/// (`None` where the move found has no code, which cannot happen: see [`HugCode`]).
fn hug(space: &Space, piece: Item, known: Option<HugCode>) -> (Option<Item>, Option<HugCode>) {
    let d = piece.b.sub(piece.a);
    let len = d.norm();
    if len < 1e-3 {
        return (None, Some(HUG_UNREACHABLE));
    }
    let n = Point::new(-d.y / len, d.x / len);
    let mid = piece.a.lerp(piece.b, 0.5);
    let inside = |p: Point| {
        let (x, y) = p.pixel();
        space.region.get(x, y)
    };
    // an end the router can reach: on a region pixel, in sight of its centre
    let on_region = |p: Point| {
        let (x, y) = p.pixel();
        space.region.get(x, y)
    };
    let in_sight = |p: Point| {
        let (x, y) = p.pixel();
        space.segment_clear(p, Point::pixel_centre(x as usize, y as usize))
    };
    // (the cheapest tests first, then the piece's own: past the boundary it fails, and the
    // ends' sight lines need not be tested)
    let fits = |o: Point| {
        let (a, b) = (piece.a.add(o), piece.b.add(o));
        on_region(a) && on_region(b) && space.segment_clear(a, b) && in_sight(a) && in_sight(b)
    };
    let fit = match known {
        Some(code) => code != HUG_UNREACHABLE,
        None => fits(Point::new(0.0, 0.0)),
    };
    if !fit {
        return (None, Some(HUG_UNREACHABLE));
    }
    let probe = n.scale(OUTSIDE_PROBE_PX);
    let out = match (inside(mid.add(probe)), inside(mid.sub(probe))) {
        (false, true) => n,
        (true, false) => n.scale(-1.0),
        _ => return (Some(piece), Some(0)),
    };
    let lo = match known {
        Some(code) => f32::from(code) / HUG_CODE_SCALE,
        None => {
            let (mut lo, mut hi) = (0.0f32, HUG_MAX_PX);
            for _ in 0..HUG_STEPS {
                let t = 0.5 * (lo + hi);
                if fits(out.scale(t)) {
                    lo = t;
                } else {
                    hi = t;
                }
            }
            lo
        }
    };
    let o = out.scale(lo);
    (Some(Item { a: piece.a.add(o), b: piece.b.add(o), ..piece }), hug_code(lo))
}

/// Longest stretch of a boundary piece moved outwards as one, px: the exact clearance
/// boundary along a staircase wall dips about a pixel into every step (the robot reaches
/// deeper into a step a few pixels long than at its corners), and a lap following the dips
/// covers the wall's pixels there, each of which would otherwise be a point target.
const LAP_SUB_PX: f32 = 3.0;
/// Most distance of a vertex of the hugged stretches from the lap piece they are merged into,
/// px (along straight walls the stretches line up and become one piece again).
const LAP_MERGE_PX: f32 = 0.1;
/// Most stretches merged into one lap piece (the vertices checked against its chord).
const LAP_MERGE_MAX: usize = 16;

/// Grows lap pieces from hugged stretches: consecutive stretches whose vertices are within
/// [`LAP_MERGE_PX`] of one clear chord become one piece.
struct LapMerger {
    /// The piece being grown: its start, and the vertices after it (its end last).
    start: Option<Point>,
    verts: heapless::Vec<Point, LAP_MERGE_MAX>,
}

impl LapMerger {
    /// Adds the stretch `a`-`b`; returns a finished piece when the stretch does not extend the
    /// one being grown.
    fn push(&mut self, space: &Space, a: Point, b: Point) -> Option<Item> {
        if let (Some(s), Some(&e)) = (self.start, self.verts.last()) {
            let joined = e.dist(a) <= LAP_MERGE_PX;
            let straight = joined
                && !self.verts.is_full()
                && self
                    .verts
                    .iter()
                    .all(|&v| dist2_point_segment(v, s, b) <= LAP_MERGE_PX * LAP_MERGE_PX)
                && dist2_point_segment(a, s, b) <= LAP_MERGE_PX * LAP_MERGE_PX
                && space.segment_clear(s, b);
            if straight {
                let _ = self.verts.push(b);
                return None;
            }
        }
        let done = self.finish();
        self.start = Some(a);
        let _ = self.verts.push(b);
        done
    }

    fn finish(&mut self) -> Option<Item> {
        let piece = match (self.start, self.verts.last()) {
            (Some(s), Some(&e)) => Some(Item::wall(s, e)),
            _ => None,
        };
        self.start = None;
        self.verts.clear();
        piece
    }
}

/// Appends the border laps to `bufs.segs` after the first `n`: every boundary piece of `scene`
/// in the traced order (each starts where the one before ended, so the order chains them), cut
/// into stretches of at most [`LAP_SUB_PX`] each moved outwards onto the clearance boundary
/// ([`hug`]) and merged again where they line up. Draws what they cover into `bufs.cover` and
/// returns the new end. Pieces that do not fit are noted in the shortfall (completion then
/// covers their band as it would without laps).
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn add_laps(scene: &Scene, bufs: &mut Buffers, n: usize, set: LapSet) -> usize {
    // the fine laps when they fit the items' room, else the pieces as cut (a build whose
    // completion then runs short of room misses the goal and loses to the other variants)
    let room = bufs.segs.len().saturating_sub(n);
    // how many pieces the fine laps of `set` need depends on the region alone: with the memo,
    // counted once in full and kept (a later build whose room is short goes to the pieces as
    // cut at once); without, the fine laps are given up as soon as they need more than the
    // room (only that is used of them then)
    let fine = match bufs.hugs {
        HugMemo::On(needs) if needs.of(set).is_some_and(|p| p > room) => None,
        HugMemo::On(_) => Some(lap_pieces(scene, bufs, n, LAP_SUB_PX, set, None)),
        HugMemo::Off => Some(lap_pieces(scene, bufs, n, LAP_SUB_PX, set, Some(n + room))),
    };
    if let (Some((_, needed)), HugMemo::On(needs)) = (fine, &mut bufs.hugs) {
        needs.keep(set, needed - n);
    }
    let (k, needed) = match fine {
        Some((_, needed)) if needed - n > room => {
            lap_pieces(scene, bufs, n, f32::INFINITY, set, None)
        }
        Some(fine) => fine,
        None => lap_pieces(scene, bufs, n, f32::INFINITY, set, None),
    };
    if needed > k {
        let cap = bufs.segs.len();
        bufs.shortfall.note(CapacityError { buffer: Buffer::Items, needed, capacity: cap });
    }
    for piece in &bufs.segs[n..k] {
        rasterize_path(&mut bufs.cover, [piece.a, piece.b].into_iter(), scene.r);
    }
    k
}

/// The laps of [`add_laps`] with stretches of at most `sub` px into `bufs.segs[n..]` (as many
/// as fit): returns the new end and how many items the laps need, or, once they need more
/// than `give_up` (an end of the items), stops there and returns that need so far.
fn lap_pieces(
    scene: &Scene,
    bufs: &mut Buffers,
    n: usize,
    sub: f32,
    set: LapSet,
    give_up: Option<usize>,
) -> (usize, usize) {
    let (mut k, mut needed) = (n, n);
    let mut merger = LapMerger { start: None, verts: heapless::Vec::new() };
    let put = |piece: Item, k: &mut usize, needed: &mut usize, bufs: &mut Buffers| {
        *needed += 1;
        if let Some(slot) = bufs.segs.get_mut(*k) {
            *slot = piece;
            *k += 1;
        }
    };
    // the fine stretches are kept in the memo, numbered over every contour (lapped or not)
    let memo = bufs.hugs != HugMemo::Off && sub == LAP_SUB_PX;
    let mut index = 0usize;
    for contour in contours(scene.border) {
        let lapped = set.laps(contour);
        for piece in contour {
            let parts = libm::ceilf(piece.length() / sub).max(1.0) as u32;
            if !lapped {
                index += parts as usize;
                continue;
            }
            for i in 0..parts {
                let (t0, t1) = (i as f32 / parts as f32, (i + 1) as f32 / parts as f32);
                let sub = Item::wall(piece.a.lerp(piece.b, t0), piece.a.lerp(piece.b, t1));
                let known = if memo { memo_get(bufs.saved, index) } else { None };
                let (hugged, code) = hug(&scene.space, sub, known);
                if let (true, None, Some(code)) = (memo, known, code) {
                    memo_put(bufs.saved, index, code);
                }
                index += 1;
                let done = match hugged {
                    Some(h) => merger.push(&scene.space, h.a, h.b),
                    None => merger.finish(),
                };
                if let Some(done) = done {
                    put(done, &mut k, &mut needed, bufs);
                    if give_up.is_some_and(|end| needed > end) {
                        return (k, needed);
                    }
                }
            }
        }
    }
    if let Some(done) = merger.finish() {
        put(done, &mut k, &mut needed, bufs);
    }
    (k, needed)
}

/// Consecutive boundary pieces whose ends are at most this far apart, px, belong to one lap
/// (the piece builder starts a piece where the last ended, moved sideways by a fraction of a
/// pixel at most; a new contour starts anywhere).
const LAP_JOIN_PX: f32 = 2.0;

/// Which contours of the region a build laps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LapSet {
    /// The outer contour and every island ([`crate::build::Completion::Laps`]).
    All,
    /// The outer contour alone ([`crate::build::Completion::OuterLaps`]; with it, the
    /// stretches of a contour that came out open, which are not known to be islands).
    Outer,
}

impl LapSet {
    /// `true` if the set laps `contour` (one of [`contours`]).
    fn laps(self, contour: &[Item]) -> bool {
        self == LapSet::All || !is_island(contour)
    }
}

/// The region's boundary pieces split into contours (runs of pieces each starting within
/// [`LAP_JOIN_PX`] of where the one before ended), in the traced order.
fn contours(border: &[Item]) -> impl Iterator<Item = &[Item]> {
    let mut rest = border;
    core::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let mut last = 0;
        while last + 1 < rest.len() && rest[last].b.dist(rest[last + 1].a) <= LAP_JOIN_PX {
            last += 1;
        }
        let (contour, tail) = rest.split_at(last + 1);
        rest = tail;
        Some(contour)
    })
}

/// `true` if `contour` is closed and goes round an island of the region (a hole of its
/// c-space). The tracing ([`crate::completion::boundary`]) keeps the outside of the region on
/// its left: clockwise on the image (y down) round the outer contour, a positive shoelace area
/// there, and anticlockwise round a hole, a negative one (a second trace of a stretch of the
/// outer contour goes the outer contour's way).
pub(crate) fn is_island(contour: &[Item]) -> bool {
    let (Some(first), Some(last)) = (contour.first(), contour.last()) else {
        return false;
    };
    if contour.len() < 2 || last.b.dist(first.a) > LAP_JOIN_PX {
        return false;
    }
    // the pieces and the joins between them (each join within LAP_JOIN_PX), from the first
    // point (small products: the sign of a small island's area stays exact in f32)
    let o = first.a;
    let cross = |p: Point, q: Point| (p.x - o.x) * (q.y - o.y) - (q.x - o.x) * (p.y - o.y);
    let mut twice_area = 0.0f32;
    for (k, piece) in contour.iter().enumerate() {
        let next = contour[(k + 1) % contour.len()].a;
        twice_area += cross(piece.a, piece.b) + cross(piece.b, next);
    }
    twice_area < 0.0
}

/// Clips the lanes `segs[..n]` (cut to the c-space edge) where they meet a contour that `set`
/// laps: each end whose nearest boundary piece is on such a contour is moved along the lane to
/// the first point [`LAP_INSET_WIDTHS`] widths further from the obstacles than the exact
/// clearance, as [`crate::build::LaneEnds::InsideLaps`] cuts every lane; the ends at the
/// other contours stay on the edge. A lane with no such point (one along the lapped wall,
/// within the lap's band) is dropped. Keeps the lanes in order; returns their new number.
/// Every lane kept is a stretch of a body-clear lane. (The inset from the lapped pieces alone,
/// which keeps the lanes that end between a wall and a post, made 02_003, 03_002 and furn_09
/// 27-55 px longer and 03_001 44 px shorter.)
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn clip_lanes_at_laps(scene: &Scene, segs: &mut [Item], n: usize, set: LapSet) -> usize {
    // clear of the obstacles by the inset more than the clearance, as the lanes of a build
    // lapped all round are cut: near a wall with posts in front of it that may be nowhere
    // along the lane (the lane is dropped, its pixels left to completion)
    let grown = scene.space.clearance + LAP_INSET_WIDTHS * scene.b;
    let clear = |p: Point| scene.space.obstacles.point_clear(p, grown);
    let lapped = |e: Point| {
        let mut best = (f32::MAX, false);
        for c in contours(scene.border) {
            let d = c.iter().map(|p| dist2_point_segment(e, p.a, p.b)).fold(f32::MAX, f32::min);
            if d < best.0 {
                best = (d, set.laps(c));
            }
        }
        best.1
    };
    let mut k = 0;
    for i in 0..n {
        let lane = segs[i];
        let len = lane.a.dist(lane.b);
        let kept = if len > 0.0 {
            let u = lane.b.sub(lane.a).scale(1.0 / len);
            let t0 = if lapped(lane.a) { first_clear(&clear, lane.a, u, len) } else { Some(0.0) };
            let back = u.scale(-1.0);
            let t1 =
                if lapped(lane.b) { first_clear(&clear, lane.b, back, len) } else { Some(0.0) };
            match (t0, t1) {
                (Some(t0), Some(t1)) if t0 < len - t1 => {
                    // an end not moved stays as cut (bit for bit: on the clearance boundary)
                    let a = if t0 > 0.0 { lane.a.add(u.scale(t0)) } else { lane.a };
                    let b = if t1 > 0.0 { lane.b.add(back.scale(t1)) } else { lane.b };
                    // a stretch of a clear lane, to within rounding: checked all the same
                    Some(if scene.space.segment_clear(a, b) { Item { a, b, ..lane } } else { lane })
                }
                _ => None,
            }
        } else {
            Some(lane)
        };
        if let Some(lane) = kept {
            segs[k] = lane;
            k += 1;
        }
    }
    k
}

/// Step along a lane, px, in the search for the first point clear at the grown clearance
/// (then refined by [`CLIP_STEPS`] halvings: 1 / 2^10 px).
const CLIP_STEP_PX: f32 = 1.0;
/// Halvings of the last step of that search.
const CLIP_STEPS: u32 = 10;

/// The least distance `t` from `e` along the unit direction `u` (at most `len`) at which
/// `clear` holds, to within [`CLIP_STEP_PX`] / 2^[`CLIP_STEPS`] (the point found is clear);
/// `None` if no point of the lane is.
fn first_clear(clear: &impl Fn(Point) -> bool, e: Point, u: Point, len: f32) -> Option<f32> {
    let at = |t: f32| e.add(u.scale(t));
    let mut lo = 0.0f32;
    let mut hi = None;
    let mut t = 0.0f32;
    while t <= len {
        if clear(at(t)) {
            hi = Some(t);
            break;
        }
        lo = t;
        t += CLIP_STEP_PX;
    }
    let mut hi = match hi {
        Some(h) => h,
        None if clear(at(len)) => len,
        None => return None,
    };
    if hi == 0.0 {
        return Some(0.0);
    }
    for _ in 0..CLIP_STEPS {
        let m = 0.5 * (lo + hi);
        if clear(at(m)) {
            hi = m;
        } else {
            lo = m;
        }
    }
    Some(hi)
}

/// `true` if the region of `scene` has an island to lap.
pub(crate) fn has_islands(scene: &Scene) -> bool {
    contours(scene.border).any(is_island)
}

/// Inserts the laps `bufs.segs[n_old..n]` into the order `bufs.visits[..n_old]`, each lap as a
/// whole: the chain of its pieces, entered at the piece and in the direction that make the
/// cheapest insertion (Euclidean estimate of the links it replaces and adds). A closed lap
/// (its last piece ends where its first begins) may be entered at any piece and is left where
/// it was entered; an open one (a piece of its contour was not clear) only at its ends.
/// Inserted one at a time, the laps' pieces would scatter between the lanes they pass.
pub(crate) fn insert_laps(scene: &Scene, bufs: &mut Buffers, n_old: usize, n: usize) {
    let mut first = n_old;
    let mut len = n_old;
    while first < n {
        let segs = &bufs.segs[..n];
        let mut last = first;
        while last + 1 < n && segs[last].b.dist(segs[last + 1].a) <= LAP_JOIN_PX {
            last += 1;
        }
        let lap = &segs[first..=last];
        let closed = lap.len() > 1 && lap[lap.len() - 1].b.dist(lap[0].a) <= LAP_JOIN_PX;
        let m = lap.len();
        // the link of the lap broken where it is entered at piece j: the one into j
        let broken = |j: usize| if j == 0 { 0.0 } else { lap[j - 1].b.dist(lap[j].a) };
        let wrap = if closed { lap[m - 1].b.dist(lap[0].a) } else { 0.0 };
        let visits = &mut bufs.visits[..n];
        let ends = |v: Visit| segs[v.segment as usize].ends(v);
        // (added cost, position, entry piece, reversed)
        let mut best = (f32::MAX, len, 0usize, false);
        let mut prev_exit = scene.start;
        #[allow(clippy::needless_range_loop)] // i == len is the append position
        for i in 0..=len {
            let next_entry = if i < len { Some(ends(visits[i]).0) } else { None };
            let base = next_entry.map_or(0.0, |q| prev_exit.dist(q));
            let entries = if closed { m } else { 1 };
            for j in 0..entries {
                // forward from piece j round to j - 1, or backward from j - 1 round to j
                let jl = if j == 0 { m - 1 } else { j - 1 };
                let saved = if j == 0 { wrap } else { broken(j) } - wrap;
                for (rev, entry, exit) in
                    [(false, lap[j].a, lap[jl].b), (true, lap[jl].b, lap[j].a)]
                {
                    let add = prev_exit.dist(entry) + next_entry.map_or(0.0, |q| exit.dist(q))
                        - base
                        - saved;
                    if add < best.0 {
                        best = (add, i, j, rev);
                    }
                }
            }
            if i < len {
                prev_exit = ends(visits[i]).1;
            }
        }
        let (_, pos, j, rev) = best;
        visits.copy_within(pos..len, pos + m);
        for k in 0..m {
            // forward: pieces j, j+1, .., j-1; backward: j-1, j-2, .., j, each reversed
            let piece = if rev { (j + 2 * m - 1 - k) % m } else { (j + k) % m };
            visits[pos + k] = Visit::new((first + piece) as u32, rev);
        }
        len += m;
        first = last + 1;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::completion::boundary::{boundary_pieces, PIECE_POINTS};
    use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
    use crate::grid::cspace::{build_cspace, testing::Storage};
    use std::vec;

    #[test]
    fn hugged_pieces_lie_on_the_clearance_boundary() {
        // a 60 x 40 room (the map's outside is the wall) and a robot of radius 8.3: the region's
        // border pixel centres are at 8.5 px from the walls, the clearance boundary at 8.3
        let (w, h, r) = (60usize, 40usize, 8.3f32);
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
        let mut vis_w = vec![0u64; plane_words(w, h)];
        let mut visited = BitPlaneMut::new(w, h, &mut vis_w).unwrap();
        let mut pieces = vec![Item::default(); 64];
        let mut points = [Point::default(); PIECE_POINTS];
        let (n, _) = boundary_pieces(&region, &space, &mut visited, 34.0, &mut pieces, &mut points);
        assert!(n >= 4, "{n} pieces");
        let mut moved = 0;
        for p in &pieces[..n] {
            let (hugged, code) = hug(&space, *p, None);
            // a hug that found a piece always has a code here (else the check below would
            // hug again from scratch and prove nothing)
            let code = Some(code.expect("every hug of this map has a code"));
            let hugged = hugged.expect("a piece of pixel centres is reachable");
            // found again from its code, the same piece bit for bit
            let again = hug(&space, *p, code).0.expect("the same piece");
            let bits = |q: Item| [q.a.x, q.a.y, q.b.x, q.b.y].map(f32::to_bits);
            assert_eq!(bits(again), bits(hugged));
            assert!(space.segment_clear(hugged.a, hugged.b), "{hugged:?}");
            let c = space.obstacles.segment_clearance(hugged.a, hugged.b, 2.0 * r);
            // on the boundary to within the bisection's step (and the clearance's rounding)
            assert!(c >= r && c <= r + HUG_MAX_PX / (1u32 << HUG_STEPS) as f32 + 1e-3, "{c}");
            if hugged.a.dist(p.a) > 0.1 {
                moved += 1;
            }
        }
        // the pieces along the walls moved out by the 0.2 px between pixel centres and boundary
        assert!(moved >= 4, "{moved} of {n} moved");
    }

    #[test]
    fn the_outer_contour_is_no_island_and_a_hole_is() {
        // a 100 x 70 region with a 12 x 10 hole in it and a notch in its outer contour
        let (w, h) = (120usize, 90usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for y in 10..80 {
            for x in 10..110 {
                let hole = (50..62).contains(&x) && (30..40).contains(&y);
                let notch = (70..80).contains(&x) && y < 20;
                p.set(x, y, !hole && !notch);
            }
        }
        let mut vw = vec![0u64; plane_words(w, h)];
        let mut visited = BitPlaneMut::new(w, h, &mut vw).unwrap();
        let mut out = vec![Item::default(); 256];
        let mut points = [Point::default(); PIECE_POINTS];
        let region = p.view();
        let (n, _) = boundary_pieces(&region, &region, &mut visited, 40.0, &mut out, &mut points);
        let found: std::vec::Vec<(usize, bool)> =
            contours(&out[..n]).map(|c| (c.len(), is_island(c))).collect();
        // the outer contour first (traced from the top), then the hole
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(!found[0].1 && found[1].1, "{found:?}");
        // an open stretch (half of the hole's contour) is no island
        let hole = contours(&out[..n]).nth(1).unwrap();
        assert!(hole.len() >= 4 && !is_island(&hole[..hole.len() / 2]), "{hole:?}");
    }
}
