//! Compact frames: sizes, loopback of every body over both links, whole map and mission
//! transfers through the robot-side `Receiver`, error detection, and no panics on garbage.

use khepera_protocol::frame::*;
use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::motion::{compile, DriveConfig, Move, Pose};
use khepera_protocol::text::{self, MAX_LINE};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn map_header(w: u16, h: u16) -> MapHeader {
    MapHeader {
        map_id: 42,
        width: w,
        height: h,
        resolution_mm: 5.0,
        robot_width_mm: 130.0,
        start_x: 3,
        start_y: 4,
        start_heading_rad: 1.5,
    }
}

fn sample_bodies() -> Vec<Body> {
    let full_chunk =
        MapChunk { index: 65535, bytes: heapless::Vec::from_slice(&[0xff; 200]).unwrap() };
    let mut moves = heapless::Vec::new();
    for i in 0..MISSION_CHUNK_MOVES as i32 {
        moves.push(WireMove { left: i32::MIN + i, right: i32::MAX - i }).unwrap();
    }
    vec![
        Body::MissionHeader(MissionHeader {
            mission_id: 1,
            moves: u32::MAX,
            target: 0,
            max_speed: 15000,
            acc: 10,
            start_x_mm: -1.5,
            start_y_mm: 1e9,
            start_heading_rad: -3.0,
        }),
        Body::MissionChunk(MissionChunk { index: 65535, moves }),
        Body::MissionEnd(TransferEnd { id: 1, chunks: 9, crc32: u32::MAX }),
        Body::MapHeader(map_header(640, 640)),
        Body::MapChunk(full_chunk),
        Body::MapChunk(MapChunk { index: 0, bytes: heapless::Vec::new() }),
        Body::MapEnd(TransferEnd { id: 42, chunks: 256, crc32: 0 }),
        Body::Abort,
        Body::PlanDrive(khepera_protocol::frame::PlanDrive { map_id: 42 }),
    ]
}

#[test]
fn sizes() {
    println!(
        "envelope ≤ {MAX_ENVELOPE} B, raw ≤ {MAX_FRAME_RAW} B, cobs ≤ {MAX_FRAME_COBS} B, \
         wire ≤ {MAX_FRAME_WIRE} B, Q line ≤ {MAX_Q_LINE} B"
    );
    const { assert!(MAX_FRAME_WIRE <= 256) };
    const { assert!(MAX_Q_LINE <= MAX_LINE) };
    // The largest bodies reach the computed bound.
    let mut buf = [0u8; MAX_FRAME_WIRE];
    let worst = sample_bodies()
        .into_iter()
        .map(|b| encode_frame(&Envelope::new(u16::MAX, b), &mut buf).unwrap())
        .max()
        .unwrap();
    assert!(worst <= MAX_FRAME_WIRE && worst + 8 >= MAX_FRAME_WIRE, "{worst}");
}

#[test]
fn loopback_binary_and_q_line() {
    let mut reader = FrameReader::new();
    let mut lines = LineReader::<MAX_LINE>::new();
    for (seq, body) in sample_bodies().into_iter().enumerate() {
        let env = Envelope::new(seq as u16, body);
        // Binary link, with junk delimiters around.
        let mut buf = [0u8; MAX_FRAME_WIRE];
        let n = encode_frame(&env, &mut buf).unwrap();
        assert!(!buf[..n - 1].contains(&0) && buf[n - 1] == 0);
        let mut got = None;
        for &b in [0u8].iter().chain(&buf[..n]) {
            if let Some(r) = reader.push(b) {
                got = Some(r.unwrap());
            }
        }
        assert_eq!(got.as_ref(), Some(&env));
        // ASCII link through the line reader.
        let mut line = [0u8; MAX_Q_LINE + 1];
        let n = encode_q_line(&env, &mut line).unwrap();
        assert!(line[2..n - 1].iter().all(|c| c.is_ascii_digit() || (b'a'..=b'f').contains(c)));
        let mut parsed = None;
        for &b in &line[..n] {
            if let Some(LineEvent::Line(l)) = lines.push(b) {
                assert!(text::is_frame_line(l));
                assert_eq!(text::parse_command(l), Err(text::ParseError::FrameLine));
                parsed = Some(parse_q_line(l).unwrap());
            }
        }
        assert_eq!(parsed, Some(QRequest::Frame(env)));
    }
}

