//! Loading occupancy maps: PNG / PGM images and ROS `map_server` YAML files.
//!
//! Images: white is free, black is obstacle; a pixel is free when its luma is at least
//! [`FREE_THRESHOLD`] (colour images are converted to luma) and its alpha is not zero.
//!
//! ROS YAML (`image`, `resolution`, `negate`, `occupied_thresh`, `free_thresh`, `origin`, `mode`):
//! the image path is relative to the YAML file, the resolution (metres per pixel) becomes
//! millimetres per pixel, and each pixel is classified with ROS's rule: `p = (255 - v) / 255`
//! (`p = v / 255` when `negate: 1`); occupied if `p > occupied_thresh`, free if
//! `p < free_thresh`, unknown otherwise. Unknown pixels are obstacles for planning.

use std::fmt;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageReader};

/// Luma at or above which an image pixel is free.
pub const FREE_THRESHOLD: u8 = 128;

/// An occupancy map: a grid of free / obstacle pixels in the image frame
/// (x to the right, y downwards, origin at the top-left corner).
#[derive(Clone, PartialEq)]
pub struct Map {
    width: usize,
    height: usize,
    free: Vec<bool>,
    /// Millimetres per pixel, when the map file says (ROS YAML).
    resolution_mm_per_px: Option<f64>,
}

impl fmt::Debug for Map {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Map")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("free_px", &self.free_px())
            .field("resolution_mm_per_px", &self.resolution_mm_per_px())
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
    #[error("cannot read map '{path}': line {line}: {message}")]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// 1-based line number (0: the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl Map {
    /// A map of `width` x `height` pixels whose pixel `(x, y)` is free when `free(x, y)`.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut free: impl FnMut(usize, usize) -> bool,
    ) -> Self {
        let mut v = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                v.push(free(x, y));
            }
        }
        Self { width, height, free: v, resolution_mm_per_px: None }
    }

    /// A map from ASCII art: `#` is an obstacle, anything else free; rows are lines.
    pub fn from_ascii(art: &str) -> Self {
        let rows: Vec<&[u8]> =
            art.lines().map(str::trim).filter(|l| !l.is_empty()).map(str::as_bytes).collect();
        let width = rows.first().map_or(0, |r| r.len());
        Self::from_fn(width, rows.len(), |x, y| rows[y].get(x).is_some_and(|&c| c != b'#'))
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

    /// `true` if pixel `(x, y)` is free; `false` outside the map.
    pub fn is_free(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        self.free[y as usize * self.width + x as usize]
    }

    /// The free flags, row-major (`y * width + x`).
    pub fn free(&self) -> &[bool] {
        &self.free
    }

    /// Number of free pixels.
    pub fn free_px(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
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

/// Loads a map: a ROS YAML file (by extension `.yaml` / `.yml`) or an image (PNG, PGM; the
/// format is recognised from the content).
pub fn load(path: &Path) -> Result<Map, MapError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("yaml" | "yml") => load_ros_yaml(path),
        _ => load_image(path),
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

fn decode(path: &Path) -> Result<DynamicImage, MapError> {
    let bytes =
        std::fs::read(path).map_err(|source| MapError::Read { path: path.into(), source })?;
    if bytes.is_empty() {
        return Err(MapError::Decode { path: path.into(), message: "the file is empty".into() });
    }
    let reader = ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|source| MapError::Read { path: path.into(), source })?;
    if reader.format().is_none() {
        return Err(MapError::Decode {
            path: path.into(),
            message: "not a PNG or PGM image (unrecognised format)".into(),
        });
    }
    let img = reader.decode().map_err(|e| {
        let message = match &e {
            image::ImageError::Unsupported(_) => format!("{e} (supported: PNG, PGM/PPM/PBM)"),
            _ => e.to_string(),
        };
        MapError::Decode { path: path.into(), message }
    })?;
    if img.width() == 0 || img.height() == 0 {
        return Err(MapError::Empty {
            path: path.into(),
            width: img.width() as usize,
            height: img.height() as usize,
        });
    }
    Ok(img)
}

/// The keys of a ROS `map_server` YAML file this tool reads.
#[derive(Clone, Debug, PartialEq)]
pub struct RosMapMeta {
    /// The image file, as written (relative to the YAML file unless absolute).
    pub image: String,
    /// Metres per pixel.
    pub resolution_m_per_px: f64,
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy probability above which a pixel is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a pixel is free.
    pub free_thresh: f64,
}

impl RosMapMeta {
    /// ROS's classification of an 8-bit grey value `v`: `Some(true)` free, `Some(false)`
    /// occupied, `None` unknown.
    pub fn classify(&self, v: u8) -> Option<bool> {
        let p = if self.negate { f64::from(v) / 255.0 } else { (255.0 - f64::from(v)) / 255.0 };
        if p > self.occupied_thresh {
            Some(false)
        } else if p < self.free_thresh {
            Some(true)
        } else {
            None
        }
    }
}

/// Parses the flat `key: value` lines of a ROS map YAML file (comments, quotes and the
/// `origin: [x, y, theta]` list are accepted; unknown keys are ignored).
pub fn parse_ros_yaml(text: &str) -> Result<RosMapMeta, (usize, String)> {
    let mut image = None;
    let mut resolution = None;
    let mut negate = false;
    let mut occupied_thresh = 0.65;
    let mut free_thresh = 0.196;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = strip_comment(raw).trim();
        if line.is_empty() || line == "---" || line == "..." {
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| (line_no, format!("expected 'key: value', got '{line}'")))?;
        let key = key.trim();
        let value = unquote(value.trim());
        let num = |what: &str| -> Result<f64, (usize, String)> {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| (line_no, format!("{what} must be a number, got '{value}'")))
        };
        match key {
            "image" => {
                if value.is_empty() {
                    return Err((line_no, "image is empty".into()));
                }
                image = Some(value.to_string());
            }
            "resolution" => {
                let r = num("resolution")?;
                if r <= 0.0 {
                    return Err((line_no, format!("resolution must be > 0, got {r}")));
                }
                resolution = Some(r);
            }
            "negate" => {
                negate = match value {
                    "0" | "false" | "False" | "no" => false,
                    "1" | "true" | "True" | "yes" => true,
                    _ => return Err((line_no, format!("negate must be 0 or 1, got '{value}'"))),
                }
            }
            "occupied_thresh" => occupied_thresh = num("occupied_thresh")?,
            "free_thresh" => free_thresh = num("free_thresh")?,
            "origin" => {
                let ok = value
                    .strip_prefix('[')
                    .and_then(|v| v.strip_suffix(']'))
                    .is_some_and(|v| v.split(',').all(|x| x.trim().parse::<f64>().is_ok()));
                if !ok {
                    return Err((line_no, format!("origin must be [x, y, theta], got '{value}'")));
                }
            }
            _ => {} // mode, and anything else: not needed for planning.
        }
    }
    let image = image.ok_or((0, "missing key 'image'".to_string()))?;
    let resolution_m_per_px = resolution.ok_or((0, "missing key 'resolution'".to_string()))?;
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
    Ok(RosMapMeta { image, resolution_m_per_px, negate, occupied_thresh, free_thresh })
}

