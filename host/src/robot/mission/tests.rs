use super::*;
use crate::robot::obstacle::obstacle_in_front;
use crate::robot::toy::{link, FakeClock, Toy, ToyPort};
use khepera_protocol::motion::MoveKind;
use std::rc::Rc;
use std::time::Instant;

/// Straights and rotations in place, as the motion compiler makes them.
fn moves() -> Vec<Move> {
    let mut prev = (0, 0);
    [(2000, 2000), (2900, 1100), (6000, 4200), (5000, 5200), (9000, 9200)]
        .iter()
        .map(|&(l, r)| {
            let kind = if l - prev.0 == r - prev.1 { MoveKind::Straight } else { MoveKind::Rotate };
            prev = (l, r);
            Move { left: l, right: r, kind, ..Move::ZERO }
        })
        .collect()
}

#[derive(Default)]
struct Rec {
    confirmed: Vec<usize>,
    events: Vec<Event>,
    stop_after: Option<(usize, Rc<AtomicBool>)>,
}

impl Observer for Rec {
    fn confirmed(&mut self, index: usize, _mv: &Move) -> Result<Flow, String> {
        self.confirmed.push(index);
        if let Some((k, flag)) = &self.stop_after {
            if index + 1 == *k {
                flag.store(true, Ordering::Relaxed);
            }
        }
        Ok(Flow::Continue)
    }
    fn event(&mut self, e: &Event) {
        self.events.push(e.clone());
    }
}

fn run(
    l: &mut Link<ToyPort, FakeClock>,
    resume: Option<ResumePoint>,
    rec: &mut Rec,
    stop: &AtomicBool,
) -> Result<MissionReport, RobotError> {
    // (re-bases allowed whatever the reset hid: these tests are about the re-base itself)
    let cfg = MissionConfig {
        poll_interval: Duration::ZERO,
        reset_allowance_mm: f64::INFINITY,
        ..MissionConfig::default()
    };
    run_mission(l, &moves(), &cfg, resume, stop, rec)
}

#[test]
fn mission_with_lost_replies_completes_in_order() {
    let (mut l, toy) = link(Toy { drop_every: Some(4), ..Toy::default() });
    let mut rec = Rec::default();
    let rep = run(&mut l, None, &mut rec, &AtomicBool::new(false)).unwrap();
    assert_eq!(rec.confirmed, vec![0, 1, 2, 3, 4]);
    assert_eq!(rep.moves_driven, 5);
    assert!(rep.link.timeouts > 5, "{rep:?}");
    assert_eq!(toy.borrow().counts, (9000, 9200));
    let log = &toy.borrow().log;
    assert_eq!(&log[..4], ["", "B", "I,l0,l0", "J,l15000,l10"]);
}

#[test]
fn silent_and_noisy_ports_fail_fast_in_simulated_time() {
    let t0 = Instant::now();
    let (mut l, _) = link(Toy { silent: true, ..Toy::default() });
    let e = run(&mut l, None, &mut Rec::default(), &AtomicBool::new(false)).unwrap_err();
    assert!(
        e.to_string().starts_with("no reply from robot on toy after 6 attempts of 500 ms"),
        "{e}"
    );
    assert!(l.clock().now() >= Duration::from_secs(3));
    let (mut l, _) = link(Toy { noise: true, ..Toy::default() });
    let e = run(&mut l, None, &mut Rec::default(), &AtomicBool::new(false)).unwrap_err();
    assert!(
        e.to_string().starts_with("the device on toy does not speak the Khepera III protocol"),
        "{e}"
    );
    assert!(t0.elapsed() < Duration::from_secs(2), "no real waiting");
}

#[test]
fn reset_mid_move_is_rebased_to_the_last_reading() {
    // Lines: "", B, I, J, then F0 + R polls ...; the reset lands during move 1 or 2.
    let (mut l, toy) = link(Toy { reset_after: Some(16), ..Toy::default() });
    let mut rec = Rec::default();
    let rep = run(&mut l, None, &mut rec, &AtomicBool::new(false)).unwrap();
    assert_eq!(rep.rebases, 1);
    assert_eq!(rec.confirmed, vec![0, 1, 2, 3, 4]);
    let rebased: Vec<_> =
        rec.events.iter().filter(|e| matches!(e, Event::Rebased { .. })).collect();
    assert_eq!(rebased.len(), 1, "{:?}", rec.events);
    let Event::Rebased { counts, read, .. } = rebased[0] else { unreachable!() };
    assert_eq!(*read, (0, 0));
    assert_ne!(*counts, (0, 0));
    assert!(toy.borrow().log.iter().any(|c| c == &format!("I,l{},l{}", counts.0, counts.1)));
    assert_eq!(toy.borrow().counts, (9000, 9200));
}

