//! A mission that knows where the robot is: each move is compiled from the *estimated* pose
//! ([`super::filter`]) to the plan's next corner, driven through the [`Link`], and followed by
//! a stop where the robot reads its IR and ultrasound sensors, so that odometry errors are
//! corrected move by move instead of adding up over the mission.
//!
//! # Method
//! The plan's waypoints are merged into corners (collinear runs joined). Then, until the last
//! corner is reached:
//! 1. the filter's estimate `(x, y, θ)` and the corner `c`: within [`LocalizedConfig::arrive_mm`]
//!    the corner is reached, and the next one is the target;
//! 2. the leg is driven in *pieces*: the room the robot has along it (the map's clearance of the
//!    leg, less the body) is the budget, and a piece is as long as the heading uncertainty
//!    (the estimate's spread and a move's slip) allows without three standard deviations of
//!    sideways drift using up the budget, within [`LocalizedConfig::min_piece_mm`] and
//!    [`LocalizedConfig::max_piece_mm`]; a piece ends *on the leg's line*, that far beyond the
//!    point of the leg nearest to the estimate, so that each piece steers back onto the lane
//!    (`pieces::goal_on`: lanes overlap by a few mm, and offsets that walk leave stripes);
//! 3. the motion compiler ([`khepera_protocol::motion::Compiler`]) compiles the piece from the
//!    estimated pose, with the wheel base and diameter ratio the filter has learnt; when facing
//!    the piece's end misses it sideways by less than a tenth of the budget the robot drives
//!    straight on, else it first turns (and stops to sense, so the straight starts from a
//!    measured heading);
//! 4. the first compiled move is driven by the mission runner's [`Driver`] (as an absolute
//!    target from the counters it stands at: no `I`, stall and reset detection as in a plain
//!    mission; a straight guarded by the IR sensors, each reading judged by the map from the
//!    estimate, [`super::guard`]), the counters read, the filter told of the move, the
//!    sensors read (`N`, `G,1` .. `G,5`) and the filter updated. An estimate that loses
//!    confidence stops the robot ([`LocalizedError::Lost`]).
//!
//! # Measured
//! Sensing cost per stop and the missions: `docs/robot.md`, "Odometry errors, calibration and
//! `--localize`".

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use khepera_protocol::motion::{
    aim_heading, max_arc_mm, wrap_angle, Compiler, DriveConfig, Move, MoveKind, Pose,
};
use khepera_protocol::text::Command;

use super::detour::{unmapped_points, way_around};
use super::escape;
use super::guard::{self, Blocker, Guarded};
use super::journal::LocalizedJournal;
use super::reading::sub;
pub use super::reading::{read_sensors, US_ALL};
use super::sensors::IR_DIRECTIONS_DEG;
use super::start_search::search_start;
use super::unseen::Unseen;
use super::{Estimate, LocalizeConfig, Localizer, RangeMap};
use crate::robot::{Clock, Driver, Link, LinkError, MissionConfig, RobotError};

mod pieces;
mod turn_room;
mod way_out;

/// Moves the mission may spend on reaching one waypoint before it stops the robot and gives up.
pub const MAX_MOVES_PER_CORNER: usize = 200;
/// Lateral tolerance of merging collinear waypoints into one leg, mm (the compiler's).
pub const MERGE_MM: f64 = 0.01;
/// Ways around an obstacle tried for one plan corner before it is left out (each after the
/// last one was blocked again: the obstacle is seen a little more each time).
pub const MAX_DETOURS: usize = 12;
/// How far the scan before a way around turns the robot either side of the way, degrees: half
/// the gap between the front rays (±10°) and the 45° ones, so that a front ray looks into the
/// middle of it ([`super::unseen`]).
pub const SCAN_DEG: f64 = (IR_DIRECTIONS_DEG[2] - IR_DIRECTIONS_DEG[3]) / 2.0;

pub use super::outcome::{Journalling, LocalizedError, LocalizedReport, Stop, StopObserver};
pub use pieces::corners;
pub use turn_room::turn_drift_mm;

