//! The mission driven over an open port: the firmware asked, the mission run with the progress
//! display and the journal as its observer.
//!
//! All of it runs on a [`Clock`]: [`send_over`] on the system clock (the product, a real robot),
//! [`send_on`] on the one it is given (a simulated clock: tests drive the in-process simulated
//! robot on simulated time, the same moves, timeouts and stops in simulated seconds).

use std::io::{IsTerminal as _, Read, Write};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use khepera_protocol::motion::Move;

use crate::error::eprint_line;
use crate::robot::drive_constants::{self};
use crate::robot::journal::{self, Journal};
use crate::robot::{
    Clock, DevicePort, Event, Flow, Link, MissionConfig, MissionReport, Observer, ResumePoint,
    RobotError, SystemClock,
};

use super::messages::{hms, last_confirmed_text, summary_text, where_text};
use super::mission::{
    for_firmware, link_config, mission_config, reset_allowance_mm, Mission, SendOutcome,
};
use super::resume::journal_to_resume;
use super::{JournalFate, SendArgs, SendError};

/// Progress display and journal, as the mission's [`Observer`]; `tap` hears everything after
/// them and decides the [`Flow`] (tests abandon the mission with it, as a killed sender would).
struct Progress<'a, C> {
    mission: &'a Mission,
    tap: &'a mut dyn Observer,
    journal: Option<Journal>,
    bar: Option<ProgressBar>,
    /// The link's clock: the elapsed time and the ETA of the progress lines.
    clock: C,
    started: Duration,
    first: usize,
    last_log: Duration,
    last_pct: f64,
    quiet: bool,
    /// Moves confirmed in total.
    confirmed: usize,
    /// The resumed journal ended in a torn entry (said when the robot is found).
    torn: bool,
    /// A move's command was sent.
    moved: bool,
}

impl<C: Clock> Progress<'_, C> {
    fn log(&self, line: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(line),
            None => eprint_line(&format!("isoc send: {line}")),
        }
    }
}

impl<C: Clock> Observer for Progress<'_, C> {
    fn confirmed(&mut self, index: usize, mv: &Move) -> Result<Flow, String> {
        if let Some(j) = &mut self.journal {
            j.record(index, mv).map_err(|e| e.to_string())?;
        }
        self.confirmed = index + 1;
        let n = self.mission.moves.len();
        let done_mm = self.mission.distance_mm.get(index).copied().unwrap_or(0.0);
        let total_m = self.mission.total_mm() / 1000.0;
        match &self.bar {
            Some(b) => {
                b.set_position(index as u64 + 1);
                b.set_message(format!("{:.1}/{:.1} m", done_mm / 1000.0, total_m));
            }
            None => {
                let pct = (index + 1) as f64 * 100.0 / n.max(1) as f64;
                let now = self.clock.now();
                if index + 1 == n
                    || pct - self.last_pct >= 10.0
                    || now - self.last_log >= Duration::from_secs(10)
                {
                    self.last_pct = pct;
                    self.last_log = now;
                    let el = (now - self.started).as_secs_f64();
                    let done_here = (index + 1 - self.first).max(1) as f64;
                    let eta = el / done_here * (n - index - 1) as f64;
                    self.log(&format!(
                        "move {}/{n} ({pct:.1} %), {:.1} of {total_m:.1} m, {} elapsed, ETA {}",
                        index + 1,
                        done_mm / 1000.0,
                        hms(el),
                        hms(eta)
                    ));
                }
            }
        }
        self.tap.confirmed(index, mv)
    }

    fn sending(&mut self, index: usize, mv: &Move) {
        self.moved = true;
        self.tap.sending(index, mv);
    }

    fn reading(&mut self, index: usize, counts: (i32, i32)) {
        self.tap.reading(index, counts);
    }

    fn event(&mut self, e: &Event) {
        let text = match e {
            Event::Resumed { .. } if self.torn => format!("journal ends in a torn entry; {e}"),
            _ => e.to_string(),
        };
        if let Some(j) = &mut self.journal {
            if !matches!(e, Event::Connected { .. }) {
                let _ = j.note(&text);
            }
        }
        self.log(&text);
        self.tap.event(e);
    }
}

