//! A lower bound on the length of any covering path, tighter than the area bound where thin
//! dead ends of the c-space force the robot to drive in and back out.
//!
//! *The area bound.* A disc of width `w` driven along a path of length `L` sweeps at most
//! `w L + pi (w/2)^2`, so covering `C` needs `L >= (C - pi (w/2)^2) / w` (the efficiency measure
//! of `maps/README.md`).
//!
//! *Method.* Let `Q` be the c-space region (robot centres), `B` a part of it (a *branch*) and
//! `I` the interface between `B` and the rest, of diameter `D`. `O_B` are the coverable pixels
//! farther than `r = w/2` from every point of `Q` outside `B` (only a robot inside `B` covers
//! them) and `X_B` the coverable pixels within `r` of both `B` and the rest. Cut the path at
//! its crossings of `I`: the pieces outside `B`, joined by the straight chords between each
//! excursion's entry and exit (each at most `D`), form one connected curve, which covers every
//! coverable pixel not in `O_B` except those the excursions cover, all in `X_B`:
//! `L_rest + chords >= (C - O_B - X_B - pi r^2) / w`. An excursion that covers a pixel `p` of
//! `O_B` reaches a robot position within `r` of `p`, at distance at least `d_p` from `I`, and
//! comes back: at least `2 d_p`, of which its chord takes back at most `D`. So
//! `L >= (C - O_B - X_B - pi r^2) / w + max(0, 2 max_p d_p - D)`, and for disjoint branches the
//! terms add up (the `O_B` are disjoint; `X_B` may overlap, which only weakens the bound).
//! A path may start in one branch and end in another, where it need not come back: the two
//! largest branch terms are dropped. A branch is used only where its term beats the area its
//! pixels would add, `2 max d - D > (O_B + X_B) / w`: thin dead ends, where the robot's
//! return trip sweeps what it swept going in.
//!
//! Branches are the components of the c-space's thin part (what an opening by a disc of radius
//! `tau` removes: the c-space narrower than `2 tau`), for `tau` in [`THIN_TAUS`] (the best
//! bound is kept; each is a valid bound). At coverage goal `g < 100 %` the path may leave
//! `S = (1 - g) C` pixels: the adversary spends them where they lower the bound most (the
//! deepest pixels of a branch shorten its trip; a pixel elsewhere takes `1/w` off the area
//! term), by an exact dynamic programme over the branches.
//!
//! *Pixels.* The c-space is sampled at pixel centres (exact clearance to the obstacle squares,
//! [`crate::checker::centre_clearance`]), coverable pixels are those within `r` of a sample (the
//! judge's and the checker's definition up to the cusps). Between samples the continuous
//! c-space can reach half a diagonal further, so the bound gives that slack away:
//! `O_B` uses `r +` [`SAMPLE_SLACK_PX`], depths lose twice it and the interface diameter gains
//! twice it. Like the area bound it counts pixels as area.
//!
//! *Measured.* See docs/bench.md ("A tighter lower bound").

use crate::checker::centre_clearance;
use crate::maps::Map;

/// Half a pixel diagonal: how much closer a continuous c-space point can be than the nearest
/// pixel-centre sample.
pub const SAMPLE_SLACK_PX: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Thinness thresholds tried, in units of the robot radius `r`: the c-space narrower than
/// `2 tau` is split into branches.
pub const THIN_TAUS: [f64; 3] = [0.5, 1.0, 1.5];

/// Steps of the skip budget in the dynamic programme (the budget is rounded to this grid in
/// the adversary's favour).
const BUDGET_STEPS: usize = 200;

