//! Build script of the MCU images: the map and the memory map are chosen at build time.
//!
//! - The maps: one image per `src/bin/plan_<stem>.rs`, planning `../maps/<stem>.png`. Each map
//!   is decoded here into the planner's free-space bit plane (rows of `u64` words, bit = 1 free,
//!   little-endian bytes in `$OUT_DIR/<stem>.bin`) by the rule `isoc plan` reads a grey image
//!   with: free when the luma is at least 128. Only 8-bit grey PNGs without transparency are
//!   accepted (the paper's maps are); anything else is refused rather than read another way.
//!   `$OUT_DIR/maps.rs` has a module per map with its size, name, obstacle-run count (the core's
//!   own count, which sizes the workspace as the host sizes it), the runs of its coverable set
//!   and region, of its sure planes and its boundary pieces (`isoc_core::plan::step_a_counts`:
//!   the core's Step A of the map for the images' robot and parameters, in a host workspace;
//!   they size the run-length planes and the pieces' region) and bytes.
//! - `ISOC_MCU_MEMORY`: `mps2` (default: the MPS2 AN385/AN386 boards QEMU models, code in ZBT
//!   SSRAM1, data in SSRAM2/3, 4 MiB each) or `stm32f405` (1 MiB flash, 128 KiB SRAM, 64 KiB CCM
//!   holding the stack: the link fails when the statics do not fit).
//! - `ISOC_MCU_SURE_PLANES`: `1` (default: the sure planes as run-length rows,
//!   `WorkspaceLayout::with_sure_runs`) or `0`: the plan images' workspace without the sure
//!   planes (`WorkspaceLayout::without_sure_planes`: 12 KiB less for 640 x 640, the same plan
//!   in about twice the instructions; `map::SURE_PLANES`).
//!
//! The `.x` files in `memory/` become `$OUT_DIR/memory.x`, which cortex-m-rt's `link.x` includes.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

use isoc_core::grid::bitplane::{plane_words, BitPlane};
use isoc_core::grid::obstacles::{count_obstacle_runs, SureRuns};
use isoc_core::plan::{step_a_counts, PlanParams, StepACounts};
use isoc_core::workspace::{PlaneRuns, Workspace, WorkspaceLayout};

/// Luma at or above which a pixel is free (`isoc_host::maps::FREE_THRESHOLD`).
const FREE_THRESHOLD: u8 = 128;
/// The images' robot width, px (`isoc_mcu::image::ROBOT_WIDTH_PX`).
const ROBOT_WIDTH_PX: f32 = 17.0;

fn main() {
    println!("cargo:rerun-if-env-changed=ISOC_MCU_MEMORY");
    println!("cargo:rerun-if-env-changed=ISOC_MCU_SURE_PLANES");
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
    // The STM32F405 puts the waypoint buffer into its CCM (`.ccmbss`, see memory/stm32f405.x).
    println!("cargo::rustc-check-cfg=cfg(isoc_ccm)");
    if memory == "stm32f405" {
        println!("cargo:rustc-cfg=isoc_ccm");
    }

    // The maps: one image per `src/bin/plan_<stem>.rs`, `<stem>` a file of ../maps/.
    let bins = manifest.join("src").join("bin");
    println!("cargo:rerun-if-changed={}", bins.display());
    let mut stems: Vec<String> = fs::read_dir(&bins)
        .expect("src/bin")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|n| Some(n.strip_prefix("plan_")?.strip_suffix(".rs")?.to_string()))
        .collect();
    stems.sort();
    let sure = match env::var("ISOC_MCU_SURE_PLANES").as_deref() {
        Err(_) | Ok("1") => true,
        Ok("0") => false,
        Ok(other) => fail(&format!("ISOC_MCU_SURE_PLANES={other}: 0 or 1")),
    };
    let mut rs = format!(
        "/// Name of the memory map linked against (`ISOC_MCU_MEMORY`).\n\
         pub const MEMORY: &str = {memory:?};\n\
         /// The plan images' workspace has the sure planes (`ISOC_MCU_SURE_PLANES`).\n\
         pub const SURE_PLANES: bool = {sure};\n"
    );
    for stem in &stems {
        let path = manifest.join("..").join("maps").join(format!("{stem}.png"));
        println!("cargo:rerun-if-changed={}", path.display());
        let (width, height, words) = read_map(&path).unwrap_or_else(|e| fail(&e));
        let plane = BitPlane::new(width, height, &words).expect("plane");
        let runs = count_obstacle_runs(&plane);
        let counts = step_a_of(&plane).unwrap_or_else(|e| fail(&e));
        let (PlaneRuns { coverable, region }, pieces) = (counts.runs, counts.boundary_pieces);
        let SureRuns { clear, blocked } = counts.sure.unwrap_or_else(|| fail("no sure planes"));
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let bin = out.join(format!("{stem}.bin"));
        fs::write(&bin, bytes).expect("write the map's plane");
        rs += &format!(
            "/// The map `{stem}` ({width} x {height} px, {runs} obstacle runs).\n\
             #[allow(non_snake_case)]\n\
             pub mod m{stem} {{\n\
             \x20   /// File stem of the map.\n\
             \x20   pub const NAME: &str = {stem:?};\n\
             \x20   /// Width, px.\n\
             \x20   pub const WIDTH: usize = {width};\n\
             \x20   /// Height, px.\n\
             \x20   pub const HEIGHT: usize = {height};\n\
             \x20   /// Obstacle runs (`isoc_core::grid::obstacles::count_obstacle_runs`).\n\
             \x20   pub const RUNS: usize = {runs};\n\
             \x20   /// Runs of the coverable set and of the region (`isoc_core::plan::step_a_counts`).\n\
             \x20   pub const PLANE_RUNS: isoc_core::workspace::PlaneRuns =\n\
             \x20       isoc_core::workspace::PlaneRuns {{ coverable: {coverable}, region: {region} }};\n\
             \x20   /// Runs of the sure planes (`isoc_core::plan::step_a_counts`).\n\
             \x20   pub const SURE_RUNS: isoc_core::grid::obstacles::SureRuns =\n\
             \x20       isoc_core::grid::obstacles::SureRuns {{ clear: {clear}, blocked: {blocked} }};\n\
             \x20   /// Boundary pieces of the region (`isoc_core::plan::step_a_counts`).\n\
             \x20   pub const BOUNDARY_PIECES: usize = {pieces};\n\
             \x20   /// The free-space plane's little-endian bytes.\n\
             \x20   pub const BYTES: &[u8] = include_bytes!({bin:?});\n\
             }}\n"
        );
    }
    fs::write(out.join("maps.rs"), rs).expect("write maps.rs");
}

/// The runs of the coverable set and of the region and the boundary pieces the images' plan
/// of `map` makes (the core's own Step A, in `isoc plan`'s workspace for the map).
fn step_a_of(map: &BitPlane) -> Result<StepACounts, String> {
    let layout = WorkspaceLayout::for_map(map.width(), map.height(), ROBOT_WIDTH_PX);
    let mut arena = vec![0u64; layout.arena_words()];
    let params = PlanParams { robot_width_px: ROBOT_WIDTH_PX, ..PlanParams::default() };
    Workspace::new(&layout, &mut arena)
        .and_then(|mut ws| step_a_counts(map, &params, &mut ws))
        .map_err(|e| format!("Step A of the map: {e}"))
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
