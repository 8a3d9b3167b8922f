//! Where the robot really is: a filter in the map frame that fuses the wheel counters with the
//! robot's IR and ultrasound readings against the plan's map, and learns the robot's true wheel
//! base and diameter ratio on the way.
//!
//! Pure: no port, no clock. The caller reports each move's counter changes ([`Localizer::predict`])
//! and the readings taken when the robot stands ([`Localizer::update`]), and reads the pose back
//! ([`Localizer::estimate`]); `super::mission` drives a robot with it.
//!
//! # Method
//! A Gaussian on the state `(x, y, θ, k_B, E_d)`: the pose in the image frame (mm, heading from
//! +x towards +y) and the robot's true wheel base (`k_B` times the assumed one) and diameter
//! ratio. Estimating the two systematic errors with the pose (as Martinelli et al.,
//! "Simultaneous localization and odometry self calibration for mobile robot", Autonomous
//! Robots 22, 2007, do with a Kalman filter) calibrates an uncalibrated robot as it drives;
//! [`Estimate::wheel_base_mm`] and [`Estimate::wheel_ratio`] give them to the motion compiler.
//! - **Motion** (an extended Kalman prediction): a move of `(Δl, Δr)` pulses moves the state
//!   along the arc its geometry gives; the covariance grows with each wheel's slip on the
//!   ramps (relative error [`LocalizeConfig::slip`] of the travel while accelerating and
//!   braking, the simulator's model) and [`LocalizeConfig::travel_noise`] of the whole travel
//!   (what no model says). Jacobians by finite differences.
//! - **Measurement** (a Gaussian particle filter, Kotecha & Djurić, IEEE Trans. Signal
//!   Processing 51(10), 2003): [`LocalizeConfig::samples`] poses drawn from the prediction are
//!   weighted by the readings' likelihood ([`SensorModel::log_likelihood`]: an IR sensor's
//!   reading from the distance along its axis to the first obstacle, an ultrasound
//!   transducer's echo from the nearest obstacle in its ±15° beam, rays every
//!   [`US_RAY_STEP_DEG`], averaged over the phase of those rays within a step
//!   ([`SensorModel::us_combs`]: the readings do not tell it, and a speck's echo would
//!   otherwise pin the heading at a wrong multiple of the step); each a Gaussian mixed with a
//!   uniform outlier share, "no echo" the
//!   probability that the predicted range leaves the 20 cm - 4 m window), and the posterior is
//!   the Gaussian of their weighted moments; a second stage draws from the first's posterior,
//!   widened, so that readings much sharper than the prediction still get draws near the
//!   robot. Only the pose enters the readings; the geometry follows through its covariance with
//!   the pose (the Gaussian conditional). Nothing is linearised: the walls of a pixel map are
//!   staircases and camera maps are speckled, and a ray that grazes an edge or a speck is
//!   weighed as it is.
//! - **Noise**: the configured slip and travel noise are a floor, not a belief. Each update's
//!   correction is compared with the variance the update took off the prior (covariance
//!   matching, Mehra, IEEE Trans. Automatic Control 17(5), 1972): corrections larger than the
//!   prediction allowed scale the motion noise up (`Localizer::noise_scale`), so a robot on a
//!   floor that slips more than assumed gets an honest uncertainty within some twenty stops.
//! - **Unmapped** ([`LocalizeConfig::match_user_map`], off by default): the readings are
//!   matched against the user's map only. A reading that sees something the map lacks (an IR
//!   value or an echo nearer than the map admits from anywhere within 3σ of the prior) is left
//!   out of the update, and so is every reading whose ray or beam meets a point marked in the
//!   working map ([`Localizer::set_map`]). Matching the marks counts the filter's own error
//!   twice: a mark's position is an earlier estimate plus a noisy reading's distance. (02_003
//!   with a box the map lacks, seed 2, marks matched: 495 of 629 stops within 3σ, the robot
//!   turning in place beside the box for some ninety stops, 2.5-4 mm from an estimate that
//!   claimed ±0.5-1 mm; with this: 610 of 610.)
//! - **Map** ([`LocalizeConfig::map_floor`], off by default): a pixel map places a wall within
//!   a pixel, and that error is the same at every stop that sees the same walls: readings
//!   taken again from one spot (turning in place, scanning) are not new evidence of it. With
//!   the floor the update keeps each coordinate's variance at least the pixel's (`px² / 12`).
//!   Without it, a robot that turned in place for a thousand stops (the same run with the
//!   marks left out) ended with a spread of 0 and a drive configuration the compiler refused.
//! - **Confidence**: the estimate is *lost* when its uncertainty exceeds
//!   [`LocalizeConfig::max_spread_mm`] / [`LocalizeConfig::max_spread_deg`], or when the
//!   estimate explains fewer than [`LocalizeConfig::min_fit`] of the informative readings (an
//!   obstacle measured or predicted in range) for [`LOST_UPDATES`] stops in a row (the map is
//!   wrong, the robot was moved, or something unmapped stands around it).
//!   [`Localizer::update`] then returns [`LocalizeError`] and the caller stops the robot.
//!
//! Tried first, and dropped: a particle filter over the five dimensions (300-600 particles,
//! two orders of magnitude slower; on 03_001 its cloud collapsed onto poses 10-30 mm off the
//! robot while claiming 1-2 mm), and an extended Kalman update (on the speckled walls of 03_001
//! a ray that grazes a pixel's edge has a huge local slope, and the linearised update took it
//! for a reading that pins the heading to a hundredth of a degree).
//!
//! # Memory
//! A 5-vector and a 5 × 5 covariance; per update, two stages of [`LocalizeConfig::samples`]
//! poses; the map's free flags and a capped clearance table (one `f64` per pixel) for the ray
//! casts.
//!
//! # Measured
//! An update casts about `2 × samples × (9 + 5 × 13 × US_PHASES)` rays (with the default 200
//! samples and four phases, 107 600); the missions: `docs/robot.md`, "Odometry errors, calibration and `--localize`".

