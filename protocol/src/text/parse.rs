//! Parsing one line (its terminator excluded) into a command or a reply: strict about
//! structure, lenient about the `d`/`l` prefixes.

use super::{Command, Echo, ParseError, Reply, IR_SENSORS, US_ECHOES};

/// Parse one decimal field: optional `d`/`l` prefix, optional sign, 1..=19 digits.
pub(crate) fn parse_field(field: &[u8]) -> Result<i64, ParseError> {
    let (limit_lo, limit_hi, rest) = match field.first() {
        Some(b'd') => (i64::from(i16::MIN), i64::from(i16::MAX), &field[1..]),
        Some(b'l') => (i64::from(i32::MIN), i64::from(i32::MAX), &field[1..]),
        _ => (i64::MIN, i64::MAX, field),
    };
    let (neg, digits) = match rest.first() {
        Some(b'-') => (true, &rest[1..]),
        Some(b'+') => (false, &rest[1..]),
        _ => (false, rest),
    };
    if digits.is_empty() || !digits.iter().all(u8::is_ascii_digit) {
        return Err(ParseError::BadNumber);
    }
    let mut v: i64 = 0;
    for &d in digits {
        let d = i64::from(d - b'0');
        v = v
            .checked_mul(10)
            .and_then(|v| if neg { v.checked_sub(d) } else { v.checked_add(d) })
            .ok_or(ParseError::OutOfRange)?;
    }
    if v < limit_lo || v > limit_hi {
        return Err(ParseError::OutOfRange);
    }
    Ok(v)
}

/// The comma-separated fields after the letter.
struct Fields<'a> {
    it: core::slice::Split<'a, u8, fn(&u8) -> bool>,
}

fn is_comma(b: &u8) -> bool {
    *b == b','
}

impl<'a> Fields<'a> {
    fn next<T: TryFrom<i64>>(&mut self) -> Result<T, ParseError> {
        let f = self.it.next().ok_or(ParseError::MissingField)?;
        T::try_from(parse_field(f)?).map_err(|_| ParseError::OutOfRange)
    }

    fn end(mut self) -> Result<(), ParseError> {
        match self.it.next() {
            None => Ok(()),
            Some(_) => Err(ParseError::ExtraField),
        }
    }

    fn is_done(&self) -> bool {
        self.it.clone().next().is_none()
    }
}

/// Split off the header letter; checks it is a single byte.
fn header(line: &[u8]) -> Result<(u8, Fields<'_>), ParseError> {
    let mut it = line.split(is_comma as fn(&u8) -> bool);
    let head = it.next().ok_or(ParseError::Empty)?;
    if line.is_empty() {
        return Err(ParseError::Empty);
    }
    match head {
        [b] if b.is_ascii_alphabetic() || *b == b'$' => Ok((*b, Fields { it })),
        _ => Err(ParseError::BadHeader),
    }
}

/// Parse one request line (without its terminator), e.g. `D,l20000,l20000`.
pub fn parse_command(line: &[u8]) -> Result<Command, ParseError> {
    let (letter, mut f) = header(line)?;
    let cmd = match letter {
        b'A' => Command::Braitenberg(f.next()?),
        b'B' => Command::Version,
        b'C' => Command::Configure { index: f.next()?, value: f.next()? },
        b'D' => Command::SetSpeed { left: f.next()?, right: f.next()? },
        b'E' => Command::ReadSpeed,
        b'F' => Command::MoveTo { left: f.next()?, right: f.next()? },
        b'G' => Command::Ultrasound(f.next()?),
        b'H' => Command::Pid { loop_: f.next()?, kp: f.next()?, ki: f.next()?, kd: f.next()? },
        b'I' => Command::SetPosition { left: f.next()?, right: f.next()? },
        b'J' => Command::SpeedProfile { max_speed: f.next()?, acc: f.next()? },
        b'K' => Command::Led { led: f.next()?, state: f.next()? },
        b'L' => Command::OpenLoop { left: f.next()?, right: f.next()? },
        b'M' => Command::ResetMotors,
        b'N' => Command::Proximity,
        b'O' => Command::Ambient,
        b'P' => Command::MoveToDirect { left: f.next()?, right: f.next()? },
        b'Q' => return Err(ParseError::FrameLine),
        b'R' => Command::ReadPosition,
        b'V' => Command::Battery(f.next()?),
        b'Z' => Command::ResetTimestamp,
        other => return Err(ParseError::UnknownLetter(other)),
    };
    f.end()?;
    Ok(cmd)
}

/// Parse one reply line (without its terminator), e.g. `r,123,-4` or `$`.
pub fn parse_reply(line: &[u8]) -> Result<Reply, ParseError> {
    let (letter, mut f) = header(line)?;
    let r = match letter {
        b'a' => Reply::Braitenberg,
        b'b' => Reply::Version { version: f.next()?, revision: f.next()? },
        b'c' => Reply::Configure,
        b'd' => Reply::SetSpeed,
        b'e' => Reply::Speed { left: f.next()?, right: f.next()? },
        b'f' => Reply::MoveTo,
        b'g' => {
            let echoes = f.next()?;
            let mut echo = [Echo::default(); US_ECHOES];
            for e in &mut echo {
                *e = Echo { distance: f.next()?, amplitude: f.next()?, timestamp: f.next()? };
            }
            Reply::Ultrasound { echoes, echo, noise: f.next()? }
        }
        b'h' => Reply::Pid,
        b'i' => Reply::SetPosition,
        b'j' => Reply::SpeedProfile,
        b'k' => Reply::Led,
        b'l' => Reply::OpenLoop,
        b'm' => Reply::ResetMotors,
        b'n' | b'o' => {
            let mut values = [0u16; IR_SENSORS];
            for v in &mut values {
                *v = f.next()?;
            }
            let timestamp = f.next()?;
            if letter == b'n' {
                Reply::Proximity { values, timestamp }
            } else {
                Reply::Ambient { values, timestamp }
            }
        }
        b'p' => Reply::MoveToDirect,
        b'q' => return Err(ParseError::FrameLine),
        b'r' => Reply::Position { left: f.next()?, right: f.next()? },
        b'v' => {
            let value = f.next()?;
            let aux = if f.is_done() { None } else { Some(f.next()?) };
            Reply::Battery { value, aux }
        }
        b'z' => Reply::ResetTimestamp,
        b'$' => Reply::Unknown,
        other => return Err(ParseError::UnknownLetter(other)),
    };
    f.end()?;
    Ok(r)
}

/// True if `line` is a compact-frame line (`Q,...` request or `q,...` reply), to be handled by
/// [`crate::frame`] instead of [`parse_command`] / [`parse_reply`].
pub fn is_frame_line(line: &[u8]) -> bool {
    matches!(line, [b'Q' | b'q'] | [b'Q' | b'q', b',', ..])
}