/// The frame is postcard's own framing: the envelope and its CRC-16 through postcard's plain
/// COBS flavour give the same wire bytes, and postcard's COBS reader finds the envelope in them.
#[test]
fn cobs_matches_postcard() {
    for body in sample_bodies() {
        let env = Envelope::new(3, body);
        let mut plain = [0u8; 300];
        let plain = postcard::to_slice(&env, &mut plain).unwrap().to_vec();
        let crc = crc16_ccitt(&plain).to_le_bytes();
        let mut stuffed = [0u8; 300];
        let stuffed = postcard::to_slice_cobs(&(&env, crc), &mut stuffed).unwrap().to_vec();
        let mut mine = [0u8; MAX_FRAME_WIRE];
        let n = encode_frame(&env, &mut mine).unwrap();
        assert_eq!(&mine[..n], &stuffed[..]);
        assert_eq!(postcard::from_bytes_cobs::<Envelope>(&mut mine[..n]), Ok(env));
    }
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let env = Envelope::new(9, sample_bodies().swap_remove(1));
    let mut buf = [0u8; MAX_FRAME_COBS];
    let n = encode_frame_cobs(&env, &mut buf).unwrap();
    let mut rejected = 0;
    for i in 0..n {
        for bit in 0..8 {
            let mut c = buf;
            c[i] ^= 1 << bit;
            match decode_frame(&c[..n]) {
                Ok(e) => assert_eq!(e, env, "flip {i}:{bit} accepted as a different frame"),
                Err(_) => rejected += 1,
            }
        }
    }
    assert_eq!(rejected, n * 8);
}

#[test]
fn version_is_checked() {
    let env = Envelope { version: 2, seq: 1, body: Body::Abort };
    let mut buf = [0u8; MAX_FRAME_COBS];
    let n = encode_frame_cobs(&env, &mut buf).unwrap();
    assert_eq!(decode_frame(&buf[..n]), Err(FrameError::Version(2)));
}

#[test]
fn q_replies_round_trip() {
    let mut buf = [0u8; MAX_Q_REPLY];
    let mut all = vec![QReply::Version(FORMAT_VERSION)];
    for s in FrameStatus::ALL {
        all.push(QReply::Status { status: s, seq: None });
        all.push(QReply::Status { status: s, seq: Some(65535) });
    }
    for r in all {
        let n = encode_q_reply(&r, &mut buf).unwrap();
        assert!(buf[..n].ends_with(b"\r\n"));
        assert_eq!(parse_q_reply(&buf[..n - 2]), Ok(r));
    }
    let n = encode_q_reply(&QReply::Status { status: FrameStatus::Ok, seq: Some(12) }, &mut buf);
    assert_eq!(&buf[..n.unwrap()], b"q,ok,12\r\n");
    assert_eq!(parse_q_reply(b"q,nope"), Err(FrameError::NotQLine));
    assert_eq!(parse_q_reply(b"q,ok,-1"), Err(FrameError::NotQLine));
    assert_eq!(parse_q_reply(b"q,ok,1,2"), Err(FrameError::NotQLine));
    assert_eq!(parse_q_reply(b"$"), Err(FrameError::NotQLine));
}

#[test]
fn probe() {
    let mut buf = [0u8; 4];
    let n = encode_q_probe(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"Q\n");
    let mut bits = [0u8; 8];
    let mut moves = [WireMove::default(); 2];
    let mut rx = Receiver::new(&mut bits, &mut moves);
    assert_eq!(rx.handle_line(b"Q"), QReply::Version(FORMAT_VERSION));
    assert_eq!(rx.handle_line(b"Q,zz"), QReply::from_error(FrameError::Hex));
    assert_eq!(rx.handle_line(b"Q,0"), QReply::from_error(FrameError::Hex));
}

/// Send every body as a Q line through a line reader to the receiver, as the sim would.
fn transfer(rx: &mut Receiver<'_>, bodies: impl Iterator<Item = Body>) -> (usize, usize, QReply) {
    let mut lines = LineReader::<MAX_LINE>::new();
    let mut line = [0u8; MAX_Q_LINE + 1];
    let mut reply = [0u8; MAX_Q_REPLY];
    let (mut frames, mut bytes) = (0, 0);
    let mut last = QReply::Version(0);
    for (seq, body) in bodies.enumerate() {
        let n = encode_q_line(&Envelope::new(seq as u16, body), &mut line).unwrap();
        frames += 1;
        for &b in &line[..n] {
            if let Some(LineEvent::Line(l)) = lines.push(b) {
                last = rx.handle_line(l);
                let r = encode_q_reply(&last, &mut reply).unwrap();
                bytes += n + r;
                match last {
                    QReply::Status { status, seq: s } => {
                        assert!(status.is_success(), "{status} at frame {seq}");
                        assert_eq!(s, Some(seq as u16));
                    }
                    QReply::Version(_) => panic!(),
                }
            }
        }
    }
    (frames, bytes, last)
}

