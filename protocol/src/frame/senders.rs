//! The host's side of a transfer: the bodies of a map ([`MapFrames`]) or a mission
//! ([`MissionFrames`]), header, chunks and the end with the payload's CRC-32.

use heapless::Vec;

use crate::motion::{DriveConfig, Move, Pose, TargetCommand};

use super::crc::{crc32, Crc32};
use super::messages::{
    Body, MapChunk, MapHeader, MissionChunk, MissionHeader, TransferEnd, WireMove,
};
use super::status::FrameError;
use super::{MAP_CHUNK_BYTES, MISSION_CHUNK_MOVES};

/// The bodies of a map transfer: header, chunks, end. Number them with [`Envelope::new`](super::Envelope::new).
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
