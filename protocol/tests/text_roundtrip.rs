//! Property tests: every command and reply survives encode → line split → parse unchanged, and
//! the parser never panics on arbitrary lines.

use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::{
    encode_command, encode_reply, parse_command, parse_reply, Command, Echo, Reply, IR_SENSORS,
    MAX_COMMAND_LEN, MAX_LINE, MAX_REPLY_LEN,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn arb_command() -> impl Strategy<Value = Command> {
    prop_oneof![
        any::<u8>().prop_map(Command::Braitenberg),
        Just(Command::Version),
        (any::<u8>(), any::<i16>()).prop_map(|(index, value)| Command::Configure { index, value }),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Command::SetSpeed { left, right }),
        Just(Command::ReadSpeed),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Command::MoveTo { left, right }),
        any::<u8>().prop_map(Command::Ultrasound),
        (any::<u8>(), any::<i16>(), any::<i16>(), any::<i16>())
            .prop_map(|(loop_, kp, ki, kd)| Command::Pid { loop_, kp, ki, kd }),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Command::SetPosition { left, right }),
        (any::<i32>(), any::<i32>())
            .prop_map(|(max_speed, acc)| Command::SpeedProfile { max_speed, acc }),
        (any::<u8>(), any::<u8>()).prop_map(|(led, state)| Command::Led { led, state }),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Command::OpenLoop { left, right }),
        Just(Command::ResetMotors),
        Just(Command::Proximity),
        Just(Command::Ambient),
        (any::<i32>(), any::<i32>())
            .prop_map(|(left, right)| Command::MoveToDirect { left, right }),
        Just(Command::ReadPosition),
        any::<u8>().prop_map(Command::Battery),
        Just(Command::ResetTimestamp),
    ]
}

fn arb_echo() -> impl Strategy<Value = Echo> {
    (any::<u16>(), any::<u16>(), any::<u32>()).prop_map(|(distance, amplitude, timestamp)| Echo {
        distance,
        amplitude,
        timestamp,
    })
}

fn arb_reply() -> impl Strategy<Value = Reply> {
    prop_oneof![
        Just(Reply::Braitenberg),
        (any::<u16>(), any::<u16>())
            .prop_map(|(version, revision)| Reply::Version { version, revision }),
        Just(Reply::Configure),
        Just(Reply::SetSpeed),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Reply::Speed { left, right }),
        Just(Reply::MoveTo),
        (any::<u16>(), [arb_echo(), arb_echo(), arb_echo(), arb_echo(), arb_echo()], any::<u16>())
            .prop_map(|(echoes, echo, noise)| Reply::Ultrasound { echoes, echo, noise }),
        Just(Reply::Pid),
        Just(Reply::SetPosition),
        Just(Reply::SpeedProfile),
        Just(Reply::Led),
        Just(Reply::OpenLoop),
        Just(Reply::ResetMotors),
        (any::<[u16; IR_SENSORS]>(), any::<u32>())
            .prop_map(|(values, timestamp)| Reply::Proximity { values, timestamp }),
        (any::<[u16; IR_SENSORS]>(), any::<u32>())
            .prop_map(|(values, timestamp)| Reply::Ambient { values, timestamp }),
        Just(Reply::MoveToDirect),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Reply::Position { left, right }),
        (any::<i32>(), any::<Option<i32>>()).prop_map(|(value, aux)| Reply::Battery { value, aux }),
        Just(Reply::ResetTimestamp),
        Just(Reply::Unknown),
    ]
}

/// Split a byte stream into lines with a `MAX_LINE` reader; errors are returned as `Err`.
fn split(bytes: &[u8]) -> Vec<Result<Vec<u8>, ()>> {
    let mut r = LineReader::<MAX_LINE>::new();
    let mut out = Vec::new();
    for &b in bytes {
        match r.push(b) {
            Some(LineEvent::Line(l)) => out.push(Ok(l.to_vec())),
            Some(LineEvent::Error(_)) => out.push(Err(())),
            None => {}
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(1), ..ProptestConfig::default() })]

    #[test]
    fn command_round_trip(cmds in proptest::collection::vec(arb_command(), 1..20)) {
        let mut stream = Vec::new();
        for c in &cmds {
            let mut buf = [0u8; MAX_COMMAND_LEN];
            let n = encode_command(c, &mut buf).unwrap();
            prop_assert_eq!(n, c.wire_len());
            prop_assert_eq!(buf[n - 1], b'\n');
            prop_assert!(buf[0].is_ascii_uppercase());
            stream.extend_from_slice(&buf[..n]);
        }
        let lines = split(&stream);
        prop_assert_eq!(lines.len(), cmds.len());
        for (line, c) in lines.iter().zip(&cmds) {
            prop_assert_eq!(parse_command(line.as_ref().unwrap()), Ok(*c));
        }
    }

    #[test]
    fn reply_round_trip(replies in proptest::collection::vec(arb_reply(), 1..20)) {
        let mut stream = Vec::new();
        for r in &replies {
            let mut buf = [0u8; MAX_REPLY_LEN];
            let n = encode_reply(r, &mut buf).unwrap();
            prop_assert_eq!(n, r.wire_len());
            prop_assert_eq!(&buf[n - 2..n], b"\r\n");
            stream.extend_from_slice(&buf[..n]);
        }
        let lines = split(&stream);
        prop_assert_eq!(lines.len(), replies.len());
        for (line, r) in lines.iter().zip(&replies) {
            prop_assert_eq!(parse_reply(line.as_ref().unwrap()), Ok(*r));
        }
    }

    #[test]
    fn too_small_buffer_never_panics(c in arb_command(), r in arb_reply(), len in 0usize..140) {
        let mut buf = vec![0u8; len];
        let n = c.wire_len();
        prop_assert_eq!(encode_command(&c, &mut buf).is_ok(), len >= n);
        let n = r.wire_len();
        prop_assert_eq!(encode_reply(&r, &mut buf).is_ok(), len >= n);
    }

    /// Arbitrary bytes: the parsers never panic.
    #[test]
    fn parsers_total(line in proptest::collection::vec(any::<u8>(), 0..200)) {
        let _ = parse_command(&line);
        let _ = parse_reply(&line);
    }

    /// Lines built from the protocol's own alphabet reach deeper into the parsers.
    #[test]
    fn parsers_total_protocol_alphabet(line in "[A-Za-z$][,dl0-9+-]{0,60}") {
        let _ = parse_command(line.as_bytes());
        let _ = parse_reply(line.as_bytes());
    }
}