use khepera_protocol::motion::{odometry_step_mm, wrap_angle, DriveConfig, Pose};

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use super::gauss::{
    chol3, draw3, effective_size, inv3, log_gauss3, moments, mul, transpose, Matrix, Vector, N,
};
use super::guard::GUARD_SIGMAS;
use super::range_map::RangeMap;
use super::sensors::{Readings, SensorModel, IR_DIRECTIONS_DEG};

/// Consecutive poor fits that make the estimate lost.
pub const LOST_UPDATES: u32 = 3;
/// Fewer informative readings than this say nothing about the fit.
pub const MIN_INFORMATIVE: usize = 3;

/// Settings of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalizeConfig {
    /// The sensors.
    pub sensors: SensorModel,
    /// Slip: relative travel error of each wheel on the ramps of a move (standard deviation).
    pub slip: f64,
    /// Relative travel error of each wheel over the whole move (standard deviation).
    pub travel_noise: f64,
    /// Uncertainty of the wheel base and the diameter ratio at the start (relative standard
    /// deviation; 1.5 % for an uncalibrated robot, 0.3 % after `isoc calibrate`).
    pub geometry_sigma: f64,
    /// The start pose's uncertainty, mm and degrees (where the robot was put down).
    pub start_sigma_mm: f64,
    /// See [`Self::start_sigma_mm`].
    pub start_sigma_deg: f64,
    /// Largest position uncertainty (standard deviation, radial) of a confident estimate, mm.
    pub max_spread_mm: f64,
    /// Largest heading uncertainty of a confident estimate, degrees.
    pub max_spread_deg: f64,
    /// Smallest share of the informative readings the estimate must explain (within three
    /// standard deviations).
    pub min_fit: f64,
    /// Poses drawn per stage of the update.
    pub samples: usize,
    /// Seed of the update's draws.
    pub seed: u64,
    /// Match the readings against the user's map, leaving out those that see what it lacks and
    /// those whose rays meet a mark (the module notes, "Unmapped"); else against the working
    /// map with the marks. Off by default until the ways around it serves pass (docs/robot.md).
    pub match_user_map: bool,
    /// Keep each coordinate's variance at least the map pixel's (the module notes, "Map"). Off
    /// by default: with it the ways around on 02_003 shrink (docs/robot.md).
    pub map_floor: bool,
}

