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
