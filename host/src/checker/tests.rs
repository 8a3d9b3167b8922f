use super::*;

fn room(w: usize, h: usize) -> Map {
    // An open room: the map border is the wall.
    Map::from_fn(w, h, |_, _| true)
}

#[test]
fn clearance_to_border_and_obstacles() {
    let m = room(20, 10);
    let c = centre_clearance(&m, 100.0);
    assert_eq!(c[0], 0.5); // pixel (0, 0): half a pixel from the border
    assert_eq!(c[5 * 20 + 10], 4.5); // (10, 5): 4.5 to the bottom border
    let m = Map::from_fn(21, 21, |x, y| !(x == 10 && y == 10));
    let c = centre_clearance(&m, 100.0);
    assert_eq!(c[10 * 21 + 13], 2.5); // 3 px right of the obstacle pixel
    let d = c[13 * 21 + 13]; // diagonal: hypot(2.5, 2.5)
    assert!((d - 2.5f64.hypot(2.5)).abs() < 1e-12);
}

#[test]
fn clearance_matches_brute_force() {
    let m = Map::from_fn(23, 17, |x, y| (x * 7 + y * 3) % 11 != 0 || x < 3);
    let c = centre_clearance(&m, 50.0);
    for y in 0..17i64 {
        for x in 0..23i64 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let mut best = f64::INFINITY;
            for oy in -2..19i64 {
                for ox in -2..25i64 {
                    if m.is_free(ox, oy) {
                        continue;
                    }
                    let dx = (ox as f64 - px).max(px - (ox as f64 + 1.0)).max(0.0);
                    let dy = (oy as f64 - py).max(py - (oy as f64 + 1.0)).max(0.0);
                    best = best.min(dx.hypot(dy));
                }
            }
            let got = c[y as usize * 23 + x as usize];
            assert!((got - best.min(50.0)).abs() < 1e-9, "({x},{y}): {got} vs {best}");
        }
    }
}

#[test]
fn boustrophedon_in_a_room_is_clean_and_complete() {
    // 60 x 40 room, robot 10 px: a lap along the walls at exactly 5 px (touching is
    // allowed), then the two inner lanes.
    let m = room(60, 40);
    let path = vec![
        (5.0, 35.0),
        (5.0, 5.0),
        (55.0, 5.0),
        (55.0, 35.0),
        (5.0, 35.0),
        (5.0, 25.0),
        (55.0, 25.0),
        (55.0, 15.0),
        (5.0, 15.0),
    ];
    let (rep, masks) = check_with_masks(&m, 10.0, 0.0, &path);
    assert!(rep.collision_free(), "{rep:?}");
    assert_eq!(rep.min_clearance_px, 5.0);
    assert_eq!(rep.max_overlap_px, 0.0);
    assert_eq!(rep.free_px, 2400);
    assert!(rep.start_in_cspace);
    // Only the corners of the room are not coverable by a disc, the same in all four.
    assert!(rep.unreachable_px > 0 && rep.unreachable_px.is_multiple_of(4), "{rep:?}");
    for y in 0..40 {
        for x in 0..60 {
            let corner = !(5..55).contains(&x) && !(5..35).contains(&y);
            assert!(masks.coverable[y * 60 + x] || corner, "({x}, {y}) not coverable");
        }
    }
    assert_eq!(rep.covered_coverable_px, rep.coverable_px, "{rep:?}");
    assert_eq!(rep.coverage_pct, 100.0);
    // with a margin of 1 px the same lap is 1 px too close everywhere along the walls
    let rep = check(&m, 10.0, 1.0, &path);
    assert!(!rep.collision_free());
    assert!((rep.max_overlap_px - 1.0).abs() < 1e-12, "{rep:?}");
    assert_eq!(rep.required_clearance_px, 6.0);
}

#[test]
fn lanes_too_far_apart_leave_gaps() {
    let m = room(60, 40);
    let path = vec![(5.0, 5.0), (55.0, 5.0), (55.0, 35.0), (5.0, 35.0)];
    let rep = check(&m, 10.0, 0.0, &path);
    assert!(rep.collision_free());
    assert!(rep.coverage_pct < 60.0, "{rep:?}");
}

