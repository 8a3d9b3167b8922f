//! The runs of `isoc send --localize` the localisation tests and their matrix share: a plan
//! (130 mm robot, 20 mm margin, 7.65 mm/px), a simulated robot with any odometry errors, an
//! optional box the map lacks and an optional misplacement, driven through the command's own
//! code on the in-process simulator (simulated time) at contact tolerance 0; the outcome with
//! the judge's coverage and the estimate's consistency against the simulator's truth.

#![allow(dead_code)] // each test file uses part of it

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::AtomicBool;

use isoc_e2e::odometry::{BODY_MM, LINK_BAUD, MARGIN_MM};
use isoc_e2e::virtual_robot::{connect, VirtualRobot};
use isoc_host::cmd::send::load_mission;
use isoc_host::cmd::send::localize::LocalizedSetup;
use isoc_host::localisation::mission::{Stop, StopObserver};
use isoc_host::localisation::sensors::IR_DIRECTIONS_DEG;
use isoc_host::maps::Map;
use isoc_host::planfile::PlanFile;
use isoc_host::robot::{Clock, Link, LinkConfig};
use khepera_sim::map::MapImage;
use khepera_sim::{DriveParams, Firmware, FirmwareConfig, Pose};

/// A robot's odometry against the nominal Khepera III: wheel base error (relative), diameter
/// ratio, slip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry {
    /// Relative wheel base error (0.02: 2 % longer).
    pub base: f64,
    /// Right over left wheel diameter.
    pub ratio: f64,
    /// Slip (relative travel error on the ramps, standard deviation).
    pub slip: f64,
}

impl Odometry {
    /// The presets of `khepera_sim::model::OdometryError`.
    pub const TYPICAL: Odometry = Odometry { base: 0.01, ratio: 1.01, slip: 0.01 };
    /// See [`Odometry::TYPICAL`].
    pub const POOR: Odometry = Odometry { base: 0.02, ratio: 1.02, slip: 0.03 };

    /// `base +2 % ratio -0.5 % slip 2 %`.
    pub fn label(&self) -> String {
        format!(
            "base {:+.1} % ratio {:+.1} % slip {:.1} %",
            100.0 * self.base,
            100.0 * (self.ratio - 1.0),
            100.0 * self.slip
        )
    }
}

/// A map for a run: one of `maps/` (by name) or a file written for the test.
pub fn map_file(name: &str, dir: &Path) -> PathBuf {
    if name == "two_rooms" {
        let p = dir.join("two_rooms.pgm");
        write_pgm(&two_rooms(), &p);
        p
    } else if name.starts_with("furn_") {
        isoc_e2e::root().join("maps/generated").join(name)
    } else {
        isoc_e2e::map_path(name)
    }
}

/// Two rooms of 160 × 160 px (1.22 m at 7.65 mm/px) joined by a corridor 40 px (306 mm) wide
/// and 80 px long: the body (130 mm) and its margins (2 × 20 mm) leave 136 mm of play.
pub fn two_rooms() -> Map {
    Map::from_fn(400, 164, |x, y| {
        let room = (2..162).contains(&y) && ((2..162).contains(&x) || (238..398).contains(&x));
        let corridor = (62..102).contains(&y) && (162..238).contains(&x);
        room || corridor
    })
}

fn write_pgm(map: &Map, path: &Path) {
    let (w, h) = (map.width(), map.height());
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.extend(map.free().iter().map(|&f| if f { 255u8 } else { 0 }));
    std::fs::write(path, bytes).expect("the map is written");
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The command's completion line, or its error.
    pub result: Result<String, String>,
    /// Collisions the simulator registered.
    pub collisions: usize,
    /// The judge's executed coverage of the true track, percent.
    pub executed_pct: f64,
    /// The same judge on the plan's own path, percent.
    pub plan_pct: f64,
    /// Stops with readings.
    pub stops: usize,
    /// Stops where the true position lay within 3 times the reported spread of the estimate.
    pub within_3sigma: usize,
    /// Largest distance of the estimate from the truth, mm.
    pub max_error_mm: f64,
    /// The error and spread at the first stop, mm.
    pub first: Option<(f64, f64)>,
}

impl Outcome {
    /// Executed coverage over the plan's own.
    pub fn of_plan(&self) -> f64 {
        self.executed_pct / self.plan_pct.max(1e-9)
    }

