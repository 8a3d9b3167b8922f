//! The differential-drive model: two position-controlled wheels and the pose they carry.
//!
//! Everything advances in simulated time by [`Robot::step`]. Per wheel, the motor controller is
//! in one of the modes the command table can select:
//! - **speed** (`D`): the wheel speed ramps towards the target at the profile's acceleration
//!   (`J`), limited to the regulated maximum;
//! - **open loop** (`L`): the PWM value is taken as a speed, reached at once (no regulator);
//! - **trapezoidal position** (`F`): accelerate at `acc` up to `max_speed`, cruise, and brake so
//!   as to stop exactly on the target count;
//! - **direct position** (`P`): run at `max_speed` with no ramp and stop on the target count.
//!
//! Wheel positions are kept as continuous pulse counts; the encoders report them quantised
//! ([`Wheel::counter`]). The pose is integrated from the wheel displacements of each step
//! (exact for the constant wheel speeds of one step: arc motion).
//!
//! **Odometry errors.** The encoders count what the *wheels* turned; how far the robot goes is
//! decided by its true geometry, which the host does not know exactly. The model has the two
//! systematic errors of Borenstein & Feng's UMBmark ("Measurement and correction of systematic
//! odometry errors in mobile robots", IEEE Trans. Robotics and Automation 12(6), 1996) and a
//! random one:
//! - the **wheel base** [`DriveParams::wheel_base_mm`] is the robot's true value (a host that
//!   assumes 88 mm while the contact points are 88.9 mm apart turns every corner 1 % short;
//!   UMBmark's error type A);
//! - the **diameter ratio** [`DriveParams::wheel_ratio`] `E_d = D_R / D_L` (UMBmark's type B):
//!   with the mean diameter nominal, the left wheel travels `2 / (E_d + 1)` and the right wheel
//!   `2 E_d / (E_d + 1)` times the nominal travel of its pulses, so equal counts drive an arc;
//! - **slip** [`DriveParams::slip`]: on every new motion command (a move) each wheel draws a
//!   random travel error `e ~ N(0, slip²)` (cut at 3 σ), applied to what it travels while its
//!   speed changes (accelerating and braking, where a wheel's traction is exceeded: Borenstein &
//!   Feng list over-acceleration and slippery floors among the non-systematic errors). At
//!   constant speed a wheel rolls without slip: K-Team's Khepera III Toolbox notes that over
//!   short distances (< 1 m on a flat floor) the odometry "can provide extremely precise
//!   results" once calibrated. The heading noise a move picks up is then
//!   `σ_θ = √2 · slip · s_ramp / B`, with `s_ramp` a wheel's travel on the ramps (about 54 mm
//!   for a straight with the host's `J,l15000,l10`, all of a short rotation's travel): 0.5° per
//!   straight and 0.6° per 90° turn at 1 % slip, a random walk that adds up over a mission.
//!
//! **Frames.** Poses are in the image frame of the map, in millimetres: x to the right, y
//! downwards, heading in radians from +x towards +y. Seen from above with y pointing down, the
//! robot's left is at `heading - 90°`; so when the right wheel runs faster than the left (a left
//! turn), the heading *decreases*: `d(heading) = (d_left - d_right) / wheel_base`.

use core::f64::consts::PI;

use crate::faults::XorShift64;

/// Mixed into the seed of the slip generator, so that its stream differs from the fault
/// injector's and the sensors' with the same seed.
const SLIP_STREAM: u64 = 0x51_1b_0d_0e_7e_12_a1_01;

/// Drive train and speed-unit constants (Khepera III, firmware 2.x defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Wheel travel per encoder pulse, mm (128.8 mm / 2764 pulses by default).
    pub mm_per_pulse: f64,
    /// Distance between the wheels, mm.
    pub wheel_base_mm: f64,
    /// Speed units per mm/s (144.01 on firmware 2.x).
    pub units_per_mm_s: f64,
    /// Largest speed the regulator accepts, speed units (43 000).
    pub max_regulated_speed: i32,
    /// Largest open-loop (PWM) value, taken as speed units (48 000).
    pub max_open_loop: i32,
    /// Body diameter, mm (130).
    pub body_diameter_mm: f64,
    /// Acceleration given by one unit of the `J` acceleration, mm/s². K-Team does not document
    /// the unit; 20 mm/s² makes the host's default `J,l15000,l10` accelerate at 200 mm/s², the
    /// figure `khepera_protocol::motion::DriveConfig::est_acc_mm_s2` assumes.
    pub acc_mm_s2_per_unit: f64,
    /// True ratio of the right wheel's diameter to the left's (UMBmark's `E_d`; 1: equal wheels).
    /// The mean diameter stays the one `mm_per_pulse` assumes.
    pub wheel_ratio: f64,
    /// Random slip: the standard deviation of each wheel's relative travel error per move, on
    /// the travel while its speed changes (see the module notes). 0: no slip.
    pub slip: f64,
}