/// Run the mission of `args` over an already open `port` (the CLI opens the serial device;
/// tests pass one side of a pty pair), on the system clock. `stop` interrupts it (Ctrl-C,
/// SIGTERM, SIGHUP); `tap` hears every reading, confirmed move and event after the journal and
/// the progress display (`&mut ()` for none).
///
/// The robot is asked its firmware (`B`) first, and the mission is driven with that firmware's
/// drive constants ([`drive_constants`]): `mission` is compiled again when they differ from the
/// ones it was compiled with (the assumed 2.x, or the flags'); [`SendOutcome::mission`] is then
/// the mission driven.
pub fn send_over<P: Read + Write>(
    args: &SendArgs,
    mission: &Mission,
    port: P,
    port_name: &str,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
) -> Result<SendOutcome, SendError> {
    let robot = RobotPort { port, name: port_name, clock: SystemClock::new() };
    send_on(args, mission, robot, stop, tap, quiet)
}

/// The robot's end of the wire as [`send_on`] drives it.
pub struct RobotPort<'a, P, C> {
    /// The byte port to the robot.
    pub port: P,
    /// Its name in messages.
    pub name: &'a str,
    /// The clock that times the link's replies, polls and stalls and the mission's resets:
    /// [`SystemClock`] for a real robot, a simulated one that the robot model follows in tests.
    pub clock: C,
}

/// [`send_over`] on `robot`'s clock: the same run, step for step, with time read from and
/// waited on `robot.clock` (tests drive the in-process simulated robot on simulated time), in
/// every mode: text moves, and `--compact` and `--onboard`, whose frames and following of the
/// robot's own mission (`onboard_link::drive`) run on the same clock. (`--onboard`'s plan on
/// the robot comes first: `onboard_link::send_on`.)
pub fn send_on<P: Read + Write, C: Clock + Clone>(
    args: &SendArgs,
    mission: &Mission,
    robot: RobotPort<'_, P, C>,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
) -> Result<SendOutcome, SendError> {
    let link = Link::new(DevicePort::new(robot.port), robot.name, robot.clock, link_config(args));
    let drive = |link: Link<_, C>,
                 mission: &Mission,
                 cfg: &MissionConfig,
                 resume,
                 stop: &AtomicBool,
                 obs: &mut dyn Observer| {
        super::onboard_link::drive(args, link, mission, cfg, resume, stop, obs)
    };
    send_link(args, mission, link, stop, tap, quiet, drive)
}

