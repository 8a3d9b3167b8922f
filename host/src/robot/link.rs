//! A request/reply link to a Khepera III over any `Read + Write` byte port.
//!
//! One request is outstanding at a time. [`Link::request`] writes the command, then reads reply
//! lines until one answers it (same letter, lower case) or the timeout passes; lines that do not
//! parse (line noise, a corrupted reply) are counted and skipped, replies with another letter
//! (late answers to an earlier request) are skipped, and `$` or a timeout re-sends the command,
//! up to [`LinkConfig::retries`] times. Every command the mission sends is safe to repeat: moves
//! are absolute targets, `I` is only sent while the robot stands still, `R`/`B`/`E`/`N` only read.
//!
//! Errors of the port are told apart by [`io::ErrorKind`] only: a port that went away reads as
//! `BrokenPipe`, `NotConnected` and the like (a serial device's own errnos are turned into those
//! by [`DevicePort`](super::DevicePort)), no data yet as `TimedOut` / `WouldBlock`.

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::time::Duration;

use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::{
    encode_command, parse_reply, Command, Reply, IR_SENSORS, MAX_COMMAND_LEN, MAX_LINE,
};

use super::clock::Clock;

/// Why a request to the robot failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Nothing that answers the command came back.
    #[error(
        "no reply from robot on {port} after {attempts} attempts of {timeout_ms} ms each (command '{command}')"
    )]
    NoReply {
        /// The port.
        port: String,
        /// Attempts made.
        attempts: u32,
        /// Timeout of each attempt, ms.
        timeout_ms: u64,
        /// The command, as sent (without the line end).
        command: String,
    },
    /// Bytes came back, but never a valid Khepera III reply.
    #[error(
        "the device on {port} does not speak the Khepera III protocol ({garbage} unreadable lines, no valid reply to '{command}')"
    )]
    NotKhepera {
        /// The port.
        port: String,
        /// Lines that did not parse.
        garbage: u64,
        /// The command.
        command: String,
    },
    /// The robot answered `$` (unknown command) every time.
    #[error("the robot on {port} rejects '{command}' (it answers '$')")]
    Rejected {
        /// The port.
        port: String,
        /// The command.
        command: String,
    },
    /// The port went away (cable pulled, device gone, peer closed).
    #[error("lost the serial port {port}: {detail}")]
    PortClosed {
        /// The port.
        port: String,
        /// What the OS said.
        detail: String,
    },
    /// Another I/O error on the port.
    #[error("serial I/O error on {port}: {source}")]
    Io {
        /// The port.
        port: String,
        /// The error.
        source: io::Error,
    },
}

/// Timeouts and retries of the [`Link`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinkConfig {
    /// How long to wait for the reply to one attempt.
    pub timeout: Duration,
    /// Re-sends after the first attempt (so `retries + 1` attempts in all).
    pub retries: u32,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self { timeout: Duration::from_millis(500), retries: 5 }
    }
}

/// Counts kept by the [`Link`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Request lines written.
    pub lines_sent: u64,
    /// Bytes written.
    pub bytes_sent: u64,
    /// Bytes read.
    pub bytes_received: u64,
    /// Valid reply lines read.
    pub replies: u64,
    /// Lines that were not valid replies (noise, corrupted replies).
    pub garbage: u64,
    /// Valid replies to another command (late answers), skipped.
    pub stale: u64,
    /// `$` answers.
    pub rejected: u64,
    /// Attempts that timed out.
    pub timeouts: u64,
    /// Commands sent again after a timeout or `$`.
    pub resends: u64,
}

impl LinkStats {
    /// The counts since `before` (an earlier snapshot of the same link).
    pub fn since(&self, before: &LinkStats) -> LinkStats {
        LinkStats {
            lines_sent: self.lines_sent - before.lines_sent,
            bytes_sent: self.bytes_sent - before.bytes_sent,
            bytes_received: self.bytes_received - before.bytes_received,
            replies: self.replies - before.replies,
            garbage: self.garbage - before.garbage,
            stale: self.stale - before.stale,
            rejected: self.rejected - before.rejected,
            timeouts: self.timeouts - before.timeouts,
            resends: self.resends - before.resends,
        }
    }
}

/// What one attempt got back.
enum Attempt {
    Answer(Reply),
    Rejected,
    Timeout,
}

