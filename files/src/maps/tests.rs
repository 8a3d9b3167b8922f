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
    assert!(parse_ros_yaml("image: a.png\nresolution: -1\n").unwrap_err().1.contains("positive"));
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
