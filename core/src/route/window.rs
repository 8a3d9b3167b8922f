//! What the router does for the plan's links and spurs when the first search cannot, and
//! endpoints off the c-space's pixels.
//!
//! # A finer search in a window
//! The coarse grid misses connections through gaps narrower than its cells whose pixels the
//! cells' representatives do not reach (between furniture legs, in a broken doorway). Finer
//! cells find most of them, but a search over the whole map at 1 px needs 15 times the words of
//! one at 4 px (800 x 1000: 87 756 against 5 724). A search bounded to a window around the
//! endpoints needs only the window's cells: [`Router::route_toward_here`] (the tour's links as
//! the path is written, completion's spurs) retries with 1 px cells in the largest window
//! around the endpoints whose search fits the scratch the first search uses
//! ([`Router::window`]; 800 x 1000 px: 223 x 223 px), so the retry takes no memory of its own,
//! and where even that search cannot reach the goal, it routes to the reached point nearest to
//! it (a spur toward a target the robot cannot reach covers what it can; a link must reach its
//! entry). Any route found there is as clear as one found over the map; it may be longer than
//! the map's best route that leaves the window. [`Router::route`] and [`Router::distance`]
//! (the order's and BCDC's costs) do not retry so.
//!
//! # Endpoints off the c-space's pixels
//! A point of a path (a spur's start on a leg) can be exactly clear ([`Clearance::point_clear`])
//! although the pixel it lies in is not a c-space pixel, whose *centre* is the robot position
//! the pixel stands for. The searches walk pixels, so the router starts such an endpoint from a
//! neighbouring c-space pixel's centre whose step from the point is itself clear, exactly
//! ([`Router::entry`]), and the route keeps the step.

use super::grid::Area;
use super::search::Goal;
use super::*;

/// Words of one search over `cells` cells (the nibbles, the best table, the heap).
pub(super) const fn search_words_cells(cells: usize) -> usize {
    cells.div_ceil(16) + BEST_SLOTS + heap_capacity(cells)
}

