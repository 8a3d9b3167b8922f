//! Loading occupancy maps: PNG / PGM images and ROS `map_server` YAML files.
//!
//! Images: white is free, black is obstacle; a pixel is free when its luma is at least
//! [`FREE_THRESHOLD`] (colour images are converted to luma) and its alpha is not zero. An image
//! has no unknown cells.
//!
//! ROS YAML (`image`, `resolution`, `origin`, `negate`, `occupied_thresh`, `free_thresh`, `mode`),
//! read as `nav2_map_server` (ROS 2) reads it: the image path is relative to the YAML file, the
//! resolution (metres per pixel) becomes millimetres per pixel, the origin is the map-frame pose
//! of the image's bottom-left corner (see [`crate::frame`]), and each pixel becomes a [`Cell`]:
//!
//! - `trinary` (default): the mean of the colour channels (and of alpha, when the image has one)
//!   is the shade `s` in [0, 1]; the occupancy is `p = 1 - s` (`p = s` with `negate: 1`);
//!   occupied if `p > occupied_thresh`, free if `p < free_thresh`, unknown otherwise.
//! - `scale`: as trinary, on the colour channels only; a pixel that is not opaque is unknown, and
//!   a pixel between the thresholds (ROS gives it a scaled value 1..99) is neither free nor
//!   occupied: unknown for planning.
//! - `raw`: the pixel's value `v` (mean of the colour channels, 0..255) is the occupancy in
//!   percent: `v <= 100` is classified with the thresholds as `p = v / 100`, larger values are
//!   unknown. `negate` does not apply (as in ROS 2).
//!
//! Unknown cells are obstacles for planning unless the caller frees them
//! ([`Map::with_unknown_free`], `isoc plan --unknown free`).
//!
//! Only regular files are read (a FIFO, a device such as `/dev/zero` or a directory is refused
//! before it is opened), their size is checked first ([`MAX_MAP_FILE_BYTES`],
//! [`MAX_YAML_FILE_BYTES`]), and an image's dimensions are read from its header and checked
//! against the planner's [`MAX_MAP_SIDE`] before a pixel is decoded.

use std::fmt;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageDecoder, ImageReader, Limits};
use isoc_core::grid::morph::MAX_MAP_SIDE;
use serde::Deserialize;

use crate::frame::Origin;

/// Luma at or above which an image pixel is free.
pub const FREE_THRESHOLD: u8 = 128;

/// Largest map file read, bytes: an uncompressed 16-bit RGBA image of the largest map the
/// planner supports ([`MAX_MAP_SIDE`] squared, 8 bytes a pixel), plus 1 MiB of headers.
pub const MAX_MAP_FILE_BYTES: u64 = (MAX_MAP_SIDE * MAX_MAP_SIDE * 8) as u64 + (1 << 20);

/// Largest decoded image, bytes (the image crate's allocation limit): the same 16-bit RGBA.
pub const MAX_DECODED_BYTES: u64 = (MAX_MAP_SIDE * MAX_MAP_SIDE * 8) as u64;

/// Largest ROS map YAML file read, bytes (real ones are a few hundred).
pub const MAX_YAML_FILE_BYTES: u64 = 64 * 1024;

/// What one cell of an occupancy map holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Free space.
    Free,
    /// An obstacle.
    Occupied,
    /// Not known (ROS's -1, e.g. grey 205 in a `map_saver` image).
    Unknown,
}

/// An occupancy map: a grid of free / obstacle pixels in the image frame
/// (x to the right, y downwards, origin at the top-left corner), with the unknown cells marked.
#[derive(Clone, PartialEq)]
pub struct Map {
    width: usize,
    height: usize,
    free: Vec<bool>,
    /// Unknown cells, row-major; empty when the map has none.
    unknown: Vec<bool>,
    /// Millimetres per pixel, when the map file says (ROS YAML).
    resolution_mm_per_px: Option<f64>,
    /// The map frame's origin, when the map file says (ROS YAML).
    origin: Option<Origin>,
}

