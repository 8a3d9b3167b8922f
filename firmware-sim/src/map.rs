//! The world the simulated robot lives in: an occupancy map in the image frame.
//!
//! [`World`] is a borrowed, allocation-free view (usable by the firmware loop): a free-space
//! [`BitPlane`] (bit set = free, as in `isoc-core`), a clearance table (distance from each pixel
//! centre to the nearest obstacle pixel centre, pixels) that makes collision checks and ray casts
//! cheap, and the map scale. Outside the map counts as obstacle (the arena has walls).
//!
//! [`MapImage`] (with the `std` feature) loads a PNG or PGM file, thresholds it (grey >= 128 is
//! free, darker is obstacle) and owns the storage a [`World`] borrows.

use isoc_core::grid::bitplane::BitPlane;

/// A map view for the simulation, all in the image frame (x right, y down, origin top-left).
#[derive(Clone, Copy, Debug)]
pub struct World<'a> {
    free: BitPlane<'a>,
    clearance: &'a [f32],
    mm_per_px: f64,
}

/// Why a [`World`] cannot be built from the given parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorldError {
    /// The clearance table does not have one entry per pixel.
    ClearanceSize,
    /// The scale is not a positive finite number.
    BadScale,
}

impl core::fmt::Display for WorldError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WorldError::ClearanceSize => f.write_str("clearance table size does not match the map"),
            WorldError::BadScale => f.write_str("map resolution must be a positive number"),
        }
    }
}

impl<'a> World<'a> {
    /// A world from a free-space plane, its clearance table (row-major, one entry per pixel, see
    /// [`clearance_transform`]) and its scale in mm per pixel.
    pub fn new(
        free: BitPlane<'a>,
        clearance: &'a [f32],
        mm_per_px: f64,
    ) -> Result<Self, WorldError> {
        if clearance.len() != free.width() * free.height() {
            return Err(WorldError::ClearanceSize);
        }
        if !(mm_per_px.is_finite() && mm_per_px > 0.0) {
            return Err(WorldError::BadScale);
        }
        Ok(Self { free, clearance, mm_per_px })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.free.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.free.height()
    }

    /// Scale, mm per pixel.
    pub fn mm_per_px(&self) -> f64 {
        self.mm_per_px
    }

    /// `true` if pixel `(x, y)` is an obstacle or outside the map.
    pub fn is_obstacle(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x >= self.width() as i64 || y >= self.height() as i64 {
            return true;
        }
        !self.free.get(x as i32, y as i32)
    }

    /// A lower bound of the distance (pixels) from the point `(x, y)` (continuous pixel
    /// coordinates) to the nearest obstacle pixel *square* or the map border; 0 outside.
    pub fn free_distance_px(&self, x: f64, y: f64) -> f64 {
        if !(x >= 0.0 && y >= 0.0 && x < self.width() as f64 && y < self.height() as f64) {
            return 0.0;
        }
        let (c, r) = (x as usize, y as usize);
        let border = x.min(y).min(self.width() as f64 - x).min(self.height() as f64 - y);
        // Clearance is measured between pixel centres and is 1-Lipschitz: subtract the offset of
        // the point from its pixel centre, then half a diagonal to reach an obstacle's square.
        let off = libm::hypot(x - (c as f64 + 0.5), y - (r as f64 + 0.5));
        let d =
            self.clearance[r * self.width() + c] as f64 - off - core::f64::consts::FRAC_1_SQRT_2;
        d.min(border).max(0.0)
    }

    /// `true` if a disc of radius `radius_mm` centred at `(x_mm, y_mm)` overlaps an obstacle
    /// pixel (pixels as unit squares) or leaves the map.
    pub fn disc_collides(&self, x_mm: f64, y_mm: f64, radius_mm: f64) -> bool {
        self.disc_slack_mm(x_mm, y_mm, radius_mm, 0.0).is_none()
    }

