//! `isoc send --localize`: the plan driven closed loop ([`crate::localisation::mission`]), with the
//! progress, the messages and the exit codes of the command.

use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::AtomicBool;

use khepera_protocol::motion::Pose;

use crate::cmd::send::{mission_config, Mission, SendArgs, SendError, EXIT_INPUT, EXIT_ROBOT};
use crate::error::eprint_line;
use crate::localisation::journal::{LocalizedJournal, LocalizedJournalError};
use crate::localisation::mission::{
    run_localized, Journalling, LocalizedConfig, LocalizedError, LocalizedReport, Stop,
    StopObserver,
};
use crate::localisation::RangeMap;
use crate::planfile::validate::Validated;
use crate::robot::{Clock, Link, RobotError};

/// A localized mission ready to drive: the plan's corners, its start pose, the map the sensors
/// are matched against and the settings.
pub struct LocalizedSetup {
    waypoints_mm: Vec<(f64, f64)>,
    start: Pose,
    map: RangeMap,
    cfg: LocalizedConfig,
}

impl LocalizedSetup {
    /// From the arguments and the loaded mission: the map is the one the plan was checked
    /// against (the plan's map, or `--map`).
    pub fn new(args: &SendArgs, mission: &Mission) -> Result<Self, SendError> {
        let Validated::WithMap(path) = &mission.validated else {
            return Err(SendError::Input(
                "--localize needs the plan's map (it matches the sensor readings against it)"
                    .into(),
            ));
        };
        let map = crate::maps::load(path).map_err(|e| {
            SendError::Input(format!("--localize: cannot read the map '{}': {e}", path.display()))
        })?;
        let plan = &mission.plan;
        let res = plan.resolution_mm_per_px;
        let start = Pose::new(
            plan.start_px[0] * res,
            plan.start_px[1] * res,
            plan.start_heading_deg.to_radians(),
        );
        let mut cfg = LocalizedConfig {
            mission: crate::robot::MissionConfig {
                reset_allowance_mm: crate::cmd::send::reset_allowance_mm(plan),
                ..mission_config(args, mission.drive)
            },
            ..LocalizedConfig::default()
        };
        cfg.localize.slip = args.slip;
        cfg.margin_mm = crate::cmd::send::reset_allowance_mm(plan);
        Ok(Self {
            waypoints_mm: plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect(),
            start,
            map: RangeMap::new(map, res),
            cfg,
        })
    }

    /// The settings (tests and the report change them).
    pub fn config_mut(&mut self) -> &mut LocalizedConfig {
        &mut self.cfg
    }

    /// Drive the mission on the robot behind `link` (`stop`: Ctrl-C); progress and the result on
    /// stderr unless `quiet`; `tap` hears every stop after the progress display.
    pub fn send<P: Read + Write, C: Clock>(
        self,
        link: &mut Link<P, C>,
        stop: &AtomicBool,
        tap: &mut dyn StopObserver,
        quiet: bool,
    ) -> Result<LocalizedReport, SendError> {
        self.send_journalled(link, stop, tap, quiet, None, false)
    }

    /// [`LocalizedSetup::send`] with a journal at `journal` (created; a file that exists is
    /// never overwritten), or, with `resume`, going on from the one there: the robot stands
    /// where the last run left it.
    pub fn send_journalled<P: Read + Write, C: Clock>(
        self,
        link: &mut Link<P, C>,
        stop: &AtomicBool,
        tap: &mut dyn StopObserver,
        quiet: bool,
        journal: Option<&Path>,
        resume: bool,
    ) -> Result<LocalizedReport, SendError> {
        let plan_corners = crate::localisation::mission::corners(&self.waypoints_mm);
        let input = |e: LocalizedJournalError| SendError::Input(e.to_string());
        let mut state = None;
        let mut file = match (journal, resume) {
            (None, _) => None,
            (Some(p), false) => Some(LocalizedJournal::create(p, &plan_corners).map_err(input)?),
            (Some(p), true) => {
                state = crate::localisation::journal::read(p, &plan_corners).map_err(input)?;
                if state.as_ref().is_some_and(|s| s.done) {
                    eprint_line(&format!(
                        "isoc send: the journal '{}' records a complete mission: nothing remains",
                        p.display()
                    ));
                    return Ok(LocalizedReport::default());
                }
                Some(LocalizedJournal::resume(p).map_err(input)?)
            }
        };
        if let (false, Some(s)) = (quiet, &state) {
            let e = s.filter.pose();
            eprint_line(&format!(
                "isoc send --localize: resuming on the way to waypoint {}, from the journal's last estimate ({:.0}, {:.0}) mm and the travel the counters show since",
                s.corner, e.x_mm, e.y_mm
            ));
        }
        let journalling = match (file.as_mut(), state) {
            (None, _) => Journalling::Off,
            (Some(j), None) => Journalling::Record(j),
            (Some(j), Some(s)) => Journalling::Resume(j, Box::new(s)),
        };
        let corners = plan_corners.len();
        if !quiet {
            eprint_line(&format!(
                "isoc send --localize: {corners} waypoints; a stop and a sensor reading after every move"
            ));
        }
        let mut progress = Progress { quiet, corners, tenth: None, tap };
        let r = run_localized(
            link,
            &self.waypoints_mm,
            self.start,
            self.map,
            &self.cfg,
            stop,
            &mut progress,
            journalling,
        );
        match r {
            Ok(rep) => {
                if !quiet {
                    eprint_line(&done_text(&rep));
                }
                Ok(rep)
            }
            Err(e) => Err(SendError::Localized(e)),
        }
    }
}

