//! The firmware main loop: bytes in, bytes out, and a clock — no I/O of its own.
//!
//! [`Firmware::poll`] is what a microcontroller's main loop would do each time round: advance the
//! motor controllers and the robot to the current time, send whatever reply bytes are due, and
//! take request bytes from the UART while no reply is pending. Time is injected as microseconds
//! of simulated time, so a test drives it deterministically; the std shell ([`crate::serve`])
//! feeds it wall-clock time multiplied by the speed-up.
//!
//! Determinism: the model advances in fixed steps of [`FirmwareConfig::step_us`] on a grid that
//! starts at 0, whatever the polling pattern; a command is executed at the last grid time not
//! after the `now` it arrived with.

use khepera_protocol::line::{LineEvent, LineReader};
use khepera_protocol::text::{
    encode_reply, parse_command, Command, Echo, ParseError, Reply, MAX_LINE, MAX_REPLY_LEN,
    US_ECHOES,
};

use crate::faults::{FaultConfig, FaultInjector, FaultStats, ReplyFate, XorShift64};
use khepera_protocol::frame::{
    encode_q_frame_reply, encode_q_reply, Envelope, QReply, MAX_Q_FRAME_REPLY,
};

use crate::map::World;
use crate::model::{DriveParams, Pose, Robot};
use crate::onboard::{self, OnBoard, OnBoardMemory, Start};
use crate::sensors;

mod probe;
pub use probe::Probe;

/// Simulated time, microseconds since power-on.
pub type Micros = u64;

/// How far beyond the body the collision check measures the room left, mm (see
/// [`World::disc_slack_mm`]).
pub const SLACK_MARGIN_MM: f64 = 5.0;

/// Period of the Braitenberg controller (`A,0` / `A,1`), µs.
pub const BRAITENBERG_PERIOD_US: Micros = 10_000;

/// Capacity of the pending-reply buffer: the longest text reply or `Q` frame reply.
pub const REPLY_CAP: usize =
    if MAX_REPLY_LEN > MAX_Q_FRAME_REPLY { MAX_REPLY_LEN } else { MAX_Q_FRAME_REPLY };

/// Static configuration of the simulated robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirmwareConfig {
    /// Drive train constants.
    pub drive: DriveParams,
    /// Fault injection.
    pub faults: FaultConfig,
    /// `b` reply: firmware version.
    pub version: u16,
    /// `b` reply: firmware revision.
    pub revision: u16,
    /// Model step, µs of simulated time.
    pub step_us: Micros,
    /// Trace sampling period while moving, µs of simulated time.
    pub trace_period_us: Micros,
    /// Overlap of the body with an obstacle tolerated before it counts as a collision, mm
    /// (0: the exact 130 mm disc). A plan with zero clearance puts the body exactly against the
    /// walls, and the sub-pulse rounding of rotations then grazes them by ~0.02 mm.
    pub contact_tolerance_mm: f64,
    /// Model the serial link at this many baud (10 bits a byte): a reply is sent when the request
    /// and the reply would have crossed the wire (`(request + reply bytes) × 10 / baud` after the
    /// request was taken, plus the latency). 0: an ideal link (a pty has no baud rate).
    pub link_baud: u32,
    /// Seed of the robot's own randomness: wheel slip ([`DriveParams::slip`]) and sensor noise.
    pub noise_seed: u64,
    /// Add noise to the IR and ultrasound readings ([`crate::sensors`]); `false`: exact values.
    pub sensor_noise: bool,
}

/// Mixed into [`FirmwareConfig::noise_seed`] for the sensor noise stream.
const SENSOR_STREAM: u64 = 0x5e_45_0b_0a_11_ce_77_01;

impl Default for FirmwareConfig {
    fn default() -> Self {
        Self {
            drive: DriveParams::KHEPERA3,
            faults: FaultConfig::NONE,
            version: 2,
            revision: 0,
            step_us: 1_000,
            trace_period_us: 20_000,
            contact_tolerance_mm: 0.0,
            link_baud: 0,
            noise_seed: 0,
            sensor_noise: true,
        }
    }
}

/// Counts kept by the firmware.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FirmwareStats {
    /// Lines answered (including those answered with `$`).
    pub commands: u32,
    /// Lines answered with `$`.
    pub rejected: u32,
    /// Collisions.
    pub collisions: u32,
    /// Reply bytes put on the link.
    pub bytes_out: u64,
}

