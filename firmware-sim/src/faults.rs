//! Seeded, deterministic fault injection on the reply path.
//!
//! The injector models a bad link and a flaky robot: it can drop a reply, corrupt one byte of a
//! reply, delay every reply by a fixed latency, and reset the robot (as after a power glitch)
//! once a given number of commands has been answered. Randomness comes from a small
//! [`XorShift64`] generator seeded by the caller, and every reply consumes the same number of
//! draws whatever the outcome, so a given seed and command sequence always give the same faults.

/// Marsaglia's xorshift64* generator: tiny, fast, deterministic. Not for cryptography.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XorShift64 {
    state: u64,
}

impl XorShift64 {
    /// A generator from `seed`; a zero seed (a fixed point of xorshift) is replaced by a constant.
    pub const fn new(seed: u64) -> Self {
        // Mix the seed so that small consecutive seeds give unrelated streams.
        let mut s = seed ^ 0x9E37_79B9_7F4A_7C15;
        s = (s ^ (s >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        s = (s ^ (s >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        s ^= s >> 31;
        if s == 0 {
            s = 0x2545_F491_4F6C_DD1D;
        }
        Self { state: s }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// A uniform float in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (Box–Muller; two uniforms per draw, the second value dropped so
    /// that every call consumes the same number of draws).
    pub fn gaussian(&mut self) -> f64 {
        // 1 - u is in (0, 1]: the logarithm is finite.
        let u = 1.0 - self.next_f64();
        let v = self.next_f64();
        libm::sqrt(-2.0 * libm::log(u)) * libm::cos(2.0 * core::f64::consts::PI * v)
    }

    /// A uniform integer in `0..n` (`n > 0`; returns 0 for `n == 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            0
        } else {
            // Multiply-shift: unbiased enough for fault injection.
            ((self.next_u64() as u128 * n as u128) >> 64) as u64
        }
    }
}

/// What faults to inject. [`FaultConfig::NONE`] is a perfect link and robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig {
    /// Seed of the fault generator.
    pub seed: u64,
    /// Probability in `[0, 1]` that a reply is not sent at all.
    pub drop_rate: f64,
    /// Probability in `[0, 1]` that one byte of a (not dropped) reply is replaced by another.
    pub corrupt_rate: f64,
    /// Delay of every reply, in microseconds of simulated time.
    pub latency_us: u64,
    /// Reset the robot (counters zero, motors stopped, profile and timestamp as at power-on)
    /// once, right after this many commands have been answered.
    pub reset_after: Option<u32>,
    /// With [`Self::reset_after`]: the reset waits for the first position reading (`R`)
    /// answered from then on, so the robot's last reply before the glitch holds where it stopped.
    /// (A glitch between two readings loses the travel since the last one, which no sender can
    /// know: the counters read zero afterwards.)
    pub reset_at_reading: bool,
}

impl FaultConfig {
    /// No faults at all.
    pub const NONE: FaultConfig = FaultConfig {
        seed: 0,
        drop_rate: 0.0,
        corrupt_rate: 0.0,
        latency_us: 0,
        reset_after: None,
        reset_at_reading: false,
    };
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self::NONE
    }
}

/// The fate of one reply, decided by [`FaultInjector::on_reply`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyFate {
    /// Send it as it is.
    Deliver,
    /// Do not send it.
    Drop,
    /// Send it with byte `index` replaced by `byte`.
    Corrupt {
        /// Index of the corrupted byte in the reply.
        index: usize,
        /// The byte sent instead.
        byte: u8,
    },
}

/// Counts of the faults injected so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Replies dropped.
    pub dropped: u32,
    /// Replies with a corrupted byte.
    pub corrupted: u32,
    /// Resets performed.
    pub resets: u32,
}

/// Applies a [`FaultConfig`] to the stream of replies.
#[derive(Clone, Debug)]
pub struct FaultInjector {
    config: FaultConfig,
    rng: XorShift64,
    answered: u32,
    reset_done: bool,
    stats: FaultStats,
}

