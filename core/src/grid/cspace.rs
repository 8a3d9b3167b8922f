//! Configuration space of a disc robot: where the robot's centre may go.
//!
//! A pixel belongs to the c-space when a disc of radius `r` (half the robot width plus the
//! safety margin) centred on the pixel centre intersects no obstacle pixel (exact Euclidean
//! clearance, pixels as unit squares): its centre is a body-clear robot position. The path runs
//! between such centres and beyond them, so every piece of it is checked exactly against the
//! obstacle squares ([`Space`]).

use crate::geometry::Point;
use crate::grid::bitplane::{BitPlane, BitPlaneMut, Pixels};
use crate::grid::obstacles::Obstacles;
use crate::grid::runrows::Plane;

/// Where the robot's centre may go, as the planner's searches and its geometry ask it.
///
/// Two levels: the *pixels* of the region ([`Clearance::is_free`]: the robot's centre may stand
/// on the pixel's centre), which the searches walk (router grid, lane runs, completion targets),
/// and *points and segments* ([`Clearance::point_clear`], [`Clearance::segment_clear`],
/// [`Clearance::box_clear`]), which decide every piece of path the planner emits. The planner's
/// [`Space`] answers the second exactly against the obstacle squares.
pub trait Clearance {
    /// Width in pixels.
    fn width(&self) -> usize;
    /// Height in pixels.
    fn height(&self) -> usize;
    /// `true` if the robot's centre may stand on the centre of pixel `(x, y)`; `false` outside.
    fn is_free(&self, x: i32, y: i32) -> bool;
    /// `true` if the robot's centre may stand at `p`.
    fn point_clear(&self, p: Point) -> bool;
    /// `true` if the robot's centre may follow the straight segment `a`-`b`.
    fn segment_clear(&self, a: Point, b: Point) -> bool;
    /// `true` if the robot's centre may stand anywhere in the box `[x0, x1] x [y0, y1]`.
    fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool;
    /// Bit `i`: [`Self::is_free`]`(x0 + i, y)`, for `n` (at most 64) pixels of a row inside
    /// the map.
    fn free_bits(&self, x0: i32, y: i32, n: usize) -> u64 {
        (0..n).filter(|&i| self.is_free(x0 + i as i32, y)).fold(0, |m, i| m | 1 << i)
    }
    /// A key that stays the same while the answers above stay the same, so that a searcher may
    /// keep answers it computed for this key ([`crate::route::Router`] keeps its links between
    /// coarse cells); `None` (the default): keep nothing.
    fn cache_key(&self) -> Option<u64> {
        None
    }
}

/// A bare pixel set read as a space whose pixels are *wholly* allowed (their closed squares): a
/// point is clear when its pixel is set, a segment when every pixel whose interior it crosses
/// is. For tests and pixel-level tools; the planner plans in a [`Space`].
impl Clearance for BitPlane<'_> {
    fn width(&self) -> usize {
        BitPlane::width(self)
    }
    fn height(&self) -> usize {
        BitPlane::height(self)
    }
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.get(x, y)
    }
    fn free_bits(&self, x0: i32, y: i32, n: usize) -> u64 {
        self.bits(x0 as usize, y as usize, n)
    }
    fn point_clear(&self, p: Point) -> bool {
        let (x, y) = p.pixel();
        p.x.is_finite() && p.y.is_finite() && self.get(x, y)
    }
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        touched_pixels_set(self, a, b)
    }
    fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
        // the pixels whose squares meet the box's interior
        let (px0, py0) = Point::new(x0, y0).pixel();
        let (px1, py1) = (libm::ceilf(x1) as i32 - 1, libm::ceilf(y1) as i32 - 1);
        (py0..=py1.max(py0)).all(|y| (px0..=px1.max(px0)).all(|x| self.get(x, y)))
    }
}

/// `true` if the closed segment `a`-`b` stays in the union of the closed squares of the pixels
/// set in `plane`: every pixel whose interior it crosses is set (a walk in `f64`; a segment
/// through a pixel corner, to within 1e-9 of the step, passes diagonally).
pub fn touched_pixels_set(plane: &BitPlane, a: Point, b: Point) -> bool {
    if !(a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite()) {
        return false;
    }
    let (mut x, mut y) = a.pixel();
    let (xe, ye) = b.pixel();
    if !plane.get(x, y) {
        return false;
    }
    let (ax, ay) = (f64::from(a.x), f64::from(a.y));
    let (dx, dy) = (f64::from(b.x) - ax, f64::from(b.y) - ay);
    let sx = if dx > 0.0 { 1 } else { -1 };
    let sy = if dy > 0.0 { 1 } else { -1 };
    // t of the k-th vertical / horizontal boundary crossing: (k + first) * step.
    let (step_x, first_x) = if dx != 0.0 {
        let fx = ax - f64::from(x);
        (1.0 / dx.abs(), if dx > 0.0 { 1.0 - fx } else { fx })
    } else {
        (f64::INFINITY, 1.0)
    };
    let (step_y, first_y) = if dy != 0.0 {
        let fy = ay - f64::from(y);
        (1.0 / dy.abs(), if dy > 0.0 { 1.0 - fy } else { fy })
    } else {
        (f64::INFINITY, 1.0)
    };
    let (mut kx, mut ky) = (0.0f64, 0.0f64);
    let budget = (xe - x).abs() + (ye - y).abs() + 2;
    let mut steps = 0;
    while (x, y) != (xe, ye) {
        steps += 1;
        if steps > budget {
            return false;
        }
        let tx = (kx + first_x) * step_x;
        let ty = (ky + first_y) * step_y;
        if (tx - ty).abs() <= 1e-9 {
            // through a corner: the closed squares of the two diagonal pixels meet there
            x += sx;
            y += sy;
            kx += 1.0;
            ky += 1.0;
        } else if tx < ty {
            x += sx;
            kx += 1.0;
        } else {
            y += sy;
            ky += 1.0;
        }
        if !plane.get(x, y) {
            return false;
        }
    }
    true
}

