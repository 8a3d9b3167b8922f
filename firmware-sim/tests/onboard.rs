//! The `Q` extension: a stock robot answers `$`; with on-board memory the robot answers the
//! probe, takes a mission in frames, drives it by itself, and agrees with the shared odometry.

mod common;

use common::Client;
use khepera_protocol::frame::{
    encode_q_line, Body, Envelope, MapFrames, MapHeader, MissionFrames, MAX_Q_LINE,
};
use khepera_protocol::motion::{compile, DriveConfig, Move, Pose as MPose};
use khepera_sim::onboard::{OnBoardBuffers, OnBoardEvent};
use khepera_sim::{Firmware, FirmwareConfig, Pose};

fn q_line(seq: u16, body: Body) -> String {
    let mut buf = [0u8; MAX_Q_LINE + 1];
    let n = encode_q_line(&Envelope::new(seq, body), &mut buf).unwrap();
    String::from_utf8(buf[..n - 1].to_vec()).unwrap()
}

#[test]
fn a_stock_robot_answers_dollar_to_q() {
    let mut c =
        Client::new(Firmware::new(FirmwareConfig::default(), None, Pose::default()).unwrap());
    assert_eq!(c.cmd("Q"), "$");
    assert_eq!(c.cmd(&q_line(1, Body::Abort)), "$");
    assert_eq!(c.cmd("B"), "b,2,0");
}

#[test]
fn a_mission_in_frames_is_driven_on_board() {
    let mut buffers = OnBoardBuffers::new();
    let fw =
        Firmware::with_onboard(FirmwareConfig::default(), None, Pose::default(), buffers.memory())
            .unwrap();
    let mut c = Client::new(fw);
    assert_eq!(c.cmd("Q"), "q,version,1");

    // A square of 100 mm sides, compiled by the host's motion compiler.
    let cfg = DriveConfig::default();
    let plan = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0), (0.0, 0.0)];
    let mut moves = [Move::ZERO; 16];
    let stats = compile(&plan, Some(0.0), &cfg, &mut moves).unwrap();
    let moves = &moves[..stats.moves];
    let frames = MissionFrames::new(9, moves, &cfg, MPose::new(0.0, 0.0, 0.0)).unwrap();
    let n = frames.frame_count();
    for (i, body) in frames.enumerate() {
        let reply = c.cmd(&q_line(i as u16, body));
        let want = if i + 1 == n { format!("q,done,{i}") } else { format!("q,ok,{i}") };
        assert_eq!(reply, want);
    }
    assert!(c.fw.mission_progress().is_some(), "driving");
    // A repeated End (after a lost reply) is `done` again and does not restart the mission.
    c.wait(500_000);
    let progress = c.fw.mission_progress();
    let mut again = MissionFrames::new(9, moves, &cfg, MPose::new(0.0, 0.0, 0.0)).unwrap();
    let end = again.nth(n - 1).unwrap();
    assert_eq!(c.cmd(&q_line(99, end)), "q,done,99");
    assert_eq!(c.fw.mission_progress(), progress);
    // Text commands keep working while the mission runs.
    assert!(c.cmd("R").starts_with("r,"));
    let mut t = 0;
    while c.fw.mission_progress().is_some() {
        c.wait(100_000);
        t += 1;
        assert!(t < 600, "mission did not finish in 60 s");
    }
    let last = moves.last().unwrap();
    assert_eq!(c.cmd("R"), format!("r,{},{}", last.left, last.right));
    let p = c.fw.pose();
    let want = last.pose_counts;
    // Rotations whose wheels differ by one pulse are not exact arcs when each wheel runs its own
    // trapezoid: the executed track may differ from the dead reckoning by a fraction of a pulse.
    let mpp = cfg.mm_per_pulse;
    assert!((p.x_mm - want.x_mm).hypot(p.y_mm - want.y_mm) < mpp, "{p:?} vs {want:?}");
    assert!((p.heading - want.heading_rad).abs() < 1e-9);
    assert!(p.x_mm.hypot(p.y_mm) < 0.2, "back at the start: {p:?}");
    let events: Vec<OnBoardEvent> = c.log_onboard();
    assert_eq!(
        events,
        [
            OnBoardEvent::MissionStarted { moves: moves.len() },
            OnBoardEvent::Finished { moves: moves.len() }
        ]
    );
}

