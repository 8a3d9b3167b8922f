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

pub mod crc;

use crate::motion::{DriveConfig, Move, Pose, TargetCommand};
use crate::text::{self, MAX_LINE};
use core::fmt;
use heapless::Vec;
use postcard::experimental::max_size::MaxSize;
use postcard::ser_flavors::{crc::CrcModifier, Cobs, Slice};
use serde::{Deserialize, Serialize};

pub use crc::{crc16_ccitt, crc32, Crc32};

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

// ---------------------------------------------------------------------------------------------
// Message types

/// One frame's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct Envelope {
    /// [`FORMAT_VERSION`].
    pub version: u8,
    /// Sender's sequence number, echoed in the reply (wraps).
    pub seq: u16,
    /// The message.
    pub body: Body,
}

impl Envelope {
    /// An envelope of the current version.
    pub const fn new(seq: u16, body: Body) -> Self {
        Envelope { version: FORMAT_VERSION, seq, body }
    }
}

/// The messages. The postcard variant index (0..=8, in this order) is the wire tag.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub enum Body {
    /// 0: starts a mission transfer (discards any previous one).
    MissionHeader(MissionHeader),
    /// 1: `MISSION_CHUNK_MOVES` moves (fewer in the last chunk).
    MissionChunk(MissionChunk),
    /// 2: commits the mission.
    MissionEnd(TransferEnd),
    /// 3: starts a map transfer (discards any previous one).
    MapHeader(MapHeader),
    /// 4: `MAP_CHUNK_BYTES` bytes of the bit-packed grid (fewer in the last chunk).
    MapChunk(MapChunk),
    /// 5: commits the map.
    MapEnd(TransferEnd),
    /// 6: abandons any transfer in progress.
    Abort,
    /// 7: asks a robot that planned a map on board for frame `index` of that plan, sent back
    /// as a mission transfer (header, chunks, end: [`PlanRead`]); answered by a frame reply
    /// ([`encode_q_frame_reply`]), or a status when there is no such frame.
    PlanRead(PlanRead),
    /// 8: drive the plan the robot made of map `map_id` ([`PlanDrive`]): a robot plans a
    /// committed map and holds the plan, so that the host can read it back and check it
    /// before anything moves.
    PlanDrive(PlanDrive),
}

/// Start driving the on-board plan of map `map_id` (the id of its [`MapHeader`]), with the
/// `J` profile its read-back header names. Answered `ok`; `order` without such a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub struct PlanDrive {
    /// The planned map's id.
    pub map_id: u16,
}

/// Read-back of the robot's on-board plan: frame `index` of the mission transfer that would
/// carry it (0 the [`MissionHeader`], 1..=n the chunks, n + 1 the [`TransferEnd`] with the
/// CRC-32 of every move), so the host holds the very moves the robot drives, CRC-checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub struct PlanRead {
    /// Frame of the read-back transfer.
    pub index: u16,
}

/// Start of a mission: how many moves follow and how to drive them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct MissionHeader {
    /// Sender-chosen id, repeated in [`TransferEnd::id`].
    pub mission_id: u16,
    /// Number of moves.
    pub moves: u32,
    /// 0: `F` with the `J` profile below, 1: `P`.
    pub target: u8,
    /// `J` maximum speed (speed units).
    pub max_speed: i32,
    /// `J` acceleration (firmware units).
    pub acc: i32,
    /// Start pose, x mm (image frame), at counters (0, 0).
    pub start_x_mm: f32,
    /// Start pose, y mm.
    pub start_y_mm: f32,
    /// Start heading, rad.
    pub start_heading_rad: f32,
}

/// One move: absolute wheel targets (counts), as in [`crate::motion::Move`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub struct WireMove {
    /// Left target.
    pub left: i32,
    /// Right target.
    pub right: i32,
}

impl WireMove {
    /// The 8 bytes the transfer CRC-32 covers: left then right, i32 little-endian.
    pub fn crc_bytes(&self) -> [u8; 8] {
        let mut b = [0u8; 8];
        b[..4].copy_from_slice(&self.left.to_le_bytes());
        b[4..].copy_from_slice(&self.right.to_le_bytes());
        b
    }
}

/// A run of consecutive moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct MissionChunk {
    /// Chunk number, from 0.
    pub index: u16,
    /// The moves.
    pub moves: Vec<WireMove, MISSION_CHUNK_MOVES>,
}

