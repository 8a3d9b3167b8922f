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

use crate::text::{Command, MAX_COMMAND_LEN};
use core::f64::consts::PI;
use core::fmt;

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

// ---------------------------------------------------------------------------------------------
// Conversion helpers (shared with the host and the simulator)

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let r = libm::remainder(a, 2.0 * PI);
    if r <= -PI {
        r + 2.0 * PI
    } else {
        r
    }
}

/// mm/s → speed units (rounded, saturating at the `i32` range).
pub fn speed_mm_s_to_units(mm_s: f64, cfg: &DriveConfig) -> i32 {
    let u = libm::round(mm_s * cfg.speed_units_per_mm_s);
    if u.is_nan() {
        0
    } else {
        u.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }
}

/// Speed units → mm/s.
pub fn speed_units_to_mm_s(units: i32, cfg: &DriveConfig) -> f64 {
    f64::from(units) / cfg.speed_units_per_mm_s
}

/// Wheel travel in mm → encoder counts (exact, not rounded).
pub fn mm_to_counts(mm: f64, cfg: &DriveConfig) -> f64 {
    mm / cfg.mm_per_pulse
}

/// Encoder counts → wheel travel in mm, for a wheel of the nominal diameter.
pub fn counts_to_mm(counts: i64, cfg: &DriveConfig) -> f64 {
    counts as f64 * cfg.mm_per_pulse
}

/// What a pulse moves each wheel, as multiples of [`DriveConfig::mm_per_pulse`]:
/// `(2 / (E_d + 1), 2 E_d / (E_d + 1))` with `E_d` = [`DriveConfig::wheel_ratio`]; `(1, 1)`
/// for equal wheels.
pub fn wheel_factors(cfg: &DriveConfig) -> (f64, f64) {
    let e = cfg.wheel_ratio;
    (2.0 / (e + 1.0), 2.0 * e / (e + 1.0))
}

/// Counter changes of the two wheels → their travels in mm (with [`wheel_factors`]).
pub fn wheel_travel_mm(d_left: i64, d_right: i64, cfg: &DriveConfig) -> (f64, f64) {
    let (fl, fr) = wheel_factors(cfg);
    (counts_to_mm(d_left, cfg) * fl, counts_to_mm(d_right, cfg) * fr)
}

/// Exact wheel travels `(left, right)` in mm for an in-place turn by `dtheta_rad`
/// (positive = towards +y = clockwise on screen): `(+Δθ·B/2, −Δθ·B/2)`.
pub fn wheel_travel_for_turn(dtheta_rad: f64, cfg: &DriveConfig) -> (f64, f64) {
    let s = dtheta_rad * cfg.wheel_base_mm / 2.0;
    (s, -s)
}

/// Heading change (rad) produced by wheel travels `left_mm`, `right_mm`: `(sl − sr) / B`.
pub fn turn_for_wheel_travel(left_mm: f64, right_mm: f64, cfg: &DriveConfig) -> f64 {
    (left_mm - right_mm) / cfg.wheel_base_mm
}

/// Heading implied by absolute counters, given the heading `heading0_rad` the robot had when
/// its counters were `(0, 0)` (wrapped to (−π, π]).
pub fn heading_from_counts(heading0_rad: f64, left: i64, right: i64, cfg: &DriveConfig) -> f64 {
    let (fl, fr) = wheel_factors(cfg);
    let d = if fl == fr { (left - right) as f64 } else { left as f64 * fl - right as f64 * fr };
    wrap_angle(heading0_rad + d * cfg.mm_per_pulse / cfg.wheel_base_mm)
}

/// Dead reckoning for one step of `d_left`, `d_right` encoder counts, assuming both wheels run
/// at constant speed ratio during the step (an exact circular arc; exact for the compiler's
/// rotations and straights). Use small steps for general motion.
pub fn odometry_step(pose: Pose, d_left: i64, d_right: i64, cfg: &DriveConfig) -> Pose {
    let (sl, sr) = wheel_travel_mm(d_left, d_right, cfg);
    odometry_step_mm(pose, sl, sr, cfg)
}