#[test]
fn a_reset_that_may_have_hidden_more_than_the_margin_stops_the_robot() {
    // A reset in the middle of move 2 (a turn), two readings into it. What the robot turned
    // between its last good reading and the reset is unknown, and a heading error swings the
    // rest of the mission (the moves' planned poses) by up to its reach: with no margin
    // (the default allowance) it is not re-based but stopped.
    let cfg = MissionConfig { poll_interval: Duration::ZERO, ..MissionConfig::default() };
    let mut mission = moves();
    let (mut pose, mut prev) = (khepera_protocol::motion::Pose::new(0.0, 0.0, 0.0), (0, 0));
    for m in &mut mission {
        pose =
            khepera_protocol::motion::pose_from_counts(pose, prev, (m.left, m.right), &cfg.drive);
        m.pose_counts = pose;
        prev = (m.left, m.right);
    }
    let stop = AtomicBool::new(false);
    let (mut l, toy) = link(Toy { reset_after: Some(13), ..Toy::default() });
    let mut rec = Rec::default();
    let e = run_mission(&mut l, &mission, &cfg, None, &stop, &mut rec).unwrap_err();
    let RobotError::ResetUnbounded { index, bound, allowance_mm, .. } = &e else { panic!("{e}") };
    assert_eq!((*index, mission[1].kind), (1, MoveKind::Rotate));
    assert_eq!(*allowance_mm, 0.0);
    assert!(bound.unseen > Duration::ZERO && bound.turn_rad > 0.0, "{bound:?}");
    assert!(bound.deviation_mm >= bound.turn_rad * bound.reach_mm, "{bound:?}");
    assert!(bound.reach_mm > 100.0, "the rest of the mission reaches on: {bound:?}");
    assert!(e.to_string().contains("reset during move 2"), "{e}");
    assert!(e.to_string().contains("not driven on a guess"), "{e}");
    let log = &toy.borrow().log;
    assert!(!log.iter().any(|c| c.starts_with('I') && c != "I,l0,l0"), "no re-base: {log:?}");
    assert_eq!(log.last().unwrap(), "D,l0,l0", "the robot is told to stop");
    assert!(!rec.events.iter().any(|e| matches!(e, Event::Rebased { .. })));
    // With room for exactly that bound the re-base goes ahead, and the mission ends.
    let cfg = MissionConfig { reset_allowance_mm: bound.deviation_mm, ..cfg };
    let (mut l, toy) = link(Toy { reset_after: Some(13), ..Toy::default() });
    let mut rec = Rec::default();
    let rep = run_mission(&mut l, &mission, &cfg, None, &stop, &mut rec).unwrap();
    assert_eq!(rep.rebases, 1);
    assert_eq!(toy.borrow().counts, (9000, 9200));
}

#[test]
fn every_reset_ends_the_mission_where_it_should() {
    // Wherever the reset lands (mid-move, or right after a move's last reading, so that the
    // next `F` is driven in the zeroed frame before any reading shows it), the robot ends at
    // the last target: its wheels, not only its counters.
    let lines = {
        let (mut l, toy) = link(Toy::default());
        run(&mut l, None, &mut Rec::default(), &AtomicBool::new(false)).unwrap();
        let n = toy.borrow().answered;
        n
    };
    let mut between = false;
    // (a reset after the last reading leaves only the counters zero, the mission done)
    for reset_after in 10..lines - 1 {
        let (mut l, toy) = link(Toy { reset_after: Some(reset_after), ..Toy::default() });
        let mut rec = Rec::default();
        let rep = run(&mut l, None, &mut rec, &AtomicBool::new(false)).unwrap();
        let t = toy.borrow();
        assert_eq!(rec.confirmed, vec![0, 1, 2, 3, 4], "reset after {reset_after}");
        assert_eq!(t.travel, (9000, 9200), "reset after {reset_after}: the wheels");
        assert_eq!(t.counts, (9000, 9200), "reset after {reset_after}: the counters");
        assert!(rep.rebases <= 1, "reset after {reset_after}");
        between |=
            rec.events.iter().any(|e| matches!(e, Event::Rebased { read, .. } if *read != (0, 0)));
    }
    assert!(between, "some reset made the robot drive in its zeroed frame");
}

