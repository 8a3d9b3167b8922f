//! The fonts of the pictures, bundled (DejaVu Sans, subset: `host/assets/fonts/`), so that a
//! PNG looks the same on every machine and the SVG's text is laid out with the widths it is
//! rendered with.

use std::sync::{Arc, OnceLock};

/// DejaVu Sans (Book), subset to Latin-1 and the symbols the pictures use.
pub const REGULAR: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// DejaVu Sans Bold, subset the same way.
pub const BOLD: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-Bold.ttf");
/// The family name the SVG asks for (with generic fallbacks for other viewers).
pub const FAMILY: &str = "DejaVu Sans";

/// Advance widths of the bundled faces, em units per character, read once.
struct Metrics {
    regular: ttf_parser::Face<'static>,
    bold: ttf_parser::Face<'static>,
}

fn metrics() -> Option<&'static Metrics> {
    static M: OnceLock<Option<Metrics>> = OnceLock::new();
    M.get_or_init(|| {
        Some(Metrics {
            regular: ttf_parser::Face::parse(REGULAR, 0).ok()?,
            bold: ttf_parser::Face::parse(BOLD, 0).ok()?,
        })
    })
    .as_ref()
}

/// Width of `text` set at `size` px in the bundled face (no kerning: an upper bound within a
/// few per cent).
pub fn text_width(text: &str, size: f64, bold: bool) -> f64 {
    let Some(m) = metrics() else { return 0.6 * size * text.chars().count() as f64 };
    let face = if bold { &m.bold } else { &m.regular };
    let upem = f64::from(face.units_per_em());
    let units: f64 = text
        .chars()
        .map(|c| {
            face.glyph_index(c)
                .and_then(|g| face.glyph_hor_advance(g))
                .map_or(0.6 * upem, f64::from)
        })
        .sum();
    units / upem * size
}

/// A font database holding the bundled faces, for rendering the SVG.
pub fn database() -> Arc<resvg::usvg::fontdb::Database> {
    static DB: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(REGULAR.to_vec());
        db.load_font_data(BOLD.to_vec());
        db.set_sans_serif_family(FAMILY);
        Arc::new(db)
    })
    .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_faces_load_and_measure() {
        let db = database();
        assert_eq!(db.len(), 2);
        assert!(db.faces().all(|f| f.families.iter().any(|(n, _)| n == FAMILY)));
        // DejaVu Sans: "m" is wider than "i"; bold is wider; every character the pictures use
        // has a glyph.
        assert!(text_width("m", 10.0, false) > 2.0 * text_width("i", 10.0, false));
        assert!(text_width("plan", 10.0, true) > text_width("plan", 10.0, false));
        let m = metrics().unwrap();
        for c in "isoc · 03_001__640x640.png · 90.0° · 1.5 m² · pgjqy → µ".chars() {
            assert!(m.regular.glyph_index(c).is_some(), "no glyph for {c:?}");
        }
    }
}
