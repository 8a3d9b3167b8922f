//! A stop's readings: the sensors the filter uses, read over the [`Link`] (with what they cost
//! on the wire).

use std::io::{Read, Write};

use khepera_protocol::text::{Command, Reply};

use super::Readings;
use crate::robot::{Clock, Link, LinkStats, RobotError};

/// The ultrasound transducers: all five enabled (configuration value 0, manual Appendix A).
pub const US_ALL: i16 = 0b11111;

/// Read the sensors the filter uses: the nine horizontal IR values and the five echoes, each
/// the mean of `us_repeats` measurements (no echo if any of them had none).
pub fn read_sensors<P: Read + Write, C: Clock>(
    link: &mut Link<P, C>,
    us_repeats: u32,
) -> Result<Readings, RobotError> {
    let mut r = Readings::default();
    if let Reply::Proximity { values, .. } = link.request(&Command::Proximity)? {
        let mut ir = [0u16; 9];
        ir.copy_from_slice(&values[..9]);
        r.ir = Some(ir);
    }
    let n = us_repeats.max(1);
    for (i, slot) in r.us.iter_mut().enumerate() {
        let mut sum = Some(0.0);
        for _ in 0..n {
            if let Reply::Ultrasound { echoes, echo, .. } =
                link.request(&Command::Ultrasound(i as u8 + 1))?
            {
                sum =
                    sum.and_then(|s| (echoes > 0).then(|| s + f64::from(echo[0].distance) * 10.0));
            }
        }
        *slot = Some(sum.map(|s| s / f64::from(n)));
    }
    Ok(r)
}

pub(super) fn sub(a: LinkStats, b: LinkStats) -> (u64, u64) {
    (
        a.lines_sent - b.lines_sent,
        (a.bytes_sent + a.bytes_received) - (b.bytes_sent + b.bytes_received),
    )
}
