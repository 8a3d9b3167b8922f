//! Encoding commands and replies into caller buffers (the exact bytes the robot's table shows).

use super::{Command, EncodeError, Reply};

// ---------------------------------------------------------------------------------------------
// Encoding

/// Byte sink used by the emitters: a bounded writer or a counter.
pub(super) trait Sink {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EncodeError>;
}

pub(super) struct Counter(pub(super) usize);

impl Sink for Counter {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        self.0 += bytes.len();
        Ok(())
    }
}

struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Sink for Writer<'_> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        let end = self.pos.checked_add(bytes.len()).ok_or(EncodeError::BufferTooSmall)?;
        let dst = self.buf.get_mut(self.pos..end).ok_or(EncodeError::BufferTooSmall)?;
        dst.copy_from_slice(bytes);
        self.pos = end;
        Ok(())
    }
}

/// Write `v` in decimal.
fn put_int<S: Sink>(s: &mut S, v: i64) -> Result<(), EncodeError> {
    let mut tmp = [0u8; 20];
    let mut i = tmp.len();
    let neg = v < 0;
    let mut m = v.unsigned_abs();
    loop {
        i -= 1;
        tmp[i] = b'0' + (m % 10) as u8;
        m /= 10;
        if m == 0 {
            break;
        }
    }
    if neg {
        i -= 1;
        tmp[i] = b'-';
    }
    s.put(&tmp[i..])
}

/// Write `,<prefix><v>`; `prefix` is `b'd'`, `b'l'` or 0 for none.
fn put_arg<S: Sink>(s: &mut S, prefix: u8, v: i64) -> Result<(), EncodeError> {
    if prefix == 0 {
        s.put(b",")?;
    } else {
        s.put(&[b',', prefix])?;
    }
    put_int(s, v)
}

pub(super) fn emit_command<S: Sink>(cmd: &Command, s: &mut S) -> Result<(), EncodeError> {
    s.put(&[cmd.letter()])?;
    match *cmd {
        Command::Braitenberg(n) | Command::Ultrasound(n) | Command::Battery(n) => {
            put_arg(s, 0, n.into())?
        }
        Command::Configure { index, value } => {
            put_arg(s, 0, index.into())?;
            put_arg(s, b'd', value.into())?;
        }
        Command::SetSpeed { left, right }
        | Command::MoveTo { left, right }
        | Command::SetPosition { left, right }
        | Command::OpenLoop { left, right }
        | Command::MoveToDirect { left, right } => {
            put_arg(s, b'l', left.into())?;
            put_arg(s, b'l', right.into())?;
        }
        Command::SpeedProfile { max_speed, acc } => {
            put_arg(s, b'l', max_speed.into())?;
            put_arg(s, b'l', acc.into())?;
        }
        Command::Pid { loop_, kp, ki, kd } => {
            put_arg(s, b'd', loop_.into())?;
            put_arg(s, b'd', kp.into())?;
            put_arg(s, b'd', ki.into())?;
            put_arg(s, b'd', kd.into())?;
        }
        Command::Led { led, state } => {
            put_arg(s, 0, led.into())?;
            put_arg(s, 0, state.into())?;
        }
        Command::Version
        | Command::ReadSpeed
        | Command::ResetMotors
        | Command::Proximity
        | Command::Ambient
        | Command::ReadPosition
        | Command::ResetTimestamp => {}
    }
    s.put(b"\n")
}

pub(super) fn emit_reply<S: Sink>(r: &Reply, s: &mut S) -> Result<(), EncodeError> {
    s.put(&[r.letter()])?;
    match *r {
        Reply::Version { version, revision } => {
            put_arg(s, 0, version.into())?;
            put_arg(s, 0, revision.into())?;
        }
        Reply::Speed { left, right } | Reply::Position { left, right } => {
            put_arg(s, 0, left.into())?;
            put_arg(s, 0, right.into())?;
        }
        Reply::Ultrasound { echoes, echo, noise } => {
            put_arg(s, 0, echoes.into())?;
            for e in &echo {
                put_arg(s, 0, e.distance.into())?;
                put_arg(s, 0, e.amplitude.into())?;
                put_arg(s, 0, e.timestamp.into())?;
            }
            put_arg(s, 0, noise.into())?;
        }
        Reply::Proximity { values, timestamp } | Reply::Ambient { values, timestamp } => {
            for v in values {
                put_arg(s, 0, v.into())?;
            }
            put_arg(s, 0, timestamp.into())?;
        }
        Reply::Battery { value, aux } => {
            put_arg(s, 0, value.into())?;
            if let Some(a) = aux {
                put_arg(s, 0, a.into())?;
            }
        }
        Reply::Braitenberg
        | Reply::Configure
        | Reply::SetSpeed
        | Reply::MoveTo
        | Reply::Pid
        | Reply::SetPosition
        | Reply::SpeedProfile
        | Reply::Led
        | Reply::OpenLoop
        | Reply::ResetMotors
        | Reply::MoveToDirect
        | Reply::ResetTimestamp
        | Reply::Unknown => {}
    }
    s.put(b"\r\n")
}

/// Encode a request into `buf` (e.g. `D,l20000,l20000\n`); returns the number of bytes written.
/// [`MAX_COMMAND_LEN`](super::MAX_COMMAND_LEN) bytes always suffice. On error `buf` may hold a partial line.
pub fn encode_command(cmd: &Command, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let mut w = Writer { buf, pos: 0 };
    emit_command(cmd, &mut w)?;
    Ok(w.pos)
}

/// Encode a reply into `buf` (e.g. `r,123,-4\r\n`); returns the number of bytes written.
/// [`MAX_REPLY_LEN`](super::MAX_REPLY_LEN) bytes always suffice. On error `buf` may hold a partial line.
pub fn encode_reply(r: &Reply, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let mut w = Writer { buf, pos: 0 };
    emit_reply(r, &mut w)?;
    Ok(w.pos)
}
