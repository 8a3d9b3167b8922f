//! The std shell: run the firmware loop over a real port in real time (times a speed-up).
//!
//! ```no_run
//! use std::sync::{atomic::AtomicBool, Arc};
//! use khepera_sim::{serve, SimConfig};
//! let (master, slave) = serialport::TTYPort::pair().unwrap();
//! let stop = Arc::new(AtomicBool::new(false));
//! let cfg = SimConfig { speedup: 50.0, ..SimConfig::default() };
//! let sim = std::thread::spawn({
//!     let stop = stop.clone();
//!     move || serve(master, cfg, stop)
//! });
//! // ... talk to the robot over `slave` (or over the path `slave.name()`) ...
//! stop.store(true, std::sync::atomic::Ordering::Relaxed);
//! let report = sim.join().unwrap().unwrap();
//! println!("{} trace points, {} collisions", report.trace.len(), report.collisions.len());
//! # drop(slave);
//! ```

use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::faults::FaultStats;
use crate::firmware::{Firmware, FirmwareConfig, FirmwareStats, Micros, Probe, StartError};
use crate::map::MapImage;
use crate::model::Pose;
use crate::onboard::{OnBoardBuffers, OnBoardEvent};

/// Everything [`serve`] needs to build and run the simulated robot.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// Firmware, drive train and fault-injection settings.
    pub firmware: FirmwareConfig,
    /// The arena; `None` for empty space (no obstacles, IR sensors read their noise floor).
    pub map: Option<Arc<MapImage>>,
    /// Start pose, image frame, mm (see [`SimConfig::start_px`]).
    pub start: Pose,
    /// Simulated seconds per real second (> 0).
    pub speedup: f64,
    /// Also stream the trace as CSV to this file (flushed at the end of every move and on exit).
    pub trace_csv: Option<PathBuf>,
    /// Log collisions, resets and on-board missions on stderr.
    pub log: bool,
    /// Answer the `Q` extension (compact frames: missions, maps planned on board). `false`: a
    /// stock robot, which answers `$` to `Q`.
    pub onboard: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            firmware: FirmwareConfig::default(),
            map: None,
            start: Pose::default(),
            speedup: 1.0,
            trace_csv: None,
            log: true,
            onboard: true,
        }
    }
}

impl SimConfig {
    /// A pose from map pixel coordinates (continuous: pixel `(c, r)` spans `[c, c+1) x [r, r+1)`)
    /// and a heading in degrees from +x towards +y, at `mm_per_px`.
    pub fn start_px(x_px: f64, y_px: f64, heading_deg: f64, mm_per_px: f64) -> Pose {
        Pose::from_degrees(x_px * mm_per_px, y_px * mm_per_px, heading_deg)
    }
}

/// One sample of the executed pose track (image frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Simulated time, s.
    pub t_s: f64,
    /// x, mm.
    pub x_mm: f64,
    /// y, mm.
    pub y_mm: f64,
    /// Heading, degrees from +x towards +y.
    pub heading_deg: f64,
}

impl TracePoint {
    fn new(t_us: Micros, p: &Pose) -> Self {
        Self { t_s: t_us as f64 * 1e-6, x_mm: p.x_mm, y_mm: p.y_mm, heading_deg: p.heading_deg() }
    }

    /// The CSV header of [`TracePoint::csv_row`].
    pub const CSV_HEADER: &'static str = "t_s,x_mm,y_mm,heading_deg";

    /// One CSV row (no newline).
    pub fn csv_row(&self) -> String {
        format!("{:.3},{:.3},{:.3},{:.3}", self.t_s, self.x_mm, self.y_mm, self.heading_deg)
    }
}

/// A collision: the body touched an obstacle; `at` is where the robot stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Where and when.
    pub at: TracePoint,
}

/// Why [`serve`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndReason {
    /// The `stop` flag was set.
    Stopped,
    /// The other side closed the link (EOF, broken pipe, or EIO on a pty master).
    PeerClosed,
}

/// What happened during a run.
#[derive(Clone, Debug)]
pub struct SimReport {
    /// The executed pose track: the start, every 20 ms of simulated time while moving, the end of
    /// every move, and the final pose.
    pub trace: Vec<TracePoint>,
    /// Every collision, in order.
    pub collisions: Vec<Collision>,
    /// Simulated time of the injected reset, if one happened, s.
    pub resets: Vec<f64>,
    /// What the on-board mission executor (`Q` extension) did, with the simulated time, s.
    pub onboard: Vec<(f64, OnBoardEvent)>,
    /// Firmware counters (commands, rejected lines, bytes out, ...).
    pub stats: FirmwareStats,
    /// Faults injected.
    pub faults: FaultStats,
    /// Final pose.
    pub final_pose: Pose,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Why the run ended.
    pub end: EndReason,
}

