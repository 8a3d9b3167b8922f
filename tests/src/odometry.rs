//! Missions on a robot whose odometry lies: the plan driven open loop, open loop with the
//! wheel base and ratio `isoc calibrate` measured, and with `isoc send --localize`'s closed
//! loop, on the in-process simulator ([`crate::virtual_robot`]) with an odometry-error preset.
//! Shared by `tests/tests/localize.rs` and the `odometry_report` example.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use isoc_host::cmd::calibrate::{drive_runs, CalibrateError, Operator};
use isoc_host::cmd::send::load_mission;
use isoc_host::cmd::send::localize::LocalizedSetup;
use isoc_host::localisation::mission::{LocalizedReport, StopObserver};
use isoc_host::maps::Map;
use isoc_host::planfile::PlanFile;
use isoc_host::robot::umbmark::{calibrate, Direction, Offset};
use isoc_host::robot::{run_mission, Clock, Link, LinkConfig, MissionConfig};
use khepera_protocol::motion::{Compiler, DriveConfig};
use khepera_sim::map::MapImage;
use khepera_sim::model::OdometryError;
use khepera_sim::{DriveParams, Firmware, FirmwareConfig, Pose};

use crate::executed_coverage;
use crate::virtual_robot::{connect, VirtualRobot};

/// The robot's body, mm.
pub const BODY_MM: f64 = 130.0;
/// The margin the plans keep (`isoc plan --margin 20mm`), mm.
pub const MARGIN_MM: f64 = 20.0;
/// The link modelled at the robot's 115 200 baud.
pub const LINK_BAUD: u32 = 115_200;

/// How the mission is driven.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// The compiled plan, dead reckoning with the nominal geometry.
    OpenLoop,
    /// The compiled plan with a measured wheel base and ratio.
    Calibrated {
        /// mm.
        wheel_base_mm: f64,
        /// Right / left.
        wheel_ratio: f64,
    },
    /// `isoc send --localize` (nominal geometry at the start; the filter learns it).
    Localize,
}

impl Mode {
    /// A short name.
    pub fn label(&self) -> &'static str {
        match self {
            Mode::OpenLoop => "open loop",
            Mode::Calibrated { .. } => "calibrated",
            Mode::Localize => "--localize",
        }
    }
}

/// What a mission did on the simulator.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `None` when the mission completed, else why it stopped.
    pub failure: Option<String>,
    /// Collisions the simulator registered (at contact tolerance 0).
    pub collisions: usize,
    /// Executed coverage of the true body, percent of the coverable area (with the margin).
    pub coverage_pct: f64,
    /// Distance of the robot's true final position from the plan's last waypoint, mm.
    pub end_error_mm: f64,
    /// Simulated mission time, s.
    pub time_s: f64,
    /// Moves driven (localized: including the pieces and the re-aims).
    pub moves: usize,
    /// The localized run's report.
    pub localized: Option<LocalizedReport>,
    /// Largest distance between the filter's estimate and the truth at a stop, mm.
    pub max_estimate_error_mm: f64,
    /// Largest distance of the executed track from the planned path, mm.
    pub max_deviation_mm: f64,
}

/// The simulated robot: nominal Khepera III with the preset's errors, slip and sensor noise
/// seeded by `seed`, the link at 115 200 baud, contact tolerance 0.
pub fn robot_config(errors: OdometryError, seed: u64) -> FirmwareConfig {
    FirmwareConfig {
        drive: errors.apply(DriveParams::KHEPERA3),
        noise_seed: seed,
        contact_tolerance_mm: 0.0,
        link_baud: LINK_BAUD,
        ..FirmwareConfig::default()
    }
}

/// Compares the filter's estimate with the simulator's truth at every stop.
struct Truth<'r, 'w> {
    robot: &'r std::rc::Rc<std::cell::RefCell<VirtualRobot<'w>>>,
    worst: f64,
}

impl StopObserver for Truth<'_, '_> {
    fn stop(&mut self, s: &isoc_host::localisation::mission::Stop) {
        let p = self.robot.borrow().fw.pose();
        let e = s.estimate.pose;
        let err = (p.x_mm - e.x_mm).hypot(p.y_mm - e.y_mm);
        self.worst = self.worst.max(err);
    }
}

/// Drive the plan at `plan_path` on the map `map_path` in `mode`: open loop and calibrated as
/// `isoc send` compiles and drives them, `--localize` through `isoc send --localize`'s own code
/// (its arguments parsed, the plan loaded, checked against the map and driven), on the
/// in-process robot.
pub fn drive(
    plan_path: &Path,
    map_path: &Path,
    mode: Mode,
    errors: OdometryError,
    seed: u64,
) -> Outcome {
    drive_with(plan_path, map_path, mode, errors, seed, &[])
}

