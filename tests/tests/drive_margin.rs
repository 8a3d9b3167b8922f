//! Issue 21, item 1: no plan `isoc send` accepts ends in contact, on `khepera-sim`'s robot at
//! contact tolerance 0, in process on simulated time.
//!
//! The rule (`host/src/robot/preflight.rs`): a plan whose margin is below what driving on whole
//! encoder pulses can move the robot off its path is refused before a byte is sent, with the
//! `isoc plan` command that makes one it accepts. Here the rule is checked against the
//! simulator, not against itself:
//! - planned with no margin, 03_001 at 17 px and 02_003 at 130 mm touch walls when driven (the
//!   negative control: the referee sees what the rule is for);
//! - planned with the least margin the rule accepts (its bound, rounded up to the 0.01 mm
//!   plan.json keeps), each is driven with 5 % dropped and 1 % corrupted replies on several
//!   fault seeds: no collision, and the track never strays farther from the plan than the bound.
//!
//! And the README's plans sent as they are (`readme_quickstart.rs`).

use isoc_e2e::simulated::{drive_in_process, room, SimRobot};
use isoc_e2e::*;
use isoc_host::cmd::send::{compile_plan, drive_config, load_mission};
use isoc_host::planfile::PlanFile;
use isoc_host::robot::preflight::{self, Refusal, KHEPERA3_BODY_MM};
use khepera_sim::FaultConfig;

/// What the rule demands of `plan` (made at margin 0), mm.
fn demanded_mm(plan: &PlanFile, path: &std::path::Path) -> f64 {
    let args = send_args(&[path.to_str().unwrap(), "--port", "sim"]);
    let mission = compile_plan(plan.clone(), drive_config(&args, None).unwrap()).unwrap();
    match preflight::check(plan, path, &mission.drive, &mission.stats, KHEPERA3_BODY_MM) {
        Err(Refusal::Margin { need_mm, margin_mm, .. }) => {
            assert_eq!(margin_mm, 0.0);
            need_mm
        }
        other => panic!("a plan without a margin must be refused: {other:?}"),
    }
}

/// Drives `plan` (at `path`) without the pre-flight check: what the rule keeps off the robot.
fn drive_unchecked(plan: &PlanFile, path: &std::path::Path, map: &std::path::Path) -> usize {
    let args = send_args(&[path.to_str().unwrap(), "--port", "sim", "--poll-ms", "2"]);
    let mission = compile_plan(plan.clone(), drive_config(&args, None).unwrap()).unwrap();
    let room = room(plan, map);
    let sim = SimRobot::at_start(&room, plan, FaultConfig::NONE);
    let _ = sim.send(&args, &mission, &mut (), quiet());
    sim.report().collisions.len()
}

fn check_map(name: &str, width: &str, seeds: &[u64]) {
    let dir = tempfile::tempdir().unwrap();
    let map = map_path(name);
    let bare_path = dir.path().join("bare.json");
    let bare = plan_with_margin(&map, width, 0.0, 7.65, &bare_path);
    let need = demanded_mm(&bare, &bare_path);
    let collisions = drive_unchecked(&bare, &bare_path, &map);
    eprintln!(
        "{name}: margin 0 drives into {collisions} collisions; the rule demands {need:.3} mm"
    );
    assert!(collisions > 0, "{name}: the negative control touches no wall");

    // The least margin the rule accepts.
    let margin = (need * 100.0).ceil() / 100.0;
    let path = dir.path().join("plan.json");
    let plan = plan_with_margin(&map, width, margin, 7.65, &path);
    for &seed in seeds {
        let faults = FaultConfig {
            seed,
            drop_rate: 0.05,
            corrupt_rate: 0.01,
            latency_us: 0,
            reset_after: None,
            reset_at_reading: false,
        };
        let args = send_args(&[
            path.to_str().unwrap(),
            "--port",
            "sim",
            "--poll-ms",
            "2",
            "--timeout-ms",
            "60",
        ]);
        let mission = load_mission(&args).expect("the rule accepts its own margin");
        let need_now = preflight::DriveMargin::for_plan(&mission.drive, &plan)
            .total_mm(mission.stats.max_rounding_error_mm);
        let run = drive_in_process(&plan, &map, &args, faults, &mut ());
        let label = format!("{name} at {margin} mm, seed {seed}");
        let out = run.result.as_ref().unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_eq!(out.report.moves_driven, out.moves, "{label}");
        let dev = max_deviation_mm(&run.sim.trace, &plan_mm(&plan));
        eprintln!(
            "{label}: {} moves, max deviation {dev:.3} mm (bound {need_now:.3} mm), {} collisions, faults {:?}",
            out.moves,
            run.sim.collisions.len(),
            run.sim.faults
        );
        assert!(run.sim.faults.dropped > 0, "{label}: the faults were injected");
        assert!(run.sim.collisions.is_empty(), "{label}: {:?}", run.sim.collisions);
        assert!(dev <= need_now, "{label}: the track strays {dev:.3} mm, beyond the bound");
    }
}

#[test]
fn the_lab_map_at_17_px_drives_clear_at_the_margin_the_rule_demands() {
    check_map("03_001__640x640.png", "17px", &seeds(&[1, 2], 1));
}

#[test]
fn the_02_003_room_at_130_mm_drives_clear_at_the_margin_the_rule_demands() {
    check_map("02_003__300x300.png", "130mm", &seeds(&[1, 2, 3], 1));
}
