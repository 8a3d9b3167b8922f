//! `isoc calibrate`: the UMBmark test (Borenstein & Feng) for a Khepera III. Evaluates measured
//! end offsets of squares driven clockwise and counter-clockwise, or drives the squares itself
//! (`--port`) and takes the offsets from the user or from the robot's ultrasound against the
//! walls around it, then prints the wheel base and diameter ratio that explain them and the
//! `isoc send` options that apply them. The method is in [`crate::robot::umbmark`].

use std::io::{BufRead, Write};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use clap::{Args, ValueEnum};
use khepera_protocol::motion::DriveConfig;
use khepera_protocol::text::{Command, Reply};

use crate::robot::umbmark::{
    calibrate, square, Calibration, Direction, Offset, Runs, UmbmarkError,
};
use crate::robot::{
    run_mission, Clock, Link, LinkConfig, MissionConfig, ResumePoint, RobotError, SystemClock,
};
use crate::units::parse_positive;

use crate::error::{CommandError, EXIT_FAILURE, EXIT_INPUT};

/// The ultrasound transducers: all five enabled (configuration value 0, manual Appendix A).
pub const US_ALL: i16 = 0b11111;
/// Ultrasound readings averaged per wall and measurement.
pub const READINGS: usize = 8;
/// Body radius of a Khepera III, mm: the transducers sit on the rim.
pub const RIM_MM: f64 = 65.0;

fn offset(s: &str) -> Result<Offset, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("'{t}' is not a number"))
    };
    match parts.as_slice() {
        [f, l] => Ok(Offset { forward_mm: num(f)?, left_mm: num(l)? }),
        _ => Err(format!("'{s}': expected FORWARD_MM,LEFT_MM")),
    }
}

/// How the end offsets of the runs are measured when `isoc calibrate` drives the squares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Measure {
    /// The user measures each end position and types it in.
    Typed,
    /// The robot measures its distances to the wall ahead and the walls beside it with its
    /// ultrasound transducers before and after each run.
    Sensors,
}

/// Arguments of `isoc calibrate`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "\
UMBmark (Borenstein & Feng, 1996): the robot drives a square by dead reckoning, clockwise and
counter-clockwise, several times each, and the offset of each end position from its start is
measured: FORWARD_MM along the start heading, LEFT_MM to its left. Mark the start (the centre of
the robot) and its heading on the floor before each run.

Offsets measured elsewhere: isoc calibrate --side-mm 500 --cw 12,40 --cw 15,38 --ccw 20,-35 ...

Driving the squares: isoc calibrate --port /dev/ttyUSB0 --runs 5 [--measure typed|sensors]. With
--measure typed, put the robot back on the mark after each run and type its offset. With
--measure sensors, start the robot facing a wall squarely, the wall more than the side plus
30 cm ahead and within 4 m, and a wall beside it 20 cm to 4 m away (on the left for the
clockwise square, which turns right; on the right for the counter-clockwise one; both if the
room is wide enough); the robot measures those walls with its ultrasound before and after each
run. Put it back on the mark (squarely) between runs.

Pass the drive settings the robot is driven with (the drive options of isoc send:
--wheel-base-mm, --wheel-ratio, --speed, --acc, ...): the result corrects the wheel base and
ratio, so a second calibration starts from the first one's output. With --port the pulse size
and speed units are those of the firmware the robot reports with B, as for isoc send.

