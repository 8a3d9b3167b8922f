//! Following a mission the robot drives by itself (a mission transfer, or its on-board plan):
//! the host polls `R` and confirms each move once the counters show the robot at its end or on
//! the way of a later one, so the observer (the journal, the progress display) hears of every
//! move as in a streamed mission ([`crate::robot::run_mission`]). The same rules hold:
//!
//! - the stop flag (Ctrl-C, SIGTERM, SIGHUP) brakes the robot with `D,l0,l0`, which also ends
//!   the robot's own mission (a motion command stops it);
//! - counters that make no progress for the stall timeout (an obstacle: the robot's executor
//!   stops on a collision, a blocked wheel) stop the robot, read its proximity sensors and end
//!   with [`RobotError::Stalled`];
//! - two readings in a row on the way of none of the next moves are a reset (the robot's
//!   executor stops with it, its counters restart from zero) or the robot was moved: a reset
//!   whose unseen travel the plan's margin allows ([`reset_bound`]) is re-based (`I`) and the
//!   rest of the mission is driven as text moves from there ([`run_mission`], resumed at the
//!   move it was in); any other is stopped ([`RobotError::ResetUnbounded`], [`RobotError::Lost`]).

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use khepera_protocol::motion::Move;

use crate::robot::reset_bound;
use crate::robot::track::{at, locate, looks_reset, Found};
use crate::robot::{
    run_mission, Clock, Event, Flow, Link, MissionConfig, MissionReport, Observer, ResumePoint,
    RobotError, Travel, RESUME_LOOKAHEAD,
};

/// How many moves past the last confirmed one a reading is looked for (in steps of
/// [`RESUME_LOOKAHEAD`]): the robot does not wait for the host between moves, and a few short
/// moves can pass between two polls.
pub const FOLLOW_LOOKAHEAD: usize = 8 * RESUME_LOOKAHEAD;

/// Where `read` puts the robot, moves before `next` confirmed: [`locate`] over the next
/// [`FOLLOW_LOOKAHEAD`] moves, nearest first.
fn find(targets: &[(i32, i32)], next: usize, read: (i32, i32), cfg: &MissionConfig) -> Found {
    let rules = cfg.rules();
    let mut k = next;
    loop {
        let counts = if k == 0 { (0, 0) } else { targets[k - 1] };
        match locate(targets, k, counts, read, &rules) {
            Found::Reset if k + RESUME_LOOKAHEAD < targets.len().min(next + FOLLOW_LOOKAHEAD) => {
                k += RESUME_LOOKAHEAD
            }
            found => return found,
        }
    }
}

/// Follow the mission `moves` that the robot behind `link` drives by itself, from its start
/// (its counters zeroed by the robot), telling `obs`.
pub fn follow<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    moves: &[Move],
    cfg: &MissionConfig,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
) -> Result<MissionReport, RobotError> {
    let t0 = link.clock().now();
    let stats0 = link.stats();
    let mut report = MissionReport::default();
    let result = follow_inner(link, moves, cfg, stop, obs, &mut report);
    let stopped = match &result {
        Err(RobotError::Link(crate::robot::LinkError::PortClosed { .. })) => Ok(()),
        Err(RobotError::Interrupted { .. }) => link.stop_wheels().map_err(RobotError::from),
        Err(_) => {
            let _ = link.stop_wheels();
            Ok(())
        }
        Ok(_) => Ok(()),
    };
    let mut tail = result?;
    stopped?;
    tail.moves_driven += report.moves_driven;
    tail.rebases += report.rebases;
    tail.polls += report.polls;
    tail.link = link.stats().since(&stats0);
    tail.elapsed_s = link.clock().now().saturating_sub(t0).as_secs_f64();
    Ok(tail)
}

