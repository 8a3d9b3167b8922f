use super::*;
use crate::checker::check_with_masks;
use crate::maps::{Cell, Map};
use crate::pictures::scene::{Scale, Track};

/// A 200 x 120 room with a block of obstacle and a patch of unknown cells, swept by 24
/// vertical lanes 8 px apart joined by short auxiliary legs, and a long auxiliary leg back.
fn demo() -> (Map, Vec<(f64, f64)>, Vec<Leg>) {
    let map = Map::from_cells(200, 120, |x, y| {
        if !(2..198).contains(&x)
            || !(2..118).contains(&y)
            || ((150..170).contains(&x) && (20..40).contains(&y))
        {
            Cell::Occupied
        } else if (150..170).contains(&x) && (80..100).contains(&y) {
            Cell::Unknown
        } else {
            Cell::Free
        }
    });
    let mut path = vec![(7.0, 7.0)];
    let mut legs = Vec::new();
    for k in 0..16 {
        let x = 7.0 + 8.0 * f64::from(k);
        let (a, b) = if k % 2 == 0 { (7.0, 112.0) } else { (112.0, 7.0) };
        if k > 0 {
            path.push((x, a));
            legs.push(Leg::Aux);
        }
        path.push((x, b));
        legs.push(Leg::Main);
    }
    path.push((7.0, 7.0));
    legs.push(Leg::Aux);
    (map, path, legs)
}

fn attr(svg: &str, tag: &str, name: &str) -> f64 {
    let at = svg.find(tag).unwrap();
    let rest = &svg[at..];
    let key = format!(" {name}=\"");
    let i = rest.find(&key).unwrap() + key.len();
    rest[i..].split('"').next().unwrap().parse().unwrap()
}

fn render_demo(scale: Scale) -> (String, Map, Vec<(f64, f64)>, Vec<Leg>) {
    let (map, path, legs) = demo();
    let (_, masks) = check_with_masks(&map, 8.0, 0.0, &path);
    let header = vec!["isoc · demo <&>".to_string(), "pgjqy descenders".to_string()];
    let tracks = [Track { path: &path, legs: &legs }];
    let scene = Scene {
        map: &map,
        masks: &masks,
        robot_width_px: 8.0,
        tracks: &tracks,
        header: &header,
        scale,
    };
    (render(&scene), map, path, legs)
}

#[test]
fn the_numbers_count_runs_of_main_legs_as_the_summary_does() {
    let (map, _, _) = demo();
    // Two main legs in a row are one main leg of the summary's count, then an auxiliary
    // link, then two separate main legs.
    let path = [(10.0, 10.0), (50.0, 10.0), (90.0, 10.0), (90.0, 30.0), (10.0, 30.0)];
    let path = [&path[..], &[(10.0, 50.0), (90.0, 50.0)]].concat();
    let legs = [Leg::Main, Leg::Main, Leg::Aux, Leg::Main, Leg::Aux, Leg::Main];
    let (_, masks) = check_with_masks(&map, 8.0, 0.0, &path);
    let tracks = [Track { path: &path, legs: &legs }];
    let header = vec!["t".to_string()];
    let scene = Scene {
        map: &map,
        masks: &masks,
        robot_width_px: 8.0,
        tracks: &tracks,
        header: &header,
        scale: Scale { mm_per_px: 10.0, known: true },
    };
    let numbers: Vec<Option<usize>> = scene.ordered_legs().iter().map(|l| l.lane).collect();
    assert_eq!(numbers, [Some(1), None, None, Some(2), None, Some(3)]);
    assert_eq!(crate::planfile::main_leg_runs(&legs), 3);
}