impl fmt::Debug for Map {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Map")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("free_px", &self.free_px())
            .field("unknown_px", &self.unknown_px())
            .field("resolution_mm_per_px", &self.resolution_mm_per_px())
            .field("origin", &self.origin)
            .finish()
    }
}

/// Why a map could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be opened or read.
    #[error("cannot read map '{path}': {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The path names something other than a regular file.
    #[error("cannot read map '{path}': it is {what}, not a regular file")]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is ("a directory", "a FIFO", "a device", ...).
        what: &'static str,
    },
    /// The file is larger than any map the planner supports.
    #[error("cannot read map '{path}': the file has {bytes} bytes, more than a map the planner supports can need ({max} bytes)")]
    FileTooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The largest size read.
        max: u64,
    },
    /// The image header gives more pixels than the planner supports.
    #[error("map '{path}' is {width} x {height} px, larger than the planner supports ({max} x {max} px)")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
        /// Largest side.
        max: usize,
    },
    /// The file is not an image this tool can decode, or is corrupt.
    #[error("cannot read map '{path}': {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The image has no pixels.
    #[error("map '{path}' is empty ({width} x {height} pixels)")]
    Empty {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// The YAML file is malformed.
    #[error("cannot read map '{path}': {}{message}", line_prefix(*.line))]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// 1-based line number (0: the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

fn line_prefix(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!("line {line}: ")
    }
}

