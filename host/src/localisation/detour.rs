//! Unmapped obstacles: what the IR sensors see and the map lacks is marked in the mission's
//! working copy of the map, and a leg it blocks is driven around it.
//!
//! # Marking
//! At a stop, an IR reading that is sure of an obstacle (even 3σ below its value it reads one
//! within range: [`farthest_mm`]) and whose ray, cast on the map from anywhere within the
//! estimate's uncertainty (origins across 3σ of position sideways, every half pixel, headings
//! 3σ either side), meets no mapped obstacle within that farthest distance plus the
//! uncertainty along it (3σ of position, 3σ of heading at that reach) and a pixel, sees
//! something the map lacks. (With the estimate's ray alone, a table leg of 3 px the true ray
//! met and the estimate's passed beside was marked: one such pixel on furn_09 left 21
//! waypoints out.) The pixel
//! at the distance its value gives is marked occupied ([`unmapped_points`],
//! [`RangeMap::with_obstacles`]). The filter leaves the readings whose rays meet a mark out of
//! its updates ([`super::filter`], "Unmapped"): the obstacle neither pulls the estimate nor
//! makes it lost.
//!
//! # The way around
//! [`way_around`]: an A* search over the map's pixels where the robot's centre keeps the body's
//! radius and the plan's margin to every (mapped or marked) obstacle (8-connected, Euclidean
//! steps and heuristic), its pixel path cut to the corners between which the line of sight
//! keeps that clearance. A corner no such path reaches (inside, or walled in by, what the
//! sensors saw) is left out, and the mission says so.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::filter::Estimate;
use super::guard::GUARD_SIGMAS;
use super::range_map::RangeMap;
use super::sensors::{SensorModel, IR_DIRECTIONS_DEG};

/// The farthest distance from the rim an IR reading admits, mm: the curve's distance for the
/// reading 3σ below its value; `None` unless that is still clearly above the noise floor.
pub fn farthest_mm(m: &SensorModel, value: u16) -> Option<f64> {
    m.ir_farthest_mm(value, GUARD_SIGMAS)
}

/// The distance from the rim the curve gives for `value`, mm (no noise allowance).
pub fn central_mm(m: &SensorModel, value: u16) -> f64 {
    let v = f64::from(value).clamp(m.ir_base + 1e-6, m.ir_max);
    let q = ((m.ir_max - m.ir_base) / (v - m.ir_base) - 1.0).max(0.0);
    m.ir_min_mm + m.ir_half_mm * q.sqrt()
}

/// The points (image frame, mm) where the IR readings `ir` at the estimate `e` see an obstacle
/// the map lacks (the module notes).
pub fn unmapped_points(
    map: &RangeMap,
    m: &SensorModel,
    e: &Estimate,
    ir: &[u16; 9],
) -> Vec<(f64, f64)> {
    let r = m.body_radius_mm;
    let p = e.pose;
    (0..9)
        .filter_map(|i| {
            let far = farthest_mm(m, ir[i])?;
            let a = p.heading_rad - IR_DIRECTIONS_DEG[i].to_radians();
            let slack = GUARD_SIGMAS * (e.spread_mm + (r + far) * e.spread_rad) + map.mm_per_px();
            let reach = r + far + slack;
            if mapped_within(map, e, a, reach) {
                return None;
            }
            let d = r + central_mm(m, ir[i]);
            Some((p.x_mm + d * a.cos(), p.y_mm + d * a.sin()))
        })
        .collect()
}

/// Does a ray at `a` meet a mapped obstacle within `reach_mm` from anywhere within 3σ of the
/// estimate `e`: origins across 3σ of position sideways every half pixel, headings 3σ either
/// side and straight (the module notes)?
fn mapped_within(map: &RangeMap, e: &Estimate, a: f64, reach_mm: f64) -> bool {
    let p = e.pose;
    let dh = GUARD_SIGMAS * e.spread_rad;
    let lateral = GUARD_SIGMAS * e.spread_mm;
    let step = 0.5 * map.mm_per_px();
    let n = (lateral / step).ceil() as i32;
    let (nx, ny) = (-a.sin(), a.cos());
    (-n..=n).any(|j| {
        let o = (f64::from(j) * step).clamp(-lateral, lateral);
        let (x, y) = (p.x_mm + o * nx, p.y_mm + o * ny);
        [0.0, -dh, dh].iter().any(|&k| map.ray_mm(x, y, a + k, reach_mm).is_some())
    })
}

