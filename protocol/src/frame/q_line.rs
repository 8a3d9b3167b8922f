//! The `Q` line on the ASCII command link: a frame as `Q,<hex>`, the probe `Q`, and the robot's
//! `q,...` replies (a status, the format version, or a frame of its on-board plan).

use crate::text;

use super::codec::{decode_frame, encode_frame_cobs};
use super::messages::Envelope;
use super::status::{FrameError, FrameStatus};
use super::MAX_FRAME_COBS;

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

/// Write `Q,<COBS bytes in lower-case hex>\n`; returns the length (≤ [`MAX_Q_LINE`](super::MAX_Q_LINE) + 1).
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
/// a [`Body::PlanRead`](super::Body::PlanRead)); returns the length (≤ [`MAX_Q_FRAME_REPLY`](super::MAX_Q_FRAME_REPLY)).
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

/// Write a `q` reply (`q,ok,12\r\n`); returns the length (≤ [`MAX_Q_REPLY`](super::MAX_Q_REPLY)).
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
