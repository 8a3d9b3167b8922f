//! Issue 21, the planning side, through the built binary: `isoc send` checks a plan against the
//! robot's body and its map's scale before a byte is sent, `isoc export` refuses an edited
//! point, outputs are written all or none and never over an older file with a broken one, a
//! plan file too large is refused from its size, the core refuses a robot its discs cannot
//! hold, and `--margin` refuses a negative length by name.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::{GrayImage, Luma};
use isoc_host::planfile::{PlanFile, MAX_PLAN_FILE_BYTES, MAX_PLAN_WAYPOINTS};

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn map(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps").join(name).display().to_string()
}

/// Asserts exit `code`, no panic, and every one of `needles` in stderr.
fn assert_fails(o: &Output, code: i32, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected {n:?} in: {err}");
    }
    err
}

fn plan(map: &str, out: &Path, extra: &[&str]) -> PlanFile {
    let mut args = vec!["plan", map, "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = isoc(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    PlanFile::load(out).unwrap()
}

fn dry_run(plan: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["send", plan.to_str().unwrap(), "--port", "/nonexistent/tty", "--dry-run"];
    args.extend_from_slice(extra);
    isoc(&args)
}

/// The room of 02_003 as a ROS map: its PNG beside a YAML at 7.65 mm/px.
fn ros_room(dir: &Path) -> PathBuf {
    std::fs::copy(map("02_003__300x300.png"), dir.join("room.png")).unwrap();
    let yaml = dir.join("room.yaml");
    std::fs::write(
        &yaml,
        "image: room.png\nmode: trinary\nresolution: 0.00765\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    yaml
}

#[test]
fn a_plan_for_a_narrower_robot_is_refused_unless_the_robot_is_that_narrow() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p100.json");
    plan(&map("02_003__300x300.png"), &p, &["-w", "100mm", "--margin", "10mm"]);
    let err = assert_fails(
        &dry_run(&p, &[]),
        2,
        &["narrower than this robot's 130 mm body", "--robot-width 130mm --margin 10mm"],
    );
    assert!(err.contains("isoc plan "), "{err}");
    // Told the robot is 100 mm across, the same plan is driven.
    let o = dry_run(&p, &["--robot-diameter-mm", "100"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A plan for a wider robot is driven, with a warning about the strips it leaves.
    let wide = dir.path().join("p150.json");
    plan(&map("02_003__300x300.png"), &wide, &["-w", "150mm", "--margin", "10mm"]);
    let o = dry_run(&wide, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("leave strips up to 20.0 mm wide uncovered"), "{}", stderr(&o));
}

#[test]
fn a_plan_without_the_margin_the_drive_holds_is_refused_with_the_command_that_fixes_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("plan.json");
    let m = map("02_003__300x300.png");
    let o = isoc(&["plan", &m, "-w", "130mm", "-o", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // isoc plan says so when it writes the plan ...
    assert!(stderr(&o).contains("only with a margin of at least 1.01 mm"), "{}", stderr(&o));
    assert!(stderr(&o).contains("plan with --margin 2mm"), "{}", stderr(&o));
    // ... and isoc send refuses it.
    let err = assert_fails(&dry_run(&p, &[]), 2, &["encoder pulses", "--margin 2mm"]);
    // The command is one line, ready to run: it makes a plan the same check passes.
    let cmd = err.lines().find_map(|l| l.split("Plan with a margin: ").nth(1)).unwrap();
    let words: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(words[..2], ["isoc", "plan"], "{cmd}");
    let o = Command::new(env!("CARGO_BIN_EXE_isoc")).args(&words[1..]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{cmd}: {}", stderr(&o));
    assert!(!stderr(&o).contains("only with a margin"), "{}", stderr(&o));
    let o = dry_run(&p, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn the_scale_comes_from_the_map_and_the_metres_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_room(dir.path());
    let p = dir.path().join("plan.json");
    let good = plan(yaml.to_str().unwrap(), &p, &["-w", "0.13m", "--margin", "10mm"]);
    assert_eq!(good.scale.as_deref(), Some("map"));
    let o = dry_run(&p, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // The scale edited to 9 mm/px and the millimetres rescaled: the metres disagree.
    let mut edited = good.clone();
    edited.resolution_mm_per_px = 9.0;
    edited.waypoints_mm =
        edited.waypoints_px.iter().map(|p| p.map(|v| (v * 9.0 * 100.0).round() / 100.0)).collect();
    let e1 = dir.path().join("edited-mm.json");
    edited.save(&e1).unwrap();
    assert_fails(
        &dry_run(&e1, &[]),
        2,
        &["refusing the plan", "in the plan's map frame", "edited"],
    );

    // ... and the metres too: the map's YAML still says 7.65 mm/px.
    let frame = edited.map_frame();
    let to_m = |px: &[f64; 2]| {
        let (x, y) = frame.to_map((px[0], px[1]));
        [x, y].map(|v| (v * 1e9).round() / 1e9)
    };
    edited.waypoints_m = Some(edited.waypoints_px.iter().map(to_m).collect());
    edited.start_m = Some(to_m(&edited.start_px));
    let e2 = dir.path().join("edited-m.json");
    edited.save(&e2).unwrap();
    assert_fails(
        &dry_run(&e2, &[]),
        2,
        &["gives 7.65 mm/px (its YAML's resolution), the plan 9 mm/px"],
    );
    // Without the map (--no-map-check) a plan edited consistently in all three cannot be told
    // from a plan made at 9 mm/px: it is driven, with the warnings that the map was not
    // checked and the scale is the plan's own.
    let o = dry_run(&e2, &["--no-map-check"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn an_edited_metre_is_refused_by_send_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_room(dir.path());
    let p = dir.path().join("plan.json");
    let mut pl = plan(yaml.to_str().unwrap(), &p, &["-w", "0.13m", "--margin", "10mm"]);
    let m = pl.waypoints_m.as_mut().unwrap();
    m[5][0] += 0.05;
    let e = dir.path().join("edited.json");
    pl.save(&e).unwrap();
    assert_fails(&dry_run(&e, &[]), 2, &["waypoint 5", "the plan was edited"]);
    let out = dir.path().join("path.csv");
    let o = isoc(&["export", e.to_str().unwrap(), "--format", "csv", "-o", out.to_str().unwrap()]);
    assert_fails(&o, 2, &["waypoint 5", "the plan was edited"]);
    assert!(!out.exists(), "nothing exported");
    // The plan as written exports.
    let o = isoc(&["export", p.to_str().unwrap(), "--format", "csv", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn outputs_are_all_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.json");
    let o = isoc(&[
        "plan",
        &map("02_003__300x300.png"),
        "-w",
        "17px",
        "-o",
        ok.to_str().unwrap(),
        "--png",
        "/nonexistent/p.png",
    ]);
    assert_fails(&o, 1, &["--png '/nonexistent/p.png'", "no output was written"]);
    assert!(!ok.exists(), "the plan was not written either");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "no temporary left: {left:?}");
}

/// `isoc plan` with the file size limit `blocks` × 512 bytes (a full disk as the process sees
/// it: a write past the limit fails with EFBIG, the signal ignored).
fn plan_with_fsize_limit(blocks: u64, args: &[&str]) -> Output {
    let isoc = env!("CARGO_BIN_EXE_isoc");
    let script = format!("trap '' XFSZ; ulimit -f {blocks}; exec \"$0\" \"$@\"");
    Command::new("sh").arg("-c").arg(script).arg(isoc).args(args).output().unwrap()
}

#[test]
fn a_failed_write_leaves_the_older_file_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.json");
    plan(&map("02_001__120x222.png"), &out, &["-w", "17px"]);
    let before = std::fs::read(&out).unwrap();
    // The larger plan of 03_001 does not fit under a limit the smaller one fits under.
    let blocks = before.len() as u64 / 512 + 4;
    let o = plan_with_fsize_limit(
        blocks,
        &["plan", &map("03_001__640x640.png"), "-w", "17px", "-o", out.to_str().unwrap()],
    );
    assert_fails(&o, 1, &["cannot write -o", "no output was written", "unchanged"]);
    assert_eq!(std::fs::read(&out).unwrap(), before, "the older plan survives");
    assert!(PlanFile::load(&out).is_ok());
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["plan.json"], "no temporary left");
}

#[test]
fn a_plan_file_too_large_is_refused_from_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.json");
    // A sparse file: reading it whole would take minutes and gigabytes.
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(MAX_PLAN_FILE_BYTES + 1).unwrap();
    drop(f);
    let o = dry_run(&big, &[]);
    assert_fails(&o, 2, &["bytes, more than the", &MAX_PLAN_FILE_BYTES.to_string()]);
    let o = isoc(&["export", big.to_str().unwrap(), "--format", "csv"]);
    assert_fails(&o, 2, &["bytes, more than the"]);
}

#[test]
fn a_plan_with_more_waypoints_than_the_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("plan.json");
    let mut pl = plan(&map("02_001__120x222.png"), &p, &["-w", "17px"]);
    let n = MAX_PLAN_WAYPOINTS as usize + 1;
    let last = *pl.waypoints_px.last().unwrap();
    let last_mm = *pl.waypoints_mm.last().unwrap();
    pl.waypoints_px.resize(n, last);
    pl.waypoints_mm.resize(n, last_mm);
    pl.legs.resize(n - 1, isoc_host::planfile::Leg::Aux);
    pl.waypoints_m = None;
    // Compact JSON, under the byte limit.
    let text = serde_json::to_string(&pl).unwrap();
    assert!((text.len() as u64) < MAX_PLAN_FILE_BYTES);
    std::fs::write(&p, &text).unwrap();
    assert_fails(&dry_run(&p, &[]), 2, &[&format!("more than the {MAX_PLAN_WAYPOINTS}")]);
    // The reading stops at the first waypoint beyond the limit: a file cut after the pixels,
    // with garbage where the rest should be, fails on the limit, not on what follows.
    let cut = text.find("\"waypoints_mm\"").unwrap();
    std::fs::write(&p, format!("{}\u{0}garbage", &text[..cut])).unwrap();
    let err = assert_fails(&dry_run(&p, &[]), 2, &[&format!("more than the {MAX_PLAN_WAYPOINTS}")]);
    assert!(!err.contains("EOF") && !err.contains("expected"), "{err}");
}

#[test]
fn a_robot_larger_than_the_planners_discs_is_an_error_naming_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("hall.png");
    GrayImage::from_pixel(3000, 3000, Luma([255])).save(&png).unwrap();
    let o = isoc(&["plan", png.to_str().unwrap(), "-w", "1030px"]);
    assert_fails(&o, 2, &["too large for the planner", "511 px"]);
    // Within the limit it plans.
    let o = isoc(&["plan", png.to_str().unwrap(), "-w", "1000px", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_negative_margin_is_refused_by_name_and_zero_is_accepted() {
    let m = map("02_001__120x222.png");
    for form in [vec!["--margin", "-3mm"], vec!["--margin=-3mm"], vec!["--margin", "-0.5px"]] {
        let mut args = vec!["plan", m.as_str(), "-w", "17px"];
        args.extend(form.iter().copied());
        let err = assert_fails(&isoc(&args), 2, &["is negative", "0 or more"]);
        assert!(!err.contains("unexpected argument"), "{err}");
        assert!(!err.contains("positive"), "{err}");
    }
    for zero in ["0", "0mm", "-0mm", "0px"] {
        let o = isoc(&["plan", m.as_str(), "-w", "17px", "--margin", zero, "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{zero}: {}", stderr(&o));
    }
}

#[test]
fn the_picture_of_a_plan_without_a_scale_says_the_scale_is_assumed() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("p.svg");
    let o =
        isoc(&["plan", &map("02_003__300x300.png"), "-w", "17px", "--svg", svg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.contains("(assumed 7.65 mm/px)"), "scale bar");
    assert!(s.contains("m driven at the assumed scale)"));
    assert!(!s.contains("scale unknown"));
    assert!(s.contains("main leg number"));
    // The header gives the figures at the assumed scale too, and the main legs the picture
    // numbers, as the summary counts them.
    assert!(s.contains("= 130 mm (assumed 7.65 mm/px)"), "header");
    let json = dir.path().join("p.json");
    let legs = plan(&map("02_003__300x300.png"), &json, &["-w", "17px"]).main_leg_count();
    assert!(s.contains(&format!("{legs} main legs")), "header");
    // The summary (without -o, the whole screen) counts the same.
    let o2 = isoc(&["plan", &map("02_003__300x300.png"), "-w", "17px"]);
    let summary = String::from_utf8_lossy(&o2.stdout).into_owned();
    assert!(summary.contains(&format!("{legs} main legs")), "{summary}");
    // With --resolution the scale is known and said plainly.
    let o = isoc(&[
        "plan",
        &map("02_003__300x300.png"),
        "-w",
        "17px",
        "--resolution",
        "7.65",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!std::fs::read_to_string(&svg).unwrap().contains("assumed"));
}
