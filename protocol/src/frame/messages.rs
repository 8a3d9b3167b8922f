//! The messages: the [`Envelope`] every frame carries and its [`Body`], the bodies of the map and
//! mission transfers, and the bit-packed grid of a map.

use heapless::Vec;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use super::{FORMAT_VERSION, MAP_CHUNK_BYTES, MISSION_CHUNK_MOVES};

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
    /// ([`encode_q_frame_reply`](super::encode_q_frame_reply)), or a status when there is no such frame.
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
