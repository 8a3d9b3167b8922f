//! Loading occupancy maps: PNG / PGM images and ROS `map_server` YAML files.
//!
//! Images: white is free, black is obstacle; a pixel is free when its luma is at least
//! [`FREE_THRESHOLD`] (colour images are converted to luma) and its alpha is not zero. An image
//! has no unknown cells.
//!
//! ROS YAML (`image`, `resolution`, `origin`, `negate`, `occupied_thresh`, `free_thresh`, `mode`),
//! read as `nav2_map_server` (ROS 2) reads it: the image path is relative to the YAML file, the
//! resolution (metres per pixel) becomes millimetres per pixel, the origin is the map-frame pose
//! of the image's bottom-left corner (see [`crate::maps::map_frame`]), and each pixel becomes a
//! [`Cell`]:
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

use crate::maps::map_frame::Origin;

pub mod content_hash;
pub mod map_frame;
mod ros_yaml;

use ros_yaml::{image_path, read_yaml_meta};
pub use ros_yaml::{
    load_ros_yaml, parse_ros_yaml, RosMapMeta, RosMode, DEFAULT_FREE_THRESH,
    DEFAULT_OCCUPIED_THRESH,
};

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

#[cfg(test)]
mod tests;
