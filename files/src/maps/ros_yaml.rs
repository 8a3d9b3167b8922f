//! ROS `map_server` YAML maps: the keys this tool reads, how `mode`, `negate` and the thresholds
//! turn pixels into cells (see [`super`] for the rules), and the image the YAML names.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::map_frame::Origin;
use super::{decode, open_regular, Cell, Map, MapError, MAX_YAML_FILE_BYTES};

/// How `map_server` turns pixel values into occupancy (the YAML's `mode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RosMode {
    /// Free, occupied or unknown by the thresholds (the default).
    #[default]
    Trinary,
    /// Occupancy scaled between the thresholds; transparency is unknown.
    Scale,
    /// The pixel value is the occupancy in percent.
    Raw,
}

impl RosMode {
    /// The name in the YAML file.
    pub fn name(self) -> &'static str {
        match self {
            RosMode::Trinary => "trinary",
            RosMode::Scale => "scale",
            RosMode::Raw => "raw",
        }
    }
}

/// The keys of a ROS `map_server` YAML file this tool reads.
#[derive(Clone, Debug, PartialEq)]
pub struct RosMapMeta {
    /// The image file, as written (relative to the YAML file unless absolute).
    pub image: String,
    /// Metres per pixel.
    pub resolution_m_per_px: f64,
    /// The map-frame pose of the image's bottom-left corner ((0, 0, 0) when absent).
    pub origin: Origin,
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy probability above which a pixel is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a pixel is free.
    pub free_thresh: f64,
    /// How pixel values become occupancy.
    pub mode: RosMode,
}

impl RosMapMeta {
    /// The cell of a pixel `[r, g, b, a]` of an image with (`has_alpha`) or without an alpha
    /// channel, by `mode` (see the module docs).
    pub fn cell(&self, [r, g, b, a]: [u8; 4], has_alpha: bool) -> Cell {
        let rgb = f64::from(r) + f64::from(g) + f64::from(b);
        match self.mode {
            RosMode::Trinary => {
                let mean = if has_alpha { (rgb + f64::from(a)) / 4.0 } else { rgb / 3.0 };
                self.threshold(self.occupancy(mean / 255.0))
            }
            RosMode::Scale => {
                if has_alpha && a != u8::MAX {
                    return Cell::Unknown;
                }
                self.threshold(self.occupancy(rgb / 3.0 / 255.0))
            }
            RosMode::Raw => {
                let v = (rgb / 3.0).round();
                if v <= 100.0 {
                    self.threshold(v / 100.0)
                } else {
                    Cell::Unknown
                }
            }
        }
    }

    /// ROS's classification of an opaque 8-bit grey value `v` (trinary and scale modes):
    /// `Some(true)` free, `Some(false)` occupied, `None` unknown.
    pub fn classify(&self, v: u8) -> Option<bool> {
        match self.cell([v, v, v, u8::MAX], false) {
            Cell::Free => Some(true),
            Cell::Occupied => Some(false),
            Cell::Unknown => None,
        }
    }

    fn occupancy(&self, shade: f64) -> f64 {
        if self.negate {
            shade
        } else {
            1.0 - shade
        }
    }

    fn threshold(&self, p: f64) -> Cell {
        if p > self.occupied_thresh {
            Cell::Occupied
        } else if p < self.free_thresh {
            Cell::Free
        } else {
            Cell::Unknown
        }
    }
}

/// The YAML document as written; checked into [`RosMapMeta`].
#[derive(Deserialize)]
struct RosYaml {
    image: String,
    resolution: f64,
    #[serde(default)]
    origin: Option<Vec<f64>>,
    #[serde(default)]
    negate: Option<Flag>,
    #[serde(default)]
    occupied_thresh: Option<f64>,
    #[serde(default)]
    free_thresh: Option<f64>,
    #[serde(default)]
    mode: Option<String>,
}

/// `negate` as ROS files write it: `0` / `1`, or a boolean.
#[derive(Deserialize)]
#[serde(untagged)]
enum Flag {
    Bool(bool),
    Int(i64),
}

/// ROS's default `occupied_thresh`.
pub const DEFAULT_OCCUPIED_THRESH: f64 = 0.65;
/// ROS's default `free_thresh`.
pub const DEFAULT_FREE_THRESH: f64 = 0.196;