/// Result of one [`Firmware::poll`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PollResult {
    /// Input bytes taken (the rest must be offered again).
    pub consumed: usize,
    /// Output bytes written.
    pub written: usize,
}

/// Braitenberg mode selected by `A`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Braitenberg {
    Off,
    Ir,
    Ultrasound,
}

/// The simulated Khepera III firmware.
#[derive(Debug)]
pub struct Firmware<'w> {
    config: FirmwareConfig,
    robot: Robot,
    world: Option<World<'w>>,
    reader: LineReader<MAX_LINE>,
    faults: FaultInjector,
    now_us: Micros,
    started: bool,
    last_trace_us: Micros,
    was_moving: bool,
    timestamp_base_us: Micros,
    out: [u8; REPLY_CAP],
    out_len: usize,
    out_sent: usize,
    out_due_us: Micros,
    leds: u8,
    braitenberg: Braitenberg,
    next_braitenberg_us: Micros,
    onboard: Option<OnBoard<'w>>,
    /// Ultrasound transducers enabled by `C,0` (bit n-1 = transducer n).
    us_mask: u16,
    /// Sensor noise generator.
    sensor_rng: XorShift64,
    /// The body can move this far before it may touch an obstacle, mm.
    slack_mm: f64,
    /// Distance moved since the last collision check, mm.
    moved_mm: f64,
    stats: FirmwareStats,
}

/// What a request line is answered with.
enum Answer {
    Text(Reply),
    Frame(QReply),
    /// A frame of the on-board plan's read-back.
    Readback(Envelope),
}

/// Why a start pose is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartError {
    /// The body disc at the start pose overlaps an obstacle or leaves the map.
    Collides,
}

impl core::fmt::Display for StartError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the robot's body overlaps an obstacle (or the map border) at the start pose")
    }
}

impl<'w> Firmware<'w> {
    /// A robot powered on at time 0 at `start` (image frame, mm) in `world` (or in empty space).
    pub fn new(
        config: FirmwareConfig,
        world: Option<World<'w>>,
        start: Pose,
    ) -> Result<Self, StartError> {
        if let Some(w) = &world {
            let r = 0.5 * config.drive.body_diameter_mm - config.contact_tolerance_mm.max(0.0);
            if w.disc_collides(start.x_mm, start.y_mm, r.max(0.0)) {
                return Err(StartError::Collides);
            }
        }
        Ok(Self {
            config,
            robot: Robot::with_seed(config.drive, start, config.noise_seed),
            world,
            reader: LineReader::new(),
            faults: FaultInjector::new(config.faults),
            now_us: 0,
            started: false,
            last_trace_us: 0,
            was_moving: false,
            timestamp_base_us: 0,
            out: [0; REPLY_CAP],
            out_len: 0,
            out_sent: 0,
            out_due_us: 0,
            leds: 0,
            braitenberg: Braitenberg::Off,
            next_braitenberg_us: 0,
            onboard: None,
            us_mask: sensors::US_DEFAULT_MASK,
            sensor_rng: XorShift64::new(config.noise_seed ^ SENSOR_STREAM),
            slack_mm: 0.0,
            moved_mm: 0.0,
            stats: FirmwareStats::default(),
        })
    }

    /// Like [`Firmware::new`], with memory for the `Q` extension (compact frames: missions, and
    /// maps planned on board); see [`crate::onboard`].
    pub fn with_onboard(
        config: FirmwareConfig,
        world: Option<World<'w>>,
        start: Pose,
        memory: OnBoardMemory<'w>,
    ) -> Result<Self, StartError> {
        let mut fw = Self::new(config, world, start)?;
        fw.onboard = Some(OnBoard::new(memory));
        Ok(fw)
    }

    /// Pick the robot up and set it down at `pose`, as a person carrying it would: the wheels
    /// stop and do not turn on the way, so the counters keep their values. Refused (the robot
    /// stays) where the body would overlap an obstacle.
    pub fn place(&mut self, pose: Pose) -> Result<(), StartError> {
        if let Some(w) = &self.world {
            if w.disc_collides(pose.x_mm, pose.y_mm, self.contact_radius()) {
                return Err(StartError::Collides);
            }
        }
        self.robot.halt();
        self.robot.pose = pose;
        self.slack_mm = 0.0;
        self.moved_mm = 0.0;
        Ok(())
    }