impl Router<'_> {
    /// The whole map.
    pub(super) fn map_area(&self) -> Area {
        Area { x0: 0, y0: 0, x1: self.width, y1: self.height }
    }

    /// The area of a search with `s` px cells from `a` to `b`: the whole map if its grid fits
    /// the scratch, else the largest window around the endpoints' pixels (their bounding box
    /// grown by the same margin on every side, cut to the map) whose grid does, or `None`
    /// when not even the bounding box does.
    pub(super) fn window(&self, s: usize, a: Point, b: Point) -> Option<Area> {
        let room = self.scratch.len();
        let fits = |area: Area| {
            let cells = area.cells(s);
            cells < MAX_CELLS && search_words_cells(cells) <= room
        };
        let map = self.map_area();
        if fits(map) {
            return Some(map);
        }
        let (ax, ay) = a.pixel();
        let (bx, by) = b.pixel();
        // endpoints are inside the map (checked by `route`)
        let (lx, hx) = (ax.min(bx) as usize, ax.max(bx) as usize + 1);
        let (ly, hy) = (ay.min(by) as usize, ay.max(by) as usize + 1);
        let grown = |m: usize| Area {
            x0: lx.saturating_sub(m),
            y0: ly.saturating_sub(m),
            x1: (hx + m).min(self.width),
            y1: (hy + m).min(self.height),
        };
        if !fits(grown(0)) {
            return None;
        }
        // the largest margin that fits (the map itself does not)
        let (mut lo, mut hi) = (0usize, self.width.max(self.height));
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if fits(grown(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(grown(lo))
    }

    /// Where a search starts for the endpoint `p`: `p` itself when it is clear and its pixel is
    /// a c-space pixel; else, if `p` is clear, the centre of the nearest of
    /// the 8 neighbouring c-space pixels whose straight step from `p` is clear; `None` when
    /// `p` is outside the map, not finite, not clear, or no such neighbour exists.
    pub(super) fn entry<C: Clearance>(&self, cs: &C, p: Point) -> Option<Point> {
        if !p.x.is_finite() || !p.y.is_finite() {
            return None;
        }
        let (x, y) = p.pixel();
        let inside = |x: i32, y: i32| {
            x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
        };
        if !inside(x, y) || !cs.point_clear(p) {
            return None;
        }
        if cs.is_free(x, y) {
            return Some(p);
        }
        let mut best: Option<(f32, Point)> = None;
        for &(dx, dy) in &DIRS {
            let (nx, ny) = (x + dx, y + dy);
            if !inside(nx, ny) || !cs.is_free(nx, ny) {
                continue;
            }
            let q = Point::pixel_centre(nx as usize, ny as usize);
            let d = p.dist2(q);
            if best.is_none_or(|(bd, _)| d < bd) && clear(cs, p, q) {
                best = Some((d, q));
            }
        }
        best.map(|(_, q)| q)
    }

    /// [`Router::route`] from `a` to `b` through their search starts `ea` and `eb`
    /// ([`Router::entry`]): the straight segment if clear, else the searches from `ea` to `eb`
    /// with the steps `a`-`ea` and `eb`-`b` around them, shortened again.
    pub(super) fn route_between<C: Clearance>(
        &mut self,
        cs: &C,
        (a, ea): (Point, Point),
        (b, eb): (Point, Point),
        linked: bool,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        if clear(cs, a, b) {
            // Both fit: capacity is far above 2.
            let _ = out.push(a);
            let _ = out.push(b);
            return Ok(a.dist(b));
        }
        if (ea, eb) == (a, b) {
            return self.search_levels(cs, a, b, linked, out);
        }
        if clear(cs, ea, eb) {
            out.clear();
            let _ = out.push(ea);
            let _ = out.push(eb);
        } else {
            self.search_levels(cs, ea, eb, linked, out)?;
        }
        let room = |out: &RoutePath| {
            CapacityError::check(Buffer::RoutePoints, out.len() + 1, out.capacity())
                .map_err(RouteError::Capacity)
        };
        if ea != a {
            room(out)?;
            let _ = out.push(a); // room checked
            out.rotate_right(1);
        }
        if eb != b {
            room(out)?;
            let _ = out.push(b); // room checked
        }
        Ok(path::refine(cs, out))
    }

    /// The searches from `a` to `b` (both search starts): the first with the router's cells
    /// over the map, then with halved cells down to 1 px over the map as far as the scratch
    /// holds their grids, until one routes.
    fn search_levels<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
        linked: bool,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        let map = self.map_area();
        let mut s = self.cell;
        let mut err = RouteError::Unreachable;
        loop {
            let fits = search_words_cells(map.cells(s)) <= self.scratch.len();
            if grid_cells(self.width, self.height, s) < MAX_CELLS && fits {
                let keep = linked && s == self.cell;
                match self.search(cs, (s, map), a, b, (keep, Goal::Exact), out) {
                    Ok(len) => return Ok(len),
                    Err(
                        e @ (RouteError::Unreachable
                        | RouteError::Capacity(CapacityError {
                            buffer: Buffer::RouteSearch,
                            ..
                        })),
                    ) => err = e,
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
}

impl Router<'_> {
    /// [`Router::route_here`], or where that finds no route, the route of a search with 1 px
    /// cells in the largest window around `a` and `b` that fits the scratch
    /// ([`Router::window`]): to `b` if it reaches it, else to the reached point nearest to `b`.
    /// The length and the points (the last one `b` or the point reached). For completion: a
    /// spur through a gap narrower than the coarse cells reaches its target, and one toward a
    /// target the robot cannot reach covers what it can of the target's area.
    pub fn route_toward_here<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
    ) -> Result<(f32, &[Point]), RouteError> {
        let mut path = RoutePath::new(core::mem::take(&mut self.path));
        let mut found = self.route(cs, a, b, &mut path);
        if found == Err(RouteError::Unreachable) {
            found = self.nearest_kept(cs, a, b, &mut path);
        }
        let n = path.len();
        self.path = path.into_buf();
        found.map(|len| (len, &self.path[..n]))
    }

    /// [`Router::search_nearest`], kept in the memo (under `a` mirrored to `x < 0`, a key no
    /// route of the map has, with the point reached among the inner points) when the router
    /// keeps routes for `cs`: a plan asks for the same spurs toward the targets it cannot
    /// reach in build after build, and each is a search with 1 px cells in a window
    /// (furn_06: 95 % of the plan's instructions). The same answers: the search depends on
    /// `a`, `b`, the space and the scratch's size alone.
    fn nearest_kept<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        let kept = cs.cache_key().is_some()
            && cs.cache_key() == self.links_key
            && out.capacity() == MAX_ROUTE_POINTS;
        if !kept {
            return self.search_nearest(cs, a, b, out);
        }
        let key = Point::new(-1.0 - a.x, a.y);
        if let Some(kept) = self.replay_kept(key, a, b, out) {
            return kept;
        }
        let found = self.search_nearest(cs, a, b, out);
        match found {
            Ok(len) => {
                // the last point (the one reached) kept as an inner one: a placeholder after it
                if out.push(key).is_ok() {
                    self.memo.put(key, b, Some((len, out)), self.stats.expanded);
                    out.truncate(out.len() - 1);
                }
            }
            Err(RouteError::Unreachable) => self.memo.put(key, b, None, self.stats.expanded),
            Err(_) => {}
        }
        found
    }
}

impl Router<'_> {
    /// The route from `a` to `b`, or to the point nearest to `b` that a search with 1 px cells
    /// reaches, in the largest window around them that fits the scratch.
    fn search_nearest<C: Clearance>(
        &mut self,
        cs: &C,
        a: Point,
        b: Point,
        out: &mut RoutePath,
    ) -> Result<f32, RouteError> {
        let (Some(ea), Some(eb)) = (self.entry(cs, a), self.entry(cs, b)) else {
            return Err(RouteError::EndpointBlocked);
        };
        let area = self.window(1, ea, eb).ok_or(RouteError::Unreachable)?;
        let len = self.search(cs, (1, area), ea, eb, (false, Goal::Nearest), out)?;
        if ea == a {
            return Ok(len);
        }
        CapacityError::check(Buffer::RoutePoints, out.len() + 1, out.capacity())
            .map_err(RouteError::Capacity)?;
        let _ = out.push(a); // room checked
        out.rotate_right(1);
        Ok(path::refine(cs, out))
    }
}
