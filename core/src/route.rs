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
//! the search stops with [`RouteError::SearchBudgetExceeded`]. After the search the heap words
//! hold the raw route. Scratch: 640 x 640: 23.9 KiB (4 px cells); 800 x 400: 19.8 KiB;
//! 4000 x 4000: 215.6 KiB (8 px cells); at least 10.8 KiB (the minimum heap of 1024 entries).
//! Stack: about 1.5 KiB (grid tables and the local search window) plus a [`RoutePath`] (2 KiB) in
//! [`Router::distance`].

use core::fmt;

use crate::geometry::Point;
use crate::grid::cspace::Clearance;

/// Maximum number of points of one route, both ends included.
pub const MAX_ROUTE_POINTS: usize = 256;

/// A routed polyline, both ends included.
pub type RoutePath = heapless::Vec<Point, MAX_ROUTE_POINTS>;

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
    /// The scratch given to [`Router::new`] is shorter than [`route_scratch_words`].
    ScratchTooSmall,
    /// An endpoint is outside the configuration space (or not finite).
    EndpointBlocked,
    /// No collision-free path was found between the endpoints.
    Unreachable,
    /// The route needs more than [`MAX_ROUTE_POINTS`] points.
    TooManyPoints,
    /// The open list outgrew the scratch.
    SearchBudgetExceeded,
}

impl fmt::Display for RouteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RouteError::ScratchTooSmall => "route scratch too small for the map",
            RouteError::EndpointBlocked => "route endpoint outside the configuration space",
            RouteError::Unreachable => "no collision-free route between the endpoints",
            RouteError::TooManyPoints => "route needs more points than MAX_ROUTE_POINTS",
            RouteError::SearchBudgetExceeded => "route search outgrew its scratch",
        })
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
    let cells = grid_cells(width, height, cell);
    cells.div_ceil(16) + BEST_SLOTS + heap_capacity(cells)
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

