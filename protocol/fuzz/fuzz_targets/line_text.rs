//! Arbitrary bytes through the line reader into both text parsers; then a valid command after a
//! line end must always be recovered. The body is shared with the stable property tests
//! (`protocol/tests/fuzz_targets.rs`).
#![no_main]

// Each target calls one of the shared bodies.
#[allow(dead_code)]
#[path = "../../tests/fuzz_bodies/mod.rs"]
mod fuzz_bodies;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_bodies::line_text(data));
