//! Auxiliary segments routed around obstacles (paper, section 2.2).
//!
//! [`Router::route`] finds a short collision-free polyline between two points of the
//! configuration space: every leg of the result is clear (all pixels it touches are free, or
//! [`Clearance::segment_clear`] accepts it), so the route never crosses an obstacle.
//!
//! # Method
//! 1. Fast path: if the straight segment is clear, that is the route.
//! 2. Otherwise an A* search on a coarse grid of `s x s` pixel cells (4 px, coarser on very large
//!    maps: [`route_cell_size`]). A cell is usable when it holds a c-space pixel; its
//!    *representative* is the c-space pixel nearest to the cell centre (the cells of the two
//!    endpoints use the endpoints themselves). A move between 8-neighbouring cells is allowed when
//!    the straight segment between their representatives is clear at full resolution (free
//!    without a check when the cells, and for a diagonal move the 2 x 2 block, are all free), or,
//!    failing that, when a pixel path joins them inside the two cells (a breadth-first search in
//!    a window of at most [`LOCAL_SIDE`] x [`LOCAL_SIDE`] pixels); so corridors one pixel wide
//!    still route. Costs are the Euclidean lengths of those legs; the heuristic is the Euclidean
//!    distance to the goal (the octile distance would overestimate these Euclidean edge costs)
//!    weighted by [`HEURISTIC_WEIGHT`] = 1.1: at most 10 % above the optimum of that graph, in
//!    practice the same length after step 4, for half the expansions on long routes.
//! 3. If the coarse search fails, it is retried with halved cells (down to 1 px) as far as the
//!    caller's scratch allows ([`route_scratch_words_for_cell`]); otherwise the error stands.
//!    [`Router::route_toward_here`] (completion's spurs) then retries with 1 px cells in the
//!    largest window around the endpoints whose grid fits the scratch the first search uses,
//!    so gaps narrower than a coarse cell route without more memory (`window.rs`). An endpoint
//!    that is clear in a pixel that is not a c-space pixel is searched from a neighbouring
//!    c-space pixel's centre, the step to it clear.
//! 4. The cell path is shortened by line of sight (from each kept point, the farthest visible
//!    later point by exponential and binary search), then each bend is slid along its legs as far
//!    as the other leg stays clear, so the route hugs the corners.
//!
//! On the shipped maps (robot 17 px) routes come out about 5 % shorter than 8-connected
//! full-resolution Dijkstra paths (any-angle), never longer, and the lengths with 4 px cells
//! match those with 1 px cells to within 0.1 %.
//!
//! Clearance checks use an exact walk over the pixels a segment touches (fast; if they are all
//! free the segment stays in the c-space, so `segment_clear` holds too) and fall back to
//! `segment_clear` when the walk meets a blocked pixel.
//!
//! # Memory
//! The scratch (caller `u64` words, see [`route_scratch_words`]) holds one nibble per coarse cell
//! (closed flag and parent direction, or open/full/blocked marks), a 256-slot lossy table of the
//! best priority pushed per open cell (skips useless duplicate pushes), and a binary heap of
//! packed `u64` entries (`f32` priority bits | cell index | direction) with lazy deletion; when
//! the heap fills it is compacted (stale and duplicate entries dropped) and, if still nearly full,
//! the search stops with a [`RouteError::Capacity`] ([`Buffer::RouteSearch`]). After the search the heap words
//! hold the raw route. The scratch's last [`ROUTE_PATH_WORDS`] words are the router's own
//! [`RoutePath`] ([`Router::distance`], [`Router::route_here`]: 2 KiB no caller's stack frame
//! holds).
//!
//! # What it keeps
//! Given room for it ([`route_scratch_words`]; [`route_scratch_words_lean`] keeps nothing),
//! the router keeps, for the space it routes in ([`Clearance::cache_key`]), what each search
//! found of the links between neighbouring cells ([`Links`]: two bits per cell and direction, and each cell's representative)
//! and the routes it searched for ([`memo`]): a plan routes the same pairs and crosses the same
//! cells again and again. Neither changes a route (both keep exactly what would be found again);
//! they take 13 % of `auto`'s instructions off map 03_001 and 45 % off a furnished
//! 800 x 1000 plan (callgrind).
//!
//! Scratch: 640 x 640: 122.8 KiB (4 px cells; 25.9 KiB lean); 800 x 400: 97.4 KiB (21.8 KiB
//! lean); 4000 x 4000: 1006 KiB (8 px cells; 217.6 KiB lean); at least 12.8 KiB (the minimum
//! heap of 1024 entries). Stack: about 1.1 KiB (grid tables and the local search window).

