//! The exact wire bytes of a few frames, pinned before the hand-written COBS and CRC code was
//! replaced by the `cobs` and `crc` crates, so that the replacement is proven byte-identical.
//!
//! The vectors were produced by the hand-written encoder and cross-checked outside Rust (a
//! ten-line COBS decoder in Python and `binascii.crc_hqx(body, 0xFFFF)`, which is
//! CRC-16/CCITT-FALSE): every frame decodes to `postcard(Envelope)` followed by its CRC-16,
//! little-endian. They cover the smallest frame, zeros inside and at group ends, negative and
//! zig-zag varints, `f32` fields, and the two largest frames (a full mission chunk with extreme
//! targets, and a full map chunk of 200 zero bytes: 200 one-byte COBS groups).

use khepera_protocol::frame::*;

/// The largest mission chunk: 20 moves with extreme targets (212 COBS bytes, 211 raw).
const MISSION_CHUNK_Q: &str = concat!(
    "Q,d401ffff0301ffff0314ffffffff0ffeffffff0ffdffffff0ffcffffff0ffbffffff0ffaffffff0ff9ffff",
    "ff0ff8ffffff0ff7ffffff0ff6ffffff0ff5ffffff0ff4ffffff0ff3ffffff0ff2ffffff0ff1ffffff0ff0ff",
    "ffff0fefffffff0feeffffff0fedffffff0fecffffff0febffffff0feaffffff0fe9ffffff0fe8ffffff0fe7",
    "ffffff0fe6ffffff0fe5ffffff0fe4ffffff0fe3ffffff0fe2ffffff0fe1ffffff0fe0ffffff0fdfffffff0f",
    "deffffff0fddffffff0fdcffffff0fdbffffff0fdaffffff0fd9ffffff0fd8ffffff0faa0c",
);

/// A full map chunk of zero bytes (210 COBS bytes, 209 raw).
const MAP_CHUNK_Q: &str = concat!(
    "Q,08010904ff01c8010101010101010101010101010101010101010101010101010101010101010101010101",
    "0101010101010101010101010101010101010101010101010101010101010101010101010101010101010101",
    "0101010101010101010101010101010101010101010101010101010101010101010101010101010101010101",
    "0101010101010101010101010101010101010101010101010101010101010101010101010101010101010101",
    "0101010101010101010101010101010101010101010101010101010101010101039d6c",
);

/// Mission chunk `index` with `moves` as given.
fn mission_chunk(index: u16, moves: &[(i32, i32)]) -> Body {
    let mut v = heapless::Vec::new();
    for &(left, right) in moves {
        v.push(WireMove { left, right }).unwrap();
    }
    Body::MissionChunk(MissionChunk { index, moves: v })
}

fn map_chunk(index: u16, bytes: &[u8]) -> Body {
    Body::MapChunk(MapChunk { index, bytes: heapless::Vec::from_slice(bytes).unwrap() })
}

/// Each envelope and its `Q` line (COBS bytes in lower-case hex, no terminator).
fn vectors() -> Vec<(Envelope, &'static str)> {
    let extremes: Vec<(i32, i32)> =
        (0..MISSION_CHUNK_MOVES as i32).map(|i| (i32::MIN + i, i32::MAX - i)).collect();
    vec![
        (Envelope::new(0, Body::Abort), "Q,020104066a9b"),
        (
            Envelope::new(
                258,
                Body::MissionEnd(TransferEnd { id: 7, chunks: 2, crc32: 0xCBF4_3926 }),
            ),
            "Q,0e018202020702a6f2d0df0cf8d9",
        ),
        (
            Envelope::new(
                1,
                mission_chunk(0, &[(0, 0x0100_0000), (-1000, 0x0100_0001), (-2000, 0x0100_0002)]),
            ),
            "Q,0401010102031380808010cf0f828080109f1f848080100be0",
        ),
        (
            Envelope::new(
                65535,
                Body::MapHeader(MapHeader {
                    map_id: 42,
                    width: 640,
                    height: 640,
                    resolution_mm: 5.0,
                    robot_width_mm: 130.0,
                    start_x: 3,
                    start_y: 0,
                    start_heading_rad: 1.5,
                }),
            ),
            "Q,0b01ffff03032a800580050103a0400104024303010105c03ff4ee",
        ),
        (Envelope::new(2, map_chunk(1, &[0, 0, 0xff, 0, 1, 2])), "Q,0601020401060102ff05010205f0"),
        (Envelope::new(65535, mission_chunk(65535, &extremes)), MISSION_CHUNK_Q),
        (Envelope::new(9, map_chunk(255, &[0; MAP_CHUNK_BYTES])), MAP_CHUNK_Q),
    ]
}

