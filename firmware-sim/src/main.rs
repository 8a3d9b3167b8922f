//! `khepera-sim`: a simulated Khepera III on a pseudo-terminal or a serial device.
//!
//! ```text
//! khepera-sim [--pty | --device <PATH>] [--map <MAP> [--resolution <MM_PER_PX>]]
//!             [--start <X_PX>,<Y_PX>,<HEADING_DEG> | --start-from plan.json [--mission N]]
//!             [--trace trace.csv] [--speedup <N>] [--seed <S>]
//!             [--drop-rate <P>] [--corrupt-rate <P>] [--latency-ms <MS>] [--reset-after <N>]
//!             [--firmware 2|3] [--mm-per-pulse <MM>]
//!             [--odometry-error calibrated|typical|poor] [--wheel-base <MM>] [--wheel-ratio <R>]
//!             [--slip <FRACTION>] [--no-sensor-noise]
//! ```
//!
//! Maps and plans are read with `isoc-files` (`maps`, `planfile`), the readers of `isoc plan` and
//! `isoc send`: the simulator sees the map exactly as they do (PNG, PGM, ROS `map_server` YAML).

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use clap::Parser;
use isoc_files::maps;
use isoc_files::planfile::PlanFile;
use khepera_sim::map::MapImage;
use khepera_sim::model::OdometryError;
use khepera_sim::serve::{serve, EndReason, SimConfig};
use khepera_sim::{DriveParams, FaultConfig, FirmwareConfig, Pose};
use serialport::{SerialPort, TTYPort};

/// A simulated Khepera III robot speaking the stock serial text protocol.
#[derive(Parser, Debug)]
#[command(name = "khepera-sim", version, about)]
struct Cli {
    /// Open a pseudo-terminal pair and serve its slave side; prints `pty: <path>` first (default).
    #[arg(long, conflicts_with = "device")]
    pty: bool,
    /// Serve an existing serial device instead of a pty.
    #[arg(long, value_name = "PATH")]
    device: Option<PathBuf>,
    /// Baud rate for --device.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// With --pty: keep serving when the client closes the pty (and across reconnections);
    /// by default the simulator exits (status 0) when its client hangs up.
    #[arg(long)]
    persist: bool,
    /// The map, as `isoc plan` reads it: PNG or PGM (luma >= 128 and not transparent is free),
    /// or a ROS `map_server` YAML file (its resolution, thresholds and `negate`; unknown is
    /// obstacle).
    #[arg(long, value_name = "MAP")]
    map: Option<PathBuf>,
    /// Map scale, millimetres per pixel [default: the YAML map's, else the --start-from plan's].
    #[arg(long, value_name = "MM_PER_PX")]
    resolution: Option<f64>,
    /// Start pose in map pixels (continuous, image frame: x right, y down) and heading in degrees
    /// from +x towards +y. Default: the map centre (or the origin without a map), heading 0.
    #[arg(long, value_name = "X_PX,Y_PX,HEADING_DEG", value_parser = parse_start, allow_hyphen_values = true)]
    start: Option<(f64, f64, f64)>,
    /// Take the start pose (and, unless given, the resolution) from a plan written by
    /// `isoc plan -o`: the robot stands where `isoc send` expects it.
    #[arg(long, value_name = "PLAN", conflicts_with = "start")]
    start_from: Option<PathBuf>,
    /// With --start-from a plan of every region (`isoc plan --all-regions`): stand at the start
    /// of mission N (from 1), the one `isoc send --mission N` drives.
    #[arg(long, value_name = "N", requires = "start_from", default_value_t = 1)]
    mission: usize,
    /// Write the executed pose track as CSV (t_s,x_mm,y_mm,heading_deg).
    #[arg(long, value_name = "CSV")]
    trace: Option<PathBuf>,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
    /// Seed of the fault injector, the wheel slip and the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Probability of dropping a reply.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    drop_rate: f64,
    /// Probability of corrupting one byte of a reply.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    corrupt_rate: f64,
    /// Delay every reply by this many milliseconds of simulated time.
    #[arg(long, value_name = "MS", default_value_t = 0.0)]
    latency_ms: f64,
    /// Reset the robot (counters zero, motors stopped) once, after this many commands.
    #[arg(long, value_name = "N")]
    reset_after: Option<u32>,
    /// The firmware major version the robot runs (2 or 3): the version `B` reports and its
    /// documented drive constants (2.x: 0.0466 mm per pulse, 144.01 speed units per mm/s; 3.x:
    /// 0.03068 mm, 218.72 units).
    #[arg(long, value_name = "MAJOR", default_value_t = 2,
          value_parser = clap::value_parser!(u16).range(2..=3))]
    firmware: u16,
    /// Wheel travel per encoder pulse, mm [default: the --firmware's documented value].
    #[arg(long, value_name = "MM")]
    mm_per_pulse: Option<f64>,
    /// Model the serial link's speed (baud, 10 bits a byte) in simulated time; 0: ideal link.
    #[arg(long, value_name = "BAUD", default_value_t = 0)]
    link_baud: u32,
    /// Body overlap with an obstacle tolerated before it counts as a collision, mm.
    #[arg(long, value_name = "MM", default_value_t = 0.0)]
    contact_tolerance: f64,
    /// The robot's true distance between the wheels, mm [default: 88, or the
    /// --odometry-error preset's].
    #[arg(long, value_name = "MM")]
    wheel_base: Option<f64>,
    /// The robot's true right/left wheel diameter ratio (UMBmark's E_d) [default: 1, or the
    /// --odometry-error preset's].
    #[arg(long, value_name = "R")]
    wheel_ratio: Option<f64>,
    /// Random slip: standard deviation of each wheel's relative travel error per move while it
    /// accelerates or brakes [default: 0, or the --odometry-error preset's].
    #[arg(long, value_name = "FRACTION")]
    slip: Option<f64>,
    /// Odometry errors of a real robot: calibrated (0.1 % wheel base and ratio, 1 % slip),
    /// typical (1 %, 1 %, 1 %) or poor (2 %, 2 %, 3 %); --wheel-base, --wheel-ratio and --slip
    /// override its values.
    #[arg(long, value_name = "PRESET", value_parser = parse_odometry_error)]
    odometry_error: Option<OdometryError>,
    /// Exact IR and ultrasound readings (no sensor noise).
    #[arg(long)]
    no_sensor_noise: bool,
    /// Behave as a stock robot: answer `$` to the `Q` extension (compact frames, on-board
    /// missions and planning).
    #[arg(long)]
    stock: bool,
    /// Do not log collisions and resets on stderr.
    #[arg(long, short)]
    quiet: bool,
}

