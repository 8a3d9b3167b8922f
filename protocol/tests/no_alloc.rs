//! Proves the crate's hot paths never touch the heap: a counting global allocator is armed
//! around encoding, parsing, line splitting, motion compilation and a whole frame transfer,
//! after a negative control shows the counter is live.

use isoc_test_support::counted;
use khepera_protocol::frame::{
    encode_q_line, encode_q_reply, parse_q_reply, Envelope, MapFrames, MapHeader, MissionFrames,
    Receiver, WireMove, MAX_Q_LINE, MAX_Q_REPLY,
};
use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::motion::{compile, DriveConfig, Move, Pose};
use khepera_protocol::text::{
    encode_command, encode_reply, parse_command, parse_reply, Command, Reply, MAX_LINE,
};

#[global_allocator]
static GLOBAL: isoc_test_support::Counting = isoc_test_support::Counting;

fn main() {
    // Negative control: the counter sees a Box.
    let (_, n) = counted(|| std::hint::black_box(Box::new(1u64)));
    assert!(n >= 1, "counting allocator is not live");

    // Buffers prepared outside the armed region.
    let mut plan = [(0.0f64, 0.0f64); 400];
    for (i, p) in plan.iter_mut().enumerate() {
        let row = (i / 2) as f64 * 65.0;
        let x = if (i / 2) % 2 == (i % 2) { 0.0 } else { 2000.0 };
        *p = (x, row);
    }
    let mut moves = vec![Move::ZERO; 1000];
    let mut grid = vec![0u8; 51_200];
    grid[100] = 0x5a;
    let mut rx_grid = vec![0u8; 51_200];
    let mut rx_moves = vec![WireMove::default(); 1000];
    let cfg = DriveConfig::default();

    let (ok, n) = counted(|| {
        let mut reader = LineReader::<MAX_LINE>::new();
        let mut buf = [0u8; 700];
        // Text round trip.
        let cmd = Command::MoveTo { left: -123, right: 456 };
        let len = encode_command(&cmd, &mut buf).unwrap();
        let mut parsed = None;
        for &b in &buf[..len] {
            if let Some(LineEvent::Line(l)) = reader.push(b) {
                parsed = Some(parse_command(l).unwrap());
            }
        }
        let rlen = encode_reply(&Reply::Position { left: 1, right: 2 }, &mut buf).unwrap();
        let reply = parse_reply(&buf[..rlen - 2]).unwrap();
        // Motion.
        let stats = compile(&plan, Some(0.0), &cfg, &mut moves).unwrap();
        // Frames: a mission and a 640x640 map, through the receiver.
        let mut rx = Receiver::new(&mut rx_grid, &mut rx_moves);
        let mut line = [0u8; MAX_Q_LINE + 1];
        let mut rbuf = [0u8; MAX_Q_REPLY];
        let mission = MissionFrames::new(1, &moves[..stats.moves], &cfg, Pose::default()).unwrap();
        let header = MapHeader {
            map_id: 2,
            width: 640,
            height: 640,
            resolution_mm: 5.0,
            robot_width_mm: 130.0,
            start_x: 0,
            start_y: 0,
            start_heading_rad: 0.0,
        };
        let map = MapFrames::new(header, &grid).unwrap();
        let mut all_ok = true;
        for (seq, body) in mission.chain(map).enumerate() {
            let len = encode_q_line(&Envelope::new(seq as u16, body), &mut line).unwrap();
            let r = rx.handle_line(&line[..len - 1]);
            let rl = encode_q_reply(&r, &mut rbuf).unwrap();
            all_ok &= parse_q_reply(&rbuf[..rl - 2]).is_ok();
        }
        let done = rx.map.map().is_some() && rx.mission.mission().is_some();
        parsed == Some(cmd) && reply == Reply::Position { left: 1, right: 2 } && all_ok && done
    });
    assert!(ok, "the armed workload failed");
    assert_eq!(n, 0, "{n} heap allocations in protocol code");
    println!("no_alloc: ok (0 allocations; negative control counted)");
}