#[test]
fn map_640x640_transfer() {
    let h = map_header(640, 640);
    assert_eq!(h.packed_len(), 51_200);
    let mut src = vec![0u8; 51_200];
    let mut seed = 12345u32;
    for y in 0..640 {
        for x in 0..640 {
            seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
            set_cell(&mut src, 640, x, y, seed >> 31 == 1);
        }
    }
    let frames = MapFrames::new(h, &src).unwrap();
    assert_eq!(frames.frame_count(), 258);
    let mut bits = vec![0u8; 51_200];
    let mut moves = [WireMove::default(); 1];
    let mut rx = Receiver::new(&mut bits, &mut moves);
    let (n, bytes, last) = transfer(&mut rx, frames);
    assert_eq!(n, 258);
    assert_eq!(last, QReply::Status { status: FrameStatus::Done, seq: Some(257) });
    let (got_h, got) = rx.map.map().unwrap();
    assert_eq!(*got_h, h);
    assert_eq!(got, &src[..]);
    assert_eq!(cell(got, 640, 639, 639), cell(&src, 640, 639, 639));
    println!(
        "640x640 map: {n} Q lines, {bytes} bytes both ways ({:.1} s at 115200 baud)",
        bytes as f64 * 10.0 / 115_200.0
    );
}

#[test]
fn mission_transfer() {
    let cfg = DriveConfig::default();
    let mut plan = Vec::new();
    for i in 0..100 {
        let y = f64::from(i) * 65.0;
        plan.push(if i % 2 == 0 { (0.0, y) } else { (2000.0, y) });
        plan.push(if i % 2 == 0 { (2000.0, y) } else { (0.0, y) });
    }
    let mut out = vec![Move::ZERO; 400];
    let stats = compile(&plan, Some(0.0), &cfg, &mut out).unwrap();
    let moves = &out[..stats.moves];
    let frames = MissionFrames::new(7, moves, &cfg, Pose::new(0.0, 0.0, 0.0)).unwrap();
    let mut bits = [0u8; 1];
    let mut store = vec![WireMove::default(); 400];
    let mut rx = Receiver::new(&mut bits, &mut store);
    let (n, bytes, last) = transfer(&mut rx, frames);
    assert_eq!(last, QReply::Status { status: FrameStatus::Done, seq: Some(n as u16 - 1) });
    let (h, got) = rx.mission.mission().unwrap();
    assert_eq!(h.moves as usize, moves.len());
    assert!(got.iter().zip(moves).all(|(w, m)| w.left == m.left && w.right == m.right));
    println!(
        "mission of {} moves: text {} B requests + {} B replies; frames: {n} Q lines, {bytes} B both ways",
        stats.moves, stats.wire_bytes, stats.reply_bytes
    );
}