impl Map {
    /// A map of `width` x `height` pixels whose pixel `(x, y)` is free when `free(x, y)`.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut free: impl FnMut(usize, usize) -> bool,
    ) -> Self {
        Self::from_cells(width, height, |x, y| if free(x, y) { Cell::Free } else { Cell::Occupied })
    }

    /// A map of `width` x `height` pixels whose pixel `(x, y)` holds `cell(x, y)`.
    pub fn from_cells(
        width: usize,
        height: usize,
        mut cell: impl FnMut(usize, usize) -> Cell,
    ) -> Self {
        let mut free = Vec::with_capacity(width * height);
        let mut unknown = Vec::new();
        for y in 0..height {
            for x in 0..width {
                let c = cell(x, y);
                if c == Cell::Unknown && unknown.is_empty() {
                    unknown = vec![false; width * height];
                }
                if c == Cell::Unknown {
                    unknown[y * width + x] = true;
                }
                free.push(c == Cell::Free);
            }
        }
        Self { width, height, free, unknown, resolution_mm_per_px: None, origin: None }
    }

    /// A map from ASCII art: `#` is an obstacle, `?` unknown, anything else free; rows are lines.
    pub fn from_ascii(art: &str) -> Self {
        let rows: Vec<&[u8]> =
            art.lines().map(str::trim).filter(|l| !l.is_empty()).map(str::as_bytes).collect();
        let width = rows.first().map_or(0, |r| r.len());
        Self::from_cells(width, rows.len(), |x, y| match rows[y].get(x) {
            Some(b'#') | None => Cell::Occupied,
            Some(b'?') => Cell::Unknown,
            Some(_) => Cell::Free,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Millimetres per pixel, when the map file gave it.
    pub fn resolution_mm_per_px(&self) -> Option<f64> {
        self.resolution_mm_per_px
    }

    /// Sets the resolution the map file gave.
    pub fn with_resolution_mm_per_px(mut self, mm_per_px: Option<f64>) -> Self {
        self.resolution_mm_per_px = mm_per_px;
        self
    }

    /// The map frame's origin, when the map file gave it (ROS YAML).
    pub fn origin(&self) -> Option<Origin> {
        self.origin
    }

    /// Sets the map frame's origin.
    pub fn with_origin(mut self, origin: Option<Origin>) -> Self {
        self.origin = origin;
        self
    }

    /// `true` if pixel `(x, y)` is free; `false` outside the map.
    pub fn is_free(&self, x: i64, y: i64) -> bool {
        self.index(x, y).is_some_and(|i| self.free[i])
    }

    /// `true` if pixel `(x, y)` is unknown (whether or not it was freed for planning).
    pub fn is_unknown(&self, x: i64, y: i64) -> bool {
        self.index(x, y).is_some_and(|i| self.unknown.get(i).copied().unwrap_or(false))
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        Some(y as usize * self.width + x as usize)
    }

    /// The free flags, row-major (`y * width + x`).
    pub fn free(&self) -> &[bool] {
        &self.free
    }

    /// Number of free pixels.
    pub fn free_px(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    /// Number of unknown pixels.
    pub fn unknown_px(&self) -> usize {
        self.unknown.iter().filter(|&&u| u).count()
    }

    /// The map with its unknown cells free (they stay marked unknown).
    pub fn with_unknown_free(mut self) -> Self {
        for (f, &u) in self.free.iter_mut().zip(&self.unknown) {
            *f |= u;
        }
        self
    }

    /// The map as the core's bit plane words: rows padded to whole `u64` words, bit = 1 free.
    pub fn to_plane_words(&self) -> Vec<u64> {
        let stride = self.width.div_ceil(64);
        let mut words = vec![0u64; stride * self.height];
        for y in 0..self.height {
            for x in 0..self.width {
                if self.free[y * self.width + x] {
                    words[y * stride + x / 64] |= 1u64 << (x % 64);
                }
            }
        }
        words
    }
}

impl Map {
    /// The map with every 8-connected obstacle component of fewer than `min_area` pixels made
    /// free (the planner's `--min-obstacle-area` speck filter, computed independently), and the
    /// number of components removed.
    pub fn without_specks(&self, min_area: u32) -> (Map, u32) {
        let mut out = self.clone();
        if min_area == 0 {
            return (out, 0);
        }
        let (w, h) = (self.width, self.height);
        let mut seen = vec![false; w * h];
        let mut removed = 0;
        let mut stack = Vec::new();
        let mut component = Vec::new();
        for start in 0..w * h {
            if self.free[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            component.clear();
            while let Some(i) = stack.pop() {
                component.push(i);
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                for (dx, dy) in
                    [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]
                {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if !self.free[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            if component.len() < min_area as usize {
                removed += 1;
                for &i in &component {
                    out.free[i] = true;
                }
            }
        }
        (out, removed)
    }
}

/// The files a map was read from: the path given and, for a ROS YAML, its image.
pub fn input_files(path: &Path) -> Vec<PathBuf> {
    let mut files = vec![path.to_path_buf()];
    if is_yaml(path) {
        if let Ok(meta) = read_yaml_meta(path) {
            files.push(image_path(path, &meta));
        }
    }
    files
}

fn is_yaml(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    matches!(ext.as_deref(), Some("yaml" | "yml"))
}

/// Loads a map: a ROS YAML file (by extension `.yaml` / `.yml`) or an image (PNG, PGM; the
/// format is recognised from the content).
pub fn load(path: &Path) -> Result<Map, MapError> {
    if is_yaml(path) {
        load_ros_yaml(path)
    } else {
        load_image(path)
    }
}

/// Loads a PNG or PGM image: free where luma ≥ [`FREE_THRESHOLD`] and alpha ≠ 0.
pub fn load_image(path: &Path) -> Result<Map, MapError> {
    let img = decode(path)?;
    let la = img.to_luma_alpha8();
    Ok(Map::from_fn(la.width() as usize, la.height() as usize, |x, y| {
        let p = la.get_pixel(x as u32, y as u32).0;
        p[1] != 0 && p[0] >= FREE_THRESHOLD
    }))
}

/// Opens `path` for reading if it is a regular file of at most `max` bytes (checked before it
/// is opened: opening a FIFO would wait for a writer).
pub fn open_regular(path: &Path, max: u64) -> Result<std::fs::File, MapError> {
    let meta =
        std::fs::metadata(path).map_err(|source| MapError::Read { path: path.into(), source })?;
    if !meta.is_file() {
        return Err(MapError::NotAFile { path: path.into(), what: file_kind(&meta) });
    }
    if meta.len() > max {
        return Err(MapError::FileTooLarge { path: path.into(), bytes: meta.len(), max });
    }
    std::fs::File::open(path).map_err(|source| MapError::Read { path: path.into(), source })
}

/// What a non-regular file is, for messages.
pub fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a file"
    }
}

/// Decodes an image file, checking its size and then its header's dimensions before decoding.
fn decode(path: &Path) -> Result<DynamicImage, MapError> {
    let file = open_regular(path, MAX_MAP_FILE_BYTES)?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    if len == 0 {
        return Err(MapError::Decode { path: path.into(), message: "the file is empty".into() });
    }
    let decode_err = |e: image::ImageError| {
        let message = match &e {
            image::ImageError::Unsupported(_) => format!("{e} (supported: PNG, PGM/PPM/PBM)"),
            _ => e.to_string(),
        };
        MapError::Decode { path: path.into(), message }
    };
    let mut reader = ImageReader::new(BufReader::new(file))
        .with_guessed_format()
        .map_err(|source| MapError::Read { path: path.into(), source })?;
    if reader.format().is_none() {
        return Err(MapError::Decode {
            path: path.into(),
            message: "not a PNG or PGM image (unrecognised format)".into(),
        });
    }
    let mut limits = Limits::default();
    limits.max_alloc = Some(MAX_DECODED_BYTES);
    reader.limits(limits.clone());
    // The header alone: refuse a map larger than the planner supports before decoding it.
    let mut decoder = reader.into_decoder().map_err(decode_err)?;
    let (width, height) = decoder.dimensions();
    if width as usize > MAX_MAP_SIDE || height as usize > MAX_MAP_SIDE {
        return Err(MapError::TooLarge {
            path: path.into(),
            width: u64::from(width),
            height: u64::from(height),
            max: MAX_MAP_SIDE,
        });
    }
    if width == 0 || height == 0 {
        return Err(MapError::Empty {
            path: path.into(),
            width: width as usize,
            height: height as usize,
        });
    }
    limits.max_image_width = Some(MAX_MAP_SIDE as u32);
    limits.max_image_height = Some(MAX_MAP_SIDE as u32);
    limits.reserve(decoder.total_bytes()).map_err(decode_err)?;
    decoder.set_limits(limits).map_err(decode_err)?;
    DynamicImage::from_decoder(decoder).map_err(decode_err)
}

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

fn read_yaml_meta(path: &Path) -> Result<RosMapMeta, MapError> {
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

fn image_path(yaml: &Path, meta: &RosMapMeta) -> PathBuf {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_maps() {
        let m = Map::from_ascii(
            "
            ####
            #.?#
            ####",
        );
        assert_eq!((m.width(), m.height(), m.free_px(), m.unknown_px()), (4, 3, 1, 1));
        assert!(m.is_free(1, 1) && !m.is_free(0, 0) && !m.is_free(-1, 1) && !m.is_free(4, 1));
        assert!(m.is_unknown(2, 1) && !m.is_free(2, 1) && !m.is_unknown(1, 1));
        let f = m.with_unknown_free();
        assert!(f.is_free(2, 1) && f.is_unknown(2, 1));
        assert_eq!(f.free_px(), 2);
    }

    #[test]
    fn plane_words_match_core_layout() {
        let m = Map::from_fn(70, 2, |x, y| (x + y) % 3 == 0);
        let words = m.to_plane_words();
        let plane = isoc_core::grid::bitplane::BitPlane::new(70, 2, &words).unwrap();
        for y in 0..2 {
            for x in 0..70 {
                assert_eq!(plane.get(x, y), m.is_free(i64::from(x), i64::from(y)));
            }
        }
        assert_eq!(plane.count_ones() as usize, m.free_px());
    }

    #[test]
    fn yaml_parses_ros_keys() {
        let y = "# a map\nimage: \"room map.pgm\"  # the picture\nresolution: 0.05\n\
                 origin: [-10.0, -12.5, 0.5]\nnegate: 1\noccupied_thresh: 0.7\nfree_thresh: 0.2\nmode: scale\n";
        let m = parse_ros_yaml(y).unwrap();
        assert_eq!(m.image, "room map.pgm");
        assert_eq!(m.resolution_m_per_px, 0.05);
        assert_eq!(m.origin, Origin { x_m: -10.0, y_m: -12.5, yaw_rad: 0.5 });
        assert!(m.negate);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.7, 0.2));
        assert_eq!(m.mode, RosMode::Scale);
        // As map_saver writes it (flow list, integers, a trailing document end).
        let y = "image: m.pgm\nmode: trinary\nresolution: 0.050\norigin: [-1, -2, 0]\nnegate: 0\n\
                 occupied_thresh: 0.65\nfree_thresh: 0.25\n...\n";
        let m = parse_ros_yaml(y).unwrap();
        assert_eq!(m.origin, Origin { x_m: -1.0, y_m: -2.0, yaw_rad: 0.0 });
        assert!(!m.negate);
        assert!(parse_ros_yaml("image: a\nresolution: 1\nnegate: true\n").unwrap().negate);
    }

    #[test]
    fn yaml_defaults_and_errors() {
        let m = parse_ros_yaml("image: a.png\nresolution: 0.01\n").unwrap();
        assert!(!m.negate);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.65, 0.196));
        assert_eq!((m.origin, m.mode), (Origin::default(), RosMode::Trinary));
        let e = parse_ros_yaml("resolution: 0.01\n").unwrap_err().1;
        assert!(e.contains("image"), "{e}");
        assert!(parse_ros_yaml("image: a.png\n").unwrap_err().1.contains("resolution"));
        assert_eq!(parse_ros_yaml("image: a.png\nresolution: x\n").unwrap_err().0, 2);
        assert!(parse_ros_yaml("image: a.png\nresolution: -1\n")
            .unwrap_err()
            .1
            .contains("positive"));
        assert!(parse_ros_yaml("image a.png\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\nnegate: 2\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: 3\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: [1, 2]\n")
            .unwrap_err()
            .1
            .contains("origin"));
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: [\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: ]\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\nmode: fancy\n")
            .unwrap_err()
            .1
            .contains("trinary, scale or raw"));
        assert!(parse_ros_yaml("image: a\nresolution: 1\nfree_thresh: 0.9\n").is_err());
        assert!(parse_ros_yaml("image: ''\nresolution: 1\n").is_err());
    }

    #[test]
    fn images_threshold_luma_and_alpha() {
        let dir = tempfile::tempdir().unwrap();
        // RGBA: white opaque free, white transparent obstacle, mid grey 128 free, 127 obstacle,
        // pure red (luma 54) obstacle, yellow (luma 237) free.
        let px: [[u8; 4]; 6] = [
            [255, 255, 255, 255],
            [255, 255, 255, 0],
            [128, 128, 128, 255],
            [127, 127, 127, 255],
            [255, 0, 0, 255],
            [255, 255, 0, 255],
        ];
        let img = image::RgbaImage::from_fn(6, 1, |x, _| image::Rgba(px[x as usize]));
        let p = dir.path().join("c.png");
        img.save(&p).unwrap();
        let m = load(&p).unwrap();
        let free: Vec<bool> = (0..6).map(|x| m.is_free(x, 0)).collect();
        assert_eq!(free, [true, false, true, false, false, true]);
        assert_eq!((m.resolution_mm_per_px(), m.origin(), m.unknown_px()), (None, None, 0));
        // PGM (binary), found by content whatever the extension.
        let p = dir.path().join("g.map");
        std::fs::write(&p, b"P5\n3 2\n255\n\xff\x00\x80\x7f\xff\x00").unwrap();
        let m = load(&p).unwrap();
        assert_eq!((m.width(), m.height(), m.free_px()), (3, 2, 3));
        assert!(m.is_free(0, 0) && !m.is_free(1, 0) && m.is_free(2, 0) && !m.is_free(0, 1));
    }

    #[test]
    fn load_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let e = load(&p).unwrap_err().to_string();
        assert!(e.starts_with("cannot read map '") && e.contains("x.png"), "{e}");
        std::fs::write(&p, b"GIF89a....").unwrap();
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("x.png"), "{e}");
    }

    #[test]
    fn only_regular_files_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let e = load(dir.path()).unwrap_err();
        assert!(matches!(e, MapError::NotAFile { what: "a directory", .. }), "{e}");
        let e = load(Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(e, MapError::NotAFile { what: "a device", .. }), "{e}");
        let yaml = dir.path().join("m.yaml");
        std::fs::write(&yaml, "image: /dev/zero\nresolution: 0.05\n").unwrap();
        let e = load(&yaml).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("a device"), "{e}");
        // A YAML file larger than any real one is not read.
        std::fs::write(&yaml, " ".repeat(MAX_YAML_FILE_BYTES as usize + 1)).unwrap();
        assert!(matches!(load(&yaml).unwrap_err(), MapError::FileTooLarge { .. }));
    }

    #[test]
    fn an_oversized_header_is_refused_before_decoding() {
        // A PGM header of 12000 x 12000 px followed by no pixel data: refused by its header.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.pgm");
        std::fs::write(&p, b"P5\n12000 12000\n255\n").unwrap();
        let e = load(&p).unwrap_err();
        assert!(
            matches!(e, MapError::TooLarge { width: 12000, height: 12000, max: MAX_MAP_SIDE, .. }),
            "{e}"
        );
    }

    #[test]
    fn speck_filter() {
        let m = Map::from_ascii(
            "
            ..........
            .#.....##.
            ......###.
            ..........
            #.........",
        );
        let (f, n) = m.without_specks(2);
        assert_eq!(n, 2); // the single pixels; the 5-pixel blob stays
        assert_eq!(f.free_px(), m.free_px() + 2);
        assert!(f.is_free(1, 1) && f.is_free(0, 4) && !f.is_free(7, 1));
        let (f, n) = m.without_specks(6);
        assert_eq!((n, f.free_px()), (3, 50));
        assert_eq!(m.without_specks(0).0, m);
    }

    #[test]
    fn ros_classification() {
        let m = parse_ros_yaml("image: a\nresolution: 1\n").unwrap();
        assert_eq!(m.classify(255), Some(true));
        assert_eq!(m.classify(0), Some(false));
        assert_eq!(m.classify(128), None); // p = 0.498: unknown
        assert_eq!(m.classify(205), None); // map_saver's unknown grey: p = 0.196, not < 0.196
        let n = RosMapMeta { negate: true, ..m.clone() };
        assert_eq!(n.classify(0), Some(true));
        assert_eq!(n.classify(255), Some(false));
    }

    #[test]
    fn ros_modes() {
        let t = parse_ros_yaml("image: a\nresolution: 1\n").unwrap();
        // Trinary averages alpha in: transparent white is p = 0.25, unknown.
        assert_eq!(t.cell([255, 255, 255, 0], true), Cell::Unknown);
        assert_eq!(t.cell([255, 255, 255, 255], true), Cell::Free);
        assert_eq!(t.cell([255, 255, 255, 0], false), Cell::Free);
        // Scale: transparency is unknown; between the thresholds is unknown for planning.
        let s = RosMapMeta { mode: RosMode::Scale, ..t.clone() };
        assert_eq!(s.cell([255, 255, 255, 254], true), Cell::Unknown);
        assert_eq!(s.cell([255, 255, 255, 255], true), Cell::Free);
        assert_eq!(s.cell([0, 0, 0, 255], true), Cell::Occupied);
        assert_eq!(s.cell([128, 128, 128, 255], true), Cell::Unknown);
        // Raw: the value is the occupancy in percent; above 100 unknown; negate ignored.
        let r = RosMapMeta { mode: RosMode::Raw, negate: true, ..t.clone() };
        assert_eq!(r.cell([0, 0, 0, 255], false), Cell::Free);
        assert_eq!(r.cell([19, 19, 19, 255], false), Cell::Free); // 0.19 < 0.196
        assert_eq!(r.cell([20, 20, 20, 255], false), Cell::Unknown);
        assert_eq!(r.cell([66, 66, 66, 255], false), Cell::Occupied); // 0.66 > 0.65
        assert_eq!(r.cell([100, 100, 100, 255], false), Cell::Occupied);
        assert_eq!(r.cell([101, 101, 101, 255], false), Cell::Unknown);
        assert_eq!(r.cell([255, 255, 255, 255], false), Cell::Unknown);
    }
}
