//! The plan file (`plan.json`): what `isoc plan` writes and `isoc send` reads.
//!
//! Coordinates are in the image frame of the map: x to the right, y downwards, origin at the
//! top-left corner of the image, pixel `(c, r)` spanning `[c, c+1) x [r, r+1)`. Millimetres are
//! pixels times `resolution_mm_per_px` in the same frame. Angles are in degrees, measured from
//! +x towards +y (clockwise on screen, because y points down).
//!
//! Beside the image frame, every plan isoc writes carries the path in the ROS map frame
//! (`frame`, `origin`, `start_m`, `start_yaw_deg`, `waypoints_m`; see [`crate::maps::map_frame`]),
//! and a plan of every region (`isoc plan --all-regions`) carries one [`Mission`] per region in
//! `missions`. Files without those fields (older versions) still load.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::maps::map_frame::{MapFrame, Origin};

/// The plan file format version this code writes and reads.
pub const PLAN_FILE_VERSION: u32 = 1;

/// The kind of one leg of the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Leg {
    /// A main segment: part of the beam of parallel lines (the sweep).
    Main,
    /// An auxiliary segment: a link between main segments (or a completion pass).
    Aux,
}

/// The map a plan was made for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapInfo {
    /// The map file as given on the command line.
    pub path: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// SHA-256 of the map's occupancy grid as `isoc plan` read it ([`crate::maps::content_hash`]),
    /// so that `isoc send` can tell the map at hand is the one planned on (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub content_sha256: Option<String>,
    /// The `--min-obstacle-area` planned with: obstacle specks smaller than this were free.
    #[serde(default)]
    pub min_obstacle_area: u32,
}

/// Figures about a plan, as the core planner computed them (plus host timings). `Default` is
/// all zeros (for test plans whose figures nothing reads).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanStats {
    /// Path length in pixels.
    pub length_px: f64,
    /// Path length in millimetres.
    pub length_mm: f64,
    /// Length of the main legs in pixels.
    pub main_length_px: f64,
    /// Length of the auxiliary legs in pixels.
    pub aux_length_px: f64,
    /// Covered share of the coverable free pixels, in percent.
    pub coverage_pct: f64,
    /// Free pixels a robot in the start's region can cover.
    pub coverable_px: u64,
    /// Free pixels the path covers.
    pub covered_px: u64,
    /// Free pixels of the map.
    pub free_px: u64,
    /// Free pixels no robot in the start's region can cover.
    pub unreachable_px: u64,
    /// Number of heading changes.
    pub turns: u64,
    /// Sum of the heading changes, in degrees.
    pub turning_deg: f64,
    /// Number of main segments.
    pub main_segments: u64,
    /// Number of c-space regions of the map.
    pub regions: u64,
    /// Wall-clock planning time in milliseconds (excluding map loading).
    pub plan_ms: f64,
    /// Bytes of planner workspace for this map.
    pub workspace_bytes: u64,
    /// Completion targets visited (robot positions that cover slivers the lanes miss).
    #[serde(default)]
    pub extra_targets: u64,
    /// Segments or targets the planner could not route to (left out of the path).
    #[serde(default)]
    pub skipped: u64,
    /// Obstacle specks removed by `--min-obstacle-area`.
    #[serde(default)]
    pub specks_removed: u64,
}