    /// A line for the logs.
    pub fn line(&self) -> String {
        format!(
            "{}; {} collisions; coverage {:.2} % (plan {:.2} %, {:.1} % of it); {}/{} stops within 3 sigma; estimate off by at most {:.1} mm",
            match &self.result {
                Ok(_) => "completed".to_string(),
                Err(e) => format!("stopped: {e}"),
            },
            self.collisions,
            self.executed_pct,
            self.plan_pct,
            100.0 * self.of_plan(),
            self.within_3sigma,
            self.stops,
            self.max_error_mm
        )
    }
}

/// A run's setting.
#[derive(Clone, Copy, Debug)]
pub struct Case<'a> {
    /// Map name (see [`map_file`]).
    pub map: &'a str,
    /// The robot's odometry.
    pub odometry: Odometry,
    /// Seed of the slip and the sensor noise.
    pub seed: u64,
    /// A box of this many pixels a side the map lacks, at the middle of the plan's longest leg.
    pub box_px: Option<usize>,
    /// Drive around what blocks a leg (`LocalizedConfig::detour`, off by default).
    pub detour: bool,
    /// The robot put down this far from the plan's start (mm, mm, degrees).
    pub shift: (f64, f64, f64),
    /// Match the user's map only (`LocalizeConfig::match_user_map`, off by default).
    pub match_user_map: bool,
    /// The pixel's variance as a floor (`LocalizeConfig::map_floor`, off by default).
    pub map_floor: bool,
}

impl<'a> Case<'a> {
    /// `map`, `odometry`, `seed`, no box, on the start pose, ways around as by default.
    pub fn new(map: &'a str, odometry: Odometry, seed: u64) -> Self {
        let d = isoc_host::localisation::mission::LocalizedConfig::default();
        Self {
            map,
            odometry,
            seed,
            box_px: None,
            detour: d.detour,
            shift: (0.0, 0.0, 0.0),
            match_user_map: d.localize.match_user_map,
            map_floor: d.localize.map_floor,
        }
    }
}

struct Truth<'r, 'w> {
    robot: &'r Rc<RefCell<VirtualRobot<'w>>>,
    stops: usize,
    within: usize,
    worst: f64,
    first: Option<(f64, f64)>,
    /// The last stops (truth and estimate), printed after a collision or a stop with `ISOC_LOC_DEBUG`.
    recent: std::collections::VecDeque<String>,
    /// The true world (width, height, free, mm a pixel), for the clearance in that report.
    world: Option<(usize, usize, Vec<bool>, f64)>,
}

/// An angle in (-pi, pi].
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// Stops kept for the collision report (`ISOC_LOC_DEBUG=<n>` keeps `n`).
fn recent_stops() -> usize {
    std::env::var("ISOC_LOC_DEBUG").ok().and_then(|v| v.parse().ok()).unwrap_or(12)
}

/// The distance from `(x, y)` to the nearest occupied square of `world` (w × h, `res` mm a
/// pixel) within 40 px, mm (the simulator's exact rule: point to square).
fn clearance_mm(world: &(usize, usize, Vec<bool>, f64), x: f64, y: f64) -> f64 {
    let (w, h, free, res) = world;
    let (cx, cy) = (x / res, y / res);
    let mut best = f64::INFINITY;
    let (c0, r0) = ((cx as i64 - 40).max(0), (cy as i64 - 40).max(0));
    for r in r0..(cy as i64 + 41).min(*h as i64) {
        for c in c0..(cx as i64 + 41).min(*w as i64) {
            if !free[r as usize * w + c as usize] {
                let dx = (c as f64 - cx).max(cx - (c as f64 + 1.0)).max(0.0);
                let dy = (r as f64 - cy).max(cy - (r as f64 + 1.0)).max(0.0);
                best = best.min(dx.hypot(dy) * res);
            }
        }
    }
    best
}

/// The distance along the ray from `(x, y)` at angle `a` to the first occupied pixel of
/// `world`, within `max` mm (marched at a tenth of a pixel: for the trace, not a referee).
fn ray_mm(world: &(usize, usize, Vec<bool>, f64), x: f64, y: f64, a: f64, max: f64) -> Option<f64> {
    let (w, h, free, res) = world;
    let step = res / 10.0;
    let mut t = 0.0;
    while t <= max {
        let (px, py) = ((x + t * a.cos()) / res, (y + t * a.sin()) / res);
        if px < 0.0 || py < 0.0 || px as usize >= *w || py as usize >= *h {
            return Some(t);
        }
        if !free[py as usize * w + px as usize] {
            return Some(t);
        }
        t += step;
    }
    None
}

