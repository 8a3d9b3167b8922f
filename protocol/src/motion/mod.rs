//! Motion compiler: turns a plan (waypoints in mm) into the shortest stream of wheel-position
//! commands for a Khepera III, plus the drive-train helpers shared by the host and the simulator.
//!
//! # Frame and conventions
//! - **Image frame**: x to the right, y *down*, heading measured from +x towards +y, in radians.
//!   The map image is the floor seen from above (not mirrored), so a positive heading change is
//!   a **clockwise** turn on screen.
//! - **Wheels**: "left" is the first argument of `D`/`F`/`P`/`I` and of the `r`/`e` replies;
//!   a positive count change moves that wheel forward.
//! - **Kinematics** (the one convention everyone uses, see [`odometry_step`]): with wheel travels
//!   `sl`, `sr` (mm) and wheel base `B`,
//!   `ds = (sl + sr) / 2`, `dθ = (sl − sr) / B`, `x' = cos θ`, `y' = sin θ`.
//! - **Unequal wheels**: with [`DriveConfig::wheel_ratio`] `E_d = D_R / D_L` (UMBmark's
//!   diameter ratio, found by `isoc calibrate`) and the mean diameter nominal, a pulse moves the
//!   left wheel `2 / (E_d + 1)` and the right wheel `2 E_d / (E_d + 1)` times
//!   [`DriveConfig::mm_per_pulse`] ([`wheel_factors`]); a straight then needs unequal counts.
//!   With `E_d = 1` (the default) the compiler's output is the same as without it.
//!   A Khepera III runs both wheels of an `F` (or `P`) move with the same profile *in pulses*,
//!   each to its own target: with unequal wheels the larger one travels faster until the other
//!   stops, whatever the counts, so no pair of targets drives a straight line. The compiler
//!   therefore drives each straight as an arc of *equal* counts (curvature
//!   `κ = (f_l - f_r) / B`), aimed at its chord (half the arc's turn to the other side) so that it
//!   ends on the corner, and splits a leg whose arc would bow more than
//!   [`DriveConfig::max_sagitta_mm`] sideways (`s² κ / 8` for an arc of length `s`) into pieces,
//!   each re-aimed. Turns in place use each wheel's exact travel.
//!   Turning by `+Δθ` in place (clockwise on screen): left wheel `+Δθ·B/2`, right wheel
//!   `−Δθ·B/2` ([`wheel_travel_for_turn`]).
//!
//! # What the compiler does
//! 1. drops repeated waypoints and merges collinear ones (a waypoint within
//!    [`DriveConfig::merge_tolerance_mm`] of the straight line through its neighbours, with the
//!    path continuing forward, is not a corner);
//! 2. for each remaining corner: rotate in place towards it, then drive straight to it;
//!    each is **one** absolute position target for both wheels ([`Move`], sent as `F` with the
//!    `J` profile, or `P`); a move whose rounded targets equal the previous ones is dropped;
//! 3. rounding never accumulates: the targets are absolute counts, and every move is planned from
//!    the pose the robot will *actually* reach with the integer counts sent so far (dead
//!    reckoning of the integer targets, [`odometry_step`]), aiming at the exact plan waypoint.
//!    So the error of one move is corrected by the next one instead of adding up over thousands
//!    of moves. Rotations use the finest heading step the encoders allow (`mm_per_pulse / B`,
//!    by letting the two wheels differ by one pulse, which shifts the robot by half a pulse).
//!
//! Two rules keep the stream short: a corner closer than one pulse to where the robot already
//! is gets no move at all, and a rotation is skipped when driving on without it would miss the
//! corner sideways by at most half a pulse.
//!
//! The error left at a corner is bounded by about `mm_per_pulse + d·mm_per_pulse/(2B)` for a
//! straight of length `d` (heading quantisation times lever arm): below one pulse for straights
//! shorter than `B`, ~0.3 mm for a 1 m straight with the default constants. The next move
//! corrects it; the last straight has no next move, so a long one whose end would be missed by
//! more than half a pulse sideways is driven in two: to one wheel base short of the end, then,
//! re-aimed, to the end ([`FINAL_APPROACH_BASES`]): the mission ends within about a pulse of
//! the plan's last point. The compiler measures the errors
//! ([`MissionStats::max_rounding_error_mm`]).
//!
//! ```
//! use khepera_protocol::motion::{compile, DriveConfig, Move};
//! let cfg = DriveConfig::default();
//! let plan = [(0.0, 0.0), (100.0, 0.0), (200.0, 0.0), (200.0, 100.0)];
//! let mut out = [Move::ZERO; 8];
//! let stats = compile(&plan, None, &cfg, &mut out).unwrap();
//! // (100, 0) is merged away: straight 200 mm, rotate +90°, straight 100 mm.
//! assert_eq!(stats.moves, 3);
//! assert_eq!(out[0].left, 4292); // 200 mm / (128.8 / 2764) mm per pulse
//! ```
//!
//! The modules: [`kinematics`] (units, wheel travel and odometry, shared with the host and the
//! simulator), [`moves`] (what the compiler produces), [`compiler`] (the compiler and its
//! wrappers); the drive settings ([`DriveConfig`]) and the [`Pose`] are here. Everything is
//! re-exported here.