impl SimReport {
    /// Write the trace as CSV (header `t_s,x_mm,y_mm,heading_deg`).
    pub fn write_trace_csv(&self, mut w: impl Write) -> io::Result<()> {
        writeln!(w, "{}", TracePoint::CSV_HEADER)?;
        for p in &self.trace {
            writeln!(w, "{}", p.csv_row())?;
        }
        w.flush()
    }
}

/// [`serve`] failed.
#[derive(Debug)]
pub enum SimError {
    /// The start pose collides with the map.
    Start(StartError),
    /// The speed-up is not a positive finite number.
    BadSpeedup,
    /// An I/O error other than the peer closing the link.
    Io(io::Error),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Start(e) => e.fmt(f),
            SimError::BadSpeedup => f.write_str("speed-up must be a positive number"),
            SimError::Io(e) => write!(f, "serial I/O: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<io::Error> for SimError {
    fn from(e: io::Error) -> Self {
        SimError::Io(e)
    }
}

/// Collects trace, collisions and resets; optionally streams the trace to a CSV file.
struct Recorder {
    trace: Vec<TracePoint>,
    collisions: Vec<Collision>,
    resets: Vec<f64>,
    onboard: Vec<(f64, OnBoardEvent)>,
    csv: Option<BufWriter<File>>,
    csv_error: Option<io::Error>,
    log: bool,
}

impl Recorder {
    fn write_row(&mut self, p: &TracePoint, flush: bool) {
        if let Some(w) = &mut self.csv {
            let r =
                writeln!(w, "{}", p.csv_row()).and_then(|_| if flush { w.flush() } else { Ok(()) });
            if let Err(e) = r {
                self.csv_error.get_or_insert(e);
                self.csv = None;
            }
        }
    }
}

impl Probe for Recorder {
    fn pose(&mut self, t_us: Micros, pose: &Pose) {
        let p = TracePoint::new(t_us, pose);
        self.trace.push(p);
        self.write_row(&p, false);
    }

    fn collision(&mut self, t_us: Micros, pose: &Pose) {
        let at = TracePoint::new(t_us, pose);
        if self.log {
            eprintln!(
                "khepera-sim: collision at t={:.3} s, x={:.1} mm, y={:.1} mm, heading={:.1} deg: robot stopped",
                at.t_s, at.x_mm, at.y_mm, at.heading_deg
            );
        }
        self.collisions.push(Collision { at });
        self.trace.push(at);
        self.write_row(&at, true);
    }

    fn reset(&mut self, t_us: Micros) {
        if self.log {
            eprintln!("khepera-sim: injected reset at t={:.3} s", t_us as f64 * 1e-6);
        }
        self.resets.push(t_us as f64 * 1e-6);
    }

    fn onboard(&mut self, t_us: Micros, event: OnBoardEvent) {
        if self.log {
            eprintln!("khepera-sim: on-board mission at t={:.3} s: {event:?}", t_us as f64 * 1e-6);
        }
        self.onboard.push((t_us as f64 * 1e-6, event));
    }
}

fn is_peer_closed(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::BrokenPipe | io::ErrorKind::ConnectionReset | io::ErrorKind::UnexpectedEof
    ) || e.raw_os_error() == Some(5) // EIO: the last slave fd of a pty closed
}