#[test]
fn a_motion_command_stops_the_mission() {
    let mut buffers = OnBoardBuffers::new();
    let fw =
        Firmware::with_onboard(FirmwareConfig::default(), None, Pose::default(), buffers.memory())
            .unwrap();
    let mut c = Client::new(fw);
    let cfg = DriveConfig::default();
    let plan = [(0.0, 0.0), (500.0, 0.0), (500.0, 500.0)];
    let mut moves = [Move::ZERO; 8];
    let stats = compile(&plan, Some(0.0), &cfg, &mut moves).unwrap();
    for (i, body) in MissionFrames::new(1, &moves[..stats.moves], &cfg, MPose::new(0.0, 0.0, 0.0))
        .unwrap()
        .enumerate()
    {
        assert!(c.cmd(&q_line(i as u16, body)).starts_with("q,"));
    }
    c.wait(1_000_000);
    assert_eq!(c.cmd("D,l0,l0"), "d");
    assert_eq!(c.fw.mission_progress(), None);
    c.wait(2_000_000);
    assert_eq!(c.cmd("E"), "e,0,0");
    assert!(matches!(c.log_onboard().last(), Some(OnBoardEvent::Aborted { .. })));
}

#[test]
fn bad_frames_get_their_status() {
    let mut buffers = OnBoardBuffers::new();
    let fw =
        Firmware::with_onboard(FirmwareConfig::default(), None, Pose::default(), buffers.memory())
            .unwrap();
    let mut c = Client::new(fw);
    assert_eq!(c.cmd("Q,0"), "q,hex");
    assert_eq!(c.cmd("Q,zz"), "q,hex");
    let good = q_line(5, Body::Abort);
    let mut bad = good.clone().into_bytes();
    let k = bad.len() - 1;
    bad[k] = if bad[k] == b'0' { b'1' } else { b'0' };
    assert_eq!(c.cmd(std::str::from_utf8(&bad).unwrap()), "q,crc");
    assert_eq!(c.cmd(&good), "q,ok,5");
    // A map too large for the robot's buffers.
    let header = MapHeader {
        map_id: 1,
        width: 2000,
        height: 2000,
        resolution_mm: 5.0,
        robot_width_mm: 130.0,
        start_x: 10,
        start_y: 10,
        start_heading_rad: 0.0,
    };
    assert_eq!(c.cmd(&q_line(6, Body::MapHeader(header))), "q,full,6");
    let _ = MapFrames::new; // (map transfers are exercised in the planning test)
    assert_eq!(c.cmd("B"), "b,2,0");
}