#[test]
fn a_path_through_a_wall_collides() {
    let m = Map::from_fn(60, 40, |x, _| !(29..31).contains(&x));
    let path = vec![(10.0, 20.0), (50.0, 20.0)];
    let rep = check(&m, 10.0, 0.0, &path);
    assert!(!rep.collision_free());
    assert_eq!(rep.min_clearance_px, 0.0);
    assert!(rep.violations.iter().all(|v| v.leg == 0 && v.at.0 > 23.0 && v.at.0 < 37.0));
    // Hugging the wall (its squares span x in [29, 31]) at 3 px from it.
    let rep = check(&m, 10.0, 0.0, &[(26.0, 10.0), (26.0, 30.0)]);
    assert!(!rep.collision_free());
    assert!((rep.min_clearance_px - 3.0).abs() < 1e-12, "{rep:?}");
    assert!((rep.max_overlap_px - 2.0).abs() < 1e-12, "{rep:?}");
    assert_eq!(rep.min_clearance_at.0, 26.0);
    // 4.999 px is a collision, 5 px is not (no tolerance but the float rounding).
    let rep = check(&m, 10.0, 0.0, &[(24.001, 10.0), (24.001, 30.0)]);
    assert!(!rep.collision_free(), "{rep:?}");
    let rep = check(&m, 10.0, 0.0, &[(24.0, 10.0), (24.0, 30.0)]);
    assert!(rep.collision_free(), "{rep:?}");
}

#[test]
fn a_leg_between_clear_ends_can_cut_a_corner() {
    // an obstacle square at (20, 20); both ends are 6.8 px from it, the middle of the leg
    // passes its corner (21, 21) at 0.35 px: measuring the ends alone would miss it
    let m = Map::from_fn(60, 60, |x, y| !(x == 20 && y == 20));
    let rep = check(&m, 10.0, 0.0, &[(26.5, 16.0), (16.0, 26.5)]);
    assert!(!rep.collision_free());
    let d = ((26.5f64 + 16.0) / 2.0 - 21.0) * std::f64::consts::SQRT_2;
    assert!((rep.min_clearance_px - d.abs()).abs() < 1e-9, "{rep:?} vs {d}");
}

#[test]
fn exact_clearance_matches_dense_sampling() {
    // random legs on a cluttered map: the piecewise exact minimum equals the minimum over
    // dense samples (within the sampling step) and never exceeds it
    let m = Map::from_fn(50, 40, |x, y| (x * 13 + y * 7) % 17 != 0);
    let obstacles = ObstacleSquares::new(&m);
    let centre = centre_clearance(&m, 20.0);
    let mut s = 12345u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..200 {
        let a = (next() * 50.0, next() * 40.0);
        let b = (a.0 + (next() - 0.5) * 6.0, a.1 + (next() - 0.5) * 6.0);
        let got = obstacles.closest(a, b, 10.0, &centre).clearance;
        let mut want = 10.0f64;
        for i in 0..=2000 {
            let t = i as f64 / 2000.0;
            let p = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            let mut d = p.0.min(p.1).min(50.0 - p.0).min(40.0 - p.1).max(0.0);
            for y in 0..40i64 {
                for x in 0..50i64 {
                    if !m.is_free(x, y) {
                        d = d.min(segment_square(p, p, (x as f64, y as f64)).0);
                    }
                }
            }
            want = want.min(d);
        }
        let step = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt() / 2000.0;
        assert!(got <= want + 1e-9 && got >= want - step, "{a:?}-{b:?}: {got} vs {want}");
    }
}

#[test]
fn leaving_the_map_collides() {
    let rep = check(&room(30, 30), 10.0, 0.0, &[(15.0, 15.0), (15.0, 45.0)]);
    assert!(!rep.collision_free());
}

#[test]
fn capsule_stamp_matches_brute_force() {
    let (w, h) = (40, 30);
    for (a, b, r) in [
        ((5.3, 7.1), (33.2, 22.9), 4.5),
        ((20.0, 3.0), (20.0, 27.0), 3.0),
        ((2.0, 15.0), (38.0, 15.0), 6.2),
        ((10.0, 10.0), (10.0, 10.0), 5.0),
        ((35.7, 2.2), (4.1, 26.6), 8.5),
    ] {
        let mut mask = vec![false; w * h];
        stamp_capsule(&mut mask, w, h, a, b, r);
        for y in 0..h {
            for x in 0..w {
                let want = dist2_point_segment((x as f64 + 0.5, y as f64 + 0.5), a, b) <= r * r;
                assert_eq!(mask[y * w + x], want, "({x},{y}) for {a:?}-{b:?} r {r}");
            }
        }
    }
}

#[test]
fn separate_rooms_are_unreachable() {
    // Two rooms split by a wall; the path covers the left one only.
    let m = Map::from_fn(61, 30, |x, _| x != 30);
    let path = vec![(5.0, 5.0), (25.0, 5.0), (25.0, 15.0), (5.0, 15.0), (5.0, 25.0), (25.0, 25.0)];
    let rep = check(&m, 10.0, 0.0, &path);
    assert!(rep.collision_free(), "{rep:?}");
    assert!(rep.unreachable_px >= 30 * 30, "{rep:?}");
    assert!(rep.coverage_pct > 95.0, "{rep:?}");
}