/// A coverage plan as stored in `plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Format version ([`PLAN_FILE_VERSION`]).
    pub version: u32,
    /// The approach requested (`auto`, `exhaustive`, `quadrant`, `inertia` or `bcdc`).
    pub approach: String,
    /// What `auto` (and BCDC's sweep choice) minimised: `length` or `time` (absent in older
    /// files: `length`).
    #[serde(default = "default_objective")]
    pub objective: String,
    /// Orientation of the beam of main lines, degrees.
    pub angle_deg: f64,
    /// Robot (disc) diameter in pixels.
    pub robot_width_px: f64,
    /// Safety margin, pixels: every point of the path keeps `robot_width_px / 2 + margin_px` from
    /// every obstacle square (absent in older files: 0).
    #[serde(default)]
    pub margin_px: f64,
    /// The coverage goal planned with: completion adds visits until this share of the
    /// coverable pixels is covered, percent (absent in older files: the default, 99.6).
    #[serde(default = "default_coverage_goal")]
    pub coverage_goal_pct: f64,
    /// Millimetres per pixel.
    pub resolution_mm_per_px: f64,
    /// The map.
    pub map: MapInfo,
    /// Start position, pixels.
    pub start_px: [f64; 2],
    /// Heading at the start, degrees in [0, 360): the direction of the first leg unless given.
    pub start_heading_deg: f64,
    /// The path, pixels; waypoint 0 is the start.
    #[serde(deserialize_with = "bounded::list")]
    pub waypoints_px: Vec<[f64; 2]>,
    /// The path, millimetres.
    #[serde(deserialize_with = "bounded::list")]
    pub waypoints_mm: Vec<[f64; 2]>,
    /// Kind of each leg: `legs[i]` joins waypoints `i` and `i + 1`.
    #[serde(deserialize_with = "bounded::list")]
    pub legs: Vec<Leg>,
    /// Figures.
    pub stats: PlanStats,
    /// The frame of `waypoints_m`: `"map"`, the ROS map frame (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<String>,
    /// The map frame's origin `[x, y, yaw]` (metres, radians): the map-frame pose of the image's
    /// bottom-left corner, from the ROS YAML (`[0, 0, 0]` for an image map).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 3]>,
    /// How unknown map cells were planned: `"obstacle"` (the default) or `"free"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unknown_cells: Option<String>,
    /// The start in the map frame, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_m: Option<[f64; 2]>,
    /// The start heading in the map frame, degrees counter-clockwise from +x, in [0, 360).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_yaw_deg: Option<f64>,
    /// The path in the map frame, metres (x right, y up).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "bounded::some_list"
    )]
    pub waypoints_m: Option<Vec<[f64; 2]>>,
    /// With `--all-regions`: one mission per region of the map, the one above first.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "bounded::some_list"
    )]
    pub missions: Option<Vec<Mission>>,
    /// Where `resolution_mm_per_px` comes from: `"map"` (a ROS map's YAML), `"given"`
    /// (`--resolution`) or `"assumed"` (an image map without `--resolution`: the default 7.65;
    /// the pictures and `isoc send` say so). Absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<String>,
}

/// The plan of one region of the map, in a plan of every region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mission {
    /// Its number, from 1 (`isoc send --mission N`).
    pub mission: u32,
    /// Orientation of its main lines, degrees.
    pub angle_deg: f64,
    /// Start position, pixels.
    pub start_px: [f64; 2],
    /// Start position in the map frame, metres.
    pub start_m: [f64; 2],
    /// Heading at the start, degrees in [0, 360), image frame.
    pub start_heading_deg: f64,
    /// Heading at the start in the map frame, degrees in [0, 360).
    pub start_yaw_deg: f64,
    /// The path, pixels.
    #[serde(deserialize_with = "bounded::list")]
    pub waypoints_px: Vec<[f64; 2]>,
    /// The path, millimetres (image frame).
    #[serde(deserialize_with = "bounded::list")]
    pub waypoints_mm: Vec<[f64; 2]>,
    /// The path, metres (map frame).
    #[serde(deserialize_with = "bounded::list")]
    pub waypoints_m: Vec<[f64; 2]>,
    /// Kind of each leg.
    #[serde(deserialize_with = "bounded::list")]
    pub legs: Vec<Leg>,
    /// Figures (coverage of this region).
    pub stats: PlanStats,
}

/// Lists read with a bound: a list longer than [`MAX_PLAN_WAYPOINTS`] stops the parser at its
/// first entry beyond (the file is not read further), so a plan of millions of waypoints costs
/// no more than one at the limit.
mod bounded {
    use std::fmt;
    use std::marker::PhantomData;

    use serde::de::{Deserialize, Deserializer, Error as _, SeqAccess, Visitor};

    use super::MAX_PLAN_WAYPOINTS;

    struct Bounded<T>(PhantomData<T>);

