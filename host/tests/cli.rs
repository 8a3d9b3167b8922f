//! `isoc plan` end to end: the built binary on the paper's maps (checked by the independent
//! checker) and on bad inputs (clear message, non-zero exit, no panic).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::{GrayImage, Luma};
use isoc_host::checker;
use isoc_host::maps;
use isoc_host::planfile::{Leg, PlanFile};

const ROBOT_PX: f64 = 17.0;
/// The checker and the core may differ by this much coverage (percentage points).
const AGREEMENT_PCT: f64 = 0.2;
/// Coverage every map must reach, by the independent checker (the planner aims at 99.6 %).
const FLOOR_COVERAGE_PCT: f64 = 99.5;

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn maps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

/// Asserts a failure with exit `code` whose message contains every one of `needles`, and no
/// panic.
fn assert_fails(o: &Output, code: i32, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}\nstdout: {}", stdout(o));
    assert!(err.starts_with("error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected {n:?} in: {err}");
    }
}

/// Plans `map` at 17 px, returns the plan file (as typed and as raw JSON) and the checker's
/// report.
fn plan_and_check(
    map: &Path,
    extra: &[&str],
) -> (PlanFile, serde_json::Value, checker::CheckReport) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.json");
    let mut args =
        vec!["plan", map.to_str().unwrap(), "--robot-width", "17px", "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = isoc(&args);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let line = stdout(&o);
    assert!(
        line.contains("plan: ") && line.contains("coverage") && line.contains("unreachable"),
        "{line}"
    );
    let raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let plan = PlanFile::load(&out).unwrap();
    let m = maps::load(map).unwrap();
    let rep = checker::check(&m, plan.robot_width_px, plan.margin_px, &plan.points_px());
    (plan, raw, rep)
}

fn assert_all_fields(raw: &serde_json::Value) {
    for key in [
        "version",
        "approach",
        "objective",
        "angle_deg",
        "robot_width_px",
        "margin_px",
        "coverage_goal_pct",
        "resolution_mm_per_px",
        "map",
        "start_px",
        "start_heading_deg",
        "waypoints_px",
        "waypoints_mm",
        "legs",
        "stats",
        "frame",
        "origin",
        "unknown_cells",
        "start_m",
        "start_yaw_deg",
        "waypoints_m",
    ] {
        assert!(raw.get(key).is_some(), "plan.json lacks {key}");
    }
    assert_eq!(raw["frame"], "map");
    assert!(raw.get("missions").is_none(), "a single-region plan has no missions");
    // An image map: origin 0, y up from the bottom edge.
    assert_eq!(raw["origin"], serde_json::json!([0.0, 0.0, 0.0]));
    let (px, m) = (&raw["waypoints_px"][0], &raw["waypoints_m"][0]);
    let (res, h) = (
        raw["resolution_mm_per_px"].as_f64().unwrap() / 1000.0,
        raw["map"]["height"].as_f64().unwrap(),
    );
    assert!((m[0].as_f64().unwrap() - px[0].as_f64().unwrap() * res).abs() < 1e-6);
    assert!((m[1].as_f64().unwrap() - (h - px[1].as_f64().unwrap()) * res).abs() < 1e-6);
    for key in ["path", "width", "height"] {
        assert!(raw["map"].get(key).is_some(), "plan.json lacks map.{key}");
    }
    for key in [
        "length_px",
        "length_mm",
        "main_length_px",
        "aux_length_px",
        "coverage_pct",
        "coverable_px",
        "covered_px",
        "unreachable_px",
        "turns",
        "turning_deg",
        "main_segments",
        "regions",
        "plan_ms",
        "workspace_bytes",
    ] {
        assert!(raw["stats"].get(key).is_some(), "plan.json lacks stats.{key}");
    }
    assert_eq!(raw["version"], 1);
}

