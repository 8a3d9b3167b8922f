//! Lengths and points given on the command line.
//!
//! A length always carries its unit: `17px`, `130mm`, `13cm`, `0.13m`. A plain number is refused
//! (`-w 0.35` meant metres once and planned a 0.35 px robot), with a hint naming the units.
//! Millimetres need the map's resolution (mm per pixel) to become pixels.
//!
//! A point is `X,Y` in pixels of the image frame (`20,35` or `20px,35px`) or in metres of the
//! ROS map frame (`1.20m,3.45m`, see [`crate::maps::map_frame`]).

use std::fmt;
use std::str::FromStr;

/// A positive, finite length in pixels or in millimetres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// Pixels of the map.
    Px(f64),
    /// Millimetres in the world.
    Mm(f64),
}

/// Why a length could not be parsed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LengthError {
    /// No number was given.
    #[error("empty length (expected e.g. 17px or 130mm)")]
    Empty,
    /// A number without a unit.
    #[error("'{0}' has no unit: write {0}px (map pixels), {0}mm or {0}m")]
    NoUnit(String),
    /// The number part is not a number.
    #[error("'{0}' is not a length (expected e.g. 17px, 130mm, 13cm or 0.13m)")]
    Malformed(String),
    /// Zero, negative, NaN or infinite.
    #[error("length must be a positive finite number, got '{0}'")]
    NotPositive(String),
}

impl Length {
    /// The length in pixels at `mm_per_px` millimetres per pixel.
    pub fn to_px(self, mm_per_px: f64) -> f64 {
        match self {
            Length::Px(px) => px,
            Length::Mm(mm) => mm / mm_per_px,
        }
    }

    /// The length in millimetres at `mm_per_px` millimetres per pixel.
    pub fn to_mm(self, mm_per_px: f64) -> f64 {
        match self {
            Length::Px(px) => px * mm_per_px,
            Length::Mm(mm) => mm,
        }
    }
}

impl FromStr for Length {
    type Err = LengthError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        if t.is_empty() {
            return Err(LengthError::Empty);
        }
        let lower = t.to_ascii_lowercase();
        // Longest suffixes first: "mm" and "cm" before "m".
        let (num, scale_mm, is_px) = if let Some(n) = lower.strip_suffix("px") {
            (n, 1.0, true)
        } else if let Some(n) = lower.strip_suffix("mm") {
            (n, 1.0, false)
        } else if let Some(n) = lower.strip_suffix("cm") {
            (n, 10.0, false)
        } else if let Some(n) = lower.strip_suffix('m') {
            (n, 1000.0, false)
        } else {
            let bare = lower.as_str();
            return Err(match bare.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => LengthError::NoUnit(t.to_string()),
                Ok(_) => LengthError::NotPositive(t.to_string()),
                Err(_) => LengthError::Malformed(t.to_string()),
            });
        };
        let num = num.trim();
        if num.is_empty() {
            return Err(LengthError::Malformed(t.to_string()));
        }
        let v: f64 = num.parse().map_err(|_| LengthError::Malformed(t.to_string()))?;
        if !v.is_finite() || v <= 0.0 {
            return Err(LengthError::NotPositive(t.to_string()));
        }
        Ok(if is_px { Length::Px(v) } else { Length::Mm(v * scale_mm) })
    }
}

impl fmt::Display for Length {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (v, unit) = match self {
            Length::Px(v) => (*v, "px"),
            Length::Mm(v) => (*v, "mm"),
        };
        // Plain decimals, or an exponent for the very small and very large (1e-30, not 31 zeros).
        if v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
            write!(f, "{v:e} {unit}")
        } else {
            write!(f, "{v} {unit}")
        }
    }
}

/// A positive, finite number (`--resolution`, `--wheel-base`, `--speed`, …): the one parser of
/// every such flag, so that all of them accept and refuse the same text.
pub fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

