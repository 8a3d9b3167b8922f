//! `isoc send --localize` on a robot with the `typical` odometry errors (1 % wheel base, 1 %
//! diameter ratio, 1 % slip): the missions 02_003 and 03_001, planned for the 130 mm robot with
//! a 20 mm margin, driven on the simulator at contact tolerance 0, three seeds each. Done when
//! no run collides and every executed track covers at least 98 % of the coverable area; open
//! loop is shown beside it (it collides). CI drives the three seeds of 02_003 and the first of
//! 03_001 (its three take about four minutes); scripts/slow.sh (`ISOC_FULL=1`) drives all.

use isoc_e2e::odometry::{
    drive, localize_misplaced, localize_run, plan_with_margin, Mode, Outcome,
};
use isoc_e2e::seeds;
use khepera_sim::model::OdometryError;

fn show(map: &str, mode: Mode, seed: u64, o: &Outcome) {
    eprintln!(
        "{map} {} seed {seed}: {}, {} collisions, coverage {:.2} %, end error {:.1} mm, {:.0} s simulated, {} moves, estimate off by at most {:.1} mm, track off the plan by at most {:.1} mm",
        mode.label(),
        o.failure.as_deref().unwrap_or("completed"),
        o.collisions,
        o.coverage_pct,
        o.end_error_mm,
        o.time_s,
        o.moves,
        o.max_estimate_error_mm,
        o.max_deviation_mm,
    );
    if let Some(r) = &o.localized {
        // What the mission did about what it saw: a coverage below the bar is read from here.
        eprintln!(
            "  {} pixels the map lacks marked, {} waypoints left out (first {:?}), {} ways around, {} guard stops, {} steps off a wall ({} after a turn off it)",
            r.marked_px, r.skipped, r.first_skipped, r.detours, r.guard_stops, r.step_offs, r.turns_off
        );
    }
}

/// The three seeds of `map`, or the first `ci` of them outside the slow job ([`seeds`]).
fn localized_missions_complete(map: &str, ci: usize) {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_with_margin(map, dir.path());
    let real = isoc_e2e::map_path(map);
    let open = drive(&plan, &real, Mode::OpenLoop, OdometryError::Typical, 1);
    show(map, Mode::OpenLoop, 1, &open);
    for seed in seeds(&[1, 2, 3], ci) {
        let o = drive(&plan, &real, Mode::Localize, OdometryError::Typical, seed);
        show(map, Mode::Localize, seed, &o);
        assert_eq!(o.failure, None, "{map} seed {seed}");
        assert_eq!(o.collisions, 0, "{map} seed {seed}");
        assert!(o.coverage_pct >= 98.0, "{map} seed {seed}: {:.2} %", o.coverage_pct);
    }
}

#[test]
fn localized_02_003_completes_with_typical_odometry_errors() {
    localized_missions_complete("02_003__300x300.png", 3);
}

#[test]
fn localized_03_001_completes_with_typical_odometry_errors() {
    localized_missions_complete("03_001__640x640.png", 1);
}

#[test]
fn a_robot_put_down_turned_away_from_the_start_is_stopped_with_a_clear_error() {
    // The plan of 02_003, the robot standing on the start but turned by 90°: the readings match
    // the map nowhere near the pose the filter was told. The mission must stop the robot with
    // the localization error (exit code 1), not drive on by guesswork.
    let dir = tempfile::tempdir().unwrap();
    let map = "02_003__300x300.png";
    let plan = plan_with_margin(map, dir.path());
    let m = localize_misplaced(&plan, &isoc_e2e::map_path(map), (0.0, 0.0, 90.0), 1);
    eprintln!("{m:?}");
    let Some(err) = &m.error else { panic!("the mission completed on a misplaced robot") };
    let text = err.to_string();
    assert!(text.contains("localization lost"), "{text}");
    assert!(text.contains("the robot was stopped"), "{text}");
    assert_eq!(err.exit_code(), 1);
    assert!(err.hint().is_some_and(|h| h.contains("start pose")), "{:?}", err.hint());
    assert!(!m.moving, "the robot still drives");
}

#[test]
fn ctrl_c_stops_a_localized_mission_with_exit_code_130() {
    let dir = tempfile::tempdir().unwrap();
    let map = "02_003__300x300.png";
    let plan = plan_with_margin(map, dir.path());
    let m = localize_run(&plan, &isoc_e2e::map_path(map), (0.0, 0.0, 0.0), 1, Some(20));
    let Some(err) = &m.error else { panic!("the mission was not interrupted") };
    assert_eq!(err.exit_code(), 130, "{err}");
    assert!(err.to_string().contains("interrupted"), "{err}");
    assert_eq!(m.stops, 20, "no reading after the interrupt");
    assert!(!m.moving, "the robot still drives");
    assert_eq!(m.collisions, 0);
}