/// The bounds of one map.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// Coverable pixels (within `r` of the largest c-space region's samples).
    pub coverable_px: usize,
    /// The area bound at full coverage, px.
    pub area_px: f64,
    /// The branch bound at full coverage, px (at least `area_px`).
    pub tight_px: f64,
    /// The area bound at the goal, px.
    pub area_goal_px: f64,
    /// The branch bound at the goal, px.
    pub tight_goal_px: f64,
    /// The goal, percent.
    pub goal_pct: f64,
    /// Branches used (at the best threshold).
    pub branches: usize,
    /// The best threshold, px (`0` when no branch helped).
    pub tau_px: f64,
    /// The most any candidate branch would add before the two are dropped, px (negative: even
    /// the best dead end costs less to drive in and out than its area asks).
    pub best_branch_px: f64,
    /// Measured, not a bound: c-space samples within [`WALL_BAND_PX`] of the c-space's edge
    /// (about its perimeter in px).
    pub edge_samples: usize,
    /// Measured, not a bound: coverable pixels that only robot positions within
    /// [`WALL_BAND_PX`] of the c-space's edge cover (the wall rows: a path must run along the
    /// edge, within that band, to cover them).
    pub wall_only_px: usize,
    /// Measured, not a bound: coverable pixels that a robot tracing the whole edge covers.
    pub edge_covers_px: usize,
}

/// The depth of the band along the c-space's edge the wall figures of [`Bound`] count, px.
pub const WALL_BAND_PX: f64 = 1.0;

/// One branch's figures.
#[derive(Clone, Debug)]
struct Branch {
    owned: usize,
    shared: usize,
    diam: f64,
    /// Depths `d_p` of the owned pixels, less the slack, deepest first.
    depths: Vec<f64>,
}

impl Branch {
    /// The trip term with the `s` deepest owned pixels skipped.
    fn trip(&self, s: usize) -> f64 {
        self.depths.get(s).map_or(0.0, |d| (2.0 * d - self.diam).max(0.0))
    }

    /// What the branch adds to the area bound, its `s` deepest owned pixels skipped: the trip
    /// and the skipped pixels' `1/w` (counted once for all skipped pixels elsewhere), less the
    /// area its pixels no longer add.
    fn net(&self, s: usize, w: f64) -> f64 {
        self.trip(s) + s as f64 / w - (self.owned + self.shared) as f64 / w
    }
}

