//! The drive settings of `isoc send` and `isoc calibrate`, one set of options flattened into
//! both: the robot's geometry (wheel base, wheel ratio), the speed profile (speed, acceleration)
//! and the drive constants of its firmware (pulse size, speed units). Written once so that
//! both commands drive a robot the same way: a calibration that drove its squares with other
//! speed units than the mission would measure another robot.

use clap::Args;
use khepera_protocol::motion::{speed_mm_s_to_units, DriveConfig};

use crate::robot::drive_constants::{self, DriveFlags};
use crate::units::parse_positive;

/// The speeds the firmware's regulator accepts, speed units (the Khepera III manual: `J` and
/// `D` take up to 43 000).
pub const SPEED_UNITS_RANGE: std::ops::RangeInclusive<i32> = 1..=43_000;

/// The drive options shared by `isoc send` and `isoc calibrate`.
#[derive(Args, Debug, Clone, PartialEq)]
pub struct DriveArgs {
    /// Wheel travel per encoder pulse, mm [default: the documented value of the firmware the
    /// robot reports: 2.x 0.0466, 3.x 0.03068]. A value nearer to another firmware's is refused
    /// unless --force-drive-constants.
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub mm_per_pulse: Option<f64>,

    /// Take the drive constants of this firmware major version (2 or 3) [default: the version
    /// the robot reports with B; without a robot: 2]. One that contradicts the robot is refused
    /// unless --force-drive-constants.
    #[arg(long, value_name = "MAJOR", value_parser = clap::value_parser!(u16).range(2..=3))]
    pub firmware: Option<u16>,

    /// Drive with --firmware, --mm-per-pulse and --speed-units even where they contradict the
    /// firmware the robot reports.
    #[arg(long)]
    pub force_drive_constants: bool,

    /// Distance between the wheels the robot is driven with, mm (`isoc calibrate` measures it;
    /// a calibration corrects the value it was given).
    #[arg(long, value_name = "MM", value_parser = parse_positive, default_value_t = 88.0)]
    pub wheel_base_mm: f64,

    /// Ratio of the right wheel's diameter to the left's the robot is driven with (`isoc
    /// calibrate` measures it).
    #[arg(long, value_name = "R", value_parser = parse_positive, default_value_t = 1.0)]
    pub wheel_ratio: f64,

    /// Cruise speed of the moves, mm/s [default: J,l15000, 104 mm/s on firmware 2.x, 69 on 3.x].
    #[arg(long, value_name = "MM_S", value_parser = parse_positive)]
    pub speed: Option<f64>,

    /// Acceleration of the J profile, firmware units.
    #[arg(long, value_name = "N", default_value_t = DriveConfig::default().acc,
          value_parser = clap::value_parser!(i32).range(1..))]
    pub acc: i32,

    /// Speed units per mm/s [default: the documented value of the firmware the robot reports:
    /// 2.x 144.01, 3.x 218.72]; refused like --mm-per-pulse when it contradicts the robot.
    #[arg(long, value_name = "UNITS", value_parser = parse_positive)]
    pub speed_units: Option<f64>,
}

impl DriveArgs {
    /// The drive-constant flags.
    pub fn flags(&self) -> DriveFlags {
        DriveFlags {
            firmware: self.firmware,
            mm_per_pulse: self.mm_per_pulse,
            speed_units: self.speed_units,
            force: self.force_drive_constants,
        }
    }

    /// The drive settings these options ask for, on a robot that reported firmware `reported`
    /// (`(major, revision)`; `None` before a robot is asked, or without one: `--firmware`, else
    /// 2.x), with [`DriveConfig::default`]'s compiler settings otherwise. The error says which
    /// option is wrong.
    pub fn config(&self, reported: Option<(u16, u16)>) -> Result<DriveConfig, String> {
        let constants =
            drive_constants::resolve(&self.flags(), reported).map_err(|e| e.to_string())?;
        let mut d = constants.apply(DriveConfig::default());
        d.wheel_base_mm = self.wheel_base_mm;
        d.wheel_ratio = self.wheel_ratio;
        if let Some(v) = self.speed {
            d.max_speed = speed_mm_s_to_units(v, &d);
            if !SPEED_UNITS_RANGE.contains(&d.max_speed) {
                return Err(format!(
                    "--speed {v} mm/s is {} speed units, outside {}..={}",
                    d.max_speed,
                    SPEED_UNITS_RANGE.start(),
                    SPEED_UNITS_RANGE.end()
                ));
            }
        }
        d.acc = self.acc;
        d.validate().map_err(|e| format!("drive settings: {e}"))?;
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        drive: DriveArgs,
    }

    fn parse(args: &[&str]) -> DriveArgs {
        Cli::try_parse_from(std::iter::once("t").chain(args.iter().copied())).unwrap().drive
    }

    #[test]
    fn the_speed_follows_the_reported_firmware() {
        let a = parse(&["--speed", "100", "--acc", "7"]);
        let fw2 = a.config(Some((2, 0))).unwrap();
        let fw3 = a.config(Some((3, 1))).unwrap();
        assert_eq!(fw2.max_speed, 14_401);
        assert_eq!(fw3.max_speed, 21_872);
        assert_eq!((fw2.acc, fw3.acc), (7, 7));
        assert_eq!(fw3.mm_per_pulse, DriveConfig::KHEPERA3_FW3.mm_per_pulse);
        // Without a robot: --firmware, else 2.x.
        assert_eq!(a.config(None).unwrap(), fw2);
        assert_eq!(
            parse(&["--speed", "100", "--acc", "7", "--firmware", "3"]).config(None),
            Ok(fw3)
        );
    }

    #[test]
    fn bad_settings_name_the_option() {
        let e = parse(&["--speed", "400"]).config(Some((2, 0))).unwrap_err();
        assert!(e.starts_with("--speed 400 mm/s is 57604 speed units, outside 1..=43000"), "{e}");
        let e = parse(&["--speed-units", "144.01"]).config(Some((3, 0))).unwrap_err();
        assert!(e.contains("--speed-units 144.01 contradicts the robot"), "{e}");
        assert!(Cli::try_parse_from(["t", "--acc", "0"]).is_err());
    }
}