/// Start of a map: a bit-packed occupancy grid.
///
/// Cell `(x, y)` is bit `i = y * width + x` of the grid: byte `i / 8`, bit `i % 8` (LSB first);
/// 1 = occupied. The grid is `packed_len(width, height)` bytes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct MapHeader {
    /// Sender-chosen id, repeated in [`TransferEnd::id`].
    pub map_id: u16,
    /// Cells per row.
    pub width: u16,
    /// Rows.
    pub height: u16,
    /// Cell size, mm.
    pub resolution_mm: f32,
    /// Robot width (coverage swath), mm.
    pub robot_width_mm: f32,
    /// Start cell, column.
    pub start_x: u16,
    /// Start cell, row.
    pub start_y: u16,
    /// Start heading, rad (image frame).
    pub start_heading_rad: f32,
}

impl MapHeader {
    /// Bytes of the packed grid.
    pub const fn packed_len(&self) -> usize {
        packed_len(self.width, self.height)
    }
}

/// A run of grid bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct MapChunk {
    /// Chunk number, from 0; covers bytes `index * MAP_CHUNK_BYTES ..`.
    pub index: u16,
    /// The bytes.
    pub bytes: Vec<u8, MAP_CHUNK_BYTES>,
}

/// Commit of a transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub struct TransferEnd {
    /// The header's `mission_id` / `map_id`.
    pub id: u16,
    /// Number of chunks sent.
    pub chunks: u16,
    /// CRC-32/ISO-HDLC of the whole payload: the grid bytes, or every move's
    /// [`WireMove::crc_bytes`] in order.
    pub crc32: u32,
}

/// Bytes of a bit-packed `width`×`height` grid.
pub const fn packed_len(width: u16, height: u16) -> usize {
    (width as usize * height as usize).div_ceil(8)
}

/// Cell `(x, y)` of a packed grid (`false` outside the grid or the buffer).
pub fn cell(bits: &[u8], width: u16, x: u16, y: u16) -> bool {
    if x >= width {
        return false;
    }
    let i = usize::from(y) * usize::from(width) + usize::from(x);
    bits.get(i / 8).is_some_and(|b| b & (1 << (i % 8)) != 0)
}

/// Set cell `(x, y)` of a packed grid; returns `false` (and changes nothing) if outside.
pub fn set_cell(bits: &mut [u8], width: u16, x: u16, y: u16, occupied: bool) -> bool {
    if x >= width {
        return false;
    }
    let i = usize::from(y) * usize::from(width) + usize::from(x);
    match bits.get_mut(i / 8) {
        Some(b) => {
            if occupied {
                *b |= 1 << (i % 8);
            } else {
                *b &= !(1 << (i % 8));
            }
            true
        }
        None => false,
    }
}

// ---------------------------------------------------------------------------------------------
// Errors and statuses

/// Encoding or decoding a frame failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The output buffer is too small.
    BufferTooSmall,
    /// A frame is longer than [`MAX_FRAME_COBS`].
    TooLong,
    /// The `Q` line payload is not an even number of hex digits.
    Hex,
    /// Invalid COBS.
    Cobs,
    /// CRC-16 mismatch.
    Crc,
    /// The frame's version byte is not [`FORMAT_VERSION`].
    Version(u8),
    /// CRC fine but the content does not decode (bad tag, overlong chunk, trailing bytes...).
    Malformed,
    /// Not a `Q`/`q` line, or a `q` reply that does not parse.
    NotQLine,
    /// A map/mission header or body is inconsistent (e.g. grid length ≠ width×height).
    Inconsistent,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::BufferTooSmall => f.write_str("output buffer too small"),
            FrameError::TooLong => f.write_str("frame too long"),
            FrameError::Hex => f.write_str("bad hex in Q line"),
            FrameError::Cobs => f.write_str("bad COBS encoding"),
            FrameError::Crc => f.write_str("frame CRC mismatch"),
            FrameError::Version(v) => write!(f, "unsupported frame version {v}"),
            FrameError::Malformed => f.write_str("malformed frame content"),
            FrameError::NotQLine => f.write_str("not a Q frame line"),
            FrameError::Inconsistent => f.write_str("inconsistent map or mission"),
        }
    }
}

impl FrameError {
    /// The status a robot reports for this error.
    pub const fn status(&self) -> FrameStatus {
        match self {
            FrameError::BufferTooSmall | FrameError::TooLong => FrameStatus::TooLong,
            FrameError::Hex | FrameError::NotQLine => FrameStatus::Hex,
            FrameError::Cobs => FrameStatus::Cobs,
            FrameError::Crc => FrameStatus::Crc,
            FrameError::Version(_) => FrameStatus::BadVersion,
            FrameError::Malformed | FrameError::Inconsistent => FrameStatus::Malformed,
        }
    }
}

