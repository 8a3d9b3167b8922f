//! End-to-end test support: plan a map with `isoc-host`, run `khepera-sim` on one side of a pty
//! pair, drive the mission with `isoc send`'s code over the other side, and measure the
//! executed track against the plan.

pub mod odometry;
pub mod virtual_robot;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use clap::Parser;
use isoc_host::cmd::plan::{execute, PlanArgs};
use isoc_host::cmd::send::SendArgs;
use isoc_host::planio::PlanFile;
use khepera_sim::map::MapImage;
use khepera_sim::{FaultConfig, FirmwareConfig, SimConfig, SimError, SimReport, TracePoint};
use serialport::{SerialPort, TTYPort};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A map of the repository's `maps/` folder.
pub fn map_path(name: &str) -> PathBuf {
    root().join("maps").join(name)
}

#[derive(Parser)]
struct PlanCli {
    #[command(flatten)]
    args: PlanArgs,
}

#[derive(Parser)]
struct SendCli {
    #[command(flatten)]
    args: SendArgs,
}

/// `isoc plan <map> -w <width> --resolution <res> -o <out>`, through the library.
pub fn plan(map: &Path, width: &str, resolution: f64, out: &Path) -> PlanFile {
    let res = resolution.to_string();
    let argv = [
        "plan",
        map.to_str().unwrap(),
        "-w",
        width,
        "--resolution",
        &res,
        "-o",
        out.to_str().unwrap(),
    ];
    let cli = PlanCli::parse_from(argv);
    execute(&cli.args).expect("planning failed").plan
}

/// `isoc send` arguments as on the command line (without the program name).
pub fn send_args(args: &[&str]) -> SendArgs {
    SendCli::parse_from(std::iter::once("send").chain(args.iter().copied())).args
}

/// A simulated robot served on a pty master in a thread.
pub struct Sim {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<SimReport, SimError>>>,
    /// The slave side: the robot's "serial port". Kept open for the whole run.
    pub slave: TTYPort,
    /// Its path (for a child process).
    pub path: String,
}

/// Simulator settings for a plan.
///
/// The contact tolerance is what the plan itself needs ([`plan_max_overlap_mm`], plus 0.5 mm):
/// the planner clears walls at pixel resolution, so its path may cut into a wall pixel's corner
/// by up to about half a pixel with the exact body disc. These tests judge the sender, so a
/// collision means the robot left the planned path.
///
/// `extra_mm` is added to it: a robot reset in the middle of a move loses up to half a pulse per
/// wheel (the counters are whole pulses, the wheels are not), which turns the rest of the track
/// by up to `1 pulse / wheel base` (0.03 deg), i.e. about 1.6 mm at 3 m.
pub fn sim_config(
    plan: &PlanFile,
    map: &Path,
    faults: FaultConfig,
    speedup: f64,
    extra_mm: f64,
) -> SimConfig {
    let res = plan.resolution_mm_per_px;
    let tolerance = plan_max_overlap_mm(plan, map) + 0.5 + extra_mm;
    let image = MapImage::load(map, res).expect("map loads in the simulator");
    SimConfig {
        firmware: FirmwareConfig {
            faults,
            contact_tolerance_mm: tolerance,
            ..FirmwareConfig::default()
        },
        map: Some(Arc::new(image)),
        start: SimConfig::start_px(plan.start_px[0], plan.start_px[1], plan.start_heading_deg, res),
        speedup,
        trace_csv: None,
        log: !quiet(),
        onboard: true,
    }
}

/// Set close-on-exec on a pty fd.
pub fn cloexec(port: &TTYPort) {
    use std::os::fd::AsRawFd;
    // SAFETY: fcntl on a file descriptor we own; F_SETFD takes an int flag.
    let r = unsafe { libc::fcntl(port.as_raw_fd(), libc::F_SETFD, libc::FD_CLOEXEC) };
    assert_eq!(r, 0, "fcntl(FD_CLOEXEC)");
}

