//! Drive constants that follow the robot: the pulse size and the speed units are the ones K-Team
//! documents for the firmware version the robot reports (`B`), not a fixed default.
//!
//! A Khepera III on firmware 2.x counts 0.0466 mm of wheel travel a pulse and 144.01 speed
//! units per mm/s; the firmware 3.x documentation gives 0.03068 mm and 218.72 units. Driving a
//! 3.x robot with the 2.x pulse size makes every move half as long again as planned, into a wall.
//! So the robot's answer decides; a flag may refine a constant (a measured pulse size), but one
//! that is nearer to another firmware's documented value than to the reported one's contradicts
//! the robot and is refused unless forced (`--force-drive-constants`).

use khepera_protocol::motion::DriveConfig;

/// The constants K-Team documents for one firmware major version.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirmwareConstants {
    /// The major version `B` reports.
    pub major: u16,
    /// Wheel travel per encoder pulse, mm.
    pub mm_per_pulse: f64,
    /// Speed units per mm/s.
    pub speed_units_per_mm_s: f64,
}

/// Every firmware with documented constants (`docs`: the Khepera III manual and firmware notes).
pub const DOCUMENTED: [FirmwareConstants; 2] = [
    FirmwareConstants {
        major: 2,
        mm_per_pulse: DriveConfig::KHEPERA3_FW2.mm_per_pulse,
        speed_units_per_mm_s: DriveConfig::KHEPERA3_FW2.speed_units_per_mm_s,
    },
    FirmwareConstants {
        major: 3,
        mm_per_pulse: DriveConfig::KHEPERA3_FW3.mm_per_pulse,
        speed_units_per_mm_s: DriveConfig::KHEPERA3_FW3.speed_units_per_mm_s,
    },
];

/// The firmware assumed when no robot is asked (`--dry-run`) and no `--firmware` is given.
pub const ASSUMED_MAJOR: u16 = 2;

/// The documented constants of firmware `major`, if any.
pub fn documented(major: u16) -> Option<FirmwareConstants> {
    DOCUMENTED.iter().copied().find(|f| f.major == major)
}

/// The drive-constant flags of `isoc send` and `isoc calibrate`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveFlags {
    /// `--firmware`: the major version to take the constants of.
    pub firmware: Option<u16>,
    /// `--mm-per-pulse`.
    pub mm_per_pulse: Option<f64>,
    /// `--speed-units`.
    pub speed_units: Option<f64>,
    /// `--force-drive-constants`: the flags win over what the robot reports.
    pub force: bool,
}

/// The pulse size and speed units to drive with, and where they come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolved {
    /// Wheel travel per encoder pulse, mm.
    pub mm_per_pulse: f64,
    /// Speed units per mm/s.
    pub speed_units_per_mm_s: f64,
    /// The firmware whose documented constants were the base (`None`: all from the flags).
    pub base: Option<u16>,
}

impl Resolved {
    /// `d` with these constants.
    pub fn apply(&self, mut d: DriveConfig) -> DriveConfig {
        d.mm_per_pulse = self.mm_per_pulse;
        d.speed_units_per_mm_s = self.speed_units_per_mm_s;
        d
    }
}

/// Why the constants cannot be settled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConstantsError {
    /// `--firmware` names another version than the robot reports.
    #[error(
        "--firmware {flag} contradicts the robot, which reports firmware {major}.{revision}: drop --firmware (the constants follow the robot), or add --force-drive-constants to drive it as firmware {flag}"
    )]
    FirmwareFlag {
        /// The flag's major version.
        flag: u16,
        /// Reported major version.
        major: u16,
        /// Reported revision.
        revision: u16,
    },
    /// A constant flag is nearer to another firmware's documented value.
    #[error(
        "{flag} {value} contradicts the robot, which reports firmware {major}.{revision} ({documented} documented; {value} is firmware {other}'s): drop {flag} (the constants follow the robot), or add --force-drive-constants"
    )]
    Contradicts {
        /// The flag's name.
        flag: &'static str,
        /// Its value.
        value: f64,
        /// Reported major version.
        major: u16,
        /// Reported revision.
        revision: u16,
        /// The reported firmware's documented value.
        documented: f64,
        /// The firmware whose value the flag is nearer to.
        other: u16,
    },
    /// The robot reports a firmware without documented constants and the flags do not give both.
    #[error(
        "the robot reports firmware {major}.{revision}, whose drive constants are not documented (known: 2.x, 3.x): give both --mm-per-pulse and --speed-units"
    )]
    Undocumented {
        /// Reported major version.
        major: u16,
        /// Reported revision.
        revision: u16,
    },
}

