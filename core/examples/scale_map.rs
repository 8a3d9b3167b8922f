//! Scales a map (PNG, white free) to a given size by nearest neighbour, for the planning-speed
//! figures of large maps (docs/bench.md: a furnished plan scaled to 4000 x 4000) without
//! committing a large file:
//! `cargo run --release -p isoc-core --example scale_map -- IN.png WIDTH HEIGHT OUT.png`.
//!
//! Output pixel `(x, y)` is input pixel `(x * w / W, y * h / H)` (integer division), thresholded
//! at 128 as the planner reads it: every wall stays a wall, scaled.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, width, height, output] = args.as_slice() else {
        eprintln!("usage: scale_map IN.png WIDTH HEIGHT OUT.png");
        return ExitCode::from(2);
    };
    let (Ok(nw), Ok(nh)) = (width.parse::<u32>(), height.parse::<u32>()) else {
        eprintln!("scale_map: WIDTH and HEIGHT must be whole numbers");
        return ExitCode::from(2);
    };
    if nw == 0 || nh == 0 {
        eprintln!("scale_map: WIDTH and HEIGHT must be positive");
        return ExitCode::from(2);
    }
    let img = match image::open(input) {
        Ok(i) => i.to_luma8(),
        Err(e) => {
            eprintln!("scale_map: {input}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (w, h) = (u64::from(img.width()), u64::from(img.height()));
    let out = image::GrayImage::from_fn(nw, nh, |x, y| {
        let sx = (u64::from(x) * w / u64::from(nw)) as u32;
        let sy = (u64::from(y) * h / u64::from(nh)) as u32;
        image::Luma([if img.get_pixel(sx, sy).0[0] >= 128 { 255 } else { 0 }])
    });
    if let Err(e) = out.save(output) {
        eprintln!("scale_map: {output}: {e}");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