pub mod compiler;
pub mod kinematics;
pub mod moves;

pub use compiler::{
    aim_heading, compile, max_arc_mm, mission_commands, mission_stats, replay, rounding_error,
    Compiler,
};
pub use kinematics::{
    counts_to_mm, heading_from_counts, mm_to_counts, odometry_step, odometry_step_mm,
    pose_from_counts, speed_mm_s_to_units, speed_units_to_mm_s, trapezoid_time_s,
    turn_for_wheel_travel, wheel_factors, wheel_travel_for_turn, wheel_travel_mm, wrap_angle,
};
pub use moves::{CompileError, MissionStats, Move, MoveKind, FINAL_APPROACH_BASES};

use crate::text::Command;

/// Serial link speed used for [`MissionStats::link_time_s`] (bits per second, 10 bits a byte).
pub const LINK_BAUD: u32 = 115_200;

/// Length of the bare acknowledgement a move's command gets (`f\r\n` or `p\r\n`).
pub const ACK_LEN: usize = 3;

/// A robot pose in the image frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x in mm (right).
    pub x_mm: f64,
    /// y in mm (down).
    pub y_mm: f64,
    /// Heading in radians, from +x towards +y, wrapped to (−π, π].
    pub heading_rad: f64,
}

impl Pose {
    /// A pose.
    pub const fn new(x_mm: f64, y_mm: f64, heading_rad: f64) -> Self {
        Pose { x_mm, y_mm, heading_rad }
    }

    /// Euclidean distance between the positions, mm.
    pub fn distance_mm(&self, other: &Pose) -> f64 {
        libm::hypot(self.x_mm - other.x_mm, self.y_mm - other.y_mm)
    }

    /// Absolute heading difference, wrapped, radians in [0, π].
    pub fn heading_error_rad(&self, other: &Pose) -> f64 {
        wrap_angle(self.heading_rad - other.heading_rad).abs()
    }
}

/// Which position command a move is sent as.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TargetCommand {
    /// `F` with the trapezoidal profile set once by `J` (the default).
    #[default]
    Profiled,
    /// `P`: position target without profile.
    Direct,
}

