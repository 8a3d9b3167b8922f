//! The Khepera III serial text command set: typed requests ([`Command`]) and replies ([`Reply`]),
//! encoded into caller buffers and parsed from single lines.
//!
//! Framing (see `docs/khepera3-protocol.md`):
//! - a request is one upper-case letter, then comma-separated arguments, then `\n`;
//!   arguments wider than 8 bits carry a type prefix (`d` 16-bit, `l` 32-bit) and
//!   [`encode_command`] always writes the prefix where the robot's table shows one;
//! - a reply is the same letter in lower case, then comma-separated plain decimal values,
//!   then `\r\n`; `$\r\n` answers an unknown or malformed command ([`Reply::Unknown`]).
//!
//! Parsing ([`parse_command`], [`parse_reply`]) takes one line *without* its terminator (as
//! handed out by [`crate::line::LineReader`]). It is strict about structure (exact letter, exact
//! field count, decimal digits) and lenient about prefixes: every numeric field may carry an
//! optional `d` or `l` prefix; a `d` field must fit 16 bits, an `l` field 32 bits, and the value
//! must fit the field's type. `Q` (compact frames) is not a [`Command`]: lines starting with `Q`
//! or `q` parse as [`ParseError::FrameLine`] and are decoded by [`crate::frame`].
//!
//! Reply layouts where the protocol document is silent follow K-Team's `kh3server.c`:
//! - `G,<n>` → `g,<echoes>,<d1>,<a1>,<t1>,…,<d5>,<a5>,<t5>,<noise>` (always 5 echo slots:
//!   distance, amplitude, timestamp; see [`Echo`]);
//! - `V,<n>` → `v,<value>` or `v,<value>,<aux>` (the second field exists for voltage, currents
//!   and temperature; [`Reply::Battery`] keeps it as an `Option`).
//!
//! ```
//! use khepera_protocol::text::{encode_command, parse_command, Command};
//! let mut buf = [0u8; 32];
//! let n = encode_command(&Command::SetSpeed { left: 20000, right: 20000 }, &mut buf).unwrap();
//! assert_eq!(&buf[..n], b"D,l20000,l20000\n");
//! assert_eq!(parse_command(&buf[..n - 1]), Ok(Command::SetSpeed { left: 20000, right: 20000 }));
//! ```

use core::fmt;

/// Bounded line length used by the robot and the host for every line on the link, in bytes
/// without the terminator. It is sized for the longest line that exists: a `Q` line carrying a
/// hex-encoded frame ([`crate::frame::MAX_Q_LINE`] = `2 + 2 * MAX_FRAME_COBS` = 428 bytes in
/// format version 1), with headroom for later format versions (checked at compile time).
/// Text commands need at most [`MAX_COMMAND_LEN`], text replies [`MAX_REPLY_LEN`].
pub const MAX_LINE: usize = 600;

/// Longest encoded [`Command`], terminator included (`H,d255,d-32768,d-32768,d-32768\n` = 31).
pub const MAX_COMMAND_LEN: usize = 32;

/// Longest encoded [`Reply`], terminator included (a `g` reply with every field at its maximum:
/// 130 bytes).
pub const MAX_REPLY_LEN: usize = 130;

/// Number of IR sensors in `N`/`O` replies.
pub const IR_SENSORS: usize = 11;

/// Number of echo slots in a `g` (ultrasound) reply.
pub const US_ECHOES: usize = 5;

/// Names of the 11 IR sensors in reply order (`N`, `O`).
pub const IR_SENSOR_NAMES: [&str; IR_SENSORS] = [
    "back-left",
    "left 90",
    "left 45",
    "front-left",
    "front-right",
    "right 45",
    "right 90",
    "back-right",
    "back",
    "ground-right",
    "ground-left",
];

