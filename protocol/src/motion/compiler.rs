//! The motion compiler: a plan's waypoints to the shortest stream of absolute wheel targets,
//! rounding corrected move by move (the module notes of [`crate::motion`]), and its wrappers.

use core::f64::consts::PI;

use crate::text::{Command, MAX_COMMAND_LEN};

use super::kinematics::{
    counts_to_mm, heading_from_counts, mm_to_counts, odometry_step, pose_from_counts,
    trapezoid_time_s, turn_for_wheel_travel, wheel_factors, wheel_travel_mm, wrap_angle,
};
use super::moves::{CompileError, MissionStats, Move, MoveKind, FINAL_APPROACH_BASES};
use super::{DriveConfig, Pose, TargetCommand, ACK_LEN, LINK_BAUD};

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