    impl<'de, T: Deserialize<'de>> Visitor<'de> for Bounded<T> {
        type Value = Vec<T>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "a list of at most {MAX_PLAN_WAYPOINTS} entries")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut v = Vec::new();
            while let Some(x) = seq.next_element()? {
                if v.len() as u64 >= MAX_PLAN_WAYPOINTS {
                    return Err(A::Error::custom(format!(
                        "a list of more than the {MAX_PLAN_WAYPOINTS} waypoints a plan may hold"
                    )));
                }
                v.push(x);
            }
            Ok(v)
        }
    }

    /// A bounded list.
    pub fn list<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Vec<T>, D::Error> {
        d.deserialize_seq(Bounded(PhantomData))
    }

    /// An optional bounded list (present: a list; the field's `default` covers absent).
    pub fn some_list<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Option<Vec<T>>, D::Error> {
        list(d).map(Some)
    }
}

fn default_objective() -> String {
    "length".into()
}

fn default_coverage_goal() -> f64 {
    f64::from(isoc_core::plan::DEFAULT_COVERAGE_GOAL_PCT)
}

/// Why a plan file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum PlanIoError {
    /// Reading or writing failed.
    #[error("cannot {action} plan '{path}': {source}")]
    Io {
        /// "read" or "write".
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid plan JSON.
    #[error("cannot read plan '{path}': {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// Valid JSON, but not a consistent plan.
    #[error("cannot read plan '{path}': {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Most waypoints a plan file may hold, all missions together (a documented limit, not a
/// capacity of the planner): [`isoc_core::tour::MAX_ORDER_SEGMENTS`] segments, the most the
/// planner orders in one plan, times [`isoc_core::workspace::WAYPOINTS_PER_SEGMENT`], the
/// waypoints it writes at most for each: 192 000. The plans of the ten maps of `maps/` hold at
/// most a few thousand; 192 000 waypoints would keep a Khepera III driving for weeks.
pub const MAX_PLAN_WAYPOINTS: u64 =
    (isoc_core::tour::MAX_ORDER_SEGMENTS * isoc_core::workspace::WAYPOINTS_PER_SEGMENT) as u64;

/// Most bytes one waypoint takes in `plan.json` as `isoc plan` writes it: its pixels, its
/// millimetres and its metres, each a pretty-printed pair of at most 24-character numbers with
/// their indentation (3 x 70 bytes), and its leg (20 bytes), with room to spare.
pub const MAX_WAYPOINT_BYTES: u64 = 256;

/// A reader that counts the bytes it gave.
struct Counted<R> {
    inner: R,
    read: u64,
}

impl<R: std::io::Read> std::io::Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        Ok(n)
    }
}

/// Runs of consecutive main legs in `legs`: what the pictures number ([`PlanFile::main_leg_count`]).
pub fn main_leg_runs(legs: &[Leg]) -> usize {
    legs.iter()
        .enumerate()
        .filter(|&(i, l)| *l == Leg::Main && (i == 0 || legs[i - 1] != Leg::Main))
        .count()
}

/// Largest plan file read, bytes: [`MAX_PLAN_WAYPOINTS`] of [`MAX_WAYPOINT_BYTES`] each, twice
/// (a plan of every region repeats its first mission at the top), and 1 MiB for the rest. A
/// larger file is refused from its size, before a byte of it is read.
pub const MAX_PLAN_FILE_BYTES: u64 = 2 * MAX_PLAN_WAYPOINTS * MAX_WAYPOINT_BYTES + (1 << 20);

impl PlanFile {
    /// Checks the invariants a reader relies on.
    pub fn validate(&self) -> Result<(), String> {
        if self.version != PLAN_FILE_VERSION {
            return Err(format!(
                "unsupported plan version {} (this tool reads version {PLAN_FILE_VERSION})",
                self.version
            ));
        }
        if self.waypoints_px.is_empty() {
            return Err("the plan has no waypoints".into());
        }
        if self.waypoints_mm.len() != self.waypoints_px.len() {
            return Err(format!(
                "{} waypoints in mm but {} in px",
                self.waypoints_mm.len(),
                self.waypoints_px.len()
            ));
        }
        // A plan of every region repeats mission 1 at the top: count the missions alone.
        let total = match &self.missions {
            Some(ms) => ms.iter().map(|m| m.waypoints_px.len()).sum::<usize>(),
            None => self.waypoints_px.len(),
        };
        if total as u64 > MAX_PLAN_WAYPOINTS {
            return Err(format!(
                "{total} waypoints, more than the {MAX_PLAN_WAYPOINTS} a plan may hold"
            ));
        }
        if self.legs.len() + 1 != self.waypoints_px.len() {
            return Err(format!(
                "{} legs for {} waypoints (expected one leg per consecutive pair)",
                self.legs.len(),
                self.waypoints_px.len()
            ));
        }
        let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
        if !self.waypoints_px.iter().chain(&self.waypoints_mm).all(finite) {
            return Err("a waypoint is not finite".into());
        }
        if !(self.robot_width_px > 0.0 && self.resolution_mm_per_px > 0.0) {
            return Err("robot_width_px and resolution_mm_per_px must be > 0".into());
        }
        self.validate_map_frame()?;
        Ok(())
    }

