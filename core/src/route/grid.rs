//! The coarse grid: cells, their representatives, and the local pixel search between two cells.

use super::*;

/// The pixels `[x0, x1) x [y0, y1)` a search runs in: the whole map, or a window around the
/// endpoints ([`Router::window`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Area {
    pub(super) x0: usize,
    pub(super) y0: usize,
    pub(super) x1: usize,
    pub(super) y1: usize,
}

impl Area {
    /// Its cells of `s` px.
    pub(super) const fn cells(&self, s: usize) -> usize {
        grid_cells(self.x1 - self.x0, self.y1 - self.y0, s)
    }
}

/// Geometry of one coarse grid over an [`Area`] and the endpoint overrides.
pub(super) struct Grid {
    /// The area's first column and row.
    pub(super) x0: usize,
    pub(super) y0: usize,
    /// Its end column and row (exclusive).
    pub(super) w: usize,
    pub(super) h: usize,
    pub(super) s: usize,
    pub(super) gw: usize,
    pub(super) gh: usize,
    pub(super) cells: usize,
    pub(super) a: Point,
    pub(super) b: Point,
    pub(super) ca: usize,
    pub(super) cb: usize,
    /// Pixel offsets `(dy << 4) | dx` of a full cell, nearest to the centre first (s <= 16).
    pub(super) near: [u8; 256],
    /// The same as bit indices `dy * s + dx` of the cell's pixels (s <= 8).
    pub(super) near_bit: [u8; 64],
}