/// Encoder pulses per wheel revolution in x4 mode.
pub const PULSES_PER_REV: i32 = 2764;

impl DriveParams {
    /// The Khepera III with firmware 2.x, as documented in the user manual.
    pub const KHEPERA3: DriveParams = DriveParams {
        mm_per_pulse: 128.8 / PULSES_PER_REV as f64,
        wheel_base_mm: 88.0,
        units_per_mm_s: 144.01,
        max_regulated_speed: 43_000,
        max_open_loop: 48_000,
        body_diameter_mm: 130.0,
        acc_mm_s2_per_unit: 20.0,
        wheel_ratio: 1.0,
        slip: 0.0,
    };

    /// The Khepera III with firmware `major`'s documented constants: 3.x counts 0.03068 mm a
    /// pulse and 218.72 speed units per mm/s; anything else is 2.x ([`Self::KHEPERA3`]).
    pub fn for_firmware(major: u16) -> DriveParams {
        match major {
            3 => DriveParams {
                mm_per_pulse: 0.03068,
                units_per_mm_s: 218.72,
                ..DriveParams::KHEPERA3
            },
            _ => DriveParams::KHEPERA3,
        }
    }

    /// What one pulse of each wheel really moves it, as a multiple of [`Self::mm_per_pulse`]:
    /// `(2 / (E_d + 1), 2 E_d / (E_d + 1))` (the mean diameter is the nominal one).
    pub fn wheel_factors(&self) -> (f64, f64) {
        let e = self.wheel_ratio;
        (2.0 / (e + 1.0), 2.0 * e / (e + 1.0))
    }

    /// Drive constants from the shared [`khepera_protocol::motion::DriveConfig`] (mm per pulse,
    /// wheel base, speed units); the rest from [`DriveParams::KHEPERA3`].
    pub fn from_drive_config(cfg: &khepera_protocol::motion::DriveConfig) -> Self {
        Self {
            mm_per_pulse: cfg.mm_per_pulse,
            wheel_base_mm: cfg.wheel_base_mm,
            units_per_mm_s: cfg.speed_units_per_mm_s,
            ..Self::KHEPERA3
        }
    }

    /// The shared [`khepera_protocol::motion::DriveConfig`] with these drive constants (for the
    /// on-board motion compiler); compiler settings are the defaults.
    pub fn to_drive_config(&self) -> khepera_protocol::motion::DriveConfig {
        khepera_protocol::motion::DriveConfig {
            mm_per_pulse: self.mm_per_pulse,
            wheel_base_mm: self.wheel_base_mm,
            speed_units_per_mm_s: self.units_per_mm_s,
            ..khepera_protocol::motion::DriveConfig::default()
        }
    }

    /// A `J` acceleration value to pulses per second squared.
    pub fn acc_to_pulses_s2(&self, acc: i32) -> f64 {
        acc as f64 * self.acc_mm_s2_per_unit / self.mm_per_pulse
    }

    /// Speed units to pulses per second.
    pub fn units_to_pulses_s(&self, units: f64) -> f64 {
        units / self.units_per_mm_s / self.mm_per_pulse
    }

    /// Pulses per second to speed units.
    pub fn pulses_s_to_units(&self, pulses_s: f64) -> f64 {
        pulses_s * self.mm_per_pulse * self.units_per_mm_s
    }
}

impl Default for DriveParams {
    fn default() -> Self {
        Self::KHEPERA3
    }
}

/// The speed profile of `J`: used by `F` (both values) and `D` (acceleration) and `P` (speed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Profile {
    /// Cruise speed of position moves, speed units.
    pub max_speed: i32,
    /// Acceleration, in units of [`DriveParams::acc_mm_s2_per_unit`].
    pub acc: i32,
}

