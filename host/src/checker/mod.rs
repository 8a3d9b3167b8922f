//! An independent checker of a coverage path: collisions and coverage, computed on the pixel
//! grid with none of the core planner's code.
//!
//! Geometry: pixel `(c, r)` is the unit square `[c, c+1] x [r, r+1]`; everything outside the map
//! counts as obstacle. The robot is a disc of diameter `w`; its centre must keep the clearance
//! `r = w / 2 + margin` from every obstacle square.
//!
//! - **Collision** (exact, no forgiveness): each leg of the path is cut into pieces of at most
//!   [`PIECE_PX`]; for every obstacle square that can come within `r` of a piece, the exact
//!   distance between the piece (a segment) and the square is taken. A piece closer than
//!   `r - FLOAT_ROUNDING_PX` to any square, or to the outside of the map, is a violation; the
//!   report gives the least clearance of the whole path, where it is, and the largest overlap.
//! - **C-space**: pixels whose centre is at least `r` from every obstacle square.
//! - **Covered**: free pixels whose centre is within `w / 2` of the path.
//! - **Coverable**: free pixels whose centre is within `w / 2` of the centre of a c-space pixel
//!   of the start's region (the 8-connected c-space component holding the start's pixel) that
//!   clears the obstacles by `r + rho`, or within `w / 2 - rho` of any centre of that region,
//!   where `rho = r - sqrt(r^2 - 1/2)` is the ripple of the clearance boundary along a 45 degree
//!   pixel staircase: the pixels along an oblique wall that only a position inside that ripple
//!   (a cusp between two rounded pixel corners) reaches are not counted.
//! - **Coverage** = covered ∧ coverable / coverable.

use crate::maps::Map;

/// Longest piece of a leg measured at once, pixels.
pub const PIECE_PX: f64 = 4.0;

/// Clearance shortfall allowed for the rounding of `f32` coordinates, pixels: a collision is
/// any point of the path closer than `r - FLOAT_ROUNDING_PX` to an obstacle square.
pub const FLOAT_ROUNDING_PX: f64 = 1e-3;

/// At most this many violations are listed (all are counted).
pub const MAX_LISTED_VIOLATIONS: usize = 32;

/// A piece of the path that comes too close to an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// The point of the piece nearest the obstacle, pixels.
    pub at: (f64, f64),
    /// Its distance to the nearest obstacle square (0 inside an obstacle or outside the map).
    pub clearance_px: f64,
    /// Index of the leg (waypoint `leg` to `leg + 1`) the piece lies on.
    pub leg: usize,
}

/// What the checker found.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    /// Robot diameter, pixels.
    pub robot_width_px: f64,
    /// Safety margin, pixels.
    pub margin_px: f64,
    /// Clearance every point of the path must keep: `w / 2 + margin`, pixels.
    pub required_clearance_px: f64,
    /// Least exact clearance of any point of the path, pixels (capped at `r + 2`).
    pub min_clearance_px: f64,
    /// Where the path comes closest to an obstacle (or the map border), pixels.
    pub min_clearance_at: (f64, f64),
    /// The leg on which it does.
    pub min_clearance_leg: usize,
    /// How deep the body (with its margin) reaches into an obstacle at worst: `max(0, r -
    /// min_clearance)`, pixels.
    pub max_overlap_px: f64,
    /// Number of pieces measured.
    pub samples: usize,
    /// Number of pieces closer than `r - FLOAT_ROUNDING_PX` to an obstacle.
    pub violation_count: usize,
    /// The first [`MAX_LISTED_VIOLATIONS`] violations.
    pub violations: Vec<Violation>,
    /// Free pixels of the map.
    pub free_px: usize,
    /// C-space pixels of the whole map.
    pub cspace_px: usize,
    /// Whether the start's pixel (or one within 2 px) is in the c-space.
    pub start_in_cspace: bool,
    /// Coverable free pixels of the start's c-space region.
    pub coverable_px: usize,
    /// Free pixels within `w / 2` of the path.
    pub covered_px: usize,
    /// Free pixels both covered and coverable.
    pub covered_coverable_px: usize,
    /// Free pixels that are not coverable.
    pub unreachable_px: usize,
    /// `covered_coverable_px / coverable_px * 100` (0 when nothing is coverable, e.g. the start
    /// is not in the c-space).
    pub coverage_pct: f64,
}

