//! The raw route and its shortening: line-of-sight jumps, then bends slid onto the corners.

use super::grid::{local_path, Grid, Win};
use super::search::Search;
use super::*;

/// Raw route points kept in the (no longer needed) heap area, packed as `f32` bit pairs.
pub(super) struct RawPoints<'s> {
    pub(super) buf: &'s mut [u64],
    pub(super) len: usize,
}

impl RawPoints<'_> {
    pub(super) fn get(&self, i: usize) -> Point {
        let e = self.buf[i];
        Point::new(f32::from_bits((e >> 32) as u32), f32::from_bits(e as u32))
    }

    pub(super) fn set(&mut self, i: usize, p: Point) {
        self.buf[i] = (u64::from(p.x.to_bits()) << 32) | u64::from(p.y.to_bits());
    }

    /// Appends `p` (every raw leg is clear); compresses by line of sight when full.
    pub(super) fn push<C: Clearance>(&mut self, cs: &C, p: Point) -> Result<(), RouteError> {
        if self.len > 0 && self.get(self.len - 1) == p {
            return Ok(());
        }
        if self.len == self.buf.len() {
            self.compress(cs);
            CapacityError::check(Buffer::RoutePoints, self.len + 8, self.buf.len())
                .map_err(RouteError::Capacity)?;
        }
        self.set(self.len, p);
        self.len += 1;
        Ok(())
    }

    /// Line-of-sight shortening in place: from each kept point jump to a far visible later
    /// point, found by exponential then binary search (`O(log n)` checks per kept point). Every
    /// new leg is checked with `segment_clear`; the first and last points stay.
    pub(super) fn compress<C: Clearance>(&mut self, cs: &C) {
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

/// Appends the points after `p` of the leg(s) `p -> q` chosen by [`super::grid::link_cost`] (ending with `q`).
/// `blocked`: the straight segment is known not to be clear ([`Links::LOCAL`]), so it is not
/// tested again.
pub(super) fn emit_link<C: Clearance>(
    cs: &C,
    (p, q): (Point, Point),
    blocked: bool,
    win: Option<Win>,
    path: &mut [u8; LOCAL_PIXELS],
    raw: &mut RawPoints,
) -> Result<(), RouteError> {
    if blocked || !clear(cs, p, q) {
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
/// `kept`: the links and representatives the router keeps (empty: none kept); a link kept as
/// tested clear is not tested again.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(super) fn reconstruct<C: Clearance>(
    cs: &C,
    grid: &Grid,
    st: &mut Search,
    kept: (&[u16], &mut [u8]),
    last: usize,
    (a, b): (Point, Point),
    out: &mut RoutePath,
) -> Result<f32, RouteError> {
    let (links, reps) = kept;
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
            emit_link(cs, (rc, b), false, win, &mut lpath, &mut raw)?;
            break;
        }
        steps += 1;
        if !(1..=8).contains(&code) || steps > grid.cells {
            return Err(RouteError::Unreachable);
        }
        let d = (code - 1) as usize;
        let (cx, cy) = grid.xy(cur);
        let next = (cy + DIRS[d].1) as usize * grid.gw + (cx + DIRS[d].0) as usize;
        let rn = Links::rep(grid, cs, reps, next).ok_or(RouteError::Unreachable)?;
        let ends = [grid.ca, grid.cb];
        let kept = if !links.is_empty() && !ends.contains(&cur) && !ends.contains(&next) {
            Links::get(links, cur, d)
        } else {
            Links::UNKNOWN
        };
        if kept == Links::CLEAR {
            raw.push(cs, rn)?; // what `emit_link` does after testing it clear
        } else {
            let win = grid.window(rc, rn, cur, next);
            emit_link(cs, (rc, rn), kept == Links::LOCAL, win, &mut lpath, &mut raw)?;
        }
        cur = next;
        rc = rn;
    }
    raw.compress(cs);
    out.clear();
    CapacityError::check(Buffer::RoutePoints, raw.len, out.capacity())
        .map_err(RouteError::Capacity)?;
    for i in 0..raw.len {
        let _ = out.push(raw.get(i)); // room checked
    }
    Ok(refine(cs, out))
}

/// Rounds of bend sliding in [`refine`].
pub(super) const REFINE_ROUNDS: usize = 2;
/// Resolution (px) of the bend slides.
pub(super) const REFINE_STEP: f32 = 0.5;

/// Post-processing of a clear polyline: farthest line-of-sight jumps, then each bend slid along
/// its legs as far as the other leg stays clear, which moves bends onto the obstacle corners. Every accepted move keeps all legs clear and never lengthens
/// the route. Returns the length.
pub(super) fn refine<C: Clearance>(cs: &C, out: &mut RoutePath) -> f32 {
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
                    // sampling differs. (The moved leg is the one `ok` last passed: `nv` is
                    // that point, bit for bit, and the test is not repeated.)
                    let d = p.dist(v) + v.dist(n) - p.dist(nv) - nv.dist(n);
                    let unchanged_clear =
                        || if toward_p { clear(cs, p, nv) } else { clear(cs, nv, n) };
                    if d > 0.0 && unchanged_clear() {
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
pub(super) fn shortcut<C: Clearance>(cs: &C, out: &mut RoutePath) {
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