fn is_no_data(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// Run the simulated robot on `port` until `stop` is set or the peer closes the link.
///
/// - `port` is any byte link: a pty master from `serialport::TTYPort::pair()`, an opened serial
///   device, a socket. Reads should block with a short timeout (10-100 ms: the loop wakes at
///   least that often to check `stop`); a port whose reads return at once is polled every 2 ms.
/// - Time: simulated time = wall-clock time since the call × `sim.speedup`.
/// - A read of 0 bytes (EOF), `BrokenPipe`, or EIO (a pty whose other side closed) ends the run
///   with [`EndReason::PeerClosed`]; that is a normal end, not an error.
/// - Returns [`SimError::Start`] at once if the start pose collides with the map.
pub fn serve<P: Read + Write>(
    mut port: P,
    sim: SimConfig,
    stop: Arc<AtomicBool>,
) -> Result<SimReport, SimError> {
    if !(sim.speedup.is_finite() && sim.speedup > 0.0) {
        return Err(SimError::BadSpeedup);
    }
    let world = sim.map.as_deref().map(MapImage::world);
    let mut buffers = sim.onboard.then(OnBoardBuffers::new);
    let mut fw = match &mut buffers {
        Some(b) => Firmware::with_onboard(sim.firmware, world, sim.start, b.memory()),
        None => Firmware::new(sim.firmware, world, sim.start),
    }
    .map_err(SimError::Start)?;
    let csv = match &sim.trace_csv {
        Some(path) => {
            let mut w = BufWriter::new(File::create(path)?);
            writeln!(w, "{}", TracePoint::CSV_HEADER)?;
            Some(w)
        }
        None => None,
    };
    let mut rec = Recorder {
        trace: Vec::new(),
        collisions: Vec::new(),
        resets: Vec::new(),
        onboard: Vec::new(),
        csv,
        csv_error: None,
        log: sim.log,
    };

    let t0 = Instant::now();
    let clock = |speedup: f64| (t0.elapsed().as_secs_f64() * speedup * 1e6) as Micros;
    let mut input: Vec<u8> = Vec::with_capacity(1024);
    let mut buf = [0u8; 512];
    let mut out = [0u8; 256];
    let mut flushed_len = 0;
    let end = 'run: loop {
        if stop.load(Ordering::Relaxed) {
            break EndReason::Stopped;
        }
        let now = clock(sim.speedup);
        let r = fw.poll(now, &input, &mut out, &mut rec);
        input.drain(..r.consumed);
        if r.written > 0 {
            let mut rest = &out[..r.written];
            while !rest.is_empty() {
                match port.write(rest) {
                    Ok(0) => break 'run EndReason::PeerClosed,
                    Ok(n) => rest = &rest[n..],
                    Err(e) if is_peer_closed(&e) => break 'run EndReason::PeerClosed,
                    Err(e) if is_no_data(&e) => {
                        if stop.load(Ordering::Relaxed) {
                            break 'run EndReason::Stopped;
                        }
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            match port.flush() {
                Ok(()) => {}
                Err(e) if is_peer_closed(&e) => break EndReason::PeerClosed,
                Err(e) if is_no_data(&e) => {}
                Err(e) => return Err(e.into()),
            }
            continue;
        }
        if let Some(due) = fw.next_reply_due() {
            // A delayed reply is waiting: sleep until it is due (bounded, to keep `stop` live).
            let wait_us = (due.saturating_sub(now) as f64 / sim.speedup).clamp(100.0, 20_000.0);
            std::thread::sleep(Duration::from_micros(wait_us as u64));
            continue;
        }
        if !input.is_empty() {
            // Unconsumed input and nothing pending: poll again at once.
            continue;
        }
        // About to wait for input: push the trace to disk, so that even a killed simulator
        // leaves every sample up to the last reply in the file.
        if rec.trace.len() != flushed_len {
            flushed_len = rec.trace.len();
            if let Some(w) = &mut rec.csv {
                if let Err(e) = w.flush() {
                    rec.csv_error.get_or_insert(e);
                    rec.csv = None;
                }
            }
        }
        let before = Instant::now();
        match port.read(&mut buf) {
            Ok(0) => break EndReason::PeerClosed,
            Ok(n) => input.extend_from_slice(&buf[..n]),
            Err(e) if is_peer_closed(&e) => break EndReason::PeerClosed,
            Err(e) if is_no_data(&e) => {
                if before.elapsed() < Duration::from_millis(1) {
                    // The port does not block: do not spin.
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
            Err(e) => return Err(e.into()),
        }
    };

    // Bring the model up to the end time and close the trace with the final pose.
    let now = clock(sim.speedup);
    fw.advance(now, &mut rec);
    let final_pose = fw.pose();
    let last = TracePoint::new(fw.now_us(), &final_pose);
    let moved_since = rec.trace.last().is_none_or(|p| {
        (p.x_mm, p.y_mm, p.heading_deg) != (last.x_mm, last.y_mm, last.heading_deg)
    });
    if moved_since || rec.trace.len() == 1 {
        rec.trace.push(last);
        rec.write_row(&last, false);
    }
    if let Some(w) = &mut rec.csv {
        if let Err(e) = w.flush() {
            rec.csv_error.get_or_insert(e);
        }
    }
    if let Some(e) = rec.csv_error.take() {
        return Err(SimError::Io(e));
    }
    Ok(SimReport {
        trace: rec.trace,
        collisions: rec.collisions,
        resets: rec.resets,
        onboard: rec.onboard,
        stats: fw.stats(),
        faults: fw.fault_stats(),
        final_pose,
        sim_time_s: fw.now_us() as f64 * 1e-6,
        end,
    })
}