#[test]
fn transfer_errors() {
    let mut bits = [0u8; 64];
    let mut moves = [WireMove::default(); 4];
    let mut asm = MapAssembler::new(&mut bits);
    let chunk = |index, n| {
        Body::MapChunk(MapChunk {
            index,
            bytes: heapless::Vec::from_slice(&[1u8; 200][..n]).unwrap(),
        })
    };
    assert_eq!(asm.accept(&chunk(0, 8)), Some(FrameStatus::Order));
    assert_eq!(
        asm.accept(&Body::MapEnd(TransferEnd { id: 42, chunks: 0, crc32: 0 })),
        Some(FrameStatus::Order)
    );
    assert_eq!(asm.accept(&Body::MapHeader(map_header(640, 640))), Some(FrameStatus::Full));
    assert_eq!(asm.accept(&Body::MapHeader(map_header(16, 4))), Some(FrameStatus::Ok)); // 8 bytes
    assert_eq!(asm.accept(&chunk(1, 8)), Some(FrameStatus::Order));
    assert_eq!(asm.accept(&chunk(0, 9)), Some(FrameStatus::Mismatch));
    assert_eq!(asm.accept(&chunk(0, 8)), Some(FrameStatus::Ok));
    assert_eq!(asm.accept(&chunk(0, 8)), Some(FrameStatus::Ok)); // repeat
    assert_eq!(
        asm.accept(&Body::MapEnd(TransferEnd { id: 42, chunks: 1, crc32: 0 })),
        Some(FrameStatus::Mismatch)
    );
    assert!(asm.map().is_none());
    let good = crc32(&[1u8; 8]);
    assert_eq!(
        asm.accept(&Body::MapEnd(TransferEnd { id: 41, chunks: 1, crc32: good })),
        Some(FrameStatus::Mismatch)
    );
    assert_eq!(
        asm.accept(&Body::MapEnd(TransferEnd { id: 42, chunks: 1, crc32: good })),
        Some(FrameStatus::Done)
    );
    assert_eq!(asm.map().unwrap().1, &[1u8; 8]);
    assert_eq!(asm.accept(&Body::MissionEnd(TransferEnd { id: 0, chunks: 0, crc32: 0 })), None);
    assert_eq!(asm.accept(&Body::Abort), Some(FrameStatus::Ok));
    assert!(asm.map().is_none());

    let mut m = MissionAssembler::new(&mut moves);
    let hdr = |n| {
        Body::MissionHeader(MissionHeader {
            mission_id: 5,
            moves: n,
            target: 0,
            max_speed: 1,
            acc: 1,
            start_x_mm: 0.0,
            start_y_mm: 0.0,
            start_heading_rad: 0.0,
        })
    };
    assert_eq!(m.accept(&hdr(5)), Some(FrameStatus::Full));
    assert_eq!(m.accept(&hdr(0)), Some(FrameStatus::Ok));
    assert_eq!(
        m.accept(&Body::MissionEnd(TransferEnd { id: 5, chunks: 0, crc32: Crc32::new().finish() })),
        Some(FrameStatus::Done)
    );
    assert_eq!(m.mission().unwrap().1.len(), 0);
}

#[test]
fn map_frames_checks_length() {
    assert_eq!(
        MapFrames::new(map_header(640, 640), &[0u8; 10]).err(),
        Some(FrameError::Inconsistent)
    );
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 1000,
        rng_seed: RngSeed::Fixed(1),
        ..ProptestConfig::default()
    })]

    /// Arbitrary bytes on the binary link: no panic, and a valid frame after a delimiter is
    /// always recovered.
    #[test]
    fn frame_reader_resyncs(garbage in proptest::collection::vec(any::<u8>(), 0..600), seq in any::<u16>()) {
        let env = Envelope::new(seq, Body::Abort);
        let mut buf = [0u8; MAX_FRAME_WIRE];
        let n = encode_frame(&env, &mut buf).unwrap();
        let mut r = FrameReader::new();
        let mut last = None;
        for &b in garbage.iter().chain(&[0u8]).chain(&buf[..n]) {
            if let Some(x) = r.push(b) {
                last = Some(x);
            }
        }
        prop_assert_eq!(last, Some(Ok(env)));
    }

    /// Arbitrary `Q,` payloads: the receiver answers every one and never panics.
    #[test]
    fn receiver_total(hex in "[0-9a-fA-F]{0,560}", raw in proptest::collection::vec(any::<u8>(), 0..700)) {
        let mut bits = [0u8; 64];
        let mut moves = [WireMove::default(); 8];
        let mut rx = Receiver::new(&mut bits, &mut moves);
        let mut line = b"Q,".to_vec();
        line.extend_from_slice(hex.as_bytes());
        let _ = rx.handle_line(&line);
        let _ = rx.handle_line(&raw);
        let _ = parse_q_reply(&raw);
    }

    /// Random content with a valid version byte and CRC reaches postcard: never panics.
    #[test]
    fn decode_total_behind_valid_crc(body in proptest::collection::vec(any::<u8>(), 0..230)) {
        let mut raw = vec![FORMAT_VERSION];
        raw.extend_from_slice(&body);
        let crc = crc16_ccitt(&raw).to_le_bytes();
        raw.extend_from_slice(&crc);
        let mut c = [0u8; 300];
        let n = cobs::encode(&raw, &mut c);
        match decode_frame(&c[..n]) {
            Ok(env) => {
                // Whatever decodes is a valid envelope that re-encodes within the bounds.
                let mut again = [0u8; MAX_FRAME_COBS];
                prop_assert!(encode_frame_cobs(&env, &mut again).is_ok());
            }
            Err(e) => prop_assert!(matches!(e, FrameError::Malformed | FrameError::TooLong)),
        }
    }
}
