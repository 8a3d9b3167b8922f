//! The mission journal of `isoc send --journal`: an append-only text file, one line per
//! confirmed move, each line written and `fsync`ed before the next move is sent.
//!
//! ```text
//! isoc-journal 1 moves=1834 id=5f0c1d2e3a4b5c6d
//! 0 4292 4292
//! 1 4386 4197
//! # robot reset detected during move 2 ...
//! ...
//! done
//! ```
//! - the header names the mission: its number of moves and a 64-bit FNV-1a hash of the targets
//!   (`id`), so a journal is never resumed against another mission;
//! - `<index> <left> <right>`: move `index` was confirmed at those absolute counts; indices are
//!   consecutive from 0;
//! - `# ...`: notes (resets, resumes), ignored when reading;
//! - `done`: the mission completed.
//!
//! A last line without its newline (the program died while writing it) was never confirmed
//! durably and is ignored: its move is driven again on resume, which is harmless because moves
//! are absolute targets.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use khepera_protocol::motion::Move;

use crate::robot::ResumePoint;

/// The journal format version.
pub const JOURNAL_VERSION: u32 = 1;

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
}

impl JournalContents {
    /// Where to resume.
    pub fn resume_point(&self) -> ResumePoint {
        match self.confirmed.last() {
            Some(&(i, l, r)) => ResumePoint { next: i + 1, counts: (l, r) },
            None => ResumePoint { next: 0, counts: (0, 0) },
        }
    }
}

fn header(moves: &[Move]) -> String {
    format!("isoc-journal {JOURNAL_VERSION} moves={} id={:016x}\n", moves.len(), mission_id(moves))
}

/// Parse journal text (see the module docs).
pub fn parse(text: &str, path: &Path) -> Result<JournalContents, JournalError> {
    let bad = |line: usize, m: &str| JournalError::Invalid {
        path: path.into(),
        message: format!("line {line}: {m}"),
    };
    // A last line without newline was never durable: drop it.
    let complete = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    let mut lines = complete.lines().enumerate();
    let (_, head) = lines.next().ok_or_else(|| JournalError::Invalid {
        path: path.into(),
        message: "empty journal (no header)".into(),
    })?;
    let mut it = head.split_whitespace();
    if it.next() != Some("isoc-journal") {
        return Err(bad(1, "not an isoc journal"));
    }
    if it.next() != Some("1") {
        return Err(bad(1, "unsupported journal version"));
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
        let ((i, l), r) = parsed.ok_or_else(|| bad(n + 1, "expected '<index> <left> <right>'"))?;
        let expected = confirmed.len();
        if i != expected {
            return Err(bad(n + 1, &format!("move {i} where move {expected} was expected")));
        }
        confirmed.push((i, l, r));
    }
    Ok(JournalContents { moves, id, confirmed, done })
}

/// Read a journal file.
pub fn read(path: &Path) -> Result<JournalContents, JournalError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| JournalError::Io { path: path.into(), source })?;
    parse(&text, path)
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
        Ok(j)
    }

    /// Open a journal to continue it: checks it belongs to `moves` and that every confirmed
    /// target matches. Returns the journal and its contents.
    pub fn resume(path: &Path, moves: &[Move]) -> Result<(Journal, JournalContents), JournalError> {
        let c = read(path)?;
        let invalid = |message: String| JournalError::Invalid { path: path.into(), message };
        if c.moves != moves.len() || c.id != mission_id(moves) {
            return Err(invalid(format!(
                "belongs to another mission ({} moves, id {:016x}; this one has {} moves, id {:016x})",
                c.moves,
                c.id,
                moves.len(),
                mission_id(moves)
            )));
        }
        for &(i, l, r) in &c.confirmed {
            match moves.get(i) {
                Some(m) if (m.left, m.right) == (l, r) => {}
                _ => return Err(invalid(format!("move {i} ({l}, {r}) is not this mission's"))),
            }
        }
        let io = |source| JournalError::Io { path: path.into(), source };
        // Cut a torn last line (never durable) so that the next record starts a line.
        let text = std::fs::read(path).map_err(io)?;
        let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        if keep < text.len() {
            let f = OpenOptions::new().write(true).open(path).map_err(io)?;
            f.set_len(keep as u64).and_then(|()| f.sync_data()).map_err(io)?;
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
        self.append(&format!("{index} {} {}\n", mv.left, mv.right))
    }

    /// A note line.
    pub fn note(&mut self, text: &str) -> Result<(), JournalError> {
        let one_line = text.replace('\n', " ");
        self.append(&format!("# {one_line}\n"))
    }

    /// The mission completed.
    pub fn finish(&mut self) -> Result<(), JournalError> {
        self.append("done\n")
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
        // A torn line is ignored.
        std::fs::OpenOptions::new().append(true).open(&path).unwrap().write_all(b"2 30").unwrap();
        let (mut j, c) = Journal::resume(&path, &moves).unwrap();
        assert_eq!(c.confirmed, vec![(0, 10, 10), (1, 15, 5)]);
        assert_eq!(c.resume_point(), ResumePoint { next: 2, counts: (15, 5) });
        j.record(2, &moves[2]).unwrap();
        j.finish().unwrap();
        let c = read(&path).unwrap();
        assert!(c.done);
        assert_eq!(c.confirmed.len(), 3);
        let other = [mv(1, 1)];
        assert!(Journal::resume(&path, &other)
            .unwrap_err()
            .to_string()
            .contains("another mission"));
    }

    #[test]
    fn rejects_gaps_and_junk() {
        let p = Path::new("j");
        let h = header(&[mv(1, 1), mv(2, 2)]);
        assert!(parse(&format!("{h}1 2 2\n"), p).is_err());
        assert!(parse(&format!("{h}0 1\n"), p).is_err());
        assert!(parse("hello\n", p).is_err());
        assert!(parse("", p).is_err());
        assert_eq!(parse(&format!("{h}0 1 1\n"), p).unwrap().confirmed, vec![(0, 1, 1)]);
    }
}