    /// The on-board mission in progress: `(move being driven, number of moves)`.
    pub fn mission_progress(&self) -> Option<(usize, usize)> {
        self.onboard.as_ref()?.progress()
    }

    /// The configuration.
    pub fn config(&self) -> &FirmwareConfig {
        &self.config
    }

    /// The simulated base (wheels, profile, pose).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The current pose (image frame, mm).
    pub fn pose(&self) -> Pose {
        self.robot.pose
    }

    /// Simulated time reached so far, µs.
    pub fn now_us(&self) -> Micros {
        self.now_us
    }

    /// Counters.
    pub fn stats(&self) -> FirmwareStats {
        self.stats
    }

    /// Faults injected so far.
    pub fn fault_stats(&self) -> FaultStats {
        self.faults.stats()
    }

    /// LED states set by `K` (bit n = LED n).
    pub fn leds(&self) -> u8 {
        self.leds
    }

    /// `true` while a reply is waiting to be sent (no input is taken meanwhile).
    pub fn reply_pending(&self) -> bool {
        self.out_sent < self.out_len
    }

    /// When the pending reply becomes due, if one is waiting.
    pub fn next_reply_due(&self) -> Option<Micros> {
        self.reply_pending().then_some(self.out_due_us)
    }

    /// `true` while the robot moves or will move by itself.
    pub fn is_busy(&self) -> bool {
        !self.robot.is_idle()
            || self.braitenberg != Braitenberg::Off
            || self.onboard.as_ref().is_some_and(OnBoard::is_running)
    }

    /// One round of the main loop at time `now`: advance the model, send due reply bytes into
    /// `output`, and take bytes from `input` while no reply is pending.
    pub fn poll(
        &mut self,
        now: Micros,
        input: &[u8],
        output: &mut [u8],
        probe: &mut impl Probe,
    ) -> PollResult {
        self.advance(now, probe);
        let mut res = PollResult { consumed: 0, written: self.flush(output) };
        while res.consumed < input.len() && !self.reply_pending() {
            let b = input[res.consumed];
            res.consumed += 1;
            self.receive(b, probe);
            res.written += self.flush(&mut output[res.written..]);
        }
        res
    }

    /// Advance the simulation by `dt` µs (see [`Firmware::advance`]).
    pub fn step(&mut self, dt: Micros, probe: &mut impl Probe) {
        self.advance(self.now_us.saturating_add(dt), probe);
    }

    /// Advance the model in fixed steps up to the last step boundary not after `now`.
    pub fn advance(&mut self, now: Micros, probe: &mut impl Probe) {
        if !self.started {
            self.started = true;
            probe.pose(self.now_us, &self.robot.pose);
        }
        let step = self.config.step_us.max(1);
        let dt = step as f64 * 1e-6;
        while self.now_us + step <= now {
            if !self.is_busy() {
                // Nothing moves: jump to the last grid point.
                self.now_us += (now - self.now_us) / step * step;
                break;
            }
            if self.braitenberg != Braitenberg::Off && self.now_us >= self.next_braitenberg_us {
                self.next_braitenberg_us = self.now_us + BRAITENBERG_PERIOD_US;
                self.braitenberg_update();
            }
            let before = self.robot;
            self.robot.step(dt);
            self.now_us += step;
            if let Some(w) = &self.world {
                let p = self.robot.pose;
                self.moved_mm += libm::hypot(p.x_mm - before.pose.x_mm, p.y_mm - before.pose.y_mm);
                // Exact checks, but only once the body may have reached an obstacle.
                if self.moved_mm >= self.slack_mm {
                    self.moved_mm = 0.0;
                    let r = self.contact_radius();
                    match w.disc_slack_mm(p.x_mm, p.y_mm, r, SLACK_MARGIN_MM) {
                        Some(slack) => self.slack_mm = slack,
                        None => {
                            // The body stops at the last free pose; the wheels stall there too.
                            self.robot = before;
                            self.robot.halt();
                            self.braitenberg = Braitenberg::Off;
                            self.stats.collisions += 1;
                            self.slack_mm = 0.0;
                            probe.collision(self.now_us, &self.robot.pose);
                            self.stop_mission(probe);
                        }
                    }
                }
            }
            self.drive_mission(probe);
            let moving = self.robot.is_moving();
            let due = self.now_us - self.last_trace_us >= self.config.trace_period_us;
            if (moving && due) || (self.was_moving && !moving) {
                self.last_trace_us = self.now_us;
                probe.pose(self.now_us, &self.robot.pose);
            }
            self.was_moving = moving;
        }
    }

