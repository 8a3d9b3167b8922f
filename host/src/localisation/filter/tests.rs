//! The filter's tests: a misplaced estimate pulled to the robot, lying odometry followed,
//! readings from elsewhere refused, the user-map matching and the map floor.

use super::super::range_map::test_room;
use super::*;
use khepera_protocol::motion::odometry_step;

/// Exact readings at `p` (the model's own prediction, rounded as the robot reports them).
fn readings_at(m: &RangeMap, p: &Pose) -> Readings {
    let s = SensorModel::KHEPERA3;
    let ir = s.expected_ir(m, p).map(|v| v.round() as u16);
    let mut us = [None; 5];
    for (i, u) in us.iter_mut().enumerate() {
        let d = s.us_range(m, p, i).filter(|d| (s.us_min_mm..=s.us_max_mm).contains(d));
        *u = Some(d.map(|d| (d / 10.0).round() * 10.0));
    }
    Readings { ir: Some(ir), us }
}

#[test]
fn one_stop_pulls_a_misplaced_estimate_to_the_robot() {
    // The robot stands in a corner, its back and left 40-50 mm from the walls, 12 mm and 2°
    // from where the filter was told (within 3 of the start uncertainties given): the IR
    // sensors see both walls.
    let m = test_room();
    let truth = Pose::new(120.0, 110.0, 0.0);
    let told = Pose::new(130.0, 117.0, 2f64.to_radians());
    let cfg = LocalizeConfig { start_sigma_mm: 8.0, start_sigma_deg: 1.0, ..Default::default() };
    let mut f = Localizer::new(m.clone(), told, DriveConfig::default(), cfg);
    let info = f.update(&readings_at(&m, &truth)).unwrap();
    assert!(info.used >= 5, "{info:?}");
    let e = f.estimate();
    let before = told.distance_mm(&truth);
    let after = e.pose.distance_mm(&truth);
    assert!(after < before / 3.0, "{before:.1} -> {after:.1} mm");
    assert!(after < 3.0 * e.spread_mm, "{after:.1} mm against ±{:.1}", e.spread_mm);
    assert!(e.spread_mm < cfg.start_sigma_mm, "the readings shrink the uncertainty");
}

#[test]
fn the_filter_follows_a_robot_whose_odometry_lies() {
    // The robot's true wheel base is 1 % longer and its right wheel 1 % larger than the
    // filter is told: it drives a loop of straights and turns, reporting its counters, and
    // the readings of where it really is.
    let m = test_room();
    let assumed = DriveConfig::default();
    let truth = DriveConfig { wheel_base_mm: 88.88, wheel_ratio: 1.01, ..assumed };
    let start = Pose::new(300.0, 300.0, 0.0);
    let mut f = Localizer::new(m.clone(), start, assumed, LocalizeConfig::default());
    let mut real = start;
    let mut dead = start;
    // A loop: three straights of 186 mm, a 90° turn, 40 moves.
    let steps: Vec<(i64, i64)> =
        (0..40).map(|i| if i % 4 == 3 { (1510, -1510) } else { (4000, 4000) }).collect();
    let mut worst: f64 = 0.0;
    for (k, &(dl, dr)) in steps.iter().enumerate() {
        real = odometry_step(real, dl, dr, &truth);
        dead = odometry_step(dead, dl, dr, &assumed);
        f.predict(dl, dr);
        f.update(&readings_at(&m, &real)).expect("confident");
        let e = f.estimate();
        let err = e.pose.distance_mm(&real);
        worst = worst.max(err);
        // Three standard deviations, and the echoes' cm rounding.
        assert!(
            err < 3.0 * e.spread_mm + 5.0,
            "step {k}: off {err:.1} mm, spread {:.1}",
            e.spread_mm
        );
    }
    let e = f.estimate();
    let dead_err = dead.distance_mm(&real);
    assert!(dead_err > 50.0, "dead reckoning alone drifts: {dead_err:.0} mm");
    assert!(worst < 10.0, "{worst:.1} mm");
    // It has learnt the geometry on the way: within a third of the errors.
    assert!((e.wheel_base_mm - 88.88).abs() < 0.88 / 3.0, "{}", e.wheel_base_mm);
    assert!((e.wheel_ratio - 1.01).abs() < 0.01 / 3.0, "{}", e.wheel_ratio);
}