/// The loop; returns the report of a text-mode tail after a re-based reset (else empty).
fn follow_inner<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    moves: &[Move],
    cfg: &MissionConfig,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
    report: &mut MissionReport,
) -> Result<MissionReport, RobotError> {
    let targets: Vec<(i32, i32)> = moves.iter().map(|m| (m.left, m.right)).collect();
    let n = moves.len();
    let before = |i: usize| if i == 0 { (0, 0) } else { targets[i - 1] };
    let mut next = 0;
    if let Some(first) = moves.first() {
        // The robot starts the first move as the transfer commits.
        obs.sending(0, first);
    }
    let mut last_good = (0, 0);
    let mut last_good_asked = link.clock().now();
    let mut suspect: Option<(i32, i32, std::time::Duration)> = None;
    let mut last_change = link.clock().now();
    let mut settling_since = None;
    loop {
        if stop.load(Ordering::Relaxed) {
            return Err(RobotError::Interrupted { confirmed: next });
        }
        let asked = link.clock().now();
        let read = link.read_counters()?;
        report.polls += 1;
        let now = link.clock().now();
        let found = find(&targets, next, read, cfg);
        let upto = match found {
            Found::AtEnd(j) => j.map_or(0, |j| j + 1),
            Found::InMove(j) => j,
            Found::Reset => {
                match suspect {
                    None => suspect = Some((read.0, read.1, asked)),
                    Some((_, _, first_asked)) => {
                        let seen = (last_good, last_good_asked, first_asked);
                        return reset(link, moves, cfg, stop, obs, report, next, seen, read);
                    }
                }
                continue;
            }
        };
        suspect = None;
        for i in next..upto.max(next) {
            report.moves_driven += 1;
            match obs.confirmed(i, &moves[i]).map_err(RobotError::Observer)? {
                Flow::Continue => {}
                // (a test's stand-in for a killed sender: leave the robot as it is)
                Flow::Abandon { .. } => return Err(RobotError::Interrupted { confirmed: i + 1 }),
            }
            if let Some(m) = moves.get(i + 1) {
                obs.sending(i + 1, m);
            }
        }
        next = upto.max(next);
        if read != last_good {
            last_change = now;
        }
        last_good = read;
        last_good_asked = asked;
        if next < n {
            obs.reading(next, read);
        }
        if next == n || (next + 1 == n && at(read, targets[n - 1], cfg.tolerance)) {
            // At the last target: done once the wheels stand (or after the settle time).
            let since = *settling_since.get_or_insert(now);
            let speeds = link.read_speeds()?;
            if speeds == (0, 0) || now.saturating_sub(since) >= cfg.settle_timeout {
                for (i, mv) in moves.iter().enumerate().skip(next) {
                    report.moves_driven += 1;
                    if let Flow::Abandon { .. } =
                        obs.confirmed(i, mv).map_err(RobotError::Observer)?
                    {
                        return Err(RobotError::Interrupted { confirmed: i + 1 });
                    }
                }
                return Ok(MissionReport::default());
            }
        } else if now.saturating_sub(last_change) >= cfg.stall_timeout {
            link.stop_wheels()?;
            let proximity = link.read_proximity().ok();
            let from = before(next);
            return Err(RobotError::Stalled {
                port: link.name().to_string(),
                index: next,
                counts: read,
                target: targets[next],
                travel: Travel::of(&moves[next], from),
                proximity,
                threshold: cfg.obstacle_threshold,
            });
        }
        if !cfg.poll_interval.is_zero() {
            link.clock().sleep(cfg.poll_interval);
        }
    }
}

/// Two readings on the way of none of the next moves: a reset within the margin is re-based and
/// the rest driven as text moves; anything else stops the robot.
#[allow(clippy::too_many_arguments)]
fn reset<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    moves: &[Move],
    cfg: &MissionConfig,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
    report: &mut MissionReport,
    index: usize,
    (last_good, last_good_asked, suspect_asked): (
        (i32, i32),
        std::time::Duration,
        std::time::Duration,
    ),
    read: (i32, i32),
) -> Result<MissionReport, RobotError> {
    let target = moves.get(index).or(moves.last()).map_or((0, 0), |m| (m.left, m.right));
    link.stop_wheels()?;
    let rest = link.read_counters()?;
    if !looks_reset(rest, last_good) {
        let from =
            if index == 0 { (0, 0) } else { (moves[index - 1].left, moves[index - 1].right) };
        return Err(RobotError::Lost {
            port: link.name().to_string(),
            index,
            counts: rest,
            from,
            target,
        });
    }
    let unseen = suspect_asked.saturating_sub(last_good_asked);
    let ahead = moves.get(index..).unwrap_or(&[]);
    let bound = reset_bound::bound(&cfg.drive, last_good, target, unseen, ahead);
    // (a NaN bound is no bound: it stops too)
    let within = bound.deviation_mm <= cfg.reset_allowance_mm;
    if !within {
        return Err(RobotError::ResetUnbounded {
            port: link.name().to_string(),
            index,
            bound: Box::new(bound),
            allowance_mm: cfg.reset_allowance_mm,
        });
    }
    let counts = (last_good.0.saturating_add(rest.0), last_good.1.saturating_add(rest.1));
    link.set_counters(counts)?;
    report.rebases += 1;
    obs.event(&Event::Rebased { index, read, counts, bound });
    // The robot's own mission ended with the reset: the rest as text moves, taken over at the
    // move it was in (its counters now on that move's way).
    let point = ResumePoint { next: index, counts };
    run_mission(link, moves, cfg, Some(point), stop, obs)
}
