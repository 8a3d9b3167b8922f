//! What a model step with its collision check costs where a coverage path spends its time:
//! right along a wall, and in the open, on a fine map (the body is 65 px across at 2 mm/px).
//! `cargo bench -p khepera-sim --bench collision`; the behaviour of the same drives (no
//! collision, the distance driven) is tested in tests/perf_collision.rs.

use divan::Bencher;
use khepera_sim::map::MapImage;
use khepera_sim::{Firmware, FirmwareConfig, Pose};

fn main() {
    divan::main();
}

/// A 640 x 640 px room at 2 mm/px with 4 px walls.
fn room() -> MapImage {
    let (w, h) = (640, 640);
    let g: Vec<u8> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if x < 4 || y < 4 || x >= w - 4 || y >= h - 4 {
                0
            } else {
                255
            }
        })
        .collect();
    MapImage::from_grey(w, h, &g, 2.0).unwrap()
}

/// One simulated second (1 000 model steps) of driving straight from `start`.
fn drive(bencher: Bencher, start: Pose) {
    let map = room();
    bencher
        .with_inputs(|| {
            let mut fw =
                Firmware::new(FirmwareConfig::default(), Some(map.world()), start).unwrap();
            let mut out = [0u8; 64];
            let _ = fw.poll(0, b"D,l15000,l15000\n", &mut out, &mut ());
            fw
        })
        .bench_local_values(|mut fw| {
            fw.advance(1_000_000, &mut ());
            fw
        });
}

/// 0.2 mm off the top wall (inner face at y = 8 mm), heading +x.
#[divan::bench]
fn along_a_wall(bencher: Bencher) {
    drive(bencher, Pose::from_degrees(100.0, 8.0 + 65.2, 0.0));
}

/// In the middle of the room.
#[divan::bench]
fn in_the_open(bencher: Bencher) {
    drive(bencher, Pose::from_degrees(100.0, 600.0, 0.0));
}