    fn flush(&mut self, output: &mut [u8]) -> usize {
        if !self.reply_pending() || self.out_due_us > self.now_us {
            return 0;
        }
        let n = (self.out_len - self.out_sent).min(output.len());
        output[..n].copy_from_slice(&self.out[self.out_sent..self.out_sent + n]);
        self.out_sent += n;
        self.stats.bytes_out += n as u64;
        n
    }

    /// Take one byte from the link.
    fn receive(&mut self, byte: u8, probe: &mut impl Probe) {
        let mut line = [0u8; MAX_LINE];
        let len = match self.reader.push(byte) {
            None => return,
            Some(LineEvent::Line(l)) => {
                line[..l.len()].copy_from_slice(l);
                Some(l.len())
            }
            Some(LineEvent::Error(_)) => None,
        };
        let answer = match len {
            Some(n) => self.execute(&line[..n], probe),
            None => Answer::Text(Reply::Unknown),
        };
        let encoded = match &answer {
            Answer::Text(reply) => {
                if *reply == Reply::Unknown {
                    self.stats.rejected += 1;
                }
                encode_reply(reply, &mut self.out).ok()
            }
            Answer::Frame(q) => encode_q_reply(q, &mut self.out).ok(),
            Answer::Readback(env) => encode_q_frame_reply(env, &mut self.out).ok(),
        };
        // Encoding cannot fail (the buffer fits the longest reply); answer `$` rather than nothing.
        let n =
            encoded.unwrap_or_else(|| encode_reply(&Reply::Unknown, &mut self.out).unwrap_or(0));
        self.stats.commands += 1;
        // The request's bytes on the wire: its line (a rejected one: what was read of it) and
        // the line end.
        let request = len.unwrap_or(self.reader.capacity().min(32)) + 1;
        // An ultrasound measurement takes its listening window before the answer can leave.
        let busy = match &answer {
            Answer::Text(Reply::Ultrasound { .. }) => sensors::US_MEASURE_US,
            _ => 0,
        };
        self.queue_reply(n, request, busy);
        let reading = matches!(answer, Answer::Text(Reply::Position { .. }));
        if self.faults.on_command_answered(reading) {
            self.power_glitch();
            self.stop_mission(probe);
            probe.reset(self.now_us);
        }
    }

    /// Send the `n` reply bytes in `self.out` (through the fault injector).
    fn queue_reply(&mut self, n: usize, request_len: usize, busy_us: Micros) {
        match self.faults.on_reply(&mut self.out[..n]) {
            ReplyFate::Drop => {
                self.out_len = 0;
                self.out_sent = 0;
            }
            ReplyFate::Deliver | ReplyFate::Corrupt { .. } => {
                self.out_len = n;
                self.out_sent = 0;
                self.out_due_us = self.now_us
                    + busy_us
                    + self.faults.latency_us()
                    + self.wire_us(request_len + n);
            }
        }
    }

    /// Time `bytes` take on the modelled link, µs (0 for an ideal link).
    fn wire_us(&self, bytes: usize) -> Micros {
        match self.config.link_baud {
            0 => 0,
            baud => (bytes as u64 * 10 * 1_000_000).div_ceil(u64::from(baud)),
        }
    }

    /// As after a power glitch: counters zero, motors stopped, power-on profile, timestamp zero,
    /// LEDs off, partial input forgotten. The pose stays where the robot is.
    fn power_glitch(&mut self) {
        self.robot.power_on_reset();
        self.braitenberg = Braitenberg::Off;
        self.timestamp_base_us = self.now_us;
        self.leds = 0;
        self.us_mask = sensors::US_DEFAULT_MASK;
        self.reader.reset();
    }

    fn timestamp_ms(&self) -> u32 {
        ((self.now_us - self.timestamp_base_us) / 1000) as u32
    }