/// [`drive`], with more `isoc send --localize` arguments (`--slip`).
pub fn drive_with(
    plan_path: &Path,
    map_path: &Path,
    mode: Mode,
    errors: OdometryError,
    seed: u64,
    localize_args: &[&str],
) -> Outcome {
    let plan = PlanFile::load(plan_path).expect("plan loads");
    let res = plan.resolution_mm_per_px;
    let image = MapImage::load(map_path, res).expect("map loads in the simulator");
    let start =
        Pose::from_degrees(plan.start_px[0] * res, plan.start_px[1] * res, plan.start_heading_deg);
    let fw = Firmware::new(robot_config(errors, seed), Some(image.world()), start)
        .expect("start is free");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let wp: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    let stop = AtomicBool::new(false);
    let nominal = DriveConfig::default();
    let mut localized = None;
    let mut worst = 0.0;
    let (failure, moves) = match mode {
        Mode::OpenLoop | Mode::Calibrated { .. } => {
            let mut drive = nominal;
            if let Mode::Calibrated { wheel_base_mm, wheel_ratio } = mode {
                drive.wheel_base_mm = wheel_base_mm;
                drive.wheel_ratio = wheel_ratio;
            }
            let moves: Vec<_> =
                Compiler::new(&wp, Some(plan.start_heading_deg.to_radians()), &drive).collect();
            let cfg = MissionConfig { drive, ..MissionConfig::default() };
            let r = run_mission(&mut link, &moves, &cfg, None, &stop, &mut ());
            (r.err().map(|e| e.to_string()), moves.len())
        }
        Mode::Localize => {
            let plan_arg = plan_path.to_str().expect("a UTF-8 path");
            let map_arg = map_path.to_str().expect("a UTF-8 path");
            let mut argv = vec![plan_arg, "--localize", "--map", map_arg, "--port", "sim"];
            argv.extend_from_slice(localize_args);
            let args = crate::send_args(&argv);
            let mission = load_mission(&args).expect("the plan passes the checks");
            let setup = LocalizedSetup::new(&args, &mission).expect("the map loads");
            let mut truth = Truth { robot: &robot, worst: 0.0 };
            let r = setup.send(&mut link, &stop, &mut truth, crate::quiet());
            worst = truth.worst;
            match r {
                Ok(rep) => {
                    localized = Some(rep);
                    (None, rep.moves)
                }
                Err(e) => (Some(e.to_string()), 0),
            }
        }
    };
    let r = robot.borrow();
    let trace: Vec<(f64, f64)> = r.probe.trace.iter().map(|t| (t.x_mm, t.y_mm)).collect();
    let real = isoc_host::maps::load(map_path).expect("map loads");
    let (coverage_pct, _, _) =
        executed_coverage(&real, &real, res, &trace, (start.x_mm, start.y_mm), BODY_MM, MARGIN_MM);
    let last = wp.last().copied().unwrap_or_default();
    let fin = r.fw.pose();
    Outcome {
        failure,
        collisions: r.probe.collisions.len(),
        coverage_pct,
        end_error_mm: (fin.x_mm - last.0).hypot(fin.y_mm - last.1),
        time_s: r.fw.now_us() as f64 * 1e-6,
        moves,
        localized,
        max_estimate_error_mm: worst,
        max_deviation_mm: crate::max_deviation_mm(&r.probe.trace, &wp),
    }
}

/// A 3 m x 3 m room at 5 mm/px for the UMBmark squares.
fn calibration_room() -> MapImage {
    let n = 600;
    let mut g = vec![255u8; n * n];
    for y in 0..n {
        for x in 0..n {
            if x < 10 || y < 10 || x >= n - 10 || y >= n - 10 {
                g[y * n + x] = 0;
            }
        }
    }
    MapImage::from_grey(n, n, &g, 5.0).expect("room")
}

/// Puts the robot back on the start mark; the offsets come from its ultrasound.
struct Mark<'r, 'w> {
    robot: &'r std::rc::Rc<std::cell::RefCell<VirtualRobot<'w>>>,
    start: Pose,
}

impl Operator for Mark<'_, '_> {
    fn measures_offsets(&self) -> bool {
        false
    }
    fn before_run(&mut self, _: Direction, _: u32) -> Result<(), CalibrateError> {
        self.robot.borrow_mut().fw.place(self.start).expect("the mark is free");
        Ok(())
    }
    fn after_run(&mut self, _: Direction, _: u32) -> Result<Option<Offset>, CalibrateError> {
        Ok(None)
    }
}