/// A request/reply link to a Khepera III over `port`.
pub struct Link<P, C> {
    port: P,
    clock: C,
    name: String,
    cfg: LinkConfig,
    reader: LineReader<MAX_LINE>,
    pending: VecDeque<u8>,
    stats: LinkStats,
    ever_valid: bool,
}

fn is_no_data(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock)
}

fn is_closed(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::BrokenPipe
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::UnexpectedEof
            | io::ErrorKind::NotConnected
    )
}

/// A command as text, without its line end.
pub fn command_text(cmd: &Command) -> String {
    let mut buf = [0u8; MAX_COMMAND_LEN];
    let n = encode_command(cmd, &mut buf).unwrap_or(0);
    String::from_utf8_lossy(&buf[..n]).trim_end().to_string()
}

impl<P: Read + Write, C: Clock> Link<P, C> {
    /// A link over `port` (named `name` in messages). The port's own read timeout should be
    /// short (1-50 ms); the link waits for replies up to `cfg.timeout` by reading repeatedly.
    pub fn new(port: P, name: impl Into<String>, clock: C, cfg: LinkConfig) -> Self {
        Self {
            port,
            clock,
            name: name.into(),
            cfg,
            reader: LineReader::new(),
            pending: VecDeque::new(),
            stats: LinkStats::default(),
            ever_valid: false,
        }
    }

    /// The port's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Counts so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The clock.
    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// The configuration.
    pub fn config(&self) -> LinkConfig {
        self.cfg
    }

    /// Gives the port back.
    pub fn into_port(self) -> P {
        self.port
    }

    fn io_error(&self, e: io::Error) -> LinkError {
        if is_closed(&e) {
            LinkError::PortClosed { port: self.name.clone(), detail: e.to_string() }
        } else {
            LinkError::Io { port: self.name.clone(), source: e }
        }
    }