    /// The map-frame and mission fields: one metre waypoint per pixel waypoint, finite.
    fn validate_map_frame(&self) -> Result<(), String> {
        let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
        if let Some(m) = &self.waypoints_m {
            if m.len() != self.waypoints_px.len() {
                return Err(format!(
                    "{} waypoints in m but {} in px",
                    m.len(),
                    self.waypoints_px.len()
                ));
            }
            if !m.iter().all(finite) {
                return Err("a waypoint in m is not finite".into());
            }
        }
        if self.origin.is_some_and(|o| !o.iter().all(|v| v.is_finite())) {
            return Err("origin is not finite".into());
        }
        for (i, m) in self.missions.iter().flatten().enumerate() {
            let n = m.waypoints_px.len();
            if m.mission as usize != i + 1 {
                return Err(format!("mission {} is listed as number {}", i + 1, m.mission));
            }
            if n == 0
                || m.waypoints_mm.len() != n
                || m.waypoints_m.len() != n
                || m.legs.len() + 1 != n
            {
                return Err(format!("mission {}: waypoints and legs do not match", m.mission));
            }
            if !m.waypoints_px.iter().chain(&m.waypoints_mm).chain(&m.waypoints_m).all(finite) {
                return Err(format!("mission {}: a waypoint is not finite", m.mission));
            }
        }
        Ok(())
    }

    /// The map frame of the plan: its origin (`[0, 0, 0]` in files without one), resolution
    /// and map height.
    pub fn map_frame(&self) -> MapFrame {
        let origin = self.origin.map(Origin::from_array).unwrap_or_default();
        MapFrame::new(origin, self.resolution_mm_per_px, self.map.height as usize)
    }

    /// The path in the map frame, metres: as stored, or computed from the pixels for files
    /// without `waypoints_m`.
    pub fn points_m(&self) -> Vec<(f64, f64)> {
        match &self.waypoints_m {
            Some(m) => m.iter().map(|p| (p[0], p[1])).collect(),
            None => {
                let f = self.map_frame();
                self.points_px().into_iter().map(|p| f.to_map(p)).collect()
            }
        }
    }

    /// Number of missions: those of a plan of every region, else 1 (the plan itself).
    pub fn mission_count(&self) -> usize {
        self.missions.as_ref().map_or(1, Vec::len)
    }

    /// The plan of mission `n` (from 1) as a plan of its own: its path, start and figures in
    /// the top-level fields, no mission list. Mission 1 of a plan without missions is the plan.
    pub fn mission(&self, n: usize) -> Result<PlanFile, String> {
        let count = self.mission_count();
        if n == 0 || n > count {
            return Err(format!(
                "the plan has {count} mission{}; --mission takes 1{}",
                if count == 1 { "" } else { "s" },
                if count == 1 { String::new() } else { format!(" to {count}") }
            ));
        }
        let Some(missions) = &self.missions else { return Ok(self.clone()) };
        let m = &missions[n - 1];
        Ok(PlanFile {
            angle_deg: m.angle_deg,
            start_px: m.start_px,
            start_heading_deg: m.start_heading_deg,
            waypoints_px: m.waypoints_px.clone(),
            waypoints_mm: m.waypoints_mm.clone(),
            legs: m.legs.clone(),
            stats: m.stats.clone(),
            start_m: Some(m.start_m),
            start_yaw_deg: Some(m.start_yaw_deg),
            waypoints_m: Some(m.waypoints_m.clone()),
            missions: None,
            ..self.clone()
        })
    }