/// Exact squared Euclidean distance transform of pixel centres to the nearest `set` pixel
/// (Felzenszwalb and Huttenlocher's lower envelope of parabolas, by rows then columns);
/// `f64::INFINITY` where the set is empty.
pub fn edt2(set: &[bool], w: usize, h: usize) -> Vec<f64> {
    let mut g: Vec<f64> = set.iter().map(|&s| if s { 0.0 } else { f64::INFINITY }).collect();
    let n = w.max(h);
    let (mut f, mut d) = (vec![0.0; n], vec![0.0; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
    for y in 0..h {
        f[..w].copy_from_slice(&g[y * w..(y + 1) * w]);
        envelope(&f[..w], &mut d[..w], &mut v, &mut z);
        g[y * w..(y + 1) * w].copy_from_slice(&d[..w]);
    }
    for x in 0..w {
        for y in 0..h {
            f[y] = g[y * w + x];
        }
        envelope(&f[..h], &mut d[..h], &mut v, &mut z);
        for y in 0..h {
            g[y * w + x] = d[y];
        }
    }
    g
}

/// One dimension of [`edt2`]: `d[q] = min_p (q - p)^2 + f[p]` over the finite `f[p]`.
fn envelope(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let mut k: Option<usize> = None;
    for q in 0..f.len() {
        if !f[q].is_finite() {
            continue;
        }
        loop {
            let Some(kk) = k else {
                k = Some(0);
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            };
            let p = v[kk];
            let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
            if s <= z[kk] {
                k = kk.checked_sub(1);
                continue;
            }
            v[kk + 1] = q;
            z[kk + 1] = s;
            z[kk + 2] = f64::INFINITY;
            k = Some(kk + 1);
            break;
        }
    }
    if k.is_none() {
        d.fill(f64::INFINITY);
        return;
    }
    let mut k = 0usize;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let dq = q as f64 - v[k] as f64;
        *out = dq * dq + f[v[k]];
    }
}

/// 8-connected components of `set`: a label per pixel (0 outside the set) and the sizes
/// (index = label - 1).
fn components(set: &[bool], w: usize, h: usize) -> (Vec<u32>, Vec<usize>) {
    let mut label = vec![0u32; w * h];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for s in 0..w * h {
        if !set[s] || label[s] != 0 {
            continue;
        }
        let id = sizes.len() as u32 + 1;
        label[s] = id;
        stack.push(s);
        let mut n = 0;
        while let Some(i) = stack.pop() {
            n += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if set[j] && label[j] == 0 {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(n);
    }
    (label, sizes)
}

/// The coverable pixels the bound counts: free pixels within `w/2` of a pixel-centre sample of
/// the largest c-space region (exact clearance to the obstacle squares).
pub fn coverable(map: &Map, robot_width_px: f64) -> Vec<bool> {
    let (w, h) = (map.width(), map.height());
    let r = robot_width_px / 2.0;
    let clear = centre_clearance(map, r + 1.0);
    let cspace: Vec<bool> = clear.iter().map(|&c| c >= r).collect();
    let (label, sizes) = components(&cspace, w, h);
    let Some(big) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) else {
        return vec![false; w * h];
    };
    let region: Vec<bool> = label.iter().map(|&l| l == big as u32 + 1).collect();
    let d = edt2(&region, w, h);
    (0..w * h).map(|i| map.free()[i] && d[i] <= r * r + 1e-9).collect()
}

/// The bounds of `map` for a robot of width `robot_width_px` (margin 0) at coverage goal
/// `goal_pct` (see the module docs).
pub fn lower_bound(map: &Map, robot_width_px: f64, goal_pct: f64) -> Bound {
    let (w, h) = (map.width(), map.height());
    let r = robot_width_px / 2.0;
    let disc = std::f64::consts::PI * r * r;
    let clear = centre_clearance(map, r * (1.0 + THIN_TAUS[THIN_TAUS.len() - 1]) + 2.0);
    let cspace: Vec<bool> = clear.iter().map(|&c| c >= r).collect();
    let (label, sizes) = components(&cspace, w, h);
    let goal = goal_pct.clamp(0.0, 100.0);
    let empty = Bound {
        coverable_px: 0,
        area_px: 0.0,
        tight_px: 0.0,
        area_goal_px: 0.0,
        tight_goal_px: 0.0,
        goal_pct: goal,
        branches: 0,
        tau_px: 0.0,
        best_branch_px: f64::NEG_INFINITY,
        edge_samples: 0,
        wall_only_px: 0,
        edge_covers_px: 0,
    };
    let Some(big) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) else {
        return empty;
    };
    let region: Vec<bool> = label.iter().map(|&l| l == big as u32 + 1).collect();
    let d_region = edt2(&region, w, h);
    let coverable: Vec<bool> =
        (0..w * h).map(|i| map.free()[i] && d_region[i] <= r * r + 1e-9).collect();
    let c = coverable.iter().filter(|&&b| b).count();
    let skip = ((1.0 - goal / 100.0) * c as f64).floor().max(0.0) as usize;
    let area = ((c as f64 - disc) / robot_width_px).max(0.0);
    let area_goal = (((c - skip.min(c)) as f64 - disc) / robot_width_px).max(0.0);
    // the wall figures: the edge band, what only it covers, what it covers
    let edge: Vec<bool> = (0..w * h).map(|i| region[i] && clear[i] < r + WALL_BAND_PX).collect();
    let deep: Vec<bool> = (0..w * h).map(|i| region[i] && !edge[i]).collect();
    let (d_edge, d_deep) = (edt2(&edge, w, h), edt2(&deep, w, h));
    let r2 = r * r + 1e-9;
    let wall_only = (0..w * h).filter(|&i| coverable[i] && d_deep[i] > r2).count();
    let edge_covers = (0..w * h).filter(|&i| coverable[i] && d_edge[i] <= r2).count();
    let mut best = Bound {
        coverable_px: c,
        area_px: area,
        tight_px: area,
        area_goal_px: area_goal,
        tight_goal_px: area_goal,
        goal_pct: goal,
        branches: 0,
        tau_px: 0.0,
        best_branch_px: f64::NEG_INFINITY,
        edge_samples: edge.iter().filter(|&&e| e).count(),
        wall_only_px: wall_only,
        edge_covers_px: edge_covers,
    };
    for tau in THIN_TAUS.map(|t| t * r) {
        let branches = branches(map, &clear, &region, &coverable, r, tau);
        for b in &branches {
            best.best_branch_px = best.best_branch_px.max(b.net(0, robot_width_px));
        }
        if std::env::var("BOUND_DEBUG").is_ok() {
            for b in &branches {
                eprintln!(
                    "tau {tau}: owned {} shared {} diam {:.1} depth {:.1} trip {:.1}",
                    b.owned,
                    b.shared,
                    b.diam,
                    b.depths.first().copied().unwrap_or(0.0),
                    b.trip(0)
                );
            }
        }
        let used: Vec<&Branch> = branches
            .iter()
            .filter(|b| b.trip(0) > (b.owned + b.shared) as f64 / robot_width_px)
            .collect();
        if used.len() <= 2 {
            continue; // the two best are dropped (the path's start and end may lie in them)
        }
        let full = area + drop_two_best(used.iter().map(|b| b.net(0, robot_width_px)).collect());
        let at_goal = (c as f64 - disc) / robot_width_px + adversary(&used, skip, robot_width_px);
        if full > best.tight_px {
            best.tight_px = full;
            best.branches = used.len();
            best.tau_px = tau;
        }
        best.tight_goal_px = best.tight_goal_px.max(at_goal);
    }
    best
}

/// The sum of `terms` without the two largest.
fn drop_two_best(mut terms: Vec<f64>) -> f64 {
    terms.sort_by(|a, b| b.total_cmp(a));
    terms.iter().skip(2).sum()
}

/// The least the branches can add to `(C - pi r^2) / w` when the path leaves `skip` pixels
/// uncovered: the adversary leaves `s_b` owned pixels of branch `b` (the deepest: its trip
/// shortens) and the rest elsewhere (each takes `1/w` off the area term), and drops two branches
/// (the path's start and end: their pixels count as area again). Returns
/// `min sum_b net_b(s_b) - skip / w` over `sum s_b <= skip`, with `s_b` on a grid of
/// `skip / BUDGET_STEPS` rounded in the adversary's favour: `s_b` in `[j D, (j + 1) D)` counts
/// the trip of `(j + 1) D - 1` skipped and the area of `j D`.
fn adversary(used: &[&Branch], skip: usize, w: f64) -> f64 {
    let step = skip.div_ceil(BUDGET_STEPS).max(1);
    let units = skip / step;
    let inf = f64::INFINITY;
    // dp[k][u]: least sum over the branches so far with k terms dropped, u units spent
    let mut dp = vec![vec![inf; units + 1]; 3];
    dp[0][0] = 0.0;
    for b in used {
        let mut next = vec![vec![inf; units + 1]; 3];
        let most = b.depths.len().div_ceil(step).min(units);
        for k in 0..3 {
            for u in 0..=units {
                let cur = dp[k][u];
                if !cur.is_finite() {
                    continue;
                }
                if k < 2 {
                    next[k + 1][u] = next[k + 1][u].min(cur);
                }
                for j in 0..=most.min(units - u) {
                    let s_hi = ((j + 1) * step - 1).min(skip);
                    let v = cur + b.trip(s_hi) + (j * step) as f64 / w
                        - (b.owned + b.shared) as f64 / w;
                    next[k][u + j] = next[k][u + j].min(v);
                }
            }
        }
        dp = next;
    }
    let least = dp.iter().flatten().copied().fold(inf, f64::min);
    least - skip as f64 / w
}

/// The branches of the c-space region at threshold `tau`.
fn branches(
    map: &Map,
    clear: &[f64],
    region: &[bool],
    coverable: &[bool],
    r: f64,
    tau: f64,
) -> Vec<Branch> {
    let (w, h) = (map.width(), map.height());
    // opening of the region by a disc of radius tau: the centres at depth >= tau, grown by tau
    let core: Vec<bool> = (0..w * h).map(|i| region[i] && clear[i] >= r + tau).collect();
    let d_core = edt2(&core, w, h);
    let thin: Vec<bool> = (0..w * h).map(|i| region[i] && d_core[i] > tau * tau + 1e-9).collect();
    let (label, sizes) = components(&thin, w, h);
    let reach = r + SAMPLE_SLACK_PX;
    let pad = (2.0 * reach).ceil() as i64 + 2;
    let mut boxes = vec![(i64::MAX, i64::MAX, i64::MIN, i64::MIN); sizes.len()];
    for (i, &l) in label.iter().enumerate() {
        if l > 0 {
            let b = &mut boxes[l as usize - 1];
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            *b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
    }
    let mut out = Vec::new();
    for (k, &(bx0, by0, bx1, by1)) in boxes.iter().enumerate() {
        let id = k as u32 + 1;
        let (x0, y0) = ((bx0 - pad).max(0) as usize, (by0 - pad).max(0) as usize);
        let (x1, y1) =
            ((bx1 + pad).min(w as i64 - 1) as usize, (by1 + pad).min(h as i64 - 1) as usize);
        let (ww, wh) = (x1 - x0 + 1, y1 - y0 + 1);
        let at = |x: usize, y: usize| (y0 + y) * w + x0 + x;
        let mut mine = vec![false; ww * wh];
        let mut rest = vec![false; ww * wh];
        let mut iface = vec![false; ww * wh];
        let mut iface_pts = Vec::new();
        for y in 0..wh {
            for x in 0..ww {
                let i = at(x, y);
                mine[y * ww + x] = label[i] == id;
                rest[y * ww + x] = region[i] && label[i] != id;
            }
        }
        for y in 0..wh {
            for x in 0..ww {
                if !mine[y * ww + x] {
                    continue;
                }
                let touches = (-1i64..=1).any(|dy| {
                    (-1i64..=1).any(|dx| {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        nx >= 0
                            && ny >= 0
                            && (nx as usize) < ww
                            && (ny as usize) < wh
                            && rest[ny as usize * ww + nx as usize]
                    })
                });
                if touches {
                    iface[y * ww + x] = true;
                    iface_pts.push((x as f64, y as f64));
                }
            }
        }
        if iface_pts.is_empty() {
            continue; // the whole region is thin: no cut to come back through
        }
        let diam = if iface_pts.len() <= 3000 {
            let mut d2 = 0.0f64;
            for (i, a) in iface_pts.iter().enumerate() {
                for b in &iface_pts[i + 1..] {
                    d2 = d2.max((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2));
                }
            }
            d2.sqrt()
        } else {
            (((bx1 - bx0) as f64).powi(2) + ((by1 - by0) as f64).powi(2)).sqrt()
        } + 2.0 * SAMPLE_SLACK_PX;
        let d_mine = edt2(&mine, ww, wh);
        let d_rest = edt2(&rest, ww, wh);
        let d_iface = edt2(&iface, ww, wh);
        let reach2 = reach * reach + 1e-9;
        let ri = reach.ceil() as i64;
        let (mut owned, mut shared) = (0usize, 0usize);
        let mut depths = Vec::new();
        for y in 0..wh {
            for x in 0..ww {
                let q = y * ww + x;
                if !coverable[at(x, y)] || d_mine[q] > reach2 {
                    continue;
                }
                if d_rest[q] <= reach2 {
                    shared += 1;
                    continue;
                }
                owned += 1;
                // the least distance to the interface of a branch sample that covers it
                let mut dp = f64::INFINITY;
                for dy in -ri..=ri {
                    for dx in -ri..=ri {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        if nx < 0 || ny < 0 || nx as usize >= ww || ny as usize >= wh {
                            continue;
                        }
                        let j = ny as usize * ww + nx as usize;
                        if mine[j] && ((dx * dx + dy * dy) as f64) <= reach2 {
                            dp = dp.min(d_iface[j].sqrt());
                        }
                    }
                }
                if dp.is_finite() {
                    depths.push((dp - 2.0 * SAMPLE_SLACK_PX).max(0.0));
                }
            }
        }
        depths.sort_by(|a, b| b.total_cmp(a));
        out.push(Branch { owned, shared, diam, depths });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_edt2(set: &[bool], w: usize, h: usize) -> Vec<f64> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                (0..w * h)
                    .filter(|&j| set[j])
                    .map(|j| ((j % w) as f64 - x).powi(2) + ((j / w) as f64 - y).powi(2))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    #[test]
    fn edt_is_exact() {
        let (w, h) = (23, 17);
        let mut s = 12345u64;
        for density in [1u64, 5, 30] {
            let set: Vec<bool> = (0..w * h)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    s % 100 < density
                })
                .collect();
            assert_eq!(edt2(&set, w, h), brute_edt2(&set, w, h));
        }
        assert!(edt2(&[false; 6], 3, 2).iter().all(|d| d.is_infinite()));
    }

    /// A room with dead-end corridors `cw` px wide hanging off it.
    fn room_with_dead_ends(corridors: usize, len: usize) -> Map {
        corridor_room(corridors, len, 19)
    }

    fn corridor_room(corridors: usize, len: usize, cw: usize) -> Map {
        let (room_w, room_h) = (40 + corridors * 50, 60);
        let depth = len;
        Map::from_fn(room_w + 4, room_h + depth + 4, |x, y| {
            let in_room = (2..room_w + 2).contains(&x) && (2..room_h + 2).contains(&y);
            let in_corr = (0..corridors).any(|k| {
                let cx = 30 + k * 50;
                (cx..cx + cw).contains(&x) && (room_h + 2..room_h + 2 + depth).contains(&y)
            });
            in_room || in_corr
        })
    }

    #[test]
    fn dead_ends_raise_the_bound_and_open_rooms_do_not() {
        let open = Map::from_fn(200, 120, |x, y| (2..198).contains(&x) && (2..118).contains(&y));
        let b = lower_bound(&open, 17.0, 100.0);
        assert_eq!(b.tight_px, b.area_px, "{b:?}");
        let m = room_with_dead_ends(5, 120);
        let b = lower_bound(&m, 17.0, 100.0);
        assert!(b.tight_px > b.area_px, "{b:?}");
        // each corridor is 19 px wide, its c-space 2 px: driving ~110 px in and back costs 2 a
        // px where its area asks 19/17; three of five count (the path may start and end in two)
        assert!(b.branches >= 5, "{b:?}");
        assert!(b.tight_px - b.area_px > 3.0 * 50.0, "{b:?}");
        // corridors two robot widths wide are covered by going in on one side and out on the
        // other: nothing forced
        let wide = corridor_room(5, 120, 34);
        let b = lower_bound(&wide, 17.0, 100.0);
        assert_eq!(b.tight_px, b.area_px, "{b:?}");
        // leaving pixels out can only lower it, never below the area bound at that goal
        let g = lower_bound(&m, 17.0, 99.0);
        assert!(g.tight_goal_px <= b.tight_px + 1e-9, "{g:?}");
        assert!(g.tight_goal_px >= g.area_goal_px, "{g:?}");
    }

    #[test]
    fn the_bound_stays_below_the_planners_paths() {
        // a lower bound holds for every covering path: the planner's plans of maps with dead
        // ends are at least as long as the bound at the coverage they reach (of the bound's own
        // coverable set)
        use isoc_core::plan::{Approach, PlanParams};
        for (corridors, len) in [(4, 100), (6, 60), (3, 140)] {
            let m = room_with_dead_ends(corridors, len);
            let cov = coverable(&m, 17.0);
            for approach in [Approach::Auto, Approach::Bcdc] {
                let params = PlanParams { robot_width_px: 17.0, approach, ..PlanParams::default() };
                let planned = crate::planner::plan_map(&m, &params).unwrap();
                let pts: Vec<(f64, f64)> = planned
                    .waypoints
                    .iter()
                    .map(|w| (f64::from(w.p.x), f64::from(w.p.y)))
                    .collect();
                let (_, masks) = crate::checker::check_with_masks(&m, 17.0, 0.0, &pts);
                let covered = (0..cov.len()).filter(|&i| cov[i] && masks.covered[i]).count();
                let total = cov.iter().filter(|&&c| c).count();
                let g = 100.0 * covered as f64 / total as f64;
                let b = lower_bound(&m, 17.0, g);
                let len = f64::from(planned.summary.stats.length_px);
                assert!(
                    b.tight_goal_px <= len,
                    "{corridors} x {len}: bound {b:?} over {len} ({g} %)"
                );
                assert!(b.tight_goal_px > b.area_goal_px, "{b:?}");
            }
        }
    }
}