/// Parses a ROS map YAML document. Errors carry the 1-based line (0: the file as a whole).
pub fn parse_ros_yaml(text: &str) -> Result<RosMapMeta, (usize, String)> {
    let raw: RosYaml = serde_saphyr::from_str(text).map_err(|e| {
        let line = e.location().map_or(0, |l| l.line() as usize);
        let msg = yaml_message(&e, text, line);
        // A missing key is about the file, not the line the parser stopped at.
        match msg.find("missing field") {
            Some(i) => (0, msg[i..].split(" in '").next().unwrap_or("").to_string()),
            None => (line, msg),
        }
    })?;
    if raw.image.trim().is_empty() {
        return Err((0, "image is empty".into()));
    }
    let r = raw.resolution;
    if !(r.is_finite() && r > 0.0) {
        return Err((
            0,
            format!("resolution must be a positive number of metres per pixel, got {r}"),
        ));
    }
    let origin = match raw.origin.as_deref() {
        None => Origin::default(),
        Some([x, y, yaw]) if x.is_finite() && y.is_finite() && yaw.is_finite() => {
            Origin { x_m: *x, y_m: *y, yaw_rad: *yaw }
        }
        Some(v) => {
            return Err((
                0,
                format!("origin must be [x, y, yaw] (three finite numbers), got {v:?}"),
            ))
        }
    };
    let negate = match raw.negate {
        None | Some(Flag::Bool(false)) | Some(Flag::Int(0)) => false,
        Some(Flag::Bool(true)) | Some(Flag::Int(1)) => true,
        Some(Flag::Int(v)) => return Err((0, format!("negate must be 0 or 1, got {v}"))),
    };
    let mode = match raw.mode.as_deref() {
        None | Some("trinary") => RosMode::Trinary,
        Some("scale") => RosMode::Scale,
        Some("raw") => RosMode::Raw,
        Some(m) => {
            return Err((0, format!("mode must be trinary, scale or raw, got '{m}'")));
        }
    };
    let occupied_thresh = raw.occupied_thresh.unwrap_or(DEFAULT_OCCUPIED_THRESH);
    let free_thresh = raw.free_thresh.unwrap_or(DEFAULT_FREE_THRESH);
    if !(0.0..=1.0).contains(&free_thresh) || !(0.0..=1.0).contains(&occupied_thresh) {
        return Err((0, "free_thresh and occupied_thresh must be within [0, 1]".into()));
    }
    if free_thresh > occupied_thresh {
        return Err((
            0,
            format!(
                "free_thresh ({free_thresh}) is greater than occupied_thresh ({occupied_thresh})"
            ),
        ));
    }
    Ok(RosMapMeta {
        image: raw.image,
        resolution_m_per_px: r,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// The parser's message without its location (given apart), with the line it is about.
fn yaml_message(e: &serde_saphyr::Error, text: &str, line: usize) -> String {
    let full = e.to_string();
    let first = full.lines().next().unwrap_or("").trim();
    let first = first.strip_prefix("error: ").unwrap_or(first);
    // "line 2 column 13: invalid floating point": the location is given apart.
    let msg = match first.split_once(": ") {
        Some((loc, rest)) if loc.starts_with("line ") => rest,
        _ => first,
    };
    match text.lines().nth(line.wrapping_sub(1)).map(str::trim).filter(|l| !l.is_empty()) {
        Some(l) => format!("{msg} in '{}'", l.chars().take(80).collect::<String>()),
        None => msg.to_string(),
    }
}

pub(super) fn read_yaml_meta(path: &Path) -> Result<RosMapMeta, MapError> {
    use std::io::Read as _;
    let mut file = open_regular(path, MAX_YAML_FILE_BYTES)?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).map_err(|source| MapError::Read { path: path.into(), source })?;
    let text = String::from_utf8(bytes).map_err(|_| MapError::Yaml {
        path: path.into(),
        line: 0,
        message: "not UTF-8 text".into(),
    })?;
    parse_ros_yaml(&text).map_err(|(line, message)| MapError::Yaml {
        path: path.into(),
        line,
        message,
    })
}

pub(super) fn image_path(yaml: &Path, meta: &RosMapMeta) -> PathBuf {
    yaml.parent().unwrap_or(Path::new("")).join(&meta.image)
}

/// Loads a ROS `map_server` YAML map (unknown cells marked; they are not free).
pub fn load_ros_yaml(path: &Path) -> Result<Map, MapError> {
    let meta = read_yaml_meta(path)?;
    let img = decode(&image_path(path, &meta))?;
    let has_alpha = img.color().has_alpha();
    let rgba = img.to_rgba8();
    let map = Map::from_cells(rgba.width() as usize, rgba.height() as usize, |x, y| {
        meta.cell(rgba.get_pixel(x as u32, y as u32).0, has_alpha)
    });
    Ok(map
        .with_resolution_mm_per_px(Some(meta.resolution_m_per_px * 1000.0))
        .with_origin(Some(meta.origin)))
}