fn check_map(name: &str) {
    let map = maps_dir().join(name);
    let (plan, raw, rep) = plan_and_check(&map, &[]);
    assert_all_fields(&raw);
    let m = maps::load(&map).unwrap();
    assert_eq!((plan.map.width as usize, plan.map.height as usize), (m.width(), m.height()));
    assert_eq!(plan.robot_width_px, ROBOT_PX);
    assert_eq!(plan.legs.len() + 1, plan.waypoints_px.len());
    assert!(plan.legs.contains(&Leg::Main) && plan.stats.main_segments > 0);
    // The independent checker: no collision, and the same coverage as the core.
    assert!(
        rep.collision_free(),
        "{name}: {} violations, e.g. {:?}",
        rep.violation_count,
        rep.violations.first()
    );
    assert!(rep.start_in_cspace, "{name}: start not in the c-space");
    let d = (rep.coverage_pct - plan.stats.coverage_pct).abs();
    assert!(
        d <= AGREEMENT_PCT,
        "{name}: checker {:.3} % vs core {:.3} %",
        rep.coverage_pct,
        plan.stats.coverage_pct
    );
    let coverable_d = (rep.coverable_px as f64 - plan.stats.coverable_px as f64).abs();
    assert!(
        coverable_d <= rep.coverable_px as f64 * AGREEMENT_PCT / 100.0,
        "{name}: coverable {} (checker) vs {} (core)",
        rep.coverable_px,
        plan.stats.coverable_px
    );
    let sum: f64 =
        plan.waypoints_px.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
    assert!(
        (sum - plan.stats.length_px).abs() <= 0.01 * sum + 1.0,
        "{name}: length {sum} vs {}",
        plan.stats.length_px
    );
    assert!(
        rep.coverage_pct >= FLOOR_COVERAGE_PCT,
        "{name}: coverage {:.3} % < {FLOOR_COVERAGE_PCT} %",
        rep.coverage_pct
    );
    eprintln!(
        "{name}: coverage {:.2} % (checker {:.2} %), length {:.0} px",
        plan.stats.coverage_pct, rep.coverage_pct, plan.stats.length_px
    );
}

macro_rules! map_tests {
    ($($test:ident => $file:literal,)*) => {
        $(#[test] fn $test() { check_map($file); })*
        const ALL_MAPS: &[&str] = &[$($file),*];
    };
}

map_tests! {
    map_01_001 => "01_001__800x400.png",
    map_01_002 => "01_002__748x480.png",
    map_01_003 => "01_003__680x670.png",
    map_01_004 => "01_004__816x556.png",
    map_02_001 => "02_001__120x222.png",
    map_02_002 => "02_002__288x288.png",
    map_02_003 => "02_003__300x300.png",
    map_03_001 => "03_001__640x640.png",
    map_03_002 => "03_002__640x641.png",
    map_03_003 => "03_003__640x641.png",
}

#[test]
fn every_shipped_map_has_a_test() {
    let mut on_disk: Vec<String> = std::fs::read_dir(maps_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".png"))
        .collect();
    on_disk.sort();
    assert_eq!(on_disk, ALL_MAPS);
}

fn write_png(dir: &Path, name: &str, img: &GrayImage) -> PathBuf {
    let p = dir.join(name);
    img.save(&p).unwrap();
    p
}

/// A white room with a black border of `border` px.
fn room(w: u32, h: u32, border: u32) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let inside = x >= border && y >= border && x < w - border && y < h - border;
        Luma([if inside { 255 } else { 0 }])
    })
}

