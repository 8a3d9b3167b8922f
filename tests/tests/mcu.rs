//! The core on Cortex-M: `scripts/mcu.sh` builds the bare-metal images (embedded/) for the
//! Cortex-M4F and the Cortex-M3, runs them under QEMU, and this test compares every plan with
//! the host's plan of the same map (the same core on x86_64, `isoc plan`'s reader, workspace
//! and parameters: robot 17 px, defaults): the same waypoints to the bit (count and FNV-1a
//! hash), the same length (`stats.length_px` as `isoc plan` writes it, and the `f32` bits), or
//! it fails. It also reads every core function's stack frame from the images (`.stack_sizes`,
//! `-Z emit-stack-sizes`) against [`FRAME_BUDGET`], and the STM32F405 link budget.
//!
//! The set-up is `scripts/mcu-setup.sh` (Debian's rustc-web, cargo-web, rust-web-src, lld,
//! binutils-arm-none-eabi, qemu-system-arm), which `scripts/check.sh` and `mcu.sh` run; without
//! those packages this test fails and says so.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use isoc_core::plan::{LegKind, PlanParams, Waypoint};
use isoc_e2e::root;
use isoc_host::maps;
use isoc_host::planfile::round_to;
use isoc_host::planner::plan_map;
use object::{Object, ObjectSection, ObjectSymbol};

/// The targets and maps `mcu.sh` runs by default: every map the images plan.
const TARGETS: [&str; 2] = ["thumbv7em-none-eabihf", "thumbv7m-none-eabi"];
const MAPS: [&str; 4] =
    ["02_001__120x222", "02_002__288x288", "02_003__300x300", "03_001__640x640"];
/// The runs this test leaves out unless `ISOC_MCU_FULL=1` (`mcu.sh --skip-run`): the Cortex-M3's
/// plan of 03_001, the longest run (about 100 s), whose plan the M4F's run of the same map and the
/// M3's runs of the other maps already pin to the host's. The images are still built (their stack
/// frames are checked). The full set is the slow job of embedded/README.md.
const SLOW_RUNS: [(&str, &str); 1] = [("thumbv7m-none-eabi", "03_001__640x640")];

/// `true` when every run is asked for (`ISOC_MCU_FULL=1`).
fn full() -> bool {
    std::env::var_os("ISOC_MCU_FULL").is_some_and(|v| v == "1")
}

/// `true` for a run this test leaves out (see [`SLOW_RUNS`]).
fn skipped(target: &str, map: &str) -> bool {
    !full() && SLOW_RUNS.iter().any(|&(t, m)| t == target && m == map)
}

/// The maps whose STM32F405 (128 KiB SRAM + 64 KiB CCM) link is checked: each fits, stack
/// included, or is a known misfit ([`KNOWN_F405_MISFITS`]).
const F405_MAPS: [&str; 4] =
    ["02_001__120x222", "02_002__288x288", "02_003__300x300", "03_001__640x640"];

/// Largest stack frame a core function may reserve, bytes: the planner runs in a few KiB of
/// stack beside its workspace, so every buffer larger than a few hundred bytes comes from the
/// workspace, and one frame may hold at most 1 KiB of locals (registers, points, small
/// fixed arrays). The budget is documented beside `WorkspaceLayout` (core/src/workspace.rs,
/// "Stack").
const FRAME_BUDGET: u64 = 1024;

/// Core functions known to exceed [`FRAME_BUDGET`] (on at least one target), each with what
/// fills its frame. The test reports these, fails on any other function over budget, and fails
/// on an entry that is no longer over budget anywhere (delete it then). Empty: the eight of
/// issue 25 are gone (the greedy cell step's option list, `auto`'s and `plan`'s inlined stages,
/// the router's search windows, completion's discs moved into functions of their own; the lane
/// cutters' blocked intervals, `PIECE_INTERVALS` `f64` pairs, lent from the order scratch).
const KNOWN_OVER_BUDGET: [(&str, &str); 0] = [];