impl Sim {
    /// Start serving `cfg` on a new pty pair.
    pub fn start(cfg: SimConfig) -> Sim {
        let (master, mut slave) = TTYPort::pair().expect("pty pair");
        // `pair()` opens both sides without close-on-exec: a sender started as a child process
        // would inherit the master and keep the pty alive after the simulator is gone.
        cloexec(&master);
        cloexec(&slave);
        slave.set_timeout(Duration::from_millis(5)).unwrap();
        let path = slave.name().expect("pty slave path");
        let stop = Arc::new(AtomicBool::new(false));
        let handle = std::thread::spawn({
            let stop = stop.clone();
            move || khepera_sim::serve(master, cfg, stop)
        });
        Sim { stop, handle: Some(handle), slave, path }
    }

    /// Stop the simulator and return its report.
    pub fn finish(mut self) -> SimReport {
        // Let the last replies leave before stopping.
        std::thread::sleep(Duration::from_millis(20));
        self.stop.store(true, Ordering::Relaxed);
        self.handle.take().unwrap().join().expect("simulator thread").expect("simulator run")
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn dist_point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t =
        if l2 == 0.0 { 0.0 } else { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0) };
    let (cx, cy) = (a.0 + t * dx, a.1 + t * dy);
    ((p.0 - cx).powi(2) + (p.1 - cy).powi(2)).sqrt()
}

/// The largest distance of a trace point to the planned polyline, mm (brute force over a
/// bucket grid).
pub fn max_deviation_mm(trace: &[TracePoint], plan_mm: &[(f64, f64)]) -> f64 {
    const CELL: f64 = 100.0;
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (i, w) in plan_mm.windows(2).enumerate() {
        let (x0, x1) = (w[0].0.min(w[1].0), w[0].0.max(w[1].0));
        let (y0, y1) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
        for gx in (x0 / CELL).floor() as i64 - 1..=(x1 / CELL).floor() as i64 + 1 {
            for gy in (y0 / CELL).floor() as i64 - 1..=(y1 / CELL).floor() as i64 + 1 {
                grid.entry((gx, gy)).or_default().push(i);
            }
        }
    }
    let brute = |q: (f64, f64)| {
        plan_mm.windows(2).map(|w| dist_point_segment(q, w[0], w[1])).fold(f64::INFINITY, f64::min)
    };
    let mut worst: f64 = 0.0;
    for p in trace {
        let q = (p.x_mm, p.y_mm);
        let key = ((q.0 / CELL).floor() as i64, (q.1 / CELL).floor() as i64);
        // Every segment within CELL of q is in q's bucket.
        let near = grid.get(&key).map_or(f64::INFINITY, |segs| {
            segs.iter()
                .map(|&i| dist_point_segment(q, plan_mm[i], plan_mm[i + 1]))
                .fold(f64::INFINITY, f64::min)
        });
        let d = if near <= CELL { near } else { brute(q) };
        worst = worst.max(d);
    }
    worst
}

/// Pixels (of a `w` × `h` map at `mm_per_px`) whose centre lies within `radius_mm` of the
/// polyline `pts_mm`.
pub fn rasterise(
    pts_mm: &[(f64, f64)],
    w: usize,
    h: usize,
    mm_per_px: f64,
    radius_mm: f64,
) -> Vec<bool> {
    let mut mask = vec![false; w * h];
    let r = radius_mm / mm_per_px;
    let px: Vec<(f64, f64)> = pts_mm.iter().map(|p| (p.0 / mm_per_px, p.1 / mm_per_px)).collect();
    let segs: Vec<((f64, f64), (f64, f64))> = if px.len() == 1 {
        vec![(px[0], px[0])]
    } else {
        px.windows(2).map(|s| (s[0], s[1])).collect()
    };
    for (a, b) in segs {
        let x0 = ((a.0.min(b.0) - r).floor() as i64).max(0);
        let x1 = ((a.0.max(b.0) + r).ceil() as i64).min(w as i64 - 1);
        let y0 = ((a.1.min(b.1) - r).floor() as i64).max(0);
        let y1 = ((a.1.max(b.1) + r).ceil() as i64).min(h as i64 - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = (x as f64 + 0.5, y as f64 + 0.5);
                if dist_point_segment(c, a, b) <= r {
                    mask[y as usize * w + x as usize] = true;
                }
            }
        }
    }
    mask
}