impl LocalizeConfig {
    /// The default [`LocalizeConfig::slip`]: a robot with 1 % slip, and a fifth more.
    pub const DEFAULT_SLIP: f64 = 0.012;
}

impl Default for LocalizeConfig {
    fn default() -> Self {
        Self {
            sensors: SensorModel::KHEPERA3,
            slip: Self::DEFAULT_SLIP,
            travel_noise: 0.001,
            geometry_sigma: 0.015,
            start_sigma_mm: 2.0,
            start_sigma_deg: 0.5,
            max_spread_mm: 25.0,
            max_spread_deg: 5.0,
            min_fit: 0.5,
            samples: 200,
            seed: 1,
            match_user_map: false,
            map_floor: false,
        }
    }
}
/// Step of the noise scale's logarithm per unit of excess normalised innovation (see
/// `Localizer::learn_noise`): about twenty stops to follow a change.
pub const NOISE_RATE: f64 = 0.05;
/// Largest normalised innovation one stop counts with (3σ squared): one wild correction moves
/// the scale by at most a half.
pub const NOISE_SAMPLE_MAX: f64 = 9.0;
/// Largest noise scale: five times the configured slip (6 % for the default 1.2 %).
pub const NOISE_SCALE_MAX: f64 = 25.0;

/// Stages of the update at most (see [`Localizer::update`]).
pub const MAX_STAGES: usize = 4;

/// Finite-difference steps of the state for the motion's Jacobian (mm, mm, rad, and the two
/// geometry factors).
const STEPS: Vector = [0.5, 0.5, 0.002, 1e-4, 1e-4];

/// The filter's answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The mean pose.
    pub pose: Pose,
    /// Position uncertainty (standard deviation, radial: the root of the trace of the position
    /// covariance), mm.
    pub spread_mm: f64,
    /// Heading uncertainty (standard deviation), rad.
    pub spread_rad: f64,
    /// The robot's wheel base as estimated, mm.
    pub wheel_base_mm: f64,
    /// Its diameter ratio as estimated.
    pub wheel_ratio: f64,
    /// Uncertainty (standard deviation) of that ratio.
    pub ratio_spread: f64,
    /// The slip the filter assumes now (the configured one, scaled by what the innovations
    /// showed).
    pub slip: f64,
    /// The travel noise it assumes now (the configured one, scaled alike).
    pub travel_noise: f64,
}

/// The filter's whole state, for a journal: the means, the covariance, the noise scale.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterState {
    /// `(x, y, θ, k_B, E_d)`.
    pub x: [f64; N],
    /// Their covariance.
    pub p: [[f64; N]; N],
    /// The learnt noise scale.
    pub noise_scale: f64,
}

impl FilterState {
    /// The 31 numbers: the means, the covariance row by row, the noise scale.
    pub fn values(&self) -> Vec<f64> {
        let mut v = self.x.to_vec();
        v.extend(self.p.iter().flatten());
        v.push(self.noise_scale);
        v
    }

    /// From [`FilterState::values`]; `None` unless 31 finite numbers with a covariance whose
    /// diagonal is not negative and a noise scale of at least 1.
    pub fn from_values(v: &[f64]) -> Option<Self> {
        if v.len() != N + N * N + 1 || !v.iter().all(|x| x.is_finite()) {
            return None;
        }
        let x: [f64; N] = core::array::from_fn(|i| v[i]);
        let p: [[f64; N]; N] = core::array::from_fn(|i| core::array::from_fn(|j| v[N + i * N + j]));
        let noise_scale = v[N + N * N];
        ((0..N).all(|i| p[i][i] >= 0.0) && noise_scale >= 1.0).then_some(Self { x, p, noise_scale })
    }