/// Maps the STM32F405 layout cannot hold today, with why and what is missing (issue 25: a
/// workspace that fits the part; embedded/README.md, "What 03_001 in 192 KiB needs"). The test
/// fails on any map of [`F405_MAPS`] that does not fit and is not listed, and on a listed one
/// that fits now.
const KNOWN_F405_MISFITS: [(&str, &str); 1] = [(
    "03_001__640x640",
    "the statics (SRAM 266 832 B) exceed the 128 KiB SRAM by 135 760 B: the order scratch \
     (92 932 B, the lean scratch), the cover plane (51 200 B), the items (26 688 B) and the router \
     (26 496 B) take the most; the CCM holds the waypoints (40 032 B) and the stack (8 392 B)",
)];

/// One `mcu:` line.
#[derive(Clone, Debug)]
struct McuLine {
    target: String,
    map: String,
    fields: BTreeMap<String, String>,
}

impl McuLine {
    fn get(&self, key: &str) -> &str {
        self.fields.get(key).unwrap_or_else(|| panic!("{self:?}: no {key}"))
    }
}

/// `mcu.sh`'s output (run once for all tests of this file).
struct Run {
    lines: Vec<McuLine>,
    budget: Vec<McuLine>,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut cmd = Command::new("bash");
        cmd.arg(root().join("scripts/mcu.sh"));
        if !full() {
            let skip: Vec<String> = SLOW_RUNS.iter().map(|(t, m)| format!("{t}:{m}")).collect();
            cmd.arg("--skip-run").arg(skip.join(" "));
        }
        let out = cmd.current_dir(root()).output().expect("run scripts/mcu.sh");
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        let stderr = String::from_utf8_lossy(&out.stderr);
        eprintln!("{stdout}");
        assert!(
            out.status.success(),
            "scripts/mcu.sh failed ({}); its log:\n{stderr}\n{stdout}",
            out.status
        );
        let parse = |tag: &str| -> Vec<McuLine> {
            stdout
                .lines()
                .filter_map(|l| l.strip_prefix(tag))
                .map(|rest| {
                    let mut words = rest.split_whitespace();
                    let target = words.next().expect("target").to_string();
                    let map = words.next().expect("map").to_string();
                    let fields = words
                        .map(|w| {
                            let (k, v) = w.split_once('=').expect("key=value");
                            (k.to_string(), v.to_string())
                        })
                        .collect();
                    McuLine { target, map, fields }
                })
                .collect()
        };
        Run { lines: parse("mcu: "), budget: parse("mcu-budget: ") }
    })
}

