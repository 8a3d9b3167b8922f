//! Plans the maps given on the command line (PNG, white free) and prints figures and timings:
//! `cargo run --release -p isoc-core --example plan_maps -- [--approach NAME] [--repeat N] MAP...`
//!
//! `--fingerprint` instead plans every map with every approach and both objectives (turn cost 0
//! and 5.8 px per radian, the default coverage goal) once and prints, per plan, the angle and
//! length bits, the waypoint count and an FNV-1a hash of every waypoint's `f32` bits and leg
//! kind (a plan that fails: its error): two trees plan identically when their fingerprints are
//! equal line by line. With
//! `--approach NAME`, only that approach (both objectives).
//!
//! `--mcu`: in the Cortex-M images' layout instead of `isoc plan`'s (the lean router, the lean
//! waypoint output, the coverable set, the region and the sure planes as run-length rows, no
//! block index of the obstacle runs, the boundary pieces counted; embedded/README.md); with `--no-sure-planes` too, without the sure
//! planes (the images' `ISOC_MCU_SURE_PLANES=0`): its fingerprints must equal the default
//! layout's.

use std::process::ExitCode;
use std::time::Instant;

use isoc_core::error::Buffer;
use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::plan::{plan, step_a_counts, Approach, LegKind, PlanParams, Shortfall, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};

/// `println!` that ends the process quietly when stdout is closed (`plan_maps ... | head`), as
/// a pipe's writer ends by SIGPIPE, instead of panicking.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(141);
        }
    }};
}

const USAGE: &str =
    "usage: plan_maps [--approach NAME] [--repeat N] [--angle DEG] [--fingerprint] \
[--mcu [--no-sure-planes]] MAP.png...";

/// The command line: the maps and how to plan them.
struct Options {
    maps: Vec<String>,
    approach: Approach,
    only: Option<Approach>,
    repeat: usize,
    angle: Option<f32>,
    fingerprint: bool,
    mcu: bool,
    sure: bool,
}

/// Reads the command line; `Ok(None)` for `--help`.
fn options(args: impl Iterator<Item = String>) -> Result<Option<Options>, String> {
    let mut o = Options {
        maps: Vec::new(),
        approach: Approach::Auto,
        only: None,
        repeat: 5,
        angle: None,
        fingerprint: false,
        mcu: false,
        sure: true,
    };
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| format!("{name} needs a value"));
        match a.as_str() {
            "-h" | "--help" => return Ok(None),
            "--approach" => {
                let v = value("--approach")?;
                o.approach = Approach::from_name(&v).ok_or_else(|| {
                    let names: Vec<&str> = Approach::ALL.iter().map(|a| a.name()).collect();
                    format!("--approach {v:?}: not one of {}", names.join(", "))
                })?;
                o.only = Some(o.approach);
            }
            "--repeat" => {
                let v = value("--repeat")?;
                o.repeat = v.parse().ok().filter(|&n| n > 0).ok_or_else(|| {
                    format!("--repeat {v:?}: a whole number of plans, at least 1")
                })?;
            }
            "--angle" => {
                let v = value("--angle")?;
                let deg = v.parse::<f32>().ok().filter(|d| d.is_finite());
                o.angle = Some(deg.ok_or_else(|| format!("--angle {v:?}: degrees, a number"))?);
            }
            "--fingerprint" => o.fingerprint = true,
            "--mcu" => o.mcu = true,
            "--no-sure-planes" => o.sure = false,
            f if f.starts_with('-') => return Err(format!("unknown option {f:?}")),
            _ => o.maps.push(a),
        }
    }
    if o.maps.is_empty() {
        return Err("no map given".into());
    }
    Ok(Some(o))
}