use core::fmt;

mod grid;
mod memo;
mod path;
mod search;
#[cfg(test)]
pub(crate) mod tests;
mod window;

use crate::error::{Buffer, CapacityError};
use crate::geometry::Point;
use crate::grid::cspace::Clearance;

/// Maximum number of points of one route, both ends included.
pub const MAX_ROUTE_POINTS: usize = 256;

/// `u64` words of the scratch that hold a [`Router`]'s own [`RoutePath`] (the points of
/// [`Router::distance`] and [`Router::route_here`]), at the scratch's end.
pub const ROUTE_PATH_WORDS: usize = MAX_ROUTE_POINTS;

/// A routed polyline, both ends included, in caller memory (`MAX_ROUTE_POINTS` points: 2 KiB,
/// too much for a stack frame): a vector of at most `buf.len()` points over `buf`.
#[derive(Debug)]
pub struct RoutePath<'p> {
    buf: &'p mut [Point],
    len: usize,
}

impl<'p> RoutePath<'p> {
    /// An empty path over `buf` (its contents do not matter).
    pub fn new(buf: &'p mut [Point]) -> Self {
        RoutePath { buf, len: 0 }
    }

    /// Points it can hold.
    pub fn capacity(&self) -> usize {
        self.buf.len()
    }

    /// Empties it.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends `p`, or gives it back when full.
    pub fn push(&mut self, p: Point) -> Result<(), Point> {
        let slot = self.buf.get_mut(self.len).ok_or(p)?;
        *slot = p;
        self.len += 1;
        Ok(())
    }

    /// Removes point `i`, shifting the later ones down.
    pub fn remove(&mut self, i: usize) -> Point {
        let p = self[i];
        self.buf.copy_within(i + 1..self.len, i);
        self.len -= 1;
        p
    }

    /// Keeps the first `n` points.
    pub fn truncate(&mut self, n: usize) {
        self.len = self.len.min(n);
    }

    /// Its memory back.
    fn into_buf(self) -> &'p mut [Point] {
        self.buf
    }
}

impl core::ops::Deref for RoutePath<'_> {
    type Target = [Point];
    fn deref(&self) -> &[Point] {
        &self.buf[..self.len]
    }
}

impl core::ops::DerefMut for RoutePath<'_> {
    fn deref_mut(&mut self) -> &mut [Point] {
        &mut self.buf[..self.len]
    }
}

/// Largest side, in pixels, of the window of the local pixel search between two cells.
pub const LOCAL_SIDE: usize = 16;
const LOCAL_PIXELS: usize = LOCAL_SIDE * LOCAL_SIDE;

/// Preferred cell size (px): measured fastest on the shipped maps (3-4 px), with route lengths
/// the same as with 1 px cells to within 0.1 %.
const PREFERRED_CELL: usize = 4;
/// Larger maps use the finest cell size keeping the grid at most this many cells.
const MAX_GRID_CELLS: usize = 1 << 18;
/// Largest cell size considered.
const MAX_CELL: usize = 256;
/// Weight of the Euclidean heuristic (weighted A*): routes at most 10 % longer than the grid
/// optimum, measured identical to within 0.05 % after line-of-sight shortening on the shipped
/// maps, with half the expansions on long routes.
pub const HEURISTIC_WEIGHT: f32 = 1.1;
/// Slots of the lossy table of the best priority pushed per open cell (skips useless pushes).
const BEST_SLOTS: usize = 256;
/// Minimum heap capacity (entries).
const HEAP_MIN: usize = 1024;
/// Cell indices must fit in 28 bits of a heap entry.
const MAX_CELLS: usize = 1 << 28;