/// The waypoint hash of `embedded/src/hash.rs`: FNV-1a (64 bit) over each waypoint's
/// `x.to_bits()` and `y.to_bits()` (little-endian) and its leg kind (0 main, 1 auxiliary).
fn waypoint_hash(path: &[Waypoint]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: u8| {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    for w in path {
        w.p.x.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
        w.p.y.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
        eat(match w.leg {
            LegKind::Main => 0,
            LegKind::Auxiliary => 1,
        });
    }
    h
}

/// The image's own output for `target` and `map` (written by `mcu.sh`).
fn image_output(target: &str, map: &str) -> String {
    let p = root().join("embedded/target/mcu").join(target).join(format!("{map}.txt"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The value of `key=` in `text`.
fn word<'a>(text: &'a str, key: &str) -> &'a str {
    let k = format!("{key}=");
    text.split_whitespace()
        .find_map(|w| w.strip_prefix(k.as_str()))
        .unwrap_or_else(|| panic!("no {key} in {text}"))
}

#[test]
fn cortex_m_plans_are_the_host_plans() {
    let run = run();
    for target in TARGETS {
        for map in MAPS {
            if skipped(target, map) {
                let ran = run.lines.iter().any(|l| l.target == target && l.map == map);
                assert!(!ran, "{target} {map}: run although --skip-run left it out");
                eprintln!("{target} {map}: not run (SLOW_RUNS; ISOC_MCU_FULL=1 runs it)");
                continue;
            }
            let line = run
                .lines
                .iter()
                .find(|l| l.target == target && l.map == map)
                .unwrap_or_else(|| panic!("no mcu line for {target} {map}"));
            let m = maps::load(&root().join("maps").join(format!("{map}.png"))).unwrap();
            let params = PlanParams { robot_width_px: 17.0, ..PlanParams::default() };
            let host = plan_map(&m, &params).unwrap();
            assert_eq!(host.replans, 0, "{map}: the host planned again for room");
            let len = host.summary.stats.length_px;
            let want_len = round_to(f64::from(len), 2).to_string();
            let want_hash = format!("{:016x}", waypoint_hash(&host.waypoints));
            assert_eq!(line.get("length_px"), want_len, "{target} {map}: length_px");
            assert_eq!(
                line.get("waypoints"),
                host.waypoints.len().to_string(),
                "{target} {map}: waypoints"
            );
            assert_eq!(line.get("hash"), want_hash, "{target} {map}: waypoint hash");
            let out = image_output(target, map);
            assert_eq!(
                word(&out, "length_bits"),
                format!("{:#010x}", len.to_bits()),
                "{target} {map}: length bits"
            );
            for key in ["flash", "ram", "stack", "instructions"] {
                let v: u64 = line.get(key).parse().unwrap();
                assert!(v > 0, "{target} {map}: {key}={v}");
            }
            eprintln!(
                "{target} {map}: identical to the host ({} waypoints, {} px, hash {want_hash})",
                host.waypoints.len(),
                want_len
            );
        }
    }
}

#[test]
fn stm32f405_holds_each_map_or_says_what_is_missing() {
    let run = run();
    for map in F405_MAPS {
        let line = run
            .budget
            .iter()
            .find(|l| l.map == map)
            .unwrap_or_else(|| panic!("no mcu-budget line for {map}"));
        let fits = line.get("fits") == "yes";
        match KNOWN_F405_MISFITS.iter().find(|(m, _)| *m == map) {
            Some((_, why)) => {
                assert!(!fits, "{map} fits the STM32F405 now: delete it from KNOWN_F405_MISFITS");
                eprintln!(
                    "KNOWN, needs the core fix: {map} does not fit the STM32F405: {why} ({line:?})"
                );
            }
            None => assert!(fits, "{map} does not fit the STM32F405: {line:?}"),
        }
    }
}

/// `(function, frame bytes)` of every function in the `.stack_sizes` section of `elf`.
fn stack_sizes(elf: &Path) -> Vec<(String, u64)> {
    let data = std::fs::read(elf).unwrap_or_else(|e| panic!("{}: {e}", elf.display()));
    let file = object::File::parse(&*data).expect("ELF");
    let section = file.section_by_name(".stack_sizes").expect(".stack_sizes section");
    let bytes = section.data().unwrap();
    let mut names = BTreeMap::new();
    for s in file.symbols() {
        if s.kind() == object::SymbolKind::Text {
            if let Ok(n) = s.name() {
                // Thumb function addresses carry bit 0.
                // `{:#}`: without the hash (legacy) or the crate disambiguators (v0 mangling)
                names.insert(s.address() & !1, format!("{:#}", rustc_demangle::demangle(n)));
            }
        }
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i + 4 <= bytes.len() {
        let addr = u64::from(u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()));
        i += 4;
        let (mut size, mut shift) = (0u64, 0);
        loop {
            let b = bytes[i];
            i += 1;
            size |= u64::from(b & 0x7f) << shift;
            shift += 7;
            if b & 0x80 == 0 {
                break;
            }
        }
        let name = names.get(&(addr & !1)).cloned().unwrap_or_else(|| format!("{addr:#x}"));
        out.push((name, size));
    }
    out
}

#[test]
fn core_stack_frames_within_budget() {
    run();
    let mut over: BTreeMap<String, u64> = BTreeMap::new();
    let mut core_functions = 0;
    for target in TARGETS {
        let dir: PathBuf = root().join("embedded/target/mcu").join(target);
        for map in MAPS {
            let elf = dir.join(format!("{map}.mps2.elf"));
            for (name, size) in stack_sizes(&elf) {
                if !name.contains("isoc_core::") {
                    continue;
                }
                core_functions += 1;
                if size > FRAME_BUDGET {
                    let e = over.entry(format!("{target} {name}")).or_default();
                    *e = (*e).max(size);
                }
            }
        }
    }
    assert!(core_functions > 20, "only {core_functions} core functions in .stack_sizes");
    let mut unexpected = Vec::new();
    for (key, size) in &over {
        let name = key.split_once(' ').unwrap().1;
        match KNOWN_OVER_BUDGET.iter().find(|(k, _)| name.contains(k)) {
            Some((_, fix)) => eprintln!(
                "KNOWN, needs the core fix: {key}: frame {size} bytes > budget {FRAME_BUDGET} ({fix})"
            ),
            None => unexpected.push(format!("{key}: frame {size} bytes > budget {FRAME_BUDGET}")),
        }
    }
    for (known, _) in KNOWN_OVER_BUDGET {
        assert!(
            over.keys().any(|k| k.contains(known)),
            "{known} is within the {FRAME_BUDGET}-byte budget now: delete it from KNOWN_OVER_BUDGET"
        );
    }
    assert!(unexpected.is_empty(), "core stack frames over budget:\n{}", unexpected.join("\n"));
}

/// QEMU serving the `serve` image's UART0 on the slave side of a pty pair (`-chardev serial`);
/// the test talks on the master side. Killed when dropped.
struct ServeImage {
    child: std::process::Child,
    master: serialport::TTYPort,
    /// Kept open for the whole run (a pty whose last slave handle closes reads as hung up).
    _slave: serialport::TTYPort,
}

impl ServeImage {
    fn start() -> ServeImage {
        use std::io::{BufRead, BufReader};
        let elf = root().join("embedded/target/mcu/thumbv7em-none-eabihf/serve.mps2.elf");
        assert!(elf.is_file(), "{} missing (scripts/mcu.sh builds it)", elf.display());
        use serialport::SerialPort as _;
        let (master, slave) = serialport::TTYPort::pair().expect("pty pair");
        let name = slave.name().expect("the slave's name");
        let mut child = Command::new("qemu-system-arm")
            .args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(["-chardev", &format!("serial,id=uart0,path={name}"), "-serial", "chardev:uart0"])
            .arg("-kernel")
            .arg(&elf)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("qemu-system-arm");
        // the image's semihosting output (and a panic message, if any) and QEMU's own words
        let stdout = child.stdout.take().unwrap();
        let stderr = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            BufReader::new(stdout)
                .lines()
                .for_each(|l| eprintln!("qemu: {}", l.unwrap_or_default()))
        });
        std::thread::spawn(move || {
            BufReader::new(stderr)
                .lines()
                .for_each(|l| eprintln!("qemu: {}", l.unwrap_or_default()))
        });
        ServeImage { child, master, _slave: slave }
    }
}

