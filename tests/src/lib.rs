//! End-to-end test support: plan a map with `isoc-host`, run `khepera-sim` on one side of a pty
//! pair, drive the mission with `isoc send`'s code over the other side, and measure the
//! executed track against the plan; or the same in process on simulated time ([`simulated`]).

// One `unsafe` block, allowed where it is: `cloexec`'s fcntl (serialport has no close-on-exec).
#![deny(unsafe_code)]

pub mod odometry;
pub mod simulated;
pub mod virtual_robot;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use clap::Parser;
use isoc_host::cmd::plan::{execute, PlanArgs};
use isoc_host::cmd::send::SendArgs;
use isoc_host::planfile::PlanFile;
use isoc_host::robot::{Flow, Observer};
use khepera_protocol::motion::Move;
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

/// The safety margin of every mission planned here: the low end of the 10-20 mm a user sets
/// for a real robot. It is what the track may stray from the plan before the body touches a
/// wall: the motion compiler's pulse rounding (up to about 1.5 mm mid-mission) and the travel a
/// reset loses (up to half a pulse per wheel, a turn of the rest of the track by up to one pulse
/// over the wheel base, about 1.6 mm at 3 m) fit in it.
pub const MISSION_MARGIN_MM: f64 = 10.0;

/// `isoc plan <map> -w <width> --margin 10mm --resolution <res> -o <out>`, through the library.
pub fn plan(map: &Path, width: &str, resolution: f64, out: &Path) -> PlanFile {
    plan_with_margin(map, width, MISSION_MARGIN_MM, resolution, out)
}

/// `isoc plan <map> -w <width> --margin <margin_mm>mm --resolution <res> -o <out>`, through the
/// library.
pub fn plan_with_margin(
    map: &Path,
    width: &str,
    margin_mm: f64,
    resolution: f64,
    out: &Path,
) -> PlanFile {
    plan_with(map, width, margin_mm, resolution, &[], out)
}

/// [`plan_with_margin`] with `extra` arguments (`["--approach", "exhaustive"]`, say).
pub fn plan_with(
    map: &Path,
    width: &str,
    margin_mm: f64,
    resolution: f64,
    extra: &[&str],
    out: &Path,
) -> PlanFile {
    let res = resolution.to_string();
    let margin = format!("{margin_mm}mm");
    let mut argv = vec![
        "plan",
        map.to_str().unwrap(),
        "-w",
        width,
        "--margin",
        &margin,
        "--resolution",
        &res,
        "-o",
        out.to_str().unwrap(),
    ];
    argv.extend_from_slice(extra);
    let cli = PlanCli::parse_from(argv);
    execute(&cli.args).expect("planning failed").plan
}

/// `true` when the slow job asks for every seed of a matrix (`ISOC_FULL=1`, scripts/slow.sh);
/// CI keeps one case of each.
pub fn full() -> bool {
    std::env::var_os("ISOC_FULL").is_some_and(|v| v == "1")
}

/// `all` under [`full`], else its first `ci` entries.
pub fn seeds<T: Copy>(all: &[T], ci: usize) -> Vec<T> {
    if full() {
        all.to_vec()
    } else {
        all[..ci.min(all.len())].to_vec()
    }
}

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

/// Simulator settings for a plan: the simulator is the referee, with contact tolerance 0 (any
/// overlap of the exact 130 mm body disc with an obstacle pixel is a collision).
pub fn sim_config(plan: &PlanFile, map: &Path, faults: FaultConfig, speedup: f64) -> SimConfig {
    let res = plan.resolution_mm_per_px;
    SimConfig {
        firmware: FirmwareConfig { faults, contact_tolerance_mm: 0.0, ..FirmwareConfig::default() },
        map: Some(Arc::new(sim_world(map, res))),
        start: SimConfig::start_px(plan.start_px[0], plan.start_px[1], plan.start_heading_deg, res),
        speedup,
        trace_csv: None,
        log: !quiet(),
        onboard: true,
    }
}

/// The simulator's world for `map`, read as `isoc` reads it (as the `khepera-sim` binary does).
pub fn sim_world(map: &Path, mm_per_px: f64) -> MapImage {
    let m = isoc_host::maps::load(map).expect("map loads");
    MapImage::from_free(m.width(), m.height(), m.free(), mm_per_px).expect("map fits the simulator")
}

/// Set close-on-exec on a pty fd.
#[allow(unsafe_code)] // libc::fcntl, the only way to set FD_CLOEXEC without another crate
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

/// Leaves the mission right after `moves` moves are confirmed in total, without stopping the
/// robot, as a killed sender would; with `send_next`, after sending the next move's command (the
/// robot drives it on its own).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AbandonAfter {
    /// Moves confirmed in total when the sender "dies" (`None`: never).
    pub moves: Option<usize>,
    /// Send the next move's command first.
    pub send_next: bool,
}

impl Observer for AbandonAfter {
    fn confirmed(&mut self, index: usize, _mv: &Move) -> Result<Flow, String> {
        Ok(if self.moves == Some(index + 1) {
            Flow::Abandon { send_next: self.send_next }
        } else {
            Flow::Continue
        })
    }
}

/// Progress and events of the sender are shown when `ISOC_E2E_VERBOSE` is set.
pub fn quiet() -> bool {
    std::env::var_os("ISOC_E2E_VERBOSE").is_none()
}

/// Executed coverage: the share of the *coverable* pixels of `map` that the body (diameter
/// `body_mm`) covers along `trace`. Coverable: free pixels whose centre lies within `body/2` of
/// the centre of a pixel where the robot may stand with `margin_mm` to spare (centre clearance
/// at least `body/2 + margin` to every obstacle square), in the start's 8-connected region.
/// Returns `(percent, covered coverable pixels, coverable pixels)`.
///
/// `room` is where the robot may stand: the real map with `margin_mm` (exact), or a map with
/// the margin drawn in and margin 0.
pub fn executed_coverage(
    map: &isoc_host::maps::Map,
    room: &isoc_host::maps::Map,
    mm_per_px: f64,
    trace_mm: &[(f64, f64)],
    start_mm: (f64, f64),
    body_mm: f64,
    margin_mm: f64,
) -> (f64, usize, usize) {
    let (w, h) = (map.width(), map.height());
    let r = body_mm / 2.0 / mm_per_px;
    let need = r + margin_mm / mm_per_px;
    let clearance = isoc_host::checker::centre_clearance(room, need + 2.0);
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
    isoc_host::checker::flood8(&cspace, w, h, seed, &mut region);
    // Pixels within r of a region pixel's centre.
    let coverable = isoc_host::checker::within_of_centres(&region, w, h, r);
    let covered = rasterise(trace_mm, w, h, mm_per_px, body_mm / 2.0);
    let free = map.free();
    let coverable_n = (0..w * h).filter(|&i| coverable[i] && free[i]).count();
    let both = (0..w * h).filter(|&i| coverable[i] && free[i] && covered[i]).count();
    (100.0 * both as f64 / coverable_n.max(1) as f64, both, coverable_n)
}