/// A robot's verdict on one frame, the word in its `q,<status>[,<seq>]` reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameStatus {
    /// `ok`: frame accepted (also a repeated chunk already received).
    Ok,
    /// `done`: an `End` frame committed a complete transfer whose CRC-32 matches.
    Done,
    /// `toolong`: the frame does not fit the robot's frame buffer.
    TooLong,
    /// `hex`: the `Q` line payload is not hex.
    Hex,
    /// `cobs`: invalid COBS.
    Cobs,
    /// `crc`: CRC-16 mismatch (resend the frame).
    Crc,
    /// `badver`: unsupported format version.
    BadVersion,
    /// `malformed`: CRC fine, content does not decode.
    Malformed,
    /// `order`: a chunk or end without a header, or a chunk index gap (resend from the header).
    Order,
    /// `full`: the map or mission does not fit the robot's buffers.
    Full,
    /// `mismatch`: the `End` frame's id, chunk count or CRC-32 does not match what arrived.
    Mismatch,
}

impl FrameStatus {
    /// All statuses, for parsing.
    pub const ALL: [FrameStatus; 11] = [
        FrameStatus::Ok,
        FrameStatus::Done,
        FrameStatus::TooLong,
        FrameStatus::Hex,
        FrameStatus::Cobs,
        FrameStatus::Crc,
        FrameStatus::BadVersion,
        FrameStatus::Malformed,
        FrameStatus::Order,
        FrameStatus::Full,
        FrameStatus::Mismatch,
    ];

    /// The word on the wire.
    pub const fn as_str(&self) -> &'static str {
        match self {
            FrameStatus::Ok => "ok",
            FrameStatus::Done => "done",
            FrameStatus::TooLong => "toolong",
            FrameStatus::Hex => "hex",
            FrameStatus::Cobs => "cobs",
            FrameStatus::Crc => "crc",
            FrameStatus::BadVersion => "badver",
            FrameStatus::Malformed => "malformed",
            FrameStatus::Order => "order",
            FrameStatus::Full => "full",
            FrameStatus::Mismatch => "mismatch",
        }
    }

    /// `ok` or `done`.
    pub const fn is_success(&self) -> bool {
        matches!(self, FrameStatus::Ok | FrameStatus::Done)
    }
}

impl fmt::Display for FrameStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

// ---------------------------------------------------------------------------------------------
// Frame encode / decode

/// Encode `env` for a binary link: COBS bytes then `0x00`; returns the length
/// (≤ [`MAX_FRAME_WIRE`]). postcard serializes the envelope through its CRC flavour (CRC-16
/// appended little-endian) into its COBS flavour (which ends the frame with the `0x00`).
pub fn encode_frame(env: &Envelope, out: &mut [u8]) -> Result<usize, FrameError> {
    let cobs = Cobs::try_new(Slice::new(out)).map_err(|_| FrameError::BufferTooSmall)?;
    let flavor = CrcModifier::new(cobs, crc::CRC16.digest());
    postcard::serialize_with_flavor(env, flavor)
        .map(|wire| wire.len())
        .map_err(|_| FrameError::BufferTooSmall)
}

/// Encode `env` as COBS bytes into `out`, **without** the delimiter; returns the length
/// (≤ [`MAX_FRAME_COBS`]).
pub fn encode_frame_cobs(env: &Envelope, out: &mut [u8]) -> Result<usize, FrameError> {
    let mut wire = [0u8; MAX_FRAME_WIRE];
    let n = encode_frame(env, &mut wire)? - 1;
    out.get_mut(..n).ok_or(FrameError::BufferTooSmall)?.copy_from_slice(&wire[..n]);
    Ok(n)
}