/// Why no route was produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteError {
    /// An endpoint is outside the configuration space (or not finite).
    EndpointBlocked,
    /// No collision-free path was found between the endpoints.
    Unreachable,
    /// The search ran out of room: its open list outgrew the scratch ([`Buffer::RouteSearch`])
    /// or the route needs more than [`MAX_ROUTE_POINTS`] points ([`Buffer::RoutePoints`]).
    /// More scratch (or fewer bends) may route it.
    Capacity(CapacityError),
}

impl fmt::Display for RouteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RouteError::EndpointBlocked => {
                f.write_str("route endpoint outside the configuration space")
            }
            RouteError::Unreachable => f.write_str("no collision-free route between the endpoints"),
            RouteError::Capacity(e) => write!(f, "route: {e}"),
        }
    }
}

const fn grid_cells(width: usize, height: usize, cell: usize) -> usize {
    width.div_ceil(cell) * height.div_ceil(cell)
}

const fn heap_capacity(cells: usize) -> usize {
    let c = cells * 3 / 64;
    if c < HEAP_MIN {
        HEAP_MIN
    } else {
        c
    }
}

const fn level_words(width: usize, height: usize, cell: usize) -> usize {
    lean_words(width, height, cell) + kept_words(width, height, cell)
}

/// Words of a router with `cell` px cells that keeps no links nor routes: the search's and
/// the route path's.
const fn lean_words(width: usize, height: usize, cell: usize) -> usize {
    search_words(width, height, cell) + ROUTE_PATH_WORDS
}

/// Words of what a router with `cell` px cells keeps between searches: the links and the
/// routes ([`memo`]).
const fn kept_words(width: usize, height: usize, cell: usize) -> usize {
    link_words(width, height, cell) + memo::memo_words(grid_cells(width, height, cell))
}

/// Largest cell size (px) whose links the router keeps between searches.
pub const MAX_LINKED_CELL: usize = 15;

/// Words of the links kept between searches with `cell` px cells: a `u16` per cell, two bits
/// per direction ([`Links`]), and a byte per cell for its representative (which pixel of the
/// cell, or none); none for cells above [`MAX_LINKED_CELL`].
const fn link_words(width: usize, height: usize, cell: usize) -> usize {
    if cell <= MAX_LINKED_CELL {
        (grid_cells(width, height, cell) * 3).div_ceil(8)
    } else {
        0
    }
}

/// Words of one search with `cell` px cells over the map (the nibbles, the best table, the
/// heap).
const fn search_words(width: usize, height: usize, cell: usize) -> usize {
    window::search_words_cells(grid_cells(width, height, cell))
}

/// Coarse cell size (px) the router uses for a map of `width` x `height` pixels: 4 px, or the
/// finest size keeping the grid at most 2^18 cells on larger maps (4000 x 4000: 8 px).
pub const fn route_cell_size(width: usize, height: usize) -> usize {
    let mut s = PREFERRED_CELL;
    while s < MAX_CELL && grid_cells(width, height, s) > MAX_GRID_CELLS {
        s += 1;
    }
    s
}

/// Number of `u64` words of scratch a [`Router`] takes for a map of `width` x `height` pixels,
/// with room to keep links and routes between searches (which makes a plan's routing about a
/// third cheaper and changes no route).
pub const fn route_scratch_words(width: usize, height: usize) -> usize {
    level_words(width, height, route_cell_size(width, height))
}

/// The fewest `u64` words of scratch a [`Router`] needs for a map of `width` x `height` pixels:
/// it then keeps nothing between searches (the same routes, found again each time).
pub const fn route_scratch_words_lean(width: usize, height: usize) -> usize {
    lean_words(width, height, route_cell_size(width, height))
}

/// Number of `u64` words of scratch a [`Router`] with `cell` px cells needs
/// (see [`Router::with_cell_size`]).
pub const fn route_scratch_words_for_cell(width: usize, height: usize, cell: usize) -> usize {
    level_words(width, height, if cell == 0 { 1 } else { cell })
}

