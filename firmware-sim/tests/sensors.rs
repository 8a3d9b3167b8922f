//! IR and ultrasound readings against the map: ranges, units, enabled transducers, the time a
//! measurement takes, and seeded noise of the stated size.

mod common;

use common::Client;
use khepera_sim::map::MapImage;
use khepera_sim::sensors::{self, US_MAX_MM, US_MIN_MM, US_NOISE_MM, US_NOISE_REL};
use khepera_sim::{Firmware, FirmwareConfig, Pose};

/// 1000 x 600 px at 5 mm/px (5 m x 3 m), walls 10 px thick: free inside [50, 4950] x
/// [50, 2950] mm.
fn hall() -> MapImage {
    let (w, h) = (1000, 600);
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

/// The echo distance in cm of a `g` reply, `None` without echo.
fn echo_cm(reply: &str) -> Option<u32> {
    let f: Vec<&str> = reply.split(',').collect();
    assert_eq!((f[0], f.len()), ("g", 18), "{reply}");
    (f[1] != "0").then(|| f[2].parse().unwrap())
}

fn robot(map: &MapImage, pose: Pose, noise: bool, seed: u64) -> Client<'_> {
    let cfg = FirmwareConfig { sensor_noise: noise, noise_seed: seed, ..FirmwareConfig::default() };
    Client::new(Firmware::new(cfg, Some(map.world()), pose).unwrap())
}

#[test]
fn only_enabled_transducers_measure_and_each_takes_its_listening_window() {
    let map = hall();
    // Facing +x, 1 m from the top wall (on the left), 2 m from the right-hand wall ahead.
    let mut c = robot(&map, Pose::from_degrees(2950.0, 1050.0, 0.0), false, 0);
    // Power-on: the front transducer only (manual, configuration value 0).
    let t0 = c.now;
    let front = echo_cm(&c.cmd("G,3")).expect("front echo");
    assert!(c.now - t0 >= sensors::US_MEASURE_US, "a measurement takes its window");
    // 4950 - 2950 - 65 (the transducer on the rim) = 1935 mm.
    assert_eq!(front, 194);
    assert_eq!(echo_cm(&c.cmd("G,1")), None, "left 90 is off at power-on");
    assert_eq!(c.cmd("C,0,d31"), "c");
    // Left 90 (-y): 1050 - 50 - 65 = 935 mm; right 90: 2950 - 1050 - 65 = 1835 mm.
    assert_eq!(echo_cm(&c.cmd("G,1")), Some(94));
    assert_eq!(echo_cm(&c.cmd("G,5")), Some(184));
    // The left 45° transducer sits 65 sin 45° mm nearer the top wall than the centre; its
    // beam's nearest ray to the wall is the cone's edge, 30° off the wall's normal.
    let l45 = echo_cm(&c.cmd("G,2")).unwrap();
    let to_wall = 1050.0 - 50.0 - 65.0 * (45f64).to_radians().sin();
    let want = to_wall / (30f64).to_radians().cos() / 10.0;
    assert!((l45 as f64 - want).abs() <= 1.0, "{l45} vs {want}");
}

#[test]
fn echoes_only_between_20_cm_and_4_m() {
    let map = hall();
    // The right-hand wall 150 mm from the front transducer: too near for an echo.
    let near = Pose::from_degrees(4950.0 - 65.0 - 150.0, 1500.0, 0.0);
    let mut c = robot(&map, near, false, 0);
    assert_eq!(echo_cm(&c.cmd("G,3")), None, "{}", US_MIN_MM);
    // Facing -x from 4.5 m: the left wall is beyond 4 m.
    let far = Pose::from_degrees(50.0 + 65.0 + 4100.0, 1500.0, 180.0);
    let mut c = robot(&map, far, false, 0);
    assert_eq!(echo_cm(&c.cmd("G,3")), None, "{}", US_MAX_MM);
    let inside = Pose::from_degrees(50.0 + 65.0 + 3900.0, 1500.0, 180.0);
    let mut c = robot(&map, inside, false, 0);
    assert_eq!(echo_cm(&c.cmd("G,3")), Some(390));
}

#[test]
fn ir_sees_2_to_20_cm() {
    let map = hall();
    let n = |rim_mm: f64| {
        // Facing the top wall (heading -90°) with the front sensors `rim_mm` from it: the
        // front-left/right sensors look 10° off the axis.
        let p = Pose::from_degrees(2500.0, 50.0 + 65.0 + rim_mm, -90.0);
        let mut c = robot(&map, p, false, 0);
        let r = c.cmd("N");
        r.split(',').nth(4).unwrap().parse::<u16>().unwrap()
    };
    assert_eq!(n(10.0), sensors::MAX, "saturated nearer than 2 cm");
    assert!(n(60.0) > 200 && n(60.0) < sensors::MAX);
    assert!(n(150.0) > sensors::BASE);
    assert_eq!(n(250.0), sensors::BASE, "nothing beyond 20 cm");
}

#[test]
fn noise_is_seeded_and_of_the_stated_size() {
    let map = hall();
    let pose = Pose::from_degrees(2950.0, 1050.0, 0.0);
    let readings = |seed| {
        let mut c = robot(&map, pose, true, seed);
        (0..200).map(|_| echo_cm(&c.cmd("G,3")).unwrap() as f64).collect::<Vec<_>>()
    };
    assert_eq!(readings(4), readings(4), "same seed, same noise");
    assert_ne!(readings(4), readings(5));
    let r = readings(4);
    let n = r.len() as f64;
    let mean = r.iter().sum::<f64>() / n;
    let sd = (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    // 1935 mm: sigma = 5 mm + 0.5 % = 14.7 mm, plus the rounding to cm (1/12 cm²).
    let want = ((US_NOISE_MM + US_NOISE_REL * 1935.0).powi(2) / 100.0 + 1.0 / 12.0).sqrt();
    assert!((mean - 193.5).abs() < 4.0 * want / n.sqrt(), "{mean}");
    assert!((sd - want).abs() < 4.0 * want / (2.0 * n).sqrt(), "{sd} vs {want}");
}