    /// The pose of the state.
    pub fn pose(&self) -> Pose {
        pose_of(&self.x)
    }
}

/// What an update found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateInfo {
    /// Informative readings the new estimate explains within three standard deviations.
    pub used: usize,
    /// Informative readings (an obstacle measured or predicted in range).
    pub informative: usize,
}

/// The estimate cannot be trusted: the robot must stop.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LocalizeError {
    /// The estimate is too uncertain.
    #[error(
        "the pose estimate is too uncertain: ±{spread_mm:.0} mm, ±{spread_deg:.1}° around ({x_mm:.0}, {y_mm:.0}) mm (at most ±{max_mm:.0} mm, ±{max_deg:.1}°)"
    )]
    Uncertain {
        /// Position uncertainty, mm.
        spread_mm: f64,
        /// Heading uncertainty, degrees.
        spread_deg: f64,
        /// The estimate, mm.
        x_mm: f64,
        /// The estimate, mm.
        y_mm: f64,
        /// The limit, mm.
        max_mm: f64,
        /// The limit, degrees.
        max_deg: f64,
    },
    /// The readings disagree with the map around the estimate.
    #[error(
        "the readings match no pose near ({x_mm:.0}, {y_mm:.0}) mm: only {used} of {informative} agree with the map there, for {updates} stops in a row (an unmapped obstacle, a wrong map or start pose, or the robot was moved)"
    )]
    NoMatch {
        /// The estimate, mm.
        x_mm: f64,
        /// The estimate, mm.
        y_mm: f64,
        /// Readings that agreed.
        used: usize,
        /// Informative readings.
        informative: usize,
        /// Stops in a row.
        updates: u32,
    },
}

/// The pose estimator on the pose and the two systematic errors: an extended Kalman prediction
/// for each move, a Gaussian particle update for each stop's readings (the module notes).
#[derive(Clone, Debug)]
pub struct Localizer {
    /// The working map: the user's with what the sensors saw and it lacks marked in.
    map: RangeMap,
    /// The user's map, which the readings are matched against (the module notes, "Unmapped").
    base: RangeMap,
    drive: DriveConfig,
    cfg: LocalizeConfig,
    x: Vector,
    p: Matrix,
    poor: u32,
    rng: Pcg64Mcg,
    /// The motion noise's scale (variance) as learnt from the innovations, at least 1: the
    /// configured slip and travel noise are a floor (the module notes, "Noise").
    noise_scale: f64,
}

/// The travel a wheel covers accelerating and braking in a move of `travel_mm` with the drive
/// settings `drive` (the `J` profile's two ramps: `v² / a`, or all of a short move), mm: the
/// travel the slip acts on (the simulator's model, `khepera-sim`: a wheel rolls without slip at
/// constant speed).
pub fn ramp_mm(drive: &DriveConfig, travel_mm: f64) -> f64 {
    let v = drive.max_speed_mm_s();
    (v * v / drive.est_acc_mm_s2).min(travel_mm.abs())
}

fn pose_of(x: &Vector) -> Pose {
    Pose::new(x[0], x[1], x[2])
}

impl Localizer {
    /// A filter on `map` for a robot put down at `start`, driven with the settings `drive` (the
    /// wheel base and ratio it assumes, uncertain by [`LocalizeConfig::geometry_sigma`]).
    pub fn new(map: RangeMap, start: Pose, drive: DriveConfig, cfg: LocalizeConfig) -> Self {
        let mut p = [[0.0; N]; N];
        let g = cfg.geometry_sigma;
        p[0][0] = cfg.start_sigma_mm.powi(2);
        p[1][1] = cfg.start_sigma_mm.powi(2);
        p[2][2] = cfg.start_sigma_deg.to_radians().powi(2);
        p[3][3] = g * g;
        p[4][4] = (g * drive.wheel_ratio).powi(2);
        let x = [start.x_mm, start.y_mm, wrap_angle(start.heading_rad), 1.0, drive.wheel_ratio];
        let rng = Pcg64Mcg::seed_from_u64(cfg.seed);
        let base = map.clone();
        Self { map, base, drive, cfg, x, p, poor: 0, rng, noise_scale: 1.0 }
    }

