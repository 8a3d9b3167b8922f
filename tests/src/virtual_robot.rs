//! The simulated robot in-process: `khepera-sim`'s firmware loop behind a `Read + Write` port,
//! on a simulated clock shared with the host's [`isoc_host::robot::Link`].
//!
//! Nothing waits for real time: a read that finds no reply returns "no data", the link then
//! sleeps on the simulated clock, and the firmware advances to the clock's time at the next
//! read. A mission of an hour runs in the seconds its simulation costs, and a seed always gives
//! the same run (the pty tests exercise the real-time path).

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::rc::Rc;
use std::time::Duration;

use isoc_host::robot::Clock;
use khepera_sim::onboard::OnBoardEvent;
use khepera_sim::{Firmware, Micros, Pose, Probe, TracePoint};

/// Simulated time, shared by the port and the link's clock.
#[derive(Clone, Debug, Default)]
pub struct SimClock(pub Rc<Cell<Duration>>);

impl Clock for SimClock {
    fn now(&self) -> Duration {
        self.0.get()
    }
    fn sleep(&self, d: Duration) {
        self.0.set(self.0.get() + d.max(Duration::from_micros(1)));
    }
}

/// What the firmware reported: the executed track, the collisions and the on-board missions.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// The executed track (image frame, mm).
    pub trace: Vec<TracePoint>,
    /// Where the body hit an obstacle.
    pub collisions: Vec<TracePoint>,
    /// What the on-board mission executor (`Q` extension) did, with the simulated time, s.
    pub onboard: Vec<(f64, OnBoardEvent)>,
}

fn point(t_us: Micros, p: &Pose) -> TracePoint {
    TracePoint { t_s: t_us as f64 * 1e-6, x_mm: p.x_mm, y_mm: p.y_mm, heading_deg: p.heading_deg() }
}

impl Probe for Recorder {
    fn pose(&mut self, t_us: Micros, pose: &Pose) {
        self.trace.push(point(t_us, pose));
    }
    fn collision(&mut self, t_us: Micros, pose: &Pose) {
        self.collisions.push(point(t_us, pose));
    }
    fn onboard(&mut self, t_us: Micros, event: OnBoardEvent) {
        self.onboard.push((t_us as f64 * 1e-6, event));
    }
}

/// The firmware and its link buffers.
pub struct VirtualRobot<'w> {
    /// The simulated robot (its true pose: `fw.pose()`).
    pub fw: Firmware<'w>,
    /// Its reports.
    pub probe: Recorder,
    tx: Vec<u8>,
    rx: VecDeque<u8>,
}

impl<'w> VirtualRobot<'w> {
    /// A robot, shared between the port and the test.
    pub fn shared(fw: Firmware<'w>) -> Rc<RefCell<Self>> {
        Rc::new(RefCell::new(Self {
            fw,
            probe: Recorder::default(),
            tx: Vec::new(),
            rx: VecDeque::new(),
        }))
    }

    /// Run the firmware up to `now_us`: hand it the pending request bytes, collect its replies.
    fn pump(&mut self, now_us: Micros) {
        let mut out = [0u8; 256];
        loop {
            let r = self.fw.poll(now_us, &self.tx, &mut out, &mut self.probe);
            self.tx.drain(..r.consumed);
            self.rx.extend(&out[..r.written]);
            if r.consumed == 0 && r.written == 0 {
                break;
            }
        }
    }
}

/// The robot's serial port.
pub struct VirtualPort<'w> {
    /// The robot behind it.
    pub robot: Rc<RefCell<VirtualRobot<'w>>>,
    /// The clock it shares with the link.
    pub clock: SimClock,
}

impl VirtualPort<'_> {
    fn now_us(&self) -> Micros {
        self.clock.now().as_micros() as Micros
    }
}

impl Read for VirtualPort<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let now = self.now_us();
        let mut r = self.robot.borrow_mut();
        r.pump(now);
        if r.rx.is_empty() {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "no data"));
        }
        let n = buf.len().min(r.rx.len());
        for (b, v) in buf.iter_mut().zip(r.rx.drain(..n)) {
            *b = v;
        }
        Ok(n)
    }
}

impl Write for VirtualPort<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let now = self.now_us();
        let mut r = self.robot.borrow_mut();
        r.tx.extend_from_slice(buf);
        r.pump(now);
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A port and a clock for `robot`, starting at simulated time 0.
pub fn connect<'w>(robot: &Rc<RefCell<VirtualRobot<'w>>>) -> (VirtualPort<'w>, SimClock) {
    let clock = SimClock::default();
    (VirtualPort { robot: robot.clone(), clock: clock.clone() }, clock)
}