/// Parses a safety margin: a length with its unit (`10mm`, `1.5px`, `0.02m`) or `0`. A negative
/// one (`-3mm`, which the command line accepts as a value) is refused by name: the margin is
/// how far the body keeps from every obstacle beyond touching, 0 or more.
pub fn parse_margin(s: &str) -> Result<Length, String> {
    let t = s.trim();
    if let Some(rest) = t.strip_prefix('-') {
        let zero = rest.trim_end_matches(|c: char| c.is_ascii_alphabetic());
        if zero.parse::<f64>().is_ok_and(|v| v == 0.0) {
            return parse_margin(rest);
        }
        return Err(format!(
            "margin '{t}' is negative: the margin is how far the robot's body keeps from every obstacle beyond touching, 0 or more (e.g. 0, 10mm, 1.5px, 0.02m)"
        ));
    }
    if let Ok(v) = t.parse::<f64>() {
        if v == 0.0 {
            return Ok(Length::Px(0.0));
        }
        return Err(format!(
            "margin '{t}' has no unit: give it in px, mm or m (e.g. 10mm, 1.5px, 0.02m)"
        ));
    }
    let number = t.trim_end_matches(|c: char| c.is_ascii_alphabetic()).trim();
    let unit = t[number.len()..].trim();
    let unit_known = ["px", "mm", "cm", "m"].iter().any(|u| unit.eq_ignore_ascii_case(u));
    if unit_known && number.parse::<f64>().is_ok_and(|v| v == 0.0) {
        return Ok(Length::Px(0.0));
    }
    t.parse::<Length>().map_err(|_| {
        format!("margin '{t}' is not a length: give 0 or more with its unit (e.g. 0, 10mm, 1.5px, 0.02m)")
    })
}

/// Parses a coverage goal: a percentage of the coverable pixels in `0..=100` (`99.6`, `99.6%`).
pub fn parse_coverage_goal(s: &str) -> Result<f32, String> {
    let t = s.trim();
    let num = t.strip_suffix('%').unwrap_or(t).trim();
    match num.parse::<f32>() {
        Ok(v) if v.is_finite() && (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "coverage goal '{t}' is not a percentage from 0 to 100 (e.g. 99.6 or 99.6%)"
        )),
    }
}

/// Parses a point `X,Y` (pixels, image frame), e.g. `20,35.5`.
pub fn parse_point(s: &str) -> Result<(f64, f64), String> {
    match parse_start(s)? {
        Point::Px(x, y) => Ok((x, y)),
        Point::Metres(..) => Err(format!("'{s}': expected pixels here (e.g. 20,35)")),
    }
}

/// A point given on the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Point {
    /// Pixels of the image frame (x right, y down, origin top-left).
    Px(f64, f64),
    /// Metres of the ROS map frame (x right, y up, the map YAML's origin).
    Metres(f64, f64),
}

impl fmt::Display for Point {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Point::Px(x, y) => write!(f, "{x}, {y} px"),
            Point::Metres(x, y) => write!(f, "{x} m, {y} m (map frame)"),
        }
    }
}

