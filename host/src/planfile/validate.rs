//! Plan validation before a mission: `isoc send` refuses a plan whose path it cannot trust before
//! the first byte goes to the robot (exit 2, the robot never moves), naming the first offending
//! waypoint.
//!
//! Without the map ([`check_geometry`]):
//! - `waypoints_px` and `waypoints_mm` agree: `mm = px × resolution` within the rounding `isoc
//!   plan` writes them with (the millimetres to 2 decimals, [`MM_ROUNDING`]; older files wrote
//!   the pixels to 3, [`PX_ROUNDING`]); the moves are compiled from the millimetres, the map
//!   check sees the pixels, so a plan edited in one and not the other is refused;
//! - `waypoints_m` (and `start_m`) are the pixels in the map frame the plan records (its
//!   `origin`, its resolution, the map's height), within the nanometre `isoc plan` rounds them to
//!   ([`M_ROUNDING`]): a scale edited in `resolution_mm_per_px` and `waypoints_mm` but not in the
//!   metres, or a point edited in one of the three, is refused (`isoc export` checks the same);
//! - the start is waypoint 0, every waypoint is finite and keeps the robot's body and margin
//!   (radius `robot_width_px / 2 + margin_px`) inside the map (its border is a wall).
//!
//! With the map ([`check_on_map`]; the file named in `plan.json`, or `--map`):
//! - its content hash ([`crate::maps::content_hash`]) is the one `isoc plan` recorded: the same
//!   map;
//! - the scale is the map's: a ROS map's YAML gives its resolution and origin, and the plan's
//!   must be the same (the moves are compiled from the plan's millimetres, so a plan whose scale
//!   was edited, or overridden with `isoc plan --resolution`, would drive a larger or smaller
//!   mission than the room). An image map has no scale of its own: there the metres above are
//!   the only record the plan's scale is checked against;
//! - the path is body-clear on it: the independent checker ([`crate::checker`]: the exact clearance
//!   `robot_width_px / 2 + margin_px` from every obstacle square, no tolerance beyond float
//!   rounding), after the same speck filter the plan was made with.

use std::path::{Path, PathBuf};

use crate::checker;
use crate::maps::content_hash;
use crate::maps::{self, Map};
use crate::planfile::PlanFile;

/// Half a unit of the third decimal: older `isoc plan`s wrote pixels to 3 decimals (today's
/// write the planner's exact `f32` values).
pub const PX_ROUNDING: f64 = 0.0005;
/// Half a unit of the second decimal: `isoc plan` writes millimetres to 2 decimals.
pub const MM_ROUNDING: f64 = 0.005;
/// Half a unit of the ninth decimal: `isoc plan` writes metres to 9 decimals, m.
pub const M_ROUNDING: f64 = 0.5e-9;
/// Float rounding of the comparisons, mm or px.
const FLOAT_EPS: f64 = 1e-9;
/// Relative float rounding of a scale read from a YAML file and written to plan.json.
const SCALE_EPS: f64 = 1e-9;