/// [`odometry_step`] with wheel travels in mm.
pub fn odometry_step_mm(pose: Pose, left_mm: f64, right_mm: f64, cfg: &DriveConfig) -> Pose {
    let ds = (left_mm + right_mm) / 2.0;
    let dth = turn_for_wheel_travel(left_mm, right_mm, cfg);
    let th = pose.heading_rad;
    let (dx, dy) = if dth.abs() < 1e-9 {
        // Second-order expansion of the arc: exact to ~1e-18 relative here.
        let mid = th + dth / 2.0;
        (ds * libm::cos(mid), ds * libm::sin(mid))
    } else {
        let r = ds / dth;
        (r * (libm::sin(th + dth) - libm::sin(th)), r * (libm::cos(th) - libm::cos(th + dth)))
    };
    Pose { x_mm: pose.x_mm + dx, y_mm: pose.y_mm + dy, heading_rad: wrap_angle(th + dth) }
}

/// Inverse odometry between two absolute counter readings: the pose after going from counters
/// `from` to counters `to` (as one arc) starting at `pose`.
pub fn pose_from_counts(pose: Pose, from: (i32, i32), to: (i32, i32), cfg: &DriveConfig) -> Pose {
    odometry_step(
        pose,
        i64::from(to.0) - i64::from(from.0),
        i64::from(to.1) - i64::from(from.1),
        cfg,
    )
}

/// Time for one wheel to travel `distance_mm` with a trapezoidal profile (peak `v_mm_s`,
/// acceleration `a_mm_s2`); triangular when too short to reach the peak.
pub fn trapezoid_time_s(distance_mm: f64, v_mm_s: f64, a_mm_s2: f64) -> f64 {
    let d = distance_mm.abs();
    if d == 0.0 {
        return 0.0;
    }
    if d >= v_mm_s * v_mm_s / a_mm_s2 {
        d / v_mm_s + v_mm_s / a_mm_s2
    } else {
        2.0 * libm::sqrt(d / a_mm_s2)
    }
}

// ---------------------------------------------------------------------------------------------
// Moves and the compiler

/// Whether a move turns in place or drives straight.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MoveKind {
    /// In-place rotation (the two wheels move by opposite amounts, ±1 pulse).
    #[default]
    Rotate,
    /// Straight line (both wheels move by the same amount).
    Straight,
}

/// One compiled move: absolute wheel targets, sent as one `F` (or `P`) command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Move {
    /// Left wheel absolute target, counts.
    pub left: i32,
    /// Right wheel absolute target, counts.
    pub right: i32,
    /// Rotation or straight.
    pub kind: MoveKind,
    /// The exact planned pose after the move: the plan's corner (for a rotation: the corner it
    /// turns at) and the plan's heading of the next leg.
    pub pose_after: Pose,
    /// The pose reached by dead reckoning of the integer targets ([`odometry_step`]) — what an
    /// ideal robot reaches.
    pub pose_counts: Pose,
}

impl Move {
    /// An all-zero move, to initialise output buffers.
    pub const ZERO: Move = Move {
        left: 0,
        right: 0,
        kind: MoveKind::Rotate,
        pose_after: Pose::new(0.0, 0.0, 0.0),
        pose_counts: Pose::new(0.0, 0.0, 0.0),
    };

    /// The command that executes this move (`F` or `P`, per `cfg.target`).
    pub fn command(&self, cfg: &DriveConfig) -> Command {
        match cfg.target {
            TargetCommand::Profiled => Command::MoveTo { left: self.left, right: self.right },
            TargetCommand::Direct => Command::MoveToDirect { left: self.left, right: self.right },
        }
    }

    /// Position error of the move's integer targets against the plan, mm.
    pub fn rounding_error_mm(&self) -> f64 {
        self.pose_counts.distance_mm(&self.pose_after)
    }
}

