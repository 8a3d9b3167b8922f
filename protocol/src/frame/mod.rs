//! Compact binary frames: a versioned, CRC-checked, COBS-delimited format (serde + postcard) that
//! carries a compiled mission or an occupancy map in small chunks, for robots that execute a
//! mission or run the planner on board. The normative description is `protocol/FORMAT.md`.
//!
//! Layers, outermost first:
//! - **link**: on a binary link a frame is its COBS bytes followed by one `0x00`
//!   ([`encode_frame`], [`FrameReader`]); on the ASCII command link it is one line
//!   `Q,<COBS bytes as lower-case hex>\n` ([`encode_q_line`], [`parse_q_line`]), answered by
//!   `q,<status>[,<seq>]\r\n` ([`QReply`]). A stock robot answers `$` to any `Q` line: the host
//!   falls back to plain text commands. `Q` alone is a probe, answered `q,version,<n>`;
//! - **frame**: `postcard(Envelope) ‖ CRC-16/CCITT-FALSE (little-endian)`, at most
//!   [`MAX_FRAME_RAW`] bytes;
//! - **envelope**: [`Envelope`] `{ version, seq, body }`; `version` is [`FORMAT_VERSION`] and is
//!   the first byte of every frame;
//! - **transfers**: a mission is `MissionHeader`, `MissionChunk`×n, `MissionEnd`; a map is
//!   `MapHeader`, `MapChunk`×n, `MapEnd`. The `End` frame carries the CRC-32 of the whole payload
//!   and commits it. [`MapFrames`] / [`MissionFrames`] produce the bodies, [`Receiver`]
//!   (or [`MapAssembler`] / [`MissionAssembler`]) reassembles them into caller buffers.
//!
//! Everything is bounded at compile time with postcard's `MaxSize`; nothing allocates. The
//! layers are library code: the frame is written by postcard's CRC flavour inside its COBS
//! flavour (`CrcModifier<Cobs<Slice>>`), and read back with the `cobs` crate (postcard's own COBS
//! implementation) and the `crc` crate, so that the CRC and the version are checked before
//! postcard sees a byte.
//!
//! ```
//! use khepera_protocol::frame::*;
//! let env = Envelope::new(7, Body::Abort);
//! let mut line = [0u8; MAX_Q_LINE + 1];
//! let n = encode_q_line(&env, &mut line).unwrap();
//! assert!(line.starts_with(b"Q,"));
//! assert_eq!(parse_q_line(&line[..n - 1]), Ok(QRequest::Frame(env)));
//! ```

//!
//! The modules, one concept each: [`messages`] (what a frame carries), [`status`] (errors and
//! the robot's verdicts), [`codec`] (a frame's bytes), [`q_line`] (frames on the ASCII link),
//! [`senders`] (a transfer's bodies, host side), [`assembler`] (a transfer reassembled, robot
//! side), [`crc`]. Everything is re-exported here.

pub mod assembler;
pub mod codec;
pub mod crc;
pub mod messages;
pub mod q_line;
pub mod senders;
pub mod status;

use postcard::experimental::max_size::MaxSize as _;

use crate::text::MAX_LINE;

pub use assembler::{
    Assembler, MapAssembler, MapTransfer, MissionAssembler, MissionTransfer, Receiver, Transfer,
};
pub use codec::{decode_frame, encode_frame, encode_frame_cobs, FrameReader};
pub use crc::{crc16_ccitt, crc32, Crc32};
pub use messages::{
    cell, packed_len, set_cell, Body, Envelope, MapChunk, MapHeader, MissionChunk, MissionHeader,
    PlanDrive, PlanRead, TransferEnd, WireMove,
};
pub use q_line::{
    encode_q_frame_reply, encode_q_line, encode_q_probe, encode_q_reply, parse_q_frame_reply,
    parse_q_line, parse_q_reply, QReply, QRequest,
};
pub use senders::{MapFrames, MissionFrames};
pub use status::{FrameError, FrameStatus};

/// Format version, the first byte of every frame. Bumped on any incompatible change.
pub const FORMAT_VERSION: u8 = 1;

/// Map bytes per [`MapChunk`]: a 640×640 map (51 200 bytes) is exactly 256 chunks.
pub const MAP_CHUNK_BYTES: usize = 200;

/// Moves per [`MissionChunk`].
pub const MISSION_CHUNK_MOVES: usize = 20;

/// Largest postcard encoding of an [`Envelope`].
pub const MAX_ENVELOPE: usize = Envelope::POSTCARD_MAX_SIZE;

/// Largest frame before COBS: envelope plus 2 CRC bytes.
pub const MAX_FRAME_RAW: usize = MAX_ENVELOPE + 2;

/// Largest COBS-encoded frame, delimiter excluded. A frame is shorter than 254 bytes, so no
/// COBS group is ever full and the encoding is exactly one byte longer than the frame.
pub const MAX_FRAME_COBS: usize = cobs::max_encoding_length(MAX_FRAME_RAW);

/// Largest frame on a binary link: COBS bytes plus the `0x00` delimiter.
pub const MAX_FRAME_WIRE: usize = MAX_FRAME_COBS + 1;

/// Longest `Q` line, terminator excluded: `Q,` + two hex digits per COBS byte.
pub const MAX_Q_LINE: usize = 2 + 2 * MAX_FRAME_COBS;

/// Longest `q` reply, terminator included (`q,malformed,65535\r\n`).
pub const MAX_Q_REPLY: usize = 24;

/// Longest frame reply, terminator included: `q,frame,` + two hex digits per COBS byte +
/// `\r\n` ([`encode_q_frame_reply`]).
pub const MAX_Q_FRAME_REPLY: usize = 8 + 2 * MAX_FRAME_COBS + 2;

const _: () = assert!(MAX_Q_LINE <= MAX_LINE, "a Q line must fit text::MAX_LINE");
const _: () = assert!(MAX_Q_FRAME_REPLY <= MAX_LINE, "a frame reply must fit text::MAX_LINE");
const _: () = assert!(MAX_FRAME_WIRE <= 256, "frames must fit 256-byte robot buffers");
const _: () = assert!(MAX_FRAME_RAW < 254, "a frame must fit one COBS run (n + 1 bytes)");
const _: () = assert!(MAX_FRAME_COBS == MAX_FRAME_RAW + 1);
