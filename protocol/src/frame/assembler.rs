//! The robot's side of a transfer: a map or a mission reassembled into a caller buffer, and
//! the [`Receiver`] that routes each `Q` line's frame to them.
//!
//! A map and a mission travel the same way (header, chunks in order, an end that commits them
//! with the CRC-32 of the whole payload), so one state machine, [`Assembler`], takes both; a
//! [`Transfer`] says what differs: which bodies are its own, how large a payload its header
//! announces and what its CRC covers.

use super::crc::Crc32;
use super::messages::{Body, Envelope, MapHeader, MissionHeader, TransferEnd, WireMove};
use super::q_line::{parse_q_line, QReply, QRequest};
use super::status::FrameStatus;
use super::{FORMAT_VERSION, MAP_CHUNK_BYTES, MISSION_CHUNK_MOVES};

/// What an [`Assembler`] reassembles: the bodies of its transfer and their payload.
pub trait Transfer {
    /// The header that starts a transfer.
    type Header: Copy + core::fmt::Debug;
    /// One element of the payload: a grid byte, a move.
    type Item: Copy + core::fmt::Debug;
    /// Items in every chunk but the last.
    const CHUNK: usize;
    /// `body` as this transfer's header.
    fn header(body: &Body) -> Option<&Self::Header>;
    /// `body` as this transfer's chunk: its index and items.
    fn chunk(body: &Body) -> Option<(u16, &[Self::Item])>;
    /// `body` as this transfer's end.
    fn end(body: &Body) -> Option<&TransferEnd>;
    /// The header's id, which the end repeats.
    fn id(h: &Self::Header) -> u16;
    /// The payload's items the header announces, if a buffer of `capacity` items holds them
    /// and the header is one this side can take (`None`: [`FrameStatus::Full`]).
    fn announced(h: &Self::Header, capacity: usize) -> Option<usize>;
    /// Add `items` to the transfer's CRC-32.
    fn crc(crc: &mut Crc32, items: &[Self::Item]);
}

/// A map: the bit-packed grid, its CRC-32 over the grid bytes.
#[derive(Clone, Copy, Debug)]
pub struct MapTransfer;

impl Transfer for MapTransfer {
    type Header = MapHeader;
    type Item = u8;
    const CHUNK: usize = MAP_CHUNK_BYTES;
    fn header(body: &Body) -> Option<&MapHeader> {
        match body {
            Body::MapHeader(h) => Some(h),
            _ => None,
        }
    }
    fn chunk(body: &Body) -> Option<(u16, &[u8])> {
        match body {
            Body::MapChunk(c) => Some((c.index, &c.bytes)),
            _ => None,
        }
    }
    fn end(body: &Body) -> Option<&TransferEnd> {
        match body {
            Body::MapEnd(e) => Some(e),
            _ => None,
        }
    }
    fn id(h: &MapHeader) -> u16 {
        h.map_id
    }
    fn announced(h: &MapHeader, capacity: usize) -> Option<usize> {
        (h.packed_len() <= capacity).then_some(h.packed_len())
    }
    fn crc(crc: &mut Crc32, items: &[u8]) {
        crc.update(items);
    }
}

/// A mission: its moves, the CRC-32 over each move's [`WireMove::crc_bytes`]; a header for
/// another target command than `F` (0) or `P` (1) cannot be taken.
#[derive(Clone, Copy, Debug)]
pub struct MissionTransfer;

