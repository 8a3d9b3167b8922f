//! The mission runner: streams a compiled mission (`khepera_protocol::motion`) to the robot one
//! position move at a time over a [`Link`].
//!
//! [`run_mission`] checks the robot (`B`), zeroes its counters (`I,l0,l0`) or takes over from a
//! resume point, sets the profile (`J`), then for each move sends `F` (or `P`) and polls `R` until
//! both wheels are within [`MissionConfig::tolerance`] of their targets, twice in a row, with the
//! wheels standing still (see [`track`](super::track) for what a reading means). A move is
//! *confirmed* then, and only then, and the [`Observer`] hears of it (the journal writes it
//! durably before the next move starts).
//!
//! Two implausible readings in a row mean the robot was reset (power glitch, brown-out, `M` from
//! elsewhere): identical, its wheels stand still; different, it is driving the move it got after
//! the reset in its zeroed frame, and is stopped (`D,l0,l0`) first (if it then reads as on the
//! way after all, the two were corrupted readings). Its counters have counted from zero since the
//! reset, where it stood at the last good reading: the runner re-bases them with `I` to that
//! reading plus what they read, sends `J` again (a reset restores the power-on profile) and
//! re-sends the current move.
//!
//! A move that makes no progress for [`MissionConfig::stall_timeout`] while its motors are
//! commanded (an obstacle the map does not show, a blocked wheel) is stopped at once
//! (`D,l0,l0`) and never sent again: a re-send would drive the motors into the obstacle once
//! more. The runner reads the proximity sensors (`N`) and ends with [`RobotError::Stalled`]: the
//! move, the counters, and whether something stands in the way of the move
//! ([`MissionConfig::obstacle_threshold`]). Link faults (no reply, a corrupted reply) are a
//! different matter and keep the link's re-sends.
//!
//! [`Driver`] is the same loop one move at a time, for callers that decide the next move
//! themselves (a localiser correcting the pose between moves); [`run_mission`] is a loop over
//! it. Time comes from the link's [`Clock`], so tests run it on a simulated clock.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use khepera_protocol::motion::{DriveConfig, Move};
use khepera_protocol::text::{Command, IR_SENSORS};

use super::clock::Clock;
use super::link::{Link, LinkError, LinkStats};
use super::observer::{Event, Flow, Observer};
use super::obstacle::{obstacle_text, Travel, OBSTACLE_THRESHOLD};
use super::reset_bound::{self, ResetBound};
use super::track::{locate, looks_reset, Found, MoveTrack, TrackRules, Verdict, RESUME_LOOKAHEAD};

/// Why a mission stopped.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The link failed (no reply, not a Khepera, port gone, ...).
    #[error(transparent)]
    Link(#[from] LinkError),
    /// A move made no progress while its motors were commanded: the robot was stopped and the
    /// move is not sent again.
    #[error(
        "move {} stalled on {port}: the counters stopped at ({}, {}), short of the target ({}, {}), while the motors drove; the robot was stopped (no re-send into an obstacle); {}",
        index + 1, counts.0, counts.1, target.0, target.1, obstacle_text(*proximity, *travel, *threshold)
    )]
    Stalled {
        /// The port.
        port: String,
        /// Move index (from 0; messages count moves from 1).
        index: usize,
        /// The counters where it stalled.
        counts: (i32, i32),
        /// The move's targets.
        target: (i32, i32),
        /// Which way the robot was going.
        travel: Travel,
        /// The proximity sensors after the stop (`N`, in `IR_SENSOR_NAMES` order); `None` if
        /// they could not be read.
        proximity: Option<[u16; IR_SENSORS]>,
        /// The reading above which a sensor sees an obstacle.
        threshold: u16,
    },
    /// The counters left the move's way without looking like a reset (they are not near zero):
    /// the robot was moved or driven by something else. It was stopped rather than re-based.
    #[error(
        "the robot on {port} left move {}: its counters read ({}, {}), off the way from ({}, {}) to ({}, {}) and not near zero (no reset): moved by hand or driven by another program? It was stopped",
        index + 1, counts.0, counts.1, from.0, from.1, target.0, target.1
    )]
    Lost {
        /// The port.
        port: String,
        /// Move index (from 0; messages count moves from 1).
        index: usize,
        /// The counters, at rest.
        counts: (i32, i32),
        /// Where the move started.
        from: (i32, i32),
        /// The move's targets.
        target: (i32, i32),
    },
    /// A resumed mission finds the robot's counters on the way of none of the next moves and not
    /// near zero either (so not reset): it is not where the journal left it.
    #[error(
        "the robot on {port} is not where the journal left it: its counters read ({}, {}), on the way of none of moves {} to {} from ({}, {}), and not near zero (no reset): moved by hand or driven by another program?",
        counts.0, counts.1, next + 1, next + RESUME_LOOKAHEAD, journal.0, journal.1
    )]
    NotWhereLeft {
        /// The port.
        port: String,
        /// The first move the journal does not confirm.
        next: usize,
        /// The counters read.
        counts: (i32, i32),
        /// The counters of the journal's last confirmed move.
        journal: (i32, i32),
    },
    /// The robot was reset mid-move, and what it may have driven unseen before the reset
    /// ([`ResetBound`]) could put the rest of the mission further off its path than
    /// [`MissionConfig::reset_allowance_mm`] allows: it was stopped rather than driven on a guess.
    #[error(
        "the robot on {port} was reset during move {}: in the {:.0} ms it was out of sight it may have driven up to {:.1} mm and turned up to {:.1} deg that its zeroed counters do not show; over the {:.0} mm the rest of the mission reaches that could put it up to {:.1} mm off the path, more than the {:.1} mm the plan's margin allows. The robot was stopped: not driven on a guess",
        index + 1, bound.unseen.as_secs_f64() * 1000.0, bound.travel_mm, bound.turn_rad.to_degrees(),
        bound.reach_mm, bound.deviation_mm, allowance_mm
    )]
    ResetUnbounded {
        /// The port.
        port: String,
        /// Move index (from 0; messages count moves from 1).
        index: usize,
        /// What the reset may have hidden (boxed: errors stay small).
        bound: Box<ResetBound>,
        /// What the margin allows, mm.
        allowance_mm: f64,
    },
    /// Stopped on request (Ctrl-C); the robot was told to stop.
    #[error("interrupted after {confirmed} confirmed moves; the robot was stopped")]
    Interrupted {
        /// Moves confirmed in total (the next one to drive is this index).
        confirmed: usize,
    },
    /// The observer (the journal) failed: the mission stops rather than drive unrecorded moves.
    #[error("{0}")]
    Observer(String),
}

