//! `isoc send` in process on simulated time: the sender's own code
//! ([`isoc_host::cmd::send::send_on`]) against the in-process robot ([`VirtualRobot`]), the two
//! on one simulated clock.
//!
//! The robot is the one [`crate::sim_config`] gives the pty simulator (the same firmware, the
//! same faults, contact tolerance 0), but its time is the sender's: a reply timeout, a poll
//! interval, a stall timeout and the bound on what a reset hid are simulated seconds, as they
//! are real seconds on a real robot (no speed-up between the two). Nothing waits for real time,
//! and a run does not depend on how loaded the machine is.

use std::cell::RefCell;
use std::io::{self, Read, Write};
use std::path::Path;
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use isoc_host::cmd::send::{send_on, Mission, RobotPort, SendArgs, SendError, SendOutcome};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::{Clock, Link, LinkConfig, Observer};
use khepera_sim::faults::FaultStats;
use khepera_sim::firmware::FirmwareStats;
use khepera_sim::map::MapImage;
use khepera_sim::onboard::{OnBoardEvent, OnBoardMemory};
use khepera_sim::{FaultConfig, Firmware, Pose, TracePoint};

use crate::virtual_robot::{SimClock, VirtualPort, VirtualRobot};

/// The simulated robot's room for `plan` on `map`: the map as `isoc` reads it, at the plan's
/// scale (what [`crate::sim_config`] gives the pty simulator).
pub fn room(plan: &PlanFile, map: &Path) -> MapImage {
    crate::sim_world(map, plan.resolution_mm_per_px)
}

/// The plan's start pose in the simulator's frame (as [`crate::sim_config`] places it).
pub fn start_of(plan: &PlanFile) -> Pose {
    let res = plan.resolution_mm_per_px;
    khepera_sim::SimConfig::start_px(
        plan.start_px[0],
        plan.start_px[1],
        plan.start_heading_deg,
        res,
    )
}

/// The pty simulator's firmware settings ([`crate::sim_config`]) with `faults`.
fn firmware_config(faults: FaultConfig) -> khepera_sim::FirmwareConfig {
    khepera_sim::FirmwareConfig {
        faults,
        contact_tolerance_mm: 0.0,
        ..khepera_sim::FirmwareConfig::default()
    }
}

/// What the robot did, as the pty simulator's [`khepera_sim::SimReport`] tells it.
#[derive(Clone, Debug)]
pub struct Report {
    /// The executed pose track (the start, every 20 ms of simulated time while moving, the end
    /// of every move).
    pub trace: Vec<TracePoint>,
    /// Where the body touched an obstacle.
    pub collisions: Vec<TracePoint>,
    /// What the on-board mission executor (`Q` extension) did, with the simulated time, s
    /// (nothing on a robot without it: [`SimRobot::new`]).
    pub onboard: Vec<(f64, OnBoardEvent)>,
    /// Firmware counters (commands, rejected lines, ...).
    pub stats: FirmwareStats,
    /// Faults injected.
    pub faults: FaultStats,
    /// Where the robot stands.
    pub final_pose: Pose,
    /// Simulated time, s.
    pub sim_time_s: f64,
}

/// A simulated robot and the clock it shares with every link to it.
pub struct SimRobot<'w> {
    /// The robot.
    pub robot: Rc<RefCell<VirtualRobot<'w>>>,
    /// Simulated time.
    pub clock: SimClock,
}

impl<'w> SimRobot<'w> {
    /// A robot powered on at `start` in `room` (`None`: empty space), with the pty simulator's
    /// firmware settings ([`crate::sim_config`]: contact tolerance 0) and `faults`, at
    /// simulated time 0.
    pub fn new(room: Option<&'w MapImage>, faults: FaultConfig, start: Pose) -> Self {
        let fw = Firmware::new(firmware_config(faults), room.map(MapImage::world), start)
            .expect("the start is free");
        Self { robot: VirtualRobot::shared(fw), clock: SimClock::default() }
    }

