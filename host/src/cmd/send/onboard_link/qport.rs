//! `Q` lines over the robot's port: the probe, one frame and its `q,` status, one read-back
//! frame (`protocol/FORMAT.md`). Replies are awaited for the link's timeout and lost or garbled
//! ones re-sent up to the link's retries, as text commands are ([`crate::robot::Link`]); a frame
//! is idempotent on the robot (a repeated chunk or end is acknowledged without effect), so a
//! re-send is harmless.

use std::io::{self, Read, Write};
use std::time::Duration;

use khepera_protocol::frame::{
    encode_q_line, parse_q_frame_reply, parse_q_reply, Body, Envelope, FrameStatus, QReply,
    MAX_Q_LINE,
};
use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::MAX_LINE;

use crate::robot::{Clock, LinkConfig};

use super::OnBoardError;

/// The `Q` side of the robot's port.
pub struct QPort<P, C> {
    port: P,
    clock: C,
    name: String,
    cfg: LinkConfig,
    reader: LineReader<MAX_LINE>,
    /// Bytes read but not yet taken as lines.
    pending: Vec<u8>,
}

/// What a frame got.
enum Got {
    Status(FrameStatus),
    Frame(Box<Envelope>),
}

impl<P: Read + Write, C: Clock> QPort<P, C> {
    /// `Q` lines over `port` (named `name` in messages).
    pub fn new(port: P, name: &str, clock: C, cfg: LinkConfig) -> Self {
        Self {
            port,
            clock,
            name: name.to_string(),
            cfg,
            reader: LineReader::new(),
            pending: Vec::new(),
        }
    }

    /// The reply timeout of one attempt.
    pub fn timeout(&self) -> Duration {
        self.cfg.timeout
    }

    /// Gives the port back.
    pub fn into_port(self) -> P {
        self.port
    }

    fn io(&self, e: io::Error) -> OnBoardError {
        OnBoardError::Port { port: self.name.clone(), detail: e.to_string() }
    }

    fn write_line(&mut self, line: &[u8]) -> Result<(), OnBoardError> {
        let mut rest = line;
        let deadline = self.clock.now() + self.cfg.timeout;
        while !rest.is_empty() {
            match self.port.write(rest) {
                Ok(0) => return Err(self.io(io::ErrorKind::WriteZero.into())),
                Ok(n) => rest = &rest[n..],
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::Interrupted
                            | io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                    ) && self.clock.now() < deadline =>
                {
                    self.clock.sleep(Duration::from_millis(1))
                }
                Err(e) => return Err(self.io(e)),
            }
        }
        let _ = self.port.flush();
        Ok(())
    }

    /// The next reply line before `deadline` (`None`: none came).
    fn line(&mut self, deadline: Duration) -> Result<Option<Vec<u8>>, OnBoardError> {
        let mut buf = [0u8; 512];
        loop {
            while !self.pending.is_empty() {
                let b = self.pending.remove(0);
                match self.reader.push(b) {
                    Some(LineEvent::Line(l)) if !l.is_empty() => return Ok(Some(l.to_vec())),
                    _ => {}
                }
            }
            let now = self.clock.now();
            if now >= deadline {
                return Ok(None);
            }
            match self.port.read(&mut buf) {
                Ok(0) => return Err(self.io(io::ErrorKind::UnexpectedEof.into())),
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::Interrupted
                            | io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                    ) =>
                {
                    if self.clock.now() == now {
                        self.clock.sleep(Duration::from_micros(500));
                    }
                }
                Err(e) => return Err(self.io(e)),
            }
        }
    }

    /// `Q`: the frame format version of a robot with the extension; [`OnBoardError::Stock`]
    /// for one that answers `$` (a stock Khepera III: no `Q` in its command table).
    pub fn probe(&mut self) -> Result<u8, OnBoardError> {
        for _ in 0..=self.cfg.retries {
            // (the empty line ends whatever partial line the robot holds)
            self.write_line(b"\nQ\n")?;
            let deadline = self.clock.now() + self.cfg.timeout;
            while let Some(l) = self.line(deadline)? {
                if l == b"$" {
                    return Err(OnBoardError::Stock { port: self.name.clone() });
                }
                if let Ok(QReply::Version(v)) = parse_q_reply(&l) {
                    return Ok(v);
                }
            }
        }
        Err(OnBoardError::NoReply { port: self.name.clone(), what: "Q".into() })
    }

    /// One frame; waits up to `timeout` for its answer (a status, or a read-back frame).
    fn exchange(&mut self, seq: u16, body: Body, timeout: Duration) -> Result<Got, OnBoardError> {
        // A long wait (a map being planned) is tried twice, not once per re-send.
        let attempts = if timeout > self.cfg.timeout { 2 } else { self.cfg.retries + 1 };
        let env = Envelope::new(seq, body);
        let mut line = [0u8; MAX_Q_LINE + 1];
        let n = encode_q_line(&env, &mut line).map_err(|e| OnBoardError::Frame {
            what: format!("{:?}", env.body),
            status: e.status(),
        })?;
        for _ in 0..attempts {
            self.write_line(&line[..n])?;
            let deadline = self.clock.now() + timeout;
            while let Some(l) = self.line(deadline)? {
                if let Ok(reply) = parse_q_frame_reply(&l) {
                    if reply.seq == seq {
                        return Ok(Got::Frame(Box::new(reply)));
                    }
                    continue;
                }
                match parse_q_reply(&l) {
                    Ok(QReply::Status { status, seq: Some(s) }) if s == seq => {
                        return Ok(Got::Status(status))
                    }
                    // Damaged on the way (or a reply to an earlier line): send it again.
                    Ok(QReply::Status {
                        status: FrameStatus::Hex | FrameStatus::Cobs | FrameStatus::Crc,
                        seq: None,
                    }) => break,
                    Ok(QReply::Status { status, seq: None }) => {
                        return Err(OnBoardError::Frame { what: kind(&env.body), status })
                    }
                    _ if l == b"$" => {
                        return Err(OnBoardError::Stock { port: self.name.clone() });
                    }
                    _ => {}
                }
            }
        }
        Err(OnBoardError::NoReply { port: self.name.clone(), what: kind(&env.body) })
    }

    /// One frame of a transfer: `Ok(status)` for `ok` and `done`, any other status an error.
    pub fn frame(
        &mut self,
        seq: u16,
        body: Body,
        timeout: Duration,
    ) -> Result<FrameStatus, OnBoardError> {
        let what = kind(&body);
        match self.exchange(seq, body, timeout)? {
            Got::Status(s @ (FrameStatus::Ok | FrameStatus::Done)) => Ok(s),
            Got::Status(status) => Err(OnBoardError::Frame { what, status }),
            Got::Frame(_) => Err(OnBoardError::Frame { what, status: FrameStatus::Malformed }),
        }
    }

    /// A frame answered by a frame (`PlanRead`).
    pub fn read(&mut self, seq: u16, body: Body) -> Result<Body, OnBoardError> {
        let what = kind(&body);
        match self.exchange(seq, body, self.cfg.timeout)? {
            Got::Frame(env) => Ok(env.body),
            Got::Status(status) => Err(OnBoardError::Frame { what, status }),
        }
    }
}

/// A body's name for messages.
fn kind(body: &Body) -> String {
    let s = format!("{body:?}");
    s.split(['(', ' ', '{']).next().unwrap_or("frame").to_string()
}