Exit codes: 0 done; 1 robot or link failure; 2 bad arguments or measurements.")]
pub struct CalibrateArgs {
    /// Side of the square, mm.
    #[arg(long, value_name = "MM", value_parser = parse_positive, default_value_t = 500.0,
          allow_hyphen_values = true)]
    pub side_mm: f64,

    /// End offset of a clockwise run, FORWARD_MM,LEFT_MM (repeat for each run).
    #[arg(long, value_name = "F,L", value_parser = offset, allow_hyphen_values = true)]
    pub cw: Vec<Offset>,

    /// End offset of a counter-clockwise run, FORWARD_MM,LEFT_MM (repeat for each run).
    #[arg(long, value_name = "F,L", value_parser = offset, allow_hyphen_values = true)]
    pub ccw: Vec<Offset>,

    /// Drive the squares on the robot at this serial port.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["cw", "ccw"])]
    pub port: Option<String>,

    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,

    /// Runs in each direction when driving (Borenstein & Feng use 5).
    #[arg(long, value_name = "N", default_value_t = 5,
          value_parser = clap::value_parser!(u32).range(1..=100))]
    pub runs: u32,

    /// How the end offsets are measured when driving.
    #[arg(long, value_enum, default_value_t = Measure::Typed)]
    pub measure: Measure,

    /// The drive settings the squares are (or were) driven with (shared with `isoc send`).
    #[command(flatten)]
    pub drive: super::drive_args::DriveArgs,

    /// Reply timeout, ms.
    #[arg(long, value_name = "MS", default_value_t = 500,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub timeout_ms: u64,
}

/// Why `isoc calibrate` failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// Bad arguments or measurements.
    #[error("{0}")]
    Input(String),
    /// The measurements cannot be evaluated.
    #[error(transparent)]
    Umbmark(#[from] UmbmarkError),
    /// The robot or the link failed.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The sensors cannot measure the offsets here.
    #[error("{0}")]
    Sensing(String),
}

impl CommandError for CalibrateError {
    /// [`EXIT_FAILURE`] when the robot, the link or the sensing failed, [`EXIT_INPUT`] for bad
    /// arguments or measurements.
    fn exit_code(&self) -> u8 {
        match self {
            CalibrateError::Robot(_) | CalibrateError::Sensing(_) => EXIT_FAILURE,
            _ => EXIT_INPUT,
        }
    }
}

/// The drive settings of the arguments, on a robot that reported firmware `reported`
/// (`(major, revision)`; `None`: no robot, `--firmware` or 2.x): its documented pulse size and
/// speed units unless the options refine them ([`DriveArgs::config`](super::drive_args::DriveArgs::config),
/// the same settings `isoc send` drives with).
pub fn drive_config(
    args: &CalibrateArgs,
    reported: Option<(u16, u16)>,
) -> Result<DriveConfig, CalibrateError> {
    args.drive.config(reported).map_err(CalibrateError::Input)
}

/// The report `isoc calibrate` prints.
pub fn report_text(runs: &Runs, c: &Calibration, drive: &DriveConfig) -> String {
    let o = |o: &Offset| format!("forward {:+.1} mm, left {:+.1} mm", o.forward_mm, o.left_mm);
    format!(
        "UMBmark: {} mm square, {} clockwise and {} counter-clockwise runs, driven with wheel base {:.3} mm, ratio {:.5}\n\
         \x20 cw  centre of gravity: {}\n\
         \x20 ccw centre of gravity: {}\n\
         \x20 E_max,syst {:.1} mm (the larger distance of the two from the start)\n\
         \x20 corner error {:+.3} deg per 90 deg, leg curvature {:+.3} deg per leg (first order)\n\
         \x20 first-order estimate (Borenstein & Feng): wheel base {:.3} mm, ratio {:.5}\n\
         wheel base {:.3} mm, wheel ratio {:.5} (exact fit of the driven squares)\n\
         apply with: isoc send <plan.json> --port <PATH> --wheel-base-mm {:.3} --wheel-ratio {:.5}",
        runs.side_mm,
        runs.cw.len(),
        runs.ccw.len(),
        drive.wheel_base_mm,
        drive.wheel_ratio,
        o(&c.cg_cw),
        o(&c.cg_ccw),
        c.e_max_syst_mm,
        c.alpha_rad.to_degrees(),
        c.beta_rad.to_degrees(),
        c.wheel_base_first_order_mm,
        c.wheel_ratio_first_order,
        c.wheel_base_mm,
        c.wheel_ratio,
        c.wheel_base_mm,
        c.wheel_ratio,
    )
}