/// Number of `u64` words of scratch a [`Router`] needs for a map of `width` x `height` pixels.
pub const fn route_scratch_words(width: usize, height: usize) -> usize {
    level_words(width, height, route_cell_size(width, height))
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
    /// [`route_scratch_words`]`(width, height)` words. Extra scratch is used to retry failed
    /// searches with finer cells.
    pub fn new(width: usize, height: usize, scratch: &'a mut [u64]) -> Result<Self, RouteError> {
        Self::with_cell_size(width, height, route_cell_size(width, height), scratch)
    }

    /// A router whose first search uses `cell` px cells (clamped to at least 1); `scratch` must
    /// hold [`route_scratch_words_for_cell`]`(width, height, cell)` words.
    pub fn with_cell_size(
        width: usize,
        height: usize,
        cell: usize,
        scratch: &'a mut [u64],
    ) -> Result<Self, RouteError> {
        let cell = cell.max(1);
        if grid_cells(width, height, cell) >= MAX_CELLS
            || scratch.len() < level_words(width, height, cell)
        {
            return Err(RouteError::ScratchTooSmall);
        }
        Ok(Self {
            width,
            height,
            cell,
            scratch,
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
        if !self.endpoint_ok(cs, a) || !self.endpoint_ok(cs, b) {
            return Err(RouteError::EndpointBlocked);
        }
        if clear(cs, a, b) {
            // Both fit: capacity is far above 2.
            let _ = out.push(a);
            let _ = out.push(b);
            return Ok(a.dist(b));
        }
        let mut s = self.cell;
        let mut err = RouteError::Unreachable;
        loop {
            if grid_cells(self.width, self.height, s) < MAX_CELLS
                && self.scratch.len() >= level_words(self.width, self.height, s)
            {
                match self.search(cs, s, a, b, out) {
                    Ok(len) => return Ok(len),
                    Err(e @ (RouteError::Unreachable | RouteError::SearchBudgetExceeded)) => {
                        err = e
                    }
                    Err(e) => return Err(e),
                }
            }
            if s == 1 {
                out.clear();
                return Err(err);
            }
            s /= 2;
        }
    }

    /// Length only (same value as [`Router::route`] returns).
    pub fn distance<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
    ) -> Result<f32, RouteError> {
        if !self.endpoint_ok(cs, a) || !self.endpoint_ok(cs, b) {
            return Err(RouteError::EndpointBlocked);
        }
        if clear(cs, a, b) {
            return Ok(a.dist(b));
        }
        let mut path = RoutePath::new();
        self.route(cs, a, b, &mut path)
    }

    fn endpoint_ok<C: Clearance>(&self, cs: &C, p: Point) -> bool {
        if !p.x.is_finite() || !p.y.is_finite() {
            return false;
        }
        let (x, y) = p.pixel();
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && cs.is_free(x, y)
            && cs.point_clear(p)
    }

    /// One A* search with `s` px cells; on success fills `out` and returns the length.
    fn search<C: Clearance>(
        &mut self,
        cs: &C,
        s: usize,
        a: Point,
        b: Point,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        let grid = Grid::new(self.width, self.height, s, a, b);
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
        while let Some(e) = st.pop() {
            let (f, c, d) = unpack(e);
            if d == DIR_GOAL {
                self.stats.peak_open = self.stats.peak_open.max(st.peak as u32);
                return reconstruct(cs, &grid, &mut st, c, a, b, out);
            }
            let prior = st.get(c);
            if !is_open(prior) {
                continue;
            }
            st.set(c, if d == DIR_SOURCE { NIB_SOURCE } else { d as u8 + 1 });
            self.stats.expanded += 1;
            let Some(rc) = grid.rep(cs, c) else { continue };
            let g = (f - HEURISTIC_WEIGHT * edist(rc, b)).max(0.0);
            if st.len + 10 > st.heap.len() {
                st.compact(&grid);
                if st.len + 10 > st.heap.len() {
                    self.stats.peak_open = self.stats.peak_open.max(st.peak as u32);
                    return Err(RouteError::SearchBudgetExceeded);
                }
            }
            let (cx, cy) = grid.xy(c);
            let (bx, by) = grid.xy(grid.cb);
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
            let full_c = match prior {
                NIB_OPEN_FULL => true,
                NIB_OPEN_PARTIAL => false,
                _ => grid.full(cs, c),
            };
            for (dir, &n) in nbr.iter().enumerate() {
                if n == usize::MAX {
                    continue;
                }
                let state = st.get(n);
                if !is_open(state) {
                    continue;
                }
                let Some(rn) = grid.rep(cs, n) else {
                    st.set(n, NIB_BLOCKED);
                    continue;
                };
                let full_n = is_full(&mut st, dir);
                if !full_n {
                    st.set(n, NIB_OPEN_PARTIAL);
                }
                let inside_free_box = full_c
                    && full_n
                    && ((dir & 1) == 0
                        || (is_full(&mut st, (dir + 7) % 8) && is_full(&mut st, (dir + 1) % 8)));
                let lc = if inside_free_box {
                    Some(edist(rc, rn))
                } else {
                    grid.window(rc, rn, c, n).and_then(|w| link_cost(cs, rc, rn, w, &mut lpath))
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
        Err(RouteError::Unreachable)
    }
}

/// `true` if the segment `a`-`b` is clear (every leg the router emits passed this).
#[inline]
fn clear<C: Clearance>(cs: &C, a: Point, b: Point) -> bool {
    cs.segment_clear(a, b)
}

/// Geometry of one coarse grid and the endpoint overrides.
struct Grid {
    w: usize,
    h: usize,
    s: usize,
    gw: usize,
    gh: usize,
    cells: usize,
    a: Point,
    b: Point,
    ca: usize,
    cb: usize,
    /// Pixel offsets `(dy << 4) | dx` of a full cell, nearest to the centre first (s <= 16).
    near: [u8; 256],
}

impl Grid {
    fn new(w: usize, h: usize, s: usize, a: Point, b: Point) -> Self {
        let gw = w.div_ceil(s);
        let gh = h.div_ceil(s);
        let cell_of = |p: Point| {
            let (x, y) = p.pixel();
            (y as usize / s) * gw + x as usize / s
        };
        let mut near = [0u8; 256];
        if s <= 16 {
            let k = s * s;
            for (i, v) in near[..k].iter_mut().enumerate() {
                *v = (((i / s) << 4) | (i % s)) as u8;
            }
            // Twice the offset from the centre, squared; ties in scan order.
            let d2 = |v: u8| {
                let dx = 2 * (v & 15) as i32 + 1 - s as i32;
                let dy = 2 * (v >> 4) as i32 + 1 - s as i32;
                (dx * dx + dy * dy, v)
            };
            near[..k].sort_unstable_by_key(|&v| d2(v));
        }
        Self { w, h, s, gw, gh, cells: gw * gh, a, b, ca: cell_of(a), cb: cell_of(b), near }
    }

    fn xy(&self, c: usize) -> (i32, i32) {
        ((c % self.gw) as i32, (c / self.gw) as i32)
    }

    /// Pixel range `[x0, x1) x [y0, y1)` of cell `c`.
    fn bounds(&self, c: usize) -> (i32, i32, i32, i32) {
        let (cx, cy) = self.xy(c);
        let s = self.s as i32;
        let x0 = cx * s;
        let y0 = cy * s;
        (x0, y0, (x0 + s).min(self.w as i32), (y0 + s).min(self.h as i32))
    }

    /// Representative point of cell `c`: the endpoint for the endpoints' cells, else the centre of
    /// the c-space pixel nearest to the cell centre; `None` if the cell has no c-space pixel.
    fn rep<C: Clearance>(&self, cs: &C, c: usize) -> Option<Point> {
        if c == self.ca {
            return Some(self.a);
        }
        if c == self.cb {
            return Some(self.b);
        }
        let (x0, y0, x1, y1) = self.bounds(c);
        let s = self.s as i32;
        if s <= 16 && x1 - x0 == s && y1 - y0 == s {
            return self.near[..(s * s) as usize]
                .iter()
                .map(|&v| (x0 + (v & 15) as i32, y0 + (v >> 4) as i32))
                .find(|&(x, y)| cs.is_free(x, y))
                .map(|(x, y)| Point::pixel_centre(x as usize, y as usize));
        }
        let mx = (x0 + x1) as f32 * 0.5;
        let my = (y0 + y1) as f32 * 0.5;
        // The pixel containing the centre is a nearest one.
        let (fx, fy) = ((x0 + x1) / 2, (y0 + y1) / 2);
        if cs.is_free(fx, fy) {
            return Some(Point::pixel_centre(fx as usize, fy as usize));
        }
        let mut best: Option<(f32, i32, i32)> = None;
        for y in y0..y1 {
            for x in x0..x1 {
                if !cs.is_free(x, y) {
                    continue;
                }
                let dx = x as f32 + 0.5 - mx;
                let dy = y as f32 + 0.5 - my;
                let d = dx * dx + dy * dy;
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, x, y));
                }
            }
        }
        best.map(|(_, x, y)| Point::pixel_centre(x as usize, y as usize))
    }

    /// `true` if the robot may stand anywhere in cell `c` (so a chord inside a box of such cells
    /// is clear without a check).
    fn full<C: Clearance>(&self, cs: &C, c: usize) -> bool {
        let (x0, y0, x1, y1) = self.bounds(c);
        cs.box_clear(x0 as f32, y0 as f32, x1 as f32, y1 as f32)
    }

    /// Window for a local pixel search between `p` (in cell `cu`) and `q` (in cell `cv`): the
    /// bounding box of both cells, cut to at most [`LOCAL_SIDE`] px a side around the points.
    fn window(&self, p: Point, q: Point, cu: usize, cv: usize) -> Option<Win> {
        let (ux0, uy0, ux1, uy1) = self.bounds(cu);
        let (vx0, vy0, vx1, vy1) = self.bounds(cv);
        let (px, py) = p.pixel();
        let (qx, qy) = q.pixel();
        let (x0, w) = axis_window(ux0.min(vx0), ux1.max(vx1), px, qx)?;
        let (y0, h) = axis_window(uy0.min(vy0), uy1.max(vy1), py, qy)?;
        Some(Win { x0, y0, w, h })
    }
}

/// One axis of a local window: `[lo, hi)` cut to [`LOCAL_SIDE`] around `p` and `q`.
fn axis_window(lo: i32, hi: i32, p: i32, q: i32) -> Option<(i32, i32)> {
    let side = LOCAL_SIDE as i32;
    if hi - lo <= side {
        return Some((lo, hi - lo));
    }
    let (mn, mx) = (p.min(q), p.max(q));
    if mx - mn >= side {
        return None;
    }
    let start = ((mn + mx + 1) / 2 - side / 2).clamp(lo, hi - side);
    Some((start, side))
}

/// A pixel window of at most [`LOCAL_SIDE`] x [`LOCAL_SIDE`].
#[derive(Clone, Copy, Debug)]
struct Win {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
}

/// Cost of the leg(s) from `p` to `q`: the straight segment if clear, else a pixel path inside
/// `win` (its pixels left in `path`). `None` if neither exists.
fn link_cost<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> Option<f32> {
    if clear(cs, p, q) {
        return Some(edist(p, q));
    }
    let k = local_path(cs, p, q, win, path)?;
    let mut len = 0.0;
    let mut prev = p;
    for next in path[..k].iter().map(|&i| win.centre(i)).chain(core::iter::once(q)) {
        if !clear(cs, prev, next) {
            return None;
        }
        len += edist(prev, next);
        prev = next;
    }
    Some(len)
}

impl Win {
    fn centre(&self, i: u8) -> Point {
        let i = i as i32;
        Point::new((self.x0 + i % self.w) as f32 + 0.5, (self.y0 + i / self.w) as f32 + 0.5)
    }
}

/// Breadth-first search (8-connected, free pixels) inside `win` from `p`'s pixel to `q`'s;
/// writes the pixel path (both ends included) into `path` and returns its length.
fn local_path<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> Option<usize> {
    let (px, py) = p.pixel();
    let (qx, qy) = q.pixel();
    let inside =
        |x: i32, y: i32| x >= win.x0 && y >= win.y0 && x < win.x0 + win.w && y < win.y0 + win.h;
    if !inside(px, py) || !inside(qx, qy) {
        return None;
    }
    let idx = |x: i32, y: i32| ((y - win.y0) * win.w + (x - win.x0)) as usize;
    let mut free = [0u64; LOCAL_PIXELS / 64];
    for y in win.y0..win.y0 + win.h {
        for x in win.x0..win.x0 + win.w {
            if cs.is_free(x, y) {
                let i = idx(x, y);
                free[i / 64] |= 1 << (i % 64);
            }
        }
    }
    let bit = |m: &[u64; LOCAL_PIXELS / 64], i: usize| (m[i / 64] >> (i % 64)) & 1 == 1;
    let (s, t) = (idx(px, py), idx(qx, qy));
    if !bit(&free, s) || !bit(&free, t) {
        return None;
    }
    let mut seen = [0u64; LOCAL_PIXELS / 64];
    let mut parent = [0u8; LOCAL_PIXELS];
    let mut queue = [0u8; LOCAL_PIXELS];
    let (mut head, mut tail) = (0usize, 1usize);
    queue[0] = s as u8;
    seen[s / 64] |= 1 << (s % 64);
    let mut found = s == t;
    while head < tail && !found {
        let u = queue[head] as i32;
        head += 1;
        let (ux, uy) = (u % win.w, u / win.w);
        for &(dx, dy) in &DIRS {
            let (vx, vy) = (ux + dx, uy + dy);
            if vx < 0 || vy < 0 || vx >= win.w || vy >= win.h {
                continue;
            }
            let v = (vy * win.w + vx) as usize;
            if bit(&seen, v) || !bit(&free, v) {
                continue;
            }
            seen[v / 64] |= 1 << (v % 64);
            parent[v] = u as u8;
            queue[tail] = v as u8;
            tail += 1;
            if v == t {
                found = true;
                break;
            }
        }
    }
    if !found {
        return None;
    }
    let mut k = 0;
    let mut v = t;
    loop {
        path[k] = v as u8;
        k += 1;
        if v == s {
            break;
        }
        v = parent[v] as usize;
    }
    path[..k].reverse();
    Some(k)
}

/// Raw route points kept in the (no longer needed) heap area, packed as `f32` bit pairs.
struct RawPoints<'s> {
    buf: &'s mut [u64],
    len: usize,
}