fn main() -> ExitCode {
    match options(std::env::args().skip(1)) {
        Ok(Some(o)) => match run(&o) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("plan_maps: {e}");
                ExitCode::FAILURE
            }
        },
        Ok(None) => {
            out!("{USAGE}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("plan_maps: {e}\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

/// The map at `path` as a bit plane's words (white free), with its size.
fn load(path: &str) -> Result<(Vec<u64>, usize, usize), String> {
    let img = image::open(path).map_err(|e| format!("{path}: {e}"))?.to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words)
        .ok_or_else(|| format!("{path}: {w} x {h} px is no map"))?;
    for (x, y, px) in img.enumerate_pixels() {
        p.set(x as i32, y as i32, px.0[0] >= 128);
    }
    Ok((words, w, h))
}

fn run(o: &Options) -> Result<(), String> {
    if o.fingerprint {
        // every map's lines, then the first map that failed
        let mut first_error = None;
        for path in &o.maps {
            if let Err(e) = fingerprints(path, o.mcu.then_some(o.sure), o.only) {
                eprintln!("plan_maps: {e}");
                first_error.get_or_insert(e);
            }
        }
        return first_error.map_or(Ok(()), Err);
    }
    if std::env::var("LAYOUT").is_ok() {
        layout_report(640, 640);
        layout_report(4000, 4000);
    }
    let mut params =
        PlanParams { approach: o.approach, angle_deg: o.angle, ..PlanParams::default() };
    if let Ok(g) = std::env::var("GOAL") {
        params.coverage_goal_pct = g.parse().map_err(|_| format!("GOAL {g:?}: a percentage"))?;
    }
    let mut medians = Vec::new();
    for path in &o.maps {
        let (words, w, h) = load(path)?;
        let map =
            BitPlane::new(w, h, &words).ok_or_else(|| format!("{path}: {w} x {h} px is no map"))?;
        let layout = layout_of(&map, o.mcu.then_some(o.sure))?;
        let mut arena = vec![0u64; layout.arena_words()];
        let mut out = vec![Waypoint::default(); layout.max_waypoints];
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..o.repeat {
            let mut ws = Workspace::new(&layout, &mut arena).map_err(|e| format!("{path}: {e}"))?;
            let t = Instant::now();
            let s = plan(&map, &params, &mut ws, &mut out).map_err(|e| format!("{path}: {e}"))?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
            last = Some(s);
        }
        times.sort_by(f64::total_cmp);
        let med = times[times.len() / 2];
        medians.push(med);
        let Some(s) = last else { continue };
        let ideal = (s.stats.coverable_px as f32 - std::f32::consts::PI * 72.25) / 17.0;
        out!(
            "{:<40} {:<10} angle {:6.1} len {:8.0} eff {:.3} cov {:6.2}% items {:4}+{:<4} median {:7.2} ms  ws {} B",
            path, o.approach.name(), s.angle_rad.to_degrees(), s.stats.length_px, ideal / s.stats.length_px,
            s.stats.coverage_pct, s.stats.main_segments, s.stats.extra_targets, med, layout.bytes()
        );
    }
    medians.sort_by(f64::total_cmp);
    if !medians.is_empty() {
        out!("median of medians: {:.2} ms", medians[medians.len() / 2]);
    }
    Ok(())
}

/// FNV-1a over 32-bit words.
fn fnv(h: u64, v: u32) -> u64 {
    v.to_le_bytes().iter().fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// One fingerprint line per approach and objective of the map at `path` (see the module docs).
fn fingerprints(path: &str, mcu: Option<bool>, only: Option<Approach>) -> Result<(), String> {
    let (words, w, h) = load(path)?;
    let map =
        BitPlane::new(w, h, &words).ok_or_else(|| format!("{path}: {w} x {h} px is no map"))?;
    let layout = layout_of(&map, mcu)?;
    let mut arena = vec![0u64; layout.arena_words()];
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let name = std::path::Path::new(path)
        .file_stem()
        .map_or(path.into(), |n| n.to_string_lossy().to_string());
    let mut failed = 0;
    for turn_cost in [0.0f32, 5.8] {
        for approach in Approach::ALL.into_iter().filter(|a| only.is_none_or(|o| o == *a)) {
            let params =
                PlanParams { approach, turn_cost_px_per_rad: turn_cost, ..PlanParams::default() };
            let mut ws = Workspace::new(&layout, &mut arena).map_err(|e| format!("{path}: {e}"))?;
            // a plan that fails is a line of its own (two layouts compare by their errors too)
            let s = match plan(&map, &params, &mut ws, &mut out) {
                Ok(s) => s,
                Err(e) => {
                    out!("{name} {:<10} turn {turn_cost:3.1} error: {e}", approach.name());
                    failed += 1;
                    continue;
                }
            };
            let mut hash = 0xcbf2_9ce4_8422_2325u64;
            for wp in &out[..s.waypoints] {
                hash = fnv(hash, wp.p.x.to_bits());
                hash = fnv(hash, wp.p.y.to_bits());
                hash = fnv(hash, u32::from(wp.leg == LegKind::Main));
            }
            // left out: unreachable, plus (named apart when there are any) over the router's budget
            let budget = s.stats.route_budget_exceeded;
            let mut skip = format!("{}", s.stats.skipped + budget);
            if budget > 0 {
                skip += &format!(" (budget {budget})");
            }
            if s.stats.shortfall != Shortfall::default() {
                skip += &format!(" shortfall {:?}", s.stats.shortfall);
            }
            out!(
                "{name} {:<10} turn {turn_cost:3.1} angle {:08x} len {:08x} ({:8.1} px) cov {:08x} wps {:5} items {:4}+{:<4} skip {skip} hash {hash:016x}",
                approach.name(),
                s.angle_rad.to_bits(),
                s.stats.length_px.to_bits(),
                s.stats.length_px,
                s.stats.coverage_pct.to_bits(),
                s.waypoints,
                s.stats.main_segments,
                s.stats.extra_targets,
            );
        }
    }
    if failed > 0 {
        return Err(format!("{path}: {failed} plans failed"));
    }
    Ok(())
}

/// `isoc plan`'s layout of `map` for a 17 px robot, or (`mcu`: `Some(sure planes)`) the
/// Cortex-M images' (the coverable set, the region and the sure planes as run-length rows and
/// the boundary pieces' region, their counts taken as `embedded/build.rs` takes them:
/// [`step_a_counts`], default parameters).
fn layout_of(map: &BitPlane, mcu: Option<bool>) -> Result<WorkspaceLayout, String> {
    let layout = WorkspaceLayout::for_map(map.width(), map.height(), 17.0);
    if let Some(sure) = mcu {
        let mut arena = vec![0u64; layout.arena_words()];
        let mut ws = Workspace::new(&layout, &mut arena).map_err(|e| e.to_string())?;
        let counts = step_a_counts(map, &PlanParams::default(), &mut ws)
            .map_err(|e| format!("Step A: {e}"))?;
        let lean = layout.with_lean_router().with_lean_waypoints().without_obstacle_blocks();
        let lean = if sure {
            lean.with_sure_runs(counts.sure.ok_or("the host layout has no sure planes")?)
        } else {
            lean.without_sure_planes()
        };
        // Step A builds the run planes as two bit planes across the workspace's tail (the items,
        // the visits and the order scratch): where the scratch alone is smaller (the larger
        // furnished maps), the planes stay bits here, a conservative test (no Cortex-M image
        // plans those maps)
        let planes_bytes = 2 * 8 * plane_words(map.width(), map.height());
        let lean = if lean.region_bytes(Buffer::Scratch) >= planes_bytes {
            lean.with_run_planes(counts.runs)
        } else {
            lean
        };
        Ok(lean.with_boundary_pieces(counts.boundary_pieces).with_lean_scratch())
    } else {
        Ok(layout)
    }
}

/// The workspace regions of a `w` x `h` map for a 17 px robot (`LAYOUT=1`).
fn layout_report(w: usize, h: usize) {
    let l = WorkspaceLayout::for_map(w, h, 17.0);
    out!("{w}x{h}: workspace {} B, waypoints {} B", l.bytes(), l.waypoint_bytes());
    for r in WorkspaceLayout::REGIONS {
        out!("  {:<36} {:>9} B", r.name(), l.region_bytes(r));
    }
}