impl Profile {
    /// The profile at power-on (and the host's default): 15 000 units (about 104 mm/s),
    /// acceleration 10 (200 mm/s² by default).
    pub const POWER_ON: Profile = Profile { max_speed: 15_000, acc: 10 };
}

impl Default for Profile {
    fn default() -> Self {
        Self::POWER_ON
    }
}

/// What one wheel's controller is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Speed regulation towards a target, pulses per second.
    Speed(f64),
    /// Open loop: the wheel runs at this speed, pulses per second, without ramp.
    OpenLoop(f64),
    /// Position control towards a target count.
    Position {
        /// Target, in counter pulses.
        target: f64,
        /// `true` for the trapezoidal profile (`F`), `false` for direct (`P`).
        profiled: bool,
    },
}

/// One wheel: continuous position (counter frame), speed, and its controller mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Position in pulses, in the frame of the position counter.
    pub pos: f64,
    /// Speed in pulses per second.
    pub vel: f64,
    /// Controller mode.
    pub control: Control,
}

impl Wheel {
    /// A wheel at rest at count 0.
    pub const REST: Wheel = Wheel { pos: 0.0, vel: 0.0, control: Control::Speed(0.0) };

    /// The position counter as the encoder reads it: the nearest whole pulse, wrapped to 32 bits.
    pub fn counter(&self) -> i32 {
        let r = libm::round(self.pos);
        (r as i64) as i32
    }

    /// `true` when the wheel is at rest and will stay there.
    pub fn is_idle(&self) -> bool {
        self.vel == 0.0
            && match self.control {
                Control::Speed(t) | Control::OpenLoop(t) => t == 0.0,
                Control::Position { target, .. } => target == self.pos,
            }
    }

    /// Advance by `dt` seconds with acceleration `acc` and cruise speed `vmax` (pulses/s², /s);
    /// returns the wheel travel of the step, pulses.
    fn step(&mut self, dt: f64, acc: f64, vmax: f64, vlimit: f64) -> f64 {
        let start = self.pos;
        match self.control {
            Control::Speed(target) => {
                let target = target.clamp(-vlimit, vlimit);
                self.vel = approach(self.vel, target, acc * dt);
                self.pos += self.vel * dt;
            }
            Control::OpenLoop(v) => {
                self.vel = v;
                self.pos += v * dt;
            }
            Control::Position { target, profiled } => {
                let d = target - self.pos;
                if d == 0.0 && (!profiled || self.vel == 0.0) {
                    self.vel = 0.0;
                } else {
                    let v_des = if profiled {
                        // Fastest speed from which the target can still be reached braking at
                        // `acc` in steps of `dt` (the discrete form of v = sqrt(2 a d)), capped
                        // by the cruise speed.
                        let h = 0.5 * acc * dt;
                        let v_stop = libm::sqrt(h * h + 2.0 * acc * d.abs()) - h;
                        libm::copysign(vmax.min(v_stop), d)
                    } else {
                        libm::copysign(vmax, d)
                    };
                    self.vel = if !profiled
                        || (v_des.signum() == self.vel.signum() && v_des.abs() < self.vel.abs())
                    {
                        // Direct mode, or braking along the stopping curve.
                        v_des
                    } else {
                        approach(self.vel, v_des, acc * dt)
                    };
                    let next = self.pos + self.vel * dt;
                    // Reaching (or passing) the target ends the move exactly on it.
                    if (target - next) * d <= 0.0 {
                        self.pos = target;
                        self.vel = 0.0;
                    } else {
                        self.pos = next;
                    }
                }
            }
        }
        self.pos - start
    }
}

fn approach(v: f64, target: f64, max_change: f64) -> f64 {
    if (target - v).abs() <= max_change {
        target
    } else if target > v {
        v + max_change
    } else {
        v - max_change
    }
}

/// How far a robot's odometry is off: presets of [`DriveParams`]'s true wheel base, diameter
/// ratio and slip against the nominal Khepera III the host assumes.
///
/// UMBmark (Borenstein & Feng 1996) finds systematic errors of this size on uncalibrated
/// differential-drive robots and reduces them by about an order of magnitude with its
/// correction; slip is a property of the floor and the wheels, which no calibration removes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OdometryError {
    /// After a UMBmark calibration: wheel base and diameter ratio 0.1 % off, 1 % slip.
    Calibrated,
    /// An uncalibrated robot: wheel base 1 % longer, right wheel 1 % larger, 1 % slip.
    Typical,
    /// A worn robot on a slippery floor: 2 %, 2 %, 3 % slip.
    Poor,
}