    /// The plan as pretty JSON.
    pub fn to_json(&self) -> String {
        // Serialising plain data to a String cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses and validates plan JSON; `path` only names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, PlanIoError> {
        let plan: PlanFile = serde_json::from_str(text)
            .map_err(|source| PlanIoError::Json { path: path.into(), source })?;
        plan.validate().map_err(|message| PlanIoError::Invalid { path: path.into(), message })?;
        Ok(plan)
    }

    /// Reads and validates a plan file (a regular file of at most [`MAX_PLAN_FILE_BYTES`]): its
    /// size is checked before a byte is read, and the reader stops at the limit (a file that
    /// grows meanwhile, or a file system that reports no size, is refused the same way).
    pub fn load(path: &Path) -> Result<Self, PlanIoError> {
        use std::io::Read as _;
        let io = |source| PlanIoError::Io { action: "read", path: path.into(), source };
        let too_large = |len: u64| {
            PlanIoError::Invalid {
            path: path.into(),
            message: format!(
                "the file has {} bytes, more than the {MAX_PLAN_FILE_BYTES} bytes of the largest plan isoc writes ({MAX_PLAN_WAYPOINTS} waypoints)",
                if len > MAX_PLAN_FILE_BYTES { len.to_string() } else { "more".into() }
            ),
        }
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            let message = format!("it is {}, not a regular file", crate::maps::file_kind(&meta));
            return Err(PlanIoError::Invalid { path: path.into(), message });
        }
        if meta.len() > MAX_PLAN_FILE_BYTES {
            return Err(too_large(meta.len()));
        }
        // Parsed as it is read, so that a list beyond the limit ends the reading ([`bounded`]).
        let file = std::fs::File::open(path).map_err(io)?;
        let mut reader = Counted { inner: file.take(MAX_PLAN_FILE_BYTES + 1), read: 0 };
        let parsed = serde_json::from_reader(std::io::BufReader::new(&mut reader));
        if reader.read > MAX_PLAN_FILE_BYTES {
            return Err(too_large(0));
        }
        let plan: PlanFile = parsed.map_err(|source| {
            if source.is_io() {
                io(source.into())
            } else {
                PlanIoError::Json { path: path.into(), source }
            }
        })?;
        plan.validate().map_err(|message| PlanIoError::Invalid { path: path.into(), message })?;
        Ok(plan)
    }

    /// Writes the plan as pretty JSON, safely ([`crate::safe_write`]: a temporary beside
    /// it, synced, renamed over it; an older file survives any failure).
    pub fn save(&self, path: &Path) -> Result<(), PlanIoError> {
        crate::safe_write::write("-o", path, self.file_text().as_bytes()).map_err(|e| {
            PlanIoError::Io { action: "write", path: path.into(), source: std::io::Error::other(e) }
        })
    }

    /// The file's text as [`Self::save`] writes it: pretty JSON and a newline.
    pub fn file_text(&self) -> String {
        let mut text = self.to_json();
        text.push('\n');
        text
    }

    /// The main legs as the pictures number them: each run of consecutive main legs is one
    /// (the planner writes a main segment, and a completion piece it drives as a segment, as
    /// main legs; `stats.main_segments` counts the main segments alone).
    pub fn main_leg_count(&self) -> usize {
        main_leg_runs(&self.legs)
    }

    /// The waypoints in pixels as `(x, y)` pairs.
    pub fn points_px(&self) -> Vec<(f64, f64)> {
        self.waypoints_px.iter().map(|p| (p[0], p[1])).collect()
    }
}

/// Rounds to `decimals` decimal places (keeps JSON free of `f32` noise like 17.299999237).
pub fn round_to(v: f64, decimals: i32) -> f64 {
    let s = 10f64.powi(decimals);
    (v * s).round() / s
}

/// Heading of the direction from `a` to `b` in degrees (image frame, [0, 360)); `None` if the
/// points coincide.
pub fn heading_deg(a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    if dx == 0.0 && dy == 0.0 {
        return None;
    }
    Some(dy.atan2(dx).to_degrees().rem_euclid(360.0))
}

#[cfg(test)]
mod tests;
