//! khepera-protocol: the Khepera III serial command set, `no_std`, no allocator.
//!
//! - [`text`]: typed requests and replies of the ASCII command table, encode / parse;
//! - [`line`](mod@line): incremental, bounded line splitter for both directions;
//! - [`motion`]: plan → wheel-position commands compiler and drive-train helpers;
//! - [`frame`]: compact, CRC-checked binary frames for missions and maps (`Q` lines),
//!   specified in `protocol/FORMAT.md`.
//!
//! Memory is the caller's: encoders write into caller buffers, readers own fixed arrays whose
//! sizes are named constants ([`text::MAX_LINE`], [`frame::MAX_FRAME_WIRE`], ...), and a full
//! buffer is an error value, never a panic or a silent truncation.
//!
//! What proves it (`cargo test -p khepera-protocol`): `tests/text_roundtrip.rs` (encode → line
//! split → parse for every command and reply), `tests/line_fuzz.rs` (arbitrary bytes: no panic,
//! resynchronisation), `tests/motion.rs` (conventions, merging, overflow, rounding does not
//! accumulate), `tests/frame.rs` (sizes, loopback, 640×640 map and mission transfers, every
//! single-bit error rejected), `tests/wire_bytes.rs` (the exact bytes of seven frames),
//! `tests/no_alloc.rs` (counting allocator sees zero allocations);
//! `tests/fuzz_targets.rs` (the fuzz targets' bodies as property tests); `protocol/canary`
//! links the real code paths without std or alloc; `protocol/fuzz` holds the libFuzzer targets
//! (nightly) over the same bodies.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod frame;
pub mod line;
pub mod motion;
pub mod text;
