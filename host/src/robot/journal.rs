//! The mission journal of `isoc send --journal`: an append-only text file, one entry per line,
//! each line written and `fsync`ed before the next move is sent.
//!
//! # Format (version 2)
//! ```text
//! isoc-journal 2 moves=1834 id=5f0c1d2e3a4b5c6d *5e2f9938
//! 0 4292 4292 *93f8d7ef
//! 1 4386 4197 *d1160bc5
//! # robot reset detected during move 2 ... *7ea5e634
//! ...
//! done *102de0ab
//! ```
//! Every line is `<entry> *<checksum>`: the checksum is the CRC-32 (ISO-HDLC, the one of zip and
//! Ethernet) of the entry's bytes, in 8 lower-case hex digits. The entries:
//! - the header names the mission: its number of moves and a 64-bit FNV-1a hash of the targets
//!   (`id`), so a journal is never resumed against another mission;
//! - `<index> <left> <right>`: move `index` was confirmed at those absolute counts; indices are
//!   consecutive from 0;
//! - `# ...`: notes (resets, resumes), ignored when reading;
//! - `done`: the mission completed.
//!
//! # Whole or absent
//! A line is *whole* when it ends with its newline and its checksum matches. Each line is
//! `fsync`ed before the next is written (and before the next move is sent), so a crash or a power
//! loss can only damage the end of the file: what follows the last whole line is a *torn tail*
//! (a line cut short, or the zeros some file systems leave after a power loss) and is reported
//! ([`JournalContents::torn`]) and cut off when the journal is resumed. A damaged line that is
//! *not* at the end means the file was altered: the journal is refused. The moves whose entries
//! were lost are found again from the robot's counters (`robot::Driver::take_over`).

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crc::{Crc, CRC_32_ISO_HDLC};
use khepera_protocol::motion::Move;

use crate::robot::ResumePoint;

/// The journal format version this code writes and reads.
pub const JOURNAL_VERSION: u32 = 2;

/// The checksum of each line.
const LINE_CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Separates an entry from its checksum.
const CHECKSUM_MARK: &str = " *";

/// Why a journal could not be used.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// Reading or writing failed.
    #[error("journal '{path}': {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
    /// The file is not a journal of this mission, or is damaged.
    #[error("journal '{path}': {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The identity of a mission: FNV-1a 64 over the move count and every target.
pub fn mission_id(moves: &[Move]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(&(moves.len() as u64).to_le_bytes());
    for m in moves {
        eat(&m.left.to_le_bytes());
        eat(&m.right.to_le_bytes());
    }
    h
}

/// The bytes after the last whole line of a journal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TornTail {
    /// Where the whole lines end (the file is cut there on resume), bytes.
    pub offset: usize,
    /// Bytes of the torn tail.
    pub len: usize,
}

/// What a journal file holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JournalContents {
    /// Moves of the mission (header).
    pub moves: usize,
    /// Mission id (header).
    pub id: u64,
    /// Confirmed moves: `(index, left, right)`, in file order.
    pub confirmed: Vec<(usize, i32, i32)>,
    /// The `done` line is present.
    pub done: bool,
    /// The file ends in a torn entry.
    pub torn: Option<TornTail>,
}

impl JournalContents {
    /// Where to resume.
    pub fn resume_point(&self) -> ResumePoint {
        match self.confirmed.last() {
            Some(&(i, l, r)) => ResumePoint { next: i + 1, counts: (l, r) },
            None => ResumePoint { next: 0, counts: (0, 0) },
        }
    }

    /// Checks the journal belongs to `moves`: same count, same id, every confirmed target the
    /// mission's.
    pub fn check_mission(&self, moves: &[Move]) -> Result<(), String> {
        if self.moves != moves.len() || self.id != mission_id(moves) {
            return Err(format!(
                "belongs to another mission ({} moves, id {:016x}; this one has {} moves, id {:016x})",
                self.moves,
                self.id,
                moves.len(),
                mission_id(moves)
            ));
        }
        for &(i, l, r) in &self.confirmed {
            match moves.get(i) {
                Some(m) if (m.left, m.right) == (l, r) => {}
                _ => return Err(format!("move {i} ({l}, {r}) is not this mission's")),
            }
        }
        Ok(())
    }
}

