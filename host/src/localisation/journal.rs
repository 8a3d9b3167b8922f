//! The journal of a localized mission (`isoc send --localize --journal`): what a resumed run
//! needs to go on from where the robot stands, without carrying it back to the start.
//!
//! # Format (version 1)
//! ```text
//! isoc-localized-journal 1 corners=414 id=5f0c1d2e3a4b5c6d *5e2f9938
//! stop 12 4292 4290 <state> *93f8d7ef
//! mark 1023.4 870.1 *d1160bc5
//! done *102de0ab
//! ```
//! Lines as in the open-loop journal (`crate::journal`): each `<entry> *<crc32>`, written and
//! `fsync`ed before the robot moves on, so only the end of the file can be torn (and is cut off
//! when read); a damaged line before the end is refused. The entries:
//! - the header: the plan's corner count and an FNV-1a 64 hash of their coordinates (`id`), so
//!   a journal is never resumed against another plan;
//! - `stop <corner> <left> <right> <state>`: after a stop's readings, driving to plan corner
//!   `corner`, the counters at `(left, right)` and the filter's whole state
//!   ([`super::filter::FilterState`]: the 5 means, the 25 covariance entries, the noise scale);
//! - `mark <x> <y>`: a point (mm) where the sensors saw an obstacle the map lacks;
//! - `done`: the mission completed.
//!
//! A resumed run reads the counters: what they moved since the last `stop` is the travel of
//! the move that was on its way (braked by Ctrl-C, or finished on its own after a crash), and
//! the filter predicts it before the first reading.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crc::{Crc, CRC_32_ISO_HDLC};

use super::filter::FilterState;

/// The format version this code writes and reads.
pub const LOCALIZED_JOURNAL_VERSION: u32 = 1;

const LINE_CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);
const CHECKSUM_MARK: &str = " *";

/// Why a journal could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LocalizedJournalError {
    /// Reading or writing failed.
    #[error("journal '{path}': {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Not a journal of this plan, or damaged.
    #[error("journal '{path}': {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The identity of a plan's corners: FNV-1a 64 over their count and coordinates' bits.
pub fn plan_id(corners: &[(f64, f64)]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(corners.len() as u64);
    for &(x, y) in corners {
        eat(x.to_bits());
        eat(y.to_bits());
    }
    h
}

fn line(entry: &str) -> String {
    format!("{entry}{CHECKSUM_MARK}{:08x}\n", LINE_CRC.checksum(entry.as_bytes()))
}

fn entry(line: &str) -> Option<&str> {
    let (entry, sum) = line.rsplit_once(CHECKSUM_MARK)?;
    let sum = u32::from_str_radix(sum, 16).ok().filter(|_| sum.len() == 8)?;
    (LINE_CRC.checksum(entry.as_bytes()) == sum).then_some(entry)
}

fn header(corners: &[(f64, f64)]) -> String {
    format!(
        "isoc-localized-journal {LOCALIZED_JOURNAL_VERSION} corners={} id={:016x}",
        corners.len(),
        plan_id(corners)
    )
}

/// Where a localized journal leaves the mission.
#[derive(Clone, Debug, PartialEq)]
pub struct ResumeState {
    /// The plan corner being driven to at the last stop.
    pub corner: usize,
    /// The counters at the last stop.
    pub counts: (i32, i32),
    /// The filter after it.
    pub filter: FilterState,
    /// The obstacles marked so far (mm).
    pub marks: Vec<(f64, f64)>,
    /// The journal says the mission completed.
    pub done: bool,
}

/// Read a localized journal of the plan `corners` (see the module notes): `None` when it holds
/// no stop yet (nothing was driven).
pub fn read(
    path: &Path,
    corners: &[(f64, f64)],
) -> Result<Option<ResumeState>, LocalizedJournalError> {
    let invalid = |message: String| LocalizedJournalError::Invalid { path: path.into(), message };
    let text = std::fs::read(path)
        .map_err(|source| LocalizedJournalError::Io { path: path.into(), source })?;
    let text = String::from_utf8_lossy(&text);
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut entries = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        match l.strip_suffix('\n').and_then(entry) {
            Some(e) => entries.push(e),
            // The torn tail: the last line, cut or damaged.
            None if k + 1 == lines.len() => break,
            None => {
                return Err(invalid(format!(
                    "line {} is damaged and is not the last: the file was altered; it cannot be resumed",
                    k + 1
                )))
            }
        }
    }
    let Some((&head, rest)) = entries.split_first() else {
        return Err(invalid("no whole header: not a localized journal".into()));
    };
    if head != header(corners) {
        return Err(invalid(format!(
            "it is the journal of another plan or format ('{head}', this plan: '{}')",
            header(corners)
        )));
    }
    let mut state: Option<ResumeState> = None;
    let mut marks = Vec::new();
    let mut done = false;
    for (k, e) in rest.iter().enumerate() {
        let bad = || invalid(format!("line {}: cannot read '{e}'", k + 2));
        let mut f = e.split(' ');
        match f.next() {
            Some("stop") => {
                let v: Vec<&str> = f.collect();
                let num = |i: usize| v.get(i).and_then(|s| s.parse::<f64>().ok());
                let corner = v.first().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
                let l = v.get(1).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
                let r = v.get(2).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
                let values: Option<Vec<f64>> = (3..v.len()).map(num).collect();
                let filter = values.and_then(|v| FilterState::from_values(&v)).ok_or_else(bad)?;
                if corner >= corners.len() {
                    return Err(bad());
                }
                state = Some(ResumeState {
                    corner,
                    counts: (l, r),
                    filter,
                    marks: Vec::new(),
                    done: false,
                });
            }
            Some("mark") => {
                let x = f.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
                let y = f.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
                marks.push((x, y));
            }
            Some("done") => done = true,
            _ => return Err(bad()),
        }
    }
    Ok(state.map(|s| ResumeState { marks, done, ..s }))
}

