//! The collision check where a coverage path spends its time: right along a wall, and in the
//! open, on a fine map (the body is 65 px in diameter here). What a step costs is measured by
//! the benchmark `cargo bench -p khepera-sim --bench collision`, not here (no timed tests).

use khepera_sim::map::MapImage;
use khepera_sim::{Firmware, FirmwareConfig, Pose};

/// A 640 x 640 px room at 2 mm/px with 4 px walls, and 10 s of driving straight along +x at
/// speed 15000 from `start`; `check` sees the firmware after it.
fn drive_10_s(start: Pose, check: impl FnOnce(&Firmware)) {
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
    let mut fw = Firmware::new(FirmwareConfig::default(), Some(map.world()), start).unwrap();
    let mut out = [0u8; 64];
    let _ = fw.poll(0, b"D,l15000,l15000\n", &mut out, &mut ());
    // 10 s of simulated time = 10 000 model steps with a collision check each.
    fw.advance(10_000_000, &mut ());
    check(&fw);
}

#[test]
fn driving_along_a_wall_0_2_mm_off_it_touches_nothing() {
    // 0.2 mm off the top wall (inner face at y = 8 mm), heading +x: parallel to it, never closer.
    drive_10_s(Pose::from_degrees(100.0, 8.0 + 65.2, 0.0), |fw| {
        assert_eq!(fw.stats().collisions, 0);
        assert!(fw.pose().x_mm > 1_000.0, "{:?}", fw.pose());
    });
}

#[test]
fn driving_in_the_open_touches_nothing() {
    drive_10_s(Pose::from_degrees(100.0, 600.0, 0.0), |fw| {
        assert_eq!(fw.stats().collisions, 0);
        assert!(fw.pose().x_mm > 1_000.0, "{:?}", fw.pose());
    });
}