/// Decode one frame from its COBS bytes (delimiter excluded): COBS, CRC-16, version, postcard.
pub fn decode_frame(cobs_bytes: &[u8]) -> Result<Envelope, FrameError> {
    if cobs_bytes.len() > MAX_FRAME_COBS {
        return Err(FrameError::TooLong);
    }
    // `cobs::decode` ends at the first `0x00` and ignores what follows; a frame has none (a `Q`
    // line's hex can carry one).
    if cobs_bytes.contains(&0) {
        return Err(FrameError::Cobs);
    }
    let mut raw = [0u8; MAX_FRAME_RAW];
    let n = cobs::decode(cobs_bytes, &mut raw).map_err(|e| match e {
        cobs::DecodeError::TargetBufTooSmall => FrameError::TooLong,
        cobs::DecodeError::EmptyFrame | cobs::DecodeError::InvalidFrame { .. } => FrameError::Cobs,
    })?;
    if n < 3 {
        return Err(FrameError::Cobs);
    }
    let (body, crc) = raw[..n].split_at(n - 2);
    if crc16_ccitt(body).to_le_bytes() != [crc[0], crc[1]] {
        return Err(FrameError::Crc);
    }
    if body[0] != FORMAT_VERSION {
        return Err(FrameError::Version(body[0]));
    }
    match postcard::take_from_bytes::<Envelope>(body) {
        Ok((env, [])) => Ok(env),
        _ => Err(FrameError::Malformed),
    }
}

/// Splits a binary byte stream at `0x00` delimiters and decodes the frames. Like
/// [`crate::line::LineReader`], it reports an overlong frame once and resynchronises at the
/// next delimiter; empty frames (repeated `0x00`) are ignored.
///
/// Not postcard's `CobsAccumulator`: that one hands the bytes to postcard before any CRC is
/// checked (ours must reject a corrupted frame as `crc`, and a wrong version as `badver`, first)
/// and, after an overlong frame, starts the next one in its middle instead of at a delimiter.
#[derive(Clone, Debug)]
pub struct FrameReader {
    buf: [u8; MAX_FRAME_COBS],
    len: usize,
    discarding: bool,
}

impl Default for FrameReader {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameReader {
    /// An empty reader.
    pub const fn new() -> Self {
        FrameReader { buf: [0; MAX_FRAME_COBS], len: 0, discarding: false }
    }

    /// Feed one byte; returns a decoded frame or an error when a frame ends (or overflows).
    pub fn push(&mut self, byte: u8) -> Option<Result<Envelope, FrameError>> {
        if byte == 0 {
            let n = self.len;
            let was_discarding = self.discarding;
            self.len = 0;
            self.discarding = false;
            if was_discarding || n == 0 {
                return None;
            }
            return Some(decode_frame(&self.buf[..n]));
        }
        if self.discarding {
            return None;
        }
        if self.len >= MAX_FRAME_COBS {
            self.len = 0;
            self.discarding = true;
            return Some(Err(FrameError::TooLong));
        }
        self.buf[self.len] = byte;
        self.len += 1;
        None
    }
}

// ---------------------------------------------------------------------------------------------
// The Q line on the ASCII link

const HEX: &[u8; 16] = b"0123456789abcdef";

fn unhex(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

/// A `Q` request line.
// No allocator to box into: the ~230-byte frame is returned by value on purpose.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum QRequest {
    /// `Q` alone: "do you speak frames?", answered [`QReply::Version`].
    Probe,
    /// `Q,<hex>`: a frame.
    Frame(Envelope),
}

/// Write `Q\n`; returns 2.
pub fn encode_q_probe(buf: &mut [u8]) -> Result<usize, FrameError> {
    buf.get_mut(..2).ok_or(FrameError::BufferTooSmall)?.copy_from_slice(b"Q\n");
    Ok(2)
}

/// Write `Q,<COBS bytes in lower-case hex>\n`; returns the length (≤ [`MAX_Q_LINE`] + 1).
pub fn encode_q_line(env: &Envelope, buf: &mut [u8]) -> Result<usize, FrameError> {
    let mut c = [0u8; MAX_FRAME_COBS];
    let n = encode_frame_cobs(env, &mut c)?;
    let total = 2 + 2 * n + 1;
    let out = buf.get_mut(..total).ok_or(FrameError::BufferTooSmall)?;
    out[0] = b'Q';
    out[1] = b',';
    for (i, &b) in c[..n].iter().enumerate() {
        out[2 + 2 * i] = HEX[usize::from(b >> 4)];
        out[3 + 2 * i] = HEX[usize::from(b & 15)];
    }
    out[total - 1] = b'\n';
    Ok(total)
}

/// Parse a `Q` line (terminator excluded): `Q` (probe) or `Q,<hex>` (frame). Hex digits may be
/// either case.
pub fn parse_q_line(line: &[u8]) -> Result<QRequest, FrameError> {
    let hex = match line {
        [b'Q'] => return Ok(QRequest::Probe),
        [b'Q', b',', hex @ ..] => hex,
        _ => return Err(FrameError::NotQLine),
    };
    decode_hex_frame(hex).map(QRequest::Frame)
}

/// A frame from its COBS bytes in hex (either case).
fn decode_hex_frame(hex: &[u8]) -> Result<Envelope, FrameError> {
    if !hex.len().is_multiple_of(2) {
        return Err(FrameError::Hex);
    }
    if hex.len() > 2 * MAX_FRAME_COBS {
        return Err(FrameError::TooLong);
    }
    let mut c = [0u8; MAX_FRAME_COBS];
    for (dst, pair) in c.iter_mut().zip(hex.chunks_exact(2)) {
        let hi = unhex(pair[0]).ok_or(FrameError::Hex)?;
        let lo = unhex(pair[1]).ok_or(FrameError::Hex)?;
        *dst = hi << 4 | lo;
    }
    decode_frame(&c[..hex.len() / 2])
}

/// Write the robot's frame reply `q,frame,<COBS bytes in lower-case hex>\r\n` (the answer to
/// a [`Body::PlanRead`]); returns the length (≤ [`MAX_Q_FRAME_REPLY`]).
pub fn encode_q_frame_reply(env: &Envelope, buf: &mut [u8]) -> Result<usize, FrameError> {
    let mut c = [0u8; MAX_FRAME_COBS];
    let n = encode_frame_cobs(env, &mut c)?;
    let total = 8 + 2 * n + 2;
    let out = buf.get_mut(..total).ok_or(FrameError::BufferTooSmall)?;
    out[..8].copy_from_slice(b"q,frame,");
    for (i, &b) in c[..n].iter().enumerate() {
        out[8 + 2 * i] = HEX[usize::from(b >> 4)];
        out[9 + 2 * i] = HEX[usize::from(b & 15)];
    }
    out[total - 2..].copy_from_slice(b"\r\n");
    Ok(total)
}

/// Parse a frame reply line (terminator excluded): the frame it carries, CRC and version
/// checked. [`FrameError::NotQLine`] when the line is not a frame reply (e.g. a status).
pub fn parse_q_frame_reply(line: &[u8]) -> Result<Envelope, FrameError> {
    match line.strip_prefix(b"q,frame,") {
        Some(hex) => decode_hex_frame(hex),
        None => Err(FrameError::NotQLine),
    }
}

/// A robot's answer to a `Q` line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QReply {
    /// `q,version,<n>`: answer to the probe.
    Version(u8),
    /// `q,<status>[,<seq>]`: verdict on a frame; `seq` is the frame's, absent when the frame
    /// could not be decoded (`hex`, `cobs`, `crc`, `badver`, `malformed`, `toolong`).
    Status {
        /// Verdict.
        status: FrameStatus,
        /// Echoed sequence number.
        seq: Option<u16>,
    },
}