impl RawPoints<'_> {
    fn get(&self, i: usize) -> Point {
        let e = self.buf[i];
        Point::new(f32::from_bits((e >> 32) as u32), f32::from_bits(e as u32))
    }

    fn set(&mut self, i: usize, p: Point) {
        self.buf[i] = (u64::from(p.x.to_bits()) << 32) | u64::from(p.y.to_bits());
    }

    /// Appends `p` (every raw leg is clear); compresses by line of sight when full.
    fn push<C: Clearance>(&mut self, cs: &C, p: Point) -> Result<(), RouteError> {
        if self.len > 0 && self.get(self.len - 1) == p {
            return Ok(());
        }
        if self.len == self.buf.len() {
            self.compress(cs);
            if self.len + 8 > self.buf.len() {
                return Err(RouteError::TooManyPoints);
            }
        }
        self.set(self.len, p);
        self.len += 1;
        Ok(())
    }

    /// Line-of-sight shortening in place: from each kept point jump to a far visible later
    /// point, found by exponential then binary search (`O(log n)` checks per kept point). Every
    /// new leg is checked with `segment_clear`; the first and last points stay.
    fn compress<C: Clearance>(&mut self, cs: &C) {
        let n = self.len;
        if n < 3 {
            return;
        }
        let mut w = 1;
        let mut i = 0;
        while i < n - 1 {
            let pi = self.get(i);
            // `lo`: visible (a raw leg for i + 1); `hi`: first failure found (or n).
            let mut lo = i + 1;
            let mut step = 2;
            let mut hi = n;
            while lo < n - 1 {
                let k = (i + step).min(n - 1);
                if clear(cs, pi, self.get(k)) {
                    lo = k;
                    if k == n - 1 {
                        break;
                    }
                    step *= 2;
                } else {
                    hi = k;
                    break;
                }
            }
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                if clear(cs, pi, self.get(mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let p = self.get(lo);
            self.set(w, p);
            w += 1;
            i = lo;
        }
        self.len = w;
    }
}

/// Appends the points after `p` of the leg(s) `p -> q` chosen by [`link_cost`] (ending with `q`).
fn emit_link<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Option<Win>,
    path: &mut [u8; LOCAL_PIXELS],
    raw: &mut RawPoints,
) -> Result<(), RouteError> {
    if !clear(cs, p, q) {
        // The search accepted this link, so the local path exists.
        let win = win.ok_or(RouteError::Unreachable)?;
        let k = local_path(cs, p, q, win, path).ok_or(RouteError::Unreachable)?;
        for &i in &path[..k] {
            raw.push(cs, win.centre(i))?;
        }
    }
    raw.push(cs, q)
}