/// Distances from the robot's centre to the walls its ultrasound sees, mm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallDistances {
    /// Ahead (transducer 3).
    pub front_mm: Option<f64>,
    /// On the left (transducer 1).
    pub left_mm: Option<f64>,
    /// On the right (transducer 5).
    pub right_mm: Option<f64>,
}

/// One ultrasound echo of transducer `n` in mm from the robot's centre (`None`: no echo).
pub fn ultrasound_mm<P: std::io::Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    n: u8,
) -> Result<Option<f64>, RobotError> {
    match link.request(&Command::Ultrasound(n))? {
        Reply::Ultrasound { echoes, echo, .. } if echoes > 0 => {
            Ok(Some(f64::from(echo[0].distance) * 10.0 + RIM_MM))
        }
        _ => Ok(None),
    }
}

/// Half width of the sweep [`measure_walls`] turns through, degrees: more than the heading
/// error a square leaves (`4 (a + β)`, 17° for a `typical` robot on a 500 mm square) plus the
/// beam's half width.
pub const SWEEP_DEG: f64 = 30.0;
/// Step of the sweep, degrees (a third of the ±15° beam).
pub const SWEEP_STEP_DEG: f64 = 5.0;
/// Readings within this much of a wall's nearest reading count as facing it squarely, mm (two
/// standard deviations of a mean of [`READINGS`] echoes at 2 m).
pub const SQUARE_MM: f64 = 10.0;

/// Measure the walls ahead and beside the robot. A run leaves the robot turned by up to tens of
/// degrees, so it sweeps its heading through ±[`SWEEP_DEG`] in place: a transducer reads a
/// wall's perpendicular distance while the wall's normal lies within its beam, more otherwise,
/// so a wall's distance is the mean of the readings near its smallest ([`SQUARE_MM`]), each
/// the mean of [`READINGS`] echoes. Ends facing where it started.
pub fn measure_walls<P: std::io::Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    drive: &DriveConfig,
) -> Result<WallDistances, RobotError> {
    link.request(&Command::Configure { index: 0, value: US_ALL })?;
    let start = link.read_counters()?;
    let cfg = MissionConfig { drive: *drive, ..MissionConfig::default() };
    let stop = AtomicBool::new(false);
    let steps = (SWEEP_DEG / SWEEP_STEP_DEG).round() as i32;
    let mut counts = start;
    let mut seen: [Vec<f64>; 3] = Default::default();
    let turn_to = |link: &mut Link<P, C>, counts: &mut (i32, i32), deg: f64| {
        let (fl, fr) = khepera_protocol::motion::wheel_factors(drive);
        let s = deg.to_radians() * drive.wheel_base_mm / 2.0 / drive.mm_per_pulse;
        let target = (start.0 + (s / fl).round() as i32, start.1 - (s / fr).round() as i32);
        if target != *counts {
            let mv = khepera_protocol::motion::Move {
                left: target.0,
                right: target.1,
                ..Default::default()
            };
            let resume = ResumePoint { next: 0, counts: *counts };
            run_mission(link, &[mv], &cfg, Some(resume), &stop, &mut ())?;
            *counts = target;
        }
        Ok::<(), RobotError>(())
    };
    for k in -steps..=steps {
        turn_to(link, &mut counts, f64::from(k) * SWEEP_STEP_DEG)?;
        for (wall, n) in seen.iter_mut().zip([3u8, 1, 5]) {
            let mut sum = 0.0;
            let mut all = true;
            for _ in 0..READINGS {
                match ultrasound_mm(link, n)? {
                    Some(d) => sum += d,
                    None => all = false,
                }
            }
            if all {
                wall.push(sum / READINGS as f64);
            }
        }
    }
    turn_to(link, &mut counts, 0.0)?;
    let square = |v: &Vec<f64>| {
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        let near: Vec<f64> = v.iter().copied().filter(|&d| d <= min + SQUARE_MM).collect();
        (!near.is_empty()).then(|| near.iter().sum::<f64>() / near.len() as f64)
    };
    Ok(WallDistances {
        front_mm: square(&seen[0]),
        left_mm: square(&seen[1]),
        right_mm: square(&seen[2]),
    })
}