impl QReply {
    /// The reply to an undecodable frame.
    pub const fn from_error(e: FrameError) -> Self {
        QReply::Status { status: e.status(), seq: None }
    }
}

/// Write a `q` reply (`q,ok,12\r\n`); returns the length (≤ [`MAX_Q_REPLY`]).
pub fn encode_q_reply(r: &QReply, buf: &mut [u8]) -> Result<usize, FrameError> {
    let mut w = Cursor { buf, pos: 0 };
    w.put(b"q,")?;
    match r {
        QReply::Version(v) => {
            w.put(b"version,")?;
            w.num(u32::from(*v))?;
        }
        QReply::Status { status, seq } => {
            w.put(status.as_str().as_bytes())?;
            if let Some(s) = seq {
                w.put(b",")?;
                w.num(u32::from(*s))?;
            }
        }
    }
    w.put(b"\r\n")?;
    Ok(w.pos)
}

/// Parse a `q` reply line (terminator excluded).
pub fn parse_q_reply(line: &[u8]) -> Result<QReply, FrameError> {
    let mut f = line.split(|&b| b == b',');
    if f.next() != Some(b"q") {
        return Err(FrameError::NotQLine);
    }
    let word = f.next().ok_or(FrameError::NotQLine)?;
    let num = |field: &[u8]| -> Result<i64, FrameError> {
        // Plain decimal only: no prefix, no sign.
        if !field.first().is_some_and(u8::is_ascii_digit) {
            return Err(FrameError::NotQLine);
        }
        text::parse_field(field).map_err(|_| FrameError::NotQLine)
    };
    let r = if word == b"version" {
        let v = num(f.next().ok_or(FrameError::NotQLine)?)?;
        QReply::Version(u8::try_from(v).map_err(|_| FrameError::NotQLine)?)
    } else {
        let status = FrameStatus::ALL
            .into_iter()
            .find(|s| s.as_str().as_bytes() == word)
            .ok_or(FrameError::NotQLine)?;
        let seq = match f.next() {
            None => None,
            Some(s) => Some(u16::try_from(num(s)?).map_err(|_| FrameError::NotQLine)?),
        };
        QReply::Status { status, seq }
    };
    if f.next().is_some() {
        return Err(FrameError::NotQLine);
    }
    Ok(r)
}

