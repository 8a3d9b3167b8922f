//! Greedy construction: from the current position, the nearest end of an unvisited segment.

use super::*;

/// Greedy construction into `tour`: from the current position, the nearest (Euclid) end of an
/// unvisited segment, from the neighbour list, else by a scan of the unvisited segments (whole
/// visited words skipped). Only the chosen links are priced; returns the exact cost.
pub(super) fn greedy<F: FnMut(Point, Point) -> f32>(
    ctx: &mut Costs<F>,
    neigh: &Neighbours,
    visited: &mut [u32],
    tour: &mut [u32],
) -> f32 {
    let n = ctx.ends.segs.len();
    visited.fill(0);
    let is_visited = |v: &[u32], id: u32| (v[(id / 2) as usize / 32] >> ((id / 2) % 32)) & 1 == 1;
    let mut cur = ctx.ends.start_id();
    tour[0] = cur;
    let mut total = 0.0f64;
    for k in 0..n {
        let near = neigh.of(cur).find(|&c| c != ctx.ends.start_id() && !is_visited(visited, c));
        let c = near.unwrap_or_else(|| {
            let pc = ctx.ends.pt(cur);
            let mut best = (f32::MAX, NONE);
            for (wi, &w) in visited.iter().enumerate() {
                let mut free = !w;
                while free != 0 {
                    let seg = wi * 32 + free.trailing_zeros() as usize;
                    free &= free - 1;
                    if seg >= n {
                        break;
                    }
                    for id in [2 * seg as u32, 2 * seg as u32 + 1] {
                        let d = pc.dist2(ctx.ends.pt(id));
                        if d < best.0 {
                            best = (d, id);
                        }
                    }
                }
            }
            best.1
        });
        total += ctx.c(cur, c);
        tour[2 * k + 1] = c;
        tour[2 * k + 2] = c ^ 1;
        visited[(c / 2) as usize / 32] |= 1 << ((c / 2) % 32);
        cur = c ^ 1;
    }
    total as f32
}