/// How the mission runner drives and checks the moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionConfig {
    /// Drive train and profile (`J`), and `F` or `P`.
    pub drive: DriveConfig,
    /// A move is reached when both counters are within this many pulses of their targets.
    pub tolerance: i32,
    /// Pause between two `R` polls while a move runs (zero: poll back to back).
    pub poll_interval: Duration,
    /// No progress towards the target for this long (while not at it): the move stalled.
    pub stall_timeout: Duration,
    /// A proximity reading (`N`, 10 bits) above this means an obstacle close to that sensor.
    pub obstacle_threshold: u16,
    /// Pulses a reading may lie outside the move's range (or fall back) before it is suspect.
    pub slack: i32,
    /// A robot whose counters are within the tolerance but whose `E` never reads `(0, 0)`
    /// (speed noise at rest) is taken as stopped after this long.
    pub settle_timeout: Duration,
    /// The firmware version and revision the caller already read with `B` (to pick the drive
    /// constants): the runner does not ask again. `None`: it asks.
    pub firmware: Option<(u16, u16)>,
    /// How far off its path a re-base after a reset mid-move may leave the rest of the mission,
    /// mm ([`reset_bound`]): the plan's margin. A reset that may have hidden more stops the
    /// mission ([`RobotError::ResetUnbounded`]). 0: only a reset that hid nothing is re-based.
    pub reset_allowance_mm: f64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self {
            drive: DriveConfig::default(),
            tolerance: 3,
            poll_interval: Duration::from_millis(10),
            stall_timeout: Duration::from_secs(1),
            obstacle_threshold: OBSTACLE_THRESHOLD,
            slack: 50,
            settle_timeout: Duration::from_millis(300),
            firmware: None,
            reset_allowance_mm: 0.0,
        }
    }
}

impl MissionConfig {
    /// The rules a move's readings are judged by.
    pub fn rules(&self) -> TrackRules {
        TrackRules {
            tolerance: self.tolerance,
            slack: self.slack,
            stall_timeout: self.stall_timeout,
            settle_timeout: self.settle_timeout,
        }
    }
}

/// Where a resumed mission takes over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResumePoint {
    /// The first move still to drive (the number of moves confirmed before).
    pub next: usize,
    /// The counters after the last confirmed move (`(0, 0)` when none was).
    pub counts: (i32, i32),
}