    /// `None` if the disc of radius `radius_mm` at `(x_mm, y_mm)` overlaps an obstacle pixel
    /// (exact, pixels as unit squares) or leaves the map; otherwise `Some(slack)`: the disc's
    /// centre can move at least `slack` mm in any direction before it can touch one (exact up to
    /// `margin_mm` plus one pixel, a lower bound beyond). A caller that re-checks only after
    /// moving `slack` misses no collision.
    ///
    /// Cost: O(1) away from obstacles; near them only the annulus between the clearance bound
    /// and `radius + margin` is scanned (a few times the perimeter, in pixels).
    pub fn disc_slack_mm(
        &self,
        x_mm: f64,
        y_mm: f64,
        radius_mm: f64,
        margin_mm: f64,
    ) -> Option<f64> {
        let s = self.mm_per_px;
        let (cx, cy, r) = (x_mm / s, y_mm / s, radius_mm / s);
        let fd = self.free_distance_px(cx, cy);
        let reach = r + margin_mm.max(0.0) / s;
        if fd >= reach {
            return Some((fd - r) * s);
        }
        let (r2, reach2, fd2) = (r * r, reach * reach, fd * fd);
        let mut nearest2 = reach2;
        let y0 = libm::floor(cy - reach) as i64;
        let y1 = libm::floor(cy + reach) as i64;
        for py in y0..=y1 {
            // Vertical offset from the centre to the nearest point of this row's squares.
            let ny = cy.clamp(py as f64, py as f64 + 1.0) - cy;
            let ny2 = ny * ny;
            if ny2 >= nearest2 {
                continue;
            }
            let half = libm::sqrt(nearest2 - ny2);
            let x0 = libm::floor(cx - half) as i64;
            let x1 = libm::floor(cx + half) as i64;
            // Squares nearer than `fd` are known free: skip the inner run of the row.
            let (skip0, skip1) = if fd2 > ny2 {
                let inner = libm::sqrt(fd2 - ny2);
                (libm::floor(cx - inner) as i64 + 1, libm::ceil(cx + inner) as i64 - 2)
            } else {
                (i64::MAX, i64::MIN)
            };
            let mut px = x0;
            while px <= x1 {
                if px >= skip0 && px <= skip1 {
                    px = skip1 + 1;
                    continue;
                }
                if self.is_obstacle(px, py) {
                    let nx = cx.clamp(px as f64, px as f64 + 1.0) - cx;
                    let d2 = nx * nx + ny2;
                    if d2 < r2 {
                        return None;
                    }
                    nearest2 = nearest2.min(d2);
                }
                px += 1;
            }
        }
        Some((libm::sqrt(nearest2) - r).max(0.0) * s)
    }

    /// Distance in mm from `(x_mm, y_mm)` along direction `angle` (image frame) to the first
    /// obstacle pixel or the map border, searched up to `max_mm`; `None` if nothing is closer.
    pub fn ray_distance_mm(&self, x_mm: f64, y_mm: f64, angle: f64, max_mm: f64) -> Option<f64> {
        let s = self.mm_per_px;
        let (ox, oy) = (x_mm / s, y_mm / s);
        let (dy, dx) = (libm::sin(angle), libm::cos(angle));
        let max_px = max_mm / s;
        let mut t = 0.0;
        while t <= max_px {
            let (x, y) = (ox + dx * t, oy + dy * t);
            if self.is_obstacle(libm::floor(x) as i64, libm::floor(y) as i64) {
                return Some(t * s);
            }
            // Sphere tracing on the clearance bound; fine steps near obstacles.
            t += self.free_distance_px(x, y).max(0.2);
        }
        None
    }
}

/// Fill `out` (row-major, `width * height`) with the Euclidean distance from each pixel centre to
/// the nearest obstacle pixel centre of `free` (bit set = free), in pixels; a map without any
/// obstacle gets a huge value everywhere. `scratch_f` and `scratch_v` need `width.max(height)`
/// entries, `scratch_z` one more (Felzenszwalb–Huttenlocher: two separable passes, exact, linear
/// time, no allocation).
pub fn clearance_transform(
    free: &BitPlane<'_>,
    out: &mut [f32],
    scratch_f: &mut [f64],
    scratch_v: &mut [usize],
    scratch_z: &mut [f64],
) {
    let (w, h) = (free.width(), free.height());
    let n = w.max(h);
    let (f, v, z) = (&mut scratch_f[..n], &mut scratch_v[..n], &mut scratch_z[..n + 1]);
    // Columns: squared distance along y to the nearest obstacle of the column.
    for x in 0..w {
        for (y, fy) in f.iter_mut().enumerate().take(h) {
            *fy = if free.get(x as i32, y as i32) { 1.0e20 } else { 0.0 };
        }
        edt_1d(&f[..h], v, z, |y, val| out[y * w + x] = val as f32);
    }
    // Rows: combine the column results.
    for y in 0..h {
        for (x, fx) in f.iter_mut().enumerate().take(w) {
            *fx = out[y * w + x] as f64;
        }
        edt_1d(&f[..w], v, z, |x, val| out[y * w + x] = libm::sqrt(val) as f32);
    }
}

