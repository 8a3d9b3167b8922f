//! Points and small vector helpers in the image frame.
//!
//! Coordinates are continuous pixels: x grows to the right (columns), y grows downwards (rows),
//! the origin is the top-left corner of the image, and pixel `(c, r)` spans `[c, c+1) x [r, r+1)`,
//! so its centre is `(c + 0.5, r + 0.5)`.

/// A point (or vector) in continuous pixel coordinates of the image frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct Point {
    /// Column coordinate, to the right.
    pub x: f32,
    /// Row coordinate, downwards.
    pub y: f32,
}

#[allow(clippy::should_implement_trait)] // plain methods keep no_std call sites short
impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }

    /// The centre of pixel `(c, r)`.
    pub fn pixel_centre(c: usize, r: usize) -> Self {
        Self::new(c as f32 + 0.5, r as f32 + 0.5)
    }

    /// The pixel `(c, r)` that contains this point (may be out of the map).
    pub fn pixel(self) -> (i32, i32) {
        (floor_i32(self.x), floor_i32(self.y))
    }

    /// Euclidean distance to `o`.
    pub fn dist(self, o: Point) -> f32 {
        // not `hypotf`: map coordinates cannot overflow the squares, and this is several times
        // faster (the order and the completion measure many distances)
        libm::sqrtf(self.dist2(o))
    }

    /// Squared Euclidean distance to `o`.
    pub fn dist2(self, o: Point) -> f32 {
        let dx = self.x - o.x;
        let dy = self.y - o.y;
        dx * dx + dy * dy
    }

    /// `self - o`.
    pub fn sub(self, o: Point) -> Point {
        Point::new(self.x - o.x, self.y - o.y)
    }

    /// `self + o`.
    pub fn add(self, o: Point) -> Point {
        Point::new(self.x + o.x, self.y + o.y)
    }

    /// `self * s`.
    pub fn scale(self, s: f32) -> Point {
        Point::new(self.x * s, self.y * s)
    }

    /// Dot product.
    pub fn dot(self, o: Point) -> f32 {
        self.x * o.x + self.y * o.y
    }

    /// z component of the cross product.
    pub fn cross(self, o: Point) -> f32 {
        self.x * o.y - self.y * o.x
    }

    /// Length of the vector.
    pub fn norm(self) -> f32 {
        libm::hypotf(self.x, self.y)
    }

    /// Linear interpolation between `self` (t = 0) and `o` (t = 1).
    pub fn lerp(self, o: Point, t: f32) -> Point {
        Point::new(self.x + (o.x - self.x) * t, self.y + (o.y - self.y) * t)
    }
}

/// `floor(v)` as an integer, without a libm call (saturates for huge or NaN values).
#[inline]
pub fn floor_i32(v: f32) -> i32 {
    let i = v as i32;
    if (i as f32) > v {
        i - 1
    } else {
        i
    }
}

/// Distance from point `p` to the closed segment `a`-`b`.
pub fn dist_point_segment(p: Point, a: Point, b: Point) -> f32 {
    libm::sqrtf(dist2_point_segment(p, a, b))
}

/// Squared distance from point `p` to the closed segment `a`-`b`.
pub fn dist2_point_segment(p: Point, a: Point, b: Point) -> f32 {
    let ab = b.sub(a);
    let ap = p.sub(a);
    let len2 = ab.dot(ab);
    if len2 <= 0.0 {
        return ap.dot(ap);
    }
    let t = (ap.dot(ab) / len2).clamp(0.0, 1.0);
    p.dist2(a.add(ab.scale(t)))
}
