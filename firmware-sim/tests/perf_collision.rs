//! Collision checks stay cheap where a coverage path spends its time: right along a wall, on a
//! fine map (the body is 65 px in diameter here).

use khepera_sim::map::MapImage;
use khepera_sim::{Firmware, FirmwareConfig, Pose};
use std::time::Instant;

#[test]
fn driving_along_a_wall_on_a_fine_map_is_fast() {
    let (w, h) = (640, 640);
    let mut g = vec![255u8; w * h];
    for y in 0..h {
        for x in 0..w {
            if x < 4 || y < 4 || x >= w - 4 || y >= h - 4 {
                g[y * w + x] = 0;
            }
        }
    }
    let map = MapImage::from_grey(w, h, &g, 2.0).unwrap();
    // 0.2 mm off the top wall (inner face at y = 8 mm), heading +x.
    let start = Pose::from_degrees(100.0, 8.0 + 65.2, 0.0);
    let mut fw = Firmware::new(FirmwareConfig::default(), Some(map.world()), start).unwrap();
    let mut out = [0u8; 64];
    let _ = fw.poll(0, b"D,l15000,l15000\n", &mut out, &mut ());
    let t = Instant::now();
    // 10 s of simulated time = 10 000 model steps with a collision check each.
    fw.advance(10_000_000, &mut ());
    let took = t.elapsed();
    assert_eq!(fw.stats().collisions, 0);
    assert!(fw.pose().x_mm > 1_000.0, "{:?}", fw.pose());
    eprintln!("10 s along a wall at 2 mm/px: {took:?}");
    assert!(took.as_secs_f64() < 2.0, "{took:?}");
}

#[test]
fn driving_in_the_open_is_fast() {
    let (w, h) = (640, 640);
    let mut g = vec![255u8; w * h];
    for y in 0..h {
        for x in 0..w {
            if x < 4 || y < 4 || x >= w - 4 || y >= h - 4 {
                g[y * w + x] = 0;
            }
        }
    }
    let map = MapImage::from_grey(w, h, &g, 2.0).unwrap();
    let start = Pose::from_degrees(100.0, 600.0, 0.0);
    let mut fw = Firmware::new(FirmwareConfig::default(), Some(map.world()), start).unwrap();
    let mut out = [0u8; 64];
    let _ = fw.poll(0, b"D,l15000,l15000\n", &mut out, &mut ());
    let t = Instant::now();
    fw.advance(10_000_000, &mut ());
    let took = t.elapsed();
    eprintln!("10 s in the open at 2 mm/px: {took:?}");
    assert!(took.as_secs_f64() < 2.0, "{took:?}");
}
