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
//! **Frames.** Poses are in the image frame of the map, in millimetres: x to the right, y
//! downwards, heading in radians from +x towards +y. Seen from above with y pointing down, the
//! robot's left is at `heading - 90°`; so when the right wheel runs faster than the left (a left
//! turn), the heading *decreases*: `d(heading) = (d_left - d_right) / wheel_base`.

use core::f64::consts::PI;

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
    };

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
}

impl Robot {
    /// A robot at rest at `pose`, counters zero, power-on profile.
    pub fn new(params: DriveParams, pose: Pose) -> Self {
        Self { params, profile: Profile::POWER_ON, left: Wheel::REST, right: Wheel::REST, pose }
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
    }

    /// `L`: open-loop values, taken as speed units (clamped to the open-loop maximum).
    pub fn set_open_loop(&mut self, left: i32, right: i32) {
        let lim = self.params.max_open_loop;
        self.left.control =
            Control::OpenLoop(self.params.units_to_pulses_s(left.clamp(-lim, lim) as f64));
        self.right.control =
            Control::OpenLoop(self.params.units_to_pulses_s(right.clamp(-lim, lim) as f64));
    }

    /// `F` (`profiled`) or `P`: absolute position targets, counter pulses.
    pub fn move_to(&mut self, left: i32, right: i32, profiled: bool) {
        self.left.control = Control::Position { target: left as f64, profiled };
        self.right.control = Control::Position { target: right as f64, profiled };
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
        let dl = self.left.step(dt, acc, vmax, vlimit) * p.mm_per_pulse;
        let dr = self.right.step(dt, acc, vmax, vlimit) * p.mm_per_pulse;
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
mod tests {
    use super::*;

    fn run_until_idle(r: &mut Robot, max_s: f64) -> f64 {
        let dt = 0.001;
        let mut t = 0.0;
        while !r.is_idle() && t < max_s {
            r.step(dt);
            t += dt;
        }
        t
    }

    #[test]
    fn one_wheel_turn_is_128_8_mm_straight() {
        let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
        r.move_to(2764, 2764, true);
        let t = run_until_idle(&mut r, 10.0);
        assert!(r.is_idle(), "still moving after {t} s");
        assert_eq!(r.counters(), (2764, 2764));
        assert!((r.pose.x_mm - 128.8).abs() < 0.05, "{:?}", r.pose);
        assert!(r.pose.y_mm.abs() < 1e-9 && r.pose.heading.abs() < 1e-9);
    }

    #[test]
    fn opposite_counts_turn_in_place() {
        let p = DriveParams::KHEPERA3;
        let mut r = Robot::new(p, Pose::default());
        // Left forward, right backward: a right turn, heading grows (towards +y).
        r.move_to(500, -500, true);
        run_until_idle(&mut r, 10.0);
        let want = 2.0 * 500.0 * p.mm_per_pulse / p.wheel_base_mm;
        assert!((r.pose.heading - want).abs() < 1e-9, "{} vs {want}", r.pose.heading);
        assert!(r.pose.x_mm.hypot(r.pose.y_mm) < 1e-9);
    }

    #[test]
    fn trapezoid_respects_profile() {
        let p = DriveParams::KHEPERA3;
        let mut r = Robot::new(p, Pose::default());
        r.set_profile(10_000, 10);
        r.move_to(20_000, 20_000, true);
        let acc = p.acc_to_pulses_s2(10);
        let vmax = p.units_to_pulses_s(10_000.0);
        let mut prev = 0.0;
        let mut peak: f64 = 0.0;
        for _ in 0..20_000 {
            r.step(0.001);
            let v = r.left.vel;
            assert!(v <= vmax + 1e-9);
            assert!(
                (v - prev).abs() <= acc * 0.001 * 1.001 + 1e-9 || v == 0.0,
                "dv {} > {} at v {v}, d {}",
                (v - prev).abs(),
                acc * 0.001,
                20_000.0 - r.left.pos
            );
            peak = peak.max(v);
            prev = v;
            if r.is_idle() {
                break;
            }
        }
        assert!(r.is_idle());
        assert_eq!(r.counters(), (20_000, 20_000));
        assert!((peak - vmax).abs() < 1e-6, "cruise speed reached");
    }

    #[test]
    fn speed_ramps_and_is_reported_in_units() {
        let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
        r.set_speed(20_000, -20_000);
        r.step(0.1);
        let (l, _) = r.speeds();
        assert_eq!(l, 2_880, "0.1 s at 200 mm/s² = 20 mm/s");
        for _ in 0..1000 {
            r.step(0.001);
        }
        assert_eq!(r.speeds(), (20_000, -20_000), "0.69 s to reach 139 mm/s");
        r.set_speed(99_999, 0);
        for _ in 0..6000 {
            r.step(0.001);
        }
        assert_eq!(r.speeds().0, 43_000, "clamped to the regulated maximum");
    }

    #[test]
    fn direct_move_runs_at_max_speed() {
        let mut r = Robot::new(DriveParams::KHEPERA3, Pose::default());
        r.move_to(1000, 1000, false);
        r.step(0.001);
        assert_eq!(r.speeds(), (15_000, 15_000));
        run_until_idle(&mut r, 5.0);
        assert_eq!(r.counters(), (1000, 1000));
    }

    #[test]
    fn counters_quantise_and_wrap() {
        let mut w = Wheel::REST;
        w.pos = 10.4;
        assert_eq!(w.counter(), 10);
        w.pos = -10.6;
        assert_eq!(w.counter(), -11);
        w.pos = i32::MAX as f64 + 1.0;
        assert_eq!(w.counter(), i32::MIN);
    }

    #[test]
    fn wrap_angle_range() {
        for a in [-10.0, -PI, 0.0, PI, 7.0] {
            let w = wrap_angle(a);
            assert!(w > -PI - 1e-12 && w <= PI + 1e-12);
            assert!((libm::sin(w) - libm::sin(a)).abs() < 1e-9);
        }
    }
}