struct Cursor<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Cursor<'_> {
    fn put(&mut self, b: &[u8]) -> Result<(), FrameError> {
        let end = self.pos + b.len();
        self.buf.get_mut(self.pos..end).ok_or(FrameError::BufferTooSmall)?.copy_from_slice(b);
        self.pos = end;
        Ok(())
    }

    fn num(&mut self, v: u32) -> Result<(), FrameError> {
        let mut tmp = [0u8; 10];
        let mut i = tmp.len();
        let mut m = v;
        loop {
            i -= 1;
            tmp[i] = b'0' + (m % 10) as u8;
            m /= 10;
            if m == 0 {
                break;
            }
        }
        self.put(&tmp[i..])
    }
}

// ---------------------------------------------------------------------------------------------
// Senders

/// The bodies of a map transfer: header, chunks, end. Number them with [`Envelope::new`].
#[derive(Clone, Debug)]
pub struct MapFrames<'a> {
    header: MapHeader,
    bits: &'a [u8],
    next: usize,
    crc: u32,
}

impl<'a> MapFrames<'a> {
    /// A map transfer of the packed grid `bits` (`header.packed_len()` bytes, at most
    /// `u16::MAX` chunks).
    pub fn new(header: MapHeader, bits: &'a [u8]) -> Result<Self, FrameError> {
        if bits.len() != header.packed_len()
            || Self::chunk_count(bits.len()) > usize::from(u16::MAX)
        {
            return Err(FrameError::Inconsistent);
        }
        Ok(MapFrames { header, bits, next: 0, crc: crc32(bits) })
    }

    fn chunk_count(len: usize) -> usize {
        len.div_ceil(MAP_CHUNK_BYTES)
    }

    /// Frames in the whole transfer (header + chunks + end).
    pub fn frame_count(&self) -> usize {
        Self::chunk_count(self.bits.len()) + 2
    }
}

impl Iterator for MapFrames<'_> {
    type Item = Body;

    fn next(&mut self) -> Option<Body> {
        let chunks = Self::chunk_count(self.bits.len());
        let i = self.next;
        self.next += 1;
        if i == 0 {
            Some(Body::MapHeader(self.header))
        } else if i <= chunks {
            let k = i - 1;
            let part =
                &self.bits[k * MAP_CHUNK_BYTES..self.bits.len().min((k + 1) * MAP_CHUNK_BYTES)];
            let bytes = Vec::from_slice(part).ok()?;
            Some(Body::MapChunk(MapChunk { index: k as u16, bytes }))
        } else if i == chunks + 1 {
            Some(Body::MapEnd(TransferEnd {
                id: self.header.map_id,
                chunks: chunks as u16,
                crc32: self.crc,
            }))
        } else {
            self.next = chunks + 2;
            None
        }
    }
}

/// The bodies of a mission transfer: header, chunks, end.
#[derive(Clone, Debug)]
pub struct MissionFrames<'a> {
    header: MissionHeader,
    moves: &'a [Move],
    next: usize,
    crc: u32,
}

impl<'a> MissionFrames<'a> {
    /// A mission transfer of compiled `moves` (see [`crate::motion::compile`]), driven with
    /// `cfg`'s profile, starting at `start` with counters (0, 0).
    pub fn new(
        mission_id: u16,
        moves: &'a [Move],
        cfg: &DriveConfig,
        start: Pose,
    ) -> Result<Self, FrameError> {
        if Self::chunk_count(moves.len()) > usize::from(u16::MAX) {
            return Err(FrameError::Inconsistent);
        }
        let mut crc = Crc32::new();
        for m in moves {
            crc.update(&WireMove { left: m.left, right: m.right }.crc_bytes());
        }
        let header = MissionHeader {
            mission_id,
            moves: moves.len() as u32,
            target: match cfg.target {
                TargetCommand::Profiled => 0,
                TargetCommand::Direct => 1,
            },
            max_speed: cfg.max_speed,
            acc: cfg.acc,
            start_x_mm: start.x_mm as f32,
            start_y_mm: start.y_mm as f32,
            start_heading_rad: start.heading_rad as f32,
        };
        Ok(MissionFrames { header, moves, next: 0, crc: crc.finish() })
    }