/// Progress lines from the stops: one at each tenth of the waypoints.
struct Progress<'t> {
    quiet: bool,
    tap: &'t mut dyn StopObserver,
    corners: usize,
    /// The last tenth a line was printed for.
    tenth: Option<usize>,
}

impl StopObserver for Progress<'_> {
    fn stop(&mut self, s: &Stop) {
        self.tap.stop(s);
        let tenth = s.corner * 10 / self.corners.max(1);
        if self.quiet || self.tenth == Some(tenth) {
            return;
        }
        self.tenth = Some(tenth);
        let e = &s.estimate;
        eprint_line(&format!(
            "isoc send: waypoint {}/{}: estimate ({:.0}, {:.0}) mm ±{:.1} mm, heading {:.1}° ±{:.2}°; wheel base {:.2} mm, ratio {:.4}",
            s.corner,
            self.corners.saturating_sub(1),
            e.pose.x_mm,
            e.pose.y_mm,
            e.spread_mm,
            e.pose.heading_rad.to_degrees().rem_euclid(360.0),
            e.spread_rad.to_degrees(),
            e.wheel_base_mm,
            e.wheel_ratio
        ));
    }
}

fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The summary of a completed localized mission.
pub fn done_text(r: &LocalizedReport) -> String {
    let per_stop = |v: f64| if r.stops == 0 { 0.0 } else { v / r.stops as f64 };
    let learnt = r.last.map_or(String::new(), |e| {
        format!(
            "; the robot's geometry as estimated: wheel base {:.2} mm, wheel ratio {:.4} (isoc send --wheel-base-mm {:.2} --wheel-ratio {:.4})",
            e.wheel_base_mm, e.wheel_ratio, e.wheel_base_mm, e.wheel_ratio
        )
    });
    let guard = if r.guard_stops + r.marked_px + r.skipped == 0 {
        String::new()
    } else {
        format!(
            "; {} straights stopped by the IR guard, {} pixels the map lacks marked, {} ways around driven",
            r.guard_stops, r.marked_px, r.detours
        )
    };
    let left_out = r.first_skipped.map_or(String::new(), |k| {
        format!(
            "; {} waypoints left out (the first: waypoint {k}): no way around what the sensors saw reaches them, and the coverage around them is missing",
            r.skipped
        )
    });
    let step_offs = if r.step_offs == 0 {
        String::new()
    } else {
        format!("; {} steps off an obstacle to have room to turn", r.step_offs)
    };
    let step_offs = if r.turns_off == 0 {
        step_offs
    } else {
        format!("{step_offs} ({} of them after a small turn off a wall)", r.turns_off)
    };
    let (off_mm, off_deg) = r.start_offset;
    format!(
        "isoc send: mission complete (localized): robot found {off_mm:.0} mm, {off_deg:.1}° from the plan's start; {} moves ({} rotations), {} stops with readings, {:.0} s of sensing ({:.2} s, {:.0} bytes a stop) in {}; largest uncertainty ±{:.1} mm{guard}{step_offs}{left_out}{learnt}",
        r.moves,
        r.rotations,
        r.stops,
        r.sensing_s,
        per_stop(r.sensing_s),
        per_stop(r.sensing_bytes as f64),
        hms(r.elapsed_s),
        r.max_spread_mm
    )
}

/// The exit code of a localized mission's error.
pub fn exit_code(e: &LocalizedError) -> u8 {
    match e {
        LocalizedError::Robot(RobotError::Interrupted { .. }) => {
            crate::cmd::stop_signals::exit_code()
        }
        LocalizedError::Plan(_) => EXIT_INPUT,
        _ => EXIT_ROBOT,
    }
}

/// What to do after a localized mission stopped.
pub fn hint(e: &LocalizedError) -> Option<String> {
    hint_with_journal(e, None)
}

/// What to do after a localized mission stopped, that kept the journal `journal`.
pub fn hint_with_journal(e: &LocalizedError, journal: Option<&Path>) -> Option<String> {
    let over = "start the mission again from the plan's start pose";
    let resume = journal.map(|j| {
        format!(
            "continue with --journal {} --resume (the robot goes on from where it stands)",
            j.display()
        )
    });
    let again = resume.as_deref().unwrap_or(over);
    match e {
        // The estimate itself is in doubt: no resuming from it.
        LocalizedError::Lost { .. } => Some(format!(
            "the robot was stopped where it stands: check that the map is the room as it is (nothing unmapped near the robot) and that the robot was put at the start pose, then {over}"
        )),
        LocalizedError::NotReached { .. } => Some(format!(
            "the robot was stopped: something may hold it back (a wheel, an obstacle), then {again}"
        )),
        LocalizedError::Robot(RobotError::Stalled { .. }) => {
            Some(format!("clear what blocks the robot (or free its wheel), then {again}"))
        }
        LocalizedError::Robot(RobotError::Interrupted { .. }) => {
            Some(format!("the robot was stopped; {again}"))
        }
        LocalizedError::Robot(_) | LocalizedError::Link(_) => Some(format!(
            "once the robot answers on the port again (cable, power, --port, --baud), {again}"
        )),
        LocalizedError::Blocked { .. } => Some(format!(
            "the robot was stopped before an obstacle the map does not show: take it away (or add it to the map and plan again), then {again}"
        )),
        LocalizedError::NoRoomToTurn { .. } => Some(format!(
            "the robot was stopped beside an obstacle, too near to turn safely: move it a few centimetres clear by hand, then {over}"
        )),
        LocalizedError::Guard(_) => Some(format!(
            "the robot was stopped: check it was not reset or moved by hand, then {again}"
        )),
        LocalizedError::Journal(_) => Some(format!(
            "the robot was stopped: the journal could not be written (disk full, or the file removed?); free the disk, then {again}"
        )),
        LocalizedError::Plan(_) => None,
    }
}