impl Drop for ServeImage {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A line-by-line client of a serial port.
struct Client<'a> {
    port: &'a mut serialport::TTYPort,
    buf: Vec<u8>,
}

impl Client<'_> {
    /// Sends `line` (with `\n`) and returns the reply line (without its end), waiting at most
    /// `limit`.
    fn cmd(&mut self, line: &[u8], limit: std::time::Duration) -> String {
        use std::io::{Read, Write};
        self.port.write_all(line).unwrap();
        self.port.write_all(b"\n").unwrap();
        let t0 = std::time::Instant::now();
        loop {
            if let Some(i) = self.buf.iter().position(|&b| b == b'\n') {
                let line: Vec<u8> = self.buf.drain(..=i).collect();
                return String::from_utf8_lossy(&line).trim_end().to_string();
            }
            assert!(
                t0.elapsed() < limit,
                "no reply within {limit:?} to {}",
                String::from_utf8_lossy(line)
            );
            let mut b = [0u8; 512];
            match self.port.read(&mut b) {
                Ok(n) => self.buf.extend_from_slice(&b[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) => panic!("serial read: {e}"),
            }
        }
    }
}

#[test]
fn the_mcu_plans_a_map_sent_over_its_uart_as_the_host_does() {
    use khepera_protocol::frame::{
        encode_q_line, packed_len, parse_q_frame_reply, set_cell, Body, Envelope, FrameStatus,
        MapFrames, MapHeader, MissionAssembler, PlanRead, WireMove, MAX_Q_LINE,
    };
    use khepera_sim::onboard::planner::{plan_and_compile, PlannerBuffers};
    use khepera_sim::onboard::MAX_MOVES;
    use std::time::Duration;

    run();
    const MAP: &str = "02_001__120x222";
    const MM_PER_PX: f32 = 7.65;
    let m = maps::load(&root().join("maps").join(format!("{MAP}.png"))).unwrap();
    let (w, h) = (m.width() as u16, m.height() as u16);
    let mut bits = vec![0u8; packed_len(w, h)];
    for y in 0..h {
        for x in 0..w {
            set_cell(&mut bits, w, x, y, !m.is_free(i64::from(x), i64::from(y)));
        }
    }
    // `isoc plan`'s start, given explicitly as the map header carries it
    let default = plan_map(&m, &PlanParams::default()).unwrap();
    let (sx, sy) = default.summary.start.pixel();
    let header = MapHeader {
        map_id: 15,
        width: w,
        height: h,
        resolution_mm: MM_PER_PX,
        robot_width_mm: 17.0 * MM_PER_PX,
        start_x: sx as u16,
        start_y: sy as u16,
        start_heading_rad: 0.0,
    };
    // the host: the same firmware function on x86_64, with the drive the robot's firmware uses
    let drive = khepera_sim::FirmwareConfig::default().drive.to_drive_config();
    let mut buffers = PlannerBuffers::new();
    let mut want = vec![WireMove::default(); MAX_MOVES];
    let (_, n) =
        plan_and_compile(&header, &bits, &mut buffers.memory(), &drive, &mut want).unwrap();
    want.truncate(n);

    let mut qemu = ServeImage::start();
    let mut c = Client { port: &mut qemu.master, buf: Vec::new() };
    let short = Duration::from_secs(30);
    assert_eq!(c.cmd(b"Q", short), "q,version,1");
    let q = |seq: u16, body: Body| {
        let mut buf = vec![0u8; MAX_Q_LINE + 1];
        let k = encode_q_line(&Envelope::new(seq, body), &mut buf).unwrap();
        buf.truncate(k - 1);
        buf
    };
    let frames = MapFrames::new(header, &bits).unwrap();
    let last = frames.frame_count() - 1;
    for (i, body) in frames.enumerate() {
        // the last frame commits the map: the robot plans it before it answers
        let limit = if i == last { Duration::from_secs(600) } else { short };
        let reply = c.cmd(&q(i as u16, body), limit);
        let status = if i == last { "done" } else { "ok" };
        assert_eq!(reply, format!("q,{status},{i}"));
    }
    // the plan read back, frame by frame, into the protocol's own assembler (CRC-32 checked)
    let mut moves = vec![WireMove::default(); MAX_MOVES];
    let mut asm = MissionAssembler::new(&mut moves);
    let mut index = 0u16;
    loop {
        let reply = c.cmd(&q(1000 + index, Body::PlanRead(PlanRead { index })), short);
        let env = parse_q_frame_reply(reply.as_bytes())
            .unwrap_or_else(|e| panic!("read-back frame {index}: {e:?}: {reply}"));
        assert_eq!(env.seq, 1000 + index);
        match asm.accept(&env.body) {
            Some(FrameStatus::Ok) => index += 1,
            Some(FrameStatus::Done) => break,
            other => panic!("read-back frame {index}: {other:?}"),
        }
    }
    let (got_header, got) = asm.mission().expect("committed");
    assert_eq!(got_header.mission_id, 15);
    assert_eq!(got_header.start_x_mm, (sx as f32 + 0.5) * MM_PER_PX);
    assert_eq!(got_header.start_y_mm, (sy as f32 + 0.5) * MM_PER_PX);
    assert_eq!(got.len(), want.len(), "moves");
    assert!(got == want.as_slice(), "the MCU's plan differs from the host's");
    // past the end: a status, not a frame
    let past = c.cmd(&q(7, Body::PlanRead(PlanRead { index: index + 1 })), short);
    assert_eq!(past, "q,mismatch,7");
    eprintln!(
        "{MAP} planned on the Cortex-M4F over its UART: {} moves, read back identical to the host's",
        got.len()
    );
}