fn parse_start(s: &str) -> Result<(f64, f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err("expected X_PX,Y_PX,HEADING_DEG".into());
    }
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("not a number: {t:?}"))
    };
    Ok((num(parts[0])?, num(parts[1])?, num(parts[2])?))
}

fn parse_odometry_error(s: &str) -> Result<OdometryError, String> {
    match s {
        "calibrated" => Ok(OdometryError::Calibrated),
        "typical" => Ok(OdometryError::Typical),
        "poor" => Ok(OdometryError::Poor),
        _ => Err(format!("unknown preset {s:?} (calibrated, typical or poor)")),
    }
}

fn parse_probability(s: &str) -> Result<f64, String> {
    let p: f64 = s.parse().map_err(|_| format!("not a number: {s:?}"))?;
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err("a probability must be in [0, 1]".into())
    }
}

/// The pty master, holding the slave side open until a client has spoken (so that the master
/// does not read EIO before anyone opened the slave), then letting it go, so that the client's
/// hang-up ends the run.
struct PtyMaster {
    master: TTYPort,
    slave: Option<TTYPort>,
    persist: bool,
}

impl Read for PtyMaster {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.master.read(buf)?;
        if n > 0 && !self.persist {
            self.slave = None;
        }
        Ok(n)
    }
}

impl Write for PtyMaster {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.master.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.master.flush()
    }
}