#[test]
fn a_corrupted_reading_before_a_reset_is_not_the_rebase_point() {
    // The reading answered just before the reset has 300 pulses too many on the left wheel
    // (still between the move's start and target, not moving away from it: plausible). The
    // re-base must start from the reading before it, where both wheels had come equally far.
    let mut hit = false;
    for reset_after in 10..40 {
        let toy =
            Toy { reset_after: Some(reset_after), corrupt_before_reset: 300, ..Toy::default() };
        let (mut l, toy) = link(toy);
        let mut rec = Rec::default();
        let rep = run(&mut l, None, &mut rec, &AtomicBool::new(false)).unwrap();
        let t = toy.borrow();
        assert_eq!(t.counts, (9000, 9200), "the mission ends at the last target");
        assert_eq!(rec.confirmed, vec![0, 1, 2, 3, 4]);
        let Some(Event::Rebased { counts, .. }) =
            rec.events.iter().find(|e| matches!(e, Event::Rebased { .. }))
        else {
            continue;
        };
        let Some(bad) = t.corrupted else { continue };
        assert_ne!(*counts, bad, "reset after {reset_after}: re-based to the corrupted reading");
        assert_eq!(rep.rebases, 1);
        assert!(t.readings.contains(counts), "re-based to a reading the robot sent");
        hit = true;
    }
    assert!(hit, "some reset landed right after a corrupted reading mid-move");
}

#[test]
fn stop_flag_stops_the_robot_and_resume_continues() {
    let stop = Rc::new(AtomicBool::new(false));
    let (mut l, toy) = link(Toy::default());
    let mut rec = Rec { stop_after: Some((2, stop.clone())), ..Rec::default() };
    let e = run(&mut l, None, &mut rec, &stop).unwrap_err();
    assert!(matches!(e, RobotError::Interrupted { confirmed: 2 }), "{e}");
    assert_eq!(toy.borrow().log.last().unwrap(), "D,l0,l0");
    // Resume from the record: counters match, no I; moves 2.. are driven.
    stop.store(false, Ordering::Relaxed);
    let mut rec2 = Rec::default();
    let point = ResumePoint { next: 2, counts: (2900, 1100) };
    let before = toy.borrow().log.len();
    run(&mut l, Some(point), &mut rec2, &stop).unwrap();
    assert_eq!(rec2.confirmed, vec![2, 3, 4]);
    assert!(!toy.borrow().log[before..].iter().any(|c| c.starts_with('I')));
    // A robot whose counters were lost is re-based on resume.
    toy.borrow_mut().counts = (0, 0);
    toy.borrow_mut().target = (0, 0);
    let point = ResumePoint { next: 4, counts: (5000, 5200) };
    let mut rec3 = Rec::default();
    run(&mut l, Some(point), &mut rec3, &stop).unwrap();
    assert!(toy.borrow().log.iter().any(|c| c == "I,l5000,l5200"));
    assert_eq!(rec3.confirmed, vec![4]);
}

#[test]
fn a_resume_does_not_rebase_a_robot_that_was_moved() {
    // Counters off the next moves' way and far from zero: moved, not reset. No I, no F.
    let (mut l, toy) = link(Toy { counts: (20_000, 20_000), ..Toy::default() });
    toy.borrow_mut().target = (20_000, 20_000);
    let point = ResumePoint { next: 2, counts: (2900, 1100) };
    let e = run(&mut l, Some(point), &mut Rec::default(), &AtomicBool::new(false)).unwrap_err();
    assert!(matches!(e, RobotError::NotWhereLeft { next: 2, .. }), "{e}");
    let log = &toy.borrow().log;
    assert!(!log.iter().any(|c| c.starts_with('I') || c.starts_with('F')), "{log:?}");
    // Near zero it was reset: re-based to the journal's counters.
    let (mut l, toy) = link(Toy { counts: (0, 0), ..Toy::default() });
    run(&mut l, Some(point), &mut Rec::default(), &AtomicBool::new(false)).unwrap();
    assert!(toy.borrow().log.iter().any(|c| c == "I,l2900,l1100"));
    assert_eq!(toy.borrow().travel, (9000 - 2900, 9200 - 1100));
}

