//! The PNG picture of a plan: its SVG ([`crate::pictures::svg`]) rendered by resvg, text set in the
//! bundled font ([`crate::pictures::fonts`]), so the two pictures are one.

use std::path::Path;

use resvg::tiny_skia;
use resvg::usvg;

/// Why a picture could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// resvg could not read the SVG (a bug in [`crate::pictures::svg`]).
    #[error("cannot render the picture: {0}")]
    Svg(String),
    /// The picture has no pixels or is too large to allocate.
    #[error("cannot render a {0} x {1} px picture")]
    Size(u32, u32),
    /// Encoding or writing failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Renders `svg` at its own size into PNG bytes.
pub fn render(svg: &str) -> Result<Vec<u8>, RenderError> {
    let opt = usvg::Options {
        fontdb: crate::pictures::fonts::database(),
        font_family: crate::pictures::fonts::FAMILY.to_string(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| RenderError::Svg(e.to_string()))?;
    let size = tree.size().to_int_size();
    let (w, h) = (size.width(), size.height());
    let mut pixmap = tiny_skia::Pixmap::new(w, h).ok_or(RenderError::Size(w, h))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::identity(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| RenderError::Io(std::io::Error::other(e.to_string())))
}

/// Renders `svg` and writes it to `path` ([`crate::outputs::safe_write`]: an older file survives a
/// failure).
pub fn save(svg: &str, path: &Path) -> Result<(), RenderError> {
    let bytes = render(svg)?;
    crate::outputs::safe_write::write("--png", path, &bytes).map_err(std::io::Error::other)?;
    Ok(())
}
