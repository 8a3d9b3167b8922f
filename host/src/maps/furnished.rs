//! Furnished floor plans, generated from a seed: benchmark maps that look like the rooms a
//! robot really covers, not the paper's empty labs.
//!
//! *Method.* A building rectangle with an outer wall is split recursively (a binary space
//! partition) into rooms by inner walls; every split wall gets a door (now and then a wide
//! opening) away from the walls that end on it, and no later wall may end in a door. Each room
//! is then furnished, every piece placed at random and kept only where it overlaps neither
//! another piece nor the zone in front of a door: cabinets and shelves (solid, against a wall),
//! a table with chairs (only the legs are obstacles: a small robot drives under both), a sofa or
//! bed (solid, against a wall), now and then a column or a plant pot. The plan is drawn
//! unrotated, then turned by `rotate_deg` about the canvas centre (nearest pixel), scaled so it
//! fits.
//!
//! Sizes are pixels for the robot the project benchmarks with, [`DESIGN_ROBOT_PX`] = 17 px
//! (130 mm at 7.65 mm/px): doors are 2-3.3 robot widths, chairs 24-30 px with 3 px legs (the
//! robot fits between two legs of the smaller ones with half a pixel to spare, or not), walls
//! 4-6 px. Every door stays clear for the design robot: [`Plan::doors`] lists them and a test
//! checks that the robot's centre can stand in each and reach all of them.
//!
//! *Randomness.* A xorshift generator seeded from the seed ([`rand_xorshift`], whose output is
//! fixed by its algorithm), mapped to ranges here, so a seed gives the same map on every
//! machine and version. The maps of `maps/generated/` are [`SHIPPED`]; a test regenerates them.

use image::{GrayImage, Luma};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// The robot width the sizes are made for, px.
pub const DESIGN_ROBOT_PX: f64 = 17.0;
/// Outer wall thickness, px.
const OUTER_WALL_PX: i64 = 6;
/// Inner wall thickness, px.
const INNER_WALL_PX: i64 = 4;
/// Margin of obstacle around the building, px (the canvas edge is an obstacle anyway).
const SITE_MARGIN_PX: i64 = 4;
/// Door widths, px: 2 to 3.3 design robot widths.
const DOOR_PX: (i64, i64) = (34, 56);
/// Smallest side of a room, px: rooms are not split below twice this.
const MIN_ROOM_PX: i64 = 140;
/// How far the zone kept clear in front of a door reaches into each room, px.
const DOOR_ZONE_PX: i64 = 28;
/// Gap kept between two pieces of furniture, px.
const FURNITURE_GAP_PX: i64 = 3;
/// Tries to place one piece before giving up on it.
const PLACE_TRIES: usize = 40;

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FurnishParams {
    /// The seed.
    pub seed: u64,
    /// Canvas width, px.
    pub width: u32,
    /// Canvas height, px.
    pub height: u32,
    /// Rotation of the plan on the canvas, degrees (image frame: from +x towards +y).
    pub rotate_deg: f64,
}

/// The maps shipped in `maps/generated/` (file name, parameters).
pub const SHIPPED: [(&str, FurnishParams); 13] = [
    ("furn_01__800x1000.png", FurnishParams { seed: 1, width: 1000, height: 800, rotate_deg: 0.0 }),
    ("furn_02__800x1000.png", FurnishParams { seed: 2, width: 1000, height: 800, rotate_deg: 0.0 }),
    (
        "furn_03_r17__800x1000.png",
        FurnishParams { seed: 3, width: 1000, height: 800, rotate_deg: 17.0 },
    ),
    (
        "furn_04_r30__600x800.png",
        FurnishParams { seed: 4, width: 800, height: 600, rotate_deg: 30.0 },
    ),
    ("furn_05__450x600.png", FurnishParams { seed: 5, width: 600, height: 450, rotate_deg: 0.0 }),
    ("furn_09__300x400.png", FurnishParams { seed: 9, width: 400, height: 300, rotate_deg: 0.0 }),
    (
        "furn_06_r45__800x1000.png",
        FurnishParams { seed: 6, width: 1000, height: 800, rotate_deg: 45.0 },
    ),
    (
        "furn_07_r10__800x1000.png",
        FurnishParams { seed: 7, width: 1000, height: 800, rotate_deg: 10.0 },
    ),
    ("furn_15__600x800.png", FurnishParams { seed: 15, width: 800, height: 600, rotate_deg: 0.0 }),
    (
        "furn_17_r60__600x800.png",
        FurnishParams { seed: 17, width: 800, height: 600, rotate_deg: 60.0 },
    ),
    (
        "furn_19_r25__450x600.png",
        FurnishParams { seed: 19, width: 600, height: 450, rotate_deg: 25.0 },
    ),
    (
        "furn_21_r40__400x500.png",
        FurnishParams { seed: 21, width: 500, height: 400, rotate_deg: 40.0 },
    ),
    (
        "furn_24_r12__300x400.png",
        FurnishParams { seed: 24, width: 400, height: 300, rotate_deg: 12.0 },
    ),
];