/// The end offset of a run from the wall distances before and after it (the walls square to the
/// start heading): forward from the wall ahead, left from the side walls seen both times.
pub fn offset_from_walls(
    before: &WallDistances,
    after: &WallDistances,
) -> Result<Offset, CalibrateError> {
    let (Some(f0), Some(f1)) = (before.front_mm, after.front_mm) else {
        return Err(CalibrateError::Sensing(
            "the front ultrasound sees no wall ahead before and after the run: face a wall 0.2 to 4 m away".into(),
        ));
    };
    let mut lefts = Vec::new();
    if let (Some(a), Some(b)) = (before.left_mm, after.left_mm) {
        lefts.push(a - b);
    }
    if let (Some(a), Some(b)) = (before.right_mm, after.right_mm) {
        lefts.push(b - a);
    }
    if lefts.is_empty() {
        return Err(CalibrateError::Sensing(
            "no side wall echoes both before and after the run: a wall 0.2 to 4 m beside the robot is needed".into(),
        ));
    }
    Ok(Offset { forward_mm: f0 - f1, left_mm: lefts.iter().sum::<f64>() / lefts.len() as f64 })
}

/// The robot side of a calibration: who measures the offsets and puts the robot back.
pub trait Operator {
    /// Whether the operator measures the offsets (`false`: the robot's sensors do).
    fn measures_offsets(&self) -> bool;
    /// Run `index` of `dir` is about to start: the robot stands at its start.
    fn before_run(&mut self, dir: Direction, index: u32) -> Result<(), CalibrateError>;
    /// Run `index` of `dir` ended: its offset, if the operator measured it (`None`: measure
    /// with the sensors).
    fn after_run(&mut self, dir: Direction, index: u32) -> Result<Option<Offset>, CalibrateError>;
}

/// A person at a terminal: prompts on `out`, answers read from `input`.
pub struct Person<R, W> {
    /// Where answers come from.
    pub input: R,
    /// Where prompts go.
    pub out: W,
    /// Whether the person types the offsets (`false`: the sensors measure them).
    pub types_offsets: bool,
}

impl<R: BufRead, W: Write> Person<R, W> {
    fn line(&mut self, prompt: &str) -> Result<String, CalibrateError> {
        let _ = write!(self.out, "{prompt}");
        let _ = self.out.flush();
        let mut s = String::new();
        match self.input.read_line(&mut s) {
            Ok(0) => Err(CalibrateError::Input("input ended before the calibration did".into())),
            Ok(_) => Ok(s.trim().to_string()),
            Err(e) => Err(CalibrateError::Input(format!("cannot read the answer: {e}"))),
        }
    }
}

impl<R: BufRead, W: Write> Operator for Person<R, W> {
    fn measures_offsets(&self) -> bool {
        self.types_offsets
    }

    fn before_run(&mut self, dir: Direction, index: u32) -> Result<(), CalibrateError> {
        self.line(&format!(
            "run {} ({}): put the robot on the start mark, facing the marked heading, and press Enter ",
            index + 1,
            dir.label()
        ))
        .map(|_| ())
    }

    fn after_run(&mut self, dir: Direction, index: u32) -> Result<Option<Offset>, CalibrateError> {
        if !self.types_offsets {
            return Ok(None);
        }
        loop {
            let s = self.line(&format!(
                "run {} ({}): the robot's centre now, from the start mark: FORWARD_MM,LEFT_MM ",
                index + 1,
                dir.label()
            ))?;
            match offset(&s) {
                Ok(o) => return Ok(Some(o)),
                Err(e) => {
                    let _ = writeln!(self.out, "{e}");
                }
            }
        }
    }
}