/// Compilation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompileError {
    /// A [`DriveConfig`] constant is non-finite, zero or negative.
    InvalidConfig,
    /// Waypoint `index` (or the start heading, `usize::MAX`) is NaN or infinite.
    NonFinite {
        /// Index of the offending waypoint.
        index: usize,
    },
    /// Move number `move_index` would need a counter beyond the `i32` range.
    CounterOverflow {
        /// Index of the move that overflows.
        move_index: usize,
    },
    /// The output buffer holds fewer moves than the plan needs.
    OutputFull {
        /// Capacity of the buffer.
        capacity: usize,
    },
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CompileError::InvalidConfig => f.write_str("invalid drive configuration"),
            CompileError::NonFinite { index } => write!(f, "waypoint {index} is not finite"),
            CompileError::CounterOverflow { move_index } => {
                write!(f, "move {move_index} overflows the 32-bit position counters")
            }
            CompileError::OutputFull { capacity } => {
                write!(f, "output buffer of {capacity} moves is too small")
            }
        }
    }
}

/// Size, duration and accuracy of a compiled mission.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionStats {
    /// Waypoints given.
    pub waypoints_in: usize,
    /// Corners kept after dropping repeats and merging collinear waypoints.
    pub corners: usize,
    /// Moves (= position commands).
    pub moves: usize,
    /// Of which rotations.
    pub rotations: usize,
    /// Of which straights.
    pub straights: usize,
    /// Commands on the wire: the [`DriveConfig::prelude`] plus one per move.
    pub commands: usize,
    /// Bytes of those commands on the wire (terminators included).
    pub wire_bytes: usize,
    /// Bytes of the robot's acknowledgements ([`ACK_LEN`] per command).
    pub reply_bytes: usize,
    /// Time the bytes take on a [`LINK_BAUD`] link (requests + replies), s.
    pub link_time_s: f64,
    /// Estimated motion time: trapezoidal profile per move plus the per-move overhead, s.
    pub est_duration_s: f64,
    /// Straight distance driven, mm.
    pub path_length_mm: f64,
    /// Sum of |rotation|, rad.
    pub total_rotation_rad: f64,
    /// Largest distance between the pose reached with the integer counts and the planned pose
    /// over all moves, mm.
    pub max_rounding_error_mm: f64,
    /// Largest heading error of the same, rad.
    pub max_heading_error_rad: f64,
    /// Final absolute counter targets `(left, right)`.
    pub final_counts: (i32, i32),
    /// The heading the robot must have at the start (counters `(0, 0)`), rad.
    pub start_heading_rad: f64,
}

/// A final straight longer than this many wheel bases gets a last re-aim one wheel base before
/// its end (the end error of a straight grows with its length; see the module notes).
pub const FINAL_APPROACH_BASES: f64 = 2.0;

/// An incremental, allocation-free compiler: an iterator of moves over a borrowed plan.
/// [`compile`] and [`mission_stats`] are thin wrappers.
#[derive(Clone, Debug)]
pub struct Compiler<'a> {
    cfg: DriveConfig,
    wp: &'a [(f64, f64)],
    /// Next waypoint index to read.
    next: usize,
    /// Last corner (exact plan point) and the candidate end of the current straight run.
    anchor: (f64, f64),
    candidate: Option<(f64, f64)>,
    /// Heading when the counters were (0, 0); `None` until the first leg is known.
    heading0: Option<f64>,
    /// Absolute integer targets sent so far.
    counts: (i64, i64),
    /// Dead-reckoned pose of those targets.
    pose: Pose,
    /// A straight queued after a rotation was emitted: (corner, plan heading).
    pending_straight: Option<((f64, f64), f64)>,
    /// The plan's last point, held back while the robot drives to a point
    /// [`FINAL_APPROACH_BASES`] wheel bases before it (see [`Compiler`]'s `next`).
    final_corner: Option<(f64, f64)>,
    /// Unequal wheels: the end of a leg (and its plan heading) held back while the robot drives
    /// an arc to a point on the way (see [`DriveConfig::max_sagitta_mm`]).
    arc_corner: Option<((f64, f64), f64)>,
    /// Drive a long last straight in two (see [`Compiler::final_approach`]).
    final_approach: bool,
    stats: MissionStats,
    error: Option<CompileError>,
    done: bool,
}

