//! Fuzz-style tests for the line reader, run on stable in CI: arbitrary garbage followed by a
//! line end never panics, and a valid command after it is always recovered (resynchronisation).

use khepera_protocol::line::{LineError, LineEvent, LineReader};
use khepera_protocol::text::{encode_command, parse_command, Command, MAX_COMMAND_LEN};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const N: usize = 64;

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: RngSeed::Fixed(1),
        ..ProptestConfig::default()
    })]

    /// Any bytes, then a line end, then a valid command: the command comes out intact, and at
    /// most one error is reported per bad line.
    #[test]
    fn resync_after_garbage(
        garbage in proptest::collection::vec(any::<u8>(), 0..300),
        end in prop_oneof![Just(&b"\n"[..]), Just(&b"\r"[..]), Just(&b"\r\n"[..])],
        left in any::<i32>(),
        right in any::<i32>(),
    ) {
        let cmd = Command::MoveTo { left, right };
        let mut buf = [0u8; MAX_COMMAND_LEN];
        let n = encode_command(&cmd, &mut buf).unwrap();
        let mut stream = garbage.clone();
        stream.extend_from_slice(end);
        stream.extend_from_slice(&buf[..n]);

        let mut r = LineReader::<N>::new();
        let mut lines: Vec<Vec<u8>> = Vec::new();
        let mut errors = 0usize;
        for &b in &stream {
            match r.push(b) {
                Some(LineEvent::Line(l)) => {
                    prop_assert!(!l.is_empty() && l.len() <= N);
                    prop_assert!(l.iter().all(|&b| (0x20..=0x7e).contains(&b)));
                    lines.push(l.to_vec());
                }
                Some(LineEvent::Error(_)) => errors += 1,
                None => {}
            }
        }
        let line_ends = garbage.iter().filter(|&&b| b == b'\n' || b == b'\r').count() + 2;
        prop_assert!(errors <= line_ends);
        prop_assert_eq!(parse_command(lines.last().unwrap()), Ok(cmd));
    }

    /// Arbitrary byte vectors: never panics, every event is well formed.
    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..1000)) {
        let mut r = LineReader::<N>::new();
        for &b in &bytes {
            if let Some(LineEvent::Line(l)) = r.push(b) {
                prop_assert!(!l.is_empty() && l.len() <= N);
                let _ = parse_command(l);
            }
        }
    }
}

#[test]
fn overlong_then_valid() {
    let mut r = LineReader::<8>::new();
    let mut events = Vec::new();
    for &b in b"R,123456789012345\nR\n".iter() {
        if let Some(e) = r.push(b) {
            events.push(match e {
                LineEvent::Line(l) => Ok(l.to_vec()),
                LineEvent::Error(e) => Err(e),
            });
        }
    }
    assert_eq!(events, [Err(LineError::Overlong), Ok(b"R".to_vec())]);
}