/// Drive-train constants and compiler settings. `Default` is a Khepera III on firmware 2.x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveConfig {
    /// Wheel travel per encoder pulse, mm (firmware 2.x: 128.8 mm / 2764 pulses ≈ 0.0466;
    /// firmware 3.x docs: 0.03068).
    pub mm_per_pulse: f64,
    /// Distance between the wheels, mm (88).
    pub wheel_base_mm: f64,
    /// Ratio of the right wheel's diameter to the left's (UMBmark's `E_d`; 1: equal wheels).
    pub wheel_ratio: f64,
    /// Unequal wheels only: the largest sideways bow of a straight, mm (see the module notes);
    /// longer straights are driven in pieces.
    pub max_sagitta_mm: f64,
    /// Speed units per mm/s (firmware 2.x: 144.01; 3.x: 218.72).
    pub speed_units_per_mm_s: f64,
    /// Maximum speed of the `J` profile, speed units (≤ 43 000 under regulation).
    pub max_speed: i32,
    /// Acceleration of the `J` profile, firmware units (sent as is).
    pub acc: i32,
    /// Acceleration the `acc` setting is assumed to give, mm/s², used only for
    /// [`MissionStats::est_duration_s`]. Not documented by K-Team: an estimate, calibrate it.
    pub est_acc_mm_s2: f64,
    /// Fixed time added per move to the duration estimate (polling, settling), s.
    pub per_move_overhead_s: f64,
    /// Lateral tolerance for merging collinear waypoints, mm (0 merges only exact lines).
    pub merge_tolerance_mm: f64,
    /// `F` (with `J`) or `P`.
    pub target: TargetCommand,
}

impl DriveConfig {
    /// Khepera III, firmware 2.x (the default).
    pub const KHEPERA3_FW2: DriveConfig = DriveConfig {
        mm_per_pulse: 128.8 / 2764.0,
        wheel_base_mm: 88.0,
        wheel_ratio: 1.0,
        max_sagitta_mm: 1.0,
        speed_units_per_mm_s: 144.01,
        max_speed: 15_000,
        acc: 10,
        est_acc_mm_s2: 200.0,
        per_move_overhead_s: 0.0,
        merge_tolerance_mm: 0.01,
        target: TargetCommand::Profiled,
    };

    /// Khepera III, firmware 3.x constants (0.03068 mm per pulse, 218.72 units per mm/s).
    pub const KHEPERA3_FW3: DriveConfig = DriveConfig {
        mm_per_pulse: 0.03068,
        speed_units_per_mm_s: 218.72,
        ..DriveConfig::KHEPERA3_FW2
    };

    /// Checks every constant is finite and in range.
    pub fn validate(&self) -> Result<(), CompileError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if pos(self.mm_per_pulse)
            && pos(self.wheel_base_mm)
            && pos(self.wheel_ratio)
            && pos(self.max_sagitta_mm)
            && pos(self.speed_units_per_mm_s)
            && pos(self.est_acc_mm_s2)
            && self.max_speed > 0
            && self.acc > 0
            && self.per_move_overhead_s.is_finite()
            && self.per_move_overhead_s >= 0.0
            && self.merge_tolerance_mm.is_finite()
            && self.merge_tolerance_mm >= 0.0
        {
            Ok(())
        } else {
            Err(CompileError::InvalidConfig)
        }
    }

    /// Maximum profile speed in mm/s.
    pub fn max_speed_mm_s(&self) -> f64 {
        speed_units_to_mm_s(self.max_speed, self)
    }

    /// The commands sent once before the moves: `I,l0,l0` (counters to zero: the compiler's
    /// targets start from 0) and, for [`TargetCommand::Profiled`], `J,l<max_speed>,l<acc>`.
    /// Returns the array and how many of its entries are used.
    pub fn prelude(&self) -> ([Command; 2], usize) {
        let set = Command::SetPosition { left: 0, right: 0 };
        match self.target {
            TargetCommand::Profiled => {
                ([set, Command::SpeedProfile { max_speed: self.max_speed, acc: self.acc }], 2)
            }
            TargetCommand::Direct => ([set, set], 1),
        }
    }
}

impl Default for DriveConfig {
    fn default() -> Self {
        DriveConfig::KHEPERA3_FW2
    }
}
