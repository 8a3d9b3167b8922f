//! `isoc send --localize` with an obstacle the map does not show (issue 24, item 3): a box of
//! 20 × 20 px stands on the plan's path on 02_003 (at the middle of its longest leg), the robot
//! has typical odometry errors, contact tolerance 0.

mod localize_support;

use localize_support::{run, Case, Odometry};

fn boxed(detour: bool) -> Case<'static> {
    Case { box_px: Some(20), detour, ..Case::new("02_003__300x300.png", Odometry::TYPICAL, 1) }
}

#[test]
fn without_ways_around_a_box_the_map_lacks_stops_the_mission_clear_of_it() {
    // Without ways around (the default): the IR guard stops the robot before the box and the mission ends
    // there, saying what blocks it; the body never touches the box.
    let o = run(&boxed(false));
    eprintln!("{}\n{:?}", o.line(), o.result);
    assert_eq!(o.collisions, 0, "{:?}", o.result);
    let err = o.result.as_ref().expect_err("the box ends the mission");
    assert!(
        err.contains("an obstacle blocks the way") && err.contains("the robot was stopped"),
        "{err}"
    );
}

#[test]
fn a_box_the_map_lacks_on_02_003_is_driven_around() {
    // What issue 24 asks: the robot drives around the box, 0 collisions, >= 85 % of the plan's
    // own coverage by the same judge.
    let o = run(&boxed(true));
    eprintln!("{}\n{:?}", o.line(), o.result);
    assert_eq!(o.collisions, 0, "{:?}", o.result);
    let done = o.result.as_ref().expect("the mission completes around the box");
    assert!(done.contains("ways around driven"), "{done}");
    assert!(o.of_plan() >= 0.85, "{:.2} % of the plan's {:.2} %", o.executed_pct, o.plan_pct);
}

#[test]
#[ignore = "seeds 1-3 of the box, about four minutes: scripts/slow.sh (CI drives seed 1)"]
fn a_box_the_map_lacks_on_02_003_is_driven_around_on_every_seed() {
    // The same as the CI test on the seeds fixed beside it (1, 2, 3); `ISOC_BOX_SEEDS` runs a
    // part of them, `ISOC_BOX_FILTER=user_map,floor` turns on the filter's settings named
    // (`LocalizeConfig::match_user_map`, `map_floor`).
    let seeds: Vec<u64> = std::env::var("ISOC_BOX_SEEDS")
        .unwrap_or_else(|_| "1,2,3".into())
        .split(',')
        .map(|s| s.trim().parse().expect("ISOC_BOX_SEEDS: numbers"))
        .collect();
    let filter = std::env::var("ISOC_BOX_FILTER").unwrap_or_default();
    let (match_user_map, map_floor) = (filter.contains("user_map"), filter.contains("floor"));
    let mut failed = Vec::new();
    for seed in seeds {
        let o = run(&Case { seed, match_user_map, map_floor, ..boxed(true) });
        eprintln!("seed {seed}: {}", o.line());
        if o.collisions > 0 || o.result.is_err() || o.of_plan() < 0.85 {
            failed.push(format!("seed {seed}: {}", o.line()));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
#[ignore = "about two minutes: scripts/slow.sh"]
fn with_the_filter_matching_the_user_map_and_its_pixel_floor_the_box_is_never_touched() {
    // Seed 2 with `match_user_map` and `map_floor` on once turned in place some hundred and
    // fifty times beside a mapped wall and touched it (the turn's drift, docs/robot.md). Any
    // setting a user can pick: 0 collisions, and the mission completes or stops saying why.
    let case = Case { seed: 2, match_user_map: true, map_floor: true, ..boxed(true) };
    let o = run(&case);
    eprintln!("{}", o.line());
    assert_eq!(o.collisions, 0, "{}", o.line());
    if let Err(e) = &o.result {
        assert!(e.contains("the robot was stopped"), "{e}");
    }
}
