//! Fault injection is deterministic for a given seed, and each fault does what it says.

mod common;

use common::{pair, Client};
use khepera_sim::{FaultConfig, Firmware, FirmwareConfig, Pose};

fn robot(faults: FaultConfig) -> Client<'static> {
    let cfg = FirmwareConfig { faults, ..FirmwareConfig::default() };
    Client::new(Firmware::new(cfg, None, Pose::default()).unwrap())
}

/// A fixed script of 400 commands; the transcript of replies (None: no reply within 200 ms).
fn transcript(faults: FaultConfig) -> (Vec<Option<String>>, khepera_sim::faults::FaultStats) {
    let mut c = robot(faults);
    let script = ["B", "R", "E", "D,l1000,l1000", "N", "F,l5000,l5000", "X", "I,l0,l0"];
    let replies = (0..400)
        .map(|i| {
            let line = format!("{}\n", script[i % script.len()]);
            c.send_raw(line.as_bytes(), 200_000)
        })
        .collect();
    (replies, c.fw.fault_stats())
}

#[test]
fn same_seed_same_faults_other_seed_other_faults() {
    let f = |seed| FaultConfig { seed, drop_rate: 0.1, corrupt_rate: 0.1, ..FaultConfig::NONE };
    let a = transcript(f(7));
    let b = transcript(f(7));
    let c = transcript(f(8));
    assert_eq!(a, b, "deterministic for a seed");
    assert_ne!(a, c, "another seed gives other faults");
    let (replies, stats) = &a;
    assert_eq!(replies.iter().filter(|r| r.is_none()).count(), stats.dropped as usize);
    // 10 % of 400 each, give or take.
    assert!((20..=65).contains(&stats.dropped), "{stats:?}");
    assert!((15..=65).contains(&stats.corrupted), "{stats:?}");
    // The first reply of the script that is not `b,2,0` while `B` was asked is a corruption.
    let bad_b = replies.iter().step_by(8).filter(|r| r.as_deref().is_some_and(|r| r != "b,2,0"));
    for r in bad_b {
        let r = r.as_deref().unwrap();
        // (Read lossily: a non-UTF-8 byte shows as one U+FFFD.)
        assert_eq!(r.chars().count(), 5, "one byte replaced, length kept: {r:?}");
        assert_eq!(r.chars().zip("b,2,0".chars()).filter(|(p, q)| p != q).count(), 1, "{r:?}");
    }
}

#[test]
fn latency_delays_every_reply() {
    let mut c = robot(FaultConfig { latency_us: 80_000, ..FaultConfig::NONE });
    let t0 = c.now;
    assert_eq!(c.cmd("B"), "b,2,0");
    let dt = c.now - t0;
    assert!((80_000..=81_000).contains(&dt), "{dt} us");
    assert!(c.send_raw(b"R\n", 70_000).is_none(), "not before the latency");
    assert_eq!(c.send_raw(b"", 20_000).as_deref(), Some("r,0,0"));
}

#[test]
fn reset_after_n_commands_is_a_power_glitch() {
    let mut c = robot(FaultConfig { reset_after: Some(4), ..FaultConfig::NONE });
    assert_eq!(c.cmd("I,l100,l200"), "i");
    assert_eq!(c.cmd("D,l5000,l5000"), "d");
    c.wait(1_000_000);
    let (l, r) = pair(&c.cmd("R"));
    assert!(l > 100 && r > 200);
    assert_eq!(c.cmd("Z"), "z"); // 4th command: answered, then the robot resets
    assert_eq!(c.log.resets.len(), 1);
    assert_eq!(c.cmd("E"), "e,0,0", "motors stopped");
    assert_eq!(c.cmd("R"), "r,0,0", "counters zero");
    let pose = c.fw.pose();
    c.wait(1_000_000);
    assert_eq!(c.fw.pose(), pose, "stays put");
    assert_eq!(c.cmd("D,l5000,l5000"), "d", "only once: it serves normally afterwards");
    c.wait(1_000_000);
    assert_ne!(c.cmd("R"), "r,0,0");
    assert_eq!(c.log.resets.len(), 1);
}

#[test]
fn every_reply_dropped_still_executes_commands() {
    let mut c = robot(FaultConfig { drop_rate: 1.0, ..FaultConfig::NONE });
    assert!(c.send_raw(b"D,l3000,l3000\n", 500_000).is_none());
    assert!(c.fw.robot().is_moving());
    assert_eq!(c.fw.fault_stats().dropped, 1);
}