/// Sideways shifts [`shift_clear`] tries, px (either way).
pub const SIDE_SHIFTS_PX: [f32; 5] = [0.01, 0.02, 0.05, 0.1, 0.2];

/// The segment `a`-`b` if it is clear, else the nearest copy of it moved sideways by one of
/// [`SIDE_SHIFTS_PX`] that is clear with both ends on free pixels.
///
/// Why: a piece of path between two pixel centres along a wall (a pass along the border, a pass
/// joining two lane ends) follows the clearance boundary, and where the wall is a staircase of
/// pixel squares that boundary ripples (by `r - sqrt(r^2 - 1/2)` on a 45 degree wall, 0.03 px
/// for a 17 px robot): the chord between two body-clear points dips out of it. Moved inwards
/// by the ripple, the same pass is clear and covers all but a sliver of the same strip.
pub fn shift_clear<C: Clearance>(cs: &C, a: Point, b: Point) -> Option<(Point, Point)> {
    if cs.segment_clear(a, b) {
        return Some((a, b));
    }
    let d = b.sub(a);
    let len = d.norm();
    if len < 1e-6 {
        return None;
    }
    let n = Point::new(-d.y / len, d.x / len);
    for s in SIDE_SHIFTS_PX {
        for sign in [1.0, -1.0] {
            let o = n.scale(s * sign);
            let (p, q) = (a.add(o), b.add(o));
            let (px, py) = p.pixel();
            let (qx, qy) = q.pixel();
            if cs.is_free(px, py) && cs.is_free(qx, qy) && cs.segment_clear(p, q) {
                return Some((p, q));
            }
        }
    }
    None
}

/// The space the planner plans in: the pixels of the region being covered (c-space pixels whose
/// centre is body-clear, reached from the start by exactly clear steps: [`ClearSteps`]), and
/// the exact body clearance of points and segments against the obstacle squares at radius
/// `clearance` (half the robot width plus the safety margin).
///
/// **The invariant every emitted path keeps**: each of its legs passed [`Space::segment_clear`],
/// so at every point of the polyline the robot's centre is at least `clearance` from every
/// obstacle square and from the outside of the map, in exact geometry.
#[derive(Clone, Copy, Debug)]
pub struct Space<'a> {
    /// The region's pixels (bits, or run-length rows in a controller's layout).
    pub region: Plane<'a>,
    /// The obstacles, as runs.
    pub obstacles: Obstacles<'a>,
    /// Clearance radius, px.
    pub clearance: f32,
}

impl Clearance for Space<'_> {
    fn width(&self) -> usize {
        self.region.width()
    }
    fn height(&self) -> usize {
        self.region.height()
    }
    #[inline]
    fn is_free(&self, x: i32, y: i32) -> bool {
        self.region.get(x, y)
    }
    #[inline]
    fn free_bits(&self, x0: i32, y: i32, n: usize) -> u64 {
        self.region.bits(x0 as usize, y as usize, n)
    }
    fn point_clear(&self, p: Point) -> bool {
        self.obstacles.point_clear(p, self.clearance)
    }
    fn segment_clear(&self, a: Point, b: Point) -> bool {
        self.obstacles.segment_clear(a, b, self.clearance)
    }
    fn box_clear(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
        self.obstacles.box_clear(x0, y0, x1, y1, self.clearance)
    }
    /// The memory of the region and of the obstacles and the clearance radius: the planner
    /// changes none of them while a plan's router lives.
    fn cache_key(&self) -> Option<u64> {
        let mix = |h: u64, v: u64| (h ^ v).wrapping_mul(0x0100_0000_01b3);
        let h = mix(0xcbf2_9ce4_8422_2325, self.region.identity() as u64);
        let h = mix(h, self.obstacles.identity() as u64);
        let h = mix(h, u64::from(self.clearance.to_bits()));
        Some(mix(h, (self.region.width() as u64) << 32 | self.region.height() as u64))
    }
}

use crate::grid::morph::{erode_free, Disc};

