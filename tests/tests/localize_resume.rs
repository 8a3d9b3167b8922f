//! `isoc send --localize --journal` interrupted by Ctrl-C, then `--journal --resume` (issue 24,
//! item 4): the robot is not carried back; the resumed run goes on from the journal's last
//! estimate and the travel its counters show since, and the mission completes with no
//! collision and at least 98 % of the plan's own coverage (02_003, typical odometry errors).

mod localize_support;

use localize_support::{run_interrupted, Case, Odometry};

#[test]
fn a_localized_mission_interrupted_by_ctrl_c_resumes_from_its_journal() {
    let case = Case::new("02_003__300x300.png", Odometry::TYPICAL, 2);
    let (first, code, o) = run_interrupted(&case, 150);
    eprintln!("first run: {first} (exit {code}); resumed: {}", o.line());
    assert_eq!(code, 130, "{first}");
    assert!(first.contains("interrupted"), "{first}");
    assert_eq!(o.collisions, 0, "{}", o.line());
    assert!(o.result.is_ok(), "{}", o.line());
    assert!(o.of_plan() >= 0.98, "{}", o.line());
}
