//! What a picture of a plan shows, shared by the SVG and PNG renderers.

use crate::check::Masks;
use crate::mapio::Map;
use crate::planio::Leg;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Obstacles.
pub const OBSTACLE: Rgb = [47, 52, 64];
/// Free space.
pub const FREE: Rgb = [255, 255, 255];
/// Free space no robot in the start's region can cover.
pub const UNREACHABLE: Rgb = [246, 222, 178];
/// The stripes drawn over [`UNREACHABLE`].
pub const UNREACHABLE_STRIPE: Rgb = [232, 196, 132];
/// The covered area (the robot's footprint), drawn translucent.
pub const FOOTPRINT: Rgb = [77, 171, 247];
/// Opacity of the footprint.
pub const FOOTPRINT_OPACITY: f64 = 0.35;
/// Main segments.
pub const MAIN: Rgb = [24, 72, 150];
/// Auxiliary segments.
pub const AUX: Rgb = [232, 89, 12];
/// The start marker.
pub const START: Rgb = [47, 158, 68];
/// The end marker.
pub const END: Rgb = [224, 49, 49];
/// Header text.
pub const TEXT: Rgb = [33, 37, 41];

/// `#rrggbb`.
pub fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A plan to draw on its map.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// The map.
    pub map: &'a Map,
    /// Covered / coverable masks from [`crate::check`]: shade the unreachable free space and
    /// (in the PNG) tint exactly the covered pixels. Without them the PNG draws the footprint
    /// geometrically and nothing is marked unreachable.
    pub masks: Option<&'a Masks>,
    /// Robot diameter, pixels.
    pub robot_width_px: f64,
    /// Waypoints, pixels (image frame).
    pub path: &'a [(f64, f64)],
    /// Kind of each leg (`legs[i]` joins `path[i]` and `path[i + 1]`).
    pub legs: &'a [Leg],
    /// Header lines (title first).
    pub header: &'a [String],
}

impl Scene<'_> {
    /// The legs with their kind: `(a, b, kind)`.
    pub fn legs_with_kind(&self) -> impl Iterator<Item = ((f64, f64), (f64, f64), Leg)> + '_ {
        self.path
            .windows(2)
            .enumerate()
            .map(|(i, s)| (s[0], s[1], self.legs.get(i).copied().unwrap_or(Leg::Aux)))
    }

    /// The colour of map pixel `(x, y)`: obstacle, free, or (striped) unreachable.
    pub fn base_colour(&self, x: usize, y: usize) -> Rgb {
        let i = y * self.map.width() + x;
        if !self.map.free()[i] {
            return OBSTACLE;
        }
        match self.masks {
            Some(m) if !m.coverable[i] => {
                if (x + y) / 3 % 2 == 0 {
                    UNREACHABLE_STRIPE
                } else {
                    UNREACHABLE
                }
            }
            _ => FREE,
        }
    }

    /// Width of a main-segment stroke, map pixels.
    pub fn main_stroke(&self) -> f64 {
        (self.robot_width_px * 0.09).clamp(0.8, 4.0)
    }

    /// Width of an auxiliary stroke, map pixels.
    pub fn aux_stroke(&self) -> f64 {
        self.main_stroke() * 0.7
    }

    /// Dash and gap of auxiliary strokes, map pixels.
    pub fn aux_dash(&self) -> (f64, f64) {
        let u = (self.robot_width_px / 17.0).clamp(0.4, 3.0);
        (4.0 * u, 3.0 * u)
    }

    /// Direction arrows, one per main leg long enough to carry one: triangles
    /// `[tip, left, right]` in map pixels.
    pub fn arrows(&self) -> Vec<[(f64, f64); 3]> {
        let size = self.main_stroke() * 2.2;
        self.legs_with_kind()
            .filter(|&(a, b, k)| {
                k == Leg::Main && (b.0 - a.0).hypot(b.1 - a.1) >= 3.0 * self.robot_width_px
            })
            .map(|(a, b, _)| {
                let len = (b.0 - a.0).hypot(b.1 - a.1);
                let (ux, uy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
                let (nx, ny) = (-uy, ux);
                let m = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
                let back = (m.0 - ux * size * 0.7, m.1 - uy * size * 0.7);
                [
                    (m.0 + ux * size, m.1 + uy * size),
                    (back.0 + nx * size * 0.85, back.1 + ny * size * 0.85),
                    (back.0 - nx * size * 0.85, back.1 - ny * size * 0.85),
                ]
            })
            .collect()
    }

    /// Radius of the start / end markers, map pixels.
    pub fn marker_radius(&self) -> f64 {
        (self.robot_width_px * 0.3).max(2.0)
    }
}