/// `entry` as a journal line: `<entry> *<crc32>\n`.
fn line(entry: &str) -> String {
    format!("{entry}{CHECKSUM_MARK}{:08x}\n", LINE_CRC.checksum(entry.as_bytes()))
}

/// The entry of a whole line (without its newline), `None` if its checksum does not match.
fn entry(line: &[u8]) -> Option<&str> {
    let text = std::str::from_utf8(line).ok()?;
    let (entry, sum) = text.rsplit_once(CHECKSUM_MARK)?;
    let sum = u32::from_str_radix(sum, 16).ok().filter(|_| sum.len() == 8)?;
    (LINE_CRC.checksum(entry.as_bytes()) == sum).then_some(entry)
}

fn header(moves: &[Move]) -> String {
    line(&format!(
        "isoc-journal {JOURNAL_VERSION} moves={} id={:016x}",
        moves.len(),
        mission_id(moves)
    ))
}

/// Parse journal bytes (see the module docs).
pub fn parse(bytes: &[u8], path: &Path) -> Result<JournalContents, JournalError> {
    let invalid = |message: String| JournalError::Invalid { path: path.into(), message };
    // The whole lines, then the torn tail.
    let mut entries = Vec::new();
    let mut offset = 0;
    let mut torn = None;
    while offset < bytes.len() {
        let end = bytes[offset..].iter().position(|&b| b == b'\n').map(|i| offset + i);
        let whole = end.and_then(|e| entry(&bytes[offset..e]));
        match (end, whole) {
            (Some(e), Some(text)) => {
                entries.push((entries.len() + 1, text));
                offset = e + 1;
            }
            // A damaged line with only its own newline after it, or none: the torn tail.
            (None, _) | (Some(_), None) if end.is_none_or(|e| e + 1 == bytes.len()) => {
                torn = Some(TornTail { offset, len: bytes.len() - offset });
                break;
            }
            _ => {
                return Err(invalid(format!(
                    "line {} is damaged (its checksum does not match) and is not the last: the \
                     file was altered; it cannot be resumed",
                    entries.len() + 1
                )))
            }
        }
    }
    let mut lines = entries.into_iter();
    let Some((_, head)) = lines.next() else {
        return Err(invalid(if torn.is_some() || !bytes.is_empty() {
            "no whole header (the sender stopped while creating it, before it sent anything): \
             remove the file and start the mission again"
                .into()
        } else {
            "empty journal (no header)".into()
        }));
    };
    let bad = |line: usize, m: &str| invalid(format!("line {line}: {m}"));
    let mut it = head.split_whitespace();
    if it.next() != Some("isoc-journal") {
        return Err(bad(1, "not an isoc journal"));
    }
    match it.next() {
        Some(v) if v == JOURNAL_VERSION.to_string() => {}
        Some(v) => {
            return Err(bad(
                1,
                &format!(
                    "journal version {v}: this isoc reads version {JOURNAL_VERSION} (finish the \
                     mission with the isoc that started it, or start again)"
                ),
            ))
        }
        None => return Err(bad(1, "unsupported journal version")),
    }
    let moves = it
        .next()
        .and_then(|f| f.strip_prefix("moves="))
        .and_then(|v| v.parse::<usize>().ok())
        .ok_or_else(|| bad(1, "missing moves="))?;
    let id = it
        .next()
        .and_then(|f| f.strip_prefix("id="))
        .and_then(|v| u64::from_str_radix(v, 16).ok())
        .ok_or_else(|| bad(1, "missing id="))?;
    let mut confirmed = Vec::new();
    let mut done = false;
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if line == "done" {
            done = true;
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        let parsed = match f.as_slice() {
            [i, l, r] => i.parse::<usize>().ok().zip(l.parse::<i32>().ok()).zip(r.parse().ok()),
            _ => None,
        };
        let ((i, l), r) = parsed.ok_or_else(|| bad(n, "expected '<index> <left> <right>'"))?;
        let expected = confirmed.len();
        if i != expected {
            return Err(bad(n, &format!("move {i} where move {expected} was expected")));
        }
        confirmed.push((i, l, r));
    }
    Ok(JournalContents { moves, id, confirmed, done, torn })
}