impl CheckReport {
    /// `true` when no point of the path comes closer than the required clearance (less the
    /// float rounding) to an obstacle.
    pub fn collision_free(&self) -> bool {
        self.violation_count == 0
    }
}

/// Per-pixel results, for pictures.
#[derive(Clone, Debug, PartialEq)]
pub struct Masks {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Free pixels within `w / 2` of the path (row-major).
    pub covered: Vec<bool>,
    /// Coverable free pixels of the start's c-space region (row-major).
    pub coverable: Vec<bool>,
}

/// Checks `path` (pixels, waypoint 0 the start) for a robot of diameter `robot_width_px` with a
/// safety margin of `margin_px` on `map`.
pub fn check(map: &Map, robot_width_px: f64, margin_px: f64, path: &[(f64, f64)]) -> CheckReport {
    check_with_masks(map, robot_width_px, margin_px, path).0
}

/// The ripple of the clearance boundary along a 45 degree staircase of pixel squares at
/// clearance `r`: the distance by which the cusp between two rounded corners (corners one
/// diagonal step apart) reaches beyond the circles' closest points, `r - sqrt(r^2 - 1/2)`.
pub fn staircase_ripple_px(r: f64) -> f64 {
    if r * r > 0.5 {
        r - (r * r - 0.5).sqrt()
    } else {
        r
    }
}