/// Share of the pixels the plan covers that the trace covers too (both with a disc of
/// `radius_mm`), and the two pixel counts.
pub fn coverage_ratio(
    trace: &[TracePoint],
    plan: &PlanFile,
    radius_mm: f64,
) -> (f64, usize, usize) {
    let (w, h) = (plan.map.width as usize, plan.map.height as usize);
    let res = plan.resolution_mm_per_px;
    let plan_mm: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    let trace_mm: Vec<(f64, f64)> = trace.iter().map(|p| (p.x_mm, p.y_mm)).collect();
    let want = rasterise(&plan_mm, w, h, res, radius_mm);
    let got = rasterise(&trace_mm, w, h, res, radius_mm);
    let planned = want.iter().filter(|&&b| b).count();
    let both = want.iter().zip(&got).filter(|(a, b)| **a && **b).count();
    (both as f64 / planned.max(1) as f64, both, planned)
}

/// The planned polyline in mm.
pub fn plan_mm(plan: &PlanFile) -> Vec<(f64, f64)> {
    plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect()
}

/// What [`drive_on_sim`] measured.
pub struct Run {
    /// The sender's result.
    pub result: Result<isoc_host::cmd::send::SendOutcome, isoc_host::cmd::send::SendError>,
    /// The simulator's report.
    pub sim: SimReport,
    /// Wall time of the send, s.
    pub wall_s: f64,
}

/// Drive `mission` (compiled from `args`) on a simulator for `plan`, with `hooks`.
pub fn drive_on_sim(
    plan: &PlanFile,
    map: &Path,
    args: &SendArgs,
    faults: FaultConfig,
    speedup: f64,
    hooks: isoc_host::robot::TestHooks,
) -> Run {
    let mission = isoc_host::cmd::send::load_mission(args).expect("mission compiles");
    let extra = if faults.reset_after.is_some() { 2.0 } else { 0.0 };
    let mut sim = Sim::start(sim_config(plan, map, faults, speedup, extra));
    let stop = AtomicBool::new(false);
    let path = sim.path.clone();
    let t0 = std::time::Instant::now();
    let result = isoc_host::cmd::send::send_over(
        args,
        &mission,
        &mut sim.slave,
        &path,
        &stop,
        hooks,
        quiet(),
    );
    let wall_s = t0.elapsed().as_secs_f64();
    let sim = sim.finish();
    Run { result, sim, wall_s }
}

/// How deep the exact 130 mm body disc cuts into obstacle pixels anywhere along the planned
/// polyline (sampled every 2 mm), mm; 0 when the plan keeps clear. The simulator counts a
/// collision when this exceeds its contact tolerance.
pub fn plan_max_overlap_mm(plan: &PlanFile, map: &Path) -> f64 {
    let image = MapImage::load(map, plan.resolution_mm_per_px).expect("map loads");
    let world = image.world();
    let pts = plan_mm(plan);
    let mut worst: f64 = 0.0;
    for w in pts.windows(2) {
        let len = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
        let n = (len / 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1));
            if !world.disc_collides(x, y, 65.0) {
                continue;
            }
            let (mut lo, mut hi) = (0.0, 65.0);
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                if world.disc_collides(x, y, mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            worst = worst.max(65.0 - lo);
        }
    }
    worst
}

/// Progress and events of the sender are shown when `ISOC_E2E_VERBOSE` is set.
pub fn quiet() -> bool {
    std::env::var_os("ISOC_E2E_VERBOSE").is_none()
}