/// One-dimensional squared distance transform of the sampled function `f` (lower envelope of
/// parabolas).
fn edt_1d(f: &[f64], v: &mut [usize], z: &mut [f64], mut emit: impl FnMut(usize, f64)) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let qf = q as f64;
        loop {
            let p = v[k];
            let pf = p as f64;
            let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    k = 0;
    for q in 0..n {
        let qf = q as f64;
        while z[k + 1] < qf {
            k += 1;
        }
        let p = v[k];
        let d = qf - p as f64;
        emit(q, d * d + f[p]);
    }
}

#[cfg(feature = "std")]
pub use owned::{MapError, MapImage};

#[cfg(feature = "std")]
mod owned {
    extern crate std;
    use super::*;
    use isoc_core::grid::bitplane::{plane_words, BitPlaneMut};
    use std::path::Path;
    use std::vec;
    use std::vec::Vec;

    /// Grey level at or above which a pixel is free.
    pub const FREE_THRESHOLD: u8 = 128;

    /// A loaded map and the storage of its [`World`] view.
    #[derive(Clone, Debug)]
    pub struct MapImage {
        width: usize,
        height: usize,
        words: Vec<u64>,
        clearance: Vec<f32>,
        mm_per_px: f64,
    }

    /// Loading a map failed.
    #[derive(Debug)]
    pub enum MapError {
        /// The image could not be read or decoded.
        Image(image::ImageError),
        /// The image is empty or too large.
        Size(u32, u32),
        /// The resolution is not a positive number.
        BadScale,
    }

