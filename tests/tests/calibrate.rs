//! `isoc calibrate` on the simulated robot, whose true wheel base and diameter ratio are known:
//! the UMBmark procedure, with offsets measured exactly (a person with a tape measure) and
//! with the robot's own ultrasound against the walls.
//!
//! Pass threshold: what UMBmark can resolve is limited by the non-systematic errors (Borenstein
//! & Feng average several runs for that reason); here they are the simulator's slip, whose size
//! is known, and the ultrasound noise. [`sigmas`] derives from them the standard deviation of
//! the corrected wheel base and ratio, and each must come within 4 of them of the truth.
//! Borenstein & Feng's order-of-magnitude reduction of the systematic error holds where slip is
//! small against it; at the `typical` preset's 1 % slip it takes tens of runs (the report).

use std::cell::RefCell;
use std::rc::Rc;

use isoc_e2e::virtual_robot::{connect, VirtualRobot};
use isoc_host::cmd::calibrate::{drive_runs, CalibrateError, Operator};
use isoc_host::robot::umbmark::{calibrate, Direction, Offset};
use isoc_host::robot::{Link, LinkConfig};
use khepera_protocol::motion::DriveConfig;
use khepera_sim::map::MapImage;
use khepera_sim::model::OdometryError;
use khepera_sim::{DriveParams, Firmware, FirmwareConfig, Pose};

/// A 3 m x 3 m room at 5 mm/px, walls 10 px thick: free inside [50, 2950] mm both ways.
fn room() -> MapImage {
    let n = 600;
    let mut g = vec![255u8; n * n];
    for y in 0..n {
        for x in 0..n {
            if x < 10 || y < 10 || x >= n - 10 || y >= n - 10 {
                g[y * n + x] = 0;
            }
        }
    }
    MapImage::from_grey(n, n, &g, 5.0).unwrap()
}

/// The start: facing the right-hand wall (+x) 1.45 m ahead, the side walls 1.45 m away: the
/// 500 mm squares both ways fit, and all three walls are in ultrasound range.
const START: Pose = Pose { x_mm: 1500.0, y_mm: 1500.0, heading: 0.0 };

/// The test's hands: puts the robot back on the start mark before each run and, if asked,
/// measures where it ended (its true pose, in the start frame).
struct Hands<'w> {
    robot: Rc<RefCell<VirtualRobot<'w>>>,
    tape_measure: bool,
}

impl Operator for Hands<'_> {
    fn measures_offsets(&self) -> bool {
        self.tape_measure
    }
    fn before_run(&mut self, _: Direction, _: u32) -> Result<(), CalibrateError> {
        self.robot.borrow_mut().fw.place(START).expect("the start is free");
        Ok(())
    }
    fn after_run(&mut self, _: Direction, _: u32) -> Result<Option<Offset>, CalibrateError> {
        let p = self.robot.borrow().fw.pose();
        // Heading 0 at the start: forward = +x, left = -y.
        let o = Offset { forward_mm: p.x_mm - START.x_mm, left_mm: START.y_mm - p.y_mm };
        Ok(self.tape_measure.then_some(o))
    }
}

/// Side of the squares, mm.
const SIDE: f64 = 500.0;
/// Runs each way.
const RUNS: u32 = 20;