    fn body_radius(&self) -> f64 {
        0.5 * self.config.drive.body_diameter_mm
    }

    /// Radius of the disc that must not overlap an obstacle.
    fn contact_radius(&self) -> f64 {
        (self.body_radius() - self.config.contact_tolerance_mm.max(0.0)).max(0.0)
    }

    /// Execute one request line; returns the reply.
    fn execute(&mut self, line: &[u8], probe: &mut impl Probe) -> Answer {
        match parse_command(line) {
            Ok(cmd) => {
                if matches!(
                    cmd,
                    Command::Braitenberg(_)
                        | Command::SetSpeed { .. }
                        | Command::MoveTo { .. }
                        | Command::MoveToDirect { .. }
                        | Command::OpenLoop { .. }
                        | Command::ResetMotors
                        | Command::SetPosition { .. }
                ) {
                    self.stop_mission(probe);
                }
                Answer::Text(self.execute_command(cmd))
            }
            Err(ParseError::FrameLine) => self.execute_frame(line, probe),
            Err(_) => Answer::Text(Reply::Unknown),
        }
    }

    /// `Q` lines: the compact-frame extension; a stock robot (no on-board memory) answers `$`.
    fn execute_frame(&mut self, line: &[u8], probe: &mut impl Probe) -> Answer {
        let drive = self.config.drive.to_drive_config();
        let Some(onboard) = &mut self.onboard else {
            return Answer::Text(Reply::Unknown);
        };
        let (answer, start, event) = onboard.handle_line(line, &drive);
        if let Some(e) = event {
            probe.onboard(self.now_us, e);
        }
        if let Some(start) = start {
            self.start_mission(start, probe);
        }
        match answer {
            onboard::Answer::Status(reply) => Answer::Frame(reply),
            onboard::Answer::Frame(env) => Answer::Readback(env),
        }
    }

    /// Begin driving a committed mission (the executor sets the counters and the profile and
    /// commands the first target).
    fn start_mission(&mut self, start: Start, probe: &mut impl Probe) {
        self.braitenberg = Braitenberg::Off;
        let Some(onboard) = &mut self.onboard else { return };
        let (started, finished) = onboard.start(start, &mut self.robot);
        probe.onboard(self.now_us, started);
        if let Some(e) = finished {
            probe.onboard(self.now_us, e);
        }
    }

    /// Between steps: when the current target is reached, go on to the next.
    fn drive_mission(&mut self, probe: &mut impl Probe) {
        let Some(onboard) = &mut self.onboard else { return };
        if let Some(e) = onboard.step(&mut self.robot) {
            probe.onboard(self.now_us, e);
        }
    }

    fn stop_mission(&mut self, probe: &mut impl Probe) {
        if let Some(e) = self.onboard.as_mut().and_then(|o| o.abort()) {
            probe.onboard(self.now_us, e);
        }
    }

