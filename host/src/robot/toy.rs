//! A toy Khepera III for the runner's tests: counters that move 400 pulses per `R` towards the
//! `F` target, on a fake clock, with the faults the tests need (dropped replies, a reset, a
//! stuck or shoved robot, noise). Test-only.

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::rc::Rc;
use std::time::Duration;

use khepera_protocol::text::{
    encode_reply, parse_command, Command, Reply, IR_SENSORS, MAX_REPLY_LEN,
};

use super::clock::Clock;
use super::link::{Link, LinkConfig};

/// Simulated time: reads that find nothing advance it by 1 ms, sleeps by their length.
#[derive(Clone, Default)]
pub struct FakeClock(Rc<Cell<Duration>>);

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        self.0.get()
    }
    fn sleep(&self, d: Duration) {
        self.0.set(self.0.get() + d.max(Duration::from_micros(1)));
    }
}

/// A toy robot: counters move 400 pulses per `R` towards the `F` target.
#[derive(Default)]
pub struct Toy {
    /// Its counters.
    pub counts: (i32, i32),
    /// The target of its last `F` (`D` and `I` set it to the counters).
    pub target: (i32, i32),
    /// Every line it got.
    pub log: Vec<String>,
    /// Lines answered.
    pub answered: u32,
    /// Drop the reply to every n-th line.
    pub drop_every: Option<u32>,
    /// Reset (counters zero, target lost) right after answering this many lines.
    pub reset_after: Option<u32>,
    /// Never move.
    pub stuck: bool,
    /// Answer nothing at all.
    pub silent: bool,
    /// Answer every line with noise.
    pub noise: bool,
    /// After answering this many lines, the counters jump by this many pulses (someone
    /// pushed the robot on, or another program drove it).
    pub shove: Option<(u32, i32)>,
    /// Add this to the left count of the position reply answered just before the reset.
    pub corrupt_before_reset: i32,
    /// The corrupted reading, once sent.
    pub corrupted: Option<(i32, i32)>,
    /// Every position reply, as sent.
    pub readings: Vec<(i32, i32)>,
    /// How far each wheel has turned, in pulses, whatever the counters say (a reset or `I`
    /// does not move the robot).
    pub travel: (i32, i32),
}

fn step(c: i32, t: i32) -> i32 {
    c + (t - c).clamp(-400, 400)
}

impl Toy {
    fn answer(&mut self, line: &[u8]) -> Vec<u8> {
        self.log.push(String::from_utf8_lossy(line).into_owned());
        if self.silent || line.is_empty() {
            return Vec::new();
        }
        if self.noise {
            return b"\x07#%garbage!!\r\nzz,1\r\n".to_vec();
        }
        let reply = match parse_command(line) {
            Ok(Command::ReadPosition) => {
                if !self.stuck {
                    let next =
                        (step(self.counts.0, self.target.0), step(self.counts.1, self.target.1));
                    self.travel.0 += next.0 - self.counts.0;
                    self.travel.1 += next.1 - self.counts.1;
                    self.counts = next;
                }
                Reply::Position { left: self.counts.0, right: self.counts.1 }
            }
            Ok(Command::ReadSpeed) => {
                let v = if self.counts == self.target || self.stuck { 0 } else { 100 };
                Reply::Speed { left: v, right: v }
            }
            Ok(Command::Version) => Reply::Version { version: 2, revision: 0 },
            Ok(Command::Proximity) => {
                // A wall right in front of a stuck robot.
                let mut values = [12; IR_SENSORS];
                if self.stuck {
                    values[3] = 1023;
                    values[4] = 990;
                }
                Reply::Proximity { values, timestamp: 0 }
            }
            Ok(Command::MoveTo { left, right }) => {
                self.target = (left, right);
                Reply::MoveTo
            }
            Ok(Command::SetPosition { left, right }) => {
                self.counts = (left, right);
                self.target = (left, right);
                Reply::SetPosition
            }
            Ok(Command::SetSpeed { .. }) => {
                self.target = self.counts;
                Reply::SetSpeed
            }
            Ok(c) => c.ack().unwrap_or(Reply::Unknown),
            Err(_) => Reply::Unknown,
        };
        self.answered += 1;
        let reply = match reply {
            Reply::Position { left, right } => {
                let mut left = left;
                if self.reset_after == Some(self.answered) && self.corrupt_before_reset != 0 {
                    left += self.corrupt_before_reset;
                    self.corrupted = Some((left, right));
                }
                self.readings.push((left, right));
                Reply::Position { left, right }
            }
            r => r,
        };
        let mut buf = [0u8; MAX_REPLY_LEN];
        let n = encode_reply(&reply, &mut buf).unwrap();
        if self.reset_after == Some(self.answered) {
            self.counts = (0, 0);
            self.target = (0, 0);
        }
        if let Some((n, d)) = self.shove {
            if n == self.answered {
                self.counts = (self.counts.0 + d, self.counts.1 + d);
            }
        }
        if self.drop_every.is_some_and(|k| self.answered.is_multiple_of(k)) {
            return Vec::new();
        }
        buf[..n].to_vec()
    }
}

/// The toy robot behind a byte port: each line written is answered at once, on the fake clock.
pub struct ToyPort {
    toy: Rc<RefCell<Toy>>,
    clock: FakeClock,
    line: Vec<u8>,
    rx: VecDeque<u8>,
}

impl Read for ToyPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.rx.is_empty() {
            self.clock.sleep(Duration::from_millis(1));
            return Err(io::Error::new(io::ErrorKind::TimedOut, "no data"));
        }
        let n = buf.len().min(self.rx.len());
        for b in buf.iter_mut().take(n) {
            *b = self.rx.pop_front().unwrap_or(0);
        }
        Ok(n)
    }
}

impl Write for ToyPort {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for &b in buf {
            if b == b'\n' {
                // A line takes time on the wire.
                self.clock.sleep(Duration::from_millis(1));
                let line = std::mem::take(&mut self.line);
                let out = self.toy.borrow_mut().answer(&line);
                self.rx.extend(out);
            } else {
                self.line.push(b);
            }
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A link to `toy` on a fresh fake clock.
pub fn link(toy: Toy) -> (Link<ToyPort, FakeClock>, Rc<RefCell<Toy>>) {
    let toy = Rc::new(RefCell::new(toy));
    let clock = FakeClock::default();
    let port =
        ToyPort { toy: toy.clone(), clock: clock.clone(), line: Vec::new(), rx: VecDeque::new() };
    (Link::new(port, "toy", clock, LinkConfig::default()), toy)
}