    /// The working map (the user's with the marks).
    pub fn map(&self) -> &RangeMap {
        &self.map
    }

    /// The user's map, without the marks (what the guard judges a reading by: a mark's
    /// position is an earlier estimate's plus a noisy reading's).
    pub fn user_map(&self) -> &RangeMap {
        &self.base
    }

    /// The working copy of the map, with what the sensors saw and the map lacks marked in, from
    /// now on: the readings whose rays meet a mark are not matched (the module notes,
    /// "Unmapped").
    pub fn set_map(&mut self, map: RangeMap) {
        self.map = map;
    }

    /// The settings.
    pub fn config(&self) -> &LocalizeConfig {
        &self.cfg
    }

    /// [`ramp_mm`] with the filter's drive settings.
    fn ramp_mm(&self, travel_mm: f64) -> f64 {
        ramp_mm(&self.drive, travel_mm)
    }

    /// The motion of state `x` for counter changes of `(nl, nr)` mm of nominal travel, with
    /// the four noises (standard normal): slip left, slip right, travel left, travel right.
    fn motion(&self, x: &Vector, nl: f64, nr: f64, n: &[f64; 4]) -> Vector {
        let e = x[4];
        let (fl, fr) = (2.0 / (e + 1.0), 2.0 * e / (e + 1.0));
        let (slip, travel) = (self.cfg.slip, self.cfg.travel_noise);
        let tl = nl * fl * (1.0 + travel * n[2]) + self.ramp_mm(nl) * slip * n[0] * nl.signum();
        let tr = nr * fr * (1.0 + travel * n[3]) + self.ramp_mm(nr) * slip * n[1] * nr.signum();
        let cfg = DriveConfig { wheel_base_mm: self.drive.wheel_base_mm * x[3], ..self.drive };
        let q = odometry_step_mm(pose_of(x), tl, tr, &cfg);
        [q.x_mm, q.y_mm, q.heading_rad, x[3], x[4]]
    }

    /// A move: the counters changed by `(d_left, d_right)` pulses.
    pub fn predict(&mut self, d_left: i64, d_right: i64) {
        let p = self.drive.mm_per_pulse;
        let (nl, nr) = (d_left as f64 * p, d_right as f64 * p);
        let zero = [0.0; 4];
        let x1 = self.motion(&self.x, nl, nr, &zero);
        let diff = |a: &Vector, b: &Vector, h: f64| -> Vector {
            let mut d: Vector = core::array::from_fn(|i| (a[i] - b[i]) / h);
            d[2] = wrap_angle(a[2] - b[2]) / h;
            d
        };
        // F: d motion / d state (columns), G: d motion / d noise.
        let mut f = [[0.0; N]; N];
        for j in 0..N {
            let mut xj = self.x;
            xj[j] += STEPS[j];
            let col = diff(&self.motion(&xj, nl, nr, &zero), &x1, STEPS[j]);
            for i in 0..N {
                f[i][j] = col[i];
            }
        }
        let mut gq = [[0.0; N]; N];
        for k in 0..4 {
            let mut nk = zero;
            nk[k] = 1e-3;
            let col = diff(&self.motion(&self.x, nl, nr, &nk), &x1, 1e-3);
            for i in 0..N {
                for j in 0..N {
                    gq[i][j] += col[i] * col[j];
                }
            }
        }
        let fp = mul(&mul(&f, &self.p), &transpose(&f));
        for i in 0..N {
            for j in 0..N {
                self.p[i][j] = fp[i][j] + self.noise_scale * gq[i][j];
            }
        }
        self.x = x1;
    }

