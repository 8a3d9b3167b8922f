//! An in-process client for the firmware loop with a deterministic, simulated clock.
#![allow(dead_code)]

use khepera_sim::{Firmware, Micros, Probe};

/// Records what the firmware reports.
#[derive(Default, Debug)]
pub struct Log {
    pub poses: Vec<(Micros, khepera_sim::Pose)>,
    pub collisions: Vec<(Micros, khepera_sim::Pose)>,
    pub resets: Vec<Micros>,
    pub onboard: Vec<(Micros, khepera_sim::onboard::OnBoardEvent)>,
}

impl Probe for Log {
    fn pose(&mut self, t: Micros, p: &khepera_sim::Pose) {
        self.poses.push((t, *p));
    }
    fn collision(&mut self, t: Micros, p: &khepera_sim::Pose) {
        self.collisions.push((t, *p));
    }
    fn reset(&mut self, t: Micros) {
        self.resets.push(t);
    }
    fn onboard(&mut self, t: Micros, e: khepera_sim::onboard::OnBoardEvent) {
        self.onboard.push((t, e));
    }
}

/// A host talking to the firmware over an ideal link, 1 ms of simulated time per poll.
pub struct Client<'w> {
    pub fw: Firmware<'w>,
    pub now: Micros,
    pub log: Log,
    pub rx: Vec<u8>,
}

pub const TICK_US: Micros = 1_000;

impl<'w> Client<'w> {
    pub fn new(fw: Firmware<'w>) -> Self {
        Self { fw, now: 0, log: Log::default(), rx: Vec::new() }
    }

    /// Send raw bytes, then collect output until a `\r\n`-terminated line arrives or `timeout_us`
    /// of simulated time passes. Returns the line without its terminator.
    pub fn send_raw(&mut self, bytes: &[u8], timeout_us: Micros) -> Option<String> {
        let mut input = bytes;
        let mut out = [0u8; 64];
        let end = self.now + timeout_us;
        loop {
            let r = self.fw.poll(self.now, input, &mut out, &mut self.log);
            input = &input[r.consumed..];
            self.rx.extend_from_slice(&out[..r.written]);
            if let Some(pos) = self.rx.windows(2).position(|w| w == b"\r\n") {
                let line = String::from_utf8_lossy(&self.rx[..pos]).into_owned();
                self.rx.drain(..pos + 2);
                return Some(line);
            }
            if self.now >= end {
                return None;
            }
            self.now += TICK_US;
        }
    }

    /// Send one command line (adds `\n`) and wait up to 1 s for the reply.
    pub fn cmd(&mut self, line: &str) -> String {
        let mut b = line.as_bytes().to_vec();
        b.push(b'\n');
        self.send_raw(&b, 1_000_000).unwrap_or_else(|| panic!("no reply to {line:?}"))
    }

    /// The on-board events so far.
    pub fn log_onboard(&self) -> Vec<khepera_sim::onboard::OnBoardEvent> {
        self.log.onboard.iter().map(|e| e.1).collect()
    }

    /// Let simulated time pass.
    pub fn wait(&mut self, us: Micros) {
        let mut out = [0u8; 64];
        let end = self.now + us;
        while self.now < end {
            self.now = (self.now + 10 * TICK_US).min(end);
            let r = self.fw.poll(self.now, &[], &mut out, &mut self.log);
            self.rx.extend_from_slice(&out[..r.written]);
        }
    }

    /// Poll `R` every 50 ms until it reads `target` and `E` reads zero; returns the time taken.
    pub fn wait_for_counts(&mut self, target: (i32, i32), timeout_us: Micros) -> Micros {
        let start = self.now;
        let want = format!("r,{},{}", target.0, target.1);
        while self.now - start < timeout_us {
            if self.cmd("R") == want && self.cmd("E") == "e,0,0" {
                return self.now - start;
            }
            self.wait(50_000);
        }
        panic!("counters did not reach {target:?} in {timeout_us} us; last R: {}", self.cmd("R"));
    }
}

/// Split `r,<l>,<r>` / `e,<l>,<r>`.
pub fn pair(reply: &str) -> (i32, i32) {
    let f: Vec<&str> = reply.split(',').collect();
    assert_eq!(f.len(), 3, "{reply:?}");
    (f[1].parse().unwrap(), f[2].parse().unwrap())
}