/// A map sent in frames is planned on board with isoc-core and driven to the end without a
/// collision, the robot starting where the header says.
#[cfg(feature = "planner")]
#[test]
fn a_map_in_frames_is_planned_and_covered_on_board() {
    use khepera_protocol::frame::{packed_len, set_cell};
    use khepera_sim::map::MapImage;

    // 80 x 50 cells at 10 mm (0.8 m x 0.5 m), 2-cell walls and a pillar.
    let (w, h) = (80u16, 50u16);
    let mut bits = vec![0u8; packed_len(w, h)];
    let mut grey = vec![255u8; usize::from(w) * usize::from(h)];
    for y in 0..h {
        for x in 0..w {
            let wall = x < 2 || y < 2 || x >= w - 2 || y >= h - 2;
            let pillar = (40..48).contains(&x) && (20..30).contains(&y);
            if wall || pillar {
                set_cell(&mut bits, w, x, y, true);
                grey[usize::from(y) * usize::from(w) + usize::from(x)] = 0;
            }
        }
    }
    let header = MapHeader {
        map_id: 3,
        width: w,
        height: h,
        resolution_mm: 10.0,
        // Planned one cell wider on each side than the body: the planner checks paths at pixel
        // resolution (up to ~0.7 cell closer than w/2 to an obstacle corner), and the compiled
        // rotations shift the robot by a fraction of a pulse; with zero margin the exact body
        // disc grazes walls and corners.
        robot_width_mm: 150.0,
        start_x: 10,
        start_y: 10,
        start_heading_rad: 0.0,
    };
    let map = MapImage::from_grey(usize::from(w), usize::from(h), &grey, 10.0).unwrap();
    let start = Pose::from_degrees(105.0, 105.0, 0.0); // the centre of cell (10, 10)
    let mut buffers = OnBoardBuffers::new();
    let fw = Firmware::with_onboard(
        FirmwareConfig::default(),
        Some(map.world()),
        start,
        buffers.memory(),
    )
    .unwrap();
    let mut c = Client::new(fw);
    let frames = MapFrames::new(header, &bits).unwrap();
    let n = frames.frame_count();
    for (i, body) in frames.enumerate() {
        let reply = c.cmd(&q_line(i as u16, body));
        let want = if i + 1 == n { format!("q,done,{i}") } else { format!("q,ok,{i}") };
        assert_eq!(reply, want);
    }
    let events = c.log_onboard();
    let Some(OnBoardEvent::Planned { waypoints, moves }) = events.first().copied() else {
        panic!("not planned: {events:?}");
    };
    assert!(waypoints > 4 && moves > 4, "{waypoints} waypoints, {moves} moves");
    // The plan is held: nothing moves until the host says `PlanDrive` (of this map).
    c.wait(1_000_000);
    assert_eq!(c.fw.mission_progress(), None);
    assert_eq!(c.cmd("R"), "r,0,0");
    let drive = |map_id| Body::PlanDrive(khepera_protocol::frame::PlanDrive { map_id });
    assert_eq!(c.cmd(&q_line(500, drive(4))), "q,order,500", "another map's plan");
    assert_eq!(c.cmd(&q_line(501, drive(3))), "q,ok,501");
    c.wait(200_000);
    let progress = c.fw.mission_progress();
    assert!(progress.is_some(), "driving");
    // A repeat (after a lost reply) does not restart it.
    assert_eq!(c.cmd(&q_line(502, drive(3))), "q,ok,502");
    assert_eq!(c.fw.mission_progress(), progress);
    assert_eq!(
        c.log_onboard().get(1).copied(),
        Some(OnBoardEvent::PlanStarted { waypoints, moves })
    );
    let mut t = 0;
    while c.fw.mission_progress().is_some() {
        c.wait(1_000_000);
        t += 1;
        assert!(t < 3_600, "mission did not finish in an hour of simulated time");
    }
    assert_eq!(c.log.collisions.len(), 0, "collisions: {:?}", c.log.collisions);
    assert_eq!(c.log_onboard().last(), Some(&OnBoardEvent::Finished { moves }));
    // The track visited the whole room: both ends of the free width and height.
    let xs: Vec<f64> = c.log.poses.iter().map(|p| p.1.x_mm).collect();
    let ys: Vec<f64> = c.log.poses.iter().map(|p| p.1.y_mm).collect();
    let (xmin, xmax) =
        (xs.iter().cloned().fold(f64::MAX, f64::min), xs.iter().cloned().fold(f64::MIN, f64::max));
    let (ymin, ymax) =
        (ys.iter().cloned().fold(f64::MAX, f64::min), ys.iter().cloned().fold(f64::MIN, f64::max));
    assert!(
        xmin < 100.0 && xmax > 700.0 && ymin < 100.0 && ymax > 400.0,
        "{xmin} {xmax} {ymin} {ymax}"
    );
    eprintln!(
        "on-board plan: {waypoints} waypoints, {moves} moves, {} s simulated",
        c.now / 1_000_000
    );
}

#[test]
fn random_q_lines_are_answered_and_survived() {
    let mut buffers = OnBoardBuffers::new();
    let fw =
        Firmware::with_onboard(FirmwareConfig::default(), None, Pose::default(), buffers.memory())
            .unwrap();
    let mut c = Client::new(fw);
    let mut rng = khepera_sim::faults::XorShift64::new(5);
    const HEX: &[u8; 16] = b"0123456789abcdef";
    for i in 0..2_000 {
        let len = rng.below(440) as usize;
        let mut line = b"Q,".to_vec();
        for _ in 0..len {
            line.push(HEX[rng.below(16) as usize]);
        }
        // Now and then a real frame with a flipped byte.
        if i % 10 == 0 {
            let q = q_line(i as u16, Body::Abort);
            line = q.into_bytes();
            let k = 2 + rng.below(line.len() as u64 - 2) as usize;
            line[k] = HEX[rng.below(16) as usize];
        }
        line.push(b'\n');
        let reply = c.send_raw(&line, 1_000_000).unwrap();
        assert!(reply.starts_with("q,"), "{reply:?} for {:?}", String::from_utf8_lossy(&line));
    }
    assert_eq!(c.cmd("Q"), "q,version,1");
    assert_eq!(c.cmd("B"), "b,2,0");
}