/// Settings of a localized mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalizedConfig {
    /// The runner's settings (and the drive settings it assumes at the start).
    pub mission: MissionConfig,
    /// The filter's settings.
    pub localize: LocalizeConfig,
    /// A corner is reached when the estimate is this close, mm.
    pub arrive_mm: f64,
    /// Shortest piece of a leg, mm.
    pub min_piece_mm: f64,
    /// Longest piece of a leg, mm.
    pub max_piece_mm: f64,
    /// Compile with the wheel base and ratio the filter learns (else with the assumed ones).
    pub learn_geometry: bool,
    /// Sideways drift a piece may pick up, mm (one standard deviation): what keeps the lanes
    /// one body apart, and so the coverage (two lanes drifting apart by `d` leave a stripe `d`
    /// wide uncovered).
    pub lateral_sigma_mm: f64,
    /// Ultrasound measurements averaged per transducer and stop.
    pub us_repeats: u32,
    /// The plan's margin, mm: a leg whose corner lies less than this (and three standard
    /// deviations of the estimate) beyond the obstacle the guard stops the robot at ends there
    /// (a wall at the end of a lane, reached as near as is safe).
    pub margin_mm: f64,
    /// Drive around what blocks a leg (else stop the mission there, clear of it): planned on
    /// the working map with the ground around what was seen taken as occupied until the rays
    /// see it free ([`super::unseen`]), after a scan to either side. On by default (a box the
    /// map lacks on 02_003: 0 collisions and 86-87 % of the plan's coverage on seeds 1-3,
    /// docs/robot.md).
    pub detour: bool,
    /// Search the start pose from the readings before the first move
    /// ([`super::start_search`]); else the filter starts from the plan's start with
    /// [`LocalizeConfig::start_sigma_mm`].
    pub search_start: bool,
}

impl Default for LocalizedConfig {
    fn default() -> Self {
        Self {
            mission: MissionConfig::default(),
            localize: LocalizeConfig::default(),
            arrive_mm: 2.0,
            min_piece_mm: 100.0,
            max_piece_mm: 1000.0,
            learn_geometry: true,
            lateral_sigma_mm: 1.5,
            us_repeats: 1,
            margin_mm: 0.0,
            detour: true,
            search_start: true,
        }
    }
}

/// The runner and the filter, one mission.
struct Run<'a, P, C> {
    drv: Driver<'a, P, C>,
    cfg: LocalizedConfig,
    loc: Localizer,
    counts: (i32, i32),
    stop: &'a AtomicBool,
    obs: &'a mut dyn StopObserver,
    report: LocalizedReport,
    /// The IR readings of the last stop.
    last_ir: Option<[u16; 9]>,
    /// The journal, written at every stop and mark.
    journal: Option<&'a mut LocalizedJournal>,
    /// What the rays and the body have seen free around the marks (with ways around on).
    unseen: Unseen,
    /// Where the estimate was at the last stop (the body swept the ground since).
    last_at: Option<(f64, f64)>,
    /// Where the last scan was made (a robot that has not moved a pixel since sees nothing new).
    scanned_at: Option<(f64, f64)>,
    /// What the guard stopped the last straight for (told at the next stop).
    last_guard: Option<(Blocker, f64)>,
}