    /// The readings taken at a stop: poses drawn from the prediction are weighted by the
    /// readings' likelihood, and the posterior is the Gaussian of their weighted moments (the
    /// module notes). Each further stage, up to [`MAX_STAGES`], draws from the last posterior
    /// widened by half (the covariance times 2.25, plus a floor) and corrects the weights for
    /// it, until no few draws dominate (an effective sample size of a third); the geometry
    /// follows the pose through the Gaussian conditional.
    #[allow(clippy::needless_range_loop)] // index arithmetic on small matrices
    pub fn update(&mut self, r: &Readings) -> Result<UpdateInfo, LocalizeError> {
        let m = self.cfg.sensors;
        let map_sd = self.map.mm_per_px() / 12f64.sqrt();
        let (ir_used, r) = &self.matchable(r);
        let mu: [f64; 3] = [self.x[0], self.x[1], self.x[2]];
        let pp: [[f64; 3]; 3] = core::array::from_fn(|i| core::array::from_fn(|j| self.p[i][j]));
        let n = self.cfg.samples.max(10);
        let base = if self.cfg.match_user_map { &self.base } else { &self.map };
        let ll = |x: &[f64; 3]| {
            m.log_likelihood_of(base, &Pose::new(x[0], x[1], x[2]), r, map_sd, ir_used).0
        };
        // Stage 1: from the prior.
        let l1 = chol3(&pp);
        let draws1: Vec<[f64; 3]> = (0..n).map(|_| draw3(&mu, &l1, &mut self.rng)).collect();
        let w1: Vec<f64> = draws1.iter().map(&ll).collect();
        let (mu1, p1) = moments(&draws1, &w1, &mu);
        // Further stages: from the last posterior, widened; weights prior · likelihood /
        // proposal. Until the draws are not dominated by a few (the effective sample size).
        let (mut mu2, mut p2) = (mu1, p1);
        for _ in 1..MAX_STAGES {
            let mut q = p2;
            for (i, row) in q.iter_mut().enumerate() {
                for v in row.iter_mut() {
                    *v *= 2.25;
                }
                row[i] += [0.25, 0.25, 1e-6][i];
            }
            let lq = chol3(&q);
            let draws: Vec<[f64; 3]> = (0..n).map(|_| draw3(&mu2, &lq, &mut self.rng)).collect();
            let w: Vec<f64> = draws
                .iter()
                .map(|x| ll(x) + log_gauss3(x, &mu, &l1) - log_gauss3(x, &mu2, &lq))
                .collect();
            let ess = effective_size(&w);
            (mu2, p2) = moments(&draws, &w, &mu2);
            if ess >= n as f64 / 3.0 {
                break;
            }
        }
        // The geometry: E[g | p] = mu_g + A (p - mu_p), A = P_gp P_pp^-1.
        let inv = inv3(&pp);
        let mut a = [[0.0; 3]; 2];
        for gi in 0..2 {
            for j in 0..3 {
                a[gi][j] = (0..3).map(|k| self.p[3 + gi][k] * inv[k][j]).sum();
            }
        }
        let d: [f64; 3] = [mu2[0] - mu[0], mu2[1] - mu[1], wrap_angle(mu2[2] - mu[2])];
        self.learn_noise(&d, &pp, &p2);
        // The map's own error (its pixels) is the same at every stop that sees the same walls:
        // no number of stops pins a coordinate closer than it (the module notes, "Map").
        if self.cfg.map_floor {
            for (i, row) in p2.iter_mut().enumerate().take(2) {
                row[i] = row[i].max(map_sd * map_sd);
            }
        }
        let mut x = self.x;
        let mut p = self.p;
        for i in 0..3 {
            x[i] = mu2[i];
            for j in 0..3 {
                p[i][j] = p2[i][j];
            }
        }
        x[2] = wrap_angle(x[2]);
        for gi in 0..2 {
            x[3 + gi] += (0..3).map(|j| a[gi][j] * d[j]).sum::<f64>();
            // P_gp' = A P_pp'
            for j in 0..3 {
                let v: f64 = (0..3).map(|k| a[gi][k] * p2[k][j]).sum();
                p[3 + gi][j] = v;
                p[j][3 + gi] = v;
            }
            // P_gg' = P_gg - A P_pg + A P_pp' A^T
            for gj in 0..2 {
                let apg: f64 = (0..3).map(|k| a[gi][k] * self.p[k][3 + gj]).sum();
                let apa: f64 = (0..3)
                    .map(|k| a[gi][k] * (0..3).map(|l| p2[k][l] * a[gj][l]).sum::<f64>())
                    .sum();
                p[3 + gi][3 + gj] = self.p[3 + gi][3 + gj] - apg + apa;
            }
        }
        self.x = x;
        self.p = p;
        let base = if self.cfg.match_user_map { &self.base } else { &self.map };
        let (_, used, informative) =
            m.log_likelihood_of(base, &pose_of(&self.x), r, map_sd, ir_used);
        self.finish(used, informative)
    }

