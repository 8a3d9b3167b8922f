//! What the robot's sensors read and what the host expects them to read at a pose: the nine
//! horizontal IR proximity sensors and the five ultrasound transducers of a Khepera III, their
//! geometry, ranges and noise, and the likelihood of a stop's readings.

use khepera_protocol::motion::Pose;

use super::range_map::{RangeMap, MAX_RAY_MM};

/// Directions of the nine horizontal IR sensors (the `N` reply's order), degrees from the
/// heading, positive to the robot's left (Khepera III manual, Fig. 3.9).
pub const IR_DIRECTIONS_DEG: [f64; 9] =
    [135.0, 90.0, 45.0, 10.0, -10.0, -45.0, -90.0, -135.0, 180.0];
/// Directions of the five ultrasound transducers (`G,1` to `G,5`), degrees, positive left.
pub const US_DIRECTIONS_DEG: [f64; 5] = [90.0, 45.0, 0.0, -45.0, -90.0];
/// Angular step of the rays that sample an ultrasound beam, degrees.
pub const US_RAY_STEP_DEG: f64 = 2.5;
/// Phases of the ray comb an echo's likelihood averages over ([`SensorModel::us_combs`]).
pub const US_PHASES: usize = 4;

/// What the sensors read at one stop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Readings {
    /// The nine horizontal IR values of `N`, in reply order (`None`: not read).
    pub ir: Option<[u16; 9]>,
    /// The ultrasound echoes of `G,1` to `G,5`, mm from the transducer: `Some(None)` no echo,
    /// `None` not read.
    pub us: [Option<Option<f64>>; 5],
}

/// The sensors' physics as the host models it: the Khepera III's geometry and ranges, and noise
/// a little wider than the simulator's (a model is never exact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Body radius, mm: the sensors sit on the rim.
    pub body_radius_mm: f64,
    /// IR reading with nothing in range.
    pub ir_base: f64,
    /// IR reading at saturation.
    pub ir_max: f64,
    /// Nearer than this (mm from the rim) the IR saturates.
    pub ir_min_mm: f64,
    /// Distance beyond `ir_min_mm` at which the IR reading is half way, mm.
    pub ir_half_mm: f64,
    /// Farthest the IR sees, mm from the rim.
    pub ir_range_mm: f64,
    /// IR noise: counts, plus `ir_sigma_rel` of the signal above the base.
    pub ir_sigma: f64,
    /// See [`Self::ir_sigma`].
    pub ir_sigma_rel: f64,
    /// Ultrasound window, mm from the transducer.
    pub us_min_mm: f64,
    /// See [`Self::us_min_mm`].
    pub us_max_mm: f64,
    /// Half width of the ultrasound beam, degrees.
    pub us_half_beam_deg: f64,
    /// Ultrasound noise, mm, plus `us_sigma_rel` of the range (and the cm rounding).
    pub us_sigma_mm: f64,
    /// See [`Self::us_sigma_mm`].
    pub us_sigma_rel: f64,
    /// Share of readings that are outliers (a uniform over the sensor's range).
    pub outlier: f64,
    /// Echoes averaged into one ultrasound reading (their noise, independent, shrinks by the
    /// root of it).
    pub us_averaged: f64,
}

impl SensorModel {
    /// A Khepera III: IR about 2 to 20 cm, the five ultrasound transducers 20 cm to 4 m. The IR
    /// curve is the simulator's guess; on a real robot measure it (it depends on the walls'
    /// colour and material).
    pub const KHEPERA3: SensorModel = SensorModel {
        body_radius_mm: 65.0,
        ir_base: 12.0,
        ir_max: 1023.0,
        ir_min_mm: 20.0,
        ir_half_mm: 30.0,
        ir_range_mm: 200.0,
        ir_sigma: 4.0,
        ir_sigma_rel: 0.04,
        us_min_mm: 200.0,
        us_max_mm: 4000.0,
        us_half_beam_deg: 15.0,
        us_sigma_mm: 10.0,
        us_sigma_rel: 0.01,
        outlier: 0.05,
        us_averaged: 1.0,
    };

    /// The IR reading for an obstacle `d_mm` from the rim (`None`: nothing in range).
    pub fn ir_value(&self, d_mm: Option<f64>) -> f64 {
        match d_mm {
            Some(d) if d < self.ir_range_mm => {
                let u = (d - self.ir_min_mm).max(0.0) / self.ir_half_mm;
                (self.ir_base + (self.ir_max - self.ir_base) / (1.0 + u * u)).min(self.ir_max)
            }
            _ => self.ir_base,
        }
    }