/// A small room (48 x 36 px, a wall of one pixel all round) as a PGM file: its missions take a
/// few seconds of real time on the serve image.
fn small_room(path: &Path) {
    let (w, h) = (48usize, 36usize);
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            let wall = x == 0 || y == 0 || x == w - 1 || y == h - 1;
            bytes.push(if wall { 0 } else { 255 });
        }
    }
    std::fs::write(path, bytes).unwrap();
}

/// Records the moves confirmed to the sender's observer.
#[derive(Default)]
struct Confirmed(Vec<(usize, i32, i32)>);

impl isoc_host::robot::Observer for Confirmed {
    fn confirmed(
        &mut self,
        index: usize,
        mv: &khepera_protocol::motion::Move,
    ) -> Result<isoc_host::robot::Flow, String> {
        self.0.push((index, mv.left, mv.right));
        Ok(isoc_host::robot::Flow::Continue)
    }
}

/// `isoc send --compact` and `--onboard` drive a mission end to end on the Cortex-M4F serve
/// image over its UART: the mission in frames, then the map planned on the MCU, read back,
/// checked against the map by the host and driven; the moves the host confirms are the host's
/// compiled ones, then those the same firmware code plans on x86_64.
#[test]
fn isoc_send_compact_and_onboard_drive_the_serve_image() {
    use isoc_host::cmd::send::load_mission;
    use isoc_host::cmd::send::onboard_link;
    use khepera_protocol::frame::{packed_len, set_cell, MapHeader, WireMove};
    use khepera_sim::onboard::planner::{plan_and_compile, PlannerBuffers};
    use khepera_sim::onboard::MAX_MOVES;
    use serialport::SerialPort as _;
    use std::sync::atomic::AtomicBool;

    run();
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("room.pgm");
    small_room(&map);
    let plan_path = dir.path().join("plan.json");
    let plan = isoc_e2e::plan(&map, "130mm", 7.65, &plan_path);
    let p = plan_path.to_str().unwrap();

    let mut qemu = ServeImage::start();
    qemu.master.set_timeout(std::time::Duration::from_millis(5)).unwrap();
    let stop = AtomicBool::new(false);
    let quiet = isoc_e2e::quiet();

    // --compact: the host's moves, sent as mission frames.
    let args = isoc_e2e::send_args(&[p, "--compact", "--port", "qemu", "--poll-ms", "2"]);
    let mission = load_mission(&args).unwrap();
    let mut tap = Confirmed::default();
    let out = onboard_link::send(&args, &mission, &mut qemu.master, "qemu", &stop, &mut tap, quiet)
        .unwrap_or_else(|e| panic!("--compact on the MCU: {e}"));
    assert_eq!(out.report.moves_driven, mission.moves.len());
    let want: Vec<_> =
        mission.moves.iter().enumerate().map(|(i, m)| (i, m.left, m.right)).collect();
    assert_eq!(tap.0, want, "--compact: every move confirmed, in order");

    // --onboard: the MCU plans the room; the same firmware code on x86_64 is the referee.
    let args = isoc_e2e::send_args(&[p, "--onboard", "--port", "qemu", "--poll-ms", "2"]);
    let mission = load_mission(&args).unwrap();
    let mut tap = Confirmed::default();
    let out = onboard_link::send(&args, &mission, &mut qemu.master, "qemu", &stop, &mut tap, quiet)
        .unwrap_or_else(|e| panic!("--onboard on the MCU: {e}"));
    let m = maps::load(&map).unwrap();
    let (w, h) = (m.width() as u16, m.height() as u16);
    let mut bits = vec![0u8; packed_len(w, h)];
    for y in 0..h {
        for x in 0..w {
            set_cell(&mut bits, w, x, y, !m.is_free(i64::from(x), i64::from(y)));
        }
    }
    let res = plan.resolution_mm_per_px;
    let header = MapHeader {
        map_id: onboard_link::ONBOARD_MAP_ID,
        width: w,
        height: h,
        resolution_mm: res as f32,
        robot_width_mm: ((plan.robot_width_px + 2.0 * plan.margin_px) * res) as f32,
        start_x: plan.start_px[0].floor() as u16,
        start_y: plan.start_px[1].floor() as u16,
        start_heading_rad: plan.start_heading_deg.to_radians() as f32,
    };
    let drive = khepera_sim::FirmwareConfig::default().drive.to_drive_config();
    let mut buffers = PlannerBuffers::new();
    let mut moves = vec![WireMove::default(); MAX_MOVES];
    let (_, n) = plan_and_compile(&header, &bits, &mut buffers.memory(), &drive, &mut moves)
        .expect("the room plans on x86_64");
    let want: Vec<_> = moves[..n].iter().enumerate().map(|(i, m)| (i, m.left, m.right)).collect();
    assert_eq!(out.report.moves_driven, n);
    assert_eq!(tap.0, want, "--onboard: the MCU's plan, every move confirmed, in order");
    eprintln!(
        "the serve image drove --compact ({} moves) and --onboard ({n} moves, planned on the MCU)",
        mission.moves.len()
    );
}
