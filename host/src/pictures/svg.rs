//! The picture of a plan, as SVG (the PNG is this SVG rendered: [`crate::pictures::png`]).
//!
//! From top to bottom: a header with the figures and a legend; the map, each cell by what the
//! plan does with it (covered, coverable but missed, unreachable striped, unknown, obstacle),
//! the path drawn over it coloured by the order of travel (first leg to last along a colour
//! ramp), main lanes solid and auxiliary legs dashed, both with direction arrows, the start
//! numbered 1 (a plan of every region numbers each mission's start) and every tenth lane
//! numbered; a footer with the colour bar of the order and a scale bar (metres or millimetres
//! where the map's scale is known, pixels otherwise).
//!
//! Coordinates are screen pixels: map pixel `(x, y)` (image frame) is drawn at
//! `(left + x s, top + y s)`, `s` the display scale. Text is laid out with the bundled font's
//! own advance widths ([`crate::pictures::fonts`]).

use std::fmt::Write as _;

use base64::Engine as _;
use image::{ImageEncoder, Rgb as Px, RgbImage};

use crate::pictures::fonts::{self, text_width};
use crate::pictures::scene::{
    hex, nice_length, order_colour, CellClass, OrderedLeg, Scene, COVERED, MARK, MISSED, OBSTACLE,
    ORDER_RAMP, TEXT, UNKNOWN, UNREACHABLE, UNREACHABLE_STRIPE,
};
use crate::planfile::Leg;

/// Displayed size of the map's larger side, screen pixels (small maps are scaled up).
const DISPLAY_SIDE: f64 = 900.0;
/// Narrowest picture, screen pixels (room for the header and legend beside a narrow map).
const MIN_WIDTH: f64 = 620.0;
/// Outer margin, screen pixels.
const MARGIN: f64 = 12.0;
/// Title size, screen pixels.
const TITLE_SIZE: f64 = 15.0;
/// Text size, screen pixels.
const TEXT_SIZE: f64 = 12.5;
/// Line height over text size.
const LINE: f64 = 1.5;
/// Every this many lanes one is numbered.
pub const LANE_NUMBER_EVERY: usize = 10;
/// Header background.
const PANEL: &str = "#f8f9fa";
/// Width of a legend swatch, screen pixels.
const SWATCH: f64 = 24.0;

fn num(v: f64) -> String {
    // Two decimals, trailing zeros trimmed.
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The map alone, one picture pixel per map pixel, each cell in its class's colour.
pub fn map_picture(scene: &Scene) -> RgbImage {
    let (w, h) = (scene.map.width(), scene.map.height());
    RgbImage::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (x as usize, y as usize);
        Px(scene.class(x, y).colour(x, y))
    })
}

/// PNG bytes of `img`.
pub fn encode_png(img: &RgbImage) -> Vec<u8> {
    let mut out = Vec::new();
    // Encoding an in-memory RGB8 image into a Vec cannot fail.
    let _ = image::codecs::png::PngEncoder::new(&mut out).write_image(
        img.as_raw(),
        img.width(),
        img.height(),
        image::ExtendedColorType::Rgb8,
    );
    out
}

/// Where the map sits in the picture.
#[derive(Clone, Copy, Debug)]
struct View {
    left: f64,
    top: f64,
    s: f64,
}

impl View {
    fn at(&self, p: (f64, f64)) -> (f64, f64) {
        (self.left + p.0 * self.s, self.top + p.1 * self.s)
    }
}

/// A legend entry's symbol.
#[derive(Clone, Copy, Debug)]
enum Swatch {
    Lane,
    Aux,
    Start,
    End,
    LaneNumber,
    Cell(CellClass),
}