#[derive(Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    i: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.i.cmp(&self.i))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Does the segment from `a` to `b` (mm) keep `need_mm` of clearance (sampled every half
/// pixel)?
pub(super) fn clear(map: &RangeMap, a: (f64, f64), b: (f64, f64), need_mm: f64) -> bool {
    let len = (b.0 - a.0).hypot(b.1 - a.1);
    let n = (2.0 * len / map.mm_per_px()).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let t = k as f64 / n as f64;
        map.clearance_mm(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)) >= need_mm
    })
}

/// A way from `from` to `to` (mm) on which the robot's centre keeps `need_mm` to every obstacle
/// of `map`, as corners (the first `from`, the last `to`); `None` if there is none (the module
/// notes). The start itself may be nearer: the robot stands there, and leaves by steps that
/// each take it farther from every obstacle until it keeps `need_mm`.
pub fn way_around(
    map: &RangeMap,
    from: (f64, f64),
    to: (f64, f64),
    need_mm: f64,
) -> Option<Vec<(f64, f64)>> {
    let s = map.mm_per_px();
    let (w, h) = (map.map().width(), map.map().height());
    let cell = |p: (f64, f64)| {
        let (x, y) = ((p.0 / s).floor(), (p.1 / s).floor());
        (x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h)
            .then(|| y as usize * w + x as usize)
    };
    let centre = |i: usize| (((i % w) as f64 + 0.5) * s, ((i / w) as f64 + 0.5) * s);
    // At a pixel centre the clearance is exact; keeping half a diagonal more there keeps
    // `need_mm` on the segments between neighbouring centres (it is 1-Lipschitz).
    let clr = |i: usize| map.clearance_mm(centre(i).0, centre(i).1);
    let ok = |i: usize| clr(i) >= need_mm + s * std::f64::consts::FRAC_1_SQRT_2;
    // A robot standing nearer than that (beside what it has not yet seen free) leaves by
    // steps that each take it farther from everything: never nearer than it stands.
    let step_ok = |i: usize, j: usize| ok(j) || (!ok(i) && clr(j) > clr(i));
    let (start, goal) = (cell(from)?, cell(to)?);
    if !ok(goal) {
        return None;
    }
    let hdist = |i: usize| {
        let (a, b) = (centre(i), centre(goal));
        (a.0 - b.0).hypot(a.1 - b.1)
    };
    let mut g = vec![f64::INFINITY; w * h];
    let mut came = vec![usize::MAX; w * h];
    let mut heap = BinaryHeap::new();
    g[start] = 0.0;
    heap.push(Open { f: hdist(start), i: start });
    while let Some(Open { i, .. }) = heap.pop() {
        if i == goal {
            break;
        }
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)] {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                continue;
            }
            let j = ny as usize * w + nx as usize;
            if !step_ok(i, j) {
                continue;
            }
            let step = if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 } * s;
            if g[i] + step < g[j] {
                g[j] = g[i] + step;
                came[j] = i;
                heap.push(Open { f: g[j] + hdist(j), i: j });
            }
        }
    }
    if !g[goal].is_finite() {
        return None;
    }
    let mut cells = vec![goal];
    while let Some(&c) = cells.last() {
        if c == start {
            break;
        }
        cells.push(came[c]);
    }
    cells.reverse();
    let mut pts: Vec<(f64, f64)> = cells.iter().map(|&c| centre(c)).collect();
    pts[0] = from;
    *pts.last_mut().expect("the goal") = to;
    // The corners: from each, the farthest path point in clear sight.
    let mut out = vec![from];
    let mut k = 0;
    while k + 1 < pts.len() {
        let j = (k + 1..pts.len())
            .rev()
            .find(|&j| k == 0 && j == k + 1 || clear(map, pts[k], pts[j], need_mm))
            .unwrap_or(k + 1);
        out.push(pts[j]);
        k = j;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::super::range_map::test_room;
    use super::*;
    use khepera_protocol::motion::Pose;

    /// An estimate at (600, 750) mm facing +x, `spread_mm` of position, the nominal drive.
    fn estimate_at_600_750(spread_mm: f64) -> Estimate {
        Estimate {
            pose: Pose::new(600.0, 750.0, 0.0),
            spread_mm,
            spread_rad: 0.5f64.to_radians(),
            wheel_base_mm: 88.0,
            wheel_ratio: 1.0,
            ratio_spread: 0.001,
            travel_noise: 0.001,
            slip: 0.012,
        }
    }

    #[test]
    fn the_way_around_the_pillar_keeps_the_clearance() {
        // The pillar of the test room spans x 1250-1550 mm, y 500-800 mm.
        let m = test_room();
        let (from, to) = ((1000.0, 650.0), (1800.0, 650.0));
        let need = 85.0;
        let way = way_around(&m, from, to, need).expect("a way");
        assert!(way.len() >= 3, "not straight through: {way:?}");
        // (The first leg leaves the robot's own pixel, which is not held to the clearance.)
        for pair in way[1..].windows(2) {
            assert!(clear(&m, pair[0], pair[1], need), "{pair:?}");
        }
        assert_eq!((way[0], *way.last().unwrap()), (from, to));
        // A goal inside the pillar is reached by no way.
        assert!(way_around(&m, from, (1400.0, 650.0), need).is_none());
    }

    #[test]
    fn a_box_the_map_lacks_is_marked_where_the_sensor_sees_it() {
        let m = test_room();
        let s = SensorModel::KHEPERA3;
        let e = estimate_at_600_750(2.0);
        // Front-left and front-right read an obstacle 50 mm from the rim; the map has none there.
        let mut ir = [12u16; 9];
        let v = s.ir_value(Some(50.0)).round() as u16;
        ir[3] = v;
        ir[4] = v;
        let pts = unmapped_points(&m, &s, &e, &ir);
        assert_eq!(pts.len(), 2, "{pts:?}");
        for p in &pts {
            assert!((p.0 - (600.0 + 115.0 * 10f64.to_radians().cos())).abs() < 1.0, "{p:?}");
        }
        // A wall the map has is not marked: at (20, 750) facing -x, the wall at 5 mm... the robot
        // 120 mm from the wall's face reads it 55 mm from the rim.
        let e2 = Estimate { pose: Pose::new(125.0, 750.0, std::f64::consts::PI), ..e };
        let mut ir2 = [12u16; 9];
        ir2[3] = s.ir_value(Some(55.0)).round() as u16;
        assert!(unmapped_points(&m, &s, &e2, &ir2).is_empty());
    }

    #[test]
    fn a_small_mapped_obstacle_beside_the_estimates_ray_is_not_marked() {
        // A mapped post of 3 × 3 px, its near side 6 mm beside the front-left ray of an estimate
        // ±3 mm (3σ: 9 mm), 50 mm beyond the rim: a robot within 3σ of the estimate sees it;
        // the estimate's own ray passes beside it.
        let base = test_room();
        let px = base.mm_per_px();
        let s = SensorModel::KHEPERA3;
        let e = estimate_at_600_750(3.0);
        let a = -IR_DIRECTIONS_DEG[3].to_radians();
        let (d, n) = ((a.cos(), a.sin()), (-a.sin(), a.cos()));
        let at = |along: f64, side: f64| {
            (600.0 + along * d.0 + side * n.0, 750.0 + along * d.1 + side * n.1)
        };
        let post: Vec<(f64, f64)> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| at(115.0 + (f64::from(i) + 0.5) * px, 6.0 + (f64::from(j) + 0.5) * px))
            .collect();
        let m = base.with_obstacles(&post).expect("the post is marked in");
        assert!(m.ray_mm(600.0, 750.0, a, 300.0).is_none(), "the estimate's ray misses it");
        let mut ir = [12u16; 9];
        ir[3] = s.ir_value(Some(50.0)).round() as u16;
        assert!(unmapped_points(&m, &s, &e, &ir).is_empty());
        // The same reading where nothing is mapped near is still marked.
        assert_eq!(unmapped_points(&base, &s, &e, &ir).len(), 1);
    }
}