fn finite(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

impl<'a> Compiler<'a> {
    /// A compiler for `waypoints_mm` (image frame). `start_heading_rad`: the robot's heading at
    /// the first waypoint; `None` means "already facing the first leg" (no initial rotation).
    pub fn new(
        waypoints_mm: &'a [(f64, f64)],
        start_heading_rad: Option<f64>,
        cfg: &DriveConfig,
    ) -> Self {
        let mut c = Compiler {
            cfg: *cfg,
            wp: waypoints_mm,
            next: 1,
            anchor: waypoints_mm.first().copied().unwrap_or((0.0, 0.0)),
            candidate: None,
            heading0: start_heading_rad.map(wrap_angle),
            counts: (0, 0),
            pose: Pose::default(),
            pending_straight: None,
            final_corner: None,
            arc_corner: None,
            final_approach: true,
            stats: MissionStats { waypoints_in: waypoints_mm.len(), ..MissionStats::default() },
            error: None,
            done: waypoints_mm.is_empty(),
        };
        let (prelude, n) = cfg.prelude();
        c.stats.commands = n;
        c.stats.wire_bytes = prelude[..n].iter().map(Command::wire_len).sum();
        c.stats.reply_bytes = n * ACK_LEN;
        if let Err(e) = cfg.validate() {
            c.fail(e);
        } else if let Some(h) = start_heading_rad {
            if !h.is_finite() {
                c.fail(CompileError::NonFinite { index: usize::MAX });
            }
        }
        if !c.done && !finite(c.anchor) {
            c.fail(CompileError::NonFinite { index: 0 });
        }
        c.pose = Pose::new(c.anchor.0, c.anchor.1, c.heading0.unwrap_or(0.0));
        c.stats.start_heading_rad = c.pose.heading_rad;
        c
    }

    /// Whether a long last straight is driven in two, re-aimed one wheel base before its end
    /// (the default: the mission then ends within about a pulse). A caller that compiles one
    /// move at a time from a measured pose, and measures again after it, turns it off.
    pub fn final_approach(mut self, on: bool) -> Self {
        self.final_approach = on;
        self
    }

    fn fail(&mut self, e: CompileError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        self.done = true;
    }

    /// The error that stopped the compiler, if any.
    pub fn error(&self) -> Option<CompileError> {
        self.error
    }

    /// Statistics so far (complete once the iterator returned `None`).
    pub fn stats(&self) -> MissionStats {
        self.stats
    }

    /// The next corner of the merged plan, or `None` at the end.
    fn next_corner(&mut self) -> Option<(f64, f64)> {
        let tol = self.cfg.merge_tolerance_mm;
        while self.next < self.wp.len() {
            let i = self.next;
            let c = self.wp[i];
            if !finite(c) {
                self.fail(CompileError::NonFinite { index: i });
                return None;
            }
            self.next += 1;
            let a = self.anchor;
            let Some(b) = self.candidate else {
                if c != a {
                    self.candidate = Some(c);
                }
                continue;
            };
            if c == b {
                continue;
            }
            // Does c continue the straight line a -> b?
            let (ux, uy) = (b.0 - a.0, b.1 - a.1);
            let len = libm::hypot(ux, uy);
            let (vx, vy) = (c.0 - b.0, c.1 - b.1);
            let lateral = (ux * (c.1 - a.1) - uy * (c.0 - a.0)).abs() / len;
            let forward = ux * vx + uy * vy > 0.0;
            if forward && lateral <= tol {
                self.candidate = Some(c);
                continue;
            }
            self.anchor = b;
            self.candidate = Some(c);
            self.stats.corners += 1;
            return Some(b);
        }
        let b = self.candidate.take()?;
        self.anchor = b;
        self.stats.corners += 1;
        Some(b)
    }

    /// Check, record and return a move to the absolute targets `t`.
    fn emit(&mut self, t: (i64, i64), kind: MoveKind, plan: Pose) -> Option<Move> {
        let range = i64::from(i32::MIN)..=i64::from(i32::MAX);
        if !range.contains(&t.0) || !range.contains(&t.1) {
            self.fail(CompileError::CounterOverflow { move_index: self.stats.moves });
            return None;
        }
        let (dl, dr) = (t.0 - self.counts.0, t.1 - self.counts.1);
        self.pose = odometry_step(self.pose, dl, dr, &self.cfg);
        // Heading from the absolute counters, so it carries no summation error.
        self.pose.heading_rad =
            heading_from_counts(self.heading0.unwrap_or(0.0), t.0, t.1, &self.cfg);
        self.counts = t;
        let cfg = &self.cfg;
        let m = Move {
            left: t.0 as i32,
            right: t.1 as i32,
            kind,
            pose_after: plan,
            pose_counts: self.pose,
        };
        let s = &mut self.stats;
        s.moves += 1;
        s.commands += 1;
        s.wire_bytes += m.command(cfg).wire_len();
        s.reply_bytes += ACK_LEN;
        s.link_time_s = (s.wire_bytes + s.reply_bytes) as f64 * 10.0 / f64::from(LINK_BAUD);
        let (ml, mr) = wheel_travel_mm(dl, dr, cfg);
        let wheel = ml.abs().max(mr.abs());
        let v = cfg.max_speed_mm_s();
        s.est_duration_s += cfg.per_move_overhead_s
            + match cfg.target {
                TargetCommand::Profiled => trapezoid_time_s(wheel, v, cfg.est_acc_mm_s2),
                TargetCommand::Direct => wheel / v,
            };
        match kind {
            MoveKind::Rotate => {
                s.rotations += 1;
                s.total_rotation_rad += turn_for_wheel_travel(ml, mr, cfg).abs();
            }
            MoveKind::Straight => {
                s.straights += 1;
                // (Equal wheels: summed in counts, as the figures were before the ratio.)
                let both = if ml == counts_to_mm(dl, cfg) && mr == counts_to_mm(dr, cfg) {
                    counts_to_mm(dl + dr, cfg)
                } else {
                    ml + mr
                };
                s.path_length_mm += both.abs() / 2.0;
            }
        }
        s.max_rounding_error_mm = s.max_rounding_error_mm.max(m.rounding_error_mm());
        s.max_heading_error_rad =
            s.max_heading_error_rad.max(m.pose_counts.heading_error_rad(&plan));
        s.final_counts = (m.left, m.right);
        Some(m)
    }

    /// Round an exact count target, refusing values outside `i64` comfortably.
    fn round(x: f64) -> i64 {
        let r = libm::round(x);
        // Anything beyond ±2^62 is out of the i32 range anyway; saturate so the range check
        // reports the overflow.
        r.clamp(-4.6e18, 4.6e18) as i64
    }

    /// The sideways miss at `corner` of the rotation (or none) and straight the compiler would
    /// send from the current pose: what the heading's quantisation leaves, mm.
    fn end_miss_mm(&self, corner: (f64, f64)) -> f64 {
        let (dx, dy) = (corner.0 - self.pose.x_mm, corner.1 - self.pose.y_mm);
        let dist = libm::hypot(dx, dy);
        let turn = wrap_angle(libm::atan2(dy, dx) - self.pose.heading_rad);
        let step = self.cfg.mm_per_pulse / self.cfg.wheel_base_mm;
        let k = Self::round(turn / step);
        let miss = dist * libm::sin(turn.abs().min(PI / 2.0));
        let rotates = k != 0 && (turn.abs() > PI / 2.0 || miss > self.cfg.mm_per_pulse / 2.0);
        let left = if rotates { turn - k as f64 * step } else { turn };
        dist * libm::sin(left.abs().min(PI / 2.0))
    }

    /// Heading change per mm of a move of equal counts, rad/mm: 0 for equal wheels.
    fn curvature(&self) -> f64 {
        let (fl, fr) = wheel_factors(&self.cfg);
        if fl == fr {
            0.0
        } else {
            (fl - fr) / self.cfg.wheel_base_mm
        }
    }

    /// Counter changes `(left, right)` of an in-place rotation by `turn` (rad); `k` is `turn` in
    /// steps of `mm_per_pulse / B`, rounded. Equal wheels: the two counts differ by `k` (one
    /// pulse more on the left wheel when `k` is odd), the finest heading step the encoders allow.
    /// Unequal wheels: each wheel's exact travel `±turn · B / 2`, in its own pulses, rounded up or
    /// down, whichever pair comes nearest to `turn` (on a tie, the larger left count).
    fn rotation_counts(&self, turn: f64, k: i64) -> (i64, i64) {
        let (fl, fr) = wheel_factors(&self.cfg);
        if fl == fr {
            let dl = (k + 1).div_euclid(2);
            return (dl, dl - k);
        }
        let a = turn * self.cfg.wheel_base_mm / (2.0 * self.cfg.mm_per_pulse);
        let (l, r) = (a / fl, a / fr);
        let mut best = (0, 0);
        let mut best_err = f64::INFINITY;
        for dl in [libm::ceil(l), libm::floor(l)] {
            for dr in [libm::floor(r), libm::ceil(r)] {
                // Heading in pulses of B: left travel minus right travel (right is -dr).
                let err = (dl * fl + dr * fr - 2.0 * a).abs();
                if err < best_err {
                    best_err = err;
                    best = (Self::round(dl), -Self::round(dr));
                }
            }
        }
        best
    }

    /// The straight to `corner` from the current dead-reckoned pose (projected on the heading),
    /// or `None` if it rounds to zero counts.
    fn straight_to(&mut self, corner: (f64, f64), plan_heading: f64) -> Option<Move> {
        let th = self.pose.heading_rad;
        let along = (corner.0 - self.pose.x_mm) * libm::cos(th)
            + (corner.1 - self.pose.y_mm) * libm::sin(th);
        let kappa = self.curvature();
        let (dl, dr) = if kappa == 0.0 {
            let d = Self::round(mm_to_counts(along, &self.cfg));
            (d, d)
        } else {
            // The arc of equal counts that ends nearest the corner: Newton on its length.
            let (x0, y0) = (self.pose.x_mm, self.pose.y_mm);
            let mut s = along;
            for _ in 0..8 {
                let (ex, ey) = arc_end(x0, y0, th, kappa, s);
                let h = th + kappa * s;
                s += (corner.0 - ex) * libm::cos(h) + (corner.1 - ey) * libm::sin(h);
            }
            // A pulse moves the two wheels' mean by one nominal pulse (f_l + f_r = 2).
            let d = Self::round(mm_to_counts(s, &self.cfg));
            (d, d)
        };
        if dl == 0 && dr == 0 {
            return None;
        }
        let t = (self.counts.0.saturating_add(dl), self.counts.1.saturating_add(dr));
        self.emit(t, MoveKind::Straight, Pose::new(corner.0, corner.1, plan_heading))
    }
}

impl Iterator for Compiler<'_> {
    type Item = Move;

    /// The next move; `None` at the end or on error (see [`Compiler::error`]).
    fn next(&mut self) -> Option<Move> {
        loop {
            if let Some((corner, h)) = self.pending_straight.take() {
                if let Some(m) = self.straight_to(corner, h) {
                    return Some(m);
                }
                if self.error.is_some() {
                    return None;
                }
            }
            if self.done {
                return None;
            }
            let from = self.anchor;
            let held = self.arc_corner.take();
            let corner = match (held, self.final_corner.take()) {
                (Some((c, _)), f) => {
                    self.final_corner = f;
                    c
                }
                (None, Some(c)) => c,
                (None, None) => {
                    let Some(corner) = self.next_corner() else {
                        self.done = true;
                        continue;
                    };
                    corner
                }
            };
            let plan_heading = match held {
                Some((_, h)) => h,
                None => libm::atan2(corner.1 - from.1, corner.0 - from.0),
            };
            if self.heading0.is_none() {
                // Facing the first leg: the robot starts with this heading.
                self.heading0 = Some(plan_heading);
                self.pose.heading_rad = plan_heading;
                self.stats.start_heading_rad = plan_heading;
            }
            // The last straight: the heading's quantisation leaves a lateral error of up to
            // d * pulse / (2 B) at its end, more than a pulse once d > 2 B, and no later move
            // corrects it. When it would exceed half a pulse, the robot is driven to a point
            // one wheel base short of the end first, from where a last re-aim leaves less.
            let last = held.is_none() && self.next >= self.wp.len() && self.candidate.is_none();
            let b = self.cfg.wheel_base_mm;
            let (lx, ly) = (corner.0 - from.0, corner.1 - from.1);
            let len = libm::hypot(lx, ly);
            let corner = if last
                && self.final_approach
                && self.final_corner.is_none()
                && len > FINAL_APPROACH_BASES * b
                && self.end_miss_mm(corner) > self.cfg.mm_per_pulse / 2.0
            {
                let short = (corner.0 - lx / len * b, corner.1 - ly / len * b);
                self.final_corner = Some(corner);
                self.anchor = short;
                short
            } else {
                corner
            };
            // Unequal wheels: a straight is an arc; one that would bow more than allowed is
            // driven in pieces, the rest of the leg held back.
            let kappa = self.curvature();
            let corner = if kappa == 0.0 {
                corner
            } else {
                let (cx, cy) = (corner.0 - self.pose.x_mm, corner.1 - self.pose.y_mm);
                let c = libm::hypot(cx, cy);
                let s_max = max_arc_mm(&self.cfg);
                if c > s_max {
                    let n = libm::ceil(c / s_max);
                    self.arc_corner = Some((corner, plan_heading));
                    (self.pose.x_mm + cx / n, self.pose.y_mm + cy / n)
                } else {
                    corner
                }
            };
            // Aim from where the integer counts actually put the robot.
            let (dx, dy) = (corner.0 - self.pose.x_mm, corner.1 - self.pose.y_mm);
            if libm::hypot(dx, dy) < self.cfg.mm_per_pulse {
                // Already there (closer than one pulse): aiming would be noise, a rotation
                // towards it wasted. Skip the corner.
                continue;
            }
            let aim = aim_heading((self.pose.x_mm, self.pose.y_mm), corner, &self.cfg);
            let turn = wrap_angle(aim - self.pose.heading_rad);
            // Finest heading step: the wheels may differ by one pulse (k odd).
            let k = Self::round(turn * self.cfg.wheel_base_mm / self.cfg.mm_per_pulse);
            self.pending_straight = Some((corner, plan_heading));
            // Skip a rotation whose leg would miss the corner by at most half a pulse sideways
            // anyway (rounding alone costs that much): no command for nothing.
            let miss = libm::hypot(dx, dy) * libm::sin(turn.abs().min(PI / 2.0));
            let worth_it = turn.abs() > PI / 2.0 || miss > self.cfg.mm_per_pulse / 2.0;
            if k != 0 && worth_it {
                let (dl, dr) = self.rotation_counts(turn, k);
                // (Unequal wheels: a turn of less than a pulse per wheel rounds to nothing.)
                if (dl, dr) != (0, 0) {
                    let t = (self.counts.0.saturating_add(dl), self.counts.1.saturating_add(dr));
                    let plan = Pose::new(from.0, from.1, plan_heading);
                    return self.emit(t, MoveKind::Rotate, plan);
                }
            }
        }
    }
}