#[test]
fn counters_off_the_way_but_not_near_zero_stop_the_mission() {
    // Pushed 3000 pulses on mid-move: two implausible readings, but nothing like a reset.
    let (mut l, toy) = link(Toy { shove: Some((16, 3000)), ..Toy::default() });
    let e = run(&mut l, None, &mut Rec::default(), &AtomicBool::new(false)).unwrap_err();
    assert!(matches!(e, RobotError::Lost { .. }), "{e}");
    assert!(!toy.borrow().log.iter().any(|c| c.starts_with('I') && c != "I,l0,l0"), "no re-base");
    assert_eq!(toy.borrow().log.last().unwrap(), "D,l0,l0");
}

/// Abandons the mission after `n` confirmed moves, sending the next one first.
struct Die(usize);

impl Observer for Die {
    fn confirmed(&mut self, index: usize, _mv: &Move) -> Result<Flow, String> {
        Ok(if index + 1 == self.0 { Flow::Abandon { send_next: true } } else { Flow::Continue })
    }
}

#[test]
fn a_resume_with_lost_entries_finds_the_robot_further_on() {
    let cfg = MissionConfig { poll_interval: Duration::ZERO, ..MissionConfig::default() };
    let stop = AtomicBool::new(false);
    let (mut l, toy) = link(Toy::default());
    // Run 1 confirms moves 0..=2 and dies having sent move 3.
    let e = run_mission(&mut l, &moves(), &cfg, None, &stop, &mut Die(3)).unwrap_err();
    assert!(matches!(e, RobotError::Interrupted { confirmed: 3 }), "{e}");
    // Its journal lost the entries of moves 1 and 2: resume after move 0.
    let mut rec = Rec::default();
    let point = ResumePoint { next: 1, counts: (2000, 2000) };
    let rep = run(&mut l, Some(point), &mut rec, &stop).unwrap();
    assert_eq!(rec.confirmed, vec![1, 2, 3, 4]);
    assert_eq!(rep.rebases, 0);
    let found = rec.events.iter().find_map(|e| match e {
        Event::Resumed { found, .. } => Some(*found),
        _ => None,
    });
    assert_eq!(found, Some(Found::InMove(3)));
    let t = toy.borrow();
    assert!(!t.log.iter().any(|c| c.starts_with('I') && c != "I,l0,l0"), "no re-base");
    assert_eq!(t.travel, (9000, 9200), "the wheels end at the last target");
}

#[test]
fn a_robot_that_does_not_move_is_stopped_not_rammed() {
    let (mut l, toy) = link(Toy { stuck: true, ..Toy::default() });
    let e = run(&mut l, None, &mut Rec::default(), &AtomicBool::new(false)).unwrap_err();
    let RobotError::Stalled { index: 0, counts: (0, 0), target: (2000, 2000), proximity, .. } = &e
    else {
        panic!("{e}");
    };
    assert_eq!(obstacle_in_front(*proximity, Travel::Forward, OBSTACLE_THRESHOLD), Some(true));
    assert!(e.to_string().contains("obstacle in front (front-left 1023, front-right 990"), "{e}");
    // The move was sent once, then the robot stopped and its sensors read: no re-send.
    let log = &toy.borrow().log;
    let moves: Vec<_> = log.iter().filter(|c| c.starts_with('F')).collect();
    assert_eq!(moves, ["F,l2000,l2000"], "{log:?}");
    let tail: Vec<_> = log.iter().filter(|c| !c.starts_with('R')).skip(5).collect();
    assert_eq!(tail, ["D,l0,l0", "N", "D,l0,l0"], "{log:?}");
    // At least a second of simulated time without progress before the stop.
    assert!(l.clock().now() >= Duration::from_secs(1));
}
