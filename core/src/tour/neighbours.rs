//! Neighbour lists: the nearest ends of every end, found through a uniform grid.

use super::*;

/// Neighbour lists: the [`NEIGHBOURS`] nearest ends of every end (itself and its segment mate
/// excluded), nearest first, [`NEIGHBOURS`] `u16` end ids an end in `neigh` (unused places
/// [`NO_NEIGHBOUR`]); found through a uniform grid of about `e / 2` cells built in `buf` (at
/// least `2 e` words).
pub(super) fn build_neighbours(ends: &Ends, buf: &mut [u32], neigh: &mut [u16]) {
    let e = ends.e;
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for id in 0..e as u32 {
        let p = ends.pt(id);
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let mut g = 1usize;
    while 2 * g * g < e {
        g += 1;
    }
    while g > 1 && g * g + 1 > e {
        g -= 1; // the grid and the sorted ids must fit in `buf` (2 e words)
    }
    let cw = ((x1 - x0) / g as f32).max(1e-3);
    let ch = ((y1 - y0) / g as f32).max(1e-3);
    let cell_of = |p: Point| {
        let cx = (((p.x - x0) / cw).max(0.0) as usize).min(g - 1);
        let cy = (((p.y - y0) / ch).max(0.0) as usize).min(g - 1);
        (cx, cy)
    };
    // Counting sort of the ends by cell: `start[c]..start[c + 1]` index `items`
    // (g * g + 1 + e <= 2 e words).
    let (start, items) = buf.split_at_mut(g * g + 1);
    let items = &mut items[..e];
    start.fill(0);
    for id in 0..e as u32 {
        let (cx, cy) = cell_of(ends.pt(id));
        start[cy * g + cx + 1] += 1;
    }
    for c in 0..g * g {
        start[c + 1] += start[c];
    }
    for id in 0..e as u32 {
        let (cx, cy) = cell_of(ends.pt(id));
        let c = cy * g + cx;
        items[start[c] as usize] = id; // start[c]: next free slot of cell c in this pass
        start[c] += 1;
    }
    for c in (1..=g * g).rev() {
        start[c] = start[c - 1];
    }
    start[0] = 0;
    let cell_min = cw.min(ch);
    for q in 0..e as u32 {
        let pq = ends.pt(q);
        let mate = if q == ends.start_id() { NONE } else { q ^ 1 };
        let mut best = [(f32::MAX, NONE); NEIGHBOURS];
        let mut count = 0;
        let (qx, qy) = cell_of(pq);
        let mut r = 0usize;
        loop {
            let (ylo, yhi) = (qy.saturating_sub(r), (qy + r).min(g - 1));
            let (xlo, xhi) = (qx.saturating_sub(r), (qx + r).min(g - 1));
            for cy in ylo..=yhi {
                // Ring cells only: whole edge rows, else the two edge columns (when in the grid).
                let edge_row = cy + r == qy || cy == qy + r;
                let (left, right) = (qx.checked_sub(r), (qx + r < g).then_some(qx + r));
                let mut visit = |cx: usize| {
                    let c = cy * g + cx;
                    for &id in &items[start[c] as usize..start[c + 1] as usize] {
                        if id == q || id == mate {
                            continue;
                        }
                        let d = pq.dist2(ends.pt(id));
                        if count < NEIGHBOURS {
                            best[count] = (d, id);
                            count += 1;
                        } else if d < best[NEIGHBOURS - 1].0 {
                            best[NEIGHBOURS - 1] = (d, id);
                        } else {
                            continue;
                        }
                        let mut k = count - 1;
                        while k > 0 && best[k].0 < best[k - 1].0 {
                            best.swap(k, k - 1);
                            k -= 1;
                        }
                    }
                };
                if edge_row {
                    (xlo..=xhi).for_each(&mut visit);
                } else {
                    if let Some(l) = left {
                        visit(l);
                    }
                    if let Some(rc) = right.filter(|&rc| Some(rc) != left) {
                        visit(rc);
                    }
                }
            }
            let reach = r as f32 * cell_min;
            if (count == NEIGHBOURS && best[NEIGHBOURS - 1].0 <= reach * reach) || r >= g {
                break;
            }
            r += 1;
        }
        let row = &mut neigh[q as usize * NEIGHBOURS..(q as usize + 1) * NEIGHBOURS];
        for (slot, &(_, id)) in row.iter_mut().zip(&best) {
            *slot = if id == NONE { NO_NEIGHBOUR } else { id as u16 };
        }
    }
}

/// An unused place of a neighbour list.
pub(super) const NO_NEIGHBOUR: u16 = u16::MAX;

/// Neighbour lists: [`NEIGHBOURS`] `u16` end ids an end, nearest first.
pub(super) struct Neighbours<'s> {
    pub(super) ids: &'s [u16],
}

impl Neighbours<'_> {
    /// The neighbours of end `q`, nearest first.
    #[inline]
    pub(super) fn of(&self, q: u32) -> impl Iterator<Item = u32> + '_ {
        let row = &self.ids[q as usize * NEIGHBOURS..(q as usize + 1) * NEIGHBOURS];
        row.iter().take_while(|&&id| id != NO_NEIGHBOUR).map(|&id| u32::from(id))
    }
}