    impl core::fmt::Display for MapError {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            match self {
                MapError::Image(e) => write!(f, "cannot read map image: {e}"),
                MapError::Size(w, h) => write!(f, "unusable map size {w}x{h}"),
                MapError::BadScale => f.write_str("map resolution must be a positive number"),
            }
        }
    }

    impl std::error::Error for MapError {}

    impl MapImage {
        /// Load a PNG or PGM (any colour type; converted to 8-bit grey) at `mm_per_px`.
        pub fn load(path: &Path, mm_per_px: f64) -> Result<Self, MapError> {
            let img = image::open(path).map_err(MapError::Image)?.to_luma8();
            let (w, h) = img.dimensions();
            let grey: Vec<u8> = img.into_raw();
            Self::from_grey(w as usize, h as usize, &grey, mm_per_px)
        }

        /// A map from row-major free flags (`true` free), as a map reader of the host gives them.
        pub fn from_free(
            width: usize,
            height: usize,
            free: &[bool],
            mm_per_px: f64,
        ) -> Result<Self, MapError> {
            let grey: Vec<u8> = free.iter().map(|&f| if f { 255 } else { 0 }).collect();
            Self::from_grey(width, height, &grey, mm_per_px)
        }

        /// A map from row-major 8-bit grey levels (>= 128 free).
        pub fn from_grey(
            width: usize,
            height: usize,
            grey: &[u8],
            mm_per_px: f64,
        ) -> Result<Self, MapError> {
            if width == 0
                || height == 0
                || width > i32::MAX as usize / 2
                || grey.len() != width * height
            {
                return Err(MapError::Size(width as u32, height as u32));
            }
            if !(mm_per_px.is_finite() && mm_per_px > 0.0) {
                return Err(MapError::BadScale);
            }
            let mut words = vec![0u64; plane_words(width, height)];
            {
                let mut plane = BitPlaneMut::new(width, height, &mut words)
                    .ok_or(MapError::Size(width as u32, height as u32))?;
                for y in 0..height {
                    for x in 0..width {
                        if grey[y * width + x] >= FREE_THRESHOLD {
                            plane.set(x as i32, y as i32, true);
                        }
                    }
                }
            }
            let mut clearance = vec![0f32; width * height];
            let n = width.max(height);
            let (mut f, mut v, mut z) = (vec![0f64; n], vec![0usize; n], vec![0f64; n + 1]);
            let plane = BitPlane::new(width, height, &words)
                .ok_or(MapError::Size(width as u32, height as u32))?;
            clearance_transform(&plane, &mut clearance, &mut f, &mut v, &mut z);
            Ok(Self { width, height, words, clearance, mm_per_px })
        }

        /// Width in pixels.
        pub fn width(&self) -> usize {
            self.width
        }

        /// Height in pixels.
        pub fn height(&self) -> usize {
            self.height
        }

        /// The borrowed view the firmware uses.
        pub fn world(&self) -> World<'_> {
            let plane = BitPlane::new(self.width, self.height, &self.words).expect("sized at load");
            World::new(plane, &self.clearance, self.mm_per_px).expect("checked at load")
        }
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// A 100 x 60 px room at 5 mm/px with a 2-px wall all round and a block in the middle.
    fn room() -> MapImage {
        let (w, h) = (100, 60);
        let mut g = std::vec![255u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let wall = x < 2 || y < 2 || x >= w - 2 || y >= h - 2;
                let block = (60..70).contains(&x) && (20..40).contains(&y);
                if wall || block {
                    g[y * w + x] = 0;
                }
            }
        }
        MapImage::from_grey(w, h, &g, 5.0).unwrap()
    }

    #[test]
    fn clearance_matches_brute_force() {
        let m = room();
        let wd = m.world();
        for (x, y) in [(10usize, 10usize), (50, 30), (59, 19), (80, 50), (2, 2)] {
            let mut best = f32::INFINITY;
            for oy in 0..m.height() {
                for ox in 0..m.width() {
                    if wd.is_obstacle(ox as i64, oy as i64) {
                        let d = ((ox as f32 - x as f32).powi(2) + (oy as f32 - y as f32).powi(2))
                            .sqrt();
                        best = best.min(d);
                    }
                }
            }
            let got = wd.clearance[y * m.width() + x];
            assert!((got - best).abs() < 1e-3, "({x},{y}): {got} vs {best}");
        }
    }

    #[test]
    fn disc_collision_is_exact_at_the_edge() {
        let m = room();
        let w = m.world();
        // The block spans x in [300, 350) mm; a disc of radius 65 mm centred 65.5 mm left of it
        // is clear, 64.5 mm left of it touches.
        assert!(!w.disc_collides(300.0 - 65.5, 150.0, 65.0));
        assert!(w.disc_collides(300.0 - 64.5, 150.0, 65.0));
        // Near the outer wall (inner face at 10 mm).
        assert!(!w.disc_collides(75.5, 150.0, 65.0));
        assert!(w.disc_collides(74.5, 150.0, 65.0));
        // Outside the map.
        assert!(w.disc_collides(-100.0, 150.0, 65.0));
    }

    #[test]
    fn slack_is_the_distance_to_touch() {
        let m = room();
        let w = m.world();
        // Block face at x = 300 mm; disc r = 65 centred at 200: 35 mm to go.
        let slack = w.disc_slack_mm(200.0, 150.0, 65.0, 50.0).unwrap();
        assert!((slack - 35.0).abs() < 1e-9, "{slack}");
        // Beyond the margin: a lower bound, never more than the truth.
        let slack = w.disc_slack_mm(200.0, 150.0, 65.0, 10.0).unwrap();
        assert!((10.0 - 1e-9..=35.0 + 1e-9).contains(&slack), "{slack}");
        assert_eq!(w.disc_slack_mm(240.0, 150.0, 65.0, 10.0), None);
        // Moving by the slack never skips a collision: sample positions along a line.
        let (mut x, mut checked_at, mut slack) = (100.0f64, 100.0f64, 0.0f64);
        let mut first_hit_by_slack = None;
        while x < 300.0 {
            if x - checked_at >= slack {
                match w.disc_slack_mm(x, 150.0, 65.0, 5.0) {
                    Some(s) => {
                        slack = s;
                        checked_at = x;
                    }
                    None => {
                        first_hit_by_slack = Some(x);
                        break;
                    }
                }
            }
            x += 0.1;
        }
        let mut x = 100.0f64;
        while !w.disc_collides(x, 150.0, 65.0) {
            x += 0.1;
        }
        assert!((first_hit_by_slack.unwrap() - x).abs() < 1e-6);
    }

    #[test]
    fn ray_hits_block_face() {
        let m = room();
        let w = m.world();
        let d = w.ray_distance_mm(200.0, 150.0, 0.0, 1000.0).unwrap();
        assert!((d - 100.0).abs() < 1.5, "{d}");
        // Looking up (towards -y): the wall's inner face is at y = 10 mm.
        let d = w.ray_distance_mm(200.0, 150.0, -core::f64::consts::FRAC_PI_2, 1000.0).unwrap();
        assert!((d - 140.0).abs() < 1.5, "{d}");
        assert_eq!(w.ray_distance_mm(200.0, 150.0, 0.0, 50.0), None);
    }
}
