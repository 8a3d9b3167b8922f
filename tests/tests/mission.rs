//! A full mission for a paper map, planned with isoc-host and driven by `isoc send`'s code on
//! the in-process simulated robot, on simulated time: clean, and with dropped and corrupted
//! replies and a robot reset.

use isoc_e2e::simulated::{drive_in_process, Run};
use isoc_e2e::*;
use isoc_host::cmd::send::SendError;
use isoc_host::robot::RobotError;
use khepera_sim::FaultConfig;

const MAP: &str = "02_003__300x300.png";

fn check_track(run: &Run, plan: &isoc_host::planfile::PlanFile, label: &str, max_dev: f64) -> f64 {
    let dev = max_deviation_mm(&run.sim.trace, &plan_mm(plan));
    let (ratio, both, planned) = coverage_ratio(&run.sim.trace, plan, 65.0);
    eprintln!(
        "{label}: {} trace points, sim time {:.1} s, max deviation {dev:.2} mm, coverage {both}/{planned} px = {:.3} %, collisions {}, faults {:?}",
        run.sim.trace.len(),
        run.sim.sim_time_s,
        ratio * 100.0,
        run.sim.collisions.len(),
        run.sim.faults
    );
    assert!(run.sim.collisions.is_empty(), "{label}: collisions {:?}", run.sim.collisions);
    assert!(dev <= max_dev, "{label}: the track strays {dev:.2} mm from the plan");
    assert!(ratio >= 0.99, "{label}: the track covers {:.2} % of the plan's pixels", ratio * 100.0);
    let last = plan.waypoints_mm.last().unwrap();
    let fin = run.sim.final_pose;
    let end_err = ((fin.x_mm - last[0]).powi(2) + (fin.y_mm - last[1]).powi(2)).sqrt();
    assert!(end_err <= 3.0, "{label}: ends {end_err:.2} mm from the plan's last waypoint");
    dev
}

#[test]
fn full_mission_follows_the_plan_and_the_faulty_link_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_path(MAP);
    let plan_path = dir.path().join("plan.json");
    let plan = plan(&map, "130mm", 7.65, &plan_path);
    let p = plan_path.to_str().unwrap();

    // Clean link.
    let args = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--timeout-ms", "200"]);
    let clean = drive_in_process(&plan, &map, &args, FaultConfig::NONE, &mut ());
    let out = clean.result.as_ref().expect("clean mission completes");
    assert_eq!(out.report.moves_driven, out.moves);
    assert_eq!(out.report.rebases, 0);
    eprintln!("clean: {} moves, report {:?}", out.moves, out.report);
    check_track(&clean, &plan, "clean", 1.0);

    // 5 % dropped replies, 1 % corrupted, a reset after 100 commands, at the first position
    // reading from then on (a glitch between two readings loses the travel since the last one,
    // which no sender can know), for several fault seeds: whichever replies the seed drops, the
    // robot must stay within the plan's margin of the planned track, and so clear of every
    // wall with the simulator's contact tolerance at 0.
    for seed in [1, 2, 3] {
        let faults = FaultConfig {
            seed,
            drop_rate: 0.05,
            corrupt_rate: 0.01,
            latency_us: 0,
            reset_after: Some(100),
            reset_at_reading: true,
        };
        let args = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--timeout-ms", "60"]);
        let faulty = drive_in_process(&plan, &map, &args, faults, &mut ());
        let label = format!("faulty (seed {seed})");
        // A reset that may have hidden more than the margin allows stops the robot instead
        // (tests/tests/runtime.rs drives that case over many seeds).
        if let Err(SendError::Robot { error: e @ RobotError::ResetUnbounded { .. }, .. }) =
            &faulty.result
        {
            eprintln!("{label}: stopped: {e}");
            assert!(faulty.sim.collisions.is_empty(), "{label}: {:?}", faulty.sim.collisions);
            assert_eq!(faulty.sim.faults.resets, 1, "{label}: the reset happened");
            continue;
        }
        let out = faulty.result.as_ref().unwrap_or_else(|e| panic!("{label}: {e}"));
        eprintln!("{label}: report {:?}", out.report);
        assert_eq!(out.report.moves_driven, out.moves);
        assert_eq!(faulty.sim.faults.resets, 1, "{label}: the reset happened");
        assert_eq!(out.report.rebases, 1, "{label}: the reset was detected and re-based once");
        assert!(faulty.sim.faults.dropped > 10 && faulty.sim.faults.corrupted > 0);
        check_track(&faulty, &plan, &label, MISSION_MARGIN_MM);
        // Same final track: the robot ends where the clean run ended, within a pulse-rounding
        // distance and the travel the reset lost.
        let (a, b) = (clean.sim.final_pose, faulty.sim.final_pose);
        let d = ((a.x_mm - b.x_mm).powi(2) + (a.y_mm - b.y_mm).powi(2)).sqrt();
        assert!(d < 3.0, "{label}: final poses differ by {d:.3} mm");
    }
}