    /// [`SimRobot::new`] with the `Q` extension (compact frames, maps planned on board) in
    /// `memory` (`khepera_sim::onboard::OnBoardBuffers::memory`, as the pty simulator has it);
    /// [`SimRobot::new`] is a stock robot, which answers `$` to `Q`.
    pub fn with_onboard(
        room: Option<&'w MapImage>,
        faults: FaultConfig,
        start: Pose,
        memory: OnBoardMemory<'w>,
    ) -> Self {
        let world = room.map(MapImage::world);
        let fw = Firmware::with_onboard(firmware_config(faults), world, start, memory)
            .expect("the start is free");
        Self { robot: VirtualRobot::shared(fw), clock: SimClock::default() }
    }

    /// A robot at `plan`'s start in `room`.
    pub fn at_start(room: &'w MapImage, plan: &PlanFile, faults: FaultConfig) -> Self {
        Self::new(Some(room), faults, start_of(plan))
    }

    /// A robot standing at `pose` with its counters at `counts` (set with `I`).
    pub fn at(room: &'w MapImage, pose: Pose, counts: (i32, i32)) -> Self {
        let r = Self::new(Some(room), FaultConfig::NONE, pose);
        r.link().set_counters(counts).expect("I answered");
        r
    }

    /// A new serial port to the robot.
    pub fn port(&self) -> VirtualPort<'w> {
        VirtualPort { robot: self.robot.clone(), clock: self.clock.clone() }
    }

    /// A link to the robot with the default settings (a test's own requests).
    pub fn link(&self) -> Link<VirtualPort<'w>, SimClock> {
        Link::new(self.port(), "sim", self.clock.clone(), LinkConfig::default())
    }

    /// `isoc send`'s run of `mission` (compiled from `args`) on this robot, `tap` observing.
    // (the error is `send_on`'s own, as `isoc send` returns it: the tests match on it)
    #[allow(clippy::result_large_err)]
    pub fn send(
        &self,
        args: &SendArgs,
        mission: &Mission,
        tap: &mut dyn Observer,
        quiet: bool,
    ) -> Result<SendOutcome, SendError> {
        let stop = AtomicBool::new(false);
        let robot = RobotPort { port: self.port(), name: "sim", clock: self.clock.clone() };
        send_on(args, mission, robot, &stop, tap, quiet)
    }

    /// Let `d` of simulated time pass with nobody talking to the robot (it drives on what it
    /// was last told).
    pub fn wait(&self, d: Duration) {
        self.clock.sleep(d);
        let now = self.clock.now().as_micros() as khepera_sim::Micros;
        let r = &mut *self.robot.borrow_mut();
        r.fw.advance(now, &mut r.probe);
    }

    /// What the robot did so far.
    pub fn report(&self) -> Report {
        let r = self.robot.borrow();
        Report {
            trace: r.probe.trace.clone(),
            collisions: r.probe.collisions.clone(),
            onboard: r.probe.onboard.clone(),
            stats: r.fw.stats(),
            faults: r.fw.fault_stats(),
            final_pose: r.fw.pose(),
            sim_time_s: r.fw.now_us() as f64 * 1e-6,
        }
    }
}

/// What [`drive_in_process`] measured.
pub struct Run {
    /// The sender's result.
    pub result: Result<SendOutcome, SendError>,
    /// What the robot did.
    pub sim: Report,
}

/// Drive `mission` (compiled from `args`) on a simulated robot at the start of `plan` on `map`,
/// with `faults` and `tap` observing, on simulated time.
pub fn drive_in_process(
    plan: &PlanFile,
    map: &Path,
    args: &SendArgs,
    faults: FaultConfig,
    tap: &mut dyn Observer,
) -> Run {
    let mission = isoc_host::cmd::send::load_mission(args).expect("mission compiles");
    let room = room(plan, map);
    let robot = SimRobot::at_start(&room, plan, faults);
    let result = robot.send(args, &mission, tap, crate::quiet());
    Run { result, sim: robot.report() }
}

/// A robot's port that takes every byte and never answers (a robot switched off, a wrong
/// port): every read finds no data, and the link waits on its clock.
pub struct Silent;

impl Read for Silent {
    fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
        Err(io::Error::new(io::ErrorKind::TimedOut, "no data"))
    }
}

impl Write for Silent {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}
