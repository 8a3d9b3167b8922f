use super::*;

pub(crate) fn sample() -> PlanFile {
    PlanFile {
        version: PLAN_FILE_VERSION,
        approach: "quadrant".into(),
        objective: "length".into(),
        angle_deg: 90.0,
        robot_width_px: 17.0,
        margin_px: 0.0,
        coverage_goal_pct: 99.6,
        resolution_mm_per_px: 7.65,
        map: MapInfo {
            path: "maps/x.png".into(),
            width: 100,
            height: 50,
            content_sha256: Some("00".repeat(32)),
            min_obstacle_area: 0,
        },
        start_px: [10.0, 10.0],
        start_heading_deg: 0.0,
        waypoints_px: vec![[10.0, 10.0], [90.0, 10.0], [90.0, 27.0]],
        waypoints_mm: vec![[76.5, 76.5], [688.5, 76.5], [688.5, 206.55]],
        legs: vec![Leg::Main, Leg::Aux],
        stats: PlanStats {
            length_px: 97.0,
            length_mm: 742.05,
            main_length_px: 80.0,
            aux_length_px: 17.0,
            coverage_pct: 99.9,
            coverable_px: 3000,
            covered_px: 2997,
            free_px: 3100,
            unreachable_px: 100,
            turns: 1,
            turning_deg: 90.0,
            main_segments: 1,
            regions: 1,
            plan_ms: 1.5,
            workspace_bytes: 12345,
            extra_targets: 0,
            skipped: 0,
            specks_removed: 0,
        },
        frame: Some("map".into()),
        origin: Some([0.0, 0.0, 0.0]),
        unknown_cells: Some("obstacle".into()),
        start_m: Some([0.0765, 0.3060]),
        start_yaw_deg: Some(0.0),
        waypoints_m: Some(vec![[0.0765, 0.306], [0.6885, 0.306], [0.6885, 0.17595]]),
        missions: None,
        scale: Some("given".into()),
    }
}

#[test]
fn json_round_trip() {
    let p = sample();
    let text = p.to_json();
    assert!(text.contains("\"legs\": [\n    \"main\",\n    \"aux\"\n  ]"), "{text}");
    assert_eq!(PlanFile::from_json(&text, Path::new("p.json")).unwrap(), p);
}

#[test]
fn save_and_load() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    sample().save(&path).unwrap();
    assert_eq!(PlanFile::load(&path).unwrap(), sample());
    let missing = PlanFile::load(&dir.path().join("nope.json")).unwrap_err();
    assert!(missing.to_string().starts_with("cannot read plan"), "{missing}");
}

#[test]
fn rejects_inconsistent_plans() {
    let mut p = sample();
    p.legs.pop();
    let e = PlanFile::from_json(&p.to_json(), Path::new("p.json")).unwrap_err();
    assert!(e.to_string().contains("2 legs") || e.to_string().contains("1 legs"), "{e}");
    let mut p = sample();
    p.version = 7;
    assert!(p.validate().unwrap_err().contains("version 7"));
    let e = PlanFile::from_json("{\"version\": 1}", Path::new("p.json")).unwrap_err();
    assert!(matches!(e, PlanIoError::Json { .. }));
}

#[test]
fn older_files_without_the_map_frame_load() {
    let mut p = sample();
    p.frame = None;
    p.origin = None;
    p.unknown_cells = None;
    p.start_m = None;
    p.start_yaw_deg = None;
    p.waypoints_m = None;
    let text = p.to_json();
    assert!(!text.contains("\"waypoints_m\"") && !text.contains("missions"), "{text}");
    let q = PlanFile::from_json(&text, Path::new("p.json")).unwrap();
    // The metres are computed from the pixels: origin 0, y up from the bottom (50 rows).
    let m = q.points_m();
    let want = sample().waypoints_m.unwrap();
    for (a, b) in m.iter().zip(&want) {
        assert!((a.0 - b[0]).abs() < 1e-9 && (a.1 - b[1]).abs() < 1e-9, "{a:?} {b:?}");
    }
}

#[test]
fn missions_are_selected_and_checked() {
    let mut p = sample();
    assert_eq!(p.mission_count(), 1);
    assert_eq!(p.mission(1).unwrap(), p);
    assert!(p.mission(2).unwrap_err().contains("1 mission; --mission takes 1"));
    let second = Mission {
        mission: 2,
        angle_deg: 0.0,
        start_px: [50.0, 40.0],
        start_m: [0.3825, 0.0765],
        start_heading_deg: 180.0,
        start_yaw_deg: 180.0,
        waypoints_px: vec![[50.0, 40.0], [45.0, 40.0]],
        waypoints_mm: vec![[382.5, 306.0], [344.25, 306.0]],
        waypoints_m: vec![[0.3825, 0.0765], [0.34425, 0.0765]],
        legs: vec![Leg::Main],
        stats: p.stats.clone(),
    };
    let first = Mission {
        mission: 1,
        angle_deg: p.angle_deg,
        start_px: p.start_px,
        start_m: p.start_m.unwrap(),
        start_heading_deg: p.start_heading_deg,
        start_yaw_deg: 0.0,
        waypoints_px: p.waypoints_px.clone(),
        waypoints_mm: p.waypoints_mm.clone(),
        waypoints_m: p.waypoints_m.clone().unwrap(),
        legs: p.legs.clone(),
        stats: p.stats.clone(),
    };
    p.missions = Some(vec![first, second.clone()]);
    let q = PlanFile::from_json(&p.to_json(), Path::new("p.json")).unwrap();
    assert_eq!(q.mission_count(), 2);
    let m2 = q.mission(2).unwrap();
    assert_eq!(
        (m2.waypoints_px, m2.start_px, m2.missions),
        (second.waypoints_px, [50.0, 40.0], None)
    );
    assert!(q.mission(3).unwrap_err().contains("1 to 2"));
    assert!(q.mission(0).is_err());
    let mut bad = q.clone();
    bad.missions.as_mut().unwrap()[1].legs.clear();
    assert!(bad.validate().unwrap_err().contains("mission 2"));
    let mut bad = q;
    bad.missions.as_mut().unwrap()[1].mission = 5;
    assert!(bad.validate().is_err());
}

#[test]
fn only_regular_files_are_read_as_plans() {
    let dir = tempfile::tempdir().unwrap();
    let e = PlanFile::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("a directory"), "{e}");
    let e = PlanFile::load(Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.contains("a device"), "{e}");
}

#[test]
fn headings() {
    assert_eq!(heading_deg((0.0, 0.0), (1.0, 0.0)), Some(0.0));
    assert_eq!(heading_deg((0.0, 0.0), (0.0, 1.0)), Some(90.0));
    assert_eq!(heading_deg((0.0, 0.0), (0.0, -1.0)), Some(270.0));
    assert_eq!(heading_deg((1.0, 1.0), (1.0, 1.0)), None);
    assert_eq!(round_to(17.299999237060547, 3), 17.3);
}
