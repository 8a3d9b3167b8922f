//! Arbitrary `Q` lines and binary frames into the robot-side receiver: never panics, and
//! anything that decodes re-encodes within the documented bounds.
#![no_main]

use khepera_protocol::frame::{
    decode_frame, encode_frame, parse_q_reply, FrameReader, Receiver, WireMove, MAX_FRAME_WIRE,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut bits = [0u8; 512];
    let mut moves = [WireMove::default(); 64];
    let mut rx = Receiver::new(&mut bits, &mut moves);
    // As a Q line (the fuzzer finds the "Q," prefix quickly) and as a reply.
    let _ = rx.handle_line(data);
    let _ = parse_q_reply(data);
    // As COBS bytes, and as a binary stream.
    if let Ok(env) = decode_frame(data) {
        let mut buf = [0u8; MAX_FRAME_WIRE];
        assert!(encode_frame(&env, &mut buf).is_ok());
        let _ = rx.accept(&env);
    }
    let mut fr = FrameReader::new();
    for &b in data {
        if let Some(Ok(env)) = fr.push(b) {
            let _ = rx.accept(&env);
        }
    }
});