/// Why a plan cannot be generated.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum FurnishError {
    /// The canvas is too small for one room.
    #[error("a {width} x {height} px canvas is too small for a room (at least {min} px a side)")]
    TooSmall {
        /// Canvas width.
        width: u32,
        /// Canvas height.
        height: u32,
        /// Smallest side accepted.
        min: u32,
    },
    /// The rotation is not a finite number.
    #[error("rotation must be a finite number of degrees")]
    BadRotation,
}

/// Smallest canvas side accepted, px.
pub const MIN_SIDE_PX: u32 = 160;
/// Largest canvas side accepted, px (the planner's limit is larger; this keeps generation quick).
pub const MAX_SIDE_PX: u32 = 8000;

/// An axis-aligned rectangle of the unrotated plan, `[x0, x1) x [y0, y1)`, px.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left.
    pub x0: i64,
    /// Top.
    pub y0: i64,
    /// Right (exclusive).
    pub x1: i64,
    /// Bottom (exclusive).
    pub y1: i64,
}

impl Rect {
    fn w(&self) -> i64 {
        self.x1 - self.x0
    }
    fn h(&self) -> i64 {
        self.y1 - self.y0
    }
    fn grown(&self, d: i64) -> Rect {
        Rect { x0: self.x0 - d, y0: self.y0 - d, x1: self.x1 + d, y1: self.y1 + d }
    }
    fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    fn contains(&self, o: &Rect) -> bool {
        self.x0 <= o.x0 && o.x1 <= self.x1 && self.y0 <= o.y0 && o.y1 <= self.y1
    }
}

/// A generated plan: the picture and what is in it.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The map: white free, black obstacle.
    pub image: GrayImage,
    /// Rooms (unrotated plan coordinates).
    pub rooms: Vec<Rect>,
    /// The centre of every door opening, canvas pixels (rotated like the map).
    pub doors: Vec<(f64, f64)>,
    /// Pieces of furniture placed.
    pub pieces: usize,
}

/// A small deterministic random source over ranges.
struct Dice(XorShiftRng);

impl Dice {
    fn new(seed: u64) -> Dice {
        Dice(XorShiftRng::seed_from_u64(seed))
    }
    /// Uniform in `lo..=hi` (multiply-shift; the bias is below 2^-32 for these ranges).
    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        if hi <= lo {
            return lo;
        }
        let span = (hi - lo + 1) as u128;
        lo + ((u128::from(self.0.next_u64()) * span) >> 64) as i64
    }
    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// The unrotated plan as a grid (true = free).
struct Grid {
    w: i64,
    h: i64,
    free: Vec<bool>,
}

impl Grid {
    fn fill(&mut self, r: &Rect, free: bool) {
        for y in r.y0.max(0)..r.y1.min(self.h) {
            for x in r.x0.max(0)..r.x1.min(self.w) {
                self.free[(y * self.w + x) as usize] = free;
            }
        }
    }
    fn disc(&mut self, cx: f64, cy: f64, rad: f64) {
        let (x0, x1) = ((cx - rad).floor() as i64, (cx + rad).ceil() as i64);
        let (y0, y1) = ((cy - rad).floor() as i64, (cy + rad).ceil() as i64);
        for y in y0.max(0)..y1.min(self.h) {
            for x in x0.max(0)..x1.min(self.w) {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= rad * rad {
                    self.free[(y * self.w + x) as usize] = false;
                }
            }
        }
    }
}

/// A door: the opening in a wall, the wall's orientation, and the zone kept clear around it.
#[derive(Clone, Copy, Debug)]
struct Door {
    gap: Rect,
    zone: Rect,
}

