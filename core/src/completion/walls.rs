//! Wall pieces: passes joining the same-side ends of lanes on neighbouring lines, and the
//! region's boundary pieces, chosen greedily by uncovered pixels gained per pixel driven.

use crate::build::{lane_spacing, Buffers, Scene};
use crate::completion::coverage::{count_uncovered_capsule, rasterize_path};
use crate::completion::nearest::{index_path, nearest_indexed};
use crate::error::{Buffer, CapacityError};
use crate::grid::cspace::shift_clear;
use crate::path::Waypoint;
use crate::tour::Item;

/// Wall pieces with a gain below this many pixels are not worth a pass.
pub(crate) const MIN_WALL_GAIN: u32 = 4;
/// Longest wall piece, in line spacings.
pub(crate) const MAX_WALL_PIECE: f32 = 3.0;

/// Greedy (lazy) selection of wall pieces by uncovered pixels gained per pixel driven, until
/// `need` pixels are gained or no piece gains enough. Candidates join the same-side ends of main
/// segments on neighbouring lines when the straight piece between them is collision-free.
#[inline(never)] // a frame of its own, not its caller's (the Cortex-M budget of 1 KiB a frame)
pub(crate) fn add_wall_pieces(
    scene: &Scene,
    bufs: &mut Buffers,
    n_main: usize,
    n: usize,
    path: &[Waypoint],
    need: &mut u64,
) -> usize {
    let cap = bufs.segs.len();
    let limit = MAX_WALL_PIECE * lane_spacing(scene.b);
    let (mut m, mut lost) = (n, 0usize);
    let mut i = 0;
    while i < n_main {
        let line = bufs.segs[i].line;
        let mut j = i;
        while j < n_main && bufs.segs[j].line == line {
            j += 1;
        }
        let mut k = j;
        while k < n_main && bufs.segs[k].line == line + 1 {
            k += 1;
        }
        for s in i..j {
            for t in j..k {
                let (p, q) = (bufs.segs[s], bufs.segs[t]);
                for (e1, e2) in [(p.a, q.a), (p.b, q.b)] {
                    let d = e1.dist(e2);
                    if d > 0.5 && d <= limit {
                        if let Some((a, b)) = shift_clear(&scene.space, e1, e2) {
                            if m < cap {
                                bufs.segs[m] = Item::wall(a, b);
                                m += 1;
                            } else {
                                lost += 1; // counted, for the shortfall
                            }
                        }
                    }
                }
            }
        }
        i = j;
    }
    let lane_pieces = m;
    for (k, &piece) in scene.border.iter().enumerate() {
        if m >= cap {
            lost += scene.border.len() - k;
            break;
        }
        bufs.segs[m] = piece;
        m += 1;
    }
    if lost > 0 {
        bufs.shortfall.note(CapacityError {
            buffer: Buffer::Items,
            needed: m + lost,
            capacity: cap,
        });
    }
    // lazy greedy: cached gains only shrink as coverage grows; the cost of a piece is its
    // length plus the way to and from the path (zero for the lane-end pieces)
    // gains in the order scratch's first `count` words, costs in the next `count`, then their
    // ratios
    // (the room of the nominal scratch: a lean one holds three words an item slot)
    let count = (m - n).min(bufs.order_room / 4);
    debug_assert!(3 * count <= bufs.order_scratch.len());
    {
        let (head, index_words) = bufs.order_scratch.split_at_mut(2 * count);
        let index = index_path(&scene.coverable, path, index_words);
        for c in 0..count {
            let s = bufs.segs[n + c];
            head[c] = count_uncovered_capsule(&scene.coverable, &bufs.cover, s.a, s.b, scene.r);
            let approach = if n + c < lane_pieces {
                0.0
            } else {
                nearest_indexed(&index, path, s.a, 1).0 + nearest_indexed(&index, path, s.b, 1).0
            };
            head[count + c] = (s.length() + approach + 1.0).to_bits();
        }
    }
    // gain per cost of each candidate, kept after the costs (the index is done with): the
    // selection compares them again and again (O(count^2)), each a division before
    let ratio = |w: &[u32], c: usize| w[c] as f32 / f32::from_bits(w[count + c]);
    for c in 0..count {
        bufs.order_scratch[2 * count + c] = ratio(bufs.order_scratch, c).to_bits();
    }
    let kept_ratio = |w: &[u32], c: usize| f32::from_bits(w[2 * count + c]);
    let mut kept = 0usize;
    while *need > 0 && kept < count {
        let w = &mut *bufs.order_scratch;
        let mut best = kept;
        for c in kept + 1..count {
            if kept_ratio(w, c) > kept_ratio(w, best) {
                best = c;
            }
        }
        let s = bufs.segs[n + best];
        let g = count_uncovered_capsule(&scene.coverable, &bufs.cover, s.a, s.b, scene.r);
        w[best] = g;
        w[2 * count + best] = ratio(w, best).to_bits();
        let rb = kept_ratio(w, best);
        if g < MIN_WALL_GAIN {
            // re-evaluated below the bar; is it still the best? if so nothing is worth it
            let still_best = (kept..count).all(|c| c == best || kept_ratio(w, c) <= rb);
            if still_best {
                break;
            }
            continue;
        }
        let still_best = (kept..count).all(|c| c == best || kept_ratio(w, c) <= rb + 1e-6);
        if !still_best {
            continue;
        }
        rasterize_path(&mut bufs.cover, [s.a, s.b].into_iter(), scene.r);
        *need = need.saturating_sub(u64::from(g));
        bufs.segs.swap(n + kept, n + best);
        for at in [0, count, 2 * count] {
            w.swap(at + kept, at + best);
        }
        kept += 1;
    }
    n + kept
}
