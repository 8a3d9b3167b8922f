//! `isoc send --localize` with an obstacle the map does not show (issue 24, item 3): a box of
//! 20 × 20 px stands on the plan's path on 02_003 (at the middle of its longest leg). The robot
//! (typical odometry errors, contact tolerance 0) must drive around it: no collision, and at
//! least 85 % of the plan's own coverage by the same judge (the executed coverage of the
//! plan's path on the map without the box).

mod localize_support;

use localize_support::{run, Case, Odometry};

#[test]
fn a_box_the_map_lacks_on_02_003_is_driven_around() {
    let case = Case { box_px: Some(20), ..Case::new("02_003__300x300.png", Odometry::TYPICAL, 1) };
    let o = run(&case);
    eprintln!("{}\n{:?}", o.line(), o.result);
    assert_eq!(o.collisions, 0, "{:?}", o.result);
    let done = o.result.as_ref().expect("the mission completes around the box");
    assert!(done.contains("ways around driven"), "{done}");
    assert!(o.of_plan() >= 0.85, "{:.2} % of the plan's {:.2} %", o.executed_pct, o.plan_pct);
}