/// The longest straight the compiler drives in one move: unlimited for equal wheels; with
/// unequal wheels the arc that bows [`DriveConfig::max_sagitta_mm`] sideways,
/// `sqrt(8 sagitta / κ)`.
pub fn max_arc_mm(cfg: &DriveConfig) -> f64 {
    let (fl, fr) = wheel_factors(cfg);
    if fl == fr {
        return f64::INFINITY;
    }
    let kappa = ((fl - fr) / cfg.wheel_base_mm).abs();
    libm::sqrt(8.0 * cfg.max_sagitta_mm / kappa)
}

/// The heading a robot at `from` must start with to reach `to` on one straight: the direction
/// to it for equal wheels; with unequal wheels, whose straight is an arc of equal counts, that
/// direction less half the arc's turn (an arc ends on its chord when it starts half its turn to
/// the other side).
pub fn aim_heading(from: (f64, f64), to: (f64, f64), cfg: &DriveConfig) -> f64 {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let (fl, fr) = wheel_factors(cfg);
    if fl == fr {
        return libm::atan2(dy, dx);
    }
    let kappa = (fl - fr) / cfg.wheel_base_mm;
    let c = libm::hypot(dx, dy);
    let s = 2.0 * libm::asin((kappa * c / 2.0).clamp(-1.0, 1.0)) / kappa;
    libm::atan2(dy, dx) - kappa * s / 2.0
}