/// Drive `runs` squares each way on the robot behind `link` and collect the offsets (from the
/// operator, or measured with the ultrasound against the walls).
pub fn drive_runs<P: std::io::Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    drive: &DriveConfig,
    side_mm: f64,
    runs: u32,
    operator: &mut dyn Operator,
) -> Result<Runs, CalibrateError> {
    let mut out = Runs { side_mm, cw: Vec::new(), ccw: Vec::new() };
    let cfg = MissionConfig { drive: *drive, ..MissionConfig::default() };
    let stop = AtomicBool::new(false);
    for index in 0..runs {
        for dir in [Direction::Clockwise, Direction::CounterClockwise] {
            let moves = square(side_mm, dir, drive)?;
            operator.before_run(dir, index)?;
            let before =
                if operator.measures_offsets() { None } else { Some(measure_walls(link, drive)?) };
            run_mission(link, &moves, &cfg, None, &stop, &mut ())?;
            let o = match (operator.after_run(dir, index)?, before) {
                (Some(o), _) => o,
                (None, Some(before)) => offset_from_walls(&before, &measure_walls(link, drive)?)?,
                (None, None) => {
                    return Err(CalibrateError::Input("the operator gave no offset".into()))
                }
            };
            match dir {
                Direction::Clockwise => out.cw.push(o),
                Direction::CounterClockwise => out.ccw.push(o),
            }
        }
    }
    Ok(out)
}

/// Drive the squares of `args` on the robot behind `link` with the drive settings for the
/// firmware it reports (`B`: its pulse size and speed units, as `isoc send` would drive it),
/// and collect the offsets from `operator`. Returns the runs and the settings they were driven
/// with.
pub fn drive_on_robot<P: std::io::Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    args: &CalibrateArgs,
    operator: &mut dyn Operator,
) -> Result<(Runs, DriveConfig), CalibrateError> {
    let firmware = link.version().map_err(RobotError::from)?;
    let drive = drive_config(args, Some(firmware))?;
    let runs = drive_runs(link, &drive, args.side_mm, args.runs, operator)?;
    Ok((runs, drive))
}

/// `isoc calibrate` without the exit code.
pub fn run(args: &CalibrateArgs) -> Result<String, CalibrateError> {
    let mut drive = drive_config(args, None)?;
    let runs = match &args.port {
        None => {
            if args.cw.is_empty() || args.ccw.is_empty() {
                return Err(CalibrateError::Input(
                    "give the offsets of both directions (--cw F,L and --ccw F,L, once per run), or --port to drive the squares".into(),
                ));
            }
            Runs { side_mm: args.side_mm, cw: args.cw.clone(), ccw: args.ccw.clone() }
        }
        Some(path) => {
            let port = serialport::new(path, args.baud)
                .timeout(Duration::from_millis(10))
                .open()
                .map_err(|e| {
                CalibrateError::Input(format!("cannot open serial port {path}: {e}"))
            })?;
            let cfg = LinkConfig { timeout: Duration::from_millis(args.timeout_ms), retries: 5 };
            let mut link = Link::new(port, path.clone(), SystemClock::new(), cfg);
            let stdin = std::io::stdin();
            let mut person = Person {
                input: stdin.lock(),
                out: std::io::stderr(),
                types_offsets: args.measure == Measure::Typed,
            };
            let (runs, on_robot) = drive_on_robot(&mut link, args, &mut person)?;
            drive = on_robot;
            runs
        }
    };
    let c = calibrate(&runs, &drive)?;
    Ok(report_text(&runs, &c, &drive))
}

/// `isoc calibrate`, printing its report (stdout) or error (stderr), returning the exit code.
pub fn main(args: &CalibrateArgs) -> ExitCode {
    crate::error::finish(run(args).map(|text| {
        let mut out = std::io::stdout().lock();
        // (a closed stdout loses the report, as it would any output, but is no panic)
        let _ = writeln!(out, "{text}");
        let _ = out.flush();
    }))
}