/// Read a journal file.
pub fn read(path: &Path) -> Result<JournalContents, JournalError> {
    let bytes =
        std::fs::read(path).map_err(|source| JournalError::Io { path: path.into(), source })?;
    parse(&bytes, path)
}

/// Make a new directory entry durable: `fsync` the directory holding `path`.
fn sync_parent(path: &Path) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)?.sync_all()
}

/// An open journal, appending.
#[derive(Debug)]
pub struct Journal {
    file: File,
    path: PathBuf,
}

impl Journal {
    /// Start a journal for `moves`. An existing non-empty file is refused (it may hold a
    /// mission to resume).
    pub fn create(path: &Path, moves: &[Move]) -> Result<Journal, JournalError> {
        let io = |source| JournalError::Io { path: path.into(), source };
        if std::fs::metadata(path).map(|m| m.len() > 0).unwrap_or(false) {
            return Err(JournalError::Invalid {
                path: path.into(),
                message: "already exists: resume it with --resume, or remove it".into(),
            });
        }
        let file = OpenOptions::new().create(true).append(true).open(path).map_err(io)?;
        let mut j = Journal { file, path: path.into() };
        j.append(&header(moves))?;
        sync_parent(path).map_err(io)?;
        Ok(j)
    }

    /// Open a journal to continue it: checks it belongs to `moves` and that every confirmed
    /// target matches, and cuts a torn tail off (it was never durable, and the next entry must
    /// start a line). Returns the journal and its contents (as read, `torn` included).
    pub fn resume(path: &Path, moves: &[Move]) -> Result<(Journal, JournalContents), JournalError> {
        let c = read(path)?;
        c.check_mission(moves)
            .map_err(|message| JournalError::Invalid { path: path.into(), message })?;
        let io = |source| JournalError::Io { path: path.into(), source };
        if let Some(t) = c.torn {
            let f = OpenOptions::new().write(true).open(path).map_err(io)?;
            f.set_len(t.offset as u64).and_then(|()| f.sync_data()).map_err(io)?;
        }
        let file = OpenOptions::new().append(true).open(path).map_err(io)?;
        let j = Journal { file, path: path.into() };
        Ok((j, c))
    }

    fn append(&mut self, text: &str) -> Result<(), JournalError> {
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(|source| JournalError::Io { path: self.path.clone(), source })
    }

    /// Record a confirmed move (durably).
    pub fn record(&mut self, index: usize, mv: &Move) -> Result<(), JournalError> {
        self.append(&line(&format!("{index} {} {}", mv.left, mv.right)))
    }

    /// A note line.
    pub fn note(&mut self, text: &str) -> Result<(), JournalError> {
        let one_line = text.replace(['\n', '\r'], " ");
        self.append(&line(&format!("# {one_line}")))
    }

    /// The mission completed.
    pub fn finish(&mut self) -> Result<(), JournalError> {
        self.append(&line("done"))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mv(l: i32, r: i32) -> Move {
        Move { left: l, right: r, ..Move::ZERO }
    }

    #[test]
    fn write_read_resume() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.log");
        let moves = [mv(10, 10), mv(15, 5), mv(30, 20)];
        let mut j = Journal::create(&path, &moves).unwrap();
        j.record(0, &moves[0]).unwrap();
        j.note("hello\nworld").unwrap();
        j.record(1, &moves[1]).unwrap();
        drop(j);
        assert!(Journal::create(&path, &moves).is_err(), "an existing journal is kept");
        // A torn line is reported and cut.
        let whole = std::fs::metadata(&path).unwrap().len() as usize;
        std::fs::OpenOptions::new().append(true).open(&path).unwrap().write_all(b"2 30").unwrap();
        let (mut j, c) = Journal::resume(&path, &moves).unwrap();
        assert_eq!(c.confirmed, vec![(0, 10, 10), (1, 15, 5)]);
        assert_eq!(c.torn, Some(TornTail { offset: whole, len: 4 }));
        assert_eq!(c.resume_point(), ResumePoint { next: 2, counts: (15, 5) });
        assert_eq!(std::fs::metadata(&path).unwrap().len() as usize, whole);
        j.record(2, &moves[2]).unwrap();
        j.finish().unwrap();
        let c = read(&path).unwrap();
        assert!(c.done && c.torn.is_none());
        assert_eq!(c.confirmed.len(), 3);
        let other = [mv(1, 1)];
        assert!(Journal::resume(&path, &other)
            .unwrap_err()
            .to_string()
            .contains("another mission"));
    }

