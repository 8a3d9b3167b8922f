//! The bodies of the fuzz targets, shared by the libFuzzer targets in `protocol/fuzz` (nightly,
//! coverage-guided) and by the property tests in `tests/fuzz_targets.rs` (stable, every
//! `cargo test`). Each takes arbitrary bytes and panics if a promise is broken.
//!
//! A directory module, so that cargo does not build it as a test target of its own.

use khepera_protocol::frame::{
    decode_frame, encode_frame, encode_q_reply, parse_q_reply, Envelope, FrameReader, Receiver,
    WireMove, MAX_FRAME_WIRE, MAX_Q_REPLY,
};
use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::{
    encode_command, encode_reply, parse_command, parse_reply, Command, MAX_COMMAND_LEN, MAX_LINE,
    MAX_REPLY_LEN,
};

/// Arbitrary bytes through the line reader into both text parsers: lines are non-empty and
/// bounded, whatever parses re-encodes to a line that parses to the same value, and a valid
/// command after a line end is always recovered.
pub fn line_text(data: &[u8]) {
    let mut r = LineReader::<MAX_LINE>::new();
    for &b in data {
        if let Some(LineEvent::Line(l)) = r.push(b) {
            assert!(!l.is_empty() && l.len() <= MAX_LINE);
            if let Ok(cmd) = parse_command(l) {
                let mut buf = [0u8; MAX_COMMAND_LEN];
                let n = encode_command(&cmd, &mut buf).expect("a parsed command re-encodes");
                assert_eq!(buf[n - 1], b'\n');
                assert_eq!(parse_command(&buf[..n - 1]), Ok(cmd));
            }
            if let Ok(reply) = parse_reply(l) {
                let mut buf = [0u8; MAX_REPLY_LEN];
                let n = encode_reply(&reply, &mut buf).expect("a parsed reply re-encodes");
                assert!(buf[..n].ends_with(b"\r\n"));
                assert_eq!(parse_reply(&buf[..n - 2]), Ok(reply));
            }
        }
    }
    let mut last = None;
    for &b in b"\nR\n" {
        if let Some(LineEvent::Line(l)) = r.push(b) {
            last = Some(parse_command(l));
        }
    }
    assert_eq!(last, Some(Ok(Command::ReadPosition)));
}

/// Arbitrary bytes as a `Q` line and a `q` reply, as COBS bytes, and as a binary stream into the
/// robot-side [`Receiver`]: every line is answered with a reply that fits [`MAX_Q_REPLY`], and
/// whatever decodes re-encodes within [`MAX_FRAME_WIRE`] to bytes that decode to an envelope with
/// the same encoding.
pub fn frame(data: &[u8]) {
    let mut bits = [0u8; 512];
    let mut moves = [WireMove::default(); 64];
    let mut rx = Receiver::new(&mut bits, &mut moves);
    let mut reply = [0u8; MAX_Q_REPLY];
    let r = rx.handle_line(data);
    encode_q_reply(&r, &mut reply).expect("every reply fits MAX_Q_REPLY");
    if let Ok(r) = parse_q_reply(data) {
        let n = encode_q_reply(&r, &mut reply).expect("a parsed reply re-encodes");
        assert_eq!(parse_q_reply(&reply[..n - 2]), Ok(r));
    }
    if let Ok(env) = decode_frame(data) {
        reencodes(&env);
        let _ = rx.accept(&env);
    }
    let mut fr = FrameReader::new();
    for &b in data {
        if let Some(Ok(env)) = fr.push(b) {
            reencodes(&env);
            let r = rx.accept(&env);
            encode_q_reply(&r, &mut reply).expect("every reply fits MAX_Q_REPLY");
        }
    }
}

/// `env` encodes within the bounds, and decoding that encoding gives the same bytes again
/// (compared as bytes: a decoded `f32` may be a NaN).
fn reencodes(env: &Envelope) {
    let mut once = [0u8; MAX_FRAME_WIRE];
    let n = encode_frame(env, &mut once).expect("a decoded envelope re-encodes");
    let again = decode_frame(&once[..n - 1]).expect("a re-encoded envelope decodes");
    let mut twice = [0u8; MAX_FRAME_WIRE];
    let m = encode_frame(&again, &mut twice).expect("a decoded envelope re-encodes");
    assert_eq!(once[..n], twice[..m]);
}