    /// The readings an update may match against the user's map, from the prior (the module
    /// notes, "Unmapped"): the IR sensors' mask and the echoes (those left out read as not
    /// read). Left out is a reading that sees something the map lacks: an IR value sure of an
    /// obstacle (3σ below it still reads one) where the map has none within the farthest
    /// distance it admits, an echo shorter by 3σ than the nearest mapped obstacle in a beam
    /// widened by 3σ of the heading; and every reading whose ray or beam meets a mark first,
    /// from anywhere within 3σ of the prior (a mark's position comes from an earlier estimate:
    /// matching it would count the filter's own error as a measurement).
    fn matchable(&self, r: &Readings) -> ([bool; 9], Readings) {
        if !self.cfg.match_user_map {
            return ([true; 9], *r);
        }
        let m = self.cfg.sensors;
        let e = self.estimate();
        let p = e.pose;
        let rim = m.body_radius_mm;
        let px = self.map.mm_per_px();
        let marked = self.map.map().free_px() != self.base.map().free_px();
        let dh = GUARD_SIGMAS * e.spread_rad;
        let slack = |reach: f64| GUARD_SIGMAS * e.spread_mm + reach * dh + px;
        let mut ir_used = [true; 9];
        if let Some(ir) = &r.ir {
            for (i, used) in ir_used.iter_mut().enumerate() {
                let a = p.heading_rad - IR_DIRECTIONS_DEG[i].to_radians();
                let unmapped = m.ir_farthest_mm(ir[i], GUARD_SIGMAS).is_some_and(|far| {
                    let reach = rim + far + slack(rim + far);
                    self.base.ray_mm(p.x_mm, p.y_mm, a, reach).is_none()
                });
                let reach = rim + m.ir_range_mm;
                let on_mark = marked && {
                    let lateral = slack(reach) - reach * dh;
                    [-1.0, 0.0, 1.0].iter().any(|&k| {
                        let a = a + k * dh;
                        let (ox, oy) = (-a.sin() * k * lateral, a.cos() * k * lateral);
                        let (x, y) = (p.x_mm + ox, p.y_mm + oy);
                        let hit = |map: &RangeMap| map.ray_mm(x, y, a, reach + slack(reach));
                        hit(&self.map) != hit(&self.base)
                    })
                };
                *used = !unmapped && !on_mark;
            }
        }
        let mut out = *r;
        for (i, echo) in out.us.iter_mut().enumerate() {
            let Some(z) = *echo else { continue };
            let half = m.us_half_beam_deg + dh.to_degrees();
            let mapped = m.us_range_within(&self.base, &p, i, half);
            let short = z
                .zip(mapped)
                .is_some_and(|(z, d)| z + GUARD_SIGMAS * (m.us_sigma(d) + e.spread_mm) + px < d)
                || (z.is_some() && mapped.is_none());
            let on_mark = marked && m.us_range_within(&self.map, &p, i, half) != mapped;
            if short || on_mark {
                *echo = None;
            }
        }
        (ir_used, out)
    }