/// The steps between c-space pixels a body-clear robot takes, for the fills of the region
/// ([`crate::grid::regions`]): the straight segment between the two pixels' centres is exactly
/// clear.
///
/// A side step between two c-space pixels always is (along a row the distance to a pixel
/// square is least over a whole unit interval, which holds one of the two centres), and so is
/// a diagonal step whose two side pixels are not both outside the c-space (two side steps go
/// round). A diagonal step between two pixels that touch only at a corner is tested against the
/// obstacle squares: there the robot's body may not fit between the obstacles on either side
/// (furniture legs 16.97 px apart for a 17 px robot), and pixels joined to the start only by
/// such corners are out of reach of every path the planner can emit.
#[derive(Clone, Copy, Debug)]
pub struct ClearSteps<'a, 'o> {
    /// The c-space pixels.
    pub cspace: &'a BitPlane<'a>,
    /// The obstacles, as runs.
    pub obstacles: &'a Obstacles<'o>,
    /// Clearance radius, px.
    pub clearance: f32,
}

impl crate::grid::flood::Corners for ClearSteps<'_, '_> {
    fn passes(&self, (ax, ay): (i32, i32), (bx, by): (i32, i32)) -> bool {
        if self.cspace.get(ax, by) || self.cspace.get(bx, ay) {
            return true;
        }
        let (a, b) = (
            Point::pixel_centre(ax as usize, ay as usize),
            Point::pixel_centre(bx as usize, by as usize),
        );
        self.obstacles.segment_clear(a, b, self.clearance)
    }
}

/// Builds the configuration space of a disc robot of clearance radius `clearance` over `free`
/// (bit = 1: free pixel) into `out`: a pixel is set when its centre is no closer than
/// `clearance` to any obstacle pixel square or to the map border (everything outside the map
/// counts as obstacle). Returns the number of c-space pixels.
pub fn build_cspace(free: &BitPlane, clearance: f32, out: &mut BitPlaneMut) -> u64 {
    erode_free(free, &Disc::clearance(clearance), out)
}

#[cfg(test)]
mod build_tests {
    extern crate std;
    use super::*;
    use crate::grid::bitplane::plane_words;
    use std::vec;

    /// Brute force: distance from pixel centre to every obstacle square and to the border.
    fn brute(free: &BitPlane, r: f32, x: i32, y: i32) -> bool {
        let (w, h) = (free.width() as i32, free.height() as i32);
        let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
        if cx < r || cy < r || (w as f32 - cx) < r || (h as f32 - cy) < r {
            return false;
        }
        for oy in 0..h {
            for ox in 0..w {
                if free.get(ox, oy) {
                    continue;
                }
                let gx = (cx - (ox as f32 + 0.5)).abs() - 0.5;
                let gy = (cy - (oy as f32 + 0.5)).abs() - 0.5;
                let (gx, gy) = (gx.max(0.0), gy.max(0.0));
                if gx * gx + gy * gy < r * r {
                    return false;
                }
            }
        }
        true
    }

    #[test]
    fn cspace_matches_brute_force() {
        let (w, h) = (70usize, 50usize);
        let mut fw = vec![0u64; plane_words(w, h)];
        let mut free = BitPlaneMut::new(w, h, &mut fw).unwrap();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let obstacle = (x - 30).abs() < 4 && (y - 20).abs() < 6 || (x == 50 && y == 30);
                free.set(x, y, !obstacle);
            }
        }
        for width in [5.0f32, 8.0, 11.0] {
            let mut cw = vec![0u64; plane_words(w, h)];
            let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
            build_cspace(&free.view(), width / 2.0, &mut cs);
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    assert_eq!(
                        cs.get(x, y),
                        brute(&free.view(), width / 2.0, x, y),
                        "w {width} at {x},{y}"
                    );
                }
            }
        }
    }
}

/// Test support: spaces over small hand-made maps.
#[cfg(test)]
pub(crate) mod testing {
    extern crate std;
    use super::*;
    use std::vec;
    use std::vec::Vec;

    /// Storage for the obstacle runs of a test map.
    pub struct Storage {
        idx: Vec<u32>,
        runs: Vec<crate::grid::obstacles::Run>,
    }

    impl Storage {
        /// Storage sized for the obstacles of `free`.
        pub fn new(free: &BitPlane) -> Storage {
            let n = crate::grid::obstacles::count_obstacle_runs(free);
            let idx = crate::grid::obstacles::obstacle_index_words(free.width(), free.height());
            Storage { idx: vec![0; idx], runs: vec![Default::default(); n] }
        }

        /// The space of `region` with the obstacles of `free` at radius `clearance`.
        pub fn space<'a>(
            &'a mut self,
            free: &BitPlane,
            region: BitPlane<'a>,
            clearance: f32,
        ) -> Space<'a> {
            let obstacles = Obstacles::build(free, &mut self.idx, &mut self.runs).unwrap();
            Space { region: region.into(), obstacles, clearance }
        }
    }

    /// A region plane read as its own free space at radius 0.5: the robot's centre may stand on
    /// the region's pixel centres and move where it keeps half a pixel from every other pixel.
    pub fn region_space<'a>(storage: &'a mut Storage, region: BitPlane<'a>) -> Space<'a> {
        storage.space(&region, region, 0.5)
    }
}
