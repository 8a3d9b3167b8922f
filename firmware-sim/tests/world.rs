//! The robot on a map, in-process: placement, IR readings from ray casts, collisions stop the
//! robot at the obstacle, and the trace samples the track.

mod common;

use common::Client;
use khepera_sim::map::MapImage;
use khepera_sim::{Firmware, FirmwareConfig, Pose, SimConfig};

/// 200 x 120 px at 5 mm/px (1 m x 0.6 m), walls 10 px thick all round: free inside
/// [50, 950] x [50, 550] mm.
fn arena() -> MapImage {
    let (w, h) = (200, 120);
    let mut g = vec![255u8; w * h];
    for y in 0..h {
        for x in 0..w {
            if x < 10 || y < 10 || x >= w - 10 || y >= h - 10 {
                g[y * w + x] = 0;
            }
        }
    }
    MapImage::from_grey(w, h, &g, 5.0).unwrap()
}

/// Exact sensor readings: these tests check the geometry (noise: `tests/sensors.rs`).
fn exact() -> FirmwareConfig {
    FirmwareConfig { sensor_noise: false, ..FirmwareConfig::default() }
}

fn values(reply: &str) -> Vec<u16> {
    let f: Vec<&str> = reply.split(',').collect();
    assert_eq!(f[0], "n");
    f[1..12].iter().map(|v| v.parse().unwrap()).collect()
}

#[test]
fn start_pose_in_pixels_and_collision_at_start_refused() {
    let map = arena();
    let p = SimConfig::start_px(100.0, 60.0, 90.0, 5.0);
    assert_eq!((p.x_mm, p.y_mm), (500.0, 300.0));
    assert!((p.heading_deg() - 90.0).abs() < 1e-9);
    assert!(Firmware::new(FirmwareConfig::default(), Some(map.world()), p).is_ok());
    let bad = SimConfig::start_px(20.0, 60.0, 0.0, 5.0); // 100 mm: body reaches 35 mm < 50
    assert!(Firmware::new(FirmwareConfig::default(), Some(map.world()), bad).is_err());
}

#[test]
fn driving_into_a_wall_stops_at_contact_and_the_front_sensors_see_it() {
    let map = arena();
    let start = Pose::from_degrees(500.0, 300.0, 0.0);
    let mut c = Client::new(Firmware::new(exact(), Some(map.world()), start).unwrap());
    let n0 = values(&c.cmd("N"));
    // 385 mm to the wall ahead (rim to face): out of range; the side walls 185 mm away: faint.
    let base = khepera_sim::sensors::BASE;
    assert!([0, 2, 3, 4, 5, 7, 8].iter().all(|&i| n0[i] == base), "{n0:?}");
    assert!(n0[1] == n0[6] && n0[1] > base && n0[1] < 50, "{n0:?}");
    assert_eq!(&n0[9..], &[khepera_sim::sensors::GROUND; 2]);

    assert_eq!(c.cmd("D,l20000,l20000"), "d");
    c.wait(10_000_000);
    assert_eq!(c.log.collisions.len(), 1, "one collision, logged");
    assert_eq!(c.cmd("E"), "e,0,0", "stopped");
    let p = c.fw.pose();
    // Contact: the body disc (r = 65 mm) touches the wall face at x = 950 mm.
    assert!(p.x_mm <= 885.0 && p.x_mm > 884.0, "{p:?}");
    let n = values(&c.cmd("N"));
    assert!(n[3] > 1000 && n[4] > 1000, "front-left/right at contact: {n:?}");
    assert!(n[2] < n[3] && n[5] < n[4], "the 45° sensors see it farther away: {n:?}");
    assert!(n[8] == khepera_sim::sensors::BASE, "back: {n:?}");
    // Counters stopped with the body: they agree with the distance actually driven.
    let r = c.cmd("R");
    let l: f64 = r.split(',').nth(1).unwrap().parse().unwrap();
    let driven = l * khepera_sim::DriveParams::KHEPERA3.mm_per_pulse;
    assert!((driven - (p.x_mm - 500.0)).abs() < 0.05, "{driven} vs {}", p.x_mm - 500.0);

    // Backing off works; turning towards the wall in place is fine (a disc), driving on is not.
    assert_eq!(c.cmd("I,l0,l0"), "i");
    assert_eq!(c.cmd("F,l-1000,l-1000"), "f");
    c.wait_for_counts((-1000, -1000), 10_000_000);
    assert_eq!(c.log.collisions.len(), 1);
    assert_eq!(c.cmd("F,l0,l-2000"), "f");
    c.wait_for_counts((0, -2000), 10_000_000);
    assert_eq!(c.log.collisions.len(), 1);
}

#[test]
fn side_sensors_follow_the_heading() {
    let map = arena();
    // 80 mm from the top wall (y = 50), heading +x: the wall is on the robot's left (-y).
    let start = Pose::from_degrees(500.0, 50.0 + 65.0 + 15.0, 0.0);
    let mut c = Client::new(Firmware::new(exact(), Some(map.world()), start).unwrap());
    let n = values(&c.cmd("N"));
    assert!(n[1] > 800, "left 90 sees the wall 15 mm away: {n:?}");
    assert!(n[6] == khepera_sim::sensors::BASE, "right 90 sees nothing: {n:?}");
    assert!(n[0] > khepera_sim::sensors::BASE && n[2] > khepera_sim::sensors::BASE, "{n:?}");
}

#[test]
fn trace_samples_every_20_ms_while_moving_and_at_the_end_of_a_move() {
    let mut c =
        Client::new(Firmware::new(FirmwareConfig::default(), None, Pose::default()).unwrap());
    assert_eq!(c.cmd("F,l2764,l2764"), "f");
    c.wait_for_counts((2764, 2764), 10_000_000);
    let poses = &c.log.poses;
    assert_eq!(poses[0].0, 0, "the start");
    let last = poses.last().unwrap();
    assert!((last.1.x_mm - 128.8).abs() < 0.05, "end of the move: {:?}", last.1);
    let gaps: Vec<u64> = poses.windows(2).map(|w| w[1].0 - w[0].0).collect();
    assert!(gaps[1..gaps.len() - 1].iter().all(|&g| g == 20_000), "{gaps:?}");
    assert!(*gaps.last().unwrap() <= 20_000);
    assert!(poses.len() > 40, "{} samples", poses.len());
}
