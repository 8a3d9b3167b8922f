//! What a picture of a plan shows: the map's cells by what the plan does with them, the path
//! coloured by the order of travel, and the colours of each.
//!
//! The SVG ([`crate::pictures::svg`]) draws a scene; the PNG ([`crate::pictures::png`]) is that SVG
//! rendered, so the two pictures are one.

use crate::checker::Masks;
use crate::maps::Map;
use crate::planfile::Leg;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Obstacles.
pub const OBSTACLE: Rgb = [47, 52, 64];
/// Unknown cells (not free for the plan).
pub const UNKNOWN: Rgb = [158, 164, 176];
/// Free space the plan covers.
pub const COVERED: Rgb = [206, 230, 250];
/// Free space the plan could cover but does not (coverable, uncovered).
pub const MISSED: Rgb = [230, 25, 75];
/// Free space no robot in the plan's region can cover.
pub const UNREACHABLE: Rgb = [246, 222, 178];
/// The stripes drawn over [`UNREACHABLE`].
pub const UNREACHABLE_STRIPE: Rgb = [226, 190, 124];
/// The order of travel, first leg to last: a ramp through these colours.
pub const ORDER_RAMP: [Rgb; 5] =
    [[68, 1, 84], [49, 84, 160], [16, 150, 140], [80, 180, 40], [232, 160, 0]];
/// Markers (start badge ring, end square) and their text.
pub const MARK: Rgb = [20, 22, 28];
/// Header text.
pub const TEXT: Rgb = [33, 37, 41];

/// `#rrggbb`.
pub fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The colour of the order ramp at `t` in [0, 1] (0: the first leg, 1: the last).
pub fn order_colour(t: f64) -> Rgb {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let n = ORDER_RAMP.len() - 1;
    let x = t * n as f64;
    let i = (x.floor() as usize).min(n - 1);
    let f = x - i as f64;
    let (a, b) = (ORDER_RAMP[i], ORDER_RAMP[i + 1]);
    let mix = |k: usize| (f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * f).round() as u8;
    [mix(0), mix(1), mix(2)]
}

/// What a map cell shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellClass {
    /// An obstacle.
    Obstacle,
    /// Unknown, planned as an obstacle.
    Unknown,
    /// Free and covered.
    Covered,
    /// Free, coverable, not covered.
    Missed,
    /// Free, not coverable from the plan's region.
    Unreachable,
}

impl CellClass {
    /// The colour of pixel `(x, y)` of this class (the unreachable class is striped).
    pub fn colour(self, x: usize, y: usize) -> Rgb {
        match self {
            CellClass::Obstacle => OBSTACLE,
            CellClass::Unknown => UNKNOWN,
            CellClass::Covered => COVERED,
            CellClass::Missed => MISSED,
            CellClass::Unreachable if ((x + y) / 3).is_multiple_of(2) => UNREACHABLE_STRIPE,
            CellClass::Unreachable => UNREACHABLE,
        }
    }
}

/// The map scale of a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// Millimetres per pixel.
    pub mm_per_px: f64,
    /// Whether the scale is known (from the map file or `--resolution`), not a default.
    pub known: bool,
}

/// One path to draw (a plan has one; a plan of every region one per mission).
#[derive(Clone, Copy, Debug)]
pub struct Track<'a> {
    /// Waypoints, pixels (image frame).
    pub path: &'a [(f64, f64)],
    /// Kind of each leg (`legs[i]` joins `path[i]` and `path[i + 1]`).
    pub legs: &'a [Leg],
}

/// A plan to draw on its map.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// The map as planned (speck filter and unknown cells applied).
    pub map: &'a Map,
    /// Covered and coverable pixels from the independent checker ([`crate::checker`]).
    pub masks: &'a Masks,
    /// Robot diameter, pixels.
    pub robot_width_px: f64,
    /// The paths, in the order they are driven.
    pub tracks: &'a [Track<'a>],
    /// Header lines (title first).
    pub header: &'a [String],
    /// The map scale.
    pub scale: Scale,
}