impl<P: Read + Write, C: Clock> Run<'_, P, C> {
    /// Read the sensors and update the filter.
    fn sense(&mut self, corner: usize, kind: MoveKind) -> Result<(), LocalizedError> {
        let link = self.drv.link();
        let t0 = link.clock().now();
        let s0 = link.stats();
        let readings = read_sensors(link, self.cfg.us_repeats)?;
        let dt = link.clock().now().saturating_sub(t0).as_secs_f64();
        let (lines, bytes) = sub(link.stats(), s0);
        self.report.stops += 1;
        self.report.sensing_s += dt;
        self.report.sensing_lines += lines;
        self.report.sensing_bytes += bytes;
        if let Err(error) = self.loc.update(&readings) {
            let _ = self.drv.link().stop_wheels();
            return Err(LocalizedError::Lost {
                corner,
                corners: self.report.corners,
                moves: self.report.moves,
                error,
            });
        }
        self.last_ir = readings.ir;
        let estimate = self.loc.estimate();
        if let Some(ir) = &readings.ir {
            let seen = unmapped_points(self.loc.map(), &self.cfg.localize.sensors, &estimate, ir);
            self.mark(&seen)?;
            if self.cfg.detour {
                let m = self.cfg.localize.sensors;
                self.unseen.carve_stop(&m, &estimate, ir, self.last_at);
            }
        }
        self.last_at = Some((estimate.pose.x_mm, estimate.pose.y_mm));
        if let Some(j) = self.journal.as_deref_mut() {
            j.stop(corner, self.counts, &self.loc.state())?;
        }
        self.report.max_spread_mm = self.report.max_spread_mm.max(estimate.spread_mm);
        self.report.last = Some(estimate);
        self.obs.stop(&Stop {
            corner,
            kind,
            counts: self.counts,
            estimate,
            sensing_s: dt,
            readings,
            guarded: self.last_guard.take(),
        });
        Ok(())
    }

    /// Drive one compiled move (its counts relative to the counters at the compile) and tell the
    /// filter what the counters did.
    fn drive(&mut self, mv: &Move) -> Result<(), LocalizedError> {
        let target = Move {
            left: self.counts.0.saturating_add(mv.left),
            right: self.counts.1.saturating_add(mv.right),
            ..*mv
        };
        let index = self.report.moves;
        if mv.kind == MoveKind::Straight {
            let (cfg, model) = (self.cfg.mission, self.cfg.localize.sensors);
            // The guard judges a reading by the map from the estimate (3σ of it, and of the
            // piece's drift): what the map explains is where the map says.
            let belief = pieces::belief(&self.loc, &self.loc.estimate(), self.cfg.lateral_sigma_mm);
            let link = self.drv.link();
            let (from, stop) = (self.counts, self.stop);
            let end = guard::drive_straight(
                link,
                &cfg,
                &model,
                index,
                &target,
                from,
                Some(&belief),
                stop,
            )?;
            if let Guarded::Stopped { blocker, remaining_mm, .. } = end {
                self.report.guard_stops += 1;
                self.last_guard = Some((blocker, remaining_mm));
            }
        } else {
            // (A step off what lies too near to turn beside: its own move, before this one.)
            // (And a turn off a wall first: the rest of the rotation is what is left.)
            let rest = self.room_to_turn(mv)?;
            let index = self.report.moves;
            let target = Move {
                left: self.counts.0.saturating_add(rest.left),
                right: self.counts.1.saturating_add(rest.right),
                ..*mv
            };
            self.drv.drive_move(index, &target, self.counts)?;
            self.drv.confirm(index, &target, None)?;
        }
        self.predict_moved()?;
        if mv.kind == MoveKind::Rotate {
            self.report.rotations += 1;
        }
        Ok(())
    }

    /// Mark `points_mm` in the working map.
    /// After a move: the filter predicts the travel the counters show since the last ones, and
    /// the move is counted.
    fn predict_moved(&mut self) -> Result<(), LocalizedError> {
        let now = self.drv.link().read_counters()?;
        self.loc.predict(
            i64::from(now.0) - i64::from(self.counts.0),
            i64::from(now.1) - i64::from(self.counts.1),
        );
        self.counts = now;
        self.report.moves += 1;
        Ok(())
    }

    fn mark(&mut self, points_mm: &[(f64, f64)]) -> Result<(), LocalizedError> {
        if let Some(m) = self.loc.map().with_obstacles(points_mm) {
            if let Some(j) = self.journal.as_deref_mut() {
                j.marks(points_mm)?;
            }
            let before = self.loc.map().map().free_px();
            self.report.marked_px += before - m.map().free_px();
            self.unseen.mark(points_mm);
            self.loc.set_map(m);
        }
        Ok(())
    }

    /// Mark what blocks the way (the point the blocking sensor sees, from the estimate `e`).
    fn mark_blocker(&mut self, e: &Estimate, b: &Blocker) -> Result<(), LocalizedError> {
        let m = self.cfg.localize.sensors;
        let a = e.pose.heading_rad - super::sensors::IR_DIRECTIONS_DEG[b.sensor].to_radians();
        let d = m.body_radius_mm + super::detour::central_mm(&m, b.reading);
        self.mark(&[(e.pose.x_mm + d * a.cos(), e.pose.y_mm + d * a.sin())])
    }

    /// The clearance a way around keeps: the body's radius and the plan's margin, less a
    /// pixel (the plan's own lanes keep the margin to the pixel).
    fn detour_clearance_mm(&self) -> f64 {
        let map = self.loc.map();
        self.cfg.localize.sensors.body_radius_mm + (self.cfg.margin_mm - map.mm_per_px()).max(0.0)
    }

    /// The map a way around is planned on and a straight near a mark is checked against: the
    /// working map with the ground around the marks not yet seen free occupied, and both
    /// dilated by three standard deviations of the estimate's position (where they may lie
    /// from the robot's point of view).
    fn planning_map(&self) -> RangeMap {
        let e = self.loc.estimate();
        self.unseen.planning_map(self.loc.map(), 3.0 * e.spread_mm)
    }

    /// Has the robot scanned where it stands (within a pixel)?
    fn scanned_here(&self, here: (f64, f64)) -> bool {
        let px = self.loc.map().mm_per_px();
        self.scanned_at.is_some_and(|s| (s.0 - here.0).hypot(s.1 - here.1) < px)
    }

    /// Look before a way around: turn [`SCAN_DEG`] to either side of the heading `aim` and read
    /// the sensors at each (the rays carve what they cross, and mark what they see).
    fn scan(&mut self, corner: usize, aim: f64) -> Result<(), LocalizedError> {
        let e = self.loc.estimate();
        self.scanned_at = Some((e.pose.x_mm, e.pose.y_mm));
        for side in [1.0, -1.0] {
            let e = self.loc.estimate();
            let here = (e.pose.x_mm, e.pose.y_mm);
            let look = aim + side * SCAN_DEG.to_radians();
            let mut drive = self.cfg.mission.drive;
            if self.cfg.learn_geometry {
                drive.wheel_base_mm = e.wheel_base_mm;
                drive.wheel_ratio = e.wheel_ratio;
            }
            let ahead = (here.0 + 100.0 * look.cos(), here.1 + 100.0 * look.sin());
            let ends = [here, ahead];
            let mut c =
                Compiler::new(&ends, Some(e.pose.heading_rad), &drive).final_approach(false);
            if let Some(mv) = c.next().filter(|mv| mv.kind == MoveKind::Rotate) {
                self.drive(&mv)?;
                self.sense(corner, mv.kind)?;
            }
        }
        Ok(())
    }

    /// The drive settings a move is compiled with (the wheel base and ratio the filter learnt).
    fn drive_config(&self, e: &Estimate) -> DriveConfig {
        let mut drive = self.cfg.mission.drive;
        if self.cfg.learn_geometry {
            drive.wheel_base_mm = e.wheel_base_mm;
            drive.wheel_ratio = e.wheel_ratio;
        }
        drive
    }
}