/// What a finished mission did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionReport {
    /// Moves driven and confirmed in this run.
    pub moves_driven: usize,
    /// Moves a resumed run found done from the robot's counters (the journal had lost them, or
    /// the robot finished the move it was sent before the sender died): confirmed, not driven.
    pub moves_found: usize,
    /// Resets detected and re-based.
    pub rebases: u32,
    /// `R` polls.
    pub polls: u64,
    /// The link's counts.
    pub link: LinkStats,
    /// Wall time, s.
    pub elapsed_s: f64,
}

/// Drives moves one at a time on the robot behind a [`Link`], telling an [`Observer`].
pub struct Driver<'a, P, C> {
    link: &'a mut Link<P, C>,
    cfg: MissionConfig,
    stop: &'a AtomicBool,
    obs: &'a mut dyn Observer,
    report: MissionReport,
    /// The observer asked to leave without stopping the robot.
    abandoned: bool,
    /// The whole mission, when the driver drives one ([`run_mission`]): how far the rest of it
    /// reaches bounds what a reset may put it off ([`reset_bound`]).
    mission: &'a [Move],
}

impl<'a, P: Read + Write, C: Clock> Driver<'a, P, C> {
    /// A driver over `link`; `stop` (Ctrl-C) is checked between polls.
    pub fn new(
        link: &'a mut Link<P, C>,
        cfg: MissionConfig,
        stop: &'a AtomicBool,
        obs: &'a mut dyn Observer,
    ) -> Self {
        Self {
            link,
            cfg,
            stop,
            obs,
            report: MissionReport::default(),
            abandoned: false,
            mission: &[],
        }
    }

    /// The whole mission the moves come from (see [`reset_bound`]); without it a reset's reach
    /// is the move's own.
    pub fn with_mission(mut self, moves: &'a [Move]) -> Self {
        self.mission = moves;
        self
    }

    /// The link.
    pub fn link(&mut self) -> &mut Link<P, C> {
        self.link
    }

    /// What was done so far (the link counts are the link's totals).
    pub fn report(&self) -> MissionReport {
        self.report
    }

    /// `Err(Interrupted)` once the stop flag is set.
    pub fn check_stop(&self, confirmed: usize) -> Result<(), RobotError> {
        if self.stop.load(Ordering::Relaxed) {
            Err(RobotError::Interrupted { confirmed })
        } else {
            Ok(())
        }
    }

    fn event(&mut self, e: Event) {
        self.obs.event(&e);
    }

    /// `B`: checks a Khepera III answers.
    pub fn connect(&mut self) -> Result<(u16, u16), RobotError> {
        let (version, revision) = self.link.version()?;
        self.event(Event::Connected { version, revision });
        Ok((version, revision))
    }

    /// `I,l0,l0`: the robot stands at the mission's start.
    pub fn zero_counters(&mut self) -> Result<(), RobotError> {
        Ok(self.link.set_counters((0, 0))?)
    }

    /// `J`: the speed profile of the moves (a reset restores the power-on one).
    pub fn set_profile(&mut self) -> Result<(), RobotError> {
        let (prelude, n) = self.cfg.drive.prelude();
        for cmd in &prelude[..n] {
            if matches!(cmd, Command::SpeedProfile { .. }) {
                self.link.request(cmd)?;
            }
        }
        Ok(())
    }

    /// Takes over after the moves a previous run confirmed (`point`): finds the robot from its
    /// counters along the next moves ([`locate`]). Moves it has passed are confirmed to the
    /// observer (their journal entries were lost, or the robot finished the last move on its own);
    /// a robot found nowhere along them whose counters are near zero was reset, and its counters
    /// are re-based with `I` to `point.counts`; one whose counters are not is not where the
    /// journal left it ([`RobotError::NotWhereLeft`]). Returns the first move to drive and the
    /// counters it starts from.
    pub fn take_over(
        &mut self,
        moves: &[Move],
        point: ResumePoint,
    ) -> Result<(usize, (i32, i32)), RobotError> {
        let read = self.link.read_counters()?;
        let targets: Vec<(i32, i32)> = moves.iter().map(|m| (m.left, m.right)).collect();
        let found = locate(&targets, point.next, point.counts, read, &self.cfg.rules());
        let counts_before = |j: usize| if j == 0 { (0, 0) } else { targets[j - 1] };
        let first = match found {
            Found::AtEnd(j) => j.map_or(0, |j| j + 1).max(point.next),
            Found::InMove(j) => j,
            Found::Reset if !looks_reset(read, point.counts) => {
                return Err(RobotError::NotWhereLeft {
                    port: self.link.name().to_string(),
                    next: point.next,
                    counts: read,
                    journal: point.counts,
                });
            }
            Found::Reset => {
                self.link.set_counters(point.counts)?;
                point.next
            }
        };
        self.event(Event::Resumed { next: point.next, read, found });
        for (i, mv) in moves.iter().enumerate().take(first).skip(point.next) {
            self.confirm(i, mv, None)?;
            self.report.moves_driven -= 1;
            self.report.moves_found += 1;
        }
        let from = if first == point.next { point.counts } else { counts_before(first) };
        Ok((first, from))
    }