/// Where an arc of length `s` and curvature `kappa` (rad/mm, image frame) from `(x, y)` with
/// heading `h` ends.
fn arc_end(x: f64, y: f64, h: f64, kappa: f64, s: f64) -> (f64, f64) {
    let b = kappa * s;
    if b.abs() < 1e-9 {
        let m = h + b / 2.0;
        (x + s * libm::cos(m), y + s * libm::sin(m))
    } else {
        (
            x + (libm::sin(h + b) - libm::sin(h)) / kappa,
            y + (libm::cos(h) - libm::cos(h + b)) / kappa,
        )
    }
}

/// Compile `waypoints_mm` into `out`; returns the statistics (the moves are `out[..stats.moves]`).
/// See [`Compiler::new`] for `start_heading_rad`.
pub fn compile(
    waypoints_mm: &[(f64, f64)],
    start_heading_rad: Option<f64>,
    cfg: &DriveConfig,
    out: &mut [Move],
) -> Result<MissionStats, CompileError> {
    let mut c = Compiler::new(waypoints_mm, start_heading_rad, cfg);
    let capacity = out.len();
    for (n, m) in c.by_ref().enumerate() {
        *out.get_mut(n).ok_or(CompileError::OutputFull { capacity })? = m;
    }
    match c.error() {
        Some(e) => Err(e),
        None => Ok(c.stats()),
    }
}

