//! Incremental, byte-at-a-time line splitter with a bounded line length.
//!
//! [`LineReader`] is fed one byte at a time (from a UART interrupt, a pty read loop, ...) and
//! hands back complete lines without their terminator. It is used in both directions: the robot
//! side splits requests, the host side splits replies.
//!
//! Rules:
//! - `\n`, `\r` and `\r\n` all end a line (a `\r\n` is simply a line end followed by an empty
//!   line, and empty lines are ignored, so no state is needed for it);
//! - a line may hold only printable ASCII (`0x20..=0x7E`); any other byte is *garbage*;
//! - a line longer than `N` bytes is *overlong*.
//!
//! On garbage or an overlong line the reader reports a [`LineError`] **once, at the byte where the
//! problem is found**, then discards everything up to the next line end and resynchronises there:
//! the bytes after the next `\r` or `\n` form a fresh line. It never panics on any input.
//!
//! ```
//! use khepera_protocol::line::{LineEvent, LineReader};
//! let mut reader = LineReader::<16>::new();
//! let mut lines = 0;
//! for &b in b"\r\nR\r\nD,l1,l2\n" {
//!     if let Some(LineEvent::Line(line)) = reader.push(b) {
//!         assert!(line == b"R" || line == b"D,l1,l2");
//!         lines += 1;
//!     }
//! }
//! assert_eq!(lines, 2);
//! ```

use core::fmt;

/// Why a line was rejected. The reader has already started discarding up to the next line end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineError {
    /// The line is longer than the reader's capacity `N`.
    Overlong,
    /// The line holds a byte that is not printable ASCII (`0x20..=0x7E`) nor a line end.
    Garbage(u8),
}

impl fmt::Display for LineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineError::Overlong => f.write_str("line too long"),
            LineError::Garbage(b) => write!(f, "non-printable byte 0x{b:02x} in line"),
        }
    }
}

/// What [`LineReader::push`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineEvent<'a> {
    /// A complete, non-empty line, without its terminator. Valid until the next `push`.
    Line(&'a [u8]),
    /// The current line was rejected; the reader skips to the next line end.
    Error(LineError),
}

/// Byte-at-a-time line splitter holding at most `N` bytes of the current line.
#[derive(Clone, Debug)]
pub struct LineReader<const N: usize> {
    buf: [u8; N],
    len: usize,
    discarding: bool,
}

impl<const N: usize> Default for LineReader<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> LineReader<N> {
    /// An empty reader (usable in a `static`).
    pub const fn new() -> Self {
        LineReader { buf: [0; N], len: 0, discarding: false }
    }

    /// Capacity: the longest line accepted, in bytes, without terminator.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Bytes of the current, unfinished line.
    pub fn pending(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// True while skipping the rest of a rejected line.
    pub fn is_discarding(&self) -> bool {
        self.discarding
    }

    /// Forget the current partial line (e.g. after a link timeout).
    pub fn reset(&mut self) {
        self.len = 0;
        self.discarding = false;
    }

    /// Feed one byte. Returns a complete line, an error (once per bad line), or `None`.
    pub fn push(&mut self, byte: u8) -> Option<LineEvent<'_>> {
        if byte == b'\n' || byte == b'\r' {
            let n = self.len;
            let was_discarding = self.discarding;
            self.len = 0;
            self.discarding = false;
            if was_discarding || n == 0 {
                return None;
            }
            return Some(LineEvent::Line(&self.buf[..n]));
        }
        if self.discarding {
            return None;
        }
        if !(0x20..=0x7e).contains(&byte) {
            self.len = 0;
            self.discarding = true;
            return Some(LineEvent::Error(LineError::Garbage(byte)));
        }
        if self.len >= N {
            self.len = 0;
            self.discarding = true;
            return Some(LineEvent::Error(LineError::Overlong));
        }
        self.buf[self.len] = byte;
        self.len += 1;
        None
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    fn feed<const N: usize>(
        r: &mut LineReader<N>,
        bytes: &[u8],
    ) -> Vec<Result<Vec<u8>, LineError>> {
        let mut out = Vec::new();
        for &b in bytes {
            match r.push(b) {
                Some(LineEvent::Line(l)) => out.push(Ok(l.to_vec())),
                Some(LineEvent::Error(e)) => out.push(Err(e)),
                None => {}
            }
        }
        out
    }

    #[test]
    fn terminators_and_empty_lines() {
        let mut r = LineReader::<8>::new();
        let got = feed(&mut r, b"A\nB\rC\r\n\r\n\n\rD\n");
        let want: Vec<Result<Vec<u8>, LineError>> =
            [b"A", b"B", b"C", b"D"].iter().map(|l| Ok(l.to_vec())).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn overlong_reported_once_then_resync() {
        let mut r = LineReader::<4>::new();
        let got = feed(&mut r, b"ABCD\nABCDEFGHIJ\nR\n");
        assert_eq!(got, [Ok(b"ABCD".to_vec()), Err(LineError::Overlong), Ok(b"R".to_vec())]);
    }

    #[test]
    fn garbage_reported_once_then_resync() {
        let mut r = LineReader::<8>::new();
        let got = feed(&mut r, b"D,\x00\xff\x01l1\r\nE\r\n");
        assert_eq!(got, [Err(LineError::Garbage(0)), Ok(b"E".to_vec())]);
    }

    #[test]
    fn partial_line_kept_until_end() {
        let mut r = LineReader::<8>::new();
        assert!(feed(&mut r, b"R,1").is_empty());
        assert_eq!(r.pending(), b"R,1");
        assert_eq!(feed(&mut r, b"\n"), [Ok(b"R,1".to_vec())]);
        assert!(r.pending().is_empty());
    }
}