fn strip_comment(line: &str) -> &str {
    // A '#' starts a comment unless inside quotes.
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') => return &line[..i],
            _ => {}
        }
    }
    line
}

fn unquote(v: &str) -> &str {
    for q in ['"', '\''] {
        if v.len() >= 2 && v.starts_with(q) && v.ends_with(q) {
            return &v[1..v.len() - 1];
        }
    }
    v
}

/// Loads a ROS `map_server` YAML map (unknown cells become obstacles).
pub fn load_ros_yaml(path: &Path) -> Result<Map, MapError> {
    let text =
        std::fs::read(path).map_err(|source| MapError::Read { path: path.into(), source })?;
    let text = String::from_utf8(text).map_err(|_| MapError::Yaml {
        path: path.into(),
        line: 0,
        message: "not UTF-8 text".into(),
    })?;
    let meta = parse_ros_yaml(&text).map_err(|(line, message)| MapError::Yaml {
        path: path.into(),
        line,
        message,
    })?;
    let image_path = path.parent().unwrap_or(Path::new("")).join(&meta.image);
    let img = decode(&image_path)?;
    // ROS averages the colour channels; alpha 0 stays an obstacle.
    let rgba = img.to_rgba8();
    let map = Map::from_fn(rgba.width() as usize, rgba.height() as usize, |x, y| {
        let [r, g, b, a] = rgba.get_pixel(x as u32, y as u32).0;
        let v = ((u16::from(r) + u16::from(g) + u16::from(b)) / 3) as u8;
        a != 0 && meta.classify(v) == Some(true)
    });
    Ok(map.with_resolution_mm_per_px(Some(meta.resolution_m_per_px * 1000.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_maps() {
        let m = Map::from_ascii(
            "
            ####
            #..#
            ####",
        );
        assert_eq!((m.width(), m.height(), m.free_px()), (4, 3, 2));
        assert!(m.is_free(1, 1) && !m.is_free(0, 0) && !m.is_free(-1, 1) && !m.is_free(4, 1));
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
                 origin: [-10.0, -10.0, 0.0]\nnegate: 1\noccupied_thresh: 0.7\nfree_thresh: 0.2\nmode: trinary\n";
        let m = parse_ros_yaml(y).unwrap();
        assert_eq!(m.image, "room map.pgm");
        assert_eq!(m.resolution_m_per_px, 0.05);
        assert!(m.negate);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.7, 0.2));
    }

    #[test]
    fn yaml_defaults_and_errors() {
        let m = parse_ros_yaml("image: a.png\nresolution: 0.01\n").unwrap();
        assert!(!m.negate);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.65, 0.196));
        assert_eq!(parse_ros_yaml("resolution: 0.01\n").unwrap_err().1, "missing key 'image'");
        assert!(parse_ros_yaml("image: a.png\n").unwrap_err().1.contains("resolution"));
        assert_eq!(parse_ros_yaml("image: a.png\nresolution: x\n").unwrap_err().0, 2);
        assert_eq!(parse_ros_yaml("image: a.png\nresolution: -1\n").unwrap_err().0, 2);
        assert_eq!(parse_ros_yaml("image a.png\n").unwrap_err().0, 1);
        assert!(parse_ros_yaml("image: a\nresolution: 1\nnegate: 2\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: 3\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: [\n").is_err());
        assert!(parse_ros_yaml("image: a\nresolution: 1\norigin: ]\n").is_err());
        assert!(parse_ros_yaml("image: '\nresolution: 1\n").is_ok());
        assert!(parse_ros_yaml("image: \"\nresolution: 1\n").is_ok());
        assert!(parse_ros_yaml("image: a\nresolution: 1\nfree_thresh: 0.9\n").is_err());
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
        assert_eq!(m.resolution_mm_per_px(), None);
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
        let n = RosMapMeta { negate: true, ..m };
        assert_eq!(n.classify(0), Some(true));
        assert_eq!(n.classify(255), Some(false));
    }
}