/// An open localized journal, appended to.
pub struct LocalizedJournal {
    file: File,
    path: PathBuf,
}

impl LocalizedJournal {
    /// Create the journal of `corners` at `path` (a file that exists is not overwritten).
    pub fn create(path: &Path, corners: &[(f64, f64)]) -> Result<Self, LocalizedJournalError> {
        let io = |source| LocalizedJournalError::Io { path: path.into(), source };
        let file = OpenOptions::new().write(true).create_new(true).open(path).map_err(io)?;
        let mut j = Self { file, path: path.into() };
        j.append(&header(corners))?;
        Ok(j)
    }

    /// Open the journal at `path` to go on with it (the torn tail, if any, stays: the reader
    /// skips a damaged last line only, so it is cut off first).
    pub fn resume(path: &Path) -> Result<Self, LocalizedJournalError> {
        let io = |source| LocalizedJournalError::Io { path: path.into(), source };
        let bytes = std::fs::read(path).map_err(io)?;
        // Cut a torn tail: everything after the last whole line.
        let text = String::from_utf8_lossy(&bytes);
        let mut keep = 0;
        for l in text.split_inclusive('\n') {
            if l.strip_suffix('\n').and_then(entry).is_none() {
                break;
            }
            keep += l.len();
        }
        let file = OpenOptions::new().write(true).open(path).map_err(io)?;
        file.set_len(keep as u64).map_err(io)?;
        file.sync_all().map_err(io)?;
        let file = OpenOptions::new().append(true).open(path).map_err(io)?;
        Ok(Self { file, path: path.into() })
    }

    fn append(&mut self, e: &str) -> Result<(), LocalizedJournalError> {
        let io = |source| LocalizedJournalError::Io { path: self.path.clone(), source };
        self.file.write_all(line(e).as_bytes()).map_err(io)?;
        self.file.sync_data().map_err(io)
    }

    /// A stop: driving to plan corner `corner`, counters `counts`, the filter `state`.
    pub fn stop(
        &mut self,
        corner: usize,
        counts: (i32, i32),
        state: &FilterState,
    ) -> Result<(), LocalizedJournalError> {
        let values: Vec<String> = state.values().iter().map(|v| format!("{v:e}")).collect();
        self.append(&format!("stop {corner} {} {} {}", counts.0, counts.1, values.join(" ")))
    }

    /// Obstacles marked at `points` (mm).
    pub fn marks(&mut self, points: &[(f64, f64)]) -> Result<(), LocalizedJournalError> {
        for &(x, y) in points {
            self.append(&format!("mark {x:e} {y:e}"))?;
        }
        Ok(())
    }

    /// The mission completed.
    pub fn done(&mut self) -> Result<(), LocalizedJournalError> {
        self.append("done")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> FilterState {
        let v: Vec<f64> = (0..31).map(|i| f64::from(i) * 0.37 + 1.0).collect();
        FilterState::from_values(&v).expect("31 values")
    }

    #[test]
    fn a_journal_reads_back_what_was_written_and_survives_a_torn_tail() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("j");
        let corners = [(0.0, 0.0), (100.0, 0.0), (100.0, 50.5)];
        let mut j = LocalizedJournal::create(&p, &corners).unwrap();
        assert!(LocalizedJournal::create(&p, &corners).is_err(), "never overwritten");
        assert_eq!(read(&p, &corners).unwrap(), None);
        j.stop(1, (10, -3), &state()).unwrap();
        j.marks(&[(12.5, 7.25)]).unwrap();
        j.stop(2, (400, 397), &state()).unwrap();
        drop(j);
        // A line cut short at the end: ignored, and cut off on resuming.
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"stop 2 5").unwrap();
        let s = read(&p, &corners).unwrap().expect("a stop");
        assert_eq!((s.corner, s.counts, s.done), (2, (400, 397), false));
        assert_eq!(s.filter, state());
        assert_eq!(s.marks, vec![(12.5, 7.25)]);
        LocalizedJournal::resume(&p).unwrap().done().unwrap();
        assert!(read(&p, &corners).unwrap().unwrap().done);
        // Another plan's journal is refused.
        let e = read(&p, &corners[..2]).unwrap_err().to_string();
        assert!(e.contains("another plan"), "{e}");
    }
}