/// Walks back from `last` (parent of the goal), reverses the parent chain in place, then emits
/// the raw route forward into the heap area, shortens it by line of sight and refines it.
fn reconstruct<C: Clearance>(
    cs: &C,
    grid: &Grid,
    st: &mut Search,
    last: usize,
    a: Point,
    b: Point,
    out: &mut RoutePath,
) -> Result<f32, RouteError> {
    // Reverse the parent pointers into successor pointers.
    let mut cur = last;
    let mut code = NIB_TO_GOAL;
    let mut guard = 0usize;
    let start = loop {
        let v = st.get(cur);
        st.set(cur, code);
        if v == NIB_SOURCE {
            break cur;
        }
        guard += 1;
        if !(1..=8).contains(&v) || guard > grid.cells {
            return Err(RouteError::Unreachable);
        }
        let d = (v - 1) as usize;
        let (cx, cy) = grid.xy(cur);
        let parent = (cy + DIRS[d].1) as usize * grid.gw + (cx + DIRS[d].0) as usize;
        code = ((d + 4) % 8) as u8 + 1;
        cur = parent;
    };
    let Search { nib, heap, .. } = st;
    let nibs = Search { nib, best: &mut [], heap: &mut [], len: 0, peak: 0 };
    let mut raw = RawPoints { buf: heap, len: 0 };
    raw.push(cs, a)?;
    let mut lpath = [0u8; LOCAL_PIXELS];
    let mut cur = start;
    let mut rc = a;
    let mut steps = 0usize;
    loop {
        let code = nibs.get(cur);
        if code == NIB_TO_GOAL {
            let win = grid.window(rc, b, cur, grid.cb);
            emit_link(cs, rc, b, win, &mut lpath, &mut raw)?;
            break;
        }
        steps += 1;
        if !(1..=8).contains(&code) || steps > grid.cells {
            return Err(RouteError::Unreachable);
        }
        let d = (code - 1) as usize;
        let (cx, cy) = grid.xy(cur);
        let next = (cy + DIRS[d].1) as usize * grid.gw + (cx + DIRS[d].0) as usize;
        let rn = grid.rep(cs, next).ok_or(RouteError::Unreachable)?;
        let win = grid.window(rc, rn, cur, next);
        emit_link(cs, rc, rn, win, &mut lpath, &mut raw)?;
        cur = next;
        rc = rn;
    }
    raw.compress(cs);
    out.clear();
    for i in 0..raw.len {
        out.push(raw.get(i)).map_err(|_| RouteError::TooManyPoints)?;
    }
    Ok(refine(cs, out))
}

/// Rounds of bend sliding in [`refine`].
const REFINE_ROUNDS: usize = 2;
/// Resolution (px) of the bend slides.
const REFINE_STEP: f32 = 0.5;

/// Post-processing of a clear polyline: farthest line-of-sight jumps, then each bend slid along
/// its legs as far as the other leg stays clear, which moves bends onto the obstacle corners. Every accepted move keeps all legs clear and never lengthens
/// the route. Returns the length.
fn refine<C: Clearance>(cs: &C, out: &mut RoutePath) -> f32 {
    shortcut(cs, out);
    for _ in 0..REFINE_ROUNDS {
        let mut gain = 0.0f32;
        let mut i = 1;
        while i + 1 < out.len() {
            let (p, v0, n) = (out[i - 1], out[i], out[i + 1]);
            let mut v = v0;
            // Slide toward p (only v -> n changes), then toward n (only p -> v changes).
            for toward_p in [true, false] {
                let t = if toward_p { p } else { n };
                let ok = |x: Point| if toward_p { clear(cs, x, n) } else { clear(cs, p, x) };
                let span = v.dist(t);
                if span < REFINE_STEP {
                    continue;
                }
                let (mut lo, mut hi) = (0.0f32, 1.0f32);
                while (hi - lo) * span > REFINE_STEP {
                    let mid = 0.5 * (lo + hi);
                    if ok(v.lerp(t, mid)) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                if lo > 0.0 {
                    let nv = v.lerp(t, lo);
                    // The unchanged leg is a sub-segment of a clear one; check it anyway, since
                    // sampling differs.
                    let d = p.dist(v) + v.dist(n) - p.dist(nv) - nv.dist(n);
                    if d > 0.0 && clear(cs, p, nv) && clear(cs, nv, n) {
                        gain += d;
                        v = nv;
                    }
                }
            }
            if clear(cs, p, n) {
                gain += p.dist(v) + v.dist(n) - p.dist(n);
                out.remove(i);
                continue;
            }
            out[i] = v;
            i += 1;
        }
        if gain < 0.05 {
            break;
        }
    }
    shortcut(cs, out);
    out.windows(2).map(|w| w[0].dist(w[1])).sum()
}

/// From each point, jump to the farthest later point in line of sight (in place).
fn shortcut<C: Clearance>(cs: &C, out: &mut RoutePath) {
    let n = out.len();
    if n < 3 {
        return;
    }
    let mut w = 1; // next write slot; out[w - 1] is the current anchor
    let mut i = 0; // index (in the original order) of the anchor
    while i < n - 1 {
        let mut j = n - 1;
        while j > i + 1 && !clear(cs, out[i], out[j]) {
            j -= 1;
        }
        out[w] = out[j];
        w += 1;
        i = j;
    }
    out.truncate(w);
}

/// Packs a heap entry: priority bits (non-negative `f32`, so bit order is numeric order) in the
/// high word, then the cell index and a 4-bit direction code.
fn pack(f: f32, cell: usize, dir: u32) -> u64 {
    (u64::from(f.max(0.0).to_bits()) << 32) | ((cell as u64) << 4) | u64::from(dir)
}

fn unpack(e: u64) -> (f32, usize, u32) {
    (f32::from_bits((e >> 32) as u32), ((e as u32) >> 4) as usize, (e as u32) & 15)
}

/// Nibble plane and binary min-heap over the scratch.
struct Search<'s> {
    nib: &'s mut [u64],
    /// Lossy table: `(cell + 1) << 32 | f bits` of a pushed entry (0 = empty).
    best: &'s mut [u64],
    heap: &'s mut [u64],
    len: usize,
    peak: usize,
}