/// A request to the robot (every letter of the Khepera III table except `Q`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Command {
    /// `A,<mode>`: Braitenberg mode (0 IR, 1 ultrasound, 2 stop).
    Braitenberg(u8),
    /// `B`: firmware version.
    Version,
    /// `C,<index>,d<value>`: set a firmware configuration value.
    Configure {
        /// Configuration index.
        index: u8,
        /// Value.
        value: i16,
    },
    /// `D,l<left>,l<right>`: wheel speeds in speed units.
    SetSpeed {
        /// Left wheel speed.
        left: i32,
        /// Right wheel speed.
        right: i32,
    },
    /// `E`: read wheel speeds.
    ReadSpeed,
    /// `F,l<left>,l<right>`: go to absolute encoder targets with the trapezoidal profile (`J`).
    MoveTo {
        /// Left wheel target (counts).
        left: i32,
        /// Right wheel target (counts).
        right: i32,
    },
    /// `G,<n>`: read ultrasound transceiver `n` (1..=5).
    Ultrasound(u8),
    /// `H,d<loop>,d<kp>,d<ki>,d<kd>`: PID gains; loop 0 speed, 1 position.
    Pid {
        /// 0 speed loop, 1 position loop.
        loop_: u8,
        /// Proportional gain.
        kp: i16,
        /// Integral gain.
        ki: i16,
        /// Derivative gain.
        kd: i16,
    },
    /// `I,l<left>,l<right>`: set the 32-bit position counters.
    SetPosition {
        /// Left counter.
        left: i32,
        /// Right counter.
        right: i32,
    },
    /// `J,l<max_speed>,l<acc>`: speed profile used by `F`.
    SpeedProfile {
        /// Maximum speed (speed units).
        max_speed: i32,
        /// Acceleration (firmware units).
        acc: i32,
    },
    /// `K,<led>,<state>`: set an LED.
    Led {
        /// LED number.
        led: u8,
        /// State.
        state: u8,
    },
    /// `L,l<left>,l<right>`: open-loop (PWM) speed.
    OpenLoop {
        /// Left PWM.
        left: i32,
        /// Right PWM.
        right: i32,
    },
    /// `M`: re-initialise the motor controllers.
    ResetMotors,
    /// `N`: read the proximity (IR) sensors.
    Proximity,
    /// `O`: read the ambient light sensors.
    Ambient,
    /// `P,l<left>,l<right>`: go to absolute encoder targets without profile.
    MoveToDirect {
        /// Left wheel target (counts).
        left: i32,
        /// Right wheel target (counts).
        right: i32,
    },
    /// `R`: read the position counters.
    ReadPosition,
    /// `V,<n>`: battery status, n = 0 voltage, 1 current, 2 average current, 3 remaining
    /// capacity, 4 temperature, 5 relative capacity.
    Battery(u8),
    /// `Z`: reset the timestamp.
    ResetTimestamp,
}

/// One ultrasound echo slot of a `g` reply.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Echo {
    /// Distance (firmware units, cm on firmware 2.x).
    pub distance: u16,
    /// Amplitude.
    pub amplitude: u16,
    /// Timestamp.
    pub timestamp: u32,
}

/// A reply from the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reply {
    /// `a`
    Braitenberg,
    /// `b,<version>,<revision>`
    Version {
        /// Firmware version.
        version: u16,
        /// Firmware revision.
        revision: u16,
    },
    /// `c`
    Configure,
    /// `d`
    SetSpeed,
    /// `e,<left>,<right>`: wheel speeds.
    Speed {
        /// Left speed.
        left: i32,
        /// Right speed.
        right: i32,
    },
    /// `f`
    MoveTo,
    /// `g,<echoes>,<5 × distance,amplitude,timestamp>,<noise>`
    Ultrasound {
        /// Number of valid echoes.
        echoes: u16,
        /// The 5 echo slots (unused ones are zero).
        echo: [Echo; US_ECHOES],
        /// Noise level.
        noise: u16,
    },
    /// `h`
    Pid,
    /// `i`
    SetPosition,
    /// `j`
    SpeedProfile,
    /// `k`
    Led,
    /// `l`
    OpenLoop,
    /// `m`
    ResetMotors,
    /// `n,<11 values>,<timestamp>`
    Proximity {
        /// IR values in [`IR_SENSOR_NAMES`] order.
        values: [u16; IR_SENSORS],
        /// Timestamp.
        timestamp: u32,
    },
    /// `o,<11 values>,<timestamp>`
    Ambient {
        /// Ambient values in [`IR_SENSOR_NAMES`] order.
        values: [u16; IR_SENSORS],
        /// Timestamp.
        timestamp: u32,
    },
    /// `p`
    MoveToDirect,
    /// `r,<left>,<right>`: position counters.
    Position {
        /// Left counter.
        left: i32,
        /// Right counter.
        right: i32,
    },
    /// `v,<value>[,<aux>]`
    Battery {
        /// The requested quantity.
        value: i32,
        /// Second field, present for voltage, currents and temperature.
        aux: Option<i32>,
    },
    /// `z`
    ResetTimestamp,
    /// `$`: unknown or malformed command.
    Unknown,
}