/// One leg in the order of travel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrderedLeg {
    /// From, pixels.
    pub a: (f64, f64),
    /// To, pixels.
    pub b: (f64, f64),
    /// Main or auxiliary.
    pub kind: Leg,
    /// Position in the order: 0 for the first leg, 1 for the last.
    pub t: f64,
    /// For the first leg of a run of main legs (a main segment, or a completion piece driven as
    /// one), its number in the order of travel (from 1): what the summary counts as "main legs"
    /// ([`crate::planfile::main_leg_runs`]).
    pub lane: Option<usize>,
}

impl Scene<'_> {
    /// The class of map pixel `(x, y)`.
    pub fn class(&self, x: usize, y: usize) -> CellClass {
        let i = y * self.map.width() + x;
        if !self.map.free()[i] {
            return if self.map.is_unknown(x as i64, y as i64) {
                CellClass::Unknown
            } else {
                CellClass::Obstacle
            };
        }
        match (self.masks.covered[i], self.masks.coverable[i]) {
            (true, _) => CellClass::Covered,
            (false, true) => CellClass::Missed,
            (false, false) => CellClass::Unreachable,
        }
    }

    /// Every leg of every track, in the order of travel, with its place in the order (by
    /// distance driven, so the colour changes evenly along the path) and main leg numbers.
    pub fn ordered_legs(&self) -> Vec<OrderedLeg> {
        let total: f64 = self
            .tracks
            .iter()
            .flat_map(|t| t.path.windows(2))
            .map(|s| (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1))
            .sum();
        let mut out = Vec::new();
        let (mut done, mut lanes) = (0.0, 0);
        for t in self.tracks {
            let mut previous = Leg::Aux;
            for (i, s) in t.path.windows(2).enumerate() {
                let len = (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1);
                let kind = t.legs.get(i).copied().unwrap_or(Leg::Aux);
                let lane = (kind == Leg::Main && previous != Leg::Main).then(|| {
                    lanes += 1;
                    lanes
                });
                previous = kind;
                let mid = if total > 0.0 { (done + len / 2.0) / total } else { 0.0 };
                out.push(OrderedLeg { a: s[0], b: s[1], kind, t: mid, lane });
                done += len;
            }
        }
        out
    }

    /// Whether a leg of this kind and length carries a direction arrow.
    pub fn has_arrow(&self, leg: &OrderedLeg) -> bool {
        let len = (leg.b.0 - leg.a.0).hypot(leg.b.1 - leg.a.1);
        let min = match leg.kind {
            Leg::Main => 3.0,
            Leg::Aux => 1.5,
        };
        len >= min * self.robot_width_px
    }

    /// Total length of the tracks, pixels.
    pub fn length_px(&self) -> f64 {
        self.ordered_legs().iter().map(|l| (l.b.0 - l.a.0).hypot(l.b.1 - l.a.1)).sum()
    }
}

/// A round length for a scale bar of about `target` units: 1, 2 or 5 times a power of ten.
pub fn nice_length(target: f64) -> f64 {
    if !(target.is_finite() && target > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(target.log10().floor());
    let m = target / p;
    let k = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    k * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_runs_from_first_to_last() {
        assert_eq!(order_colour(0.0), ORDER_RAMP[0]);
        assert_eq!(order_colour(1.0), ORDER_RAMP[4]);
        assert_eq!(order_colour(0.5), ORDER_RAMP[2]);
        assert_eq!(order_colour(-3.0), ORDER_RAMP[0]);
        assert_eq!(order_colour(f64::NAN), ORDER_RAMP[0]);
    }

    #[test]
    fn nice_lengths() {
        assert_eq!(nice_length(1234.0), 1000.0);
        assert_eq!(nice_length(0.3), 0.2);
        assert_eq!(nice_length(7.0), 5.0);
        assert_eq!(nice_length(20.0), 20.0);
        assert_eq!(nice_length(0.0), 1.0);
    }
}