    /// The farthest distance from the rim an IR reading admits, mm: the curve's distance for the
    /// reading `sigmas` standard deviations below its value; `None` unless that is still
    /// clearly (`sigmas` of the floor's noise) above the noise floor.
    pub fn ir_farthest_mm(&self, value: u16, sigmas: f64) -> Option<f64> {
        let v = f64::from(value);
        let sd = self.ir_sigma + self.ir_sigma_rel * (v - self.ir_base).max(0.0);
        let lo = v - sigmas * sd;
        if lo <= self.ir_base + sigmas * self.ir_sigma {
            return None;
        }
        let q = ((self.ir_max - self.ir_base) / (lo - self.ir_base) - 1.0).max(0.0);
        Some(self.ir_min_mm + self.ir_half_mm * q.sqrt())
    }

    /// The IR values the nine sensors would read at `p`.
    pub fn expected_ir(&self, map: &RangeMap, p: &Pose) -> [f64; 9] {
        let r = self.body_radius_mm;
        IR_DIRECTIONS_DEG.map(|dir| {
            let a = p.heading_rad - dir.to_radians();
            let d = map.ray_mm(p.x_mm, p.y_mm, a, r + self.ir_range_mm).map(|d| d - r);
            self.ir_value(d)
        })
    }

    /// The nearest obstacle in transducer `i`'s beam (0-based), mm from the transducer, before
    /// the window is applied.
    pub fn us_range(&self, map: &RangeMap, p: &Pose, i: usize) -> Option<f64> {
        self.us_range_within(map, p, i, self.us_half_beam_deg)
    }

    /// [`Self::us_range`] over a beam `half_deg` wide either side of the transducer's axis
    /// (rays every [`US_RAY_STEP_DEG`], and at its edges).
    pub fn us_range_within(
        &self,
        map: &RangeMap,
        p: &Pose,
        i: usize,
        half_deg: f64,
    ) -> Option<f64> {
        let axis = p.heading_rad - US_DIRECTIONS_DEG[i].to_radians();
        let r = self.body_radius_mm;
        let (sx, sy) = (p.x_mm + r * axis.cos(), p.y_mm + r * axis.sin());
        let k = (half_deg / US_RAY_STEP_DEG).round() as i32;
        let edge = [-half_deg, half_deg];
        let rays = outwards(k)
            .map(|j| f64::from(j) * US_RAY_STEP_DEG)
            .chain(edge.into_iter().filter(|_| f64::from(k) * US_RAY_STEP_DEG != half_deg));
        nearest_ray(map, (sx, sy), rays.map(|deg| axis + deg.to_radians()))
    }

    /// The nearest obstacle in transducer `i`'s beam as [`US_PHASES`] combs of rays see it, mm
    /// from the transducer: the beam sampled every [`US_RAY_STEP_DEG`] (`2k + 1` rays across
    /// its width, as [`Self::us_range`]), each comb turned by a phase, the phases spread
    /// evenly over one step (centred on the axis).
    ///
    /// Why: an echo is the nearest obstacle in a cone, and the cone is sampled by rays a step
    /// apart (`khepera-sim`'s model; on a robot a small target echoes or not alike). A speck of
    /// a pixel, 7.65 mm, is met by a ray for 0.4° of heading in every 2.5° at a metre: the
    /// likelihood of one comb is periodic in the heading with the step, with falls of e^7 to
    /// e^14 at the speck's edges (03_001), and it pinned the heading to a tenth of a degree at
    /// a wrong multiple of the step. The readings do not fix the phase of the robot's own rays
    /// within a step, so the likelihood averages over it: the mean over these combs, the
    /// likelihood convolved with a box of one step in the heading.
    pub fn us_combs(&self, map: &RangeMap, p: &Pose, i: usize) -> [Option<f64>; US_PHASES] {
        let axis = p.heading_rad - US_DIRECTIONS_DEG[i].to_radians();
        let r = self.body_radius_mm;
        let (sx, sy) = (p.x_mm + r * axis.cos(), p.y_mm + r * axis.sin());
        let k = (self.us_half_beam_deg / US_RAY_STEP_DEG).round() as i32;
        core::array::from_fn(|j| {
            let phase = ((j as f64 + 0.5) / US_PHASES as f64 - 0.5) * US_RAY_STEP_DEG;
            let rays = outwards(k).map(|ray| f64::from(ray) * US_RAY_STEP_DEG + phase);
            nearest_ray(map, (sx, sy), rays.map(|deg| axis + deg.to_radians()))
        })
    }