/// Why a plan is refused.
#[derive(Debug, thiserror::Error)]
pub enum PlanProblem {
    /// `waypoints_mm` is not `waypoints_px` times the resolution.
    #[error(
        "waypoint {index}: ({:.3}, {:.3}) px is ({:.3}, {:.3}) mm at {resolution} mm/px, but waypoints_mm says ({:.3}, {:.3}) ({off:.3} mm off; the rounding of plan.json allows {tolerance:.4} mm): the plan was edited",
        px[0], px[1], expected[0], expected[1], mm[0], mm[1]
    )]
    PxMm {
        /// The waypoint.
        index: usize,
        /// Its pixels.
        px: [f64; 2],
        /// Its millimetres.
        mm: [f64; 2],
        /// What the pixels make in millimetres.
        expected: [f64; 2],
        /// Distance between the two, mm.
        off: f64,
        /// What rounding allows, mm.
        tolerance: f64,
        /// The plan's resolution.
        resolution: f64,
    },
    /// `waypoints_m` (or `start_m`) is not the pixels in the plan's map frame.
    #[error(
        "{what} {index}: ({:.3}, {:.3}) px is ({:.9}, {:.9}) m in the plan's map frame (origin, {resolution} mm/px), but the plan says ({:.9}, {:.9}) m ({:.6} mm off): the plan was edited",
        px[0], px[1], expected[0], expected[1], m[0], m[1], off_m * 1000.0
    )]
    PxM {
        /// "waypoint" or "start".
        what: &'static str,
        /// The waypoint (0 for the start).
        index: usize,
        /// Its pixels.
        px: [f64; 2],
        /// Its metres as the plan gives them.
        m: [f64; 2],
        /// What the pixels make in metres.
        expected: [f64; 2],
        /// Distance between the two, m.
        off_m: f64,
        /// The plan's resolution.
        resolution: f64,
    },
    /// The plan's scale or origin is not its map's.
    #[error(
        "the map '{}' gives {map}, the plan {plan}: the moves are compiled from the plan's millimetres, so it would drive a mission of another size than the room; plan again on the map (without --resolution)",
        path.display()
    )]
    Scale {
        /// The map file.
        path: PathBuf,
        /// What the map gives ("7.65 mm/px (its YAML's resolution)").
        map: String,
        /// What the plan records.
        plan: String,
    },
    /// The start pose is not the path's first waypoint.
    #[error(
        "waypoint 0 ({:.3}, {:.3}) px is not the plan's start ({:.3}, {:.3}) px",
        first[0], first[1], start[0], start[1]
    )]
    Start {
        /// The start.
        start: [f64; 2],
        /// Waypoint 0.
        first: [f64; 2],
    },
    /// A number of the plan is not finite.
    #[error("the plan's {0} is not a finite number")]
    NotFinite(&'static str),
    /// A waypoint puts the robot's body (with its margin) outside the map.
    #[error(
        "waypoint {index} ({:.3}, {:.3}) px: the robot's body with its margin (radius {radius_px} px) leaves the {width} x {height} px map",
        at[0], at[1]
    )]
    OutsideMap {
        /// The waypoint.
        index: usize,
        /// Where it is, px.
        at: [f64; 2],
        /// The robot's radius, px.
        radius_px: f64,
        /// Map width, px.
        width: u32,
        /// Map height, px.
        height: u32,
    },
    /// The map file cannot be read.
    #[error(
        "the plan's map cannot be checked: {error}; give the map with --map <FILE>, or skip the map check with --no-map-check"
    )]
    MapUnreadable {
        /// What went wrong (names the file).
        error: String,
    },
    /// The plan records no map hash.
    #[error(
        "the plan records no map hash (written by an older isoc plan): plan again, or skip the map check with --no-map-check"
    )]
    NoHash,
    /// The map has another size than the plan's.
    #[error("the map '{path}' is {width} x {height} px; the plan was made for {plan_width} x {plan_height} px")]
    MapSize {
        /// The map file.
        path: PathBuf,
        /// Its width.
        width: usize,
        /// Its height.
        height: usize,
        /// The plan's map width.
        plan_width: u32,
        /// The plan's map height.
        plan_height: u32,
    },
    /// The map is not the one the plan was made for.
    #[error(
        "the map '{path}' is not the one the plan was made for (its content SHA-256 is {actual}, the plan records {recorded}): plan again on it, give the plan's map with --map, or skip the map check with --no-map-check"
    )]
    Hash {
        /// The map file.
        path: PathBuf,
        /// What the plan records.
        recorded: String,
        /// What the map hashes to.
        actual: String,
    },
    /// The path brings the robot's body (with its margin) into an obstacle.
    #[error(
        "waypoint {index} ({:.3}, {:.3}) px: on the leg to it from waypoint {} the robot's body with its margin (radius {radius_px} px) comes within {clearance_px:.3} px of an obstacle of '{path}' at ({:.2}, {:.2}) px, {:.3} px into it",
        waypoint[0], waypoint[1], index.saturating_sub(1), at[0], at[1], radius_px - clearance_px
    )]
    Collision {
        /// The waypoint the offending leg leads to (0: the start itself).
        index: usize,
        /// Where it is, px.
        waypoint: [f64; 2],
        /// The first offending point of the leg, px.
        at: [f64; 2],
        /// Its distance to the nearest obstacle square, px.
        clearance_px: f64,
        /// The clearance required: the robot's radius and margin, px.
        radius_px: f64,
        /// The map file.
        path: PathBuf,
    },
}

