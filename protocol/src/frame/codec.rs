//! A frame's bytes: postcard through its CRC flavour into its COBS flavour, and back with the
//! `cobs` and `crc` crates (CRC and version checked before postcard sees a byte), and the
//! [`FrameReader`] of a binary link.

use postcard::ser_flavors::{crc::CrcModifier, Cobs, Slice};

use super::crc::{self, crc16_ccitt};
use super::messages::Envelope;
use super::status::FrameError;
use super::{FORMAT_VERSION, MAX_FRAME_COBS, MAX_FRAME_RAW, MAX_FRAME_WIRE};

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