    /// Log-likelihood of the readings at `p` (the map known to `map_sd` mm), and how many of
    /// the *informative* readings (an obstacle measured or predicted in range) the pose explains
    /// within three standard deviations, of how many. Each reading: a Gaussian around its
    /// prediction mixed with a uniform outlier share; for the ultrasound, "no echo" has the
    /// probability that the predicted range falls outside the window.
    pub fn log_likelihood(
        &self,
        map: &RangeMap,
        p: &Pose,
        r: &Readings,
        map_sd: f64,
    ) -> (f64, usize, usize) {
        self.log_likelihood_of(map, p, r, map_sd, &[true; 9])
    }

    /// [`Self::log_likelihood`] of the IR readings `ir_used` says (and the ultrasound echoes
    /// read): the others say nothing about the pose.
    pub fn log_likelihood_of(
        &self,
        map: &RangeMap,
        p: &Pose,
        r: &Readings,
        map_sd: f64,
        ir_used: &[bool; 9],
    ) -> (f64, usize, usize) {
        let mut ll = 0.0;
        let (mut good, mut n) = (0, 0);
        let norm = (2.0 * std::f64::consts::PI).sqrt();
        if let Some(ir) = &r.ir {
            let floor = self.ir_base + 3.0 * self.ir_sigma;
            for (i, &v) in ir.iter().enumerate().filter(|&(i, _)| ir_used[i]) {
                let v = f64::from(v);
                let rim = self.body_radius_mm;
                let a = p.heading_rad - IR_DIRECTIONS_DEG[i].to_radians();
                let d = map.ray_mm(p.x_mm, p.y_mm, a, rim + self.ir_range_mm).map(|d| d - rim);
                let w = self.ir_value(d);
                // The reading's noise, and the map's, through the curve's slope.
                let slope = d.map_or(0.0, |d| {
                    let u = (d - self.ir_min_mm).max(0.0) / self.ir_half_mm;
                    (self.ir_max - self.ir_base) * 2.0 * u / self.ir_half_mm / (1.0 + u * u).powi(2)
                });
                let sd =
                    (self.ir_sigma + self.ir_sigma_rel * (w - self.ir_base)).hypot(slope * map_sd);
                let z = (v - w) / sd;
                let g = (-0.5 * z * z).exp() / (sd * norm);
                ll += ((1.0 - self.outlier) * g + self.outlier / self.ir_max).ln();
                if v > floor || w > floor {
                    n += 1;
                    good += usize::from(z.abs() <= 3.0);
                }
            }
        }
        let window = self.us_max_mm - self.us_min_mm;
        for (i, reading) in r.us.iter().enumerate() {
            let Some(echo) = reading else { continue };
            // The phase of the beam's rays is not known ([`Self::us_combs`]): the echo's
            // likelihood is the mean over the combs, each standing for an equal share of a step.
            let combs = self.us_combs(map, p, i);
            let (mut lik, mut p_in_mean) = (0.0, 0.0);
            let (mut informative, mut explained) = (false, false);
            let weight = 1.0 / US_PHASES as f64;
            for range in combs {
                let p_in = range.map_or(0.0, |d| {
                    let sd = self.us_sigma(d);
                    phi((d - self.us_min_mm) / sd) * phi((self.us_max_mm - d) / sd)
                });
                p_in_mean += weight * p_in;
                lik += weight
                    * match (echo, range) {
                        (Some(z), Some(d)) => {
                            let sd = self.us_sigma(d).hypot(map_sd);
                            let e = (z - d) / sd;
                            informative = true;
                            explained |= e.abs() <= 3.0 && p_in > 0.01;
                            let g = (-0.5 * e * e).exp() / (sd * norm);
                            (1.0 - self.outlier) * p_in * g + self.outlier / window
                        }
                        (Some(_), None) => {
                            informative = true;
                            self.outlier / window
                        }
                        (None, _) => (1.0 - self.outlier) * (1.0 - p_in) + self.outlier,
                    };
            }
            informative |= echo.is_none() && p_in_mean > 0.5;
            n += usize::from(informative);
            good += usize::from(informative && explained);
            ll += lik.ln();
        }
        (ll, good, n)
    }