/// Compile without storing the moves: size, duration and accuracy only.
pub fn mission_stats(
    waypoints_mm: &[(f64, f64)],
    start_heading_rad: Option<f64>,
    cfg: &DriveConfig,
) -> Result<MissionStats, CompileError> {
    let mut c = Compiler::new(waypoints_mm, start_heading_rad, cfg);
    for _ in c.by_ref() {}
    match c.error() {
        Some(e) => Err(e),
        None => Ok(c.stats()),
    }
}

/// The full command stream of a mission: the prelude, then one command per move.
pub fn mission_commands<'m>(
    moves: &'m [Move],
    cfg: &DriveConfig,
) -> impl Iterator<Item = Command> + 'm {
    let (prelude, n) = cfg.prelude();
    let cfg = *cfg;
    prelude.into_iter().take(n).chain(moves.iter().map(move |m| m.command(&cfg)))
}

/// Dead-reckon the poses an ideal robot goes through executing `moves` from `start`
/// (counters at `(0, 0)`): an independent check of [`Move::pose_counts`].
pub fn replay<'m>(
    moves: &'m [Move],
    start: Pose,
    cfg: &DriveConfig,
) -> impl Iterator<Item = Pose> + 'm {
    let cfg = *cfg;
    moves.iter().scan((start, (0i32, 0i32)), move |(pose, counts), m| {
        *pose = pose_from_counts(*pose, *counts, (m.left, m.right), &cfg);
        *counts = (m.left, m.right);
        Some(*pose)
    })
}

const _: () = assert!(MAX_COMMAND_LEN >= 28, "an F/P command must fit a command buffer");

/// The largest pose error the integer targets leave, recomputed independently of the compiler:
/// replays `moves` from `start` by dead reckoning ([`replay`]) and compares each pose with the
/// planned [`Move::pose_after`]. Returns `(max position error mm, max heading error rad)`.
/// `start` must be the compiler's start (first waypoint, [`MissionStats::start_heading_rad`]).
pub fn rounding_error(moves: &[Move], start: Pose, cfg: &DriveConfig) -> (f64, f64) {
    replay(moves, start, cfg).zip(moves).fold((0.0, 0.0), |(d, h), (p, m)| {
        (d.max(p.distance_mm(&m.pose_after)), h.max(p.heading_error_rad(&m.pose_after)))
    })
}