#[test]
fn readings_from_elsewhere_stop_the_filter_with_a_clear_error() {
    let m = test_room();
    let start = Pose::new(300.0, 300.0, 0.0);
    let mut f = Localizer::new(m.clone(), start, DriveConfig::default(), LocalizeConfig::default());
    // The robot was carried to the other end of the room.
    let r = readings_at(&m, &Pose::new(1700.0, 1200.0, 2.0));
    let err = (0..LOST_UPDATES).map(|_| f.update(&r)).find_map(Result::err);
    let Some(err) = err else { panic!("never lost") };
    let text = err.to_string();
    assert!(text.contains("match no pose") || text.contains("uncertain"), "{text}");
}
#[test]
fn with_the_user_map_matched_what_the_map_lacks_and_the_marks_are_left_out() {
    // A box the map lacks stands 60 mm ahead of the front sensors' rim; the robot stands
    // 120 mm and more from every wall, facing +x.
    let m = test_room();
    let s = SensorModel::KHEPERA3;
    let at = Pose::new(600.0, 750.0, 0.0);
    let face: Vec<(f64, f64)> = (0..30).map(|k| (727.0, 677.5 + 5.0 * f64::from(k))).collect();
    let world = m.with_obstacles(&face).unwrap();
    let r = readings_at(&world, &at);
    let on = LocalizeConfig { match_user_map: true, ..Default::default() };
    let f = Localizer::new(m.clone(), at, DriveConfig::default(), on);
    let (ir_used, left) = f.matchable(&r);
    // The front rays (±10°) see the box where the map has nothing: left out; the others
    // see the map as it is.
    for (i, used) in ir_used.iter().enumerate() {
        assert_eq!(*used, !(i == 3 || i == 4), "IR {i}: {:?}", r.ir);
    }
    assert_eq!(left.us, r.us, "the box is nearer than the echoes' 20 cm");
    // 300 mm back the front echo (0°) comes from the box, far short of the wall: left out.
    let back = Pose::new(400.0, 750.0, 0.0);
    let rb = readings_at(&world, &back);
    let fb = Localizer::new(m.clone(), back, DriveConfig::default(), on);
    let (_, left) = fb.matchable(&rb);
    assert!(rb.us[2].flatten().is_some() && left.us[2].is_none(), "{:?}", rb.us);
    assert_eq!(left.us[0], rb.us[0]);
    // Once the box is marked in the working map, the rays that meet a mark are left out too.
    let mut g = f.clone();
    g.set_map(world.clone());
    let (ir_marked, _) = g.matchable(&r);
    assert!(!ir_marked[3] && !ir_marked[4] && ir_marked[0]);
    // Off (the default), every reading is matched, against the working map.
    let off = Localizer::new(m, at, DriveConfig::default(), LocalizeConfig::default());
    assert_eq!(off.matchable(&r), ([true; 9], r));
    assert!(s.ir_farthest_mm(r.ir.unwrap()[3], 3.0).is_some());
}

#[test]
fn with_the_map_floor_no_number_of_stops_pins_a_coordinate_below_the_pixel() {
    // A robot turning in place in a corner, read at every stop: the same walls each time.
    let m = test_room();
    let at = Pose::new(120.0, 110.0, 0.0);
    let floor = 5.0 / 12f64.sqrt() * std::f64::consts::SQRT_2;
    let spread = |map_floor: bool| {
        let cfg = LocalizeConfig { map_floor, ..Default::default() };
        let mut f = Localizer::new(m.clone(), at, DriveConfig::default(), cfg);
        let mut truth = at;
        for _ in 0..40 {
            f.predict(200, -200);
            truth = odometry_step(truth, 200, -200, &DriveConfig::default());
            f.update(&readings_at(&m, &truth)).expect("confident");
        }
        f.estimate().spread_mm
    };
    assert!(spread(true) >= floor - 1e-9, "{} against {floor}", spread(true));
    assert!(spread(false) < floor, "without the floor the stops add up: {}", spread(false));
}

#[test]
fn echoes_off_specks_leave_the_heading_as_uncertain_as_it_is() {
    // A 3 m floor at 7.65 mm/px with a one-pixel speck every 306 mm (as on the speckled
    // laboratory, 03_001); the robot stands between four of them, the filter's prior 1° wide.
    // An echo off a speck is a ray of the sampled beam meeting a 7.65 mm square: a likelihood
    // of that beam alone took a heading off by about a ray step (2.5°) for one pinned to a
    // tenth of a degree. Truths across ±2σ of the prior: the reported 3σ holds each (a 3σ
    // interval misses 0.27 % of draws; more than one of 41 is no chance).
    let map = crate::maps::Map::from_fn(400, 400, |x, y| {
        let wall = x == 0 || y == 0 || x == 399 || y == 399;
        !(wall || (x % 40 == 20 && y % 40 == 20))
    });
    let m = RangeMap::new(map, 7.65);
    let told = Pose::new(1530.0, 1530.0, 0.3);
    let cfg = LocalizeConfig { start_sigma_mm: 2.0, start_sigma_deg: 1.0, ..Default::default() };
    let mut outside = Vec::new();
    for k in -20..=20 {
        let off = f64::from(k) * 0.1;
        let truth = Pose::new(told.x_mm, told.y_mm, told.heading_rad + off.to_radians());
        let mut f = Localizer::new(m.clone(), told, DriveConfig::default(), cfg);
        f.update(&readings_at(&m, &truth)).expect("confident");
        let e = f.estimate();
        let dh = wrap_angle(e.pose.heading_rad - truth.heading_rad);
        if dh.abs() > 3.0 * e.spread_rad {
            outside.push(format!(
                "{off:.1}°: off {:.2}° ±{:.2}°",
                dh.to_degrees(),
                e.spread_rad.to_degrees()
            ));
        }
    }
    assert!(outside.len() <= 1, "{outside:?}");
}
