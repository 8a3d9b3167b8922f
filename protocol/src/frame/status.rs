//! What can go wrong with a frame ([`FrameError`]) and the robot's verdict on one
//! ([`FrameStatus`], the word of its `q,<status>` reply).

use core::fmt;

/// Encoding or decoding a frame failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The output buffer is too small.
    BufferTooSmall,
    /// A frame is longer than [`MAX_FRAME_COBS`](super::MAX_FRAME_COBS).
    TooLong,
    /// The `Q` line payload is not an even number of hex digits.
    Hex,
    /// Invalid COBS.
    Cobs,
    /// CRC-16 mismatch.
    Crc,
    /// The frame's version byte is not [`FORMAT_VERSION`](super::FORMAT_VERSION).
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