/// Standard deviations of the corrected (wheel base mm, ratio) after [`RUNS`] runs each way, from
/// the slip of `truth` and, with `ultrasound`, the noise of its echoes.
///
/// Slip turns each move by a random angle (khepera-sim's model): a straight by
/// `σ_s = √2 slip s_ramp / B`, half at its start and half at its end (the two ramps, one draw),
/// a 90° turn by `σ_r = √2 slip (π/4)` (all of it is ramp). An angle `δ` picked up at a point
/// `r` from the end moves the end by `δ |r|`; summed over the square (lever arms in units of
/// the side: the four straights' `|r_start + r_end|² = 1, 5, 5, 1`, the corners' `1, 2, 1`, the
/// last turn's 0) and split evenly on the two coordinates, a run's end scatters by `σ_end` per
/// coordinate. The first-order estimates (the module notes of `isoc_host::robot::umbmark`) combine four
/// centre-of-gravity coordinates: `σ_a = σ_β = σ_end / (4 L √n)`; `B = B_a (π/2) / (π/2 + a)`
/// gives `σ_B = B σ_a / (π/2)`, and `β = -L (E - 1) / B` gives `σ_E = B σ_β / L`. An offset
/// measured with the ultrasound is the difference of two wall distances, each a mean of
/// `READINGS` echoes of `5 mm + 0.5 %` noise at 1.45 m.
fn sigmas(truth: &DriveParams, ultrasound: bool) -> (f64, f64) {
    use isoc_host::cmd::calibrate::READINGS;
    use khepera_sim::sensors::{US_NOISE_MM, US_NOISE_REL};
    let b = truth.wheel_base_mm;
    let v = truth.units_to_pulses_s(15_000.0) * truth.mm_per_pulse;
    let s_ramp = v * v / (10.0 * truth.acc_mm_s2_per_unit);
    let half = std::f64::consts::SQRT_2 * truth.slip * s_ramp / b / 2.0;
    let corner = std::f64::consts::SQRT_2 * truth.slip * std::f64::consts::FRAC_PI_4;
    let sum = half * half * (1.0 + 5.0 + 5.0 + 1.0) + corner * corner * (1.0 + 2.0 + 1.0);
    let mut end = SIDE * (sum / 2.0).sqrt();
    if ultrasound {
        let echo = (US_NOISE_MM + US_NOISE_REL * 1450.0) / (READINGS as f64).sqrt();
        end = (end * end + 2.0 * echo * echo).sqrt();
    }
    let sa = end / (4.0 * SIDE * f64::from(RUNS).sqrt());
    (b * sa / std::f64::consts::FRAC_PI_2, b * sa / SIDE)
}

/// Run UMBmark ([`SIDE`], [`RUNS`] runs each way) on a robot with `truth`, driven with
/// `assumed`; returns the corrected (wheel base, ratio) and E_max,syst.
fn umbmark(truth: DriveParams, assumed: &DriveConfig, tape: bool, seed: u64) -> (f64, f64, f64) {
    let map = room();
    let cfg = FirmwareConfig { drive: truth, noise_seed: seed, ..FirmwareConfig::default() };
    let robot = VirtualRobot::shared(Firmware::new(cfg, Some(map.world()), START).unwrap());
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let mut hands = Hands { robot: robot.clone(), tape_measure: tape };
    let runs = drive_runs(&mut link, assumed, SIDE, RUNS, &mut hands).expect("the runs complete");
    assert!(robot.borrow().probe.collisions.is_empty());
    let c = calibrate(&runs, assumed).expect("the offsets are evaluated");
    (c.wheel_base_mm, c.wheel_ratio, c.e_max_syst_mm)
}

fn check(label: &str, truth: DriveParams, got: (f64, f64, f64), ultrasound: bool) {
    let nominal = DriveConfig::default();
    let (sb, se) = sigmas(&truth, ultrasound);
    let (b, e, emax) = got;
    let db = (b - truth.wheel_base_mm).abs();
    let de = (e - truth.wheel_ratio).abs();
    let (eb, ee) =
        ((nominal.wheel_base_mm - truth.wheel_base_mm).abs(), (1.0 - truth.wheel_ratio).abs());
    eprintln!(
        "{label}: E_max,syst {emax:.1} mm; wheel base {b:.3} mm (true {:.3}, off {db:.3} = {:.1} % of the error, sigma {sb:.3}), ratio {e:.5} (true {:.5}, off {de:.5} = {:.1} %, sigma {se:.5})",
        truth.wheel_base_mm,
        100.0 * db / eb,
        truth.wheel_ratio,
        100.0 * de / ee
    );
    assert!(db <= 4.0 * sb, "{label}: wheel base {b} vs {}", truth.wheel_base_mm);
    assert!(de <= 4.0 * se, "{label}: ratio {e} vs {}", truth.wheel_ratio);
}

#[test]
fn umbmark_with_a_tape_measure_finds_the_true_geometry_of_a_typical_robot() {
    let truth = OdometryError::Typical.apply(DriveParams::KHEPERA3);
    for seed in [1, 2, 3] {
        let got = umbmark(truth, &DriveConfig::default(), true, seed);
        check(&format!("typical, tape measure, seed {seed}"), truth, got, false);
    }
    // Errors of the other signs.
    let other = DriveParams { wheel_base_mm: 87.12, wheel_ratio: 0.99, ..truth };
    let got = umbmark(other, &DriveConfig::default(), true, 4);
    check("-1 %, 0.99, tape measure", other, got, false);
    // Without slip only the compiler's pulse rounding and the simulator's 1 ms steps remain.
    let exact = DriveParams { slip: 0.0, ..truth };
    let (b, e, _) = umbmark(exact, &DriveConfig::default(), true, 1);
    eprintln!("no slip: wheel base {b:.4} mm, ratio {e:.6}");
    assert!((b - exact.wheel_base_mm).abs() < 0.01 && (e - exact.wheel_ratio).abs() < 1e-4);
}