impl PlanProblem {
    /// The waypoint the problem is at, when it is at one.
    pub fn waypoint(&self) -> Option<usize> {
        match self {
            PlanProblem::PxMm { index, .. }
            | PlanProblem::PxM { index, .. }
            | PlanProblem::OutsideMap { index, .. }
            | PlanProblem::Collision { index, .. } => Some(*index),
            PlanProblem::Start { .. } => Some(0),
            _ => None,
        }
    }
}

/// The checks that need no map (see the module docs).
pub fn check_geometry(plan: &PlanFile) -> Result<(), PlanProblem> {
    let res = plan.resolution_mm_per_px;
    let r = plan.robot_width_px / 2.0 + plan.margin_px;
    for (what, v) in [
        ("resolution", res),
        ("robot width", plan.robot_width_px),
        ("margin", plan.margin_px),
        ("start heading", plan.start_heading_deg),
        ("start", plan.start_px[0]),
        ("start", plan.start_px[1]),
    ] {
        if !v.is_finite() {
            return Err(PlanProblem::NotFinite(what));
        }
    }
    let tolerance = PX_ROUNDING * res + MM_ROUNDING;
    let (w, h) = (f64::from(plan.map.width), f64::from(plan.map.height));
    for (index, (px, mm)) in plan.waypoints_px.iter().zip(&plan.waypoints_mm).enumerate() {
        if !(px.iter().chain(mm).all(|v| v.is_finite())) {
            return Err(PlanProblem::NotFinite("waypoints"));
        }
        let expected = [px[0] * res, px[1] * res];
        let off = (mm[0] - expected[0]).hypot(mm[1] - expected[1]);
        let per_axis = (mm[0] - expected[0]).abs().max((mm[1] - expected[1]).abs());
        if per_axis > tolerance + FLOAT_EPS {
            return Err(PlanProblem::PxMm {
                index,
                px: *px,
                mm: *mm,
                expected,
                off,
                tolerance,
                resolution: res,
            });
        }
        let slack = checker::FLOAT_ROUNDING_PX;
        let inside = |v: f64, size: f64| v >= r - slack && v <= size - r + slack;
        if !(inside(px[0], w) && inside(px[1], h)) {
            return Err(PlanProblem::OutsideMap {
                index,
                at: *px,
                radius_px: r,
                width: plan.map.width,
                height: plan.map.height,
            });
        }
    }
    if let Some(first) = plan.waypoints_px.first() {
        let d = (first[0] - plan.start_px[0]).abs().max((first[1] - plan.start_px[1]).abs());
        if d > PX_ROUNDING + FLOAT_EPS {
            return Err(PlanProblem::Start { start: plan.start_px, first: *first });
        }
    }
    check_map_frame(plan)
}

