//! Arbitrary bytes through the line reader into both text parsers; then a valid command after a
//! line end must always be recovered.
#![no_main]

use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::{parse_command, parse_reply, Command, MAX_LINE};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut r = LineReader::<MAX_LINE>::new();
    for &b in data {
        if let Some(LineEvent::Line(l)) = r.push(b) {
            assert!(!l.is_empty() && l.len() <= MAX_LINE);
            let _ = parse_command(l);
            let _ = parse_reply(l);
        }
    }
    let mut last = None;
    for &b in b"\nR\n" {
        if let Some(LineEvent::Line(l)) = r.push(b) {
            last = Some(parse_command(l));
        }
    }
    assert_eq!(last, Some(Ok(Command::ReadPosition)));
});
