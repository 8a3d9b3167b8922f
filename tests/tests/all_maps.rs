//! A 130 mm mission of every map in `maps/`, planned with the e2e margin (10 mm) and driven on
//! `khepera-sim`'s robot at contact tolerance 0, in process on simulated time, reported as a
//! table (printed only; the compiled missions of the maps are in `docs/robot.md`). A report,
//! not a check of the default suite (about 20 s):
//! `cargo test --release -p isoc-e2e --test e2e all_maps:: -- --ignored --nocapture`.

use isoc_e2e::simulated::drive_in_process;
use isoc_e2e::*;
use khepera_sim::FaultConfig;

#[test]
#[ignore = "the report of every map's mission (run with --ignored)"]
fn every_map_is_driven_without_a_collision() {
    let dir = tempfile::tempdir().unwrap();
    let mut names: Vec<String> = std::fs::read_dir(root().join("maps"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    println!("| map | moves | sim time | collisions | max deviation (mm) | end error (mm) | plan pixels covered |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let mut failures = Vec::new();
    for name in &names {
        let map = map_path(name);
        let plan_path = dir.path().join(format!("{name}.json"));
        let plan = plan(&map, "130mm", 7.65, &plan_path);
        let p = plan_path.to_str().unwrap();
        let args = send_args(&[p, "--port", "sim", "--poll-ms", "2", "--timeout-ms", "200"]);
        let run = drive_in_process(&plan, &map, &args, FaultConfig::NONE, &mut ());
        let dev = max_deviation_mm(&run.sim.trace, &plan_mm(&plan));
        let (ratio, _, _) = coverage_ratio(&run.sim.trace, &plan, 65.0);
        let last = plan.waypoints_mm.last().unwrap();
        let fin = run.sim.final_pose;
        let end = ((fin.x_mm - last[0]).powi(2) + (fin.y_mm - last[1]).powi(2)).sqrt();
        let moves = run.result.as_ref().map_or(0, |o| o.moves);
        let t = run.sim.sim_time_s;
        println!(
            "| {} | {moves} | {}:{:02} | {} | {dev:.2} | {end:.3} | {:.2} % |",
            name.trim_end_matches(".png"),
            (t / 60.0) as u64,
            (t % 60.0) as u64,
            run.sim.collisions.len(),
            ratio * 100.0
        );
        if run.result.is_err() || !run.sim.collisions.is_empty() || dev > MISSION_MARGIN_MM {
            failures.push(format!("{name}: {:?} {:?}", run.result.err(), run.sim.collisions));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