    pub(crate) fn us_sigma(&self, range: f64) -> f64 {
        let s = self.us_sigma_mm + self.us_sigma_rel * range;
        // Rounding to whole centimetres: 10 mm / sqrt(12).
        ((s * s + 100.0 / 12.0) / self.us_averaged.max(1.0)).sqrt()
    }
}

/// `0, -1, 1, -2, 2, .. -k, k`: a beam's rays from its axis out (the nearest hit is most often
/// near the axis, and the rays at the edges graze the walls beside).
fn outwards(k: i32) -> impl Iterator<Item = i32> {
    (0..=2 * k.max(0)).map(|n| if n % 2 == 0 { n / 2 } else { -(n + 1) / 2 })
}

/// The nearest hit of the rays from `from` at `angles` on `map`, mm (`None`: none within
/// [`MAX_RAY_MM`]). Each ray is cast only as far as the nearest hit so far: a ray that goes
/// farther cannot change the minimum, and the long ones are the dear ones (a ray grazing a wall
/// steps pixel by pixel). The result is the minimum of the uncapped rays: a ray within its cap
/// is traced by the same steps.
fn nearest_ray(map: &RangeMap, from: (f64, f64), angles: impl Iterator<Item = f64>) -> Option<f64> {
    let mut best: Option<f64> = None;
    for a in angles {
        // (A hair beyond it, so that no rounding of the cap in pixels drops a nearer hit.)
        let cap = best.map_or(MAX_RAY_MM, |b| b * (1.0 + 1e-9));
        if let Some(d) = map.ray_mm(from.0, from.1, a, cap) {
            best = Some(best.map_or(d, |b| b.min(d)));
        }
    }
    best
}

/// The standard normal distribution function.
pub(crate) fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x * std::f64::consts::FRAC_1_SQRT_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_beam_rays_go_out_from_the_axis() {
        assert_eq!(outwards(2).collect::<Vec<_>>(), [0, -1, 1, -2, 2]);
        assert_eq!(outwards(0).collect::<Vec<_>>(), [0]);
    }

    #[test]
    fn capped_rays_find_the_nearest_hit_of_the_whole_beam() {
        // A room with specks of a pixel: every beam's nearest hit, cast ray by ray to the end,
        // against the capped cast, at poses all over it.
        let map = crate::maps::Map::from_fn(200, 150, |x, y| {
            let wall = x == 0 || y == 0 || x == 199 || y == 149;
            let speck = (x * 7 + y * 13) % 499 == 0 && x > 20 && y > 20;
            !(wall || speck)
        });
        let map = RangeMap::new(map, 7.65);
        let m = SensorModel::KHEPERA3;
        let mut n = 0;
        for step in 0..400 {
            let (x, y) = (100.0 + (step % 20) as f64 * 65.0, 100.0 + (step / 20) as f64 * 45.0);
            if map.clearance_mm(x, y) < m.body_radius_mm {
                continue;
            }
            let p = Pose::new(x, y, step as f64 * 0.37);
            for (i, dir) in US_DIRECTIONS_DEG.iter().enumerate() {
                let axis = p.heading_rad - dir.to_radians();
                let (sx, sy) = (x + 65.0 * axis.cos(), y + 65.0 * axis.sin());
                let all = |phase: f64| {
                    (-6..=6)
                        .filter_map(|j| {
                            let a = axis + (f64::from(j) * US_RAY_STEP_DEG + phase).to_radians();
                            map.ray_mm(sx, sy, a, MAX_RAY_MM)
                        })
                        .reduce(f64::min)
                };
                let combs = m.us_combs(&map, &p, i);
                for (j, c) in combs.iter().enumerate() {
                    let phase = ((j as f64 + 0.5) / US_PHASES as f64 - 0.5) * US_RAY_STEP_DEG;
                    assert_eq!(*c, all(phase), "pose {p:?} transducer {i} comb {j}");
                }
                assert_eq!(m.us_range(&map, &p, i), all(0.0));
                n += 1;
            }
        }
        assert!(n >= 500, "{n} beams");
    }
}