/// The simulator's world from a map as `isoc` reads it.
fn map_image(map: &maps::Map, mm_per_px: f64, path: &Path) -> Result<MapImage, String> {
    MapImage::from_free(map.width(), map.height(), map.free(), mm_per_px)
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn run(cli: Cli) -> Result<(), String> {
    if !(cli.speedup.is_finite() && cli.speedup > 0.0) {
        return Err("--speedup must be a positive number".into());
    }
    if !(cli.latency_ms.is_finite() && cli.latency_ms >= 0.0) {
        return Err("--latency-ms must be a non-negative number".into());
    }
    if !(cli.contact_tolerance.is_finite() && cli.contact_tolerance >= 0.0) {
        return Err("--contact-tolerance must be a non-negative number".into());
    }
    let positive = |v: Option<f64>| v.is_none_or(|v| v.is_finite() && v > 0.0);
    if !(positive(cli.mm_per_pulse) && positive(cli.wheel_base) && positive(cli.wheel_ratio)) {
        return Err("--mm-per-pulse, --wheel-base and --wheel-ratio must be positive".into());
    }
    if !cli.slip.is_none_or(|s| s.is_finite() && (0.0..0.5).contains(&s)) {
        return Err("--slip must be a fraction in [0, 0.5)".into());
    }
    let plan = match &cli.start_from {
        Some(path) => {
            let plan = PlanFile::load(path).map_err(|e| e.to_string())?;
            Some(plan.mission(cli.mission).map_err(|e| format!("{}: {e}", path.display()))?)
        }
        None => None,
    };
    let map = match &cli.map {
        Some(path) => Some(maps::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let res = cli
        .resolution
        .or_else(|| map.as_ref().and_then(maps::Map::resolution_mm_per_px))
        .or_else(|| plan.as_ref().map(|p| p.resolution_mm_per_px));
    if let Some(r) = res {
        if !(r.is_finite() && r > 0.0) {
            return Err("--resolution must be a positive number".into());
        }
    }
    if let (Some(p), Some(r)) = (&plan, res) {
        if (p.resolution_mm_per_px - r).abs() > 1e-9 * r {
            eprintln!(
                "khepera-sim: warning: the plan was made at {} mm/px, the simulator runs at {r} mm/px",
                p.resolution_mm_per_px
            );
        }
    }
    let world = match (&map, res, &cli.map) {
        (Some(m), Some(r), Some(path)) => Some(Arc::new(map_image(m, r, path)?)),
        (Some(_), None, _) => {
            return Err(
                "--map needs --resolution (or a ROS YAML map, or --start-from plan.json)".into()
            )
        }
        _ => None,
    };
    let res = res.unwrap_or(1.0);
    let start = match (cli.start, &plan, &world) {
        (Some((x, y, h)), _, _) => SimConfig::start_px(x, y, h, res),
        (None, Some(p), _) => {
            SimConfig::start_px(p.start_px[0], p.start_px[1], p.start_heading_deg, res)
        }
        (None, None, Some(m)) => {
            SimConfig::start_px(m.width() as f64 / 2.0, m.height() as f64 / 2.0, 0.0, res)
        }
        (None, None, None) => Pose::default(),
    };
    let mut nominal = DriveParams::for_firmware(cli.firmware);
    if let Some(m) = cli.mm_per_pulse {
        nominal.mm_per_pulse = m;
    }
    let mut drive = cli.odometry_error.map_or(nominal, |p| p.apply(nominal));
    if let Some(b) = cli.wheel_base {
        drive.wheel_base_mm = b;
    }
    if let Some(r) = cli.wheel_ratio {
        drive.wheel_ratio = r;
    }
    if let Some(s) = cli.slip {
        drive.slip = s;
    }
    let faults = FaultConfig {
        seed: cli.seed,
        drop_rate: cli.drop_rate,
        corrupt_rate: cli.corrupt_rate,
        latency_us: (cli.latency_ms * 1000.0).round() as u64,
        reset_after: cli.reset_after,
        reset_at_reading: false,
    };
    let cfg = SimConfig {
        firmware: FirmwareConfig {
            drive,
            faults,
            contact_tolerance_mm: cli.contact_tolerance,
            link_baud: cli.link_baud,
            noise_seed: cli.seed,
            version: cli.firmware,
            sensor_noise: !cli.no_sensor_noise,
            ..FirmwareConfig::default()
        },
        map: world,
        start,
        speedup: cli.speedup,
        trace_csv: cli.trace.clone(),
        log: !cli.quiet,
        onboard: !cli.stock,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        // Ctrl-C ends the run with its summary (collisions included), as a hang-up does.
        let stop = stop.clone();
        if let Err(e) = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed)) {
            eprintln!("khepera-sim: warning: cannot catch Ctrl-C ({e})");
        }
    }
    let timeout = Duration::from_millis(20);
    let report = if let Some(dev) = &cli.device {
        let port = serialport::new(dev.to_string_lossy(), cli.baud)
            .timeout(timeout)
            .open_native()
            .map_err(|e| format!("{}: {e}", dev.display()))?;
        serve(port, cfg, stop)
    } else {
        let (mut master, slave) =
            TTYPort::pair().map_err(|e| format!("cannot open a pty pair: {e}"))?;
        master.set_timeout(timeout).map_err(|e| e.to_string())?;
        let path = slave.name().ok_or("the pty slave has no name")?;
        let mut stdout = io::stdout().lock();
        writeln!(stdout, "pty: {path}").and_then(|_| stdout.flush()).map_err(|e| e.to_string())?;
        drop(stdout);
        serve(PtyMaster { master, slave: Some(slave), persist: cli.persist }, cfg, stop)
    }
    .map_err(|e| e.to_string())?;
    if !cli.quiet {
        let s = report.stats;
        let f = report.faults;
        eprintln!(
            "khepera-sim: {} ({} lines, {} answered '$', {} collisions, {} dropped, {} corrupted, {} resets), {:.3} s simulated, final pose x={:.1} mm y={:.1} mm heading={:.1} deg",
            match report.end {
                EndReason::PeerClosed => "client closed the link",
                EndReason::Stopped => "stopped",
            },
            s.commands,
            s.rejected,
            s.collisions,
            f.dropped,
            f.corrupted,
            f.resets,
            report.sim_time_s,
            report.final_pose.x_mm,
            report.final_pose.y_mm,
            report.final_pose.heading_deg(),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("khepera-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