#[test]
fn summary_without_output_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_png(dir.path(), "room.png", &room(120, 80, 2));
    let (svg, png) = (dir.path().join("p.svg"), dir.path().join("p.png"));
    let o = isoc(&[
        "plan",
        map.to_str().unwrap(),
        "-w",
        "17px",
        "--svg",
        svg.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--check",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in
        ["map ", "robot ", "coverage ", "waypoints ", "plan: auto, angle", "check: 0 colliding"]
    {
        assert!(out.contains(needle), "{needle:?} missing in:\n{out}");
    }
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") && svg_text.contains("data:image/png;base64,"));
    assert!(svg_text.contains("stroke-dasharray") && svg_text.trim_end().ends_with("</svg>"));
    let img = image::open(&png).unwrap();
    assert!(img.width() >= 120 && img.height() > 80);
}

#[test]
fn robot_width_in_mm() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_png(dir.path(), "room.png", &room(120, 80, 2));
    let (plan, _, rep) = plan_and_check(&map, &[]);
    assert_eq!(plan.robot_width_px, 17.0);
    assert!(rep.collision_free());
    let out = dir.path().join("mm.json");
    let o = isoc(&[
        "plan",
        map.to_str().unwrap(),
        "-w",
        "130mm",
        "--resolution",
        "10",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan = PlanFile::load(&out).unwrap();
    assert_eq!(plan.robot_width_px, 13.0);
    assert_eq!(plan.resolution_mm_per_px, 10.0);
    let (a, b) = (plan.waypoints_px[1], plan.waypoints_mm[1]);
    assert!((a[0] * 10.0 - b[0]).abs() < 0.01 && (a[1] * 10.0 - b[1]).abs() < 0.01);
    // Default resolution: 7.65 mm/px, so 130 mm is 16.99 px.
    let o = isoc(&["plan", map.to_str().unwrap(), "-w", "130mm", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan = PlanFile::load(&out).unwrap();
    assert!((plan.robot_width_px - 130.0 / 7.65).abs() < 1e-3, "{}", plan.robot_width_px);
}

#[test]
fn start_and_heading_options() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_png(dir.path(), "room.png", &room(120, 80, 2));
    let out = dir.path().join("p.json");
    let o = isoc(&[
        "plan",
        map.to_str().unwrap(),
        "-w",
        "17px",
        "--start",
        "60,40",
        "--start-heading",
        "-90",
        "--angle",
        "0",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan = PlanFile::load(&out).unwrap();
    assert_eq!(plan.start_px, [60.0, 40.0]);
    assert_eq!(plan.waypoints_px[0], [60.0, 40.0]);
    assert_eq!(plan.start_heading_deg, 270.0);
    assert_eq!(plan.angle_deg, 0.0);
}

#[test]
fn ros_yaml_with_negate_and_thresholds() {
    let dir = tempfile::tempdir().unwrap();
    // Negated: black (0) is free, white (255) occupied; a grey band (p = 0.5) is unknown.
    let img = GrayImage::from_fn(100, 70, |x, y| {
        let inside = (3..97).contains(&x) && (3..67).contains(&y);
        let band = (48..52).contains(&x) && (3..40).contains(&y);
        Luma([if band {
            128
        } else if inside {
            0
        } else {
            255
        }])
    });
    std::fs::create_dir(dir.path().join("img")).unwrap();
    img.save(dir.path().join("img/room.pgm")).unwrap();
    let yaml = dir.path().join("room.yaml");
    std::fs::write(
        &yaml,
        "# ROS map_server\nimage: img/room.pgm\nresolution: 0.05  # m/px\norigin: [-2.5, -1.75, 0.0]\n\
         negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
    )
    .unwrap();
    let m = maps::load(&yaml).unwrap();
    assert_eq!(m.free_px(), 94 * 64 - 4 * 37);
    assert!(!m.is_free(49, 10), "unknown must be an obstacle");
    assert_eq!(m.resolution_mm_per_px(), Some(50.0));
    // 850 mm at 50 mm/px is 17 px.
    let out = dir.path().join("p.json");
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "850mm", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan = PlanFile::load(&out).unwrap();
    assert_eq!(plan.robot_width_px, 17.0);
    assert_eq!(plan.resolution_mm_per_px, 50.0);
    let rep = checker::check(&m, 17.0, 0.0, &plan.points_px());
    assert!(rep.collision_free(), "{rep:?}");
    // --resolution overrides the YAML's, with a warning.
    let o = isoc(&[
        "plan",
        yaml.to_str().unwrap(),
        "-w",
        "17px",
        "--resolution",
        "25",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("warning: --resolution 25 mm/px overrides the map's resolution of 50 mm/px"),
        "{}",
        stderr(&o)
    );
    assert_eq!(PlanFile::load(&out).unwrap().resolution_mm_per_px, 25.0);
    // Thresholds: with free_thresh above 0.5 the grey band (p = 0.498) is free.
    std::fs::write(&yaml, "image: img/room.pgm\nresolution: 0.05\nnegate: 1\noccupied_thresh: 0.9\nfree_thresh: 0.55\n").unwrap();
    let m = maps::load(&yaml).unwrap();
    assert_eq!(m.free_px(), 94 * 64);
    // And with occupied_thresh below it, occupied.
    std::fs::write(&yaml, "image: img/room.pgm\nresolution: 0.05\nnegate: 1\noccupied_thresh: 0.45\nfree_thresh: 0.3\n").unwrap();
    let m = maps::load(&yaml).unwrap();
    assert_eq!(m.free_px(), 94 * 64 - 4 * 37);
    // Without negate the same picture is all obstacle inside.
    std::fs::write(&yaml, "image: img/room.pgm\nresolution: 0.05\n").unwrap();
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "17px"]);
    assert_fails(&o, 2, &["cannot plan on", "room.yaml"]);
    // A missing image and a malformed file.
    std::fs::write(&yaml, "image: nope.pgm\nresolution: 0.05\n").unwrap();
    assert_fails(
        &isoc(&["plan", yaml.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "nope.pgm"],
    );
    std::fs::write(&yaml, "image: img/room.pgm\nresolution: fast\n").unwrap();
    assert_fails(
        &isoc(&["plan", yaml.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "line 2", "resolution"],
    );
}

#[test]
fn unreadable_and_corrupt_maps() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let missing = d.join("missing.png");
    assert_fails(
        &isoc(&["plan", missing.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "missing.png"],
    );
    let empty = d.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    assert_fails(
        &isoc(&["plan", empty.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "empty"],
    );
    let text = d.join("notes.png");
    std::fs::write(&text, b"this is not an image at all").unwrap();
    assert_fails(
        &isoc(&["plan", text.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "notes.png"],
    );
    let good = std::fs::read(maps_dir().join("02_001__120x222.png")).unwrap();
    let trunc = d.join("truncated.png");
    std::fs::write(&trunc, &good[..good.len() / 3]).unwrap();
    assert_fails(
        &isoc(&["plan", trunc.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "truncated.png"],
    );
    let mut bad = good.clone();
    for b in bad.iter_mut().skip(60).step_by(7) {
        *b ^= 0x5a;
    }
    let garbled = d.join("garbled.png");
    std::fs::write(&garbled, &bad).unwrap();
    assert_fails(
        &isoc(&["plan", garbled.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot read map", "garbled.png"],
    );
    let zero = d.join("zero.pgm");
    std::fs::write(&zero, b"P5\n0 0\n255\n").unwrap();
    assert_fails(&isoc(&["plan", zero.to_str().unwrap(), "-w", "17px"]), 2, &["zero.pgm", "empty"]);
    let dir_as_map = d.to_str().unwrap();
    assert_fails(&isoc(&["plan", dir_as_map, "-w", "17px"]), 2, &["cannot read map"]);
}

#[test]
fn maps_without_room_for_the_robot() {
    let dir = tempfile::tempdir().unwrap();
    let black = write_png(dir.path(), "black.png", &GrayImage::from_pixel(50, 50, Luma([0])));
    assert_fails(
        &isoc(&["plan", black.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot plan on", "no free space"],
    );
    // A 10 px corridor: free, but no room for a 17 px robot.
    let corridor =
        GrayImage::from_fn(100, 100, |x, _| Luma([if (45..55).contains(&x) { 255 } else { 0 }]));
    let corridor = write_png(dir.path(), "corridor.png", &corridor);
    assert_fails(
        &isoc(&["plan", corridor.to_str().unwrap(), "-w", "17px"]),
        2,
        &["cannot plan on", "robot fits nowhere"],
    );
}

#[test]
fn bad_robot_widths() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_png(dir.path(), "room.png", &room(120, 80, 2)).to_str().unwrap().to_string();
    for w in ["0", "-5", "-5mm", "abc", "17in", "nan"] {
        assert_fails(&isoc(&["plan", &map, "--robot-width", w]), 2, &["--robot-width"]);
    }
    assert_fails(&isoc(&["plan", &map, "-w", "81px"]), 2, &["wider than the map", "120 x 80"]);
    assert_fails(
        &isoc(&["plan", &map, "-w", "700mm", "--resolution", "5"]),
        2,
        &["wider than the map"],
    );
    assert_fails(&isoc(&["plan", &map]), 2, &["--robot-width"]);
    assert_fails(&isoc(&["plan", &map, "-w", "17px", "--resolution", "0"]), 2, &["--resolution"]);
}

#[test]
fn bad_starts() {
    let dir = tempfile::tempdir().unwrap();
    // A room with a pillar in the middle.
    let img = GrayImage::from_fn(120, 80, |x, y| {
        let pillar = (50..70).contains(&x) && (30..50).contains(&y);
        Luma([if pillar || x < 2 || y < 2 || x >= 118 || y >= 78 { 0 } else { 255 }])
    });
    let map = write_png(dir.path(), "pillar.png", &img).to_str().unwrap().to_string();
    assert_fails(
        &isoc(&["plan", &map, "-w", "17px", "--start", "60,40"]),
        2,
        &["inside an obstacle", "start 60, 40"],
    );
    assert_fails(
        &isoc(&["plan", &map, "-w", "17px", "--start", "500,40"]),
        2,
        &["outside the map"],
    );
    assert_fails(&isoc(&["plan", &map, "-w", "17px", "--start", "-1,40"]), 2, &["outside the map"]);
    assert_fails(
        &isoc(&["plan", &map, "-w", "17px", "--start", "46,40"]),
        2,
        &["too close to an obstacle", "start 46, 40"],
    );
    assert_fails(&isoc(&["plan", &map, "-w", "17px", "--start", "12"]), 2, &["--start"]);
}

#[test]
fn map_larger_than_the_workspace() {
    let dir = tempfile::tempdir().unwrap();
    let big = write_png(dir.path(), "wide.png", &GrayImage::from_pixel(8193, 20, Luma([255])));
    assert_fails(
        &isoc(&["plan", big.to_str().unwrap(), "-w", "17px"]),
        2,
        &["8193 x 20 px, larger than the planner supports (8192 x 8192 px)"],
    );
}

#[test]
fn unwritable_output() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_png(dir.path(), "room.png", &room(120, 80, 2));
    let out = dir.path().join("no/such/dir/plan.json");
    assert_fails(
        &isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "-o", out.to_str().unwrap()]),
        1,
        &["cannot write -o", "no output was written"],
    );
    let png = dir.path().join("no/such/dir/plan.png");
    assert_fails(
        &isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "--png", png.to_str().unwrap()]),
        1,
        &["cannot write"],
    );
}

#[test]
fn speck_filter_is_checked_on_the_filtered_map() {
    let map = maps_dir().join("03_002__640x641.png");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.json");
    let o = isoc(&[
        "plan",
        map.to_str().unwrap(),
        "-w",
        "17px",
        "--approach",
        "inertia",
        "--min-obstacle-area",
        "50",
        "--check",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("check: 0 colliding"), "{}", stdout(&o));
    let plan = PlanFile::load(&out).unwrap();
    assert!(plan.stats.specks_removed > 0);
    let (filtered, removed) = maps::load(&map).unwrap().without_specks(50);
    assert_eq!(u64::from(removed), plan.stats.specks_removed);
    assert_eq!(filtered.free_px() as u64, plan.stats.free_px);
    assert_fails(
        &isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "--min-obstacle-area", "5000"]),
        2,
        &["--min-obstacle-area"],
    );
}

#[test]
fn objective_time_turns_less() {
    // 02_003: the shortest plan turns a lot; the time objective prices every radian of turning
    // (5.8 px of straight driving at 7.65 mm/px) and picks a plan cheaper by that measure that
    // turns less, still collision-free and covering the floor
    let map = maps_dir().join("02_003__300x300.png");
    let (by_length, _, _) = plan_and_check(&map, &[]);
    let (by_time, raw, rep) = plan_and_check(&map, &["--objective", "time"]);
    assert_eq!(raw["objective"], "time");
    assert_eq!(by_length.objective, "length");
    let (l, t) = (&by_length.stats, &by_time.stats);
    let cost = |s: &isoc_host::planfile::PlanStats| s.length_px + 5.8 * s.turning_deg.to_radians();
    assert!(t.turning_deg < l.turning_deg, "turning {} vs {}", t.turning_deg, l.turning_deg);
    assert!(cost(t) <= cost(l) * (1.0 + 1e-6), "{} vs {}", cost(t), cost(l));
    assert!(rep.collision_free());
    assert!(rep.coverage_pct >= FLOOR_COVERAGE_PCT, "{}", rep.coverage_pct);
    let o = isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "--objective", "fastest"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("length") && stderr(&o).contains("time"), "{}", stderr(&o));
}

#[test]
fn coverage_goal_is_planned_and_recorded() {
    // the goal the user asks for is what the plan covers (by the planner's count and by the
    // independent checker's, which computes the same definition), and the file says which
    // goal it was planned with; goal 0 adds no completion item at all
    let map = maps_dir().join("02_003__300x300.png");
    let (default, raw, _) = plan_and_check(&map, &[]);
    assert_eq!(raw["coverage_goal_pct"].as_f64(), Some(99.6));
    for goal in [99.0, 99.8] {
        let g = goal.to_string();
        let (p, raw, rep) = plan_and_check(&map, &["--coverage-goal", &g]);
        assert_eq!(raw["coverage_goal_pct"].as_f64(), Some(goal));
        assert!(p.stats.coverage_pct >= goal, "planner: {} < {goal}", p.stats.coverage_pct);
        assert!(rep.coverage_pct >= goal, "checker: {} < {goal}", rep.coverage_pct);
        assert!(rep.collision_free());
    }
    let (lanes, _, rep) = plan_and_check(&map, &["--coverage-goal", "0%"]);
    assert_eq!(lanes.stats.extra_targets, 0);
    assert!(rep.collision_free());
    assert!(lanes.stats.coverage_pct < default.stats.coverage_pct);
    for bad in ["101", "-1", "abc", "nan", ""] {
        let o = isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "--coverage-goal", bad]);
        assert_fails(&o, 2, &["coverage goal", "0 to 100"]);
    }
}

#[test]
fn auto_quick_plans_a_checked_path() {
    // the quick search: a valid, covering, collision-free plan, named as asked in the file,
    // never shorter than the thorough search on the map where both pick the same orientation
    let map = maps_dir().join("03_003__640x641.png");
    let (quick, raw, rep) = plan_and_check(&map, &["--approach", "auto-quick"]);
    assert_eq!(raw["approach"], "auto-quick");
    assert!(rep.collision_free());
    assert!(rep.coverage_pct >= FLOOR_COVERAGE_PCT, "{}", rep.coverage_pct);
    let (full, _, _) = plan_and_check(&map, &[]);
    assert!(quick.stats.length_px >= full.stats.length_px - 0.5);
    assert!(quick.stats.length_px <= full.stats.length_px * 1.05);
}

#[test]
fn a_cluttered_map_is_planned_again_with_more_room() {
    // a room with a grid of small posts needs more completion items than the default
    // workspace holds: `isoc plan` says so, plans again with room for more, and reaches the
    // coverage goal instead of handing back a short plan
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("posts.png");
    let img = GrayImage::from_fn(360, 360, |x, y| {
        let post = (12..18).contains(&(x % 30)) && (12..18).contains(&(y % 30));
        Luma([if post { 0 } else { 255 }])
    });
    img.save(&map).unwrap();
    let dir2 = tempfile::tempdir().unwrap();
    let out = dir2.path().join("plan.json");
    let o = isoc(&["plan", map.to_str().unwrap(), "-w", "17px", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("planned again with room for"), "{err}");
    assert!(!err.contains("warning"), "{err}");
    let (plan, _, rep) = plan_and_check(&map, &[]);
    assert!(plan.stats.coverage_pct >= 99.5, "{}", plan.stats.coverage_pct);
    assert!(rep.collision_free());
    assert!(rep.coverage_pct >= 99.5, "{}", rep.coverage_pct);
}