impl StopObserver for Truth<'_, '_> {
    fn stop(&mut self, s: &Stop) {
        let p = self.robot.borrow().fw.pose();
        let e = s.estimate;
        let err = (p.x_mm - e.pose.x_mm).hypot(p.y_mm - e.pose.y_mm);
        if std::env::var_os("ISOC_LOC_DEBUG").is_some() {
            if self.recent.len() >= recent_stops() {
                self.recent.pop_front();
            }
            let clear = self.world.as_ref().map_or(f64::NAN, |w| clearance_mm(w, p.x_mm, p.y_mm));
            self.recent.push_back(format!(
                "stop {} corner {} after {:?}: clearance {clear:.2} mm, true ({:.1}, {:.1}, {:.1} deg), estimate ({:.1}, {:.1}, {:.1} deg) +-{:.1} mm, off {:.1} mm; ir {:?}",
                self.stops + 1,
                s.corner,
                s.kind,
                p.x_mm,
                p.y_mm,
                p.heading.to_degrees(),
                e.pose.x_mm,
                e.pose.y_mm,
                e.pose.heading_rad.to_degrees(),
                e.spread_mm,
                err,
                s.readings.ir
            ));
        }
        if let Some(path) = std::env::var_os("ISOC_LOC_TRACE") {
            // One line a stop, for reading a run's consistency offline.
            use std::io::Write as _;
            let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path).unwrap();
            let dh = wrap(p.heading - e.pose.heading_rad).to_degrees();
            // After a guard stop: the sensor, its reading, the free travel it gave, the travel
            // left, and what the true world has on that sensor's ray from the true pose (the
            // distance from the rim, and the hit's offset ahead and sideways in the true frame).
            let guard = s.guarded.map_or(String::new(), |(b, left)| {
                let a = p.heading - IR_DIRECTIONS_DEG[b.sensor].to_radians();
                let hit = self.world.as_ref().and_then(|w| ray_mm(w, p.x_mm, p.y_mm, a, 265.0));
                let (ahead, side) = hit.map_or((f64::NAN, f64::NAN), |d| {
                    let (hx, hy) = (d * a.cos(), d * a.sin());
                    let (c, sn) = (p.heading.cos(), p.heading.sin());
                    (hx * c + hy * sn, -hx * sn + hy * c)
                });
                format!(
                    " guard {} {} {:.1} {:.1} {:.1} {:.1} {:.1}",
                    b.sensor,
                    b.reading,
                    b.travel_mm,
                    left,
                    hit.map_or(f64::NAN, |d| d - 65.0),
                    ahead,
                    side
                )
            });
            writeln!(
                f,
                "{} {} {:?} {:.2} {:.2} {:.2} {:.3} {:.3} {:.2} {:.5} {:.1} {:.1} {:.2}{guard}",
                self.stops + 1,
                s.corner,
                s.kind,
                p.x_mm - e.pose.x_mm,
                p.y_mm - e.pose.y_mm,
                e.spread_mm,
                dh,
                e.spread_rad.to_degrees(),
                err,
                e.slip,
                p.x_mm,
                p.y_mm,
                p.heading.to_degrees()
            )
            .unwrap();
        }
        self.stops += 1;
        self.within += usize::from(err <= 3.0 * e.spread_mm);
        self.worst = self.worst.max(err);
        self.first.get_or_insert((err, e.spread_mm));
    }
}

