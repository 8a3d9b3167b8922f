//! The parsers at the edge (lengths, points, ROS YAML, plan JSON, map images) never panic on
//! arbitrary input, and round-trip what they print.

use std::path::Path;

use isoc_host::maps::{self, parse_ros_yaml};
use isoc_host::planfile::PlanFile;
use isoc_host::units::{parse_point, Length};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn lengths_never_panic(s in ".{0,12}") {
        if let Ok(l) = s.parse::<Length>() {
            let v = match l { Length::Px(v) | Length::Mm(v) => v };
            prop_assert!(v.is_finite() && v > 0.0);
        }
    }

    #[test]
    fn lengths_round_trip(v in 0.001f64..1e6, mm in any::<bool>()) {
        let l = if mm { Length::Mm(v) } else { Length::Px(v) };
        prop_assert_eq!(l.to_string().parse::<Length>(), Ok(l));
    }

    #[test]
    fn points_never_panic(s in "[-0-9., a-z]{0,16}") {
        if let Ok((x, y)) = parse_point(&s) {
            prop_assert!(x.is_finite() && y.is_finite());
        }
    }

    #[test]
    fn yaml_never_panics(s in "([a-z_]{0,16}: ?[-\\[\\]0-9.,a-z\"' #]{0,16}\n){0,6}") {
        let _ = parse_ros_yaml(&s);
    }

    #[test]
    fn yaml_of_any_text_never_panics(s in "\\PC{0,80}") {
        let _ = parse_ros_yaml(&s);
    }

    #[test]
    fn plan_json_never_panics(s in "\\PC{0,80}") {
        let _ = PlanFile::from_json(&s, Path::new("p.json"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn map_files_of_any_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300), png_head in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.png");
        let mut data = if png_head { b"\x89PNG\r\n\x1a\n".to_vec() } else { vec![] };
        data.extend_from_slice(&bytes);
        std::fs::write(&p, &data).unwrap();
        if let Ok(m) = maps::load(&p) {
            prop_assert!(m.width() > 0 && m.height() > 0);
        }
    }
}
