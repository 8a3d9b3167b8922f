//! Output files: never one of the inputs, never two outputs in one file.
//!
//! `isoc plan m.png -o m.png` once overwrote the map. Every command checks the files it will
//! write against the files it reads (the map, a YAML map's image, the plan being read) before it
//! writes anything. Two paths name the same file when they reach the same inode (hard links and
//! symbolic links included); a file that does not exist yet is compared by its absolute path.

use std::path::{Path, PathBuf};

use crate::error::Error;

pub use isoc_files::safe_write;

/// One file a command reads.
#[derive(Clone, Debug)]
pub struct Input {
    /// What it is, for the message ("the map", "the map's image", "the plan").
    pub what: &'static str,
    /// The path.
    pub path: PathBuf,
}

/// One file a command writes.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    /// The option that names it ("-o", "--svg", "--png").
    pub option: &'static str,
    /// The path.
    pub path: &'a Path,
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Identity {
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(p: &Path) -> Identity {
    use std::os::unix::fs::MetadataExt as _;
    if let Ok(m) = std::fs::metadata(p) {
        return Identity::Inode(m.dev(), m.ino());
    }
    // Not there (yet): the absolute path, its directory resolved where it exists.
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    match (abs.parent(), abs.file_name()) {
        (Some(dir), Some(name)) => match std::fs::canonicalize(dir) {
            Ok(d) => Identity::Path(d.join(name)),
            Err(_) => Identity::Path(abs),
        },
        _ => Identity::Path(abs),
    }
}

/// Refuses `outputs` that name one of `inputs` or each other (exit code 2, nothing written).
pub fn refuse_clashes(inputs: &[Input], outputs: &[Output]) -> Result<(), Error> {
    let ins: Vec<(Identity, &Input)> = inputs.iter().map(|i| (identity(&i.path), i)).collect();
    let mut outs: Vec<(Identity, &Output)> = Vec::new();
    for o in outputs {
        let id = identity(o.path);
        if let Some((_, i)) = ins.iter().find(|(x, _)| *x == id) {
            return Err(Error::Usage(format!(
                "refusing to write {} '{}': it is {} '{}', which is read, not written; choose another file",
                o.option,
                o.path.display(),
                i.what,
                i.path.display()
            )));
        }
        if let Some((_, p)) = outs.iter().find(|(x, _)| *x == id) {
            return Err(Error::Usage(format!(
                "{} '{}' and {} '{}' name the same file; give each output its own",
                p.option,
                p.path.display(),
                o.option,
                o.path.display()
            )));
        }
        outs.push((id, o));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_and_duplicates_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let map = dir.path().join("m.png");
        std::fs::write(&map, b"x").unwrap();
        let inputs = [Input { what: "the map", path: map.clone() }];
        let same = dir.path().join("./m.png");
        let e = refuse_clashes(&inputs, &[Output { option: "--png", path: &same }]).unwrap_err();
        assert!(
            e.to_string().contains("refusing to write --png") && e.to_string().contains("the map")
        );
        // A symbolic link to the map is the map.
        let link = dir.path().join("link.png");
        std::os::unix::fs::symlink(&map, &link).unwrap();
        assert!(refuse_clashes(&inputs, &[Output { option: "-o", path: &link }]).is_err());
        // Two outputs in one new file.
        let a = dir.path().join("out.svg");
        let b = dir.path().join("sub/../out.svg");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        let e = refuse_clashes(
            &inputs,
            &[Output { option: "--svg", path: &a }, Output { option: "--png", path: &b }],
        )
        .unwrap_err();
        assert!(e.to_string().contains("name the same file"), "{e}");
        // Distinct new files pass.
        let c = dir.path().join("out.png");
        refuse_clashes(
            &inputs,
            &[Output { option: "--svg", path: &a }, Output { option: "--png", path: &c }],
        )
        .unwrap();
    }
}