    fn chunk_count(len: usize) -> usize {
        len.div_ceil(MISSION_CHUNK_MOVES)
    }

    /// Frames in the whole transfer (header + chunks + end).
    pub fn frame_count(&self) -> usize {
        Self::chunk_count(self.moves.len()) + 2
    }

    /// The header that starts the transfer.
    pub fn header(&self) -> MissionHeader {
        self.header
    }
}

impl Iterator for MissionFrames<'_> {
    type Item = Body;

    fn next(&mut self) -> Option<Body> {
        let chunks = Self::chunk_count(self.moves.len());
        let i = self.next;
        self.next += 1;
        if i == 0 {
            Some(Body::MissionHeader(self.header))
        } else if i <= chunks {
            let k = i - 1;
            let end = self.moves.len().min((k + 1) * MISSION_CHUNK_MOVES);
            let mut moves = Vec::new();
            for m in &self.moves[k * MISSION_CHUNK_MOVES..end] {
                moves.push(WireMove { left: m.left, right: m.right }).ok()?;
            }
            Some(Body::MissionChunk(MissionChunk { index: k as u16, moves }))
        } else if i == chunks + 1 {
            Some(Body::MissionEnd(TransferEnd {
                id: self.header.mission_id,
                chunks: chunks as u16,
                crc32: self.crc,
            }))
        } else {
            self.next = chunks + 2;
            None
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Receivers

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    Receiving,
    Complete,
}

/// Reassembles a map transfer into a caller buffer.
#[derive(Debug)]
pub struct MapAssembler<'a> {
    bits: &'a mut [u8],
    header: Option<MapHeader>,
    next: u16,
    len: usize,
    crc: Crc32,
    state: State,
}

impl<'a> MapAssembler<'a> {
    /// An assembler writing the grid into `bits` (its length caps the map size).
    pub fn new(bits: &'a mut [u8]) -> Self {
        MapAssembler { bits, header: None, next: 0, len: 0, crc: Crc32::new(), state: State::Idle }
    }

    /// Forget any transfer.
    pub fn reset(&mut self) {
        self.header = None;
        self.next = 0;
        self.len = 0;
        self.crc = Crc32::new();
        self.state = State::Idle;
    }

    /// Take one map body; returns the verdict, or `None` if `body` is not a map body.
    pub fn accept(&mut self, body: &Body) -> Option<FrameStatus> {
        Some(match body {
            Body::MapHeader(h) => {
                self.reset();
                if h.packed_len() > self.bits.len() {
                    FrameStatus::Full
                } else {
                    self.header = Some(*h);
                    self.state = State::Receiving;
                    FrameStatus::Ok
                }
            }
            Body::MapChunk(c) => match (self.state, self.header) {
                (State::Receiving, Some(h)) => {
                    if c.index < self.next {
                        FrameStatus::Ok // a repeat after a lost reply
                    } else if c.index > self.next {
                        FrameStatus::Order
                    } else {
                        let end = self.len + c.bytes.len();
                        let full_chunk = c.bytes.len() == MAP_CHUNK_BYTES;
                        if end > h.packed_len() || (!full_chunk && end != h.packed_len()) {
                            FrameStatus::Mismatch
                        } else {
                            self.bits[self.len..end].copy_from_slice(&c.bytes);
                            self.crc.update(&c.bytes);
                            self.len = end;
                            self.next += 1;
                            FrameStatus::Ok
                        }
                    }
                }
                _ => FrameStatus::Order,
            },
            Body::MapEnd(e) => match (self.state, self.header) {
                (State::Idle, _) | (_, None) => FrameStatus::Order,
                (_, Some(h)) => {
                    if e.id == h.map_id
                        && e.chunks == self.next
                        && self.len == h.packed_len()
                        && e.crc32 == self.crc.finish()
                    {
                        self.state = State::Complete;
                        FrameStatus::Done
                    } else {
                        FrameStatus::Mismatch
                    }
                }
            },
            Body::Abort => {
                self.reset();
                FrameStatus::Ok
            }
            _ => return None,
        })
    }

    /// The committed map: header and packed grid.
    pub fn map(&self) -> Option<(&MapHeader, &[u8])> {
        match (self.state, &self.header) {
            (State::Complete, Some(h)) => Some((h, &self.bits[..self.len])),
            _ => None,
        }
    }
}