/// Neighbour offsets, indexed by direction; `opposite(d) = (d + 4) % 8`.
const DIRS: [(i32, i32); 8] =
    [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// Heap entry direction codes past the 8 neighbour directions.
const DIR_SOURCE: u32 = 8;
const DIR_GOAL: u32 = 9;

/// Nibble states: 0 open/unseen, 1..=8 closed with parent direction `v - 1`, then these.
const NIB_SOURCE: u8 = 9;
const NIB_BLOCKED: u8 = 10;
/// After reconstruction: 1..=8 successor direction `v - 1`, or the goal follows.
const NIB_TO_GOAL: u8 = 11;
/// Open cells whose pixels are known to be all free / not all free (with a c-space pixel).
const NIB_OPEN_FULL: u8 = 12;
const NIB_OPEN_PARTIAL: u8 = 13;

/// `true` for the nibble states of cells not yet closed nor blocked.
#[inline]
fn is_open(v: u8) -> bool {
    v == 0 || v >= NIB_OPEN_FULL
}

/// Euclidean distance (sqrt of the squared distance: cheaper than `hypotf`).
#[inline]
fn edist(a: Point, b: Point) -> f32 {
    libm::sqrtf(a.dist2(b))
}

/// Router over caller scratch: shortest collision-free paths in a configuration space.
#[derive(Debug)]
pub struct Router<'a> {
    width: usize,
    height: usize,
    cell: usize,
    scratch: &'a mut [u64],
    /// The points of the routes the router holds itself ([`ROUTE_PATH_WORDS`] of the scratch).
    path: &'a mut [Point],
    /// What the searches with the first cell size found of the links between neighbouring
    /// cells, for the space of key `links_key` ([`Links`]).
    links: &'a mut [u16],
    /// The cells' representatives they found ([`Links::rep`]).
    reps: &'a mut [u8],
    /// The [`Clearance::cache_key`] of the space `links` and `memo` hold answers for.
    links_key: Option<u64>,
    /// The routes found in that space.
    memo: memo::Memo<'a>,
    stats: RouteStats,
    /// Cap on the heap entries (tests force the budget path with it).
    heap_limit: usize,
}

/// Counters of the last [`Router::route`] call (for tuning and tests).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RouteStats {
    /// Grid searches run (0: straight line; more than 1: finer retries).
    pub searches: u32,
    /// Cells expanded over all searches.
    pub expanded: u32,
    /// Largest open-list length reached.
    pub peak_open: u32,
}

impl<'a> Router<'a> {
    /// A router for maps of `width` x `height` pixels over `scratch`, which must hold at least
    /// [`route_scratch_words_lean`]`(width, height)` words; with [`route_scratch_words`] it
    /// keeps links and routes between searches. Extra scratch is used to retry failed searches
    /// with finer cells.
    pub fn new(width: usize, height: usize, scratch: &'a mut [u64]) -> Result<Self, CapacityError> {
        Self::with_cell_size(width, height, route_cell_size(width, height), scratch)
    }

    /// A router whose first search uses `cell` px cells (clamped to at least 1); `scratch` must
    /// hold the search's words, and holds [`route_scratch_words_for_cell`]`(width, height,
    /// cell)` to keep links and routes.
    pub fn with_cell_size(
        width: usize,
        height: usize,
        cell: usize,
        scratch: &'a mut [u64],
    ) -> Result<Self, CapacityError> {
        let cell = cell.max(1);
        let needed = if grid_cells(width, height, cell) >= MAX_CELLS {
            usize::MAX // the grid's cell indices would not fit a heap entry
        } else {
            lean_words(width, height, cell)
        };
        CapacityError::check(Buffer::Router, needed, scratch.len())?;
        // the router's own path at the end, what it keeps before it (if there is room for
        // it); the searches get the rest
        let (scratch, path) = scratch.split_at_mut(scratch.len() - ROUTE_PATH_WORDS);
        let keeps = scratch.len() + ROUTE_PATH_WORDS >= level_words(width, height, cell);
        let (memo_words, link_words) = if keeps {
            (memo::memo_words(grid_cells(width, height, cell)), link_words(width, height, cell))
        } else {
            (0, 0)
        };
        let (scratch, memo) = scratch.split_at_mut(scratch.len() - memo_words);
        let (scratch, links) = scratch.split_at_mut(scratch.len() - link_words);
        links.fill(0);
        let kept = if link_words > 0 { grid_cells(width, height, cell) } else { 0 };
        let (links, reps) = bytemuck::cast_slice_mut::<u64, u8>(links).split_at_mut(2 * kept);
        let links: &mut [u16] = bytemuck::cast_slice_mut(links);
        Ok(Self {
            width,
            height,
            cell,
            scratch,
            path: bytemuck::cast_slice_mut(path),
            links,
            reps,
            links_key: None,
            memo: memo::Memo::new(memo),
            stats: RouteStats::default(),
            heap_limit: usize::MAX,
        })
    }