/// `isoc calibrate --measure sensors` (500 mm squares, `runs` each way) on the robot of
/// `errors` and `seed` in a 3 m room: the measured (wheel base, ratio).
pub fn calibrate_robot(errors: OdometryError, seed: u64, runs: u32) -> (f64, f64) {
    let room = calibration_room();
    let start = Pose { x_mm: 1500.0, y_mm: 1500.0, heading: 0.0 };
    let fw = Firmware::new(robot_config(errors, seed), Some(room.world()), start).expect("free");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let nominal = DriveConfig::default();
    let mut mark = Mark { robot: &robot, start };
    let runs = drive_runs(&mut link, &nominal, 500.0, runs, &mut mark).expect("squares driven");
    let c = calibrate(&runs, &nominal).expect("offsets evaluated");
    (c.wheel_base_mm, c.wheel_ratio)
}

/// `isoc plan maps/<map_name> --robot-width 130mm --margin 20mm --resolution 7.65 -o
/// <dir>/plan-<map_name>.json`: the plan's path.
pub fn plan_with_margin(map_name: &str, dir: &Path) -> PathBuf {
    let map = crate::map_path(map_name);
    let out = dir.join(format!("plan-{map_name}.json"));
    crate::plan_with_margin(&map, "130mm", MARGIN_MM, 7.65, &out);
    out
}

/// The real map of `maps/`, for the checker.
pub fn real_map(map_name: &str) -> Map {
    isoc_host::maps::load(&crate::map_path(map_name)).expect("map loads")
}

/// What `isoc send --localize` did on a robot put down away from the plan's start.
#[derive(Debug)]
pub struct Misplaced {
    /// The command's error, if it stopped.
    pub error: Option<isoc_host::cmd::send::SendError>,
    /// The robot still drives after the command returned.
    pub moving: bool,
    /// Collisions the simulator registered.
    pub collisions: usize,
    /// Stops with sensor readings before the mission ended (the first before any move).
    pub stops: usize,
}

/// `isoc send --localize` with the plan at `plan_path` on `map_path`, the robot (typical
/// odometry errors, `seed`) standing `shift` away from the plan's start (mm, mm, degrees).
pub fn localize_misplaced(
    plan_path: &Path,
    map_path: &Path,
    shift: (f64, f64, f64),
    seed: u64,
) -> Misplaced {
    localize_run(plan_path, map_path, shift, seed, None)
}

/// [`localize_misplaced`], with Ctrl-C (the stop flag) pressed at stop `interrupt_at`.
pub fn localize_run(
    plan_path: &Path,
    map_path: &Path,
    shift: (f64, f64, f64),
    seed: u64,
    interrupt_at: Option<usize>,
) -> Misplaced {
    let plan = PlanFile::load(plan_path).expect("plan loads");
    let res = plan.resolution_mm_per_px;
    let image = MapImage::load(map_path, res).expect("map loads in the simulator");
    let start = Pose::from_degrees(
        plan.start_px[0] * res + shift.0,
        plan.start_px[1] * res + shift.1,
        plan.start_heading_deg + shift.2,
    );
    let fw = Firmware::new(robot_config(OdometryError::Typical, seed), Some(image.world()), start)
        .expect("the shifted start is free");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let plan_arg = plan_path.to_str().expect("a UTF-8 path");
    let map_arg = map_path.to_str().expect("a UTF-8 path");
    let args = crate::send_args(&[plan_arg, "--localize", "--map", map_arg, "--port", "sim"]);
    let mission = load_mission(&args).expect("the plan passes the checks");
    let setup = LocalizedSetup::new(&args, &mission).expect("the map loads");
    let stop = AtomicBool::new(false);
    let mut count = CountStops { stops: 0, interrupt_at, stop: &stop };
    let r = setup.send(&mut link, &stop, &mut count, crate::quiet());
    // Let the simulated time run on: a robot that was not stopped would drive on.
    link.clock().sleep(std::time::Duration::from_secs(2));
    let _ = link.read_counters();
    let r2 = robot.borrow();
    Misplaced {
        error: r.err(),
        moving: r2.fw.robot().is_moving(),
        collisions: r2.probe.collisions.len(),
        stops: count.stops,
    }
}

/// Counts the stops; sets `stop` (as Ctrl-C does) at stop `interrupt_at`.
struct CountStops<'s> {
    stops: usize,
    interrupt_at: Option<usize>,
    stop: &'s AtomicBool,
}

impl StopObserver for CountStops<'_> {
    fn stop(&mut self, _: &isoc_host::localisation::mission::Stop) {
        self.stops += 1;
        if self.interrupt_at == Some(self.stops) {
            self.stop.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
}