/// Reassembles a mission transfer into a caller buffer.
#[derive(Debug)]
pub struct MissionAssembler<'a> {
    moves: &'a mut [WireMove],
    header: Option<MissionHeader>,
    next: u16,
    len: usize,
    crc: Crc32,
    state: State,
}

impl<'a> MissionAssembler<'a> {
    /// An assembler writing the moves into `moves` (its length caps the mission size).
    pub fn new(moves: &'a mut [WireMove]) -> Self {
        MissionAssembler {
            moves,
            header: None,
            next: 0,
            len: 0,
            crc: Crc32::new(),
            state: State::Idle,
        }
    }

    /// Forget any transfer.
    pub fn reset(&mut self) {
        self.header = None;
        self.next = 0;
        self.len = 0;
        self.crc = Crc32::new();
        self.state = State::Idle;
    }

    /// Take one mission body; returns the verdict, or `None` if `body` is not a mission body.
    pub fn accept(&mut self, body: &Body) -> Option<FrameStatus> {
        Some(match body {
            Body::MissionHeader(h) => {
                self.reset();
                if h.moves as usize > self.moves.len() || h.target > 1 {
                    FrameStatus::Full
                } else {
                    self.header = Some(*h);
                    self.state = State::Receiving;
                    FrameStatus::Ok
                }
            }
            Body::MissionChunk(c) => match (self.state, self.header) {
                (State::Receiving, Some(h)) => {
                    if c.index < self.next {
                        FrameStatus::Ok
                    } else if c.index > self.next {
                        FrameStatus::Order
                    } else {
                        let total = h.moves as usize;
                        let end = self.len + c.moves.len();
                        let full_chunk = c.moves.len() == MISSION_CHUNK_MOVES;
                        if end > total || (!full_chunk && end != total) {
                            FrameStatus::Mismatch
                        } else {
                            for (dst, m) in self.moves[self.len..end].iter_mut().zip(&c.moves) {
                                *dst = *m;
                                self.crc.update(&m.crc_bytes());
                            }
                            self.len = end;
                            self.next += 1;
                            FrameStatus::Ok
                        }
                    }
                }
                _ => FrameStatus::Order,
            },
            Body::MissionEnd(e) => match (self.state, self.header) {
                (State::Idle, _) | (_, None) => FrameStatus::Order,
                (_, Some(h)) => {
                    if e.id == h.mission_id
                        && e.chunks == self.next
                        && self.len == h.moves as usize
                        && e.crc32 == self.crc.finish()
                    {
                        self.state = State::Complete;
                        FrameStatus::Done
                    } else {
                        FrameStatus::Mismatch
                    }
                }
            },
            Body::Abort => {
                self.reset();
                FrameStatus::Ok
            }
            _ => return None,
        })
    }

    /// The committed mission: header and moves.
    pub fn mission(&self) -> Option<(&MissionHeader, &[WireMove])> {
        match (self.state, &self.header) {
            (State::Complete, Some(h)) => Some((h, &self.moves[..self.len])),
            _ => None,
        }
    }
}

/// Robot side of the `Q` link: routes frames to a map and a mission assembler and produces the
/// reply for each `Q` line.
#[derive(Debug)]
pub struct Receiver<'a> {
    /// Map reassembly.
    pub map: MapAssembler<'a>,
    /// Mission reassembly.
    pub mission: MissionAssembler<'a>,
}

impl<'a> Receiver<'a> {
    /// A receiver over caller buffers.
    pub fn new(map_bits: &'a mut [u8], moves: &'a mut [WireMove]) -> Self {
        Receiver { map: MapAssembler::new(map_bits), mission: MissionAssembler::new(moves) }
    }

    /// Handle one decoded envelope.
    pub fn accept(&mut self, env: &Envelope) -> QReply {
        let status = match &env.body {
            Body::Abort => {
                self.map.reset();
                self.mission.reset();
                FrameStatus::Ok
            }
            b => self
                .map
                .accept(b)
                .or_else(|| self.mission.accept(b))
                .unwrap_or(FrameStatus::Malformed),
        };
        QReply::Status { status, seq: Some(env.seq) }
    }

    /// Handle one `Q` line (terminator excluded): the reply to send back.
    pub fn handle_line(&mut self, line: &[u8]) -> QReply {
        match parse_q_line(line) {
            Ok(QRequest::Probe) => QReply::Version(FORMAT_VERSION),
            Ok(QRequest::Frame(env)) => self.accept(&env),
            Err(e) => QReply::from_error(e),
        }
    }
}