fn text(out: &mut String, x: f64, y: f64, size: f64, bold: bool, anchor: &str, s: &str) {
    let weight = if bold { r#" font-weight="bold""# } else { "" };
    let anchor =
        if anchor == "start" { String::new() } else { format!(r#" text-anchor="{anchor}""#) };
    let _ = writeln!(
        out,
        r#"<text x="{}" y="{}" font-size="{}" fill="{}"{weight}{anchor}>{}</text>"#,
        num(x),
        num(y),
        num(size),
        hex(TEXT),
        escape(s)
    );
}

/// A numbered badge centred at `c`: a rounded box around `label`, white with a coloured ring.
fn badge(out: &mut String, c: (f64, f64), label: &str, size: f64, ring: &str, ring_w: f64) {
    badge_in(out, c, label, size, ("#ffffff", ring, &hex(MARK)), ring_w);
}

/// The start's badge: dark, white number.
fn start_badge(out: &mut String, c: (f64, f64), label: &str, size: f64) {
    badge_in(out, c, label, size, (&hex(MARK), "#ffffff", "#ffffff"), size * 0.18);
}

fn badge_in(
    out: &mut String,
    c: (f64, f64),
    label: &str,
    size: f64,
    (fill, ring, ink): (&str, &str, &str),
    ring_w: f64,
) {
    let w = (text_width(label, size, true) + size * 0.7).max(size * 1.5);
    let h = size * 1.5;
    let _ = writeln!(
        out,
        r##"<rect x="{}" y="{}" width="{}" height="{}" rx="{}" fill="{fill}" stroke="{ring}" stroke-width="{}"/>"##,
        num(c.0 - w / 2.0),
        num(c.1 - h / 2.0),
        num(w),
        num(h),
        num(h / 2.0),
        num(ring_w)
    );
    let _ = writeln!(
        out,
        r#"<text x="{}" y="{}" font-size="{}" font-weight="bold" text-anchor="middle" fill="{ink}">{label}</text>"#,
        num(c.0),
        num(c.1 + size * 0.36),
        num(size)
    );
}

fn swatch(out: &mut String, kind: Swatch, x: f64, mid: f64, main_w: f64) {
    let colour = hex(order_colour(0.5));
    match kind {
        Swatch::Lane | Swatch::Aux => {
            let (w, dash) = if matches!(kind, Swatch::Lane) {
                (main_w, String::new())
            } else {
                (main_w * 0.75, r#" stroke-dasharray="5 3.5""#.to_string())
            };
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{colour}" stroke-width="{}"{dash}/>"#,
                num(x),
                num(mid),
                num(x + SWATCH - 6.0),
                num(mid),
                num(w)
            );
            arrow(out, (x + SWATCH - 9.0, mid), (1.0, 0.0), main_w, &colour);
        }
        Swatch::Start => start_badge(out, (x + SWATCH / 2.0, mid), "1", 10.0),
        Swatch::LaneNumber => badge(out, (x + SWATCH / 2.0, mid), "10", 8.5, "#6c757d", 0.8),
        Swatch::End => end_mark(out, (x + SWATCH / 2.0, mid)),
        Swatch::Cell(c) => {
            let (fill, stripes) = match c {
                CellClass::Unreachable => (UNREACHABLE, true),
                other => (other.colour(1, 0), false),
            };
            let (sx, sy, sw, sh) = (x, mid - 6.0, SWATCH, 12.0);
            let _ = writeln!(
                out,
                r##"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" stroke="#adb5bd" stroke-width="0.6"/>"##,
                num(sx),
                num(sy),
                num(sw),
                num(sh),
                hex(fill)
            );
            if stripes {
                for k in 0..5 {
                    let x0 = sx + f64::from(k) * 6.0;
                    let _ = writeln!(
                        out,
                        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="2.2"/>"#,
                        num(x0),
                        num(sy + sh),
                        num((x0 + sh).min(sx + sw)),
                        num(sy + sh - ((x0 + sh).min(sx + sw) - x0)),
                        hex(UNREACHABLE_STRIPE)
                    );
                }
            }
        }
    }
}

fn end_mark(out: &mut String, c: (f64, f64)) {
    let r = 6.0;
    let _ = writeln!(
        out,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" stroke="#ffffff" stroke-width="1.5"/>"##,
        num(c.0 - r),
        num(c.1 - r),
        num(2.0 * r),
        num(2.0 * r),
        hex(MARK)
    );
}

/// A filled arrowhead at `tip` pointing along the unit vector `u`.
fn arrow(out: &mut String, tip: (f64, f64), u: (f64, f64), stroke: f64, colour: &str) {
    let size = (stroke * 2.4).max(5.0);
    let (nx, ny) = (-u.1, u.0);
    let back = (tip.0 - u.0 * size * 1.6, tip.1 - u.1 * size * 1.6);
    let _ = writeln!(
        out,
        r##"<path d="M{},{}L{},{}L{},{}Z" fill="{colour}" stroke="#ffffff" stroke-width="0.6"/>"##,
        num(tip.0),
        num(tip.1),
        num(back.0 + nx * size * 0.85),
        num(back.1 + ny * size * 0.85),
        num(back.0 - nx * size * 0.85),
        num(back.1 - ny * size * 0.85)
    );
}

/// The legend entries: symbol and label.
fn legend(scene: &Scene) -> Vec<(Swatch, &'static str)> {
    let mut v = vec![
        (Swatch::Lane, "main leg"),
        (Swatch::Aux, "auxiliary leg"),
        (Swatch::Start, "start"),
        (Swatch::LaneNumber, "main leg number"),
        (Swatch::End, "end"),
        (Swatch::Cell(CellClass::Covered), "covered"),
        (Swatch::Cell(CellClass::Missed), "missed (coverable)"),
        (Swatch::Cell(CellClass::Unreachable), "unreachable"),
    ];
    let w = scene.map.width();
    let unknown_shown = scene.map.unknown_px() > 0
        && (0..scene.map.free().len())
            .any(|i| !scene.map.free()[i] && scene.map.is_unknown((i % w) as i64, (i / w) as i64));
    if unknown_shown {
        v.push((Swatch::Cell(CellClass::Unknown), "unknown"));
    }
    v.push((Swatch::Cell(CellClass::Obstacle), "obstacle"));
    v
}

/// Lays out legend entries in rows no wider than `avail`: `(x offset, row)` of each.
fn legend_layout(items: &[(Swatch, &str)], avail: f64) -> (Vec<(f64, usize)>, usize) {
    let mut pos = Vec::with_capacity(items.len());
    let (mut x, mut row) = (0.0, 0);
    for (_, label) in items {
        let w = SWATCH + 5.0 + text_width(label, TEXT_SIZE, false);
        if x > 0.0 && x + w > avail {
            x = 0.0;
            row += 1;
        }
        pos.push((x, row));
        x += w + 16.0;
    }
    (pos, row + 1)
}

/// The scale bar: its length in map pixels and its label.
fn scale_bar(scene: &Scene, target_px: f64) -> (f64, String) {
    let sc = scene.scale;
    if sc.mm_per_px > 0.0 {
        let mm = nice_length(target_px * sc.mm_per_px);
        let label = if mm >= 1000.0 { format!("{} m", mm / 1000.0) } else { format!("{mm} mm") };
        // A default scale is drawn like a known one, and says it is assumed.
        let label = match sc.known {
            true => label,
            false => format!("{label} (assumed {} mm/px)", sc.mm_per_px),
        };
        (mm / sc.mm_per_px, label)
    } else {
        let px = nice_length(target_px);
        (px, format!("{px} px (scale unknown)"))
    }
}

/// Renders `scene` as an SVG document.
pub fn render(scene: &Scene) -> String {
    let (mw, mh) = (scene.map.width() as f64, scene.map.height() as f64);
    let s = (DISPLAY_SIDE / mw.max(mh)).max(1.0);
    let (map_w, map_h) = (mw * s, mh * s);
    let width = (map_w + 2.0 * MARGIN).max(MIN_WIDTH);
    let avail = width - 2.0 * MARGIN;

    // Header: the lines (shrunk to fit), then the legend rows.
    let mut head = String::new();
    let mut y = MARGIN;
    for (i, line) in scene.header.iter().enumerate() {
        let (base, bold) = if i == 0 { (TITLE_SIZE, true) } else { (TEXT_SIZE, false) };
        let w = text_width(line, base, bold);
        let size = if w > avail { base * avail / w } else { base };
        y += base * LINE;
        text(&mut head, MARGIN, y - base * 0.4, size, bold, "start", line);
    }
    let items = legend(scene);
    let (pos, rows) = legend_layout(&items, avail);
    let main_w = (scene.robot_width_px * s * 0.12).clamp(1.6, 4.0);
    let legend_top = y + 4.0;
    for ((kind, label), (dx, row)) in items.iter().zip(&pos) {
        let mid = legend_top + (*row as f64 + 0.5) * TEXT_SIZE * 1.8;
        swatch(&mut head, *kind, MARGIN + dx, mid, main_w);
        text(
            &mut head,
            MARGIN + dx + SWATCH + 5.0,
            mid + TEXT_SIZE * 0.36,
            TEXT_SIZE,
            false,
            "start",
            label,
        );
    }
    let header_h = legend_top + rows as f64 * TEXT_SIZE * 1.8 + 6.0;

    let view = View { left: (width - map_w) / 2.0, top: header_h, s };
    let footer_top = header_h + map_h;
    let footer_h = 2.0 * TEXT_SIZE * 1.8 + 8.0;
    let height = footer_top + footer_h;

    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="{}, Helvetica, Arial, sans-serif">"#,
        num(width),
        num(height),
        num(width),
        num(height),
        fonts::FAMILY
    );
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{}" height="{}" fill="{PANEL}"/>"#,
        num(width),
        num(height)
    );
    out.push_str(&head);

    // The map.
    let png = encode_png(&map_picture(scene));
    let b64 = base64::engine::general_purpose::STANDARD.encode(png);
    let _ = writeln!(
        out,
        r#"<image x="{}" y="{}" width="{}" height="{}" preserveAspectRatio="none" image-rendering="optimizeSpeed" href="data:image/png;base64,{b64}"/>"#,
        num(view.left),
        num(view.top),
        num(map_w),
        num(map_h)
    );

    draw_path(&mut out, scene, &view, main_w);
    draw_footer(&mut out, scene, &view, footer_top);
    out.push_str("</svg>\n");
    out
}

fn draw_path(out: &mut String, scene: &Scene, view: &View, main_w: f64) {
    let legs = scene.ordered_legs();
    // A white halo under the whole path keeps it readable over every cell colour.
    for t in scene.tracks {
        if t.path.len() < 2 {
            continue;
        }
        let pts: Vec<String> = t
            .path
            .iter()
            .map(|&p| {
                let (x, y) = view.at(p);
                format!("{},{}", num(x), num(y))
            })
            .collect();
        let _ = writeln!(
            out,
            r##"<polyline points="{}" fill="none" stroke="#ffffff" stroke-opacity="0.8" stroke-width="{}" stroke-linecap="round" stroke-linejoin="round"/>"##,
            pts.join(" "),
            num(main_w + 2.4)
        );
    }
    // Auxiliary legs under the lanes, each leg in the colour of its place in the order.
    for kind in [Leg::Aux, Leg::Main] {
        for l in legs.iter().filter(|l| l.kind == kind) {
            let (a, b) = (view.at(l.a), view.at(l.b));
            let (w, dash) = match kind {
                Leg::Main => (main_w, String::new()),
                Leg::Aux => (main_w * 0.75, r#" stroke-dasharray="5 3.5""#.to_string()),
            };
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-linecap="round"{dash}/>"#,
                num(a.0),
                num(a.1),
                num(b.0),
                num(b.1),
                hex(order_colour(l.t)),
                num(w)
            );
        }
    }
    // Direction of travel: an arrow at the middle of every leg long enough to carry one.
    for l in legs.iter().filter(|l| scene.has_arrow(l)) {
        draw_arrow(out, l, view, main_w);
    }
    // Every tenth main leg numbered where it begins (the summary counts them as "main legs").
    for l in &legs {
        if let Some(n) = l.lane.filter(|n| n.is_multiple_of(LANE_NUMBER_EVERY)) {
            badge(out, view.at(l.a), &n.to_string(), 8.5, &hex(order_colour(l.t)), 1.2);
        }
    }
    // The end of each track, then its start numbered (1, or the mission's number).
    for t in scene.tracks {
        if let Some(&e) = t.path.last() {
            end_mark(out, view.at(e));
        }
    }
    for (k, t) in scene.tracks.iter().enumerate() {
        if let Some(&p) = t.path.first() {
            start_badge(out, view.at(p), &(k + 1).to_string(), 12.0);
        }
    }
}

fn draw_arrow(out: &mut String, l: &OrderedLeg, view: &View, main_w: f64) {
    let (a, b) = (view.at(l.a), view.at(l.b));
    let len = (b.0 - a.0).hypot(b.1 - a.1);
    if len <= 0.0 {
        return;
    }
    let u = ((b.0 - a.0) / len, (b.1 - a.1) / len);
    let stroke = if l.kind == Leg::Main { main_w } else { main_w * 0.75 };
    let size = (stroke * 2.4).max(5.0);
    let tip = ((a.0 + b.0) / 2.0 + u.0 * size * 0.8, (a.1 + b.1) / 2.0 + u.1 * size * 0.8);
    arrow(out, tip, u, stroke, &hex(order_colour(l.t)));
}

fn draw_footer(out: &mut String, scene: &Scene, view: &View, top: f64) {
    let row = TEXT_SIZE * 1.8;
    // The colour bar of the order of travel.
    let y = top + 8.0 + row / 2.0;
    let mut x = MARGIN;
    let label = "order of travel: first leg";
    text(out, x, y + TEXT_SIZE * 0.36, TEXT_SIZE, false, "start", label);
    x += text_width(label, TEXT_SIZE, false) + 6.0;
    let bar_w = 180.0;
    let _ = writeln!(out, r#"<defs><linearGradient id="order" x1="0" y1="0" x2="1" y2="0">"#);
    for (i, c) in ORDER_RAMP.iter().enumerate() {
        let _ = writeln!(
            out,
            r#"<stop offset="{}" stop-color="{}"/>"#,
            num(i as f64 / (ORDER_RAMP.len() - 1) as f64),
            hex(*c)
        );
    }
    let _ = writeln!(out, "</linearGradient></defs>");
    let _ = writeln!(
        out,
        r##"<rect x="{}" y="{}" width="{}" height="10" fill="url(#order)" stroke="#adb5bd" stroke-width="0.6"/>"##,
        num(x),
        num(y - 5.0),
        num(bar_w)
    );
    x += bar_w + 6.0;
    let length_px = scene.length_px();
    let sc = scene.scale;
    let total = match sc.known {
        true => format!("last leg ({:.1} m driven)", length_px * sc.mm_per_px / 1000.0),
        false => format!(
            "last leg ({:.1} m driven at the assumed scale)",
            length_px * sc.mm_per_px / 1000.0
        ),
    };
    text(out, x, y + TEXT_SIZE * 0.36, TEXT_SIZE, false, "start", &total);

    // The scale bar, on the second row.
    let y = y + row;
    let (len_px, label) = scale_bar(scene, scene.map.width() as f64 / 5.0);
    let bar = len_px * view.s;
    let x0 = MARGIN;
    let _ = writeln!(
        out,
        r#"<path d="M{},{}v8h{}v-8" fill="none" stroke="{}" stroke-width="1.6"/>"#,
        num(x0),
        num(y - 4.0),
        num(bar),
        hex(MARK)
    );
    let _ = writeln!(
        out,
        r#"<rect x="{}" y="{}" width="{}" height="4" fill="{}"/>"#,
        num(x0),
        num(y),
        num(bar / 2.0),
        hex(MARK)
    );
    text(out, x0 + bar + 6.0, y + TEXT_SIZE * 0.36, TEXT_SIZE, false, "start", &label);
}

/// The colours of the legend, for tests and the README: `(label, colour)`.
pub fn legend_colours() -> [(&'static str, [u8; 3]); 5] {
    [
        ("covered", COVERED),
        ("missed (coverable)", MISSED),
        ("unreachable", UNREACHABLE),
        ("unknown", UNKNOWN),
        ("obstacle", OBSTACLE),
    ]
}

#[cfg(test)]
mod tests;