    /// Stops the wheels and polls until two readings agree (at most for the stall timeout);
    /// returns the counters it came to rest at.
    fn stop_and_settle(&mut self) -> Result<(i32, i32), RobotError> {
        self.link.stop_wheels()?;
        let since = self.link.clock().now();
        let mut last = self.link.read_counters()?;
        loop {
            self.pause();
            let read = self.link.read_counters()?;
            self.report.polls += 1;
            if read == last
                || self.link.clock().now().saturating_sub(since) >= self.cfg.stall_timeout
            {
                return Ok(read);
            }
            last = read;
        }
    }

    fn pause(&self) {
        if !self.cfg.poll_interval.is_zero() {
            self.link.clock().sleep(self.cfg.poll_interval);
        }
    }

    /// Drives move `index` from counters `from` and returns once it is confirmed (the observer
    /// not yet told: [`Driver::confirm`]).
    pub fn drive_move(
        &mut self,
        index: usize,
        mv: &Move,
        from: (i32, i32),
    ) -> Result<(), RobotError> {
        let target = (mv.left, mv.right);
        let cmd = mv.command(&self.cfg.drive);
        self.obs.sending(index, mv);
        self.link.request(&cmd)?;
        let mut track = MoveTrack::new(self.cfg.rules(), from, target, self.link.clock().now());
        // The wheels were stopped on a suspect reading that looked like a reset.
        let mut stopped_on_suspect = false;
        loop {
            self.check_stop(index)?;
            let asked = self.link.clock().now();
            let read = self.link.read_counters()?;
            self.report.polls += 1;
            let now = self.link.clock().now();
            let verdict = track.on_reading_asked(read, asked, now);
            if track.is_plausible(read) {
                self.obs.reading(index, read);
            }
            match verdict {
                Verdict::Confirmed => return Ok(()),
                // One more reading at the target, at once.
                Verdict::Still => {}
                Verdict::CheckSpeeds => {
                    let speeds = self.link.read_speeds()?;
                    if !track.on_speeds(speeds, self.link.clock().now()) {
                        self.pause();
                    }
                }
                Verdict::OnTheWay => {
                    if stopped_on_suspect && track.suspect().is_none() {
                        // A corrupted reply after all: on with the move (targets are absolute).
                        stopped_on_suspect = false;
                        self.link.request(&cmd)?;
                        track.false_alarm(self.link.clock().now());
                        continue;
                    }
                    if let Some(s) = track.suspect() {
                        if !stopped_on_suspect && looks_reset(s, track.last_good()) {
                            // Counters near zero: a reset, most likely, after which the robot
                            // drives this move's absolute targets in its zeroed frame, off the
                            // path. Stopped at once rather than after the next reading (on a lost
                            // reply that is a reply timeout later).
                            self.link.stop_wheels()?;
                            stopped_on_suspect = true;
                        }
                    }
                    self.pause()
                }
                Verdict::Reset { prev, read } => {
                    stopped_on_suspect = false;
                    // Identical, the wheels stand still; different, it is driving the move in
                    // its zeroed frame: stopped first (and if it then reads as on the way after
                    // all, the two were corrupted readings, and the move is sent again).
                    let rest = if prev == read { read } else { self.stop_and_settle()? };
                    if prev != read && track.is_plausible(rest) {
                        self.link.request(&cmd)?;
                        track.false_alarm(self.link.clock().now());
                        continue;
                    }
                    // Counters far from zero are no reset: the robot is off the way for another
                    // reason (moved by hand, driven by another program). Re-basing would shift
                    // the rest of the mission by its old counters: stop instead.
                    if !looks_reset(rest, track.last_good()) {
                        return Err(RobotError::Lost {
                            port: self.link.name().to_string(),
                            index,
                            counts: rest,
                            from: track.from(),
                            target,
                        });
                    }
                    // What it drove unseen before the reset: within the margin, or stop.
                    let ahead = match self.mission.get(index..) {
                        Some(r) if r.first() == Some(mv) => r,
                        _ => std::slice::from_ref(mv),
                    };
                    let bound = reset_bound::bound(
                        &self.cfg.drive,
                        track.last_good(),
                        target,
                        track.unseen(),
                        ahead,
                    );
                    // (a NaN bound is no bound: it stops too)
                    let within = bound.deviation_mm <= self.cfg.reset_allowance_mm;
                    if !within {
                        return Err(RobotError::ResetUnbounded {
                            port: self.link.name().to_string(),
                            index,
                            bound: Box::new(bound),
                            allowance_mm: self.cfg.reset_allowance_mm,
                        });
                    }
                    // Since the reset its counters count from where it stood then, last seen
                    // at the last good reading: re-base to that plus what it drove since.
                    let good = track.last_good();
                    let counts = (good.0.saturating_add(rest.0), good.1.saturating_add(rest.1));
                    self.link.set_counters(counts)?;
                    self.set_profile()?;
                    self.link.request(&cmd)?;
                    self.report.rebases += 1;
                    self.event(Event::Rebased { index, read, counts, bound });
                    track.rebased(counts, self.link.clock().now());
                }
                Verdict::Stalled { read } => {
                    // Stop first, then look: a re-send would push into whatever blocks it.
                    self.link.stop_wheels()?;
                    let proximity = self.link.read_proximity().ok();
                    return Err(RobotError::Stalled {
                        port: self.link.name().to_string(),
                        index,
                        counts: read,
                        target,
                        travel: Travel::of(mv, track.from()),
                        proximity,
                        threshold: self.cfg.obstacle_threshold,
                    });
                }
            }
        }
    }