impl Grid {
    /// The grid of `s` px cells over `area`, which holds `a` and `b`.
    pub(super) fn new(area: Area, s: usize, a: Point, b: Point) -> Self {
        let Area { x0, y0, x1: w, y1: h } = area;
        let gw = (w - x0).div_ceil(s);
        let gh = (h - y0).div_ceil(s);
        let cell_of = |p: Point| {
            let (x, y) = p.pixel();
            ((y as usize - y0) / s) * gw + (x as usize - x0) / s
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
        let mut near_bit = [0u8; 64];
        if s <= 8 {
            for (nb, &v) in near_bit.iter_mut().zip(&near[..s * s]) {
                *nb = ((v >> 4) as usize * s + (v & 15) as usize) as u8;
            }
        }
        let (ca, cb) = (cell_of(a), cell_of(b));
        Self { x0, y0, w, h, s, gw, gh, cells: gw * gh, a, b, ca, cb, near, near_bit }
    }

    pub(super) fn xy(&self, c: usize) -> (i32, i32) {
        ((c % self.gw) as i32, (c / self.gw) as i32)
    }

    /// The first pixel (column, row) of cell `c`.
    #[inline]
    pub(super) fn origin(&self, c: usize) -> (usize, usize) {
        (self.x0 + (c % self.gw) * self.s, self.y0 + (c / self.gw) * self.s)
    }

    /// The first pixel (column, row) of the cell at grid column `cx`, row `cy` (both in the
    /// grid): [`Self::origin`] of its index, without a division.
    #[inline]
    pub(super) fn origin_at(&self, cx: i32, cy: i32) -> (usize, usize) {
        (self.x0 + cx as usize * self.s, self.y0 + cy as usize * self.s)
    }

    /// Pixel range `[x0, x1) x [y0, y1)` of cell `c`.
    pub(super) fn bounds(&self, c: usize) -> (i32, i32, i32, i32) {
        let (cx, cy) = self.xy(c);
        let s = self.s as i32;
        let x0 = self.x0 as i32 + cx * s;
        let y0 = self.y0 as i32 + cy * s;
        (x0, y0, (x0 + s).min(self.w as i32), (y0 + s).min(self.h as i32))
    }

    /// Representative point of cell `c`: the endpoint for the endpoints' cells, else the centre of
    /// the c-space pixel nearest to the cell centre; `None` if the cell has no c-space pixel.
    pub(super) fn rep<C: Clearance>(&self, cs: &C, c: usize) -> Option<Point> {
        if c == self.ca {
            return Some(self.a);
        }
        if c == self.cb {
            return Some(self.b);
        }
        let (x0, y0, x1, y1) = self.bounds(c);
        let s = self.s as i32;
        if s <= 8 && x1 - x0 == s && y1 - y0 == s {
            // the pixel nearest to the centre (most often free), else the cell's pixels as one
            // mask and the first of them in order from the centre
            let v = self.near[0];
            let (x, y) = (x0 + (v & 15) as i32, y0 + (v >> 4) as i32);
            if cs.is_free(x, y) {
                return Some(Point::pixel_centre(x as usize, y as usize));
            }
            let n = self.s;
            let mut mask = 0u64;
            for dy in 0..n {
                mask |= cs.free_bits(x0, y0 + dy as i32, n) << (dy * n);
            }
            if mask == 0 {
                return None;
            }
            let k = self.near_bit[..n * n].iter().position(|&i| mask >> i & 1 == 1)?;
            let v = self.near[k];
            let (x, y) = (x0 + (v & 15) as i32, y0 + (v >> 4) as i32);
            return Some(Point::pixel_centre(x as usize, y as usize));
        }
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
    pub(super) fn full<C: Clearance>(&self, cs: &C, c: usize) -> bool {
        let (x0, y0, x1, y1) = self.bounds(c);
        cs.box_clear(x0 as f32, y0 as f32, x1 as f32, y1 as f32)
    }

    /// Window for a local pixel search between `p` (in cell `cu`) and `q` (in cell `cv`): the
    /// bounding box of both cells, cut to at most [`LOCAL_SIDE`] px a side around the points.
    pub(super) fn window(&self, p: Point, q: Point, cu: usize, cv: usize) -> Option<Win> {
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
pub(super) fn axis_window(lo: i32, hi: i32, p: i32, q: i32) -> Option<(i32, i32)> {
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
pub(super) struct Win {
    pub(super) x0: i32,
    pub(super) y0: i32,
    pub(super) w: i32,
    pub(super) h: i32,
}

/// Cost of the leg(s) from `p` to `q`: the straight segment if clear, else a pixel path inside
/// `win` (its pixels left in `path`). `None` if neither exists.
pub(super) fn link_cost<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> Option<f32> {
    if clear(cs, p, q) {
        return Some(edist(p, q));
    }
    local_link(cs, p, q, win, path)
}

/// The length of the pixel path from `p` to `q` inside `win` if every leg of it is clear.
fn local_link<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> Option<f32> {
    let k = local_path(cs, p, q, win, path)?;
    path_length(p, q, win, &path[..k], |a, b| clear(cs, a, b))
}

/// The length of the pixel path from `p` to `q` inside `win` whose legs [`local_link`] found
/// clear before ([`Links::LOCAL`]): the same path and the same sum, without the tests.
pub(super) fn local_length<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> Option<f32> {
    let k = local_path(cs, p, q, win, path)?;
    path_length(p, q, win, &path[..k], |_, _| true)
}

/// The length of the legs `p`, the pixels' centres, `q`, if `leg_clear` accepts each of them.
#[inline]
fn path_length(
    p: Point,
    q: Point,
    win: Win,
    pixels: &[u8],
    mut leg_clear: impl FnMut(Point, Point) -> bool,
) -> Option<f32> {
    let mut len = 0.0;
    let mut prev = p;
    for next in pixels.iter().map(|&i| win.centre(i)).chain(core::iter::once(q)) {
        if !leg_clear(prev, next) {
            return None;
        }
        len += edist(prev, next);
        prev = next;
    }
    Some(len)
}

/// [`link_cost`], with what to keep of the link it found ([`Links`] state): the straight
/// segment ([`Links::CLEAR`]), a pixel path ([`Links::LOCAL`]: found again when needed,
/// without testing it), or none.
pub(super) fn link<C: Clearance>(
    cs: &C,
    p: Point,
    q: Point,
    win: Win,
    path: &mut [u8; LOCAL_PIXELS],
) -> (u16, Option<f32>) {
    if clear(cs, p, q) {
        return (Links::CLEAR, Some(edist(p, q)));
    }
    match local_link(cs, p, q, win, path) {
        Some(len) => (Links::LOCAL, Some(len)),
        None => (Links::NONE, None),
    }
}

impl Win {
    pub(super) fn centre(&self, i: u8) -> Point {
        let i = i as i32;
        Point::new((self.x0 + i % self.w) as f32 + 0.5, (self.y0 + i / self.w) as f32 + 0.5)
    }
}

/// Breadth-first search (8-connected, free pixels) inside `win` from `p`'s pixel to `q`'s;
/// writes the pixel path (both ends included) into `path` and returns its length.
#[inline(never)] // its window buffers (576 B) in a frame of their own, not the router's (the 1 KiB budget)
pub(super) fn local_path<C: Clearance>(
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
    // the window's free pixels, a row of them at a time (the window lies inside the map)
    let mut free = [0u64; LOCAL_PIXELS / 64];
    for y in win.y0..win.y0 + win.h {
        let m = cs.free_bits(win.x0, y, win.w as usize);
        let o = idx(win.x0, y);
        free[o / 64] |= m << (o % 64);
        if o % 64 + win.w as usize > 64 {
            free[o / 64 + 1] |= m >> (64 - o % 64);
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