impl Command {
    /// The request letter (upper case).
    pub const fn letter(&self) -> u8 {
        match self {
            Command::Braitenberg(_) => b'A',
            Command::Version => b'B',
            Command::Configure { .. } => b'C',
            Command::SetSpeed { .. } => b'D',
            Command::ReadSpeed => b'E',
            Command::MoveTo { .. } => b'F',
            Command::Ultrasound(_) => b'G',
            Command::Pid { .. } => b'H',
            Command::SetPosition { .. } => b'I',
            Command::SpeedProfile { .. } => b'J',
            Command::Led { .. } => b'K',
            Command::OpenLoop { .. } => b'L',
            Command::ResetMotors => b'M',
            Command::Proximity => b'N',
            Command::Ambient => b'O',
            Command::MoveToDirect { .. } => b'P',
            Command::ReadPosition => b'R',
            Command::Battery(_) => b'V',
            Command::ResetTimestamp => b'Z',
        }
    }

    /// The letter a successful reply starts with (lower case).
    pub const fn reply_letter(&self) -> u8 {
        self.letter().to_ascii_lowercase()
    }

    /// The reply for commands whose reply is a bare acknowledgement (`a`, `c`, `d`, `f`, ...);
    /// `None` for commands that return data (`B`, `E`, `G`, `N`, `O`, `R`, `V`).
    pub const fn ack(&self) -> Option<Reply> {
        Some(match self {
            Command::Braitenberg(_) => Reply::Braitenberg,
            Command::Configure { .. } => Reply::Configure,
            Command::SetSpeed { .. } => Reply::SetSpeed,
            Command::MoveTo { .. } => Reply::MoveTo,
            Command::Pid { .. } => Reply::Pid,
            Command::SetPosition { .. } => Reply::SetPosition,
            Command::SpeedProfile { .. } => Reply::SpeedProfile,
            Command::Led { .. } => Reply::Led,
            Command::OpenLoop { .. } => Reply::OpenLoop,
            Command::ResetMotors => Reply::ResetMotors,
            Command::MoveToDirect { .. } => Reply::MoveToDirect,
            Command::ResetTimestamp => Reply::ResetTimestamp,
            Command::Version
            | Command::ReadSpeed
            | Command::Ultrasound(_)
            | Command::Proximity
            | Command::Ambient
            | Command::ReadPosition
            | Command::Battery(_) => return None,
        })
    }

    /// Encoded length in bytes, terminator included.
    pub fn wire_len(&self) -> usize {
        let mut c = Counter(0);
        // Counting never fails.
        let _ = emit_command(self, &mut c);
        c.0
    }
}

impl Reply {
    /// The reply's first byte: the lower-case letter, or `$` for [`Reply::Unknown`].
    pub const fn letter(&self) -> u8 {
        match self {
            Reply::Braitenberg => b'a',
            Reply::Version { .. } => b'b',
            Reply::Configure => b'c',
            Reply::SetSpeed => b'd',
            Reply::Speed { .. } => b'e',
            Reply::MoveTo => b'f',
            Reply::Ultrasound { .. } => b'g',
            Reply::Pid => b'h',
            Reply::SetPosition => b'i',
            Reply::SpeedProfile => b'j',
            Reply::Led => b'k',
            Reply::OpenLoop => b'l',
            Reply::ResetMotors => b'm',
            Reply::Proximity { .. } => b'n',
            Reply::Ambient { .. } => b'o',
            Reply::MoveToDirect => b'p',
            Reply::Position { .. } => b'r',
            Reply::Battery { .. } => b'v',
            Reply::ResetTimestamp => b'z',
            Reply::Unknown => b'$',
        }
    }

    /// True if this reply is the robot's successful answer to `cmd` (same letter).
    pub const fn answers(&self, cmd: &Command) -> bool {
        self.letter() == cmd.reply_letter()
    }

    /// Encoded length in bytes, terminator included.
    pub fn wire_len(&self) -> usize {
        let mut c = Counter(0);
        let _ = emit_reply(self, &mut c);
        c.0
    }
}

/// Encoding failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// The caller's buffer is too small ([`MAX_COMMAND_LEN`] / [`MAX_REPLY_LEN`] always suffice).
    BufferTooSmall,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::BufferTooSmall => f.write_str("output buffer too small"),
        }
    }
}