/// Generates the plan for `p`.
pub fn furnish(p: &FurnishParams) -> Result<Plan, FurnishError> {
    if p.width < MIN_SIDE_PX
        || p.height < MIN_SIDE_PX
        || p.width > MAX_SIDE_PX
        || p.height > MAX_SIDE_PX
    {
        return Err(FurnishError::TooSmall { width: p.width, height: p.height, min: MIN_SIDE_PX });
    }
    if !p.rotate_deg.is_finite() {
        return Err(FurnishError::BadRotation);
    }
    let (cw, ch) = (f64::from(p.width), f64::from(p.height));
    let t = p.rotate_deg.to_radians();
    let (c, s) = (t.cos().abs(), t.sin().abs());
    // the unrotated plan keeps the canvas's aspect and fits once turned
    let m = 2.0 * SITE_MARGIN_PX as f64;
    let scale = ((cw - m) / (cw * c + ch * s)).min((ch - m) / (cw * s + ch * c));
    let (pw, ph) = ((cw * scale).floor() as i64, (ch * scale).floor() as i64);
    if pw < MIN_SIDE_PX as i64 - m as i64 || ph < MIN_SIDE_PX as i64 - m as i64 {
        return Err(FurnishError::TooSmall { width: p.width, height: p.height, min: MIN_SIDE_PX });
    }
    let mut dice = Dice::new(p.seed);
    let mut grid = Grid { w: pw, h: ph, free: vec![false; (pw * ph) as usize] };
    let inside = Rect {
        x0: OUTER_WALL_PX,
        y0: OUTER_WALL_PX,
        x1: pw - OUTER_WALL_PX,
        y1: ph - OUTER_WALL_PX,
    };
    grid.fill(&inside, true);

    // rooms by recursive splits; each split wall gets a door
    let mut rooms = Vec::new();
    let mut doors: Vec<Door> = Vec::new();
    let mut todo = vec![inside];
    while let Some(r) = todo.pop() {
        match split(&mut dice, &r, &doors) {
            Some((a, b, wall, vertical)) => {
                grid.fill(&wall, false);
                let door = cut_door(&mut dice, &wall, vertical);
                grid.fill(&door.gap, true);
                doors.push(door);
                todo.push(a);
                todo.push(b);
            }
            None => rooms.push(r),
        }
    }
    rooms.sort_by_key(|r| (r.y0, r.x0));

    // furniture
    let mut placed: Vec<Rect> = Vec::new();
    let mut pieces = 0;
    for room in &rooms {
        pieces += furnish_room(&mut dice, &mut grid, room, &doors, &mut placed);
    }

    // turn onto the canvas
    let (pcx, pcy) = (pw as f64 / 2.0, ph as f64 / 2.0);
    let (ccx, ccy) = (cw / 2.0, ch / 2.0);
    let (ct, st) = (t.cos(), t.sin());
    let image = GrayImage::from_fn(p.width, p.height, |x, y| {
        // canvas pixel centre -> plan coordinates (inverse rotation)
        let (dx, dy) = (f64::from(x) + 0.5 - ccx, f64::from(y) + 0.5 - ccy);
        let (px, py) = (ct * dx + st * dy + pcx, -st * dx + ct * dy + pcy);
        let (ix, iy) = (px.floor() as i64, py.floor() as i64);
        let free = ix >= 0 && iy >= 0 && ix < pw && iy < ph && grid.free[(iy * pw + ix) as usize];
        Luma([if free { 255 } else { 0 }])
    });
    let doors = doors
        .iter()
        .map(|d| {
            let (gx, gy) = ((d.gap.x0 + d.gap.x1) as f64 / 2.0, (d.gap.y0 + d.gap.y1) as f64 / 2.0);
            let (dx, dy) = (gx - pcx, gy - pcy);
            (ct * dx - st * dy + ccx, st * dx + ct * dy + ccy)
        })
        .collect();
    Ok(Plan { image, rooms, doors, pieces })
}

