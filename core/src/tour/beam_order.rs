//! The paper's beam order: lines in beam order, each snaked from the end nearer the current
//! position (the boustrophedon).

use super::*;

/// The beam-order construction: segments sorted by line, then along the beam direction (the
/// sorted indices live in a caller buffer), and the sweep (first or last line first) with the
/// smaller Euclidean length.
pub(super) struct BeamOrder {
    pub(super) dir: Point,
    pub(super) descending: bool,
}

impl BeamOrder {
    /// Sorts the segments into `buf[..n]` and picks the sweep.
    pub(super) fn new(ends: &Ends, buf: &mut [u32]) -> Self {
        let segs = ends.segs;
        let n = segs.len();
        // Beam direction: the segments' directions, made to agree with the first one.
        let mut dir = Point::new(0.0, 0.0);
        for s in segs {
            let d = s.b.sub(s.a);
            dir = if d.dot(dir) < 0.0 { dir.sub(d) } else { dir.add(d) };
        }
        if dir.dot(dir) <= 0.0 {
            dir = Point::new(1.0, 0.0);
        }
        let proj = |i: u32| {
            let s = &segs[i as usize];
            s.a.add(s.b).scale(0.5).dot(dir)
        };
        let order = &mut buf[..n];
        for (i, o) in order.iter_mut().enumerate() {
            *o = i as u32;
        }
        order.sort_unstable_by(|&i, &j| {
            let (li, lj) = (segs[i as usize].line, segs[j as usize].line);
            li.cmp(&lj).then(proj(i).total_cmp(&proj(j))).then(i.cmp(&j))
        });
        let mut best = (f32::MAX, false);
        for descending in [false, true] {
            let mut len = 0.0f32;
            Self { dir, descending }.walk(ends, buf, |p, q, _| len += ends.lb(p, q));
            if len < best.0 {
                best = (len, descending);
            }
        }
        Self { dir, descending: best.1 }
    }

    /// Walks the lines of `buf[..n]` in sweep order, each in the direction whose first entry is
    /// nearer the current position; calls `visit(previous exit, entry, k)` for the k-th visit.
    pub(super) fn walk(&self, ends: &Ends, buf: &[u32], mut visit: impl FnMut(u32, u32, usize)) {
        let segs = ends.segs;
        let n = segs.len();
        let order = &buf[..n];
        let dir = self.dir;
        let mut cur = ends.start_id();
        let mut k = 0usize;
        // Line groups: `[lo, hi)` runs of equal `line`, taken from either end.
        let line = |k: usize| segs[order[k] as usize].line;
        let mut done = 0usize;
        while done < n {
            let (lo, hi) = if self.descending {
                let hi = n - done;
                let mut lo = hi - 1;
                while lo > 0 && line(lo - 1) == line(hi - 1) {
                    lo -= 1;
                }
                (lo, hi)
            } else {
                let lo = done;
                let mut hi = lo + 1;
                while hi < n && line(hi) == line(lo) {
                    hi += 1;
                }
                (lo, hi)
            };
            done += hi - lo;
            // Entry of a segment driven along +dir is its end with the smaller projection.
            let entry = |i: u32, forward: bool| {
                let s = &segs[i as usize];
                let a_first = s.a.dot(dir) <= s.b.dot(dir);
                if a_first == forward {
                    2 * i
                } else {
                    2 * i + 1
                }
            };
            let pc = ends.pt(cur);
            let forward = pc.dist2(ends.pt(entry(order[lo], true)))
                <= pc.dist2(ends.pt(entry(order[hi - 1], false)));
            for step in 0..hi - lo {
                let i = if forward { order[lo + step] } else { order[hi - 1 - step] };
                let en = entry(i, forward);
                visit(cur, en, k);
                cur = en ^ 1;
                k += 1;
            }
        }
    }
}