/// `waypoints_m` and `start_m` against the pixels (see the module docs); files without them
/// (older versions) pass.
pub fn check_map_frame(plan: &PlanFile) -> Result<(), PlanProblem> {
    let frame = plan.map_frame();
    let check = |what: &'static str, index: usize, px: &[f64; 2], m: &[f64; 2]| {
        let (x, y) = frame.to_map((px[0], px[1]));
        let (dx, dy) = (m[0] - x, m[1] - y);
        // The rounding to 9 decimals, and the float rounding of metres as large as these.
        let tolerance = M_ROUNDING + 1e-12 * (1.0 + x.abs().max(y.abs()));
        if !(dx.abs() <= tolerance && dy.abs() <= tolerance) {
            return Err(PlanProblem::PxM {
                what,
                index,
                px: *px,
                m: *m,
                expected: [x, y],
                off_m: dx.hypot(dy),
                resolution: plan.resolution_mm_per_px,
            });
        }
        Ok(())
    };
    if let Some(start_m) = &plan.start_m {
        check("start", 0, &plan.start_px, start_m)?;
    }
    for (index, (px, m)) in
        plan.waypoints_px.iter().zip(plan.waypoints_m.iter().flatten()).enumerate()
    {
        check("waypoint", index, px, m)?;
    }
    Ok(())
}

/// A ROS map's scale and origin against the plan's (see the module docs).
fn check_scale(plan: &PlanFile, map: &Map, path: &Path) -> Result<(), PlanProblem> {
    let res = plan.resolution_mm_per_px;
    if let Some(y) = map.resolution_mm_per_px() {
        if (res - y).abs() > SCALE_EPS * y {
            return Err(PlanProblem::Scale {
                path: path.into(),
                map: format!("{} mm/px (its YAML's resolution)", crate::planfile::round_to(y, 9)),
                plan: format!("{} mm/px", crate::planfile::round_to(res, 9)),
            });
        }
    }
    if let (Some(o), Some(p)) = (map.origin(), plan.origin) {
        let o = o.to_array();
        if o.iter().zip(&p).any(|(a, b)| (a - b).abs() > FLOAT_EPS) {
            return Err(PlanProblem::Scale {
                path: path.into(),
                map: format!("the origin {o:?} (its YAML's)"),
                plan: format!("the origin {p:?}"),
            });
        }
    }
    Ok(())
}

/// The map file to check against: `explicit` (`--map`), else the plan's `map.path` as given
/// (relative to the working directory), else relative to the plan file's folder.
pub fn map_file(plan: &PlanFile, plan_path: &Path, explicit: Option<&Path>) -> PathBuf {
    if let Some(p) = explicit {
        return p.into();
    }
    let given = PathBuf::from(&plan.map.path);
    if given.is_absolute() || given.exists() {
        return given;
    }
    match plan_path.parent() {
        Some(dir) if dir.join(&given).exists() => dir.join(given),
        _ => given,
    }
}

/// The checks against the map (see the module docs); `map` was read from `path`.
pub fn check_on_map(plan: &PlanFile, map: &Map, path: &Path) -> Result<(), PlanProblem> {
    if (map.width(), map.height()) != (plan.map.width as usize, plan.map.height as usize) {
        return Err(PlanProblem::MapSize {
            path: path.into(),
            width: map.width(),
            height: map.height(),
            plan_width: plan.map.width,
            plan_height: plan.map.height,
        });
    }
    let recorded = plan.map.content_sha256.as_ref().ok_or(PlanProblem::NoHash)?;
    let actual = content_hash::content_sha256(map);
    if !actual.eq_ignore_ascii_case(recorded) {
        return Err(PlanProblem::Hash { path: path.into(), recorded: recorded.clone(), actual });
    }
    check_scale(plan, map, path)?;
    // The map as the planner saw it: unknown cells freed when the plan was made with
    // `--unknown free`, then the speck filter.
    let freed;
    let map = if plan.unknown_cells.as_deref() == Some("free") {
        freed = map.clone().with_unknown_free();
        &freed
    } else {
        map
    };
    let filtered;
    let planned_on = if plan.map.min_obstacle_area > 0 {
        filtered = map.without_specks(plan.map.min_obstacle_area).0;
        &filtered
    } else {
        map
    };
    let pts = plan.points_px();
    let report = checker::check(planned_on, plan.robot_width_px, plan.margin_px, &pts);
    match report.violations.first() {
        None if report.collision_free() => Ok(()),
        first => {
            let v = first.copied().unwrap_or(checker::Violation {
                at: pts.first().copied().unwrap_or_default(),
                clearance_px: report.min_clearance_px,
                leg: 0,
            });
            // The first sample of the path is the start itself; the others lie on a leg, named
            // by the waypoint it leads to.
            let index = if v.leg == 0 && pts.first() == Some(&v.at) { 0 } else { v.leg + 1 };
            Err(PlanProblem::Collision {
                index,
                waypoint: plan.waypoints_px[index],
                at: [v.at.0, v.at.1],
                clearance_px: v.clearance_px,
                radius_px: report.required_clearance_px,
                path: path.into(),
            })
        }
    }
}

