//! The turn rule of `isoc send --localize` against the simulated robot's own slip: a turn in
//! place moves the robot's centre, and the mission drives one only where the body has room for
//! three standard deviations of that drift (`turn_drift_mm`, `host/src/localisation/mission/turn_room.rs`).
//! Here the simulator's drive train turns in place, on a robot whose only error is its slip, and
//! the centre's true drift is compared with the bound.

use isoc_host::localisation::mission::turn_drift_mm;
use isoc_host::localisation::Estimate;
use khepera_protocol::motion::{DriveConfig, Pose};
use khepera_sim::model::{DriveParams, Robot};

/// The simulator's time step of its drive train, s (`khepera-sim`'s default grid is 1 ms).
const DT_S: f64 = 0.001;

/// Turns in place of `deg` degrees each way in turn, `n` of them, on a robot slipping `slip`;
/// the share of them whose centre moved farther than the bound.
fn share_beyond_the_bound(deg: f64, slip: f64, n: usize, seed: u64) -> (f64, f64, f64) {
    let p = DriveParams { slip, ..DriveParams::KHEPERA3 };
    let drive = DriveConfig::KHEPERA3_FW2;
    let mut robot = Robot::with_seed(p, khepera_sim::Pose::default(), seed);
    robot.set_profile(drive.max_speed, drive.acc);
    let pulses = (deg.to_radians() * drive.wheel_base_mm / 2.0 / drive.mm_per_pulse).round() as i32;
    let s_mm = f64::from(pulses) * drive.mm_per_pulse;
    // The filter's word on a robot whose geometry is known: only the slip, as it is.
    let e = Estimate {
        pose: Pose::new(0.0, 0.0, 0.0),
        spread_mm: 0.0,
        spread_rad: 0.0,
        wheel_base_mm: drive.wheel_base_mm,
        wheel_ratio: 1.0,
        ratio_spread: 0.0,
        slip,
        travel_noise: 0.0,
    };
    let bound = turn_drift_mm(&e, &drive, s_mm);
    let (mut left, mut right) = (0, 0);
    let (mut beyond, mut worst) = (0usize, 0.0f64);
    for i in 0..n {
        let sign = if i % 2 == 0 { 1 } else { -1 };
        left += sign * pulses;
        right -= sign * pulses;
        let before = robot.pose;
        robot.move_to(left, right, true);
        while !robot.is_idle() {
            robot.step(DT_S);
        }
        let d = (robot.pose.x_mm - before.x_mm).hypot(robot.pose.y_mm - before.y_mm);
        worst = worst.max(d);
        beyond += usize::from(d > bound);
    }
    (beyond as f64 / n as f64, worst, bound)
}

#[test]
fn a_turn_in_place_drifts_within_three_sigma_of_the_slip_on_its_ramps() {
    // Three standard deviations leave 0.27 % of a Gaussian outside; the share measured on n
    // turns has a standard error of sqrt(p (1 - p) / n): allow four of them.
    let n = 1000;
    let p = 0.0027;
    let allowed = p + 4.0 * (p * (1.0 - p) / n as f64).sqrt();
    for (deg, seed) in [(20.0, 1), (90.0, 2), (180.0, 3)] {
        for slip in [0.01, 0.03] {
            let (share, worst, bound) = share_beyond_the_bound(deg, slip, n, seed);
            eprintln!(
                "{deg}° turns at slip {slip}: {:.2} % beyond {bound:.2} mm, worst {worst:.2} mm",
                100.0 * share
            );
            assert!(share <= allowed, "{deg}° at {slip}: {share} beyond {bound} mm");
        }
    }
}