/// [`check`], also returning the covered and coverable masks.
pub fn check_with_masks(
    map: &Map,
    robot_width_px: f64,
    margin_px: f64,
    path: &[(f64, f64)],
) -> (CheckReport, Masks) {
    let (w, h) = (map.width(), map.height());
    let body = robot_width_px / 2.0;
    let r = body + margin_px.max(0.0);
    let clearance = centre_clearance(map, r + 3.0 + PIECE_PX);
    let cspace: Vec<bool> = (0..w * h).map(|i| map.free()[i] && clearance[i] >= r).collect();

    // Collision: exact, piece by piece.
    let obstacles = ObstacleSquares::new(map);
    let mut worst =
        Closest { clearance: r + 2.0, at: path.first().copied().unwrap_or((0.0, 0.0)), leg: 0 };
    let mut samples = 0;
    let mut violations = Vec::new();
    let mut violation_count = 0;
    let mut test = |a: (f64, f64), b: (f64, f64), leg: usize| {
        samples += 1;
        let c = obstacles.closest(a, b, r + 2.0, &clearance);
        if c.clearance < worst.clearance {
            worst = Closest { leg, ..c };
        }
        if c.clearance < r - FLOAT_ROUNDING_PX {
            violation_count += 1;
            if violations.len() < MAX_LISTED_VIOLATIONS {
                violations.push(Violation { at: c.at, clearance_px: c.clearance, leg });
            }
        }
    };
    if path.len() == 1 {
        test(path[0], path[0], 0);
    }
    for (leg, s) in path.windows(2).enumerate() {
        let (a, b) = (s[0], s[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let n = (len / PIECE_PX).ceil().max(1.0) as usize;
        let at = |i: usize| {
            let t = i as f64 / n as f64;
            (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
        };
        for i in 0..n {
            test(if i == 0 { a } else { at(i) }, if i + 1 == n { b } else { at(i + 1) }, leg);
        }
    }
    if path.is_empty() {
        worst.clearance = 0.0;
    }

    // Covered.
    let mut covered = vec![false; w * h];
    if path.len() == 1 {
        stamp_capsule(&mut covered, w, h, path[0], path[0], body);
    }
    for s in path.windows(2) {
        stamp_capsule(&mut covered, w, h, s[0], s[1], body);
    }
    for (c, &f) in covered.iter_mut().zip(map.free()) {
        *c &= f;
    }

    // Coverable: the start's 8-connected c-space region; free pixels within w/2 - rho of it.
    let seed = path.first().and_then(|&p| nearest_cspace(&cspace, w, h, p, 2));
    let mut region = vec![false; w * h];
    if let Some(s) = seed {
        flood8(&cspace, w, h, s, &mut region);
    }
    let ripple = staircase_ripple_px(r);
    let robust: Vec<bool> =
        region.iter().zip(&clearance).map(|(&g, &c)| g && c >= r + ripple).collect();
    let near_any = within_of_centres(&region, w, h, (body - ripple).max(0.0));
    let near_robust = within_of_centres(&robust, w, h, body);
    let coverable: Vec<bool> =
        (0..w * h).map(|i| (near_any[i] || near_robust[i]) && map.free()[i]).collect();

    let count = |v: &[bool]| v.iter().filter(|&&b| b).count();
    let free_px = map.free_px();
    let coverable_px = count(&coverable);
    let covered_px = count(&covered);
    let covered_coverable_px = covered.iter().zip(&coverable).filter(|(&a, &b)| a && b).count();
    let coverage_pct = if coverable_px == 0 {
        0.0
    } else {
        covered_coverable_px as f64 * 100.0 / coverable_px as f64
    };
    let report = CheckReport {
        robot_width_px,
        margin_px,
        required_clearance_px: r,
        min_clearance_px: worst.clearance,
        min_clearance_at: worst.at,
        min_clearance_leg: worst.leg,
        max_overlap_px: (r - worst.clearance).max(0.0),
        samples,
        violation_count,
        violations,
        free_px,
        cspace_px: count(&cspace),
        start_in_cspace: seed.is_some(),
        coverable_px,
        covered_px,
        covered_coverable_px,
        unreachable_px: free_px - coverable_px,
        coverage_pct,
    };
    (report, Masks { width: w, height: h, covered, coverable })
}

/// The point of a piece of path nearest an obstacle, and how near.
#[derive(Clone, Copy, Debug)]
struct Closest {
    clearance: f64,
    at: (f64, f64),
    leg: usize,
}

/// The obstacle squares of a map, for exact distances from segments.
struct ObstacleSquares<'m> {
    map: &'m Map,
}

impl<'m> ObstacleSquares<'m> {
    fn new(map: &'m Map) -> Self {
        Self { map }
    }

    /// The least distance from the segment `a`-`b` to an obstacle square or to the outside of
    /// the map, and the segment's point where it is attained, when it is below `cap`; pieces
    /// that the centre clearances show to be farther than `cap` are not measured.
    fn closest(&self, a: (f64, f64), b: (f64, f64), cap: f64, centre: &[f64]) -> Closest {
        let (w, h) = (self.map.width() as f64, self.map.height() as f64);
        let mut best = Closest { clearance: cap, at: a, leg: 0 };
        // the outside of the map: the distance to it is least at an end of the segment
        for p in [a, b] {
            let d = p.0.min(p.1).min(w - p.0).min(h - p.1).max(0.0);
            if d < best.clearance {
                best = Closest { clearance: d, at: p, leg: 0 };
            }
        }
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
        // every point of the piece is within len/2 of its middle, and the middle within half a
        // pixel diagonal of its pixel's centre
        let (mx, my) = (mid.0.floor() as i64, mid.1.floor() as i64);
        if self.map.is_free(mx, my) {
            let c = centre[my as usize * self.map.width() + mx as usize];
            if c - std::f64::consts::FRAC_1_SQRT_2 - len / 2.0 >= cap {
                return best;
            }
        }
        let reach = cap + 1.0;
        let x0 = (a.0.min(b.0) - reach).floor() as i64;
        let x1 = (a.0.max(b.0) + reach).ceil() as i64;
        let y0 = (a.1.min(b.1) - reach).floor() as i64;
        let y1 = (a.1.max(b.1) + reach).ceil() as i64;
        for y in y0.max(0)..=y1.min(self.map.height() as i64 - 1) {
            for x in x0.max(0)..=x1.min(self.map.width() as i64 - 1) {
                if self.map.is_free(x, y) {
                    continue;
                }
                let (d, at) = segment_square(a, b, (x as f64, y as f64));
                if d < best.clearance {
                    best = Closest { clearance: d, at, leg: 0 };
                }
            }
        }
        best
    }
}

/// Exact distance between the segment `a`-`b` and the unit square with top-left corner `s`, and
/// the segment's point nearest to the square.
fn segment_square(a: (f64, f64), b: (f64, f64), s: (f64, f64)) -> (f64, (f64, f64)) {
    let (lo, hi) = (s, (s.0 + 1.0, s.1 + 1.0));
    // does the segment enter the square? (clip its parameter range to both slabs)
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut range = (0.0f64, 1.0f64);
    let mut meets = true;
    for (p, d, l, u) in [(a.0, dx, lo.0, hi.0), (a.1, dy, lo.1, hi.1)] {
        if d == 0.0 {
            if p < l || p > u {
                meets = false;
            }
        } else {
            let (t0, t1) = ((l - p) / d, (u - p) / d);
            range.0 = range.0.max(t0.min(t1));
            range.1 = range.1.min(t0.max(t1));
        }
    }
    if meets && range.0 <= range.1 {
        let t = range.0;
        return (0.0, (a.0 + dx * t, a.1 + dy * t));
    }
    // otherwise the least distance is from an end to the square or from a corner to the segment
    let to_square = |p: (f64, f64)| {
        let ex = (lo.0 - p.0).max(p.0 - hi.0).max(0.0);
        let ey = (lo.1 - p.1).max(p.1 - hi.1).max(0.0);
        (ex * ex + ey * ey).sqrt()
    };
    let mut best = (to_square(a), a);
    let db = to_square(b);
    if db < best.0 {
        best = (db, b);
    }
    let len2 = dx * dx + dy * dy;
    for c in [lo, (hi.0, lo.1), (lo.0, hi.1), hi] {
        let t = if len2 > 0.0 {
            (((c.0 - a.0) * dx + (c.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = (a.0 + dx * t, a.1 + dy * t);
        let d = ((c.0 - q.0).powi(2) + (c.1 - q.1).powi(2)).sqrt();
        if d < best.0 {
            best = (d, q);
        }
    }
    best
}

/// For each pixel, the exact distance from its centre to the nearest obstacle square (outside
/// the map counts as obstacle), capped at `cap`.
///
/// Row pass: the horizontal pixel offset to the nearest obstacle in each row; column pass: for
/// each row offset `dy`, the nearest square in that row is the one with the smallest horizontal
/// offset, at distance `hypot(max(0, |dx| - 1/2), max(0, |dy| - 1/2))`.
pub fn centre_clearance(map: &Map, cap: f64) -> Vec<f64> {
    let (w, h) = (map.width(), map.height());
    let big = (w + h + 2) as i64;
    let mut hd = vec![0i64; w * h];
    for y in 0..h {
        let row = &mut hd[y * w..(y + 1) * w];
        let mut last = -1i64; // virtual obstacle left of the map
        for (x, d) in row.iter_mut().enumerate() {
            if !map.is_free(x as i64, y as i64) {
                last = x as i64;
            }
            *d = x as i64 - last;
        }
        let mut next = w as i64; // virtual obstacle right of the map
        for x in (0..w).rev() {
            if !map.is_free(x as i64, y as i64) {
                next = x as i64;
            }
            row[x] = row[x].min(next - x as i64).min(big);
        }
    }
    let reach = (cap + 1.0).ceil() as i64;
    let mut out = vec![cap; w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let mut best = cap;
            for dy in -reach..=reach {
                let yy = y + dy;
                let dx =
                    if yy < 0 || yy >= h as i64 { 0 } else { hd[yy as usize * w + x as usize] };
                best = best.min(centre_to_square(dx, dy.abs()));
            }
            out[y as usize * w + x as usize] = best;
        }
    }
    out
}

/// Distance from a pixel centre to the square `dx` columns and `dy` rows away (both ≥ 0).
#[inline]
fn centre_to_square(dx: i64, dy: i64) -> f64 {
    let a = (dx as f64 - 0.5).max(0.0);
    let b = (dy as f64 - 0.5).max(0.0);
    (a * a + b * b).sqrt()
}

/// Lowers `clearance`, the table [`centre_clearance`] made with `cap` on a map `w` × `h`, for
/// the pixels `added` (indices `y * w + x`) that have become obstacles since: afterwards it is
/// what [`centre_clearance`] gives on the map with them, bit for bit.
///
/// Why it agrees: a pixel's entry is the least of `cap` and the distances to every obstacle
/// square, each by the same formula ([`centre_to_square`], non-decreasing in the offset, so the
/// nearest square of a row gives that row's least); the least over the old squares and the
/// added ones is the least of the old entry and the added squares' distances. A square more
/// than `cap + 1` pixels away in either axis is farther than the cap, so only the added
/// pixels' bounding box grown by that reach is visited: a mark on a 640 × 640 map costs about
/// the box's area times its rows, not the whole map's area times 131 rows (which made a
/// localised mission's map updates most of its time).
pub fn lower_clearance(w: usize, h: usize, added: &[usize], cap: f64, clearance: &mut [f64]) {
    if added.is_empty() || w == 0 || h == 0 {
        return;
    }
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for &i in added {
        let (x, y) = (i % w, i / w);
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let reach = (cap + 1.0).ceil() as usize;
    let (bx0, bx1) = (x0.saturating_sub(reach), (x1 + reach).min(w - 1));
    let bw = bx1 - bx0 + 1;
    // Per row of the added pixels' box, the horizontal offset to the nearest added pixel of
    // that row, over the grown columns (`NONE`: no added pixel in the row).
    const NONE: i64 = i64::MAX;
    let rows = y1 - y0 + 1;
    let mut hd = vec![NONE; rows * bw];
    for &i in added {
        let (x, y) = (i % w, i / w);
        hd[(y - y0) * bw + (x - bx0)] = 0;
    }
    for row in hd.chunks_mut(bw) {
        let mut last = None;
        for (k, d) in row.iter_mut().enumerate() {
            if *d == 0 {
                last = Some(k);
            } else if let Some(l) = last {
                *d = (k - l) as i64;
            }
        }
        let mut next = None;
        for k in (0..bw).rev() {
            if row[k] == 0 {
                next = Some(k);
            } else if let Some(n) = next {
                row[k] = row[k].min((n - k) as i64);
            }
        }
    }
    for y in y0.saturating_sub(reach)..=(y1 + reach).min(h - 1) {
        let (r0, r1) = (y.max(y0 + reach) - reach, (y + reach).min(y1));
        if r0 > r1 {
            continue;
        }
        for x in bx0..=bx1 {
            let i = y * w + x;
            let mut best = clearance[i];
            for yy in r0..=r1 {
                let dx = hd[(yy - y0) * bw + (x - bx0)];
                if dx != NONE {
                    best = best.min(centre_to_square(dx, (yy as i64 - y as i64).abs()));
                }
            }
            clearance[i] = best;
        }
    }
}

/// Marks the pixels whose centre is within `r` of segment `a`-`b`.
fn stamp_capsule(mask: &mut [bool], w: usize, h: usize, a: (f64, f64), b: (f64, f64), r: f64) {
    let y0 = ((a.1.min(b.1) - r - 0.5).floor() as i64).max(0);
    let y1 = ((a.1.max(b.1) + r - 0.5).ceil() as i64).min(h as i64 - 1);
    let x_min = ((a.0.min(b.0) - r - 0.5).floor() as i64).max(0);
    let x_max = ((a.0.max(b.0) + r - 0.5).ceil() as i64).min(w as i64 - 1);
    for y in y0..=y1 {
        let yc = y as f64 + 0.5;
        let Some((lo, hi)) = capsule_row(a, b, r, yc) else { continue };
        let xs = ((lo - 0.5).floor() as i64 - 1).max(x_min);
        let xe = ((hi - 0.5).ceil() as i64 + 1).min(x_max);
        for x in xs..=xe {
            if dist2_point_segment((x as f64 + 0.5, yc), a, b) <= r * r {
                mask[y as usize * w + x as usize] = true;
            }
        }
    }
}

/// The x-interval where the horizontal line `y = yc` meets the capsule of radius `r` around
/// `a`-`b` (a candidate range; callers verify each pixel).
fn capsule_row(a: (f64, f64), b: (f64, f64), r: f64, yc: f64) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for c in [a, b] {
        let dy = yc - c.1;
        if dy.abs() <= r {
            let half = (r * r - dy * dy).sqrt();
            lo = lo.min(c.0 - half);
            hi = hi.max(c.0 + half);
        }
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    if len2 > 0.0 {
        let len = len2.sqrt();
        // u(x) = ((x - ax) dx + (yc - ay) dy) / len2 in [0, 1];
        // v(x) = ((x - ax) dy - (yc - ay) dx) / len in [-r, r].
        let mut ilo = f64::NEG_INFINITY;
        let mut ihi = f64::INFINITY;
        let mut constrain = |slope: f64, offset: f64, min: f64, max: f64| {
            // min <= slope * (x - ax) + offset <= max
            if slope == 0.0 {
                if offset < min || offset > max {
                    ilo = f64::INFINITY;
                }
            } else {
                let p = (min - offset) / slope + a.0;
                let q = (max - offset) / slope + a.0;
                ilo = ilo.max(p.min(q));
                ihi = ihi.min(p.max(q));
            }
        };
        constrain(dx / len2, (yc - a.1) * dy / len2, 0.0, 1.0);
        constrain(dy / len, -(yc - a.1) * dx / len, -r, r);
        if ilo <= ihi {
            lo = lo.min(ilo);
            hi = hi.max(ihi);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

fn dist2_point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a.0 + dx * t, a.1 + dy * t);
    (p.0 - qx).powi(2) + (p.1 - qy).powi(2)
}

/// The c-space pixel nearest to `p` within `radius` pixels (Chebyshev), if any.
fn nearest_cspace(
    cspace: &[bool],
    w: usize,
    h: usize,
    p: (f64, f64),
    radius: i64,
) -> Option<usize> {
    let (cx, cy) = (p.0.floor() as i64, p.1.floor() as i64);
    let mut best: Option<(f64, usize)> = None;
    for y in cy - radius..=cy + radius {
        for x in cx - radius..=cx + radius {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            let i = y as usize * w + x as usize;
            if !cspace[i] {
                continue;
            }
            let d = (x as f64 + 0.5 - p.0).powi(2) + (y as f64 + 0.5 - p.1).powi(2);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// Marks the 8-connected component of `set` holding `seed` (row-major `w` x `h` flags).
pub fn flood8(set: &[bool], w: usize, h: usize, seed: usize, out: &mut [bool]) {
    let mut stack = vec![seed];
    out[seed] = true;
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if set[j] && !out[j] {
                    out[j] = true;
                    stack.push(j);
                }
            }
        }
    }
}

/// Pixels whose centre is within `r` of the centre of a pixel of `set` (row-major `w` x `h`).
pub fn within_of_centres(set: &[bool], w: usize, h: usize, r: f64) -> Vec<bool> {
    let big = (w + h + 2) as i64;
    let mut hd = vec![big; w * h];
    for y in 0..h {
        let row = &mut hd[y * w..(y + 1) * w];
        let mut last = -big;
        for x in 0..w {
            if set[y * w + x] {
                last = x as i64;
            }
            row[x] = x as i64 - last;
        }
        let mut next = 2 * big;
        for x in (0..w).rev() {
            if set[y * w + x] {
                next = x as i64;
            }
            row[x] = row[x].min(next - x as i64);
        }
    }
    let reach = r.floor() as i64;
    let r2 = r * r;
    let mut out = vec![false; w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            out[y as usize * w + x as usize] = (-reach..=reach).any(|dy| {
                let yy = y + dy;
                if yy < 0 || yy >= h as i64 {
                    return false;
                }
                let dx = hd[yy as usize * w + x as usize] as f64;
                dx * dx + (dy * dy) as f64 <= r2
            });
        }
    }
    out
}

#[cfg(test)]
mod tests;