/// What [`validate`] checked.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Validated {
    /// The geometry and the map (this file).
    WithMap(PathBuf),
    /// The geometry only (`--no-map-check`).
    WithoutMap,
}

/// Every check: the geometry, then (unless `map_check` is false) the map.
pub fn validate(
    plan: &PlanFile,
    plan_path: &Path,
    explicit_map: Option<&Path>,
    map_check: bool,
) -> Result<Validated, PlanProblem> {
    check_geometry(plan)?;
    if !map_check {
        return Ok(Validated::WithoutMap);
    }
    let path = map_file(plan, plan_path, explicit_map);
    let map = maps::load(&path).map_err(|e| PlanProblem::MapUnreadable { error: e.to_string() })?;
    check_on_map(plan, &map, &path)?;
    Ok(Validated::WithMap(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planfile::{Leg, MapInfo, PlanStats, PLAN_FILE_VERSION};

    /// A 40 x 20 px room with a wall all round and a post at x 18..22, y 0..8; a 6 px robot.
    fn room() -> Map {
        Map::from_fn(40, 20, |x, y| {
            let wall = x == 0 || y == 0 || x == 39 || y == 19;
            let post = (18..22).contains(&x) && y < 8;
            !(wall || post)
        })
    }

    fn plan(map: &Map, px: &[[f64; 2]]) -> PlanFile {
        let res = 10.0;
        PlanFile {
            version: PLAN_FILE_VERSION,
            approach: "auto".into(),
            objective: "length".into(),
            angle_deg: 0.0,
            robot_width_px: 6.0,
            margin_px: 0.0,
            coverage_goal_pct: 99.6,
            resolution_mm_per_px: res,
            map: MapInfo {
                path: "room.png".into(),
                width: 40,
                height: 20,
                content_sha256: Some(content_hash::content_sha256(map)),
                min_obstacle_area: 0,
            },
            start_px: px[0],
            start_heading_deg: 0.0,
            waypoints_px: px.to_vec(),
            waypoints_mm: px.iter().map(|p| [p[0] * res, p[1] * res]).collect(),
            legs: vec![Leg::Main; px.len() - 1],
            stats: PlanStats::default(),
            frame: None,
            origin: None,
            unknown_cells: None,
            start_m: None,
            start_yaw_deg: None,
            waypoints_m: None,
            missions: None,
            scale: None,
        }
    }

    /// Under the post, from the left wall to the right: clear by a pixel.
    const PATH: [[f64; 2]; 3] = [[4.0, 12.0], [36.0, 12.0], [36.0, 15.0]];

    #[test]
    fn a_good_plan_passes() {
        let m = room();
        let p = plan(&m, &PATH);
        check_geometry(&p).unwrap();
        check_on_map(&p, &m, Path::new("room.png")).unwrap();
        // Touching exactly is legal: the post's bottom is y = 8, the body radius 3.
        let p = plan(&m, &[[4.0, 11.0], [36.0, 11.0]]);
        check_on_map(&p, &m, Path::new("room.png")).unwrap();
    }

    #[test]
    fn px_and_mm_must_agree_within_rounding() {
        let m = room();
        let mut p = plan(&m, &PATH);
        p.waypoints_mm[1][0] += MM_ROUNDING + PX_ROUNDING * 10.0 - 1e-6;
        check_geometry(&p).unwrap();
        let mut p = plan(&m, &PATH);
        for w in &mut p.waypoints_mm {
            w[0] *= 2.0;
            w[1] *= 2.0;
        }
        let e = check_geometry(&p).unwrap_err();
        assert_eq!(e.waypoint(), Some(0), "{e}");
        assert!(e.to_string().contains("waypoints_mm says (80.000, 240.000)"), "{e}");
        let mut p = plan(&m, &PATH);
        p.waypoints_mm[2][1] += 0.02;
        assert_eq!(check_geometry(&p).unwrap_err().waypoint(), Some(2));
    }

    #[test]
    fn waypoints_stay_inside_the_map() {
        let m = room();
        let p = plan(&m, &[[4.0, 12.0], [38.0, 12.0]]);
        let e = check_geometry(&p).unwrap_err();
        assert!(matches!(e, PlanProblem::OutsideMap { index: 1, .. }), "{e}");
        let mut p = plan(&m, &PATH);
        p.waypoints_px[1][0] = f64::NAN;
        assert!(matches!(check_geometry(&p), Err(PlanProblem::NotFinite(_))));
        let mut p = plan(&m, &PATH);
        p.start_px = [5.0, 12.0];
        assert!(matches!(check_geometry(&p), Err(PlanProblem::Start { .. })));
    }

    #[test]
    fn an_edited_waypoint_into_an_obstacle_is_named() {
        let m = room();
        let p = plan(&m, &[[4.0, 12.0], [12.0, 12.0], [20.0, 9.0], [36.0, 12.0]]);
        check_geometry(&p).unwrap();
        let e = check_on_map(&p, &m, Path::new("room.png")).unwrap_err();
        let PlanProblem::Collision { index, clearance_px, .. } = e else { panic!("{e}") };
        assert_eq!(index, 2, "the leg to waypoint 2 reaches the post first");
        assert!(clearance_px < 3.0);
        // A start too close to the wall is waypoint 0 itself.
        let p = plan(&m, &[[4.0, 3.5], [10.0, 3.5]]);
        let e = check_on_map(&p, &m, Path::new("room.png")).unwrap_err();
        assert_eq!(e.waypoint(), Some(0), "{e}");
    }

    #[test]
    fn another_map_is_refused() {
        let m = room();
        let p = plan(&m, &PATH);
        let other = Map::from_fn(40, 20, |x, y| m.is_free(x as i64, y as i64) && (x, y) != (30, 1));
        let e = check_on_map(&p, &other, Path::new("other.png")).unwrap_err();
        assert!(matches!(e, PlanProblem::Hash { .. }), "{e}");
        let e = check_on_map(&p, &Map::from_fn(41, 20, |_, _| true), Path::new("x")).unwrap_err();
        assert!(matches!(e, PlanProblem::MapSize { .. }), "{e}");
        let mut p = plan(&m, &PATH);
        p.map.content_sha256 = None;
        assert!(matches!(check_on_map(&p, &m, Path::new("x")), Err(PlanProblem::NoHash)));
    }

    #[test]
    fn the_map_is_found_next_to_the_plan() {
        let dir = tempfile::tempdir().unwrap();
        let m = room();
        let p = plan(&m, &PATH);
        let plan_path = dir.path().join("plan.json");
        assert_eq!(map_file(&p, &plan_path, None), PathBuf::from("room.png"));
        std::fs::write(dir.path().join("room.png"), b"").unwrap();
        assert_eq!(map_file(&p, &plan_path, None), dir.path().join("room.png"));
        assert_eq!(map_file(&p, &plan_path, Some(Path::new("x.pgm"))), PathBuf::from("x.pgm"));
        let e = validate(&p, &plan_path, Some(Path::new("/nonexistent/x.png")), true).unwrap_err();
        assert!(e.to_string().contains("--no-map-check"), "{e}");
        assert_eq!(validate(&p, &plan_path, None, false).unwrap(), Validated::WithoutMap);
    }
}
