//! The map as the sensors see it: its obstacles and border, ray casts and clearances in
//! millimetres (what the sensor model and the mission's budgets measure against).

use crate::checker::{centre_clearance, lower_clearance};
use crate::maps::Map;

/// Farthest a ray is followed, mm (the ultrasound's 4 m).
pub(crate) const MAX_RAY_MM: f64 = 4000.0;
/// Cap of the clearance table, pixels: sphere tracing steps at most this far.
const CLEARANCE_CAP_PX: f64 = 64.0;

/// The map as the sensors see it: obstacles and the border, ray casts in millimetres.
#[derive(Clone, Debug)]
pub struct RangeMap {
    map: Map,
    mm_per_px: f64,
    /// Distance from each pixel centre to the nearest obstacle square, px (capped).
    clearance: Vec<f64>,
}

impl RangeMap {
    /// The map at `mm_per_px`.
    pub fn new(map: Map, mm_per_px: f64) -> Self {
        let clearance = centre_clearance(&map, CLEARANCE_CAP_PX);
        Self { map, mm_per_px, clearance }
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// Millimetres per pixel.
    pub fn mm_per_px(&self) -> f64 {
        self.mm_per_px
    }

    /// The clearance at `(x, y)` (px): `None` in an obstacle or outside the map, else a lower
    /// bound of the distance to the nearest obstacle square (the table is exact from pixel
    /// centres to squares, and 1-Lipschitz: less the offset from the centre).
    #[inline]
    fn probe(&self, x: f64, y: f64) -> Option<f64> {
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (c, r) = (x as usize, y as usize);
        let w = self.map.width();
        if c >= w || r >= self.map.height() {
            return None;
        }
        let i = r * w + c;
        if !self.map.free()[i] {
            return None;
        }
        let (ox, oy) = (x - (c as f64 + 0.5), y - (r as f64 + 0.5));
        Some((self.clearance[i] - (ox * ox + oy * oy).sqrt()).max(0.0))
    }

    /// Distance from `(x_mm, y_mm)` along `angle` (image frame) to the first obstacle pixel or
    /// the border, up to `max_mm`; `None` if nothing is nearer. Sphere tracing on the clearance
    /// table while the ray is more than a pixel from every obstacle; nearer, it goes from pixel
    /// to pixel (where it leaves each, exactly), so that a ray along a wall costs one step a
    /// pixel and finds the first obstacle pixel it enters.
    pub fn ray_mm(&self, x_mm: f64, y_mm: f64, angle: f64, max_mm: f64) -> Option<f64> {
        let s = self.mm_per_px;
        let (ox, oy) = (x_mm / s, y_mm / s);
        let (dx, dy) = (angle.cos(), angle.sin());
        let max_px = max_mm / s;
        let mut t = 0.0;
        self.probe(ox, oy)?;
        while t <= max_px {
            let (x, y) = (ox + dx * t, oy + dy * t);
            match self.probe(x, y) {
                Some(free) if free >= 1.0 => t += free,
                Some(_) => {
                    // Leave this pixel: the nearer of its two boundaries ahead.
                    let (c, r) = (x.floor(), y.floor());
                    let tx = if dx > 0.0 {
                        (c + 1.0 - ox) / dx
                    } else if dx < 0.0 {
                        (c - ox) / dx
                    } else {
                        f64::INFINITY
                    };
                    let ty = if dy > 0.0 {
                        (r + 1.0 - oy) / dy
                    } else if dy < 0.0 {
                        (r - oy) / dy
                    } else {
                        f64::INFINITY
                    };
                    let exit = tx.min(ty).max(t);
                    // Just past the boundary: the next pixel.
                    let next = exit + 1e-9;
                    if self.probe(ox + dx * next, oy + dy * next).is_none() {
                        return (exit <= max_px).then_some(exit * s);
                    }
                    t = next;
                }
                None => return Some(t * s),
            }
        }
        None
    }

    /// This map with the pixels that hold `points_mm` marked occupied (an obstacle the sensors
    /// see and the map lacks); points outside the map or on an obstacle change nothing. `None`
    /// when no pixel changed.
    pub fn with_obstacles(&self, points_mm: &[(f64, f64)]) -> Option<RangeMap> {
        let s = self.mm_per_px;
        let (w, h) = (self.map.width(), self.map.height());
        let mut marks: Vec<usize> = points_mm
            .iter()
            .filter_map(|&(x, y)| {
                let (c, r) = ((x / s).floor(), (y / s).floor());
                let inside = c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h;
                let i = inside.then(|| r as usize * w + c as usize)?;
                self.map.free()[i].then_some(i)
            })
            .collect();
        if marks.is_empty() {
            return None;
        }
        marks.sort_unstable();
        marks.dedup();
        let free = self.map.free();
        let map = Map::from_fn(w, h, |x, y| {
            let i = y * w + x;
            free[i] && marks.binary_search(&i).is_err()
        });
        // The table of the marked map, lowered near the marks only: the same table
        // `RangeMap::new` would build (bit for bit, see `lower_clearance`), without a pass
        // over the whole map at every mark.
        let mut clearance = self.clearance.clone();
        lower_clearance(w, h, &marks, CLEARANCE_CAP_PX, &mut clearance);
        Some(Self { map, mm_per_px: s, clearance })
    }

    /// Distance from `(x_mm, y_mm)` to the nearest obstacle square, mm, up to the table's cap
    /// of 64 px (a lower bound, within a pixel of the truth below the cap).
    pub fn clearance_mm(&self, x_mm: f64, y_mm: f64) -> f64 {
        let s = self.mm_per_px;
        self.probe(x_mm / s, y_mm / s).unwrap_or(0.0) * s
    }

    /// The exact distance from `(x_mm, y_mm)` to the nearest obstacle square (outside the map
    /// counts as one), mm: the point-to-square distance collisions are judged by, where
    /// [`RangeMap::clearance_mm`] may be up to half a pixel's diagonal short (the table is
    /// exact at pixel centres only). Beyond the table's cap, the capped bound. The truth lies
    /// within that bound and the bound plus a diagonal (the table is 1-Lipschitz both ways),
    /// so only the squares that near are visited: meant for points near an obstacle (the
    /// turn rule's, `mission::turn_room`), a few hundred squares each.
    pub fn exact_clearance_mm(&self, x_mm: f64, y_mm: f64) -> f64 {
        let s = self.mm_per_px;
        let (x, y) = (x_mm / s, y_mm / s);
        let Some(lo) = self.probe(x, y) else {
            return 0.0;
        };
        let reach = lo + std::f64::consts::SQRT_2;
        if reach >= CLEARANCE_CAP_PX - 1.0 {
            return lo * s;
        }
        let (w, h) = (self.map.width() as i64, self.map.height() as i64);
        let free = self.map.free();
        let (c0, c1) = ((x - reach).floor() as i64, (x + reach).floor() as i64);
        let (r0, r1) = ((y - reach).floor() as i64, (y + reach).floor() as i64);
        let mut best = reach;
        for r in r0..=r1 {
            let dy = (r as f64 - y).max(y - (r + 1) as f64).max(0.0);
            if dy >= best {
                continue;
            }
            for c in c0..=c1 {
                let inside = (0..w).contains(&c) && (0..h).contains(&r);
                if inside && free[(r * w + c) as usize] {
                    continue;
                }
                let dx = (c as f64 - x).max(x - (c + 1) as f64).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
        best.max(lo) * s
    }
}

/// A 2 m x 1.5 m room at 5 mm/px with a 0.3 m pillar, walls one pixel thick (for the tests).
#[cfg(test)]
pub(crate) fn test_room() -> RangeMap {
    let map = Map::from_fn(400, 300, |x, y| {
        let wall = x == 0 || y == 0 || x == 399 || y == 299;
        let pillar = (250..310).contains(&x) && (100..160).contains(&y);
        !(wall || pillar)
    });
    RangeMap::new(map, 5.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn rays_hit_the_walls_where_they_are() {
        let m = test_room();
        // From (500, 750) mm towards -x: the wall's inner face at x = 5 mm.
        let d = m.ray_mm(500.0, 750.0, PI, 4000.0).unwrap();
        assert!((d - 495.0).abs() < 0.01, "{d}");
        // Towards +x: the pillar's face at 1250 mm.
        let d = m.ray_mm(500.0, 650.0, 0.0, 4000.0).unwrap();
        assert!((d - 750.0).abs() < 0.01, "{d}");
        assert_eq!(m.ray_mm(500.0, 650.0, 0.0, 700.0), None);
        assert!((m.clearance_mm(50.0, 750.0) - 45.0).abs() < 5.0);
        assert!(m.clearance_mm(500.0, 750.0) >= 300.0, "capped at 64 px");
    }

    #[test]
    fn the_exact_clearance_is_the_point_to_square_distance() {
        // test_room: the west wall's squares span x 0-5 mm, the pillar x 1250-1550 mm, y
        // 500-800 mm, at 5 mm/px.
        let m = test_room();
        for (p, want) in [
            // Beside the west wall, anywhere within a pixel: the distance to its face.
            ((50.0, 752.5), 45.0),
            ((52.4, 750.1), 47.4),
            // Diagonal from the pillar's corner (1250, 500).
            ((1240.0, 490.0), 10.0 * std::f64::consts::SQRT_2),
            // On the wall's face and in it.
            ((5.0, 750.0), 0.0),
            ((2.0, 750.0), 0.0),
        ] {
            let exact = m.exact_clearance_mm(p.0, p.1);
            assert!((exact - want).abs() < 1e-9, "{p:?}: {exact} against {want}");
            // The table's bound is never above it, and at most half a diagonal below.
            let lo = m.clearance_mm(p.0, p.1);
            assert!(lo <= exact + 1e-9 && exact - lo <= 5.0 * std::f64::consts::SQRT_2, "{p:?}");
        }
        // The bound was short off the pixel centre: 52.4 mm is 2.4 mm past the centre at 52.5.
        assert!(m.clearance_mm(52.4, 750.1) < 47.4 - 0.1);
        // Far from everything: the capped bound.
        assert_eq!(m.exact_clearance_mm(800.0, 1000.0), m.clearance_mm(800.0, 1000.0));
    }

    #[test]
    fn marks_give_the_table_a_rebuild_gives_bit_for_bit() {
        // Marks near a wall, beside the pillar, in open floor, at the map's edge and in a
        // second batch on top of the first: each time the lowered table is the one
        // `RangeMap::new` builds from the marked map, every entry's bits the same.
        let m = test_room();
        let batches: [&[(f64, f64)]; 3] = [
            &[(12.0, 700.0), (1240.0, 520.0), (900.0, 900.0), (905.0, 903.0)],
            &[(1990.0, 1490.0), (7.0, 7.0), (600.0, 10.0)],
            &[(901.0, 960.0), (1000.0, 1000.0), (1500.0, 200.0), (1500.0, 205.0)],
        ];
        let mut cur = m;
        for points in batches {
            let lowered = cur.with_obstacles(points).expect("free pixels were marked");
            let rebuilt = RangeMap::new(lowered.map.clone(), lowered.mm_per_px);
            assert_eq!(lowered.clearance.len(), rebuilt.clearance.len());
            let differ = lowered
                .clearance
                .iter()
                .zip(&rebuilt.clearance)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(differ, 0, "entries differ from a rebuild");
            cur = lowered;
        }
        // Marks on obstacles or outside the map change nothing.
        assert!(cur.with_obstacles(&[(-5.0, 10.0), (1.0, 1.0), (1300.0, 600.0)]).is_none());
    }
}
