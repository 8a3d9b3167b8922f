//! What the sensors have not yet seen around an obstacle the map lacks: the ground a way
//! around it may not assume free.
//!
//! # Why
//! The nine IR sensors are nine rays. A box's corner that lies between two of them (46-55 mm
//! beside a straight: beyond the front rays' reach, and within 20 mm of contact before the 45°
//! ray meets it) is not seen until the body is on it. So a marked point says only that an
//! obstacle is *there*; how far it reaches is unknown until rays pass beside it.
//!
//! # The rule
//! Every pixel within [`Unseen::reach_mm`] of a marked point is taken as occupied for planning
//! and for the check of a straight ([`Unseen::planning_map`]) unless the robot has *seen it
//! free*: a ray of an IR sensor crossed it short of the nearest distance its reading admits
//! ([`super::guard::nearest_mm`]: an obstacle is never nearer), or the body stood on it or swept
//! it between two stops. Both from the estimate, less three standard deviations of its position
//! and heading at the ray's reach (and a pixel): what is carved is free whatever the error within
//! 3σ. The filter matches no reading against the marks or the unseen ground (its rays are left
//! out, [`super::filter`], "Unmapped"): neither predicts a reading.
//!
//! The reach is the body's diameter: an obstacle the robot must drive around is at least as
//! big as what the robot could touch beside a seen point before a ray meets it (the 35° gap
//! between the front and the 45° rays is 35° × (65 + 200) mm ≈ 160 mm wide at the sensors'
//! range, 80 mm either side of a ray). Rays turned into the gaps (the scan before a way around,
//! [`super::mission`]) carve the ground they cross.

use super::filter::Estimate;
use super::guard::{nearest_mm, GUARD_SIGMAS};
use super::range_map::RangeMap;
use super::sensors::{SensorModel, IR_DIRECTIONS_DEG};

/// What has been seen free around the marked points (the module notes).
#[derive(Clone, Debug)]
pub struct Unseen {
    width: usize,
    height: usize,
    mm_per_px: f64,
    /// Seen free, per pixel.
    seen_free: Vec<bool>,
    /// The points marked occupied (mm).
    marks: Vec<(f64, f64)>,
    /// Pixels around a mark that are not yet excluded: taken as occupied (mm).
    reach_mm: f64,
}

impl Unseen {
    /// Nothing seen yet, on the grid of `map`; `reach_mm` around each mark is unknown.
    pub fn new(map: &RangeMap, reach_mm: f64) -> Self {
        let (width, height) = (map.map().width(), map.map().height());
        Self {
            width,
            height,
            mm_per_px: map.mm_per_px(),
            seen_free: vec![false; width * height],
            marks: Vec::new(),
            reach_mm,
        }
    }

    /// How far around a mark the ground is unknown until seen, mm.
    pub fn reach_mm(&self) -> f64 {
        self.reach_mm
    }

    /// Any marks?
    pub fn has_marks(&self) -> bool {
        !self.marks.is_empty()
    }

    /// The marks so far (mm).
    pub fn marks(&self) -> &[(f64, f64)] {
        &self.marks
    }

    /// Add marked points (mm).
    pub fn mark(&mut self, points_mm: &[(f64, f64)]) {
        self.marks.extend_from_slice(points_mm);
    }