/// Write `map` with every pixel whose square lies within `margin_mm` of an obstacle square (or
/// of the map's border) turned into an obstacle, as a PNG at `out`.
///
/// Planning a `w`-wide robot on this map keeps its centre at least `w/2 + margin_mm` from every
/// real obstacle square (a point `D` from an obstacle square has, `margin_mm` towards it, a
/// point in a pixel within `margin_mm` of that square, which is an obstacle here), and keeps the
/// lanes `w` apart: the emulation of `isoc plan --margin` until that option exists (a plan for a
/// robot `w + 2 margin` wide has the clearance too, but its lanes `w + 2 margin` apart leave
/// stripes the `w`-wide body never covers).
pub fn write_dilated_map(map: &Path, margin_mm: f64, mm_per_px: f64, out: &Path) {
    let m = isoc_host::mapio::load(map).expect("map loads");
    let (w, h) = (m.width() as i64, m.height() as i64);
    let r = margin_mm / mm_per_px;
    let reach = r.ceil() as i64 + 1;
    // Offsets (dx, dy) between pixel squares no more than r apart: hypot(max(0,|dx|-1), ..) <= r.
    let offsets: Vec<(i64, i64)> = (-reach..=reach)
        .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| {
            let a = (dx.abs() - 1).max(0) as f64;
            let b = (dy.abs() - 1).max(0) as f64;
            a.hypot(b) <= r
        })
        .collect();
    let mut img = image::GrayImage::new(w as u32, h as u32);
    for y in 0..h {
        for x in 0..w {
            let blocked = offsets.iter().any(|&(dx, dy)| !m.is_free(x + dx, y + dy));
            img.put_pixel(x as u32, y as u32, image::Luma([if blocked { 0 } else { 255 }]));
        }
    }
    img.save(out).expect("write the dilated map");
}

/// Executed coverage: the share of the *coverable* pixels of `map` that the body (diameter
/// `body_mm`) covers along `trace`. Coverable: free pixels whose centre lies within `body/2` of
/// the centre of a pixel where the robot may stand with `margin_mm` to spare (centre clearance
/// at least `body/2 + margin` to every obstacle square), in the start's 8-connected region.
/// Returns `(percent, covered coverable pixels, coverable pixels)`.
///
/// `room` is where the robot may stand: the real map with `margin_mm` (exact), or, for a plan
/// made on the map of [`write_dilated_map`], that map with margin 0 (the area such a plan can
/// reach and cover).
pub fn executed_coverage(
    map: &isoc_host::mapio::Map,
    room: &isoc_host::mapio::Map,
    mm_per_px: f64,
    trace_mm: &[(f64, f64)],
    start_mm: (f64, f64),
    body_mm: f64,
    margin_mm: f64,
) -> (f64, usize, usize) {
    let (w, h) = (map.width(), map.height());
    let r = body_mm / 2.0 / mm_per_px;
    let need = r + margin_mm / mm_per_px;
    let clearance = isoc_host::check::centre_clearance(room, need + 2.0);
    let cspace: Vec<bool> = (0..w * h).map(|i| room.free()[i] && clearance[i] >= need).collect();
    // The start's region (or the c-space pixel nearest the start).
    let (sx, sy) = ((start_mm.0 / mm_per_px) as i64, (start_mm.1 / mm_per_px) as i64);
    let seed = (0..w * h)
        .filter(|&i| cspace[i])
        .min_by_key(|&i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            (x - sx).pow(2) + (y - sy).pow(2)
        })
        .expect("some c-space");
    let mut region = vec![false; w * h];
    let mut stack = vec![seed];
    region[seed] = true;
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if cspace[j] && !region[j] {
                    region[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    let centres: Vec<(f64, f64)> = (0..w * h)
        .filter(|&i| region[i])
        .map(|i| (((i % w) as f64 + 0.5) * mm_per_px, ((i / w) as f64 + 0.5) * mm_per_px))
        .collect();
    // A disc of radius r around each region pixel centre (as points: one-point polylines).
    let mut coverable = vec![false; w * h];
    let reach = r.ceil() as i64 + 1;
    for &(cx, cy) in &centres {
        let (px, py) = (cx / mm_per_px, cy / mm_per_px);
        for y in (py as i64 - reach).max(0)..=(py as i64 + reach).min(h as i64 - 1) {
            for x in (px as i64 - reach).max(0)..=(px as i64 + reach).min(w as i64 - 1) {
                let d = ((x as f64 + 0.5 - px).powi(2) + (y as f64 + 0.5 - py).powi(2)).sqrt();
                if d <= r {
                    coverable[y as usize * w + x as usize] = true;
                }
            }
        }
    }
    let covered = rasterise(trace_mm, w, h, mm_per_px, body_mm / 2.0);
    let free = map.free();
    let coverable_n = (0..w * h).filter(|&i| coverable[i] && free[i]).count();
    let both = (0..w * h).filter(|&i| coverable[i] && free[i] && covered[i]).count();
    (100.0 * both as f64 / coverable_n.max(1) as f64, both, coverable_n)
}