/// Drive `case`.
pub fn run(case: &Case<'_>) -> Outcome {
    let dir = tempfile::tempdir().unwrap();
    let map_path = map_file(case.map, dir.path());
    let plan_path = dir.path().join("plan.json");
    isoc_e2e::plan_with_margin(&map_path, "130mm", MARGIN_MM, 7.65, &plan_path);
    let plan = PlanFile::load(&plan_path).expect("plan loads");
    let res = plan.resolution_mm_per_px;
    let wp: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    let real = isoc_host::maps::load(&map_path).expect("map loads");
    let (w, h) = (real.width(), real.height());
    let mut free = real.free().to_vec();
    if let Some(side) = case.box_px {
        // The middle of the plan's longest leg.
        let len = |s: &[(f64, f64)]| (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1);
        let leg = wp.windows(2).max_by(|a, b| len(a).total_cmp(&len(b))).expect("a leg");
        let mid = (0.5 * (leg[0].0 + leg[1].0) / res, 0.5 * (leg[0].1 + leg[1].1) / res);
        let x0 = (mid.0 - side as f64 / 2.0).round() as usize;
        let y0 = (mid.1 - side as f64 / 2.0).round() as usize;
        for y in y0..(y0 + side).min(h) {
            for x in x0..(x0 + side).min(w) {
                free[y * w + x] = false;
            }
        }
    }
    let world = MapImage::from_free(w, h, &free, res).expect("the world");
    let drive = DriveParams {
        wheel_base_mm: DriveParams::KHEPERA3.wheel_base_mm * (1.0 + case.odometry.base),
        wheel_ratio: case.odometry.ratio,
        slip: case.odometry.slip,
        ..DriveParams::KHEPERA3
    };
    let cfg = FirmwareConfig {
        drive,
        noise_seed: case.seed,
        contact_tolerance_mm: 0.0,
        link_baud: LINK_BAUD,
        ..FirmwareConfig::default()
    };
    let start = Pose::from_degrees(
        plan.start_px[0] * res + case.shift.0,
        plan.start_px[1] * res + case.shift.1,
        plan.start_heading_deg + case.shift.2,
    );
    let fw = Firmware::new(cfg, Some(world.world()), start).expect("the start is free");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let (p, m) = (plan_path.to_str().unwrap(), map_path.to_str().unwrap());
    let args = isoc_e2e::send_args(&[p, "--localize", "--map", m, "--port", "sim"]);
    let mission = load_mission(&args).expect("the plan passes the checks");
    let mut setup = LocalizedSetup::new(&args, &mission).expect("the map loads");
    setup.config_mut().detour = case.detour;
    setup.config_mut().localize.match_user_map = case.match_user_map;
    setup.config_mut().localize.map_floor = case.map_floor;
    let stop = AtomicBool::new(false);
    let mut truth = Truth {
        robot: &robot,
        stops: 0,
        within: 0,
        worst: 0.0,
        first: None,
        recent: Default::default(),
        world: Some((w, h, free.clone(), res)),
    };
    let result = setup
        .send(&mut link, &stop, &mut truth, isoc_e2e::quiet())
        .map(|rep| isoc_host::cmd::send::localize::done_text(&rep))
        .map_err(|e| e.to_string());
    let (stops, within, worst, first) = (truth.stops, truth.within, truth.worst, truth.first);
    let r = robot.borrow();
    // The last stops after a collision or a stop ("localization lost", "no room to turn").
    let failed = !r.probe.collisions.is_empty() || result.is_err();
    if std::env::var_os("ISOC_LOC_DEBUG").is_some() && failed {
        for line in &truth.recent {
            eprintln!("{line}");
        }
        eprintln!("collisions: {:?}", r.probe.collisions);
    }
    let trace: Vec<(f64, f64)> = r.probe.trace.iter().map(|t| (t.x_mm, t.y_mm)).collect();
    if let Some(path) = std::env::var_os("ISOC_LOC_LOST") {
        // The pixels the plan's path covers and the true track does not (x y, pixels), then
        // the true track (t x y), for reading where a run's coverage went.
        use std::io::Write as _;
        let mut f = std::fs::File::create(path).unwrap();
        let by_plan = isoc_e2e::rasterise(&wp, w, h, res, BODY_MM / 2.0);
        let by_track = isoc_e2e::rasterise(&trace, w, h, res, BODY_MM / 2.0);
        for i in 0..w * h {
            if real.free()[i] && by_plan[i] && !by_track[i] {
                writeln!(f, "L {} {}", i % w, i / w).unwrap();
            }
        }
        for t in &r.probe.trace {
            writeln!(f, "T {:.3} {:.1} {:.1} {:.1}", t.t_s, t.x_mm, t.y_mm, t.heading_deg).unwrap();
        }
        for p in &wp {
            writeln!(f, "W {:.1} {:.1}", p.0, p.1).unwrap();
        }
    }
    let plan_start = (plan.start_px[0] * res, plan.start_px[1] * res);
    let judge = |path: &[(f64, f64)]| {
        isoc_e2e::executed_coverage(&real, &real, res, path, plan_start, BODY_MM, MARGIN_MM).0
    };
    Outcome {
        result,
        collisions: r.probe.collisions.len(),
        executed_pct: judge(&trace),
        plan_pct: judge(&wp),
        stops,
        within_3sigma: within,
        max_error_mm: worst,
        first,
    }
}

/// Sets the stop flag (as Ctrl-C does) at stop `at`, and hears the truth as [`Truth`] does.
struct Interrupt<'r, 'w, 's> {
    truth: Truth<'r, 'w>,
    at: Option<usize>,
    flag: &'s AtomicBool,
}