    fn execute_command(&mut self, cmd: Command) -> Reply {
        let ack = cmd.ack();
        match cmd {
            Command::Braitenberg(mode) => {
                self.braitenberg = match mode {
                    0 => Braitenberg::Ir,
                    1 => Braitenberg::Ultrasound,
                    2 => {
                        if self.braitenberg != Braitenberg::Off {
                            self.robot.set_speed(0, 0);
                        }
                        Braitenberg::Off
                    }
                    _ => return Reply::Unknown,
                };
            }
            Command::Version => {
                return Reply::Version {
                    version: self.config.version,
                    revision: self.config.revision,
                }
            }
            // Configuration value 0: the enabled ultrasound transducers (manual, Appendix A).
            Command::Configure { index: 0, value } => self.us_mask = value as u16 & 0b11111,
            Command::Configure { .. } | Command::Pid { .. } => {}
            Command::SetSpeed { left, right } => {
                self.braitenberg = Braitenberg::Off;
                self.robot.set_speed(left, right);
            }
            Command::ReadSpeed => {
                let (left, right) = self.robot.speeds();
                return Reply::Speed { left, right };
            }
            Command::MoveTo { left, right } => {
                self.braitenberg = Braitenberg::Off;
                self.robot.move_to(left, right, true);
            }
            Command::MoveToDirect { left, right } => {
                self.braitenberg = Braitenberg::Off;
                self.robot.move_to(left, right, false);
            }
            Command::Ultrasound(n) => {
                if !(1..=5).contains(&n) {
                    return Reply::Unknown;
                }
                return self.ultrasound(n);
            }
            Command::SetPosition { left, right } => self.robot.set_counters(left, right),
            Command::SpeedProfile { max_speed, acc } => self.robot.set_profile(max_speed, acc),
            Command::Led { led, state } => {
                if led >= 8 {
                    return Reply::Unknown;
                }
                if state != 0 {
                    self.leds |= 1 << led;
                } else {
                    self.leds &= !(1 << led);
                }
            }
            Command::OpenLoop { left, right } => {
                self.braitenberg = Braitenberg::Off;
                self.robot.set_open_loop(left, right);
            }
            Command::ResetMotors => {
                self.braitenberg = Braitenberg::Off;
                self.robot.power_on_reset();
            }
            Command::Proximity => {
                let r = self.body_radius();
                let noise = self.config.sensor_noise.then_some(&mut self.sensor_rng);
                let values = sensors::proximity(self.world.as_ref(), &self.robot.pose, r, noise);
                return Reply::Proximity { values, timestamp: self.timestamp_ms() };
            }
            Command::Ambient => {
                return Reply::Ambient {
                    values: sensors::ambient(),
                    timestamp: self.timestamp_ms(),
                };
            }
            Command::ReadPosition => {
                let (left, right) = self.robot.counters();
                return Reply::Position { left, right };
            }
            Command::Battery(n) => {
                return match n {
                    0 => Reply::Battery { value: 7_400, aux: Some(0) }, // mV
                    1 => Reply::Battery { value: 250, aux: Some(0) },   // mA
                    2 => Reply::Battery { value: 250, aux: Some(0) },   // mA
                    3 => Reply::Battery { value: 1_200, aux: None },    // mAh
                    4 => Reply::Battery { value: 30, aux: Some(0) },    // °C
                    5 => Reply::Battery { value: 90, aux: None },       // %
                    _ => Reply::Unknown,
                };
            }
            Command::ResetTimestamp => self.timestamp_base_us = self.now_us,
        }
        ack.unwrap_or(Reply::Unknown)
    }

    /// `g` reply of transducer `n` (1 left 90, 2 left 45, 3 front, 4 right 45, 5 right 90): one
    /// echo, the nearest obstacle in the beam (see [`crate::sensors`]), distance in cm; none if
    /// the transducer is disabled (`C,0`) or nothing lies between 20 cm and 4 m.
    fn ultrasound(&mut self, n: u8) -> Reply {
        let mut echo = [Echo::default(); US_ECHOES];
        let mut echoes = 0;
        if self.us_mask & (1 << (n - 1)) != 0 {
            let r = self.body_radius();
            let noise = self.config.sensor_noise.then_some(&mut self.sensor_rng);
            let cm = sensors::ultrasound_cm(self.world.as_ref(), &self.robot.pose, r, n, noise);
            if let Some(cm) = cm {
                // Amplitude falls with the distance (a plausible figure: the host ignores it).
                let amplitude = (400_000 / u32::from(cm.max(1))).min(u32::from(u16::MAX)) as u16;
                echo[0] = Echo { distance: cm, amplitude, timestamp: self.timestamp_ms() };
                echoes = 1;
            }
        }
        Reply::Ultrasound { echoes, echo, noise: 1_800 }
    }

    /// Obstacle avoidance from the IR readings (`A,0`; `A,1` uses the same sensors).
    fn braitenberg_update(&mut self) {
        let s = sensors::proximity(self.world.as_ref(), &self.robot.pose, self.body_radius(), None);
        let f = |i: usize| (s[i].saturating_sub(sensors::BASE)) as i32;
        // Obstacles on the left speed up the left wheel (turn right), and vice versa.
        let left_obst = f(1) / 2 + f(2) + 2 * f(3);
        let right_obst = f(6) / 2 + f(5) + 2 * f(4);
        let base = 12_000;
        let l = base + 12 * left_obst - 12 * right_obst - 6 * (f(3) + f(4));
        let r = base + 12 * right_obst - 12 * left_obst - 6 * (f(3) + f(4));
        self.robot.set_speed(l, r);
    }
}

#[cfg(test)]
mod tests;