    fn cell(&self, x_mm: f64, y_mm: f64) -> Option<usize> {
        let s = self.mm_per_px;
        let (c, r) = ((x_mm / s).floor(), (y_mm / s).floor());
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height)
            .then(|| r as usize * self.width + c as usize)
    }

    /// The pixel squares wholly within `radius_mm` of the segment `a`-`b` are seen free.
    pub fn carve_capsule(&mut self, a: (f64, f64), b: (f64, f64), radius_mm: f64) {
        let s = self.mm_per_px;
        // A square is wholly within when its centre is within the radius less half a diagonal.
        let inner = radius_mm - s * std::f64::consts::FRAC_1_SQRT_2;
        if inner <= 0.0 {
            return;
        }
        let (x0, x1) = (a.0.min(b.0) - radius_mm, a.0.max(b.0) + radius_mm);
        let (y0, y1) = (a.1.min(b.1) - radius_mm, a.1.max(b.1) + radius_mm);
        let (c0, c1) = ((x0 / s).floor().max(0.0) as usize, (x1 / s).ceil().max(0.0) as usize);
        let (r0, r1) = ((y0 / s).floor().max(0.0) as usize, (y1 / s).ceil().max(0.0) as usize);
        for r in r0..r1.min(self.height) {
            for c in c0..c1.min(self.width) {
                let p = ((c as f64 + 0.5) * s, (r as f64 + 0.5) * s);
                if segment_distance(p, a, b) <= inner {
                    self.seen_free[r * self.width + c] = true;
                }
            }
        }
    }

    /// The rays of a stop's IR readings `ir` at the estimate `e` carve the pixels they cross
    /// short of the nearest distance each reading admits; the body's disc at `e` (and the ground
    /// it swept from `from`, the estimate at the stop before) is seen free too. All less the
    /// estimate's 3σ (the module notes).
    pub fn carve_stop(
        &mut self,
        m: &SensorModel,
        e: &Estimate,
        ir: &[u16; 9],
        from: Option<(f64, f64)>,
    ) {
        let p = e.pose;
        let here = (p.x_mm, p.y_mm);
        let r = m.body_radius_mm;
        let px = self.mm_per_px;
        let slack = |reach: f64| GUARD_SIGMAS * (e.spread_mm + reach * e.spread_rad) + px;
        self.carve_capsule(from.unwrap_or(here), here, r - slack(r));
        let step = 0.5 * px;
        for (i, &v) in ir.iter().enumerate() {
            let free = r + nearest_mm(m, v).unwrap_or(m.ir_range_mm);
            let end = free - slack(free);
            let a = p.heading_rad - IR_DIRECTIONS_DEG[i].to_radians();
            let (dx, dy) = (a.cos(), a.sin());
            let mut t = r;
            while t <= end {
                // A ray is thin: only the pixels it crosses at least its lateral slack inside
                // are seen.
                let (x, y) = (p.x_mm + t * dx, p.y_mm + t * dy);
                let lateral = GUARD_SIGMAS * t * e.spread_rad;
                let probe =
                    [(0.0, 0.0), (-dy * lateral, dx * lateral), (dy * lateral, -dx * lateral)];
                let cells: Vec<Option<usize>> =
                    probe.iter().map(|&(ox, oy)| self.cell(x + ox, y + oy)).collect();
                if let Some(c) = cells[0].filter(|&c| cells.iter().all(|&o| o == Some(c))) {
                    self.seen_free[c] = true;
                }
                t += step;
            }
        }
    }

    /// The centres of the pixels (mm) free on `map` that are taken as occupied for planning:
    /// those within the reach of a mark not seen free, and those within `dilate_mm` of them or
    /// of a mark (where the estimate's uncertainty may put them).
    pub fn unknown_cells(&self, map: &RangeMap, dilate_mm: f64) -> Vec<(f64, f64)> {
        let s = self.mm_per_px;
        let free = map.map().free();
        let (w, h) = (self.width as i64, self.height as i64);
        let mut taken = vec![false; self.width * self.height];
        let mut core = Vec::new();
        let centre = |c: i64, r: i64| ((c as f64 + 0.5) * s, (r as f64 + 0.5) * s);
        let k = (self.reach_mm / s).ceil() as i64 + 1;
        for &(mx, my) in &self.marks {
            let (mc, mr) = ((mx / s).floor() as i64, (my / s).floor() as i64);
            if (0..w).contains(&mc) && (0..h).contains(&mr) {
                core.push((mc, mr));
            }
            for r in (mr - k).max(0)..=(mr + k).min(h - 1) {
                for c in (mc - k).max(0)..=(mc + k).min(w - 1) {
                    let i = (r * w + c) as usize;
                    if taken[i] || !free[i] || self.seen_free[i] {
                        continue;
                    }
                    let p = centre(c, r);
                    if (p.0 - mx).hypot(p.1 - my) <= self.reach_mm {
                        taken[i] = true;
                        core.push((c, r));
                    }
                }
            }
        }
        // The dilation: square to square distance within `dilate_mm`.
        let d = (dilate_mm / s).ceil() as i64;
        let mut out: Vec<(f64, f64)> = Vec::new();
        let mut done = vec![false; self.width * self.height];
        for &(c0, r0) in &core {
            for r in (r0 - d).max(0)..=(r0 + d).min(h - 1) {
                for c in (c0 - d).max(0)..=(c0 + d).min(w - 1) {
                    let i = (r * w + c) as usize;
                    let (gx, gy) = (((c - c0).abs() - 1).max(0), ((r - r0).abs() - 1).max(0));
                    let near = (gx as f64).hypot(gy as f64) * s <= dilate_mm;
                    if !done[i] && free[i] && near {
                        done[i] = true;
                        out.push(centre(c, r));
                    }
                }
            }
        }
        out
    }

    /// `map` (the working map, with the marks) with the unknown ground around them occupied,
    /// and both dilated by `dilate_mm`: what a way around and the check of a straight plan on.
    pub fn planning_map(&self, map: &RangeMap, dilate_mm: f64) -> RangeMap {
        map.with_obstacles(&self.unknown_cells(map, dilate_mm)).unwrap_or_else(|| map.clone())
    }
}

/// Distance from `p` to the segment `a`-`b`, mm.
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (ux, uy) = (b.0 - a.0, b.1 - a.1);
    let len2 = ux * ux + uy * uy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * ux + (p.1 - a.1) * uy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * ux).hypot(p.1 - a.1 - t * uy)
}