impl Transfer for MissionTransfer {
    type Header = MissionHeader;
    type Item = WireMove;
    const CHUNK: usize = MISSION_CHUNK_MOVES;
    fn header(body: &Body) -> Option<&MissionHeader> {
        match body {
            Body::MissionHeader(h) => Some(h),
            _ => None,
        }
    }
    fn chunk(body: &Body) -> Option<(u16, &[WireMove])> {
        match body {
            Body::MissionChunk(c) => Some((c.index, &c.moves)),
            _ => None,
        }
    }
    fn end(body: &Body) -> Option<&TransferEnd> {
        match body {
            Body::MissionEnd(e) => Some(e),
            _ => None,
        }
    }
    fn id(h: &MissionHeader) -> u16 {
        h.mission_id
    }
    fn announced(h: &MissionHeader, capacity: usize) -> Option<usize> {
        (h.moves as usize <= capacity && h.target <= 1).then_some(h.moves as usize)
    }
    fn crc(crc: &mut Crc32, items: &[WireMove]) {
        for m in items {
            crc.update(&m.crc_bytes());
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    Receiving,
    Complete,
}

/// Reassembles a transfer of `T` into a caller buffer (its length caps the payload).
#[derive(Debug)]
pub struct Assembler<'a, T: Transfer> {
    items: &'a mut [T::Item],
    /// The header and the payload length it announced.
    header: Option<(T::Header, usize)>,
    next: u16,
    len: usize,
    crc: Crc32,
    state: State,
}

/// Reassembles a map transfer into a caller buffer.
pub type MapAssembler<'a> = Assembler<'a, MapTransfer>;
/// Reassembles a mission transfer into a caller buffer.
pub type MissionAssembler<'a> = Assembler<'a, MissionTransfer>;

impl<'a, T: Transfer> Assembler<'a, T> {
    /// An assembler writing the payload into `items` (its length caps the transfer's size).
    pub fn new(items: &'a mut [T::Item]) -> Self {
        Assembler { items, header: None, next: 0, len: 0, crc: Crc32::new(), state: State::Idle }
    }

    /// Forget any transfer.
    pub fn reset(&mut self) {
        self.header = None;
        self.next = 0;
        self.len = 0;
        self.crc = Crc32::new();
        self.state = State::Idle;
    }

    /// Take one body; returns the verdict, or `None` if `body` is not one of this transfer's.
    /// A chunk with an index already taken is a repeat after a lost reply (`ok`, not taken
    /// again); one ahead of the next is `order`; a short chunk before the last, or one beyond
    /// the announced payload, is `mismatch`.
    pub fn accept(&mut self, body: &Body) -> Option<FrameStatus> {
        if let Body::Abort = body {
            self.reset();
            return Some(FrameStatus::Ok);
        }
        if let Some(h) = T::header(body) {
            self.reset();
            return Some(match T::announced(h, self.items.len()) {
                None => FrameStatus::Full,
                Some(total) => {
                    self.header = Some((*h, total));
                    self.state = State::Receiving;
                    FrameStatus::Ok
                }
            });
        }
        if let Some((index, items)) = T::chunk(body) {
            return Some(match (self.state, self.header) {
                (State::Receiving, Some((_, total))) => {
                    if index < self.next {
                        FrameStatus::Ok
                    } else if index > self.next {
                        FrameStatus::Order
                    } else {
                        let end = self.len + items.len();
                        let full_chunk = items.len() == T::CHUNK;
                        if end > total || (!full_chunk && end != total) {
                            FrameStatus::Mismatch
                        } else {
                            self.items[self.len..end].copy_from_slice(items);
                            T::crc(&mut self.crc, items);
                            self.len = end;
                            self.next += 1;
                            FrameStatus::Ok
                        }
                    }
                }
                _ => FrameStatus::Order,
            });
        }
        let e = T::end(body)?;
        Some(match (self.state, self.header) {
            (State::Idle, _) | (_, None) => FrameStatus::Order,
            (_, Some((h, total))) => {
                if e.id == T::id(&h)
                    && e.chunks == self.next
                    && self.len == total
                    && e.crc32 == self.crc.finish()
                {
                    self.state = State::Complete;
                    FrameStatus::Done
                } else {
                    FrameStatus::Mismatch
                }
            }
        })
    }

    /// The committed transfer: header and payload.
    pub fn committed(&self) -> Option<(&T::Header, &[T::Item])> {
        match (self.state, &self.header) {
            (State::Complete, Some((h, _))) => Some((h, &self.items[..self.len])),
            _ => None,
        }
    }
}

impl MapAssembler<'_> {
    /// The committed map: header and packed grid.
    pub fn map(&self) -> Option<(&MapHeader, &[u8])> {
        self.committed()
    }
}

impl MissionAssembler<'_> {
    /// The committed mission: header and moves.
    pub fn mission(&self) -> Option<(&MissionHeader, &[WireMove])> {
        self.committed()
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