    /// Counters of the last route.
    pub fn stats(&self) -> RouteStats {
        self.stats
    }

    /// Coarse cell size (px) of the first search.
    pub fn cell_size(&self) -> usize {
        self.cell
    }

    /// Full route `a..b` (both included) in `cs` (which must be `width` x `height`), shortened by
    /// line of sight; every leg passes `cs.segment_clear`. Returns its length in px.
    pub fn route<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        out.clear();
        self.stats = RouteStats::default();
        // the links and routes kept are those of this space, or none
        let key = cs.cache_key();
        if key.is_some() && key != self.links_key {
            self.links.fill(0);
            self.reps.fill(0);
            self.memo.clear();
            self.links_key = key;
        }
        let linked = key.is_some();
        let memo = linked && out.capacity() == MAX_ROUTE_POINTS;
        // (a start left of the map has no search start: never the key of a kept route, which
        // the spurs' kept searches toward the nearest point use, `nearest_kept`)
        if memo && a.x >= 0.0 {
            if let Some(kept) = self.replay_kept(a, a, b, out) {
                // the end, which the memo does not keep (room: as for the inner points)
                let _ = out.push(b);
                return kept;
            }
        }
        // (after the memo: it keeps only what a search found, and a search ran from both
        // endpoints' search starts, which depend on the space and the point alone, so a kept
        // route's endpoints have them again)
        let (Some(ea), Some(eb)) = (self.entry(cs, a), self.entry(cs, b)) else {
            return Err(RouteError::EndpointBlocked);
        };
        let found = self.route_between(cs, (a, ea), (b, eb), linked, out);
        // routes found by a search (a straight one is cheap to find again)
        if memo && self.stats.searches > 0 {
            let cost = self.stats.expanded;
            match found {
                Ok(len) => self.memo.put(a, b, Some((len, out)), cost),
                Err(RouteError::Unreachable) => self.memo.put(a, b, None, cost),
                Err(_) => {}
            }
        }
        found
    }

    /// What the memo keeps under `(key, b)`, written into `out` as `a` and the kept inner
    /// points (`None`: nothing kept). Room: a kept route was found into a path of the same
    /// capacity as `out`.
    fn replay_kept(
        &self,
        key: Point,
        a: Point,
        b: Point,
        out: &mut RoutePath,
    ) -> Option<Result<f32, RouteError>> {
        match self.memo.get(key, b)? {
            memo::Kept::Unreachable => Some(Err(RouteError::Unreachable)),
            memo::Kept::Route(len, start, inner) => {
                out.clear();
                let _ = out.push(a);
                for k in 0..inner {
                    let _ = out.push(self.memo.point(start, k));
                }
                Some(Ok(len))
            }
        }
    }

    /// Length only (same value as [`Router::route`] returns).
    pub fn distance<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
    ) -> Result<f32, RouteError> {
        if self.entry(cs, a).is_none() || self.entry(cs, b).is_none() {
            return Err(RouteError::EndpointBlocked);
        }
        if clear(cs, a, b) {
            return Ok(a.dist(b));
        }
        self.route_here(cs, a, b).map(|(len, _)| len)
    }

    /// [`Router::route`] into the router's own path: the length and the points (until the next
    /// route).
    pub fn route_here<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
    ) -> Result<(f32, &[Point]), RouteError> {
        let mut path = RoutePath::new(core::mem::take(&mut self.path));
        let result = self.route(cs, a, b, &mut path);
        let n = path.len();
        self.path = path.into_buf();
        result.map(|len| (len, &self.path[..n]))
    }
}