    /// Tells the observer that move `index` is confirmed and does what it answers: `Ok(())` to go
    /// on (`next` is the move after it, sent first when the observer abandons mid-move).
    pub fn confirm(
        &mut self,
        index: usize,
        mv: &Move,
        next: Option<&Move>,
    ) -> Result<(), RobotError> {
        self.report.moves_driven += 1;
        match self.obs.confirmed(index, mv).map_err(RobotError::Observer)? {
            Flow::Continue => Ok(()),
            Flow::Abandon { send_next } => {
                if let (true, Some(next)) = (send_next, next) {
                    self.obs.sending(index + 1, next);
                    self.link.send(&next.command(&self.cfg.drive))?;
                }
                self.abandoned = true;
                Err(RobotError::Interrupted { confirmed: index + 1 })
            }
        }
    }

    /// After an error: stop the robot (best effort), unless the port is gone or the observer
    /// abandoned the mission; after Ctrl-C an error telling the robot to stop is reported.
    fn stop_after(&mut self, e: &RobotError) -> Result<(), RobotError> {
        match e {
            RobotError::Link(LinkError::PortClosed { .. }) => Ok(()),
            _ if self.abandoned => Ok(()),
            RobotError::Interrupted { .. } => Ok(self.link.stop_wheels()?),
            _ => {
                let _ = self.link.stop_wheels();
                Ok(())
            }
        }
    }
}

/// Drive `moves` on the robot behind `link`.
///
/// - `resume`: `None` starts afresh (`I,l0,l0`); `Some(point)` takes over after the moves a
///   previous run confirmed ([`Driver::take_over`]: the robot is found along the next moves from
///   its counters; a reset is re-based).
/// - `stop`: checked between polls; when set, the robot is stopped (`D,l0,l0`) and the result
///   is [`RobotError::Interrupted`].
///
/// The robot is stopped (best effort) on every error but a lost port.
pub fn run_mission<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    moves: &[Move],
    cfg: &MissionConfig,
    resume: Option<ResumePoint>,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
) -> Result<MissionReport, RobotError> {
    let t0 = link.clock().now();
    let stats0 = link.stats();
    let mut driver = Driver::new(link, *cfg, stop, obs).with_mission(moves);
    let result = drive_all(&mut driver, moves, resume);
    let mut report = driver.report;
    report.elapsed_s = driver.link.clock().now().saturating_sub(t0).as_secs_f64();
    report.link = driver.link.stats().since(&stats0);
    match result {
        Ok(()) => Ok(report),
        Err(e) => {
            driver.stop_after(&e)?;
            Err(e)
        }
    }
}

fn drive_all<P: Read + Write, C: Clock>(
    d: &mut Driver<'_, P, C>,
    moves: &[Move],
    resume: Option<ResumePoint>,
) -> Result<(), RobotError> {
    d.check_stop(resume.map_or(0, |p| p.next))?;
    if d.cfg.firmware.is_none() {
        d.connect()?;
    }
    let (first, mut counts) = match resume {
        None => {
            d.zero_counters()?;
            (0, (0, 0))
        }
        Some(p) => d.take_over(moves, p)?,
    };
    d.set_profile()?;
    for (index, mv) in moves.iter().enumerate().skip(first) {
        d.check_stop(index)?;
        d.drive_move(index, mv, counts)?;
        counts = (mv.left, mv.right);
        d.confirm(index, mv, moves.get(index + 1))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
