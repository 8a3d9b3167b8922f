//! Arbitrary `Q` lines, `q` replies, COBS bytes and binary streams into the robot-side receiver:
//! never panics, and anything that decodes re-encodes within the documented bounds. The body is
//! shared with the stable property tests (`protocol/tests/fuzz_targets.rs`).
#![no_main]

// Each target calls one of the shared bodies.
#[allow(dead_code)]
#[path = "../../tests/fuzz_bodies/mod.rs"]
mod fuzz_bodies;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_bodies::frame(data));