impl Search<'_> {
    /// `false` if an entry of `cell` with priority at most `f` is known to be in the heap (it
    /// stays there until the cell closes: compaction keeps each open cell's best entry).
    #[inline]
    fn worth_pushing(&mut self, cell: usize, f: f32) -> bool {
        let slot = ((cell as u32).wrapping_mul(0x9E37_79B1) >> 24) as usize % self.best.len();
        let e = self.best[slot];
        if (e >> 32) as usize == cell + 1 && f32::from_bits(e as u32) <= f {
            return false;
        }
        self.best[slot] = ((cell as u64 + 1) << 32) | u64::from(f.to_bits());
        true
    }

    #[inline]
    fn get(&self, c: usize) -> u8 {
        ((self.nib[c / 16] >> ((c % 16) * 4)) & 15) as u8
    }

    #[inline]
    fn set(&mut self, c: usize, v: u8) {
        let sh = (c % 16) * 4;
        let w = &mut self.nib[c / 16];
        *w = (*w & !(15 << sh)) | (u64::from(v) << sh);
    }

    fn push(&mut self, e: u64) {
        if self.len >= self.heap.len() {
            return; // callers keep headroom; never reached
        }
        let mut i = self.len;
        self.len += 1;
        self.peak = self.peak.max(self.len);
        while i > 0 {
            let p = (i - 1) / 2;
            if self.heap[p] <= e {
                break;
            }
            self.heap[i] = self.heap[p];
            i = p;
        }
        self.heap[i] = e;
    }

    fn pop(&mut self) -> Option<u64> {
        if self.len == 0 {
            return None;
        }
        let top = self.heap[0];
        self.len -= 1;
        let e = self.heap[self.len];
        let n = self.len;
        let mut i = 0;
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && self.heap[r] < self.heap[l] { r } else { l };
            if self.heap[c] >= e {
                break;
            }
            self.heap[i] = self.heap[c];
            i = c;
        }
        if n > 0 {
            self.heap[i] = e;
        }
        Some(top)
    }

    /// Drops entries of closed or blocked cells and duplicates (keeps each open cell's best entry
    /// and the best goal entry), then rebuilds the heap (a sorted array is a heap).
    fn compact(&mut self, grid: &Grid) {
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
pub(crate) mod tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
    use std::collections::BinaryHeap;
    use std::vec;
    use std::vec::Vec;

    struct Map {
        w: usize,
        h: usize,
        words: Vec<u64>,
    }

    impl Map {
        fn open(w: usize, h: usize) -> Self {
            let mut m = Map { w, h, words: vec![0; plane_words(w, h)] };
            m.fill(0, 0, w as i32, h as i32, true);
            m
        }
        fn closed(w: usize, h: usize) -> Self {
            Map { w, h, words: vec![0; plane_words(w, h)] }
        }
        fn fill(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, v: bool) {
            let mut p = BitPlaneMut::new(self.w, self.h, &mut self.words).unwrap();
            for y in y0..y1 {
                for x in x0..x1 {
                    p.set(x, y, v);
                }
            }
        }
        fn set(&mut self, x: i32, y: i32, v: bool) {
            BitPlaneMut::new(self.w, self.h, &mut self.words).unwrap().set(x, y, v);
        }
        fn plane(&self) -> BitPlane<'_> {
            BitPlane::new(self.w, self.h, &self.words).unwrap()
        }
    }

    /// Full-resolution 8-connected Dijkstra between pixel centres (diagonals between free
    /// pixels, as `segment_clear` allows them). `None` if unreachable.
    fn dijkstra(cs: &BitPlane, a: (i32, i32), b: (i32, i32)) -> Option<f32> {
        let (w, h) = (cs.width() as i32, cs.height() as i32);
        let mut dist = vec![f64::INFINITY; (w * h) as usize];
        let mut heap = BinaryHeap::new();
        let id = |x: i32, y: i32| (y * w + x) as usize;
        dist[id(a.0, a.1)] = 0.0;
        heap.push((core::cmp::Reverse(0u64), a.0, a.1));
        while let Some((core::cmp::Reverse(dk), x, y)) = heap.pop() {
            let d = dk as f64 / 1e6;
            if d > dist[id(x, y)] + 1e-9 {
                continue;
            }
            if (x, y) == b {
                return Some(d as f32);
            }
            for &(dx, dy) in &DIRS {
                let (nx, ny) = (x + dx, y + dy);
                if !cs.get(nx, ny) {
                    continue;
                }
                let step = if dx != 0 && dy != 0 { core::f64::consts::SQRT_2 } else { 1.0 };
                let nd = d + step;
                if nd + 1e-9 < dist[id(nx, ny)] {
                    dist[id(nx, ny)] = nd;
                    heap.push((core::cmp::Reverse((nd * 1e6) as u64), nx, ny));
                }
            }
        }
        None
    }

    fn scratch(w: usize, h: usize) -> Vec<u64> {
        vec![0; route_scratch_words(w, h)]
    }

    /// Asserts the path runs from `a` to `b`, every leg is clear, and returns its length.
    fn check_path(cs: &BitPlane, path: &RoutePath, a: Point, b: Point, len: f32) -> f32 {
        assert!(path.len() >= 2);
        assert_eq!(path[0], a);
        assert_eq!(*path.last().unwrap(), b);
        for leg in path.windows(2) {
            assert!(cs.segment_clear(leg[0], leg[1]), "leg {:?} -> {:?} not clear", leg[0], leg[1]);
        }
        let total: f32 = path.windows(2).map(|l| l[0].dist(l[1])).sum();
        assert!((total - len).abs() < 1e-3 * total.max(1.0), "len {len} vs polyline {total}");
        total
    }

    fn c(x: i32, y: i32) -> Point {
        Point::pixel_centre(x as usize, y as usize)
    }

    #[test]
    fn sizes() {
        assert_eq!(route_cell_size(640, 640), 4);
        assert_eq!(route_scratch_words(640, 640), 3056);
        assert!(route_scratch_words(640, 640) * 8 <= 24 * 1024);
        assert_eq!(route_cell_size(4000, 4000), 8);
        assert_eq!(route_scratch_words(4000, 4000), 27_599);
        assert_eq!(route_scratch_words(800, 400), 2_530);
        assert_eq!(route_scratch_words(120, 222), 1_385);
        assert!(route_scratch_words(4000, 4000) * 8 <= 256 * 1024);
        assert_eq!(route_cell_size(100, 100), 4);
        assert_eq!(route_cell_size(300, 300), 4);
        assert_eq!(route_cell_size(8000, 8000), 16);
        assert!(route_scratch_words(8000, 8000) * 8 <= 256 * 1024);
    }

    #[test]
    fn straight_line_when_clear() {
        let m = Map::open(640, 640);
        let cs = m.plane();
        let mut s = scratch(640, 640);
        let mut r = Router::new(640, 640, &mut s).unwrap();
        let mut path = RoutePath::new();
        let (a, b) = (Point::new(10.2, 20.7), Point::new(600.1, 500.9));
        let len = r.route(&cs, a, b, &mut path).unwrap();
        assert_eq!(path.len(), 2);
        assert!((len - a.dist(b)).abs() < 1e-4);
        assert_eq!(r.distance(&cs, a, b).unwrap(), len);
    }

    #[test]
    fn around_a_box() {
        let mut m = Map::open(640, 640);
        m.fill(200, 250, 440, 390, false);
        let cs = m.plane();
        let mut s = scratch(640, 640);
        let mut r = Router::new(640, 640, &mut s).unwrap();
        let mut path = RoutePath::new();
        let (a, b) = (c(100, 320), c(540, 320));
        let len = r.route(&cs, a, b, &mut path).unwrap();
        let len = check_path(&cs, &path, a, b, len);
        // Continuous optimum: around the bottom corners (200, 390), (440, 390) (b is 0.5 px
        // nearer the bottom edge); half-pixel sampling may cut a corner by a fraction of a pixel.
        let top = a.dist(Point::new(200.0, 250.0)) + 240.0 + Point::new(440.0, 250.0).dist(b);
        let opt = a.dist(Point::new(200.0, 390.0)) + 240.0 + Point::new(440.0, 390.0).dist(b);
        assert!(opt < top);
        assert!(len >= opt - 1.0 && len <= opt + 1.0, "len {len}, optimum {opt}, {path:?}");
        let reference = dijkstra(&cs, (100, 320), (540, 320)).unwrap();
        assert!(len <= reference, "len {len}, 8-connected reference {reference}");
        assert!(path.len() <= 6, "route should hug the corners: {path:?}");
        assert_eq!(r.distance(&cs, a, b).unwrap(), len);
        // Reverse direction: same quality.
        let back = r.route(&cs, b, a, &mut path).unwrap();
        assert!((back - len).abs() < 1.0);
    }

    /// Two rooms joined by corridors 1 and 2 px wide at awkward slopes.
    #[test]
    fn narrow_corridors() {
        for width in [1, 2] {
            let mut m = Map::closed(640, 640);
            m.fill(20, 20, 200, 200, true);
            m.fill(440, 440, 620, 620, true);
            // Digital line from (199, 150) to (440, 480), `width` px thick (vertical thickness).
            let (x0, y0, x1, y1) = (199.0f32, 150.0f32, 441.0f32, 480.0f32);
            let n = 2000;
            for i in 0..=n {
                let t = i as f32 / n as f32;
                let x = (x0 + (x1 - x0) * t) as i32;
                let y = (y0 + (y1 - y0) * t) as i32;
                for k in 0..width {
                    m.set(x, y + k, true);
                }
            }
            let cs = m.plane();
            let mut s = scratch(640, 640);
            let mut r = Router::new(640, 640, &mut s).unwrap();
            let mut path = RoutePath::new();
            let (a, b) = (c(50, 60), c(600, 560));
            let len =
                r.route(&cs, a, b, &mut path).unwrap_or_else(|e| panic!("width {width}: {e}"));
            let len = check_path(&cs, &path, a, b, len);
            let reference = dijkstra(&cs, (50, 60), (600, 560)).unwrap();
            assert!(len <= reference + 0.01, "width {width}: {len} vs {reference}");
            assert!(len >= reference / 1.0824 - 1.0, "width {width}: {len} vs {reference}");
        }
    }

    #[test]
    fn unreachable_and_blocked() {
        let mut m = Map::open(640, 640);
        m.fill(300, 0, 304, 640, false);
        let cs = m.plane();
        let mut s = scratch(640, 640);
        let mut r = Router::new(640, 640, &mut s).unwrap();
        let mut path = RoutePath::new();
        assert_eq!(r.route(&cs, c(10, 10), c(600, 600), &mut path), Err(RouteError::Unreachable));
        assert!(path.is_empty());
        assert_eq!(r.distance(&cs, c(10, 10), c(600, 600)), Err(RouteError::Unreachable));
        assert_eq!(
            r.route(&cs, c(301, 10), c(600, 600), &mut path),
            Err(RouteError::EndpointBlocked)
        );
        assert_eq!(
            r.route(&cs, Point::new(-3.0, 5.0), c(600, 600), &mut path),
            Err(RouteError::EndpointBlocked)
        );
        assert_eq!(
            r.route(&cs, Point::new(f32::NAN, 5.0), c(600, 600), &mut path),
            Err(RouteError::EndpointBlocked)
        );
        // Still usable after errors.
        assert!(r.route(&cs, c(10, 10), c(200, 600), &mut path).is_ok());
    }

    /// A serpentine of `walls` walls 2 px thick, 2 px apart, gaps alternately at the top and the
    /// bottom: every wall costs two bends.
    fn serpentine(walls: i32) -> Map {
        let (w, h) = (640, 120);
        let mut m = Map::open(w, h);
        for k in 0..walls {
            let x = 10 + 4 * k;
            if k % 2 == 0 {
                m.fill(x, 3, x + 2, h as i32, false);
            } else {
                m.fill(x, 0, x + 2, h as i32 - 3, false);
            }
        }
        m
    }

    #[test]
    fn serpentine_many_bends_and_too_many_points() {
        let mut s = scratch(640, 120);
        let mut path = RoutePath::new();
        let m = serpentine(60);
        let cs = m.plane();
        let mut r = Router::new(640, 120, &mut s).unwrap();
        let (a, b) = (c(2, 60), c(600, 60));
        let len = r.route(&cs, a, b, &mut path).unwrap();
        let len = check_path(&cs, &path, a, b, len);
        let reference = dijkstra(&cs, (2, 60), (600, 60)).unwrap();
        assert!(len <= reference && len >= reference / 1.0824 - 1.0, "{len} vs {reference}");
        assert!(path.len() >= 2 * 60, "{} points for 60 walls", path.len());
        // 150 walls need about 300 bends: more than a route holds.
        let m = serpentine(150);
        let cs = m.plane();
        let mut r = Router::new(640, 120, &mut s).unwrap();
        assert_eq!(
            r.route(&cs, a, Point::new(630.5, 60.5), &mut path),
            Err(RouteError::TooManyPoints)
        );
        assert!(path.is_empty() || path.len() <= MAX_ROUTE_POINTS);
    }

    /// The open list is bounded: with the heap capped at 64 entries, a search that needs more
    /// stops with `SearchBudgetExceeded` (after compactions), and small searches still succeed.
    #[test]
    fn search_budget_is_bounded() {
        let (w, h) = (640, 640);
        let mut m = Map::open(w, h);
        m.fill(300, 0, 304, 630, false); // a wall with a far gap: the search floods first
        let cs = m.plane();
        let mut s = scratch(w, h);
        let mut r = Router::new(w, h, &mut s).unwrap();
        r.heap_limit = 64;
        let mut path = RoutePath::new();
        let res = r.route(&cs, c(290, 5), c(320, 5), &mut path);
        assert_eq!(res, Err(RouteError::SearchBudgetExceeded));
        assert!(path.is_empty());
        assert!(r.stats().peak_open <= 64);
        // A short detour fits in 64 entries.
        m.fill(100, 100, 104, 140, false);
        let cs = m.plane();
        let mut r = Router::new(w, h, &mut s).unwrap();
        r.heap_limit = 64;
        let len = r.route(&cs, c(95, 120), c(110, 120), &mut path).unwrap();
        check_path(&cs, &path, c(95, 120), c(110, 120), len);
    }

    /// A 1 px corridor whose cells' nearest-to-centre pixels are isolated islands: the 4 px grid
    /// cannot use it (Unreachable with the default scratch); with scratch for finer cells the
    /// router retries at 2 px and routes.
    #[test]
    fn finer_retry_when_the_coarse_grid_fails() {
        let (w, h) = (400, 400);
        let mut m = Map::closed(w, h);
        m.fill(10, 40, 301, 41, true); // corridor along row 40 ...
        m.fill(300, 40, 301, 300, true); // ... then down column 300
        for x in (8..300).step_by(4) {
            m.set(x + 2, 42, true); // islands at the centres of the corridor's cells
        }
        for y in (40..300).step_by(4) {
            m.set(302, y + 2, true);
        }
        let cs = m.plane();
        let (a, b) = (c(10, 40), c(300, 290));
        let mut path = RoutePath::new();
        let mut s = scratch(w, h);
        let mut r = Router::new(w, h, &mut s).unwrap();
        assert_eq!(r.route(&cs, a, b, &mut path), Err(RouteError::Unreachable));
        let mut big = vec![0u64; route_scratch_words_for_cell(w, h, 2)];
        let mut r = Router::new(w, h, &mut big).unwrap();
        let len = r.route(&cs, a, b, &mut path).unwrap();
        assert_eq!(r.stats().searches, 2);
        let len = check_path(&cs, &path, a, b, len);
        assert!((len - (290.0 + 250.0)).abs() < 1.0, "{len}");
    }

    #[test]
    fn scratch_too_small() {
        let mut s = vec![0u64; route_scratch_words(640, 640) - 1];
        assert_eq!(Router::new(640, 640, &mut s).err(), Some(RouteError::ScratchTooSmall));
    }

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: i32) -> i32 {
            (self.next() % n as u64) as i32
        }
    }

    fn random_map(rng: &mut Rng, w: usize, h: usize, boxes: usize) -> Map {
        let mut m = Map::open(w, h);
        for _ in 0..boxes {
            let x = rng.below(w as i32);
            let y = rng.below(h as i32);
            let bw = 3 + rng.below(80);
            let bh = 3 + rng.below(80);
            m.fill(x, y, x + bw, y + bh, false);
        }
        m
    }

    fn random_free(rng: &mut Rng, cs: &BitPlane) -> (i32, i32) {
        loop {
            let x = rng.below(cs.width() as i32);
            let y = rng.below(cs.height() as i32);
            if cs.get(x, y) {
                return (x, y);
            }
        }
    }

    /// The pixel walk of a bare plane never accepts a segment that touches a blocked pixel.
    #[test]
    fn pixel_walk_is_conservative() {
        let mut rng = Rng(77);
        let m = random_map(&mut rng, 200, 200, 10);
        let cs = m.plane();
        let mut accepted = 0;
        for i in 0..20000 {
            let f = |rng: &mut Rng| rng.below(200 * 64) as f32 / 64.0;
            let a = Point::new(f(&mut rng), f(&mut rng));
            let b = if i % 3 == 0 {
                // short, often axis-aligned or diagonal, through pixel corners
                let d = (rng.below(9) - 4, rng.below(9) - 4);
                Point::new(libm::floorf(a.x) + d.0 as f32, libm::floorf(a.y) + d.1 as f32)
            } else {
                Point::new(f(&mut rng), f(&mut rng))
            };
            if cs.segment_clear(a, b) {
                accepted += 1;
                // brute force: dense sampling never meets a blocked pixel
                for k in 0..=4000 {
                    let (x, y) = a.lerp(b, k as f32 / 4000.0).pixel();
                    assert!(cs.get(x, y), "{a:?} -> {b:?} touches blocked ({x}, {y})");
                }
            }
        }
        assert!(accepted > 1000, "{accepted}");
    }

    #[test]
    fn random_maps_against_reference() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (w, h) = (320, 320);
        let mut routed = 0;
        for _ in 0..6 {
            let m = random_map(&mut rng, w, h, 40);
            let cs = m.plane();
            let mut s = scratch(w, h);
            let mut r = Router::new(w, h, &mut s).unwrap();
            let mut path = RoutePath::new();
            for _ in 0..15 {
                let (pa, pb) = (random_free(&mut rng, &cs), random_free(&mut rng, &cs));
                let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
                let reference = dijkstra(&cs, pa, pb);
                match (r.route(&cs, a, b, &mut path), reference) {
                    (Ok(len), Some(refl)) => {
                        let len = check_path(&cs, &path, a, b, len);
                        assert!(len <= refl + 0.01, "{len} vs {refl}");
                        assert!(len >= refl / 1.0824 - 1.0, "{len} vs {refl}");
                        routed += 1;
                    }
                    (Err(RouteError::Unreachable), None) => {}
                    (got, want) => panic!("{pa:?} -> {pb:?}: got {got:?}, reference {want:?}"),
                }
            }
        }
        assert!(routed > 50);
    }

    /// CPU time of this thread (ns), robust to other processes sharing the cores.
    pub(crate) fn cpu_ns() -> u64 {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
        s.split_whitespace().next().unwrap().parse().unwrap()
    }

    /// Timing on 640 x 640 random maps (run with `--release --ignored --nocapture`): pairs
    /// anywhere on the map, and local pairs (at most 120 px apart, like links between
    /// neighbouring segments); only pairs whose straight segment is blocked are counted.
    #[test]
    #[ignore]
    fn timing_640() {
        let (w, h) = (640, 640);
        for max_d in [f32::INFINITY, 120.0] {
            let mut rng = Rng(12345);
            let mut total = std::time::Duration::ZERO;
            let mut worst = std::time::Duration::ZERO;
            let (mut n, mut fails, mut expanded, mut peak) = (0u32, 0, 0u64, 0);
            for _ in 0..5 {
                let m = random_map(&mut rng, w, h, 60);
                let cs = m.plane();
                let mut s = scratch(w, h);
                let mut r = Router::new(w, h, &mut s).unwrap();
                let mut path = RoutePath::new();
                let mut k = 0;
                while k < 200 {
                    let (pa, pb) = (random_free(&mut rng, &cs), random_free(&mut rng, &cs));
                    let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
                    if a.dist(b) > max_d || cs.segment_clear(a, b) {
                        continue;
                    }
                    k += 1;
                    let t = cpu_ns();
                    let res = r.route(&cs, a, b, &mut path);
                    let dt = std::time::Duration::from_nanos(cpu_ns() - t);
                    total += dt;
                    worst = worst.max(dt);
                    n += 1;
                    expanded += u64::from(r.stats().expanded);
                    peak = peak.max(r.stats().peak_open);
                    if res.is_err() {
                        fails += 1;
                    }
                }
            }
            std::println!(
                "640x640 pairs <= {max_d} px: {n} blocked-line routes, mean {:?}, worst {:?}, \
                 mean expanded {}, peak open {peak}, {fails} unreachable",
                total / n,
                worst,
                expanded / u64::from(n)
            );
        }
    }

    struct Counting<'a> {
        p: BitPlane<'a>,
        free: core::cell::Cell<u64>,
        clear: core::cell::Cell<u64>,
        samples: core::cell::Cell<u64>,
    }
    impl Clearance for Counting<'_> {
        fn width(&self) -> usize {
            self.p.width()
        }
        fn height(&self) -> usize {
            self.p.height()
        }
        fn is_free(&self, x: i32, y: i32) -> bool {
            self.free.set(self.free.get() + 1);
            self.p.get(x, y)
        }
        fn segment_clear(&self, a: Point, b: Point) -> bool {
            self.clear.set(self.clear.get() + 1);
            self.samples.set(self.samples.get() + (a.dist(b) * 2.0) as u64 + 2);
            self.p.segment_clear(a, b)
        }
        fn point_clear(&self, p: Point) -> bool {
            self.p.point_clear(p)
        }
        fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
            self.p.box_clear(x0, y0, x1, y1)
        }
    }

    #[test]
    #[ignore]
    fn diag_640() {
        let mut rng = Rng(12345);
        let (w, h) = (640, 640);
        let m = random_map(&mut rng, w, h, 60);
        let cs = Counting { p: m.plane(), free: 0.into(), clear: 0.into(), samples: 0.into() };
        let mut s = scratch(w, h);
        let mut r = Router::new(w, h, &mut s).unwrap();
        let mut path = RoutePath::new();
        let mut k = 0;
        while k < 20 {
            let (pa, pb) = (random_free(&mut rng, &cs.p), random_free(&mut rng, &cs.p));
            let (a, b) = (c(pa.0, pa.1), c(pb.0, pb.1));
            if cs.p.segment_clear(a, b) {
                continue;
            }
            k += 1;
            cs.free.set(0);
            cs.clear.set(0);
            cs.samples.set(0);
            let t = std::time::Instant::now();
            let res = r.route(&cs, a, b, &mut path);
            std::println!(
                "{:?} {:?} {:?} free {} clear {} samples {} pts {} dist {}",
                t.elapsed(),
                res,
                r.stats(),
                cs.free.get(),
                cs.clear.get(),
                cs.samples.get(),
                path.len(),
                a.dist(b)
            );
        }
    }
}
