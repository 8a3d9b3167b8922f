//! Every bad input of `isoc plan` (and the outputs of `bench`) exits non-zero with its message
//! before any work, and leaves every input as it was: widths without a unit or too narrow,
//! outputs naming an input, maps that are not regular files, files and images larger than the
//! planner supports. A watchdog turns a hang into a failure (no timing is asserted).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use image::{GrayImage, Luma};

/// Generous: a case that is refused at once takes milliseconds; one that hangs (a FIFO opened
/// for reading) or reads /dev/zero until memory runs out would never end.
const WATCHDOG: Duration = Duration::from_secs(120);

fn isoc(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_isoc"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run isoc");
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed() > WATCHDOG {
            let _ = child.kill();
            panic!("isoc {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn refused(args: &[&str], code: i32, needles: &[&str]) {
    let o = isoc(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in: {err}");
    }
    assert!(o.stdout.is_empty(), "{args:?} printed {:?}", String::from_utf8_lossy(&o.stdout));
}

/// The bytes of every file in `dir` (recursively not needed: flat test folders).
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    v.sort();
    v
}

fn room(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let img = GrayImage::from_fn(120, 80, |x, y| {
        Luma([if (2..118).contains(&x) && (2..78).contains(&y) { 255 } else { 0 }])
    });
    let png = dir.join("room.png");
    img.save(&png).unwrap();
    img.save(dir.join("room.pgm")).unwrap();
    let yaml = dir.join("room.yaml");
    std::fs::write(&yaml, "image: room.pgm\nresolution: 0.01\norigin: [0, 0, 0]\n").unwrap();
    (png, dir.join("room.pgm"), yaml)
}

#[test]
fn robot_widths_need_a_unit_and_room() {
    let dir = tempfile::tempdir().unwrap();
    let (png, _, _) = room(dir.path());
    let before = snapshot(dir.path());
    let m = png.to_str().unwrap();
    refused(&["plan", m, "-w", "0.35"], 2, &["'0.35' has no unit", "0.35px", "0.35mm", "0.35m"]);
    refused(&["plan", m, "-w", "17"], 2, &["no unit", "17px"]);
    refused(&["plan", m, "-w", "0.35px"], 2, &["0.35 px is under the 2 px"]);
    refused(&["plan", m, "-w", "1e-30m"], 2, &["under the 2 px", "another unit"]);
    refused(&["plan", m, "-w", "1e-30px"], 2, &["under the 2 px"]);
    // bench reports the map as a row with the reason, and says it failed.
    let o = isoc(&["bench", m, "-w", "0.5px", "-a", "inertia"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("failed: robot width 0.5 px is under the 2 px")
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 1 maps could not be benchmarked"));
    assert_eq!(snapshot(dir.path()), before);
}

#[test]
fn outputs_never_name_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let (png, pgm, yaml) = room(dir.path());
    let plan = dir.path().join("p.json");
    let o = isoc(&["plan", png.to_str().unwrap(), "-w", "17px", "-o", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let before = snapshot(dir.path());
    let (m, y) = (png.to_str().unwrap(), yaml.to_str().unwrap());
    let same_map = dir.path().join("./room.png");
    for opt in ["-o", "--svg", "--png"] {
        refused(&["plan", m, "-w", "17px", opt, m], 2, &["refusing to write", "the map '"]);
        refused(&["plan", m, "-w", "17px", opt, same_map.to_str().unwrap()], 2, &["the map"]);
        refused(&["plan", y, "-w", "0.17m", opt, pgm.to_str().unwrap()], 2, &["the map's image"]);
        refused(&["plan", y, "-w", "0.17m", opt, y], 2, &["the map '"]);
    }
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink(&png, &link).unwrap();
    refused(
        &["plan", m, "-w", "17px", "--png", link.to_str().unwrap()],
        2,
        &["refusing to write --png"],
    );
    let twice = dir.path().join("x.svg");
    let t = twice.to_str().unwrap();
    refused(&["plan", m, "-w", "17px", "--svg", t, "--png", t], 2, &["name the same file"]);
    refused(&["bench", m, "-w", "17px", "-o", m], 2, &["refusing to write -o"]);
    refused(
        &["export", plan.to_str().unwrap(), "-f", "csv", "-o", plan.to_str().unwrap()],
        2,
        &["the plan"],
    );
    std::fs::remove_file(&link).unwrap();
    assert_eq!(snapshot(dir.path()), before, "an input changed");
    assert!(!twice.exists());
}

#[test]
fn only_regular_files_are_read_as_maps() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    refused(
        &["plan", "/dev/zero", "-w", "17px"],
        2,
        &["'/dev/zero': it is a device, not a regular file"],
    );
    refused(&["plan", d.to_str().unwrap(), "-w", "17px"], 2, &["it is a directory"]);
    let fifo = d.join("fifo.png");
    let ok = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo").success();
    assert!(ok, "mkfifo failed");
    refused(&["plan", fifo.to_str().unwrap(), "-w", "17px"], 2, &["it is a FIFO"]);
    let yaml = d.join("zero.yaml");
    std::fs::write(&yaml, "image: /dev/zero\nresolution: 0.05\n").unwrap();
    refused(&["plan", yaml.to_str().unwrap(), "-w", "17px"], 2, &["'/dev/zero': it is a device"]);
    std::fs::write(&yaml, format!("image: {}\nresolution: 0.05\n", fifo.display())).unwrap();
    refused(&["plan", yaml.to_str().unwrap(), "-w", "17px"], 2, &["it is a FIFO"]);
    // bench goes on past them: each is a row with its error.
    let o = isoc(&[
        "bench",
        "/dev/zero",
        fifo.to_str().unwrap(),
        "-w",
        "17px",
        "--format",
        "csv",
        "-a",
        "inertia",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let csv = String::from_utf8_lossy(&o.stdout);
    assert!(csv.contains("it is a device") && csv.contains("it is a FIFO"), "{csv}");
}

#[test]
fn sizes_are_checked_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    // A PNG whose header says 12000 x 12000 px (the planner supports 8192): refused by its
    // header, before its pixels (566 MB decoded) are read.
    let big = dir.path().join("big.png");
    let mut enc = Vec::new();
    let mut e = png::Encoder::new(&mut enc, 12_000, 12_000);
    e.set_color(png::ColorType::Grayscale);
    let mut w = e.write_header().unwrap();
    // One IDAT chunk of an empty zlib stream: a decoder reads the header and stops at the data.
    w.write_chunk(png::chunk::IDAT, &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]).unwrap();
    drop(w);
    std::fs::write(&big, &enc).unwrap();
    refused(
        &["plan", big.to_str().unwrap(), "-w", "17px"],
        2,
        &["12000 x 12000 px, larger than the planner supports (8192 x 8192 px)"],
    );
    // A file larger than any supported map can be (sparse: no disk used).
    let huge = dir.path().join("huge.pgm");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(isoc_host::maps::MAX_MAP_FILE_BYTES + 1).unwrap();
    refused(
        &["plan", huge.to_str().unwrap(), "-w", "17px"],
        2,
        &["more than a map the planner supports can need"],
    );
}