impl FaultInjector {
    /// An injector for `config`, its generator seeded with `config.seed`.
    pub fn new(config: FaultConfig) -> Self {
        Self {
            config,
            rng: XorShift64::new(config.seed),
            answered: 0,
            reset_done: false,
            stats: FaultStats::default(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FaultConfig {
        &self.config
    }

    /// Faults injected so far.
    pub fn stats(&self) -> FaultStats {
        self.stats
    }

    /// Delay of every reply, in microseconds of simulated time.
    pub fn latency_us(&self) -> u64 {
        self.config.latency_us
    }

    /// Decide the fate of the reply `reply` (the full line, terminator included) and apply a
    /// corruption in place. Line terminators are never corrupted and never produced, so the
    /// framing of the link survives: a client sees a well-framed but wrong line.
    pub fn on_reply(&mut self, reply: &mut [u8]) -> ReplyFate {
        // Always four draws per reply, whatever happens, so the stream stays aligned.
        let drop_roll = self.rng.next_f64();
        let corrupt_roll = self.rng.next_f64();
        let index_roll = self.rng.next_u64();
        let byte_roll = self.rng.next_u64();
        if drop_roll < self.config.drop_rate {
            self.stats.dropped += 1;
            return ReplyFate::Drop;
        }
        let body = reply.iter().take_while(|&&b| b != b'\r' && b != b'\n').count();
        if corrupt_roll < self.config.corrupt_rate && body > 0 {
            let index = ((index_roll as u128 * body as u128) >> 64) as usize;
            let old = reply[index];
            // Any byte except the original and the two terminators: 253 choices.
            // Any byte but the original and the two terminators (step past them deterministically).
            let mut byte = byte_roll as u8;
            while byte == old || byte == b'\n' || byte == b'\r' {
                byte = byte.wrapping_add(1);
            }
            reply[index] = byte;
            self.stats.corrupted += 1;
            return ReplyFate::Corrupt { index, byte };
        }
        ReplyFate::Deliver
    }

    /// Count one answered command (`reading`: it was a position reading); `true` if the robot
    /// must reset now.
    pub fn on_command_answered(&mut self, reading: bool) -> bool {
        self.answered = self.answered.saturating_add(1);
        let now = reading || !self.config.reset_at_reading;
        match self.config.reset_after {
            Some(n) if !self.reset_done && self.answered >= n && now => {
                self.reset_done = true;
                self.stats.resets += 1;
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xorshift_is_deterministic_and_seed_dependent() {
        let mut a = XorShift64::new(7);
        let mut b = XorShift64::new(7);
        let mut c = XorShift64::new(8);
        let sa: [u64; 4] = core::array::from_fn(|_| a.next_u64());
        let sb: [u64; 4] = core::array::from_fn(|_| b.next_u64());
        let sc: [u64; 4] = core::array::from_fn(|_| c.next_u64());
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
        let mut z = XorShift64::new(0);
        assert_ne!(z.next_u64(), 0);
    }

    #[test]
    fn unit_floats_in_range_and_roughly_uniform() {
        let mut r = XorShift64::new(1);
        let mut below_half = 0;
        for _ in 0..10_000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            if x < 0.5 {
                below_half += 1;
            }
        }
        assert!((4_700..5_300).contains(&below_half), "{below_half}");
    }

    #[test]
    fn gaussian_has_unit_variance() {
        let mut r = XorShift64::new(5);
        let n = 20_000;
        let xs: std::vec::Vec<f64> = (0..n).map(|_| r.gaussian()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        // Standard errors of the mean and the variance for n draws: 1/sqrt(n), sqrt(2/n).
        assert!(mean.abs() < 4.0 / (n as f64).sqrt(), "{mean}");
        assert!((var - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "{var}");
    }

    #[test]
    fn corruption_changes_exactly_one_body_byte_and_keeps_terminator() {
        let cfg = FaultConfig { seed: 3, corrupt_rate: 1.0, ..FaultConfig::NONE };
        let mut inj = FaultInjector::new(cfg);
        for _ in 0..2_000 {
            let orig = *b"r,1234,-5678\r\n";
            let mut reply = orig;
            match inj.on_reply(&mut reply) {
                ReplyFate::Corrupt { index, byte } => {
                    assert!(index < orig.len() - 2);
                    assert_ne!(byte, orig[index]);
                    assert!(byte != b'\n' && byte != b'\r');
                    let diff = orig.iter().zip(&reply).filter(|(a, b)| a != b).count();
                    assert_eq!(diff, 1);
                    assert_eq!(&reply[orig.len() - 2..], b"\r\n");
                }
                other => panic!("expected corruption, got {other:?}"),
            }
        }
    }

    #[test]
    fn same_seed_same_faults() {
        let cfg = FaultConfig { seed: 42, drop_rate: 0.3, corrupt_rate: 0.3, ..FaultConfig::NONE };
        let run = || {
            let mut inj = FaultInjector::new(cfg);
            let mut fates = [ReplyFate::Deliver; 200];
            for f in fates.iter_mut() {
                let mut reply = *b"e,100,100\r\n";
                *f = inj.on_reply(&mut reply);
            }
            fates
        };
        assert_eq!(run(), run());
        let fates = run();
        let drops = fates.iter().filter(|f| **f == ReplyFate::Drop).count();
        assert!((30..90).contains(&drops), "{drops}");
    }

    #[test]
    fn reset_fires_once_after_n() {
        let mut inj = FaultInjector::new(FaultConfig { reset_after: Some(3), ..FaultConfig::NONE });
        let fired: [bool; 6] = core::array::from_fn(|_| inj.on_command_answered(false));
        assert_eq!(fired, [false, false, true, false, false, false]);
        assert_eq!(inj.stats().resets, 1);
    }

    #[test]
    fn reset_at_reading_waits_for_a_position_reading() {
        let cfg = FaultConfig { reset_after: Some(3), reset_at_reading: true, ..FaultConfig::NONE };
        let mut inj = FaultInjector::new(cfg);
        let readings = [true, false, false, false, true, true];
        let fired: Vec<bool> = readings.iter().map(|&r| inj.on_command_answered(r)).collect();
        assert_eq!(fired, [false, false, false, false, true, false]);
        assert_eq!(inj.stats().resets, 1);
    }
}