impl StopObserver for Interrupt<'_, '_, '_> {
    fn stop(&mut self, s: &Stop) {
        self.truth.stop(s);
        if self.at == Some(self.truth.stops) {
            self.flag.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
}

/// Drive `case` with `--journal`, Ctrl-C at stop `interrupt_at`, then `--journal --resume` on
/// the same robot where it stopped (not carried back): the first run's error and the whole
/// outcome (both runs' track and stops).
pub fn run_interrupted(case: &Case<'_>, interrupt_at: usize) -> (String, u8, Outcome) {
    let dir = tempfile::tempdir().unwrap();
    let map_path = map_file(case.map, dir.path());
    let plan_path = dir.path().join("plan.json");
    let journal = dir.path().join("journal.txt");
    isoc_e2e::plan_with_margin(&map_path, "130mm", MARGIN_MM, 7.65, &plan_path);
    let plan = PlanFile::load(&plan_path).expect("plan loads");
    let res = plan.resolution_mm_per_px;
    let wp: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    let real = isoc_host::maps::load(&map_path).expect("map loads");
    let world = MapImage::from_free(real.width(), real.height(), real.free(), res).unwrap();
    let drive = DriveParams {
        wheel_base_mm: DriveParams::KHEPERA3.wheel_base_mm * (1.0 + case.odometry.base),
        wheel_ratio: case.odometry.ratio,
        slip: case.odometry.slip,
        ..DriveParams::KHEPERA3
    };
    let cfg = FirmwareConfig {
        drive,
        noise_seed: case.seed,
        contact_tolerance_mm: 0.0,
        link_baud: LINK_BAUD,
        ..FirmwareConfig::default()
    };
    let start =
        Pose::from_degrees(plan.start_px[0] * res, plan.start_px[1] * res, plan.start_heading_deg);
    let fw = Firmware::new(cfg, Some(world.world()), start).expect("the start is free");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let (p, m, j) =
        (plan_path.to_str().unwrap(), map_path.to_str().unwrap(), journal.to_str().unwrap());
    let stop = AtomicBool::new(false);
    let truth = Truth {
        robot: &robot,
        stops: 0,
        within: 0,
        worst: 0.0,
        first: None,
        recent: Default::default(),
        world: None,
    };
    let mut obs = Interrupt { truth, at: Some(interrupt_at), flag: &stop };
    let send = |resume: bool,
                link: &mut Link<_, _>,
                obs: &mut Interrupt<'_, '_, '_>,
                stop: &AtomicBool| {
        let mut argv = vec![p, "--localize", "--map", m, "--port", "sim", "--journal", j];
        if resume {
            argv.push("--resume");
        }
        let args = isoc_e2e::send_args(&argv);
        let mission = load_mission(&args).expect("the plan passes the checks");
        let setup = LocalizedSetup::new(&args, &mission).expect("the map loads");
        setup
            .send_journalled(link, stop, obs, isoc_e2e::quiet(), Some(journal.as_path()), resume)
            .map(|rep| isoc_host::cmd::send::localize::done_text(&rep))
            .map_err(|e| (e.to_string(), e.exit_code()))
    };
    let first = send(false, &mut link, &mut obs, &stop);
    let (text, code) = first.expect_err("interrupted");
    // The robot stands where it was stopped for a while; then the same command with --resume.
    link.clock().sleep(std::time::Duration::from_secs(5));
    stop.store(false, std::sync::atomic::Ordering::SeqCst);
    obs.at = None;
    let result = send(true, &mut link, &mut obs, &stop).map_err(|e| e.0);
    let t = &obs.truth;
    let (stops, within, worst, first) = (t.stops, t.within, t.worst, t.first);
    let r = robot.borrow();
    let trace: Vec<(f64, f64)> = r.probe.trace.iter().map(|t| (t.x_mm, t.y_mm)).collect();
    let s = (start.x_mm, start.y_mm);
    let judge = |path: &[(f64, f64)]| {
        isoc_e2e::executed_coverage(&real, &real, res, path, s, BODY_MM, MARGIN_MM).0
    };
    let outcome = Outcome {
        result,
        collisions: r.probe.collisions.len(),
        executed_pct: judge(&trace),
        plan_pct: judge(&wp),
        stops,
        within_3sigma: within,
        max_error_mm: worst,
        first,
    };
    (text, code, outcome)
}
