//! Output files that never lose an older file: every output is written to a temporary file in
//! its own directory, `fsync`ed, and only then renamed over the destination (and the directory
//! `fsync`ed), so a full disk, a crash or a failed render leaves the old file as it was.
//!
//! A command with several outputs (`isoc plan -o plan.json --svg plan.svg --png plan.png`)
//! writes them all or none ([`write_all_or_none`]): every destination is staged (its directory
//! checked, the temporary written and synced) before any is renamed into place; a failure while
//! staging removes every temporary and names the output that failed, and nothing is replaced.
//! Only a failing rename after that (the directory made read-only meanwhile) can leave some
//! written: the error then names each one that was.

use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Distinguishes the temporaries of one process.
static SEQUENCE: AtomicU32 = AtomicU32::new(0);

/// Attempts at a fresh temporary name before giving up (another process holds each one).
const NAME_ATTEMPTS: u32 = 16;

/// One output to write: the option that names it, its path and its contents.
#[derive(Clone, Copy, Debug)]
pub struct Contents<'a> {
    /// The option that names it ("-o", "--svg", "--png").
    pub option: &'static str,
    /// The destination.
    pub path: &'a Path,
    /// The bytes.
    pub bytes: &'a [u8],
}

/// Why outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Staging an output failed: nothing was replaced.
    #[error("cannot write {option} '{}': {source}; no output was written{}", path.display(), kept(path))]
    Staging {
        /// The option of the output.
        option: &'static str,
        /// Its destination.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// Renaming an output into place failed after all were staged.
    #[error(
        "cannot write {option} '{}': {source}{}",
        path.display(),
        match written.is_empty() {
            true => "; no output was written".to_string(),
            false => format!("; written: {}", written.join(", ")),
        }
    )]
    Rename {
        /// The option of the output.
        option: &'static str,
        /// Its destination.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
        /// The outputs already in place (`option 'path'`).
        written: Vec<String>,
    },
}

impl WriteError {
    /// The destination that failed.
    pub fn path(&self) -> &Path {
        match self {
            WriteError::Staging { path, .. } | WriteError::Rename { path, .. } => path,
        }
    }
}

fn kept(path: &Path) -> &'static str {
    if path.exists() {
        " (the existing file is unchanged)"
    } else {
        ""
    }
}

/// A temporary written and synced beside its destination.
struct Staged<'a> {
    out: Contents<'a>,
    tmp: PathBuf,
}

impl Drop for Staged<'_> {
    fn drop(&mut self) {
        // Renamed: the temporary no longer exists and this fails harmlessly.
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// The directory a destination lives in (`.` for a bare file name).
fn directory(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn stage<'a>(out: Contents<'a>) -> Result<Staged<'a>, std::io::Error> {
    let dir = directory(out.path);
    if std::fs::metadata(out.path).is_ok_and(|m| m.is_dir()) {
        return Err(std::io::Error::other("it is a directory"));
    }
    let name = out.path.file_name().ok_or_else(|| std::io::Error::other("no file name"))?;
    let mut last = None;
    for _ in 0..NAME_ATTEMPTS {
        let n = SEQUENCE.fetch_add(1, Ordering::Relaxed);
        let tmp =
            dir.join(format!(".{}.isoc-{}-{n}.tmp", name.to_string_lossy(), std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => {
                let staged = Staged { out, tmp };
                write_synced(file, out.bytes)?;
                return Ok(staged);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no temporary file name is free")))
}

fn write_synced(mut file: File, bytes: &[u8]) -> Result<(), std::io::Error> {
    file.write_all(bytes)?;
    file.sync_all()
}

/// `fsync` of a directory, so that a rename in it survives a power loss.
fn sync_dir(dir: &Path) -> Result<(), std::io::Error> {
    File::open(dir)?.sync_all()
}

/// Writes every output or none (see the module docs).
pub fn write_all_or_none(outputs: &[Contents]) -> Result<(), WriteError> {
    let mut staged = Vec::with_capacity(outputs.len());
    for &out in outputs {
        match stage(out) {
            Ok(s) => staged.push(s),
            // Dropping `staged` removes the temporaries written so far.
            Err(source) => {
                return Err(WriteError::Staging {
                    option: out.option,
                    path: out.path.to_path_buf(),
                    source,
                })
            }
        }
    }
    let mut written = Vec::new();
    for s in &staged {
        let path = s.out.path;
        let renamed = std::fs::rename(&s.tmp, path).and_then(|()| sync_dir(directory(path)));
        if let Err(source) = renamed {
            return Err(WriteError::Rename {
                option: s.out.option,
                path: path.to_path_buf(),
                source,
                written,
            });
        }
        written.push(format!("{} '{}'", s.out.option, path.display()));
    }
    Ok(())
}

/// Writes one output safely (see the module docs).
pub fn write(option: &'static str, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_all_or_none(&[Contents { option, path, bytes }])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn replaces_and_creates() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("plan.json");
        write("-o", &p, b"old").unwrap();
        write("-o", &p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert!(leftovers(dir.path()).is_empty());
    }

    #[test]
    fn one_bad_destination_writes_none() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("ok.json");
        std::fs::write(&ok, b"old plan").unwrap();
        let bad = Path::new("/nonexistent/p.png");
        let e = write_all_or_none(&[
            Contents { option: "-o", path: &ok, bytes: b"new plan" },
            Contents { option: "--png", path: bad, bytes: b"png" },
        ])
        .unwrap_err();
        assert!(matches!(e, WriteError::Staging { option: "--png", .. }), "{e}");
        assert!(e.to_string().contains("no output was written"), "{e}");
        assert_eq!(std::fs::read(&ok).unwrap(), b"old plan");
        assert!(leftovers(dir.path()).is_empty());
        // A directory in the way is refused the same way.
        let e = write("-o", dir.path(), b"x").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
}
