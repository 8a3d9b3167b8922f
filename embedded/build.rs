//! Build script of the MCU images: the map and the memory map are chosen at build time.
//!
//! - `ISOC_MCU_MAP`: the map image (a path, or a file stem of `../maps/`, e.g. `02_001__120x222`).
//!   It is decoded here into the planner's free-space bit plane (rows of `u64` words, bit = 1
//!   free, little-endian bytes in `$OUT_DIR/map.bin`) by the rule `isoc plan` reads a grey image
//!   with: free when the luma is at least 128. Only 8-bit grey PNGs without transparency are
//!   accepted (the paper's maps are); anything else is refused rather than read another way.
//!   `$OUT_DIR/map.rs` carries its size, name and obstacle-run count (the core's own count, which
//!   sizes the workspace as the host sizes it).
//! - `ISOC_MCU_MEMORY`: `mps2` (default: the MPS2 AN385/AN386 boards QEMU models, code in ZBT
//!   SSRAM1, data in SSRAM2/3, 4 MiB each) or `stm32f405` (1 MiB flash, 128 KiB SRAM, 64 KiB CCM
//!   holding the stack: the link fails when the statics do not fit).
//!
//! The `.x` files in `memory/` become `$OUT_DIR/memory.x`, which cortex-m-rt's `link.x` includes.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

use isoc_core::bitplane::{plane_words, BitPlane};
use isoc_core::obstacles::count_obstacle_runs;

/// Luma at or above which a pixel is free (`isoc_host::mapio::FREE_THRESHOLD`).
const FREE_THRESHOLD: u8 = 128;

fn main() {
    println!("cargo:rerun-if-env-changed=ISOC_MCU_MAP");
    println!("cargo:rerun-if-env-changed=ISOC_MCU_MEMORY");
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));

    let memory = env::var("ISOC_MCU_MEMORY").unwrap_or_else(|_| "mps2".into());
    let memory_x = manifest.join("memory").join(format!("{memory}.x"));
    println!("cargo:rerun-if-changed={}", memory_x.display());
    let text = fs::read_to_string(&memory_x).unwrap_or_else(|e| {
        fail(&format!("ISOC_MCU_MEMORY={memory}: cannot read {}: {e}", memory_x.display()))
    });
    fs::write(out.join("memory.x"), text).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());

    let Ok(map) = env::var("ISOC_MCU_MAP") else {
        fail("set ISOC_MCU_MAP to the map to embed (a PNG path or a stem of ../maps/)")
    };
    let path = if map.ends_with(".png") {
        PathBuf::from(&map)
    } else {
        manifest.join("..").join("maps").join(format!("{map}.png"))
    };
    println!("cargo:rerun-if-changed={}", path.display());
    let (width, height, words) = read_map(&path).unwrap_or_else(|e| fail(&e));
    let plane = BitPlane::new(width, height, &words).expect("plane");
    let runs = count_obstacle_runs(&plane);
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    fs::write(out.join("map.bin"), bytes).expect("write map.bin");
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map");
    let rs = format!(
        "/// File stem of the embedded map.\n\
         pub const MAP_NAME: &str = {stem:?};\n\
         /// Width of the embedded map, px.\n\
         pub const MAP_WIDTH: usize = {width};\n\
         /// Height of the embedded map, px.\n\
         pub const MAP_HEIGHT: usize = {height};\n\
         /// Obstacle runs of the map (`isoc_core::obstacles::count_obstacle_runs`).\n\
         pub const MAP_RUNS: usize = {runs};\n\
         /// Name of the memory map linked against.\n\
         pub const MEMORY: &str = {memory:?};\n"
    );
    fs::write(out.join("map.rs"), rs).expect("write map.rs");
}

fn fail(msg: &str) -> ! {
    eprintln!("isoc-mcu build: {msg}");
    std::process::exit(1);
}

/// The free-space plane of an 8-bit grey PNG: `(width, height, words)`.
fn read_map(path: &Path) -> Result<(usize, usize, Vec<u64>), String> {
    let file = fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info().map_err(|e| format!("{}: {e}", path.display()))?;
    let info = reader.info();
    if info.color_type != png::ColorType::Grayscale
        || info.bit_depth != png::BitDepth::Eight
        || info.trns.is_some()
    {
        return Err(format!(
            "{}: {:?} {:?}{}: only 8-bit grey PNGs without transparency are embedded",
            path.display(),
            info.color_type,
            info.bit_depth,
            if info.trns.is_some() { " with tRNS" } else { "" }
        ));
    }
    let (width, height) = (info.width as usize, info.height as usize);
    let mut buf = vec![0u8; reader.output_buffer_size().ok_or("image too large")?];
    let frame = reader.next_frame(&mut buf).map_err(|e| format!("{}: {e}", path.display()))?;
    let stride = frame.line_size;
    let wpr = width.div_ceil(64);
    let mut words = vec![0u64; plane_words(width, height)];
    for y in 0..height {
        for x in 0..width {
            if buf[y * stride + x] >= FREE_THRESHOLD {
                words[y * wpr + x / 64] |= 1u64 << (x % 64);
            }
        }
    }
    Ok((width, height, words))
}