    /// Write raw bytes (a command line).
    fn write_all(&mut self, mut bytes: &[u8]) -> Result<(), LinkError> {
        let deadline = self.clock.now() + self.cfg.timeout;
        while !bytes.is_empty() {
            match self.port.write(bytes) {
                Ok(0) => {
                    return Err(LinkError::PortClosed {
                        port: self.name.clone(),
                        detail: "write returned 0 bytes".into(),
                    })
                }
                Ok(n) => {
                    self.stats.bytes_sent += n as u64;
                    bytes = &bytes[n..];
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if is_no_data(&e) => {
                    if self.clock.now() >= deadline {
                        return Err(LinkError::NoReply {
                            port: self.name.clone(),
                            attempts: 1,
                            timeout_ms: self.cfg.timeout.as_millis() as u64,
                            command: "(write blocked)".into(),
                        });
                    }
                    self.clock.sleep(Duration::from_millis(1));
                }
                Err(e) => return Err(self.io_error(e)),
            }
        }
        match self.port.flush() {
            Ok(()) => Ok(()),
            Err(e) if is_no_data(&e) || e.kind() == io::ErrorKind::Interrupted => Ok(()),
            Err(e) => Err(self.io_error(e)),
        }
    }

    /// Send one command line.
    pub fn send(&mut self, cmd: &Command) -> Result<(), LinkError> {
        let mut buf = [0u8; MAX_COMMAND_LEN];
        let n = encode_command(cmd, &mut buf).unwrap_or(0);
        self.stats.lines_sent += 1;
        self.write_all(&buf[..n])
    }

    /// Send an empty line: ends whatever partial line the robot may hold (it ignores empty
    /// lines).
    pub fn sync(&mut self) -> Result<(), LinkError> {
        self.write_all(b"\n")
    }

    /// Read until a valid reply line arrives or `deadline` passes (`Ok(None)`).
    fn read_reply(&mut self, deadline: Duration) -> Result<Option<Reply>, LinkError> {
        let mut buf = [0u8; 256];
        loop {
            while let Some(b) = self.pending.pop_front() {
                match self.reader.push(b) {
                    Some(LineEvent::Line(line)) => match parse_reply(line) {
                        Ok(r) => {
                            self.stats.replies += 1;
                            return Ok(Some(r));
                        }
                        Err(_) => self.stats.garbage += 1,
                    },
                    Some(LineEvent::Error(_)) => self.stats.garbage += 1,
                    None => {}
                }
            }
            let now = self.clock.now();
            if now >= deadline {
                return Ok(None);
            }
            match self.port.read(&mut buf) {
                Ok(0) => {
                    return Err(LinkError::PortClosed {
                        port: self.name.clone(),
                        detail: "end of file".into(),
                    })
                }
                Ok(n) => {
                    self.stats.bytes_received += n as u64;
                    self.pending.extend(&buf[..n]);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if is_no_data(&e) => {
                    // A port whose reads return at once must not make us spin.
                    if self.clock.now() == now {
                        self.clock.sleep(Duration::from_micros(500));
                    }
                }
                Err(e) => return Err(self.io_error(e)),
            }
        }
    }

    fn attempt(&mut self, cmd: &Command) -> Result<Attempt, LinkError> {
        self.send(cmd)?;
        let deadline = self.clock.now() + self.cfg.timeout;
        loop {
            match self.read_reply(deadline)? {
                None => {
                    self.stats.timeouts += 1;
                    return Ok(Attempt::Timeout);
                }
                Some(Reply::Unknown) => {
                    self.stats.rejected += 1;
                    return Ok(Attempt::Rejected);
                }
                Some(r) if r.answers(cmd) => return Ok(Attempt::Answer(r)),
                Some(_) => self.stats.stale += 1,
            }
        }
    }

    /// Send `cmd` and return the robot's answer to it, re-sending after a timeout or `$` up to
    /// [`LinkConfig::retries`] times.
    pub fn request(&mut self, cmd: &Command) -> Result<Reply, LinkError> {
        let garbage_before = self.stats.garbage;
        let bytes_before = self.stats.bytes_received;
        let mut rejected = 0;
        let attempts = self.cfg.retries.saturating_add(1);
        for n in 0..attempts {
            if n > 0 {
                self.stats.resends += 1;
            }
            match self.attempt(cmd)? {
                Attempt::Answer(r) => {
                    self.ever_valid = true;
                    return Ok(r);
                }
                Attempt::Rejected => rejected += 1,
                Attempt::Timeout => {}
            }
        }
        let command = command_text(cmd);
        let port = self.name.clone();
        let garbage = self.stats.garbage - garbage_before;
        if rejected > 0 {
            Err(LinkError::Rejected { port, command })
        } else if !self.ever_valid && (garbage > 0 || self.stats.bytes_received > bytes_before) {
            Err(LinkError::NotKhepera { port, garbage, command })
        } else {
            Err(LinkError::NoReply {
                port,
                attempts,
                timeout_ms: self.cfg.timeout.as_millis() as u64,
                command,
            })
        }
    }

    /// The answer to `cmd` had the right letter but not the expected shape: `answers` makes
    /// that impossible, so this only names the command in an error.
    fn unexpected(&self, command: &str) -> LinkError {
        LinkError::NotKhepera { port: self.name.clone(), garbage: 0, command: command.into() }
    }

    /// `R`: the position counters.
    pub fn read_counters(&mut self) -> Result<(i32, i32), LinkError> {
        match self.request(&Command::ReadPosition)? {
            Reply::Position { left, right } => Ok((left, right)),
            _ => Err(self.unexpected("R")),
        }
    }

    /// `E`: the wheel speeds, speed units.
    pub fn read_speeds(&mut self) -> Result<(i32, i32), LinkError> {
        match self.request(&Command::ReadSpeed)? {
            Reply::Speed { left, right } => Ok((left, right)),
            _ => Err(self.unexpected("E")),
        }
    }

    /// `N`: the proximity sensors, in `khepera_protocol::text::IR_SENSOR_NAMES` order.
    pub fn read_proximity(&mut self) -> Result<[u16; IR_SENSORS], LinkError> {
        match self.request(&Command::Proximity)? {
            Reply::Proximity { values, .. } => Ok(values),
            _ => Err(self.unexpected("N")),
        }
    }

    /// `B`: firmware version and revision; proves a Khepera III is listening.
    pub fn version(&mut self) -> Result<(u16, u16), LinkError> {
        self.sync()?;
        match self.request(&Command::Version)? {
            Reply::Version { version, revision } => Ok((version, revision)),
            _ => Err(self.unexpected("B")),
        }
    }

    /// `D,l0,l0`: stop both wheels.
    pub fn stop_wheels(&mut self) -> Result<(), LinkError> {
        self.request(&Command::SetSpeed { left: 0, right: 0 }).map(|_| ())
    }

    /// `I`: set the position counters.
    pub fn set_counters(&mut self, c: (i32, i32)) -> Result<(), LinkError> {
        self.request(&Command::SetPosition { left: c.0, right: c.1 }).map(|_| ())
    }
}