/// Drive the plan `waypoints_mm` (image frame, mm) on the robot behind `link`, standing at
/// `start` with its counters about to be zeroed, localizing it on `map` at every stop.
#[allow(clippy::too_many_arguments)] // the link, the plan, start and map, settings, Ctrl-C, observer, journal
pub fn run_localized<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    waypoints_mm: &[(f64, f64)],
    start: Pose,
    map: RangeMap,
    cfg: &LocalizedConfig,
    stop: &AtomicBool,
    obs: &mut dyn StopObserver,
    journal: Journalling<'_>,
) -> Result<LocalizedReport, LocalizedError> {
    let corners = corners(waypoints_mm);
    if corners.is_empty() {
        return Err(LocalizedError::Plan("the plan has no waypoints".into()));
    }
    let t0 = link.clock().now();
    let drive0 = cfg.mission.drive;
    let mut none = ();
    let mut drv = Driver::new(link, cfg.mission, stop, &mut none);
    // (`isoc send` asked already, to pick the drive constants)
    if cfg.mission.firmware.is_none() {
        drv.connect()?;
    }
    let (journal, resume) = match journal {
        Journalling::Off => (None, None),
        Journalling::Record(j) => (Some(j), None),
        Journalling::Resume(j, r) => (Some(j), Some(r)),
    };
    if resume.is_none() {
        drv.zero_counters()?;
    }
    drv.set_profile()?;
    drv.link().request(&Command::Configure { index: 0, value: US_ALL })?;
    let mut lcfg = cfg.localize;
    lcfg.sensors.us_averaged = f64::from(cfg.us_repeats.max(1));
    // Where the robot was put down: searched around the plan's start before the first move.
    let mut origin = start;
    let mut start_offset = (0.0, 0.0);
    if cfg.search_start && resume.is_none() {
        let first = read_sensors(drv.link(), cfg.us_repeats)?;
        let found = search_start(&map, &lcfg.sensors, start, &first);
        origin = found.pose;
        lcfg.start_sigma_mm = found.sigma_mm;
        lcfg.start_sigma_deg = found.sigma_deg;
        start_offset = (
            found.pose.distance_mm(&start),
            wrap_angle(found.pose.heading_rad - start.heading_rad).to_degrees(),
        );
    }
    let mut counts = (0, 0);
    let mut first = 0;
    if let Some(r) = &resume {
        origin = r.filter.pose();
    }
    let marked = resume.as_ref().and_then(|r| map.with_obstacles(&r.marks));
    let mut loc = Localizer::new(map, origin, drive0, lcfg);
    if let Some(m) = marked {
        loc.set_map(m);
    }
    if let Some(r) = &resume {
        // The robot stands where it stopped: the counters say how far the move on its way
        // went after the journal's last stop.
        loc.restore(&r.filter);
        counts = drv.link().read_counters()?;
        loc.predict(
            i64::from(counts.0) - i64::from(r.counts.0),
            i64::from(counts.1) - i64::from(r.counts.1),
        );
        first = r.corner;
    }
    // The ground around a mark is unknown out to the body's diameter ([`super::unseen`]).
    let mut unseen = Unseen::new(loc.map(), 2.0 * lcfg.sensors.body_radius_mm);
    if let Some(r) = &resume {
        unseen.mark(&r.marks);
    }
    let mut run = Run {
        drv,
        cfg: *cfg,
        loc,
        counts,
        stop,
        obs,
        report: LocalizedReport {
            corners: corners.len(),
            start_offset,
            ..LocalizedReport::default()
        },
        last_ir: None,
        journal,
        unseen,
        last_at: None,
        scanned_at: None,
        last_guard: None,
    };
    let mut result = drive_corners(&mut run, &corners, first);
    if result.is_ok() {
        if let Some(j) = run.journal.as_deref_mut() {
            result = j.done().map_err(LocalizedError::from);
        }
    }
    run.report.elapsed_s = run.drv.link().clock().now().saturating_sub(t0).as_secs_f64();
    match result {
        Ok(()) => Ok(run.report),
        Err(e) => {
            let gone = matches!(
                e,
                LocalizedError::Robot(RobotError::Link(LinkError::PortClosed { .. }))
                    | LocalizedError::Link(LinkError::PortClosed { .. })
            );
            if !gone {
                let _ = run.drv.link().stop_wheels();
            }
            Err(e)
        }
    }
}