impl OdometryError {
    /// `(relative wheel base error, diameter ratio, slip)` of the preset.
    pub fn errors(self) -> (f64, f64, f64) {
        match self {
            OdometryError::Calibrated => (0.001, 1.001, 0.01),
            OdometryError::Typical => (0.01, 1.01, 0.01),
            OdometryError::Poor => (0.02, 1.02, 0.03),
        }
    }

    /// `params` (the nominal robot) with this preset's true wheel base, ratio and slip.
    pub fn apply(self, params: DriveParams) -> DriveParams {
        let (base, ratio, slip) = self.errors();
        DriveParams {
            wheel_base_mm: params.wheel_base_mm * (1.0 + base),
            wheel_ratio: ratio,
            slip,
            ..params
        }
    }
}

/// A pose in the image frame: millimetres, heading in radians from +x towards +y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x, mm, to the right.
    pub x_mm: f64,
    /// y, mm, downwards.
    pub y_mm: f64,
    /// Heading, radians, from +x towards +y, normalised to `(-π, π]`.
    pub heading: f64,
}

impl Pose {
    /// A pose from coordinates in mm and a heading in degrees.
    pub fn from_degrees(x_mm: f64, y_mm: f64, heading_deg: f64) -> Self {
        Self { x_mm, y_mm, heading: wrap_angle(heading_deg.to_radians()) }
    }

    /// Heading in degrees, `(-180, 180]`.
    pub fn heading_deg(&self) -> f64 {
        self.heading.to_degrees()
    }
}

/// Wrap an angle to `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = libm::fmod(a, 2.0 * PI);
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}

/// Largest slip draw, in standard deviations (a physical error is bounded).
pub const SLIP_CUT_SIGMA: f64 = 3.0;

/// The simulated robot base: two wheels, the profile, and the pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Drive constants.
    pub params: DriveParams,
    /// Current speed profile (`J`).
    pub profile: Profile,
    /// Left wheel.
    pub left: Wheel,
    /// Right wheel.
    pub right: Wheel,
    /// Pose in the image frame.
    pub pose: Pose,
    /// The slip of the current move, per wheel (relative travel error while ramping).
    pub slip_now: (f64, f64),
    noise: XorShift64,
}

impl Robot {
    /// A robot at rest at `pose`, counters zero, power-on profile; slip drawn with seed 0.
    pub fn new(params: DriveParams, pose: Pose) -> Self {
        Self::with_seed(params, pose, 0)
    }

    /// [`Robot::new`] with the slip generator seeded by `seed`.
    pub fn with_seed(params: DriveParams, pose: Pose, seed: u64) -> Self {
        Self {
            params,
            profile: Profile::POWER_ON,
            left: Wheel::REST,
            right: Wheel::REST,
            pose,
            slip_now: (0.0, 0.0),
            noise: XorShift64::new(seed ^ SLIP_STREAM),
        }
    }

    /// A new motion command: each wheel draws its slip for the move.
    fn new_move(&mut self) {
        let s = self.params.slip;
        if s > 0.0 {
            let cut = SLIP_CUT_SIGMA;
            let l = self.noise.gaussian().clamp(-cut, cut) * s;
            let r = self.noise.gaussian().clamp(-cut, cut) * s;
            self.slip_now = (l, r);
        }
    }

    /// `true` when neither wheel moves nor will move without a new command.
    pub fn is_idle(&self) -> bool {
        self.left.is_idle() && self.right.is_idle()
    }

    /// `true` while a wheel turns.
    pub fn is_moving(&self) -> bool {
        self.left.vel != 0.0 || self.right.vel != 0.0
    }

    fn speed_limit(&self) -> f64 {
        self.params.units_to_pulses_s(self.params.max_regulated_speed as f64)
    }

    /// `D`: speed targets, speed units (clamped to the regulated maximum).
    pub fn set_speed(&mut self, left: i32, right: i32) {
        let lim = self.params.max_regulated_speed;
        let l = self.params.units_to_pulses_s(left.clamp(-lim, lim) as f64);
        let r = self.params.units_to_pulses_s(right.clamp(-lim, lim) as f64);
        self.left.control = Control::Speed(l);
        self.right.control = Control::Speed(r);
        self.new_move();
    }

