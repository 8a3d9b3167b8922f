//! The ROS map frame beside the image frame.
//!
//! The planner works in the image frame: x = column to the right, y = row downwards, origin at
//! the image's top-left corner, pixel `(c, r)` spanning `[c, c+1) x [r, r+1)`. A ROS user wants
//! the plan in the `map` frame that `map_server` publishes the map in: metres, x right, y up.
//!
//! `map_server` defines it by the YAML's `origin: [x, y, yaw]`, the map-frame pose of the
//! occupancy grid's cell (0, 0), which is the image's **bottom-left** pixel (the image's rows are
//! flipped into the grid), with the grid rotated by `yaw` counter-clockwise about that corner.
//! A point `(px, py)` of the image frame is, with resolution `s` metres per pixel and image
//! height `H`:
//!
//! ```text
//! grid:  gx = px * s,  gy = (H - py) * s
//! map:   x = origin.x + cos(yaw) gx - sin(yaw) gy
//!        y = origin.y + sin(yaw) gx + cos(yaw) gy
//! ```
//!
//! A heading of `h` radians in the image frame (from +x towards +y, clockwise on screen) is
//! `yaw - h` in the map frame. An image map without a YAML file has origin (0, 0, 0).

use serde::{Deserialize, Serialize};

/// The map-frame pose of the image's bottom-left corner: a ROS map YAML's `origin`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Rotation of the grid about the corner, radians counter-clockwise.
    pub yaw_rad: f64,
}

impl Origin {
    /// `[x, y, yaw]`, as the YAML file and `plan.json` write it.
    pub fn to_array(self) -> [f64; 3] {
        [self.x_m, self.y_m, self.yaw_rad]
    }

    /// From `[x, y, yaw]`.
    pub fn from_array([x_m, y_m, yaw_rad]: [f64; 3]) -> Self {
        Origin { x_m, y_m, yaw_rad }
    }
}

/// The transform between a map's image frame (pixels) and its ROS map frame (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapFrame {
    /// The origin of the grid.
    pub origin: Origin,
    /// Metres per pixel.
    pub resolution_m_per_px: f64,
    /// Height of the image, pixels (the grid's rows are the image's, flipped).
    pub height_px: f64,
}

/// The name of the frame, as `header.frame_id` gives it.
pub const MAP_FRAME_ID: &str = "map";

impl MapFrame {
    /// The frame of a map of `height_px` rows at `resolution_mm_per_px`, with `origin`.
    pub fn new(origin: Origin, resolution_mm_per_px: f64, height_px: usize) -> Self {
        MapFrame {
            origin,
            resolution_m_per_px: resolution_mm_per_px / 1000.0,
            height_px: height_px as f64,
        }
    }

    /// The map-frame point, metres, of the image-frame point `(px, py)`.
    pub fn to_map(&self, (px, py): (f64, f64)) -> (f64, f64) {
        let s = self.resolution_m_per_px;
        let (gx, gy) = (px * s, (self.height_px - py) * s);
        let (sin, cos) = self.origin.yaw_rad.sin_cos();
        (self.origin.x_m + cos * gx - sin * gy, self.origin.y_m + sin * gx + cos * gy)
    }

    /// The image-frame point, pixels, of the map-frame point `(x, y)` (the inverse of
    /// [`Self::to_map`]).
    pub fn to_pixel(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (dx, dy) = (x - self.origin.x_m, y - self.origin.y_m);
        let (sin, cos) = self.origin.yaw_rad.sin_cos();
        let (gx, gy) = (cos * dx + sin * dy, -sin * dx + cos * dy);
        let s = self.resolution_m_per_px;
        (gx / s, self.height_px - gy / s)
    }

    /// The map-frame heading, radians, of an image-frame heading (from +x towards +y).
    pub fn heading_to_map(&self, image_heading_rad: f64) -> f64 {
        self.origin.yaw_rad - image_heading_rad
    }

    /// Decimal places that print a map-frame coordinate to well within a pixel (a quarter of
    /// a tenth of one), so that a printed start point reads back into the same pixel.
    pub fn decimals(&self) -> usize {
        let step = self.resolution_m_per_px / 40.0;
        (-step.log10()).ceil().clamp(3.0, 9.0) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map_server YAML with a non-zero origin and yaw: `resolution: 0.05`,
    /// `origin: [-1.0, -2.0, pi/2]`, 100 rows.
    fn rotated() -> MapFrame {
        MapFrame::new(
            Origin { x_m: -1.0, y_m: -2.0, yaw_rad: std::f64::consts::FRAC_PI_2 },
            50.0,
            100,
        )
    }

    #[test]
    fn bottom_left_corner_is_the_origin() {
        let f = rotated();
        let (x, y) = f.to_map((0.0, 100.0));
        assert!((x + 1.0).abs() < 1e-12 && (y + 2.0).abs() < 1e-12, "({x}, {y})");
    }

    #[test]
    fn pixel_centres_by_hand() {
        // Pixel (c, r) = (10, 99) is grid cell (10, 0): its centre is (10.5, 0.5) cells =
        // (0.525, 0.025) m along the grid's axes; the grid's x axis points along map +y
        // (yaw = 90°), its y axis along map -x.
        let f = rotated();
        let (x, y) = f.to_map((10.5, 99.5));
        assert!((x - (-1.0 - 0.025)).abs() < 1e-9, "{x}");
        assert!((y - (-2.0 + 0.525)).abs() < 1e-9, "{y}");
        // Without rotation: the same cell is at (-1 + 0.525, -2 + 0.025).
        let g = MapFrame::new(Origin { x_m: -1.0, y_m: -2.0, yaw_rad: 0.0 }, 50.0, 100);
        let (x, y) = g.to_map((10.5, 99.5));
        assert!((x + 0.475).abs() < 1e-9 && (y + 1.975).abs() < 1e-9, "({x}, {y})");
    }

    #[test]
    fn pixel_to_map_round_trips_to_a_micrometre() {
        let f = MapFrame::new(
            Origin { x_m: 3.25, y_m: -7.5, yaw_rad: std::f64::consts::FRAC_PI_6 },
            50.0,
            641,
        );
        for &(px, py) in &[(0.0, 0.0), (0.5, 640.5), (320.25, 17.75), (639.999, 0.001)] {
            let m = f.to_map((px, py));
            let back = f.to_pixel(m);
            let again = f.to_map(back);
            assert!((again.0 - m.0).abs() < 1e-6 && (again.1 - m.1).abs() < 1e-6);
            assert!((back.0 - px).abs() * 0.05 < 1e-6 && (back.1 - py).abs() * 0.05 < 1e-6);
        }
    }

    #[test]
    fn headings_turn_with_the_frame() {
        let f = rotated();
        // Image +x (heading 0) is grid +x, map +y: yaw 90°.
        assert!((f.heading_to_map(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Image +y (down, heading 90°) is grid -y: map +x after the 90° turn, yaw 0.
        assert!(f.heading_to_map(std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(f.decimals(), 3);
        assert_eq!(MapFrame::new(Origin::default(), 7.65, 10).decimals(), 4);
        assert_eq!(MapFrame::new(Origin::default(), 1.0, 10).decimals(), 5);
    }
}