fn drive_corners<P: Read + Write, C: Clock>(
    run: &mut Run<'_, P, C>,
    corners: &[(f64, f64)],
    first: usize,
) -> Result<(), LocalizedError> {
    run.sense(first, MoveKind::Rotate)?;
    // The legs' ends: the plan's corners, and the corners of the ways around what blocks them
    // (`plan[i]`: the plan corner leg `i` ends at, `None` for a way around).
    let mut legs: Vec<(f64, f64)> = corners.to_vec();
    let mut plan: Vec<Option<usize>> = (0..corners.len()).map(Some).collect();
    let plan_index = |plan: &[Option<usize>], i: usize| {
        plan[i..].iter().flatten().next().copied().unwrap_or(corners.len() - 1)
    };
    let mut i = first.max(1);
    // Where the leg being driven starts (its line is what a piece steers back onto); `None`:
    // from where the robot stands (after a way out, or a corner left out).
    let mut from = Some(legs[i - 1]);
    let mut tries = 0;
    // Ways around tried for the next plan corner.
    let mut detours = 0;
    while i < legs.len() {
        if run.stop.load(Ordering::Relaxed) {
            run.drv.link().stop_wheels()?;
            return Err(RobotError::Interrupted { confirmed: run.report.moves }.into());
        }
        let e = run.loc.estimate();
        let target = legs[i];
        let corner = plan_index(&plan, i);
        let here = (e.pose.x_mm, e.pose.y_mm);
        let lane = (*from.get_or_insert(here), target);
        let (dx, dy) = (target.0 - here.0, target.1 - here.1);
        let dist = dx.hypot(dy);
        if dist <= run.cfg.arrive_mm {
            detours = if plan[i].is_some() { 0 } else { detours };
            from = Some(target);
            i += 1;
            tries = 0;
            continue;
        }
        tries += 1;
        if tries > MAX_MOVES_PER_CORNER {
            return Err(LocalizedError::NotReached {
                corner,
                corners: corners.len(),
                moves: tries - 1,
            });
        }
        let mut drive = run.cfg.mission.drive;
        if run.cfg.learn_geometry {
            drive.wheel_base_mm = e.wheel_base_mm;
            drive.wheel_ratio = e.wheel_ratio;
        }
        // How far to drive before sensing again.
        let budget = run.budget(here, target).max(0.0);
        // (Never longer than the compiler drives in one arc: it would cut the piece and aim
        // at a nearer point than this loop.)
        let piece = run.piece_mm(&e, &drive, budget).min(0.99 * max_arc_mm(&drive));
        let goal = pieces::goal_on(lane, here, piece);
        // The heading the piece's straight must start with (with unequal wheels an arc, aimed
        // off its chord by half its turn).
        let aim = aim_heading(here, goal, &drive);
        let turn = wrap_angle(aim - e.pose.heading_rad);
        let miss = (goal.0 - here.0).hypot(goal.1 - here.1)
            * turn.abs().min(std::f64::consts::FRAC_PI_2).sin();
        let tolerance = (0.1 * budget).clamp(0.5, 5.0);
        // Facing the goal closely enough: drive straight on (the compiler starts facing it).
        let straight_on = turn.abs() < std::f64::consts::FRAC_PI_2 && miss <= tolerance;
        let (mut goal, mut heading) = (goal, if straight_on { aim } else { e.pose.heading_rad });
        // The guard: never farther straight on than the IR sensors of this stop allow.
        let belief = pieces::belief(&run.loc, &e, 0.0);
        let m = run.cfg.localize.sensors;
        let length = (goal.0 - here.0).hypot(goal.1 - here.1);
        let within = length + run.cfg.arrive_mm;
        let blocker = run
            .last_ir
            .filter(|_| straight_on)
            .and_then(|ir| guard::free_travel_judged(&m, &ir, true, &belief, within));
        if let Some(b) = blocker {
            if b.travel_mm <= run.cfg.arrive_mm {
                // Nothing left to drive this way: a wall at the leg's end within the margin
                // (the corner reached as near as is safe), or something in the way.
                let beyond = dist - b.travel_mm;
                if beyond <= run.cfg.margin_mm + 3.0 * e.spread_mm {
                    run.report.near_corners += 1;
                    detours = if plan[i].is_some() { 0 } else { detours };
                    from = Some(target);
                    i += 1;
                    tries = 0;
                    continue;
                }
                if !run.cfg.detour {
                    return Err(LocalizedError::Blocked {
                        corner,
                        corners: corners.len(),
                        moves: run.report.moves,
                        blocker: b,
                        ahead_mm: beyond,
                    });
                }
                // Something in the way: marked, looked at from either side, and driven around,
                // or the corner left out.
                run.mark_blocker(&e, &b)?;
                if !run.scanned_here(here) {
                    run.scan(corner, aim)?;
                    continue;
                }
                from = drive_around(
                    run,
                    here,
                    (&mut legs, &mut plan),
                    (&mut i, &mut detours),
                    corner,
                )?;
                tries = 0;
                continue;
            }
            let allowed = b.travel_mm - run.cfg.arrive_mm;
            if length > allowed {
                let k = allowed / length;
                goal = (here.0 + (goal.0 - here.0) * k, here.1 + (goal.1 - here.1) * k);
                heading = aim_heading(here, goal, &drive);
            }
        }
        // What the sensors saw and marked stays in the way once they lose sight of it (nine
        // rays see a box beside the next lane late, or not at all), and so does the ground
        // around it they have not seen free: a straight piece whose body (with three standard
        // deviations of the estimate and of the piece's drift) would touch either is looked at
        // from either side, and then driven around like a blocked one (the estimate's 3σ is in the
        // planning map's dilation).
        let body = run.cfg.localize.sensors.body_radius_mm + 3.0 * run.cfg.lateral_sigma_mm;
        if straight_on
            && run.cfg.detour
            && run.unseen.has_marks()
            && !super::detour::clear(&run.planning_map(), here, goal, body)
            && !run.leaves(here, goal, body)
        {
            if !run.scanned_here(here) {
                run.scan(corner, aim)?;
                continue;
            }
            from = drive_around(run, here, (&mut legs, &mut plan), (&mut i, &mut detours), corner)?;
            tries = 0;
            continue;
        }
        let ends = [here, goal];
        let mut c = Compiler::new(&ends, Some(heading), &drive).final_approach(false);
        let Some(mv) = c.next() else {
            if let Some(err) = c.error() {
                return Err(LocalizedError::Plan(format!(
                    "cannot compile the move to waypoint {corner}: {err}"
                )));
            }
            // Within a pulse: reached.
            detours = if plan[i].is_some() { 0 } else { detours };
            from = Some(target);
            i += 1;
            tries = 0;
            continue;
        };
        run.drive(&mv)?;
        run.sense(corner, mv.kind)?;
    }
    Ok(())
}