/// Splits `r` across its longer side at a random place where the new wall ends in no door
/// (`None`: too small, or no such place). Returns the two rooms, the wall and whether the wall
/// is vertical.
fn split(dice: &mut Dice, r: &Rect, doors: &[Door]) -> Option<(Rect, Rect, Rect, bool)> {
    let vertical = r.w() >= r.h();
    let side = if vertical { r.w() } else { r.h() };
    if side < 2 * MIN_ROOM_PX + INNER_WALL_PX {
        return None;
    }
    // small rooms stop splitting now and then: rooms of mixed sizes
    if side < 3 * MIN_ROOM_PX && dice.chance(0.35) {
        return None;
    }
    for _ in 0..PLACE_TRIES {
        let lo = (side * 35 / 100).max(MIN_ROOM_PX);
        let hi = (side * 65 / 100).min(side - MIN_ROOM_PX - INNER_WALL_PX);
        let at = dice.int(lo, hi);
        let wall = if vertical {
            Rect { x0: r.x0 + at, y0: r.y0, x1: r.x0 + at + INNER_WALL_PX, y1: r.y1 }
        } else {
            Rect { x0: r.x0, y0: r.y0 + at, x1: r.x1, y1: r.y0 + at + INNER_WALL_PX }
        };
        // the wall's ends touch the walls around r: keep them out of every door
        if doors.iter().any(|d| d.gap.grown(INNER_WALL_PX + 8).overlaps(&wall)) {
            continue;
        }
        let (a, b) = if vertical {
            (Rect { x1: wall.x0, ..*r }, Rect { x0: wall.x1, ..*r })
        } else {
            (Rect { y1: wall.y0, ..*r }, Rect { y0: wall.y1, ..*r })
        };
        return Some((a, b, wall, vertical));
    }
    None
}

/// Cuts a door into `wall`, away from its ends; now and then a wide opening.
fn cut_door(dice: &mut Dice, wall: &Rect, vertical: bool) -> Door {
    let len = if vertical { wall.h() } else { wall.w() };
    let wide = dice.chance(0.15);
    let dw = if wide { dice.int(len / 3, len / 2) } else { dice.int(DOOR_PX.0, DOOR_PX.1) };
    let dw = dw.clamp(DOOR_PX.0, (len - 24).max(DOOR_PX.0));
    let at = dice.int(12, (len - dw - 12).max(12));
    let gap = if vertical {
        Rect { x0: wall.x0, y0: wall.y0 + at, x1: wall.x1, y1: wall.y0 + at + dw }
    } else {
        Rect { x0: wall.x0 + at, y0: wall.y0, x1: wall.x0 + at + dw, y1: wall.y1 }
    };
    let zone = if vertical {
        Rect { x0: gap.x0 - DOOR_ZONE_PX, x1: gap.x1 + DOOR_ZONE_PX, ..gap.grown(6) }
    } else {
        Rect { y0: gap.y0 - DOOR_ZONE_PX, y1: gap.y1 + DOOR_ZONE_PX, ..gap.grown(6) }
    };
    Door { gap, zone }
}

/// Places a piece (its footprint `r`) if it is inside the room, clear of doors and of the other
/// pieces; returns whether it was placed.
fn free_spot(room: &Rect, r: &Rect, doors: &[Door], placed: &[Rect]) -> bool {
    room.contains(r)
        && !doors.iter().any(|d| d.zone.overlaps(r))
        && !placed.iter().any(|p| p.grown(FURNITURE_GAP_PX).overlaps(r))
}

/// A rectangle of size `w x h` against a random wall of `room` (`None` if it does not fit).
fn against_wall(dice: &mut Dice, room: &Rect, w: i64, h: i64) -> Option<Rect> {
    let side = dice.int(0, 3);
    // along the top/bottom walls the piece lies long side horizontal, else vertical
    let (w, h) = if side < 2 { (w, h) } else { (h, w) };
    if w >= room.w() || h >= room.h() {
        return None;
    }
    let x = dice.int(room.x0, room.x1 - w);
    let y = dice.int(room.y0, room.y1 - h);
    Some(match side {
        0 => Rect { x0: x, y0: room.y0, x1: x + w, y1: room.y0 + h },
        1 => Rect { x0: x, y0: room.y1 - h, x1: x + w, y1: room.y1 },
        2 => Rect { x0: room.x0, y0: y, x1: room.x0 + w, y1: y + h },
        _ => Rect { x0: room.x1 - w, y0: y, x1: room.x1, y1: y + h },
    })
}

