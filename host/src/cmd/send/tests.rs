//! `isoc send`'s run on the toy robot ([`crate::robot::toy`]) on its fake clock, through
//! [`send_on`]: the same run as [`send_over`] on the system clock, step for step, with every wait
//! on the clock it is given.

use clap::Parser;

use super::*;
use crate::planfile::{Leg, PlanFile};
use crate::robot::journal;
use crate::robot::toy::{link, Toy};
use crate::robot::{command_text, Clock};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: SendArgs,
}

fn args(extra: &[&str]) -> SendArgs {
    Cli::parse_from(["send", "plan.json", "--port", "toy"].iter().chain(extra)).args
}

/// An L-shaped path at 50 mm/px: 1 m along the image's x, then 1 m up it.
fn plan() -> PlanFile {
    let px = vec![[10.0, 90.0], [30.0, 90.0], [30.0, 70.0]];
    crate::planfile::fixture::l_shaped(px, vec![Leg::Main, Leg::Aux], "m.png")
}

#[test]
fn a_mission_on_the_toy_robot_sends_each_move_once_and_journals_it() {
    let dir = tempfile::tempdir().unwrap();
    let journal_path = dir.path().join("j.log");
    let a = args(&["--journal", journal_path.to_str().unwrap()]);
    let mission = compile_plan(plan(), drive_config(&a, None).unwrap()).unwrap();
    assert!(mission.moves.len() >= 3, "{:?}", mission.moves);
    let (toy_link, toy) = link(Toy::default());
    let clock = toy_link.clock().clone();
    let robot = RobotPort { port: toy_link.into_port(), name: "toy", clock };
    let stop = AtomicBool::new(false);
    let out = send_on(&a, &mission, robot, &stop, &mut (), true).unwrap();
    assert_eq!((out.first_move, out.moves), (0, mission.moves.len()));
    assert_eq!(out.report.moves_driven, mission.moves.len());
    // The position commands the robot heard: each move's, once, in order.
    let sent: Vec<String> =
        toy.borrow().log.iter().filter(|l| l.starts_with("F,")).cloned().collect();
    let want: Vec<String> =
        mission.moves.iter().map(|m| command_text(&m.command(&mission.drive))).collect();
    assert_eq!(sent, want);
    let j = journal::read(&journal_path).unwrap();
    assert!(j.done);
    let idx: Vec<usize> = j.confirmed.iter().map(|c| c.0).collect();
    assert_eq!(idx, (0..mission.moves.len()).collect::<Vec<_>>());
}

#[test]
fn a_silent_robot_times_out_on_the_given_clock_and_its_unused_journal_is_removed() {
    let dir = tempfile::tempdir().unwrap();
    let journal_path = dir.path().join("j.log");
    let a = args(&["--journal", journal_path.to_str().unwrap(), "--timeout-ms", "200"]);
    let mission = compile_plan(plan(), drive_config(&a, None).unwrap()).unwrap();
    let (toy_link, _toy) = link(Toy { silent: true, ..Toy::default() });
    let clock = toy_link.clock().clone();
    let robot = RobotPort { port: toy_link.into_port(), name: "toy", clock: clock.clone() };
    let stop = AtomicBool::new(false);
    let e = send_on(&a, &mission, robot, &stop, &mut (), true).unwrap_err();
    let SendError::Robot { error: RobotError::Link(LinkError::NoReply { attempts, .. }), .. } = &e
    else {
        panic!("{e}")
    };
    // The default 5 re-sends: 6 attempts of 200 ms, waited on the toy's clock.
    assert_eq!(*attempts, 6, "{e}");
    assert!(clock.now() >= Duration::from_millis(6 * 200), "{:?}", clock.now());
    assert_eq!(e.exit_code(), EXIT_ROBOT);
    let SendError::Robot { journal, moved, confirmed, .. } = &e else { unreachable!() };
    assert_eq!((*moved, *confirmed), (false, 0));
    assert_eq!(*journal, JournalFate::Removed(journal_path.clone()));
    assert!(!journal_path.exists());
    let hint = e.hint().unwrap();
    assert!(hint.contains("run the same command again") && !hint.contains("--resume"), "{hint}");
}

/// `--compact` and `--onboard` run on the given clock too (`onboard_link::send_on`): the toy
/// robot is a stock one (it answers `$` to `Q`), so both are refused after the firmware query
/// and the probe, with nothing that moves the robot sent.
#[test]
fn compact_and_onboard_on_a_stock_robot_are_refused_on_the_given_clock_before_a_move() {
    for mode in ["--compact", "--onboard"] {
        let a = args(&[mode]);
        let mission = compile_plan(plan(), drive_config(&a, None).unwrap()).unwrap();
        let (toy_link, toy) = link(Toy::default());
        let clock = toy_link.clock().clone();
        let robot = RobotPort { port: toy_link.into_port(), name: "toy", clock };
        let stop = AtomicBool::new(false);
        let e = onboard_link::send_on(&a, &mission, robot, &stop, &mut (), true).unwrap_err();
        assert!(
            matches!(e, SendError::OnBoard(onboard_link::OnBoardError::Stock { .. })),
            "{mode}: {e}"
        );
        let log = &toy.borrow().log;
        assert!(log.iter().any(|l| l == "Q"), "{mode}: no probe: {log:?}");
        assert!(
            log.iter().all(|l| l.is_empty() || l == "B" || l == "Q"),
            "{mode}: more than the firmware query and the probe: {log:?}"
        );
    }
}