/// The links between neighbouring cells the searches with the router's first cell size found,
/// kept for the rest of the router's life (a plan): two bits per cell and direction, a `u16`
/// per cell. A link leaves a cell from its representative, which is fixed for every cell but
/// the two endpoints' (whose links are never kept), so what a search finds holds for the next.
struct Links;

/// [`Links::rep`]: a cell without a representative.
const NO_REP: u8 = 255;

impl Links {
    /// Not yet tried.
    const UNKNOWN: u16 = 0;
    /// The straight segment between the representatives, tested clear or inside a box of
    /// cells where the robot may stand anywhere (its cost their distance; the route's
    /// reconstruction need not test it, the test of a chord in such a box passes).
    const CLEAR: u16 = 1;
    /// No link.
    const NONE: u16 = 2;
    /// No straight segment (tested), but a pixel path inside the two cells whose legs were all
    /// tested clear: its cost is found again by the pixel search alone (furnished plans have
    /// thousands of such links between the cells round chair legs, each asked for by many
    /// searches, and testing a path's legs took 16 000 instructions a link).
    const LOCAL: u16 = 3;

    /// The state of the link from cell `c` in direction `dir`.
    #[inline]
    fn get(links: &[u16], c: usize, dir: usize) -> u16 {
        (links[c] >> (2 * dir)) & 3
    }

    /// [`Grid::rep`] of cell `c`, kept in `reps` (a byte a cell: 0 not yet found, [`NO_REP`]
    /// none, else 1 + the pixel's offset `dy << 4 | dx` in the cell: at most 239 for cells of
    /// up to [`MAX_LINKED_CELL`] px, decoded without a division) but for the endpoints' cells
    /// (whose representatives are the endpoints). A search asks for millions of them (a
    /// furnished 800 x 1000 plan: 7.8 M), nearly all kept: that case is inlined.
    #[inline(always)]
    fn rep<C: Clearance>(grid: &grid::Grid, cs: &C, reps: &mut [u8], c: usize) -> Option<Point> {
        Self::rep_at(grid, cs, reps, c, || grid.origin(c))
    }

    /// [`Links::rep`] of cell `c`, whose first pixel `origin` gives (the search knows the
    /// neighbours' cell coordinates: their origins without a division; the same pixel).
    #[inline(always)]
    fn rep_at<C: Clearance>(
        grid: &grid::Grid,
        cs: &C,
        reps: &mut [u8],
        c: usize,
        origin: impl FnOnce() -> (usize, usize),
    ) -> Option<Point> {
        if !reps.is_empty() && c != grid.ca && c != grid.cb {
            match reps[c] {
                0 => {}
                NO_REP => return None,
                v => {
                    let (x0, y0) = origin();
                    let i = v - 1;
                    let (dx, dy) = (usize::from(i & 15), usize::from(i >> 4));
                    return Some(Point::pixel_centre(x0 + dx, y0 + dy));
                }
            }
        }
        Self::find_rep(grid, cs, reps, c)
    }

    /// [`Links::rep`] not kept yet: found (and kept, but for the endpoints' cells).
    #[inline(never)]
    fn find_rep<C: Clearance>(
        grid: &grid::Grid,
        cs: &C,
        reps: &mut [u8],
        c: usize,
    ) -> Option<Point> {
        let p = grid.rep(cs, c);
        if reps.is_empty() || c == grid.ca || c == grid.cb {
            return p;
        }
        let (x0, y0) = grid.origin(c);
        reps[c] = match p {
            None => NO_REP,
            Some(p) => {
                let (x, y) = p.pixel();
                let (dx, dy) = (x as usize - x0, y as usize - y0);
                ((dy << 4 | dx) + 1) as u8
            }
        };
        p
    }

    /// Sets the state of the link from cell `c` in direction `dir`.
    #[inline]
    fn set(links: &mut [u16], c: usize, dir: usize, v: u16) {
        let sh = 2 * dir;
        links[c] = (links[c] & !(3 << sh)) | (v << sh);
    }
}

/// `true` if the segment `a`-`b` is clear (every leg the router emits passed this).
#[inline]
fn clear<C: Clearance>(cs: &C, a: Point, b: Point) -> bool {
    cs.segment_clear(a, b)
}