/// Parses a start point: `X,Y` or `Xpx,Ypx` (pixels, image frame) or `Xm,Ym` (metres, map
/// frame), e.g. `20,35.5` or `1.20m,-3.45m`. Both coordinates take the same unit.
pub fn parse_start(s: &str) -> Result<Point, String> {
    let (a, b) = s.split_once(',').ok_or_else(|| {
        format!(
            "'{s}' is not a point (expected X,Y in pixels, e.g. 20,35, or metres, e.g. 1.2m,3.45m)"
        )
    })?;
    let coord = |v: &str| -> Result<(f64, bool), String> {
        let t = v.trim().to_ascii_lowercase();
        let (num, metres) = if let Some(n) = t.strip_suffix("px") {
            (n.to_string(), false)
        } else if let Some(n) = t.strip_suffix('m') {
            if n.ends_with(['m', 'c']) {
                return Err(format!("'{}': a point takes px or m", v.trim()));
            }
            (n.to_string(), true)
        } else {
            (t.clone(), false)
        };
        let x: f64 = num.trim().parse().map_err(|_| format!("'{}' is not a number", v.trim()))?;
        if !x.is_finite() {
            return Err(format!("'{s}' is not a finite point"));
        }
        Ok((x, metres))
    };
    let ((x, mx), (y, my)) = (coord(a)?, coord(b)?);
    match (mx, my) {
        (false, false) => Ok(Point::Px(x, y)),
        (true, true) => Ok(Point::Metres(x, y)),
        _ => Err(format!("'{s}': give both coordinates in the same unit (px or m)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_numbers_only() {
        assert_eq!(parse_positive("1.5"), Ok(1.5));
        assert_eq!(parse_positive(" 88 "), Ok(88.0));
        for bad in ["0", "-1", "-0.0", "nan", "inf", "1e999", "", "x", "1.5mm"] {
            assert_eq!(parse_positive(bad), Err(format!("'{bad}' is not a positive number")));
        }
    }

    #[test]
    fn coverage_goals() {
        assert_eq!(parse_coverage_goal("99.6"), Ok(99.6));
        assert_eq!(parse_coverage_goal(" 99.5% "), Ok(99.5));
        assert_eq!(parse_coverage_goal("0"), Ok(0.0));
        assert_eq!(parse_coverage_goal("100"), Ok(100.0));
        for bad in ["100.01", "-0.5", "inf", "NaN", "", "%", "99,5"] {
            let e = parse_coverage_goal(bad).unwrap_err();
            assert!(e.contains("coverage goal") && e.contains("0 to 100"), "{e}");
        }
    }

    #[test]
    fn parses_units() {
        assert_eq!("17px".parse::<Length>(), Ok(Length::Px(17.0)));
        assert_eq!(" 17.5 PX ".parse::<Length>(), Ok(Length::Px(17.5)));
        assert_eq!("130mm".parse::<Length>(), Ok(Length::Mm(130.0)));
        assert_eq!("13cm".parse::<Length>(), Ok(Length::Mm(130.0)));
        assert_eq!("0.13m".parse::<Length>(), Ok(Length::Mm(130.0)));
    }

    #[test]
    fn rejects_bad_lengths() {
        assert_eq!("".parse::<Length>(), Err(LengthError::Empty));
        assert!(matches!("px".parse::<Length>(), Err(LengthError::Malformed(_))));
        assert!(matches!("abc".parse::<Length>(), Err(LengthError::Malformed(_))));
        assert!(matches!("17in".parse::<Length>(), Err(LengthError::Malformed(_))));
        assert!(matches!("0px".parse::<Length>(), Err(LengthError::NotPositive(_))));
        assert!(matches!("0".parse::<Length>(), Err(LengthError::NotPositive(_))));
        assert!(matches!("-3mm".parse::<Length>(), Err(LengthError::NotPositive(_))));
        assert!(matches!("NaN".parse::<Length>(), Err(LengthError::NotPositive(_))));
        assert!(matches!("inf".parse::<Length>(), Err(LengthError::NotPositive(_))));
    }

    #[test]
    fn a_bare_number_names_the_units() {
        assert_eq!("17".parse::<Length>(), Err(LengthError::NoUnit("17".into())));
        let e = "0.35".parse::<Length>().unwrap_err().to_string();
        assert!(e.contains("0.35px") && e.contains("0.35mm") && e.contains("0.35m"), "{e}");
    }

    #[test]
    fn converts_mm_to_px() {
        let w = Length::Mm(130.0);
        assert!((w.to_px(7.65) - 16.993).abs() < 1e-3);
        assert_eq!(Length::Px(17.0).to_px(7.65), 17.0);
        assert!((Length::Px(17.0).to_mm(7.65) - 130.05).abs() < 1e-9);
    }

    #[test]
    fn parses_points() {
        assert_eq!(parse_point("20,35.5"), Ok((20.0, 35.5)));
        assert_eq!(parse_point(" 1 , 2 "), Ok((1.0, 2.0)));
        assert!(parse_point("20").is_err());
        assert!(parse_point("a,2").is_err());
        assert!(parse_point("inf,2").is_err());
        assert!(parse_point("1m,2m").is_err());
    }

    #[test]
    fn parses_starts_in_px_and_metres() {
        assert_eq!(parse_start("20,35.5"), Ok(Point::Px(20.0, 35.5)));
        assert_eq!(parse_start("20px, 35px"), Ok(Point::Px(20.0, 35.0)));
        assert_eq!(parse_start("1.20m,-3.45m"), Ok(Point::Metres(1.2, -3.45)));
        assert!(parse_start("1.2m,3").unwrap_err().contains("same unit"));
        assert!(parse_start("12mm,3mm").unwrap_err().contains("px or m"));
        assert!(parse_start("xm,3m").is_err());
        assert!(parse_start("3").is_err());
    }
}