/// A line is not a valid request or reply. A robot answers any of these with `$`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParseError {
    /// The line is empty.
    Empty,
    /// The first field is not a single letter (e.g. `DX,1` or `,1`).
    BadHeader,
    /// The letter is not in the command (or reply) table.
    UnknownLetter(u8),
    /// A `Q`/`q` compact-frame line: decode it with [`crate::frame`].
    FrameLine,
    /// Fewer arguments than the command needs.
    MissingField,
    /// More arguments than the command takes.
    ExtraField,
    /// A field is not an (optionally `d`/`l`-prefixed, optionally signed) decimal integer.
    BadNumber,
    /// A number does not fit its prefix or its field's type.
    OutOfRange,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::Empty => f.write_str("empty line"),
            ParseError::BadHeader => f.write_str("first field is not a single letter"),
            ParseError::UnknownLetter(b) => {
                if b.is_ascii_graphic() {
                    write!(f, "unknown letter '{}'", *b as char)
                } else {
                    write!(f, "unknown letter 0x{b:02x}")
                }
            }
            ParseError::FrameLine => f.write_str("compact frame line (Q), not a text command"),
            ParseError::MissingField => f.write_str("missing argument"),
            ParseError::ExtraField => f.write_str("too many arguments"),
            ParseError::BadNumber => f.write_str("malformed number"),
            ParseError::OutOfRange => f.write_str("number out of range"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Encoding

/// Byte sink used by the emitters: a bounded writer or a counter.
trait Sink {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EncodeError>;
}

struct Counter(usize);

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

fn emit_command<S: Sink>(cmd: &Command, s: &mut S) -> Result<(), EncodeError> {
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

fn emit_reply<S: Sink>(r: &Reply, s: &mut S) -> Result<(), EncodeError> {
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
/// [`MAX_COMMAND_LEN`] bytes always suffice. On error `buf` may hold a partial line.
pub fn encode_command(cmd: &Command, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let mut w = Writer { buf, pos: 0 };
    emit_command(cmd, &mut w)?;
    Ok(w.pos)
}

/// Encode a reply into `buf` (e.g. `r,123,-4\r\n`); returns the number of bytes written.
/// [`MAX_REPLY_LEN`] bytes always suffice. On error `buf` may hold a partial line.
pub fn encode_reply(r: &Reply, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let mut w = Writer { buf, pos: 0 };
    emit_reply(r, &mut w)?;
    Ok(w.pos)
}

// ---------------------------------------------------------------------------------------------
// Parsing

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

#[cfg(test)]
mod tests {
    use super::*;

    fn enc_c(c: Command) -> ([u8; MAX_COMMAND_LEN], usize) {
        let mut b = [0u8; MAX_COMMAND_LEN];
        let n = encode_command(&c, &mut b).unwrap();
        (b, n)
    }

    #[test]
    fn exact_command_framing() {
        let cases: [(Command, &[u8]); 19] = [
            (Command::Braitenberg(2), b"A,2\n"),
            (Command::Version, b"B\n"),
            (Command::Configure { index: 3, value: -7 }, b"C,3,d-7\n"),
            (Command::SetSpeed { left: 20000, right: 20000 }, b"D,l20000,l20000\n"),
            (Command::ReadSpeed, b"E\n"),
            (Command::MoveTo { left: -5, right: 6 }, b"F,l-5,l6\n"),
            (Command::Ultrasound(3), b"G,3\n"),
            (Command::Pid { loop_: 1, kp: 600, ki: 20, kd: 30 }, b"H,d1,d600,d20,d30\n"),
            (Command::SetPosition { left: 0, right: 0 }, b"I,l0,l0\n"),
            (Command::SpeedProfile { max_speed: 15000, acc: 10 }, b"J,l15000,l10\n"),
            (Command::Led { led: 1, state: 0 }, b"K,1,0\n"),
            (Command::OpenLoop { left: 1, right: -1 }, b"L,l1,l-1\n"),
            (Command::ResetMotors, b"M\n"),
            (Command::Proximity, b"N\n"),
            (Command::Ambient, b"O\n"),
            (Command::MoveToDirect { left: 9, right: 8 }, b"P,l9,l8\n"),
            (Command::ReadPosition, b"R\n"),
            (Command::Battery(5), b"V,5\n"),
            (Command::ResetTimestamp, b"Z\n"),
        ];
        for (c, want) in cases {
            let (b, n) = enc_c(c);
            assert_eq!(&b[..n], want, "{c:?}");
            assert_eq!(c.wire_len(), n);
            assert_eq!(parse_command(&want[..want.len() - 1]), Ok(c));
        }
    }

    #[test]
    fn exact_reply_framing() {
        let mut b = [0u8; MAX_REPLY_LEN];
        let n = encode_reply(&Reply::Position { left: 123, right: -4 }, &mut b).unwrap();
        assert_eq!(&b[..n], b"r,123,-4\r\n");
        let n = encode_reply(&Reply::Unknown, &mut b).unwrap();
        assert_eq!(&b[..n], b"$\r\n");
        let n = encode_reply(&Reply::Battery { value: -12, aux: Some(3) }, &mut b).unwrap();
        assert_eq!(&b[..n], b"v,-12,3\r\n");
        assert_eq!(parse_reply(b"v,87"), Ok(Reply::Battery { value: 87, aux: None }));
        assert_eq!(
            parse_reply(b"n,1,2,3,4,5,6,7,8,9,10,1023,77"),
            Ok(Reply::Proximity { values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 1023], timestamp: 77 })
        );
    }

    #[test]
    fn max_lengths_hold() {
        let c = Command::Pid { loop_: 255, kp: i16::MIN, ki: i16::MIN, kd: i16::MIN };
        assert_eq!(c.wire_len(), 31);
        let c = Command::SetSpeed { left: i32::MIN, right: i32::MIN };
        assert!(c.wire_len() <= MAX_COMMAND_LEN);
        let e = Echo { distance: u16::MAX, amplitude: u16::MAX, timestamp: u32::MAX };
        let r = Reply::Ultrasound { echoes: u16::MAX, echo: [e; US_ECHOES], noise: u16::MAX };
        assert_eq!(r.wire_len(), MAX_REPLY_LEN);
        let r = Reply::Proximity { values: [u16::MAX; IR_SENSORS], timestamp: u32::MAX };
        assert!(r.wire_len() <= MAX_REPLY_LEN);
    }

    #[test]
    fn small_buffer_is_an_error() {
        let mut b = [0u8; 5];
        assert_eq!(
            encode_command(&Command::SetSpeed { left: 1, right: 1 }, &mut b),
            Err(EncodeError::BufferTooSmall)
        );
        assert_eq!(encode_command(&Command::Version, &mut b), Ok(2));
    }

    #[test]
    fn malformed_commands() {
        assert_eq!(parse_command(b""), Err(ParseError::Empty));
        assert_eq!(parse_command(b"X"), Err(ParseError::UnknownLetter(b'X')));
        assert_eq!(parse_command(b"d"), Err(ParseError::UnknownLetter(b'd')));
        assert_eq!(parse_command(b"DD,l1,l2"), Err(ParseError::BadHeader));
        assert_eq!(parse_command(b",1"), Err(ParseError::BadHeader));
        assert_eq!(parse_command(b"D,l1"), Err(ParseError::MissingField));
        assert_eq!(parse_command(b"D,l1,l2,l3"), Err(ParseError::ExtraField));
        assert_eq!(parse_command(b"B,"), Err(ParseError::ExtraField));
        assert_eq!(parse_command(b"D,l1,"), Err(ParseError::BadNumber));
        assert_eq!(parse_command(b"D,lx,l1"), Err(ParseError::BadNumber));
        assert_eq!(parse_command(b"D,l-,l1"), Err(ParseError::BadNumber));
        assert_eq!(parse_command(b"D,f1.0,l1"), Err(ParseError::BadNumber));
        assert_eq!(parse_command(b"D,l2147483648,l1"), Err(ParseError::OutOfRange));
        assert_eq!(parse_command(b"C,1,d40000"), Err(ParseError::OutOfRange));
        assert_eq!(parse_command(b"A,256"), Err(ParseError::OutOfRange));
        assert_eq!(parse_command(b"A,-1"), Err(ParseError::OutOfRange));
        assert_eq!(parse_command(b"D,l99999999999999999999,l1"), Err(ParseError::OutOfRange));
        assert_eq!(parse_command(b"Q,00"), Err(ParseError::FrameLine));
        // Lenient prefixes.
        assert_eq!(parse_command(b"D,20,+30"), Ok(Command::SetSpeed { left: 20, right: 30 }));
        assert_eq!(parse_command(b"A,d1"), Ok(Command::Braitenberg(1)));
        assert_eq!(parse_command(b"D,l-2147483648,d-32768").ok().map(|c| c.letter()), Some(b'D'));
    }

    #[test]
    fn frame_lines() {
        assert!(is_frame_line(b"Q,0011"));
        assert!(is_frame_line(b"q,ok"));
        assert!(is_frame_line(b"Q"));
        assert!(!is_frame_line(b"QQ"));
        assert!(!is_frame_line(b"R"));
    }
}