/// A way around what blocks leg `i` from `here` on the working map, spliced in before it as
/// legs of their own (`plan`: `None`), or, when there is none (or the corner's ways around are
/// used up), the plan corner left out and counted. A robot standing where a way around may not
/// start (in the unseen ground) first leaves it by the sensed way out ([`super::escape`]); if
/// it moved, the leg is tried again from where it stands. Returns where the next leg starts:
/// the way's start, or `None` (from where the robot stands: it moved, or the corner was left
/// out and the next leg's line may cross what blocked it).
fn drive_around<P: Read + Write, C: Clock>(
    run: &mut Run<'_, P, C>,
    here: (f64, f64),
    (legs, plan): (&mut Vec<(f64, f64)>, &mut Vec<Option<usize>>),
    (i, detours): (&mut usize, &mut usize),
    corner: usize,
) -> Result<Option<(f64, f64)>, LocalizedError> {
    *detours += 1;
    let target = legs[*i];
    let need = run.detour_clearance_mm();
    if *detours <= MAX_DETOURS
        && !escape::holds(&run.planning_map(), here, need)
        && run.escape(corner)?
    {
        return Ok(None);
    }
    let here = {
        let e = run.loc.estimate();
        (e.pose.x_mm, e.pose.y_mm)
    };
    let way = (*detours <= MAX_DETOURS)
        .then(|| way_around(&run.planning_map(), here, target, need))
        .flatten()
        .filter(|w| w.len() > 2);
    match way {
        Some(way) => {
            let inner = &way[1..way.len() - 1];
            legs.splice(*i..*i, inner.iter().copied());
            plan.splice(*i..*i, inner.iter().map(|_| None));
            run.report.detours += 1;
            Ok(Some(here))
        }
        None => {
            if plan[*i].is_some() {
                run.report.skipped += 1;
                run.report.first_skipped.get_or_insert(corner);
                *detours = 0;
            }
            *i += 1;
            Ok(None)
        }
    }
}