#[test]
fn svg_has_every_layer_and_a_legend_entry_for_each() {
    let (s, map, path, legs) = render_demo(Scale { mm_per_px: 10.0, known: true });
    assert!(s.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(s.trim_end().ends_with("</svg>"));
    assert!(s.contains("href=\"data:image/png;base64,iVBORw0KGgo"));
    assert!(s.contains("isoc · demo &lt;&amp;&gt;"), "text is escaped");
    for label in [
        "main leg",
        "auxiliary leg",
        "start",
        "main leg number",
        "end",
        "covered",
        "missed (coverable)",
        "unreachable",
        "unknown",
        "obstacle",
    ] {
        assert!(s.contains(&format!(">{label}</text>")), "legend lacks {label}");
    }
    // Scale bar: a fifth of 200 px at 10 mm/px is 400 mm, drawn as 200 mm.
    assert!(s.contains(">200 mm</text>"), "no scale bar");
    // The order of travel: first and last legs at the two ends of the ramp, a colour bar.
    let (_, masks) = check_with_masks(&map, 8.0, 0.0, &path);
    let tracks = [Track { path: &path, legs: &legs }];
    let header = Vec::new();
    let scene = Scene {
        map: &map,
        masks: &masks,
        robot_width_px: 8.0,
        tracks: &tracks,
        header: &header,
        scale: Scale { mm_per_px: 10.0, known: true },
    };
    let ordered = scene.ordered_legs();
    assert!(ordered.windows(2).all(|w| w[0].t < w[1].t));
    for l in [ordered.first().unwrap(), ordered.last().unwrap()] {
        assert!(s.contains(&format!("stroke=\"{}\"", hex(order_colour(l.t)))));
    }
    assert!(s.contains("<linearGradient id=\"order\"") && s.contains("order of travel"));
    // Arrows on auxiliary legs too: one per leg long enough, main or auxiliary.
    let arrows = ordered.iter().filter(|l| scene.has_arrow(l)).count();
    let aux_arrows = ordered.iter().filter(|l| l.kind == Leg::Aux && scene.has_arrow(l)).count();
    assert!(aux_arrows >= 1, "the long way back carries an arrow");
    // (the two legend swatches carry one each)
    assert_eq!(s.matches("Z\" fill=").count(), arrows + 2);
    // The start numbered 1, lane 10 numbered, lane 16 (not a tenth) not.
    assert!(s.contains(">1</text>") && s.contains(">10</text>") && !s.contains(">16</text>"));
    assert!(s.contains("stroke-dasharray"));
}

#[test]
fn an_assumed_scale_is_drawn_and_said() {
    let (s, ..) = render_demo(Scale { mm_per_px: 7.65, known: false });
    // A fifth of 200 px at 7.65 mm/px is 306 mm, drawn as 200 mm.
    assert!(s.contains(">200 mm (assumed 7.65 mm/px)</text>"), "{}", &s[s.len() - 600..]);
    assert!(s.contains("m driven at the assumed scale)"));
    assert!(!s.contains("scale unknown"));
}

#[test]
fn the_png_is_the_svg_rendered_with_text() {
    let (s, map, ..) = render_demo(Scale { mm_per_px: 10.0, known: true });
    let png = crate::pictures::png::render(&s).unwrap();
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    let (w, h) = (attr(&s, "<svg", "width"), attr(&s, "<svg", "height"));
    assert_eq!((f64::from(img.width()), f64::from(img.height())), (w.round(), h.round()));
    // The map's cells where the SVG places them: the obstacle block, the unknown patch.
    let (x0, y0, mw) =
        (attr(&s, "<image", "x"), attr(&s, "<image", "y"), attr(&s, "<image", "width"));
    let k = mw / map.width() as f64;
    let at = |x: f64, y: f64| img.get_pixel((x0 + x * k) as u32, (y0 + y * k) as u32).0;
    assert_eq!(at(160.5, 30.5), OBSTACLE);
    assert_eq!(at(160.5, 90.5), UNKNOWN);
    assert_ne!(OBSTACLE, UNKNOWN);
    // The title is set in the font: dark pixels in its row, none in the blank margin.
    let dark = |y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 100)
            .count()
    };
    assert!(dark(12, 28) > 100, "no title text rendered");
    assert_eq!(dark(0, 4), 0);
}
