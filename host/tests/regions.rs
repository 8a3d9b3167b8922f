//! A map that falls apart into regions: the plan says what it leaves out (how many regions,
//! their area, a start inside each that `--start` accepts), `--all-regions` plans every region
//! as its own mission and covers each one (checked independently), and `isoc send --mission N`
//! drives one of them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::{GrayImage, Luma};
use isoc_host::checker;
use isoc_host::maps;
use isoc_host::planfile::PlanFile;

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A 300 x 200 px room at 0.05 m/px split by bands of unknown cells (grey 205) into three
/// regions: the left half, and the right half cut in two.
fn split_map(dir: &Path) -> PathBuf {
    let img = GrayImage::from_fn(300, 200, |x, y| {
        let inside = (5..295).contains(&x) && (5..195).contains(&y);
        let band = (140..150).contains(&x) || (x >= 150 && (100..106).contains(&y));
        Luma([if !inside {
            0
        } else if band {
            205
        } else {
            254
        }])
    });
    img.save(dir.join("split.pgm")).unwrap();
    let yaml = dir.join("split.yaml");
    std::fs::write(&yaml, "image: split.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n").unwrap();
    yaml
}

#[test]
fn a_split_map_reports_the_regions_it_leaves_out() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = split_map(dir.path());
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.35m"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("warning: the plan covers one region of 3"), "{err}");
    assert!(err.contains("2 regions are left out"), "{err}");
    // Each left-out region: its area in m² and a start; the summary lists them too.
    let out = stdout(&o);
    let lines: Vec<&str> = err.lines().filter(|l| l.trim_start().starts_with("region ")).collect();
    assert_eq!(lines.len(), 2, "{err}");
    for l in &lines {
        assert!(l.contains(" m² (") && l.contains("--start "), "{l}");
        assert!(out.contains(l.trim()), "summary lacks {l:?}:\n{out}");
    }
    // Every suggested start is accepted and plans that region.
    let map = maps::load(&yaml).unwrap();
    for l in &lines {
        let start = l.split("--start ").nth(1).unwrap().split(' ').next().unwrap();
        let p = dir.path().join("r.json");
        let o = isoc(&[
            "plan",
            yaml.to_str().unwrap(),
            "-w",
            "0.35m",
            "--start",
            start,
            "-o",
            p.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{start}: {}", stderr(&o));
        let plan = PlanFile::load(&p).unwrap();
        let rep = checker::check(&map, plan.robot_width_px, plan.margin_px, &plan.points_px());
        assert!(rep.collision_free() && rep.coverage_pct >= 99.5, "{start}: {rep:?}");
        // The metres printed beside it name the same start.
        let metres = l.split("(= ").nth(1).unwrap().trim_end_matches(')');
        let o = isoc(&[
            "plan",
            yaml.to_str().unwrap(),
            "-w",
            "0.35m",
            "--start",
            metres,
            "-o",
            p.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{metres}: {}", stderr(&o));
    }
    // The JSON summary carries the same report.
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.35m", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().count(), 1, "one JSON object: {out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let left = v["regions"]["left_out"].as_array().unwrap();
    assert_eq!((v["regions"]["count"].as_u64(), left.len()), (Some(3), 2));
    for r in left {
        let px = r["coverable_px"].as_f64().unwrap();
        assert!((r["area_m2"].as_f64().unwrap() - px * 0.05 * 0.05).abs() < 1e-3, "{r}");
    }
    assert!(v["regions"]["covered_share_pct"].as_f64().unwrap() < 99.0);
    assert!(v["warnings"][0].as_str().unwrap().contains("left out"));
    // --quiet: nothing at all, though there is a warning.
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.35m", "--quiet"]);
    assert_eq!((o.status.code(), stdout(&o), stderr(&o)), (Some(0), String::new(), String::new()));
}

#[test]
fn all_regions_plans_each_as_a_mission_and_send_drives_one() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = split_map(dir.path());
    let json = dir.path().join("all.json");
    let o = isoc(&[
        "plan",
        yaml.to_str().unwrap(),
        "-w",
        "0.35m",
        // the margin `isoc send` demands on this 18 m map (its pre-flight check)
        "--margin",
        "5mm",
        "--all-regions",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("left out"), "{}", stderr(&o));
    let plan = PlanFile::load(&json).unwrap();
    let missions = plan.missions.as_ref().unwrap();
    assert_eq!(missions.len(), 3);
    // Mission 1 is the plan of the single-region file.
    assert_eq!(missions[0].waypoints_px, plan.waypoints_px);
    let map = maps::load(&yaml).unwrap();
    let mut coverable = 0;
    for n in 1..=3 {
        let m = plan.mission(n).unwrap();
        let rep = checker::check(&map, m.robot_width_px, m.margin_px, &m.points_px());
        assert!(rep.collision_free(), "mission {n}: {rep:?}");
        assert!(rep.coverage_pct >= 99.5, "mission {n} covers {:.2} %", rep.coverage_pct);
        coverable += rep.coverable_px;
    }
    // Together the regions hold all the coverable free space (the bands split it cleanly).
    let all = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.35m", "--margin", "5mm", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&all)).unwrap();
    assert_eq!(Some(coverable as u64), v["regions"]["coverable_px"].as_u64());

    // isoc send --mission 2 drives mission 2's path (dry run: the lines it would send).
    let o = isoc(&["send", json.to_str().unwrap(), "--dry-run", "--mission", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let single = dir.path().join("m2.json");
    let mut m2 = plan.mission(2).unwrap();
    m2.missions = None;
    m2.save(&single).unwrap();
    let o2 = isoc(&["send", single.to_str().unwrap(), "--dry-run"]);
    assert_eq!(stdout(&o), stdout(&o2), "--mission 2 sends mission 2's moves");
    let o = isoc(&["send", json.to_str().unwrap(), "--dry-run", "--mission", "4"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 to 3"), "{}", stderr(&o));
}

/// The picture of a plan of every region: its title names no single angle (each mission has its
/// own), and its header gives each mission's own angle and figures, not mission 1's for all.
#[test]
fn the_every_region_picture_shows_each_missions_own_figures() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = split_map(dir.path());
    let (json, svg) = (dir.path().join("all.json"), dir.path().join("all.svg"));
    let o = isoc(&[
        "plan",
        yaml.to_str().unwrap(),
        "-w",
        "0.35m",
        "--all-regions",
        "-o",
        json.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan = PlanFile::load(&json).unwrap();
    let doc = std::fs::read_to_string(&svg).unwrap();
    let title = doc.split("<text").nth(1).expect("a title");
    assert!(title.contains("3 missions (every region)"), "{title}");
    assert!(!title.contains("main lines at"), "{title}");
    let mut lines = Vec::new();
    for n in 1..=3 {
        let m = plan.mission(n).unwrap();
        let line = format!(
            "mission {n}: main lines at {:.1}° · length {:.0} px = {:.2} m · coverage {:.2} % · {} turns",
            m.angle_deg,
            m.stats.length_px,
            m.stats.length_mm / 1000.0,
            m.stats.coverage_pct,
            m.stats.turns
        );
        assert!(doc.contains(&line), "no header line {line:?} in the picture");
        lines.push(line.split_once(": ").unwrap().1.to_string());
    }
    // The regions differ, so their figures do: the header is not mission 1's thrice.
    assert!(lines[0] != lines[1] && lines[0] != lines[2], "{lines:?}");
}