#[cfg(test)]
mod tests {
    use super::super::range_map::test_room;
    use super::*;
    use khepera_protocol::motion::Pose;

    fn estimate(x: f64, y: f64, heading_deg: f64) -> Estimate {
        Estimate {
            pose: Pose::new(x, y, heading_deg.to_radians()),
            spread_mm: 1.0,
            spread_rad: 0.2f64.to_radians(),
            wheel_base_mm: 88.0,
            wheel_ratio: 1.0,
            ratio_spread: 0.001,
            travel_noise: 0.001,
            slip: 0.01,
        }
    }

    #[test]
    fn the_ground_around_a_mark_is_occupied_until_a_ray_or_the_body_crosses_it() {
        let room = test_room();
        let s = SensorModel::KHEPERA3;
        let mut u = Unseen::new(&room, 2.0 * s.body_radius_mm);
        assert!(u.unknown_cells(&room, 0.0).is_empty(), "no marks, nothing unknown");
        let mark = (900.0, 1000.0);
        u.mark(&[mark]);
        let all = u.unknown_cells(&room, 0.0);
        let disc = std::f64::consts::PI * (130.0f64 / 5.0).powi(2);
        assert!((all.len() as f64 - disc).abs() < 0.1 * disc, "{} of {disc:.0}", all.len());
        // A robot standing 200 mm west of the mark, facing it, with nothing in sight: the ray
        // straight ahead does not exist (the front rays are at ±10°), the ±10° rays carve.
        let e = estimate(700.0, 1000.0, 0.0);
        let ir = [s.ir_base as u16; 9];
        u.carve_stop(&s, &e, &ir, None);
        let left = u.unknown_cells(&room, 0.0);
        assert!(left.len() < all.len(), "the rays carved some");
        // The pixels the 10° ray crosses well inside (farther from their sides than its
        // lateral slack) are seen; a pixel on the axis between the rays is not.
        let a = -10f64.to_radians();
        let centre =
            |p: (f64, f64)| (((p.0 / 5.0).floor() + 0.5) * 5.0, ((p.1 / 5.0).floor() + 0.5) * 5.0);
        let inside: Vec<(f64, f64)> = (150..200)
            .map(|t| (700.0 + f64::from(t) * a.cos(), 1000.0 + f64::from(t) * a.sin()))
            .filter(|p| {
                let c = centre(*p);
                (p.0 - c.0).abs() < 0.3 && (p.1 - c.1).abs() < 0.3
            })
            .collect();
        assert!(!inside.is_empty());
        for p in inside {
            assert!(!left.contains(&centre(p)), "{p:?}");
        }
        assert!(left.contains(&centre((880.0, 1000.0))));
        // The planning map has them occupied; the filter's map is untouched.
        let plan = u.planning_map(&room, 0.0);
        assert!(plan.clearance_mm(880.0, 1000.0) < 5.0);
        assert!(room.clearance_mm(880.0, 1000.0) > 100.0);
        // Driving through carves the body's sweep.
        let e2 = estimate(1100.0, 1000.0, 0.0);
        u.carve_stop(&s, &e2, &ir, Some((700.0, 1000.0)));
        assert!(!u.unknown_cells(&room, 0.0).contains(&centre((880.0, 1000.0))));
    }

    #[test]
    fn a_reading_carves_only_short_of_the_nearest_distance_it_admits() {
        let room = test_room();
        let s = SensorModel::KHEPERA3;
        let mut u = Unseen::new(&room, 2.0 * s.body_radius_mm);
        u.mark(&[(900.0, 1000.0)]);
        // The front-right ray (-10°: to the robot's right is +y... the image frame's y is down,
        // so the ray at -10° points at heading + 10°) reads an obstacle 60 mm from the rim.
        let e = estimate(760.0, 1000.0, 0.0);
        let mut ir = [s.ir_base as u16; 9];
        ir[4] = s.ir_value(Some(60.0)).round() as u16;
        u.carve_stop(&s, &e, &ir, None);
        let near = nearest_mm(&s, ir[4]).unwrap();
        let a = 10f64.to_radians();
        let left = u.unknown_cells(&room, 0.0);
        for t in [s.body_radius_mm + near + 8.0, s.body_radius_mm + 60.0, s.body_radius_mm + 100.0]
        {
            let p = (760.0 + t * a.cos(), 1000.0 + t * a.sin());
            let c = (((p.0 / 5.0).floor() + 0.5) * 5.0, ((p.1 / 5.0).floor() + 0.5) * 5.0);
            let within = (c.0 - 900.0f64).hypot(c.1 - 1000.0) <= 130.0;
            assert!(!within || left.contains(&c), "{t} mm out along the ray is not seen free");
        }
    }
}