/// The run of [`send_over`] and [`send_on`] over `link`, with `drive` running the mission
/// (`onboard_link::drive`: text moves with [`crate::robot::run_mission`], or the robot's own
/// mission followed).
fn send_link<P: Read + Write, C: Clock + Clone>(
    args: &SendArgs,
    mission: &Mission,
    mut link: Link<DevicePort<P>, C>,
    stop: &AtomicBool,
    tap: &mut dyn Observer,
    quiet: bool,
    drive: impl FnOnce(
        Link<DevicePort<P>, C>,
        &Mission,
        &MissionConfig,
        Option<ResumePoint>,
        &AtomicBool,
        &mut dyn Observer,
    ) -> Result<MissionReport, RobotError>,
) -> Result<SendOutcome, SendError> {
    let log = |line: &str| {
        if !quiet {
            eprint_line(&format!("isoc send: {line}"));
        }
    };
    let resume_path = match (&args.journal, args.resume) {
        (Some(_), true) => Some(journal_to_resume(args)?),
        _ => None,
    };
    // A fresh journal is created before the robot is asked (a journal that cannot be written
    // stops the run before the robot is addressed); re-created if the firmware's constants make
    // other moves.
    let mut created = match (&args.journal, resume_path) {
        (Some(path), None) => Some(Journal::create(path, &mission.moves)?),
        _ => None,
    };
    let before = match resume_path {
        Some(path) => journal::read(path)?.resume_point().next,
        None => 0,
    };
    let firmware = match link.version() {
        Ok(v) => v,
        Err(e) => {
            let journal = match (created.take(), resume_path) {
                (Some(j), _) => remove_unused(j),
                (None, Some(path)) => JournalFate::Kept(path.to_path_buf()),
                (None, None) => JournalFate::None,
            };
            return Err(SendError::Robot {
                error: RobotError::Link(e),
                confirmed: before,
                moved: false,
                journal,
            });
        }
    };
    let recompiled = match for_firmware(args, mission, firmware) {
        Ok(m) => m,
        Err(e) => {
            if let Some(j) = created.take() {
                remove_unused(j);
            }
            return Err(e);
        }
    };
    let mission = recompiled.as_ref().unwrap_or(mission);
    log(&drive_constants::describe(
        &drive_constants::Resolved {
            mm_per_pulse: mission.drive.mm_per_pulse,
            speed_units_per_mm_s: mission.drive.speed_units_per_mm_s,
            base: drive_constants::documented(firmware.0).map(|f| f.major).or(args.drive.firmware),
        },
        Some(firmware),
    ));
    if recompiled.is_some() {
        if let (Some(j), Some(path)) = (created.take(), &args.journal) {
            remove_unused(j);
            created = Some(Journal::create(path, &mission.moves)?);
        }
        log(&format!(
            "compiled for firmware {}.{}: {}",
            firmware.0,
            firmware.1,
            summary_text(mission)
        ));
    }
    let (journal, resume) = match (created, resume_path) {
        (Some(j), _) => (Some(j), None),
        (None, Some(path)) => {
            let (j, c) = Journal::resume(path, &mission.moves)?;
            if c.done || c.confirmed.len() == mission.moves.len() {
                log(&format!(
                    "the journal '{}' records a complete mission: nothing to do",
                    path.display()
                ));
                return Ok(SendOutcome {
                    report: MissionReport::default(),
                    first_move: mission.moves.len(),
                    moves: mission.moves.len(),
                    drive: mission.drive,
                });
            }
            (Some(j), Some((c.resume_point(), c.torn.is_some())))
        }
        (None, None) => (None, None),
    };
    let created = resume_path.is_none() && journal.is_some();
    let (resume, torn) = (resume.map(|r| r.0), resume.is_some_and(|r| r.1));
    let first = resume.map_or(0, |p: ResumePoint| p.next);
    let n = mission.moves.len();
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} moves, {msg}, ETA {eta_precise}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_position(first as u64);
        b.reset_eta();
        b
    });
    let clock = link.clock().clone();
    let mut obs = Progress {
        mission,
        tap,
        journal,
        bar,
        started: clock.now(),
        first,
        last_log: clock.now(),
        clock,
        last_pct: -100.0,
        quiet,
        confirmed: first,
        torn,
        moved: false,
    };
    obs.event(&Event::Connected { version: firmware.0, revision: firmware.1 });
    let cfg = MissionConfig {
        firmware: Some(firmware),
        reset_allowance_mm: reset_allowance_mm(&mission.plan),
        ..mission_config(args, mission.drive)
    };
    let result = drive(link, mission, &cfg, resume, stop, &mut obs);
    if let Some(b) = &obs.bar {
        b.abandon();
    }
    match result {
        Ok(report) => {
            if let Some(j) = &mut obs.journal {
                j.finish()?;
            }
            Ok(SendOutcome { report, first_move: first, moves: n, drive: mission.drive })
        }
        Err(error) => {
            let (confirmed, moved) = (obs.confirmed, obs.moved);
            let journal = match obs.journal.take() {
                None => JournalFate::None,
                Some(j) if created && confirmed == 0 && !moved => remove_unused(j),
                Some(mut j) => {
                    let by = match (&error, crate::cmd::stop_signals::received()) {
                        (RobotError::Interrupted { .. }, Some((_, name))) => format!(" by {name}"),
                        _ => String::new(),
                    };
                    let _ = j.note(&format!("stopped{by}: {error}"));
                    JournalFate::Kept(j.path().to_path_buf())
                }
            };
            let at = match &error {
                RobotError::Stalled { index, counts, .. } => {
                    Some(where_text(mission, *index, *counts))
                }
                RobotError::ResetUnbounded { index, .. } => {
                    Some(last_confirmed_text(mission, *index))
                }
                _ => None,
            };
            // Where the robot is, or where to put it back (printed before the hint).
            if let Some(at) = at {
                log(&at);
            }
            Err(SendError::Robot { error, confirmed, moved, journal })
        }
    }
}

/// A journal this run created that holds only its header (the robot never moved, nothing is
/// lost): removed, so that the same command can simply be run again.
pub(super) fn remove_unused(j: Journal) -> JournalFate {
    let path = j.path().to_path_buf();
    drop(j);
    match std::fs::remove_file(&path) {
        Ok(()) => JournalFate::Removed(path),
        Err(_) => JournalFate::Kept(path),
    }
}
