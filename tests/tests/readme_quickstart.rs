//! The README's plans that leave the margin at its default of 0, sent to the robot as they are
//! (issue 21, item 1): the quick start's `isoc plan maps/03_001__640x640.png --robot-width 17px
//! ...` and the ROS example `isoc plan map.yaml -w 0.13m -o plan.json`, taken from README.md as
//! written. `isoc send` must refuse each before the robot hears a byte (exit 2), giving the
//! `isoc plan` command that fixes it; that command, run as given, makes a plan that drives to
//! its end on `khepera-sim` with contact tolerance 0 and no collision.

use std::path::Path;
use std::process::{Command, Output, Stdio};

use isoc_e2e::*;
use isoc_host::planfile::PlanFile;
use khepera_sim::FaultConfig;

const ISOC: &str = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
const SPEEDUP: f64 = 100.0;

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// `isoc` with `words` (after the program's name) in `dir`.
fn isoc(words: &[&str], dir: &Path) -> Output {
    Command::new(ISOC).args(words).current_dir(dir).stdin(Stdio::null()).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Sends `plan.json` of `dir` to a simulator of `map`: the exit code, stderr and the
/// simulator's report.
fn send(dir: &Path, map: &Path) -> (Option<i32>, String, khepera_sim::SimReport) {
    let plan = PlanFile::load(&dir.join("plan.json")).unwrap();
    let sim = Sim::start(sim_config(&plan, map, FaultConfig::NONE, SPEEDUP));
    let o = isoc(&["send", "plan.json", "--port", &sim.path, "--poll-ms", "2"], dir);
    let report = sim.finish();
    let err = stderr(&o);
    eprintln!("isoc send:\n{err}");
    (o.status.code(), err, report)
}

/// The README's plan `line` (run in `dir`) sent as it is: refused before a byte with a fixing
/// command; that command's plan drives clear.
fn refused_then_fixed(line: &str, dir: &Path, map: &Path) {
    let words: Vec<&str> = line.split_whitespace().collect();
    let o = isoc(&words, dir);
    assert_eq!(o.status.code(), Some(0), "{line}: {}", stderr(&o));

    let (code, err, report) = send(dir, map);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(report.stats.commands, 0, "the robot heard nothing");
    assert!(report.collisions.is_empty());
    let fix = err
        .lines()
        .find_map(|l| l.split("Plan with a margin: ").nth(1))
        .unwrap_or_else(|| panic!("no command in: {err}"));
    let fix: Vec<&str> = fix.split_whitespace().collect();
    assert_eq!(fix[..2], ["isoc", "plan"], "{err}");
    assert!(fix.contains(&"--margin"), "{err}");

    let o = isoc(&fix[1..], dir);
    assert_eq!(o.status.code(), Some(0), "{fix:?}: {}", stderr(&o));
    let (code, err, report) = send(dir, map);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("mission complete"), "{err}");
    eprintln!(
        "khepera-sim: {} collisions, sim time {:.0} s",
        report.collisions.len(),
        report.sim_time_s
    );
    assert!(report.collisions.is_empty(), "{:?}", report.collisions);
}

#[test]
fn the_quick_starts_plan_is_refused_before_a_byte_and_its_fix_drives_clear() {
    const QUICK: &str = "cargo run --release -p isoc-host -- plan maps/03_001__640x640.png --robot-width 17px -o plan.json --png plan.png --svg plan.svg --check";
    assert!(readme().lines().any(|l| l == QUICK), "the README's quick start changed");
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("maps"), dir.path().join("maps")).unwrap();
    let line = QUICK.strip_prefix("cargo run --release -p isoc-host -- ").unwrap();
    refused_then_fixed(line, dir.path(), &map_path("03_001__640x640.png"));
}

#[test]
fn the_ros_example_is_refused_before_a_byte_and_its_fix_drives_clear() {
    const ROS: &str = "isoc plan map.yaml -w 0.13m -o plan.json";
    assert!(readme().contains(&format!("(`{ROS}`)")), "the README's ROS example changed");
    let dir = tempfile::tempdir().unwrap();
    // A map_server map: the room 02_003 at 7.65 mm/px.
    std::fs::copy(map_path("02_003__300x300.png"), dir.path().join("room.png")).unwrap();
    let yaml = dir.path().join("map.yaml");
    std::fs::write(
        &yaml,
        "image: room.png\nmode: trinary\nresolution: 0.00765\norigin: [-1.0, -2.0, 0.0]\n\
         negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let line = ROS.strip_prefix("isoc ").unwrap();
    refused_then_fixed(line, dir.path(), &yaml);
}
