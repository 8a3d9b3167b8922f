//! The fuzz targets' bodies (`tests/fuzz_bodies`, also called by `protocol/fuzz`) as property
//! tests on stable: arbitrary bytes, and inputs shaped like what the parsers expect (command-like
//! lines, `Q,` lines of hex, streams of valid frames with random damage), which an uninformed
//! random generator would otherwise rarely reach. A fixed seed makes every run test the same
//! cases; failures shrink to a minimal input.

mod fuzz_bodies;

use khepera_protocol::frame::{
    encode_frame, encode_q_line, Body, Envelope, MapChunk, MapHeader, MissionChunk, MissionHeader,
    TransferEnd, WireMove, MAP_CHUNK_BYTES, MAX_FRAME_WIRE, MAX_Q_LINE, MISSION_CHUNK_MOVES,
};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn arb_end() -> impl Strategy<Value = TransferEnd> {
    (0..4u16, 0..4u16, any::<u32>()).prop_map(|(id, chunks, crc32)| TransferEnd {
        id,
        chunks,
        crc32,
    })
}

/// Bodies with small ids, counts and indices, so that a stream of them often forms (parts of)
/// a transfer the receiver accepts.
fn arb_body() -> impl Strategy<Value = Body> {
    let map_header = (0..4u16, 0..40u16, 0..40u16, any::<f32>(), any::<f32>(), any::<u16>())
        .prop_map(|(map_id, width, height, resolution_mm, robot_width_mm, start)| {
            Body::MapHeader(MapHeader {
                map_id,
                width,
                height,
                resolution_mm,
                robot_width_mm,
                start_x: start % 64,
                start_y: start / 1024,
                start_heading_rad: 0.5,
            })
        });
    let mission_header = (0..4u16, 0..70u32, 0..3u8, any::<i32>(), any::<i32>(), any::<f32>())
        .prop_map(|(mission_id, moves, target, max_speed, acc, x)| {
            Body::MissionHeader(MissionHeader {
                mission_id,
                moves,
                target,
                max_speed,
                acc,
                start_x_mm: x,
                start_y_mm: -x,
                start_heading_rad: 1.0,
            })
        });
    let map_chunk = (0..4u16, vec(any::<u8>(), 0..=MAP_CHUNK_BYTES)).prop_map(|(index, b)| {
        Body::MapChunk(MapChunk { index, bytes: heapless::Vec::from_slice(&b).unwrap() })
    });
    let mission_chunk =
        (0..4u16, vec(any::<(i32, i32)>(), 0..=MISSION_CHUNK_MOVES)).prop_map(|(index, m)| {
            let moves = m.into_iter().map(|(left, right)| WireMove { left, right }).collect();
            Body::MissionChunk(MissionChunk { index, moves })
        });
    prop_oneof![
        mission_header,
        mission_chunk,
        arb_end().prop_map(Body::MissionEnd),
        map_header,
        map_chunk,
        arb_end().prop_map(Body::MapEnd),
        Just(Body::Abort),
        any::<u16>()
            .prop_map(|map_id| Body::PlanDrive(khepera_protocol::frame::PlanDrive { map_id })),
    ]
}

/// XOR `damage` (position, mask) into `bytes`, positions taken modulo the length.
fn damage(bytes: &mut [u8], damage: &[(usize, u8)]) {
    if bytes.is_empty() {
        return;
    }
    for &(i, mask) in damage {
        let n = bytes.len();
        bytes[i % n] ^= mask;
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: RngSeed::Fixed(14),
        ..ProptestConfig::default()
    })]

    #[test]
    fn line_text_arbitrary_bytes(data in vec(any::<u8>(), 0..1500)) {
        fuzz_bodies::line_text(&data);
    }

    /// Lines of command letters, signs, digits and commas: most reach the field parsers.
    #[test]
    fn line_text_command_like(data in "([A-Za-z$](,-?[0-9a-fx]{0,12}){0,12}(\r|\n|\r\n)){0,30}") {
        fuzz_bodies::line_text(data.as_bytes());
    }

    #[test]
    fn frame_arbitrary_bytes(data in vec(any::<u8>(), 0..700)) {
        fuzz_bodies::frame(&data);
    }

    /// `Q,` lines of hex digits and `q,` replies of words and numbers.
    #[test]
    fn frame_q_like(
        hex in "Q(,[0-9a-fA-F]{0,440})?",
        reply in "q,(ok|done|crc|version|full|x)(,[0-9]{0,6}){0,2}",
    ) {
        fuzz_bodies::frame(hex.as_bytes());
        fuzz_bodies::frame(reply.as_bytes());
    }

    /// One valid frame, damaged, as a `Q` line and as COBS bytes.
    #[test]
    fn frame_damaged(body in arb_body(), seq in any::<u16>(), d in vec((any::<usize>(), 1..=255u8), 0..4)) {
        let env = Envelope::new(seq, body);
        let mut line = [0u8; MAX_Q_LINE + 1];
        let n = encode_q_line(&env, &mut line).unwrap();
        let mut line = line[..n - 1].to_vec();
        damage(&mut line[2..], &d);
        fuzz_bodies::frame(&line);
        let mut wire = [0u8; MAX_FRAME_WIRE];
        let n = encode_frame(&env, &mut wire).unwrap();
        let mut cobs = wire[..n - 1].to_vec();
        damage(&mut cobs, &d);
        fuzz_bodies::frame(&cobs);
    }

    /// A binary stream of valid frames, some damaged, some truncated: drives the receiver's
    /// transfer state machine through random orders.
    #[test]
    fn frame_stream(
        frames in vec((arb_body(), vec((any::<usize>(), 1..=255u8), 0..2), any::<u8>()), 1..12),
    ) {
        let mut stream = Vec::new();
        for (seq, (body, d, cut)) in frames.into_iter().enumerate() {
            let mut wire = [0u8; MAX_FRAME_WIRE];
            let n = encode_frame(&Envelope::new(seq as u16, body), &mut wire).unwrap();
            let mut f = wire[..n].to_vec();
            damage(&mut f, &d);
            if cut < 16 {
                f.truncate(usize::from(cut));
            }
            stream.extend_from_slice(&f);
        }
        fuzz_bodies::frame(&stream);
    }
}
