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
//!
//! The modules: [`encode`] and [`parse`]; the commands, replies and their limits are here.

mod encode;
mod parse;

use encode::{emit_command, emit_reply, Counter};
pub use encode::{encode_command, encode_reply};
pub(crate) use parse::parse_field;
pub use parse::{is_frame_line, parse_command, parse_reply};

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

#[cfg(test)]
mod tests;