    #[test]
    fn every_cut_of_the_last_two_lines_is_whole_or_a_torn_tail() {
        let moves = [mv(10, 10), mv(15, 5), mv(30, 20)];
        let mut text = header(&moves);
        for (i, m) in moves.iter().enumerate() {
            text.push_str(&line(&format!("{i} {} {}", m.left, m.right)));
        }
        let bytes = text.as_bytes();
        let lines: Vec<usize> =
            bytes.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i + 1).collect();
        // Cut anywhere from the start of the second-to-last line to the end.
        let from = lines[lines.len() - 3];
        for cut in from..=bytes.len() {
            let c = parse(&bytes[..cut], Path::new("j")).unwrap();
            let whole = lines.iter().filter(|&&e| e <= cut).count();
            assert_eq!(c.confirmed.len(), whole - 1, "cut at {cut}");
            let last_whole = lines[whole - 1];
            let torn =
                (cut > last_whole).then(|| TornTail { offset: last_whole, len: cut - last_whole });
            assert_eq!(c.torn, torn, "cut at {cut}");
        }
        // A line whose checksum fails at the end is torn (zeros after a power loss) ...
        let mut zeros = bytes.to_vec();
        zeros.extend([0u8; 16]);
        assert_eq!(parse(&zeros, Path::new("j")).unwrap().torn.unwrap().len, 16);
        // ... but in the middle the file was altered.
        let altered = text.replace("1 15 5", "1 15 6");
        let e = parse(altered.as_bytes(), Path::new("j")).unwrap_err().to_string();
        assert!(e.contains("line 3 is damaged"), "{e}");
        // A flipped last byte of the checksum, with its newline: torn (the last line).
        let mut flipped = bytes.to_vec();
        let n = flipped.len();
        flipped[n - 2] ^= 1;
        let c = parse(&flipped, Path::new("j")).unwrap();
        assert_eq!(c.confirmed.len(), 2);
        assert!(c.torn.is_some());
    }

    #[test]
    fn checksums_are_crc32_iso_hdlc() {
        // As Python's zlib.crc32 (the CRC of zip and Ethernet) computes them.
        assert_eq!(line("done"), "done *102de0ab\n");
        assert_eq!(line("0 4292 4292"), "0 4292 4292 *93f8d7ef\n");
        assert_eq!(entry(b"1 4386 4197 *d1160bc5"), Some("1 4386 4197"));
        assert_eq!(entry(b"1 4386 4197 *d1160bc6"), None);
    }

    #[test]
    fn rejects_gaps_junk_and_other_versions() {
        let p = Path::new("j");
        let h = header(&[mv(1, 1), mv(2, 2)]);
        let rec = |s: &str| line(s);
        assert!(parse(format!("{h}{}", rec("1 2 2")).as_bytes(), p).is_err());
        assert!(parse(format!("{h}{}", rec("0 1")).as_bytes(), p).is_err());
        assert!(parse(rec("hello").as_bytes(), p).is_err());
        assert!(parse(b"", p).is_err());
        let torn_header = parse(&h.as_bytes()[..10], p).unwrap_err().to_string();
        assert!(torn_header.contains("no whole header"), "{torn_header}");
        let v1 = parse(rec("isoc-journal 1 moves=2 id=00").as_bytes(), p).unwrap_err();
        assert!(v1.to_string().contains("journal version 1"), "{v1}");
        let c = parse(format!("{h}{}", rec("0 1 1")).as_bytes(), p).unwrap();
        assert_eq!(c.confirmed, vec![(0, 1, 1)]);
        assert!(c.torn.is_none());
    }
}