    /// Covariance matching on the update's correction `d` (prior pose covariance `prior`,
    /// posterior `post`): in a filter whose motion noise is right, each component's correction
    /// has the variance the update took off it, `E[d_j²] = P⁻_jj - P⁺_jj` (the law of total
    /// variance, for any likelihood). Over the components the readings pinned (at least half
    /// the prior variance taken off) the mean of `d_j² / (P⁻_jj - P⁺_jj)` is 1 on average; the
    /// log of the noise scale follows its excess by a step of [`NOISE_RATE`] (each sample cut
    /// at [`NOISE_SAMPLE_MAX`]), within 1 and [`NOISE_SCALE_MAX`].
    #[allow(clippy::needless_range_loop)] // index arithmetic on small matrices
    fn learn_noise(&mut self, d: &[f64; 3], prior: &[[f64; 3]; 3], post: &[[f64; 3]; 3]) {
        let (mut sum, mut k) = (0.0, 0);
        for j in 0..3 {
            let taken = prior[j][j] - post[j][j];
            if taken > 0.5 * prior[j][j] && taken > 0.0 {
                sum += d[j] * d[j] / taken;
                k += 1;
            }
        }
        if k == 0 {
            return;
        }
        let sample = (sum / f64::from(k)).min(NOISE_SAMPLE_MAX);
        let log = self.noise_scale.ln() + NOISE_RATE * (sample - 1.0);
        self.noise_scale = log.clamp(0.0, NOISE_SCALE_MAX.ln()).exp();
    }

    /// The whole state (for a journal).
    pub fn state(&self) -> FilterState {
        FilterState { x: self.x, p: self.p, noise_scale: self.noise_scale }
    }

    /// Go on from `s` (a journal's last stop).
    pub fn restore(&mut self, s: &FilterState) {
        self.x = s.x;
        self.p = s.p;
        self.noise_scale = s.noise_scale.clamp(1.0, NOISE_SCALE_MAX);
    }

    /// The motion noise's scale learnt so far (variance, over the configured one's): the slip
    /// the filter now assumes is the configured one times its root.
    pub fn noise_scale(&self) -> f64 {
        self.noise_scale
    }

    /// The confidence checks after an update.
    fn finish(&mut self, used: usize, informative: usize) -> Result<UpdateInfo, LocalizeError> {
        let fit_ok =
            informative < MIN_INFORMATIVE || used as f64 >= self.cfg.min_fit * informative as f64;
        self.poor = if fit_ok { 0 } else { self.poor + 1 };
        let e = self.estimate();
        if self.poor >= LOST_UPDATES {
            return Err(LocalizeError::NoMatch {
                x_mm: e.pose.x_mm,
                y_mm: e.pose.y_mm,
                used,
                informative,
                updates: self.poor,
            });
        }
        if e.spread_mm > self.cfg.max_spread_mm
            || e.spread_rad.to_degrees() > self.cfg.max_spread_deg
        {
            return Err(LocalizeError::Uncertain {
                spread_mm: e.spread_mm,
                spread_deg: e.spread_rad.to_degrees(),
                x_mm: e.pose.x_mm,
                y_mm: e.pose.y_mm,
                max_mm: self.cfg.max_spread_mm,
                max_deg: self.cfg.max_spread_deg,
            });
        }
        Ok(UpdateInfo { used, informative })
    }

    /// The state and its uncertainty.
    pub fn estimate(&self) -> Estimate {
        let p = &self.p;
        Estimate {
            pose: pose_of(&self.x),
            spread_mm: (p[0][0] + p[1][1]).max(0.0).sqrt(),
            spread_rad: p[2][2].max(0.0).sqrt(),
            wheel_base_mm: self.drive.wheel_base_mm * self.x[3],
            wheel_ratio: self.x[4],
            ratio_spread: p[4][4].max(0.0).sqrt(),
            slip: self.cfg.slip * self.noise_scale.sqrt(),
            travel_noise: self.cfg.travel_noise * self.noise_scale.sqrt(),
        }
    }
}

#[cfg(test)]
mod tests;