#[test]
fn umbmark_with_the_robots_ultrasound_against_the_walls() {
    let truth = OdometryError::Typical.apply(DriveParams::KHEPERA3);
    for seed in [1, 2, 3] {
        let got = umbmark(truth, &DriveConfig::default(), false, seed);
        check(&format!("typical, ultrasound, seed {seed}"), truth, got, true);
    }
}

/// The port of a virtual robot that keeps a copy of every byte the host sends.
struct Tap<'w> {
    port: isoc_e2e::virtual_robot::VirtualPort<'w>,
    sent: Rc<RefCell<Vec<u8>>>,
}

impl std::io::Read for Tap<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.port.read(buf)
    }
}

impl std::io::Write for Tap<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.port.write(buf)?;
        self.sent.borrow_mut().extend_from_slice(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.port.flush()
    }
}

/// `isoc calibrate --port` on a robot that reports firmware 3.x drives with 3.x's speed units
/// (218.72 per mm/s, docs/khepera3-protocol.md), as `isoc send` does: `--speed 100` is
/// `J,l21872`, and the robot cruises at 100 mm/s. With 2.x's 144.01 it would send 14 401 and
/// the 3.x robot would cruise at 65.8 mm/s. `--acc` reaches the `J` line too.
#[test]
fn calibrate_on_a_firmware_3_robot_uses_its_speed_units() {
    use clap::Parser;
    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: isoc_host::cmd::calibrate::CalibrateArgs,
    }
    let args = Cli::try_parse_from([
        "isoc-calibrate",
        "--port",
        "sim",
        "--runs",
        "1",
        "--speed",
        "100",
        "--acc",
        "8",
    ])
    .unwrap()
    .args;
    let truth = DriveParams::for_firmware(3);
    let cfg = FirmwareConfig { drive: truth, version: 3, revision: 1, ..FirmwareConfig::default() };
    let map = room();
    let robot = VirtualRobot::shared(Firmware::new(cfg, Some(map.world()), START).unwrap());
    let (port, clock) = connect(&robot);
    let sent = Rc::new(RefCell::new(Vec::new()));
    let tap = Tap { port, sent: sent.clone() };
    let mut link = Link::new(tap, "sim", clock, LinkConfig::default());
    let mut hands = Hands { robot: robot.clone(), tape_measure: true };
    let (runs, drive) = isoc_host::cmd::calibrate::drive_on_robot(&mut link, &args, &mut hands)
        .expect("the runs complete");
    assert_eq!((runs.cw.len(), runs.ccw.len()), (1, 1));
    assert_eq!(drive.speed_units_per_mm_s, DriveConfig::KHEPERA3_FW3.speed_units_per_mm_s);
    assert_eq!(drive.mm_per_pulse, DriveConfig::KHEPERA3_FW3.mm_per_pulse);
    assert_eq!((drive.max_speed, drive.acc), (21_872, 8));
    let sent = String::from_utf8(sent.borrow().clone()).unwrap();
    let profiles: Vec<&str> = sent.lines().filter(|l| l.starts_with('J')).collect();
    assert!(!profiles.is_empty(), "no speed profile sent: {sent}");
    assert!(profiles.iter().all(|l| *l == "J,l21872,l8"), "{profiles:?}");
    // The robot's speed between its trace points (the same wheel speed on a straight).
    let r = robot.borrow();
    assert!(r.probe.collisions.is_empty());
    let top = r
        .probe
        .trace
        .windows(2)
        .filter(|w| w[1].t_s > w[0].t_s)
        .map(|w| (w[1].x_mm - w[0].x_mm).hypot(w[1].y_mm - w[0].y_mm) / (w[1].t_s - w[0].t_s))
        .fold(0.0, f64::max);
    eprintln!("top speed of the firmware 3.x robot: {top:.6} mm/s");
    assert!((top - 100.0).abs() < 1e-6, "top speed {top} mm/s");
}