/// One of a firmware's constants.
type Constant = fn(&FirmwareConstants) -> f64;

/// The documented firmware whose value of a constant (`of`) is nearest to `value` (on a log
/// scale: the constants are ratios).
fn nearest(value: f64, of: Constant) -> FirmwareConstants {
    let far = |f: &FirmwareConstants| (value / of(f)).ln().abs();
    let mut best = DOCUMENTED[0];
    for f in &DOCUMENTED[1..] {
        if far(f) < far(&best) {
            best = *f;
        }
    }
    best
}

/// The constants for a robot that reported `reported` (`(major, revision)`; `None`: no robot
/// asked, as in `--dry-run`: `--firmware` or [`ASSUMED_MAJOR`]).
pub fn resolve(
    flags: &DriveFlags,
    reported: Option<(u16, u16)>,
) -> Result<Resolved, ConstantsError> {
    let major = match (reported, flags.firmware) {
        (None, f) => f.unwrap_or(ASSUMED_MAJOR),
        (Some((major, revision)), Some(flag)) if flag != major && !flags.force => {
            return Err(ConstantsError::FirmwareFlag { flag, major, revision });
        }
        (Some(_), Some(flag)) => flag,
        (Some((major, _)), None) => major,
    };
    let base = documented(major);
    if let (Some(b), Some((major, revision)), false) = (base, reported, flags.force) {
        let checks: [(&'static str, Option<f64>, Constant); 2] = [
            ("--mm-per-pulse", flags.mm_per_pulse, |f| f.mm_per_pulse),
            ("--speed-units", flags.speed_units, |f| f.speed_units_per_mm_s),
        ];
        for (flag, value, of) in checks {
            let Some(value) = value else { continue };
            let near = nearest(value, of);
            if near.major != b.major {
                return Err(ConstantsError::Contradicts {
                    flag,
                    value,
                    major,
                    revision,
                    documented: of(&b),
                    other: near.major,
                });
            }
        }
    }
    let pick = |flag: Option<f64>, of: Constant| flag.or(base.map(|b| of(&b)));
    match (
        pick(flags.mm_per_pulse, |f| f.mm_per_pulse),
        pick(flags.speed_units, |f| f.speed_units_per_mm_s),
    ) {
        (Some(mm_per_pulse), Some(speed_units_per_mm_s)) => {
            Ok(Resolved { mm_per_pulse, speed_units_per_mm_s, base: base.map(|b| b.major) })
        }
        _ => {
            let (major, revision) = reported.unwrap_or((major, 0));
            Err(ConstantsError::Undocumented { major, revision })
        }
    }
}

/// What the constants are, for the log.
pub fn describe(r: &Resolved, reported: Option<(u16, u16)>) -> String {
    let from = match (reported, r.base) {
        (Some((v, rev)), Some(b)) if v == b => format!("firmware {v}.{rev}'s documented values"),
        (Some((v, rev)), Some(b)) => {
            format!("firmware {b}'s documented values (forced; the robot reports {v}.{rev})")
        }
        (None, Some(b)) => format!("firmware {b}'s documented values (assumed: no robot asked)"),
        (_, None) => "the flags".to_string(),
    };
    format!(
        "drive constants: {} mm per pulse, {} speed units per mm/s, from {from} unless a flag set them",
        short(r.mm_per_pulse),
        short(r.speed_units_per_mm_s)
    )
}

/// `v` with six decimals at most, without trailing zeros (128.8 / 2764 reads 0.046599).
fn short(v: f64) -> String {
    let s = format!("{v:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flags(mm: Option<f64>, units: Option<f64>, fw: Option<u16>, force: bool) -> DriveFlags {
        DriveFlags { firmware: fw, mm_per_pulse: mm, speed_units: units, force }
    }

    #[test]
    fn the_robot_decides() {
        let r = resolve(&DriveFlags::default(), Some((3, 1))).unwrap();
        assert_eq!((r.mm_per_pulse, r.speed_units_per_mm_s), (0.03068, 218.72));
        let r = resolve(&DriveFlags::default(), Some((2, 0))).unwrap();
        assert_eq!(r.mm_per_pulse, 128.8 / 2764.0);
        assert_eq!(r.speed_units_per_mm_s, 144.01);
        // Without a robot: --firmware, else 2.x.
        let r = resolve(&flags(None, None, Some(3), false), None).unwrap();
        assert_eq!(r.mm_per_pulse, 0.03068);
        assert_eq!(resolve(&DriveFlags::default(), None).unwrap().base, Some(2));
    }

    #[test]
    fn a_flag_may_refine_but_not_contradict() {
        // A measured pulse size near the documented one is taken.
        let r = resolve(&flags(Some(0.0470), None, None, false), Some((2, 0))).unwrap();
        assert_eq!(r.mm_per_pulse, 0.0470);
        // The 2.x pulse size on a 3.x robot is refused, naming both.
        let e = resolve(&flags(Some(0.0466), None, None, false), Some((3, 0))).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("--mm-per-pulse 0.0466") && text.contains("3.0"), "{text}");
        assert!(text.contains("--force-drive-constants"), "{text}");
        let e = resolve(&flags(None, Some(144.01), None, false), Some((3, 0))).unwrap_err();
        assert!(matches!(e, ConstantsError::Contradicts { flag: "--speed-units", .. }), "{e}");
        let e = resolve(&flags(None, None, Some(2), false), Some((3, 0))).unwrap_err();
        assert!(matches!(e, ConstantsError::FirmwareFlag { flag: 2, major: 3, .. }), "{e}");
        // Forced, the flags win.
        let r = resolve(&flags(Some(0.0466), None, None, true), Some((3, 0))).unwrap();
        assert_eq!((r.mm_per_pulse, r.speed_units_per_mm_s), (0.0466, 218.72));
        let r = resolve(&flags(None, None, Some(2), true), Some((3, 0))).unwrap();
        assert_eq!(r.speed_units_per_mm_s, 144.01);
    }

    #[test]
    fn the_log_line_names_the_constants_and_their_source() {
        let r = resolve(&DriveFlags::default(), Some((2, 0))).unwrap();
        assert_eq!(
            describe(&r, Some((2, 0))),
            "drive constants: 0.046599 mm per pulse, 144.01 speed units per mm/s, from firmware 2.0's documented values unless a flag set them"
        );
        let r = resolve(&flags(None, None, Some(2), true), Some((3, 1))).unwrap();
        assert!(describe(&r, Some((3, 1))).contains("(forced; the robot reports 3.1)"));
    }

    #[test]
    fn an_undocumented_firmware_needs_both_constants() {
        let e = resolve(&DriveFlags::default(), Some((4, 2))).unwrap_err();
        assert_eq!(e, ConstantsError::Undocumented { major: 4, revision: 2 });
        assert!(resolve(&flags(Some(0.04), None, None, false), Some((4, 2))).is_err());
        let r = resolve(&flags(Some(0.04), Some(200.0), None, false), Some((4, 2))).unwrap();
        assert_eq!((r.mm_per_pulse, r.base), (0.04, None));
    }
}