/// Four square legs of side `leg` at the corners of `r`, inset by `inset`.
fn legs(grid: &mut Grid, r: &Rect, leg: i64, inset: i64) {
    for (x, y) in [
        (r.x0 + inset, r.y0 + inset),
        (r.x1 - inset - leg, r.y0 + inset),
        (r.x0 + inset, r.y1 - inset - leg),
        (r.x1 - inset - leg, r.y1 - inset - leg),
    ] {
        grid.fill(&Rect { x0: x, y0: y, x1: x + leg, y1: y + leg }, false);
    }
}

/// Furnishes one room; returns the pieces placed.
fn furnish_room(
    dice: &mut Dice,
    grid: &mut Grid,
    room: &Rect,
    doors: &[Door],
    placed: &mut Vec<Rect>,
) -> usize {
    let mut n = 0;
    // cabinets and shelves against the walls
    for _ in 0..dice.int(0, 3) {
        let (len, depth) = (dice.int(30, 110), dice.int(14, 30));
        for _ in 0..PLACE_TRIES {
            if let Some(r) = against_wall(dice, room, len, depth) {
                if free_spot(room, &r, doors, placed) {
                    grid.fill(&r, false);
                    placed.push(r);
                    n += 1;
                    break;
                }
            }
        }
    }
    // a sofa or a bed
    if dice.chance(0.35) {
        let (len, depth) = (dice.int(60, 150), dice.int(35, 80));
        for _ in 0..PLACE_TRIES {
            if let Some(r) = against_wall(dice, room, len, depth) {
                if free_spot(room, &r, doors, placed) {
                    grid.fill(&r, false);
                    placed.push(r);
                    n += 1;
                    break;
                }
            }
        }
    }
    // a table with chairs: only legs are obstacles
    if dice.chance(0.7) {
        let (tw, th) = (dice.int(50, 130), dice.int(40, 80));
        let (tw, th) = if dice.chance(0.5) { (tw, th) } else { (th, tw) };
        let chair = dice.int(24, 30);
        for _ in 0..PLACE_TRIES {
            let reach = chair - 8; // chairs stand this far out from the table's edges
            let x = dice.int(room.x0 + reach + 10, room.x1 - tw - reach - 10);
            let y = dice.int(room.y0 + reach + 10, room.y1 - th - reach - 10);
            let table = Rect { x0: x, y0: y, x1: x + tw, y1: y + th };
            let outline = table.grown(reach);
            if !free_spot(room, &outline, doors, placed) {
                continue;
            }
            legs(grid, &table, dice.int(3, 5), 2);
            // chairs along the two longer sides, half under the table
            let along_x = tw >= th;
            let long = if along_x { tw } else { th };
            let k = (long / (chair + 12)).max(1);
            for i in 0..k {
                for side in [0, 1] {
                    if dice.chance(0.2) {
                        continue; // a chair is missing
                    }
                    let off = (long - k * chair) / (k + 1) * (i + 1) + i * chair;
                    let shift = dice.int(-4, 4);
                    let c = if along_x {
                        let cy = if side == 0 { y - reach } else { y + th + reach - chair };
                        Rect {
                            x0: x + off + shift,
                            y0: cy,
                            x1: x + off + shift + chair,
                            y1: cy + chair,
                        }
                    } else {
                        let cx = if side == 0 { x - reach } else { x + tw + reach - chair };
                        Rect {
                            x0: cx,
                            y0: y + off + shift,
                            x1: cx + chair,
                            y1: y + off + shift + chair,
                        }
                    };
                    legs(grid, &c, 3, 0);
                    n += 1;
                }
            }
            placed.push(outline);
            n += 1;
            break;
        }
    }
    // a column or a plant pot
    if dice.chance(0.3) {
        let size = dice.int(10, 18);
        for _ in 0..PLACE_TRIES {
            let x = dice.int(room.x0 + 20, room.x1 - size - 20);
            let y = dice.int(room.y0 + 20, room.y1 - size - 20);
            let r = Rect { x0: x, y0: y, x1: x + size, y1: y + size };
            if free_spot(room, &r, doors, placed) {
                if dice.chance(0.5) {
                    grid.fill(&r, false);
                } else {
                    let rad = size as f64 / 2.0;
                    grid.disc(x as f64 + rad, y as f64 + rad, rad);
                }
                placed.push(r);
                n += 1;
                break;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::Map;

    fn small(seed: u64, rotate_deg: f64) -> Plan {
        furnish(&FurnishParams { seed, width: 420, height: 320, rotate_deg }).unwrap()
    }

    #[test]
    fn a_seed_gives_one_map() {
        assert_eq!(small(7, 0.0).image, small(7, 0.0).image);
        assert_ne!(small(7, 0.0).image, small(8, 0.0).image);
        let p = small(7, 25.0);
        assert_eq!((p.image.width(), p.image.height()), (420, 320));
    }

    #[test]
    fn the_shipped_maps_are_what_their_seeds_give() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps/generated");
        for (name, params) in SHIPPED {
            let shipped = image::open(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            let made = furnish(&params).unwrap().image;
            assert!(shipped.to_luma8() == made, "{name} differs from seed {}", params.seed);
        }
    }

    #[test]
    fn rooms_doors_and_furniture() {
        let p = furnish(&SHIPPED[0].1).unwrap();
        assert!(p.rooms.len() >= 6, "{} rooms", p.rooms.len());
        assert_eq!(p.doors.len(), p.rooms.len() - 1, "a door in every split wall");
        assert!(p.pieces >= p.rooms.len(), "{} pieces in {} rooms", p.pieces, p.rooms.len());
        // the canvas edge is an obstacle all round
        let img = &p.image;
        let (w, h) = (img.width(), img.height());
        for x in 0..w {
            assert_eq!(img.get_pixel(x, 0)[0], 0);
            assert_eq!(img.get_pixel(x, h - 1)[0], 0);
        }
    }

    #[test]
    fn the_design_robot_stands_in_every_door_and_reaches_them_all() {
        for (seed, rot) in [(11, 0.0), (12, 33.0), (13, 0.0), (14, -10.0)] {
            doors_reachable(&FurnishParams { seed, width: 800, height: 600, rotate_deg: rot });
        }
    }

    #[test]
    fn every_shipped_map_keeps_its_doors_reachable() {
        for (_, params) in SHIPPED {
            doors_reachable(&params);
        }
    }

    /// Doors are kept clear for the robot the sizes are made for: its centre fits in each
    /// opening (exact clearance w/2 to every obstacle square), and one body-clear region
    /// (4-connected pixel centres) joins them all, rotated or not.
    fn doors_reachable(params: &FurnishParams) {
        let r = DESIGN_ROBOT_PX / 2.0;
        let seed = params.seed;
        {
            let p = furnish(params).unwrap();
            assert!(!p.doors.is_empty(), "seed {seed}: no door");
            let map = Map::from_fn(p.image.width() as usize, p.image.height() as usize, |x, y| {
                p.image.get_pixel(x as u32, y as u32)[0] >= 128
            });
            let (w, h) = (map.width(), map.height());
            let ok: Vec<bool> =
                crate::checker::centre_clearance(&map, r + 1.0).iter().map(|&c| c >= r).collect();
            let idx = |x: f64, y: f64| -> usize {
                // the door centre's nearest body-clear pixel centre within 2 px
                let (cx, cy) = (x.floor() as i64, y.floor() as i64);
                let mut best = None;
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        let (px, py) = (cx + dx, cy + dy);
                        if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                            let i = py as usize * w + px as usize;
                            if ok[i] && best.is_none() {
                                best = Some(i);
                            }
                        }
                    }
                }
                best.unwrap_or_else(|| panic!("seed {seed}: no body-clear spot at door ({x}, {y})"))
            };
            let starts: Vec<usize> = p.doors.iter().map(|&(x, y)| idx(x, y)).collect();
            let mut seen = vec![false; w * h];
            let mut stack = vec![starts[0]];
            seen[starts[0]] = true;
            while let Some(i) = stack.pop() {
                let (x, y) = (i % w, i / w);
                let mut visit = |j: usize| {
                    if ok[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                };
                if x > 0 {
                    visit(i - 1);
                }
                if x + 1 < w {
                    visit(i + 1);
                }
                if y > 0 {
                    visit(i - w);
                }
                if y + 1 < h {
                    visit(i + w);
                }
            }
            for (k, &s) in starts.iter().enumerate() {
                assert!(seen[s], "seed {seed}: door {k} at {:?} cut off", p.doors[k]);
            }
        }
    }
}