    /// `L`: open-loop values, taken as speed units (clamped to the open-loop maximum).
    pub fn set_open_loop(&mut self, left: i32, right: i32) {
        let lim = self.params.max_open_loop;
        self.left.control =
            Control::OpenLoop(self.params.units_to_pulses_s(left.clamp(-lim, lim) as f64));
        self.right.control =
            Control::OpenLoop(self.params.units_to_pulses_s(right.clamp(-lim, lim) as f64));
        self.new_move();
    }

    /// `F` (`profiled`) or `P`: absolute position targets, counter pulses.
    pub fn move_to(&mut self, left: i32, right: i32, profiled: bool) {
        self.left.control = Control::Position { target: left as f64, profiled };
        self.right.control = Control::Position { target: right as f64, profiled };
        self.new_move();
    }

    /// `I`: set the position counters. Speed and open-loop modes keep running; a position move
    /// in progress stops and holds the new count (its target belonged to the old counter frame).
    pub fn set_counters(&mut self, left: i32, right: i32) {
        for (w, c) in [(&mut self.left, left), (&mut self.right, right)] {
            w.pos = c as f64;
            if let Control::Position { profiled, .. } = w.control {
                w.vel = 0.0;
                w.control = Control::Position { target: w.pos, profiled };
            }
        }
    }

    /// `J`: the speed profile (values below 1 are raised to 1).
    pub fn set_profile(&mut self, max_speed: i32, acc: i32) {
        let lim = self.params.max_regulated_speed;
        self.profile = Profile { max_speed: max_speed.clamp(1, lim), acc: acc.max(1) };
    }

    /// Stop both wheels at once (a collision, `M`, a reset).
    pub fn halt(&mut self) {
        for w in [&mut self.left, &mut self.right] {
            w.vel = 0.0;
            w.control = Control::Speed(0.0);
        }
    }

    /// Power-on state at the current pose: counters zero, motors stopped, power-on profile.
    pub fn power_on_reset(&mut self) {
        self.halt();
        self.left.pos = 0.0;
        self.right.pos = 0.0;
        self.profile = Profile::POWER_ON;
    }

    /// Speeds as `E` reports them, speed units.
    pub fn speeds(&self) -> (i32, i32) {
        let u = |w: &Wheel| libm::round(self.params.pulses_s_to_units(w.vel)) as i32;
        (u(&self.left), u(&self.right))
    }

    /// Counters as `R` reports them.
    pub fn counters(&self) -> (i32, i32) {
        (self.left.counter(), self.right.counter())
    }

    /// Advance by `dt` seconds; returns the pose before the step (to undo it on a collision).
    pub fn step(&mut self, dt: f64) -> Pose {
        let before = self.pose;
        let p = self.params;
        let acc = p.acc_to_pulses_s2(self.profile.acc);
        let vmax = p.units_to_pulses_s(self.profile.max_speed as f64);
        let vlimit = self.speed_limit();
        let (fl, fr) = p.wheel_factors();
        let (vl, vr) = (self.left.vel, self.right.vel);
        let mut dl = self.left.step(dt, acc, vmax, vlimit) * p.mm_per_pulse * fl;
        let mut dr = self.right.step(dt, acc, vmax, vlimit) * p.mm_per_pulse * fr;
        // Slip while a wheel's speed changes.
        if self.left.vel != vl {
            dl *= 1.0 + self.slip_now.0;
        }
        if self.right.vel != vr {
            dr *= 1.0 + self.slip_now.1;
        }
        let ds = 0.5 * (dl + dr);
        let dth = (dl - dr) / p.wheel_base_mm;
        let mid = self.pose.heading + 0.5 * dth;
        // Chord of the arc: exact for constant wheel speeds over the step.
        let chord = if dth.abs() < 1e-9 { ds } else { ds * libm::sin(0.5 * dth) / (0.5 * dth) };
        self.pose.x_mm += chord * libm::cos(mid);
        self.pose.y_mm += chord * libm::sin(mid);
        self.pose.heading = wrap_angle(self.pose.heading + dth);
        before
    }
}

#[cfg(test)]
mod tests;