fn unhex(h: &str) -> Vec<u8> {
    (0..h.len()).step_by(2).map(|i| u8::from_str_radix(&h[i..i + 2], 16).unwrap()).collect()
}

#[test]
fn q_lines_are_pinned() {
    for (env, q) in vectors() {
        let mut line = [0u8; MAX_Q_LINE + 1];
        let n = encode_q_line(&env, &mut line).unwrap();
        assert_eq!(std::str::from_utf8(&line[..n - 1]).unwrap(), q, "{env:?}");
        assert_eq!(line[n - 1], b'\n');
        assert_eq!(parse_q_line(q.as_bytes()), Ok(QRequest::Frame(env.clone())));
        // Receivers accept upper-case hex too.
        let upper = format!("Q,{}", q[2..].to_ascii_uppercase());
        assert_eq!(parse_q_line(upper.as_bytes()), Ok(QRequest::Frame(env)));
    }
}

#[test]
fn binary_frames_are_pinned() {
    let mut reader = FrameReader::new();
    for (env, q) in vectors() {
        let cobs = unhex(&q[2..]);
        assert!(!cobs.contains(&0));
        let mut buf = [0u8; MAX_FRAME_WIRE];
        let n = encode_frame(&env, &mut buf).unwrap();
        assert_eq!(&buf[..n - 1], &cobs[..], "{env:?}");
        assert_eq!(buf[n - 1], 0);
        let mut c = [0u8; MAX_FRAME_COBS];
        let m = encode_frame_cobs(&env, &mut c).unwrap();
        assert_eq!(&c[..m], &cobs[..]);
        assert_eq!(decode_frame(&cobs), Ok(env.clone()));
        let got: Vec<_> = buf[..n].iter().filter_map(|&b| reader.push(b)).collect();
        assert_eq!(got, [Ok(env)]);
    }
}

#[test]
fn crc_check_values() {
    // The catalogue's check values (CRC RevEng): CRC-16/CCITT-FALSE and CRC-32/ISO-HDLC.
    assert_eq!(crc16_ccitt(b"123456789"), 0x29B1);
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    let mut c = Crc32::new();
    c.update(b"1234");
    c.update(b"56789");
    assert_eq!(c.finish(), 0xCBF4_3926);
    assert_eq!(Crc32::new().finish(), 0);
    assert_eq!(crc32(&[]), 0);
    assert_eq!(crc16_ccitt(&[]), 0xFFFF);
}

#[test]
fn invalid_cobs_is_classified() {
    // Empty, a zero inside (a Q line can carry one in hex), a group running past the end, a
    // zero code, and COBS that decodes to fewer bytes than a version byte plus a CRC.
    for bad in [&[][..], &[0], &[3, 1], &[2, 1, 0, 2, 1], &[1, 0], &[1], &[3, 1, 2], &[2, 1, 2, 0]]
    {
        assert_eq!(decode_frame(bad), Err(FrameError::Cobs), "{bad:?}");
    }
    assert_eq!(parse_q_line(b"Q,"), Err(FrameError::Cobs));
    assert_eq!(parse_q_line(b"Q,0201040600009b"), Err(FrameError::Cobs));
    // A valid frame followed by a zero (and more) is not a frame.
    assert_eq!(parse_q_line(b"Q,020104066a9b00"), Err(FrameError::Cobs));
    assert_eq!(parse_q_line(b"Q,020104066a9b00ff"), Err(FrameError::Cobs));
    assert_eq!(decode_frame(&[0, 2, 1, 4, 6, 0x6a, 0x9b]), Err(FrameError::Cobs));
    // Valid COBS, wrong CRC.
    assert_eq!(parse_q_line(b"Q,020104066a9c"), Err(FrameError::Crc));
    // One byte over the longest COBS frame.
    assert_eq!(decode_frame(&[1; MAX_FRAME_COBS + 1]), Err(FrameError::TooLong));
}
