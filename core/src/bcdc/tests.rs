//! Tests of the BCDC baseline.

extern crate std;
use super::cells::{Cell, LanePlan};
use super::*;
use crate::beam::{Beam, RowSpan};
use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use crate::grid::cspace::testing::{region_space, Storage};
use core::f32::consts::PI;
use std::vec;
use std::vec::Vec as StdVec;

fn plane(w: usize, h: usize, f: impl Fn(i32, i32) -> bool) -> StdVec<u64> {
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            p.set(x, y, f(x, y));
        }
    }
    words
}

struct Out {
    res: BcdcResult,
    segs: StdVec<Item>,
    visits: StdVec<Visit>,
}

fn run(words: &[u64], w: usize, h: usize, b: f32, angle: f32, start: Point) -> Out {
    let region = BitPlane::new(w, h, words).unwrap();
    let mut buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&region, &mut buf);
    let mut segs = vec![Item::default(); 4096];
    let mut visits = vec![Visit::default(); 4096];
    let mut scratch = vec![0u32; 1 << 14];
    let mut cost = |p: Point, q: Point| p.dist(q);
    let mut st = Storage::new(&region);
    let space = region_space(&mut st, region);
    let sweep = Sweep { space: &space, ext: &ext, b, angle, start };
    let bufs = BcdcBuffers {
        segs: &mut segs,
        visits: &mut visits,
        scratch: &mut scratch,
        nominal_words: 0,
        room: 0,
    };
    let res = bcdc_order(&sweep, bufs, &mut cost).unwrap();
    segs.truncate(res.segments);
    visits.truncate(res.segments);
    Out { res, segs, visits }
}

/// Rectangle 10..190 x 10..110 with the square hole 80..120 x 40..80.
fn ring(x: i32, y: i32) -> bool {
    (10..190).contains(&x)
        && (10..110).contains(&y)
        && !((80..120).contains(&x) && (40..80).contains(&y))
}

#[test]
fn rectangle_with_a_hole_has_four_cells() {
    for angle in [0.0, PI / 2.0] {
        let words = plane(200, 120, ring);
        let out = run(&words, 200, 120, 17.0, angle, Point::new(11.0, 11.0));
        assert_eq!(out.res.cells, 4, "angle {angle}: {:?}", out.res);
        assert_eq!(out.res.adjacencies, 4, "angle {angle}");
        assert_eq!(out.res.cells_with_lanes, 4);
    }
}

#[test]
fn pixel_staircase_parallel_to_the_slice_makes_no_cells() {
    // a square turned by 45 degrees, swept along its sides: one cell, lanes about b apart
    let (w, h) = (200usize, 200usize);
    let f = |x: i32, y: i32| (x - 100).abs() + (y - 100).abs() < 80;
    let words = plane(w, h, f);
    for angle in [PI / 4.0, 3.0 * PI / 4.0] {
        let out = run(&words, w, h, 17.0, angle, Point::new(100.0, 25.0));
        assert!(out.res.cells <= 3, "angle {angle}: {:?}", out.res);
        // side 80 * sqrt 2 = 113 px: 8 gaps of at most 17 px
        assert!((8..=10).contains(&out.res.lanes), "angle {angle}: {:?}", out.res);
    }
}

#[test]
fn lanes_cover_the_region() {
    // a rectangle with a square hole and a round hole, lanes at an odd angle too
    let (w, h) = (220usize, 160usize);
    let f = |x: i32, y: i32| {
        let round = (x - 160) * (x - 160) + (y - 100) * (y - 100) < 22 * 22;
        (8..212).contains(&x)
            && (8..152).contains(&y)
            && !((50..90).contains(&x) && (40..70).contains(&y))
            && !round
    };
    let words = plane(w, h, f);
    for angle in [0.0, PI / 2.0, 0.3] {
        let out = run(&words, w, h, 17.0, angle, Point::new(9.0, 9.0));
        let r = 8.5 + 0.75;
        let (mut total, mut near) = (0, 0);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                if !f(x, y) {
                    continue;
                }
                total += 1;
                let c = Point::pixel_centre(x as usize, y as usize);
                if out.segs.iter().any(|s| crate::geometry::dist_point_segment(c, s.a, s.b) <= r) {
                    near += 1;
                }
            }
        }
        // the ISOC beam at the same angle, for reference: the same slivers at slanted walls
        let region = BitPlane::new(w, h, &words).unwrap();
        let mut buf = vec![RowSpan::default(); h];
        let ext = RowExtents::compute(&region, &mut buf);
        let mut isoc = StdVec::new();
        let mut st = Storage::new(&region);
        let space = region_space(&mut st, region);
        let beam = Beam::new(&ext, angle, 17.0);
        let mut iv = [[0.0; 2]; crate::grid::obstacles::PIECE_INTERVALS];
        let k = crate::segments::cut_main_segments(&space, &ext, &beam, &mut iv, |s| isoc.push(s));
        let mut near_isoc = 0;
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let c = Point::pixel_centre(x as usize, y as usize);
                if f(x, y)
                    && isoc[..k]
                        .iter()
                        .any(|s| crate::geometry::dist_point_segment(c, s.a, s.b) <= r)
                {
                    near_isoc += 1;
                }
            }
        }
        let share = near as f64 / total as f64;
        std::println!("angle {angle}: bcdc {near}, isoc {near_isoc} of {total}");
        assert!(
            share > 0.99 && near + total / 500 >= near_isoc,
            "angle {angle}: {near} (isoc {near_isoc}) of {total}"
        );
        // every lane inside the region
        let region = BitPlane::new(w, h, &words).unwrap();
        for s in &out.segs {
            let n = (s.length() * 2.0) as usize + 1;
            for i in 0..=n {
                let (x, y) = s.a.lerp(s.b, i as f32 / n as f32).pixel();
                assert!(region.get(x, y), "lane {s:?} leaves the region");
            }
        }
    }
}

#[test]
fn order_visits_every_cell_once_with_alternating_lanes() {
    let (w, h) = (300usize, 200usize);
    // several holes: many cells
    let f = |x: i32, y: i32| {
        let hole = |cx: i32, cy: i32, r: i32| (x - cx) * (x - cx) + (y - cy) * (y - cy) < r * r;
        (5..295).contains(&x)
            && (5..195).contains(&y)
            && !hole(60, 60, 20)
            && !hole(150, 120, 30)
            && !hole(240, 50, 15)
            && !hole(230, 150, 25)
            && !((100..110).contains(&x) && (5..90).contains(&y))
    };
    let words = plane(w, h, f);
    for angle in [0.0, PI / 2.0] {
        let out = run(&words, w, h, 17.0, angle, Point::new(6.0, 6.0));
        assert!(out.res.cells >= 8, "{:?}", out.res);
        // every lane exactly once
        let mut seen = vec![false; out.res.segments];
        for v in &out.visits {
            assert!(!seen[v.segment as usize]);
            seen[v.segment as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        // the cells' lane blocks, from the decomposition itself
        let region = BitPlane::new(w, h, &words).unwrap();
        let mut buf = vec![RowSpan::default(); h];
        let ext = RowExtents::compute(&region, &mut buf);
        let mut segs = vec![Item::default(); 4096];
        let mut st = Storage::new(&region);
        let space = region_space(&mut st, region);
        let mut scratch = vec![0u32; 1 << 16];
        let start = Point::default();
        let sweep = Sweep { space: &space, ext: &ext, b: 17.0, angle, start };
        let (dec, _) =
            decompose(&sweep, &mut segs, 4096, &mut scratch, usize::MAX).unwrap().unwrap();
        let (cells, n) = (&dec.cells, dec.needed);
        assert_eq!(n, out.res.segments);
        assert!(segs[..n]
            .iter()
            .zip(&out.segs)
            .all(|(p, q)| p.a == q.a && p.b == q.b && p.line == q.line));
        let cell_of = |seg: u32| {
            cells.iter().position(|c| (c.offset..c.offset + c.nsegs).contains(&seg)).unwrap()
        };
        let line = |v: &Visit| out.segs[v.segment as usize].line;
        let mut entered = vec![0; cells.len()];
        let mut k = 0;
        while k < out.visits.len() {
            let c = cell_of(out.visits[k].segment);
            entered[c] += 1;
            let block = &out.visits[k..k + cells[c].nsegs as usize];
            let mut lanes = 1;
            for pair in block.windows(2) {
                assert_eq!(cell_of(pair[1].segment), c, "lanes of cell {c} not consecutive");
                if line(&pair[0]) == line(&pair[1]) {
                    // pieces of one lane: same direction, in order
                    assert_eq!(pair[0].reversed(), pair[1].reversed());
                    let step = pair[1].segment as i64 - pair[0].segment as i64;
                    assert_eq!(step, if pair[0].reversed() { -1 } else { 1 });
                } else {
                    lanes += 1;
                    assert_eq!((line(&pair[1]) as i64 - line(&pair[0]) as i64).abs(), 1);
                    assert_ne!(
                        pair[0].reversed(),
                        pair[1].reversed(),
                        "lanes of cell {c} do not alternate"
                    );
                }
            }
            assert_eq!(lanes, cells[c].lanes, "cell {c} skips a lane");
            k += block.len();
        }
        for (c, &e) in entered.iter().enumerate() {
            assert_eq!(e, (cells[c].lanes > 0) as i32, "cell {c} entered {e} times");
        }
        let runs = entered.iter().sum::<i32>() as u32;
        assert_eq!(runs, out.res.cells_with_lanes, "angle {angle}");
    }
}

#[test]
fn lane_plan_spacing() {
    for (first, last, of, ol) in [
        (0u32, 0u32, false, false),
        (0, 40, false, false),
        (5, 5, true, false),
        (3, 60, true, true),
        (0, 17, true, true),
        (0, 100, false, true),
    ] {
        let (open_first, open_last) = (of as u8, ol as u8);
        let c = Cell { first, last, open_first, open_last, ..Cell::default() };
        let p = LanePlan::of(&c, 17);
        let mut lanes = StdVec::new();
        for j in first..=last {
            if let Some(i) = p.lane_on(j as i64) {
                assert_eq!(i as usize, lanes.len());
                lanes.push(j as i64);
            }
        }
        assert_eq!(lanes.len() as u32, p.count());
        // gaps between lanes, and to the walls / neighbour lanes, at most 17 slices
        let lo = if of { first as i64 - 1 } else { first as i64 };
        let hi = if ol { last as i64 + 1 } else { last as i64 };
        let mut ends = StdVec::new();
        if of {
            ends.push(lo);
        }
        ends.extend(lanes.iter().copied());
        if ol {
            ends.push(hi);
        }
        if !of {
            assert_eq!(ends.first(), Some(&lo));
        }
        if !ol {
            assert_eq!(ends.last(), Some(&hi));
        }
        for w in ends.windows(2) {
            assert!(w[1] - w[0] <= 17 && w[1] > w[0], "{first}..{last}: {ends:?}");
        }
    }
}

/// End to end on the ten maps of `maps/` (release: `cargo test -p isoc-core --release
/// --lib bcdc::tests::maps_end -- --ignored --nocapture`): BCDC through `plan` (coverage
/// at least 99.5 %, nothing skipped), its length against `auto`'s. Environment: `BCDC_MAP`
/// (name filter), `BCDC_ANGLES` (comma-separated forced BCDC angles, degrees),
/// `BCDC_NO_AUTO`, `BCDC_AUTO_ANGLE` (force ISOC's angle), `BCDC_DUMP` (directory for PNG
/// pictures: covered grey, uncovered red, lanes blue, links green).
#[test]
#[ignore]
fn maps_end_to_end() {
    use crate::plan::{plan, Approach, PlanParams, Waypoint};
    use crate::workspace::{Workspace, WorkspaceLayout};
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let mut maps: StdVec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    maps.retain(|p| p.extension().is_some_and(|e| e == "png"));
    maps.sort();
    let only = std::env::var("BCDC_MAP").ok();
    let angles: StdVec<Option<f32>> = match std::env::var("BCDC_ANGLES") {
        Ok(v) => v.split(',').map(|a| Some(a.parse().unwrap())).collect(),
        Err(_) => vec![None],
    };
    let (mut sum_b, mut sum_a) = (0.0, 0.0);
    let mut failures: StdVec<std::string::String> = StdVec::new();
    for path in maps {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        let img = image::open(&path).unwrap().to_luma8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for (x, y, px) in img.enumerate_pixels() {
            p.set(x as i32, y as i32, px.0[0] >= 128);
        }
        let map = BitPlane::new(w, h, &words).unwrap();
        let layout = WorkspaceLayout::for_map(w, h, 17.0);
        let mut arena = vec![0u64; layout.arena_words()];
        let mut out = vec![Waypoint::default(); layout.max_waypoints];
        let mut lens = StdVec::new();
        let mut runs: StdVec<(Approach, Option<f32>)> =
            angles.iter().map(|&a| (Approach::Bcdc, a)).collect();
        if std::env::var("BCDC_NO_AUTO").is_err() {
            // BCDC_AUTO_ANGLE: ISOC at a forced angle (e.g. BCDC's) instead of auto's choice
            let forced = std::env::var("BCDC_AUTO_ANGLE").ok().map(|a| a.parse().unwrap());
            runs.push((Approach::Auto, forced));
        }
        for (approach, angle_deg) in runs {
            let mut ws = Workspace::new(&layout, &mut arena).unwrap();
            let params = PlanParams { approach, angle_deg, ..PlanParams::default() };
            let t = std::time::Instant::now();
            let s = plan(&map, &params, &mut ws, &mut out).expect("plan");
            let ms = t.elapsed().as_secs_f64() * 1e3;
            std::println!(
                "{name:<18} {:<5} angle {:6.1} len {:8.0} main {:7.0} aux {:7.0} cov {:6.2} % lanes {:4} targets {:4} skipped {} {:7.0} ms",
                approach.name(),
                s.angle_rad.to_degrees(),
                s.stats.length_px,
                s.stats.main_length_px,
                s.stats.aux_length_px,
                s.stats.coverage_pct,
                s.stats.main_segments,
                s.stats.extra_targets,
                s.stats.skipped,
                ms
            );
            if s.stats.coverage_pct < 99.5 || s.stats.skipped > 0 {
                failures.push(std::format!(
                    "{name} {}: coverage {} skipped {}",
                    approach.name(),
                    s.stats.coverage_pct,
                    s.stats.skipped
                ));
            }
            lens.push(s.stats.length_px);
            if let Ok(dir) = std::env::var("BCDC_DUMP") {
                // picture: obstacles black, covered grey, uncovered coverable red, path blue
                use crate::completion::coverage::{
                    coverable_in_place, rasterize_path, staircase_ripple,
                };
                let mut cw = vec![0u64; plane_words(w, h)];
                let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
                crate::grid::cspace::build_cspace(&map, 8.5, &mut cs);
                let mut rw = vec![0u64; plane_words(w, h)];
                let mut reg = BitPlaneMut::new(w, h, &mut rw).unwrap();
                let (sx, sy) = s.start.pixel();
                let mut seeds = vec![0u64; crate::grid::flood::FLOOD_STACK];
                let mut st = crate::grid::flood::SeedStack::new(&mut seeds);
                crate::grid::regions::extract_region(
                    &cs.view(),
                    &crate::grid::flood::Connectivity::Eight,
                    (sx, sy),
                    &mut reg,
                    &mut st,
                );
                let ripple = staircase_ripple(8.5);
                crate::grid::cspace::build_cspace(&map, 8.5 + ripple, &mut cs);
                for (c, r) in cw.iter_mut().zip(&rw) {
                    *c &= *r;
                }
                let mut fw = words.clone();
                let mut coverable = BitPlaneMut::new(w, h, &mut fw).unwrap();
                let robust = BitPlane::new(w, h, &cw).unwrap();
                let region = BitPlane::new(w, h, &rw).unwrap();
                let mut row = vec![0u64; crate::grid::bitplane::words_per_row(w)];
                coverable_in_place(&mut coverable, &region, &robust, 8.5, ripple, &mut row);
                let mut kw = vec![0u64; plane_words(w, h)];
                let mut cover = BitPlaneMut::new(w, h, &mut kw).unwrap();
                rasterize_path(&mut cover, out[..s.waypoints].iter().map(|w| w.p), 8.5);
                let mut img = image::RgbImage::new(w as u32, h as u32);
                for y in 0..h {
                    for x in 0..w {
                        let coverable = coverable.get(x as i32, y as i32);
                        let c = if !map.get(x as i32, y as i32) {
                            [0, 0, 0]
                        } else if coverable && !cover.get(x as i32, y as i32) {
                            [255, 0, 0]
                        } else if cover.get(x as i32, y as i32) {
                            [210, 210, 210]
                        } else {
                            [255, 255, 255]
                        };
                        img.put_pixel(x as u32, y as u32, image::Rgb(c));
                    }
                }
                for pair in out[..s.waypoints].windows(2) {
                    let n = (pair[0].p.dist(pair[1].p) * 2.0) as usize + 1;
                    for i in 0..=n {
                        let q = pair[0].p.lerp(pair[1].p, i as f32 / n as f32);
                        let col = if pair[1].leg == crate::plan::LegKind::Main {
                            [0, 0, 255]
                        } else {
                            [0, 160, 0]
                        };
                        img.put_pixel(
                            (q.x as u32).min(w as u32 - 1),
                            (q.y as u32).min(h as u32 - 1),
                            image::Rgb(col),
                        );
                    }
                }
                img.save(std::format!("{dir}/{name}-{}.png", approach.name())).unwrap();
            }
        }
        if lens.len() >= 2 {
            let a = lens[lens.len() - 1];
            let b = lens[..lens.len() - 1].iter().copied().fold(f32::MAX, f32::min);
            std::println!("{name:<18} auto / bcdc = {:.3}", a / b);
            sum_b += b;
            sum_a += a;
        }
    }
    if sum_b > 0.0 {
        std::println!("total: bcdc {sum_b:.0} auto {sum_a:.0} ratio {:.3}", sum_a / sum_b);
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// Decomposition figures and timings on the maps (release, `--ignored --nocapture`).
#[test]
#[ignore]
fn maps_decomposition_stats() {
    use crate::route::{route_scratch_words, Router};
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let mut maps: StdVec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    maps.retain(|p| p.extension().is_some_and(|e| e == "png"));
    maps.sort();
    for path in maps {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let img = image::open(&path).unwrap().to_luma8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut words = vec![0u64; plane_words(w, h)];
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for (x, y, px) in img.enumerate_pixels() {
            p.set(x as i32, y as i32, px.0[0] >= 128);
        }
        let map = BitPlane::new(w, h, &words).unwrap();
        let mut cw = vec![0u64; plane_words(w, h)];
        let mut cs = BitPlaneMut::new(w, h, &mut cw).unwrap();
        crate::grid::cspace::build_cspace(&map, 8.5, &mut cs);
        let mut rw = vec![0u64; plane_words(w, h)];
        let mut reg = BitPlaneMut::new(w, h, &mut rw).unwrap();
        let mut seeds = vec![0u64; crate::grid::flood::FLOOD_STACK];
        let mut st = crate::grid::flood::SeedStack::new(&mut seeds);
        let regions = crate::grid::regions::find_regions(
            &cs.view(),
            &crate::grid::flood::Connectivity::Eight,
            &mut reg,
            &mut st,
        );
        let seed = regions.largest[0].seed;
        crate::grid::regions::extract_region(
            &cs.view(),
            &crate::grid::flood::Connectivity::Eight,
            seed,
            &mut reg,
            &mut st,
        );
        let region = reg.view();
        let mut buf = vec![RowSpan::default(); h];
        let ext = RowExtents::compute(&region, &mut buf);
        let layout = crate::workspace::WorkspaceLayout::for_map(w, h, 17.0);
        let mut segs = vec![Item::default(); layout.items];
        let mut visits = vec![Visit::default(); layout.items];
        let mut scratch = vec![0u32; layout.scratch_words];
        let mut route_words = vec![0u64; route_scratch_words(w, h)];
        let mut st = Storage::new(&map);
        let space = st.space(&map, region, 8.5);
        for deg in [0.0f32, 90.0] {
            let t = std::time::Instant::now();
            let start = Point::default();
            let sweep = Sweep { space: &space, ext: &ext, b: 17.0, angle: deg.to_radians(), start };
            decompose(&sweep, &mut segs, visits.len(), &mut scratch, usize::MAX).unwrap().unwrap();
            let t_dec = t.elapsed().as_secs_f64() * 1e3;
            let mut router = Router::new(w, h, &mut route_words).unwrap();
            let mut cost = |p: Point, q: Point| router.distance(&space, p, q).unwrap_or(1.0e7);
            let start = Point::pixel_centre(seed.0 as usize, seed.1 as usize);
            let t = std::time::Instant::now();
            let sweep = Sweep { space: &space, ext: &ext, b: 17.0, angle: deg.to_radians(), start };
            let bufs = BcdcBuffers {
                segs: &mut segs,
                visits: &mut visits,
                scratch: &mut scratch,
                nominal_words: 0,
                room: 0,
            };
            let r = bcdc_order(&sweep, bufs, &mut cost).unwrap();
            let t_all = t.elapsed().as_secs_f64() * 1e3;
            std::println!(
                "{name:<18} {deg:4.0} deg: cells {:4} with lanes {:4} adjacencies {:4} lanes {:4} links {:6} est {:7.0} px, decompose {t_dec:6.1} ms, all {t_all:7.1} ms (cache {} entries)",
                r.cells, r.cells_with_lanes, r.adjacencies, r.segments, r.link_evaluations, r.cost, scratch.len() / 2
            );
        }
    }
}

#[test]
fn cell_lanes_are_the_lanes_of_the_cell_order() {
    // the lanes alone (auto's lapped build of BCDC's lanes) are BCDC's lanes, bit for bit and
    // in the same order, numbered the same: only the cell order is left out
    let words = plane(200, 120, ring);
    let (w, h) = (200usize, 120usize);
    let region = BitPlane::new(w, h, &words).unwrap();
    let mut buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&region, &mut buf);
    let mut st = Storage::new(&region);
    let space = region_space(&mut st, region);
    for angle in [0.0, PI / 2.0, 0.3] {
        let start = Point::new(11.0, 11.0);
        let ordered = run(&words, w, h, 17.0, angle, start);
        let sweep = Sweep { space: &space, ext: &ext, b: 17.0, angle, start };
        let mut segs = vec![Item::default(); 4096];
        let mut scratch = vec![0u32; 1 << 14];
        let n = cell_lanes(&sweep, &mut segs, 4096, &mut scratch, usize::MAX).unwrap().unwrap();
        assert_eq!(n, ordered.res.segments, "angle {angle}");
        let bits = |s: &Item| (s.a.x.to_bits(), s.a.y.to_bits(), s.b.x.to_bits(), s.b.y.to_bits());
        for (k, (got, want)) in segs[..n].iter().zip(&ordered.segs).enumerate() {
            assert_eq!((bits(got), got.line), (bits(want), want.line), "angle {angle} lane {k}");
        }
        // and given up where more cells have lanes than allowed (the ring has four)
        let capped = cell_lanes(&sweep, &mut segs, 4096, &mut scratch, 3).unwrap();
        assert!(capped.is_none(), "angle {angle}");
    }
}

/// BCDC's cell order of the ring at `angle` in a scratch of `len` words whose nominal length is
/// `nominal`, `room` the words of the layout's full scratch (0: this one is the full one).
fn order_in_scratch(
    angle: f32,
    len: usize,
    nominal: usize,
    room: usize,
) -> Result<(BcdcResult, StdVec<Visit>), CapacityError> {
    let (w, h) = (200usize, 120usize);
    let words = plane(w, h, ring);
    let region = BitPlane::new(w, h, &words).unwrap();
    let mut buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&region, &mut buf);
    let mut segs = vec![Item::default(); 4096];
    let mut visits = vec![Visit::default(); 4096];
    let mut scratch = vec![0u32; len];
    let mut cost = |p: Point, q: Point| p.dist(q);
    let mut st = Storage::new(&region);
    let space = region_space(&mut st, region);
    let sweep = Sweep { space: &space, ext: &ext, b: 17.0, angle, start: Point::new(11.0, 11.0) };
    let bufs = BcdcBuffers {
        segs: &mut segs,
        visits: &mut visits,
        scratch: &mut scratch,
        nominal_words: nominal,
        room,
    };
    let res = bcdc_order(&sweep, bufs, &mut cost)?;
    visits.truncate(res.segments);
    Ok((res, visits))
}

#[test]
fn a_lean_scratch_orders_the_cells_as_the_full_one_or_fails() {
    // for full scratches from too small to ample, a lean one of three quarters of it (the same
    // nominal length, so the same cache slots): the full scratch's cell order, or a capacity
    // error; and an error wherever the full scratch has one (a cache the full scratch cannot
    // hold compact is not emulated in the lean one: `core/tests/maps.rs` has a map where it
    // would be)
    let nominal = 1 << 14;
    let (mut both_ordered, mut full_failed) = (0, 0);
    for angle in [0.0, 0.3, PI / 2.0] {
        for full_len in (256..8192).step_by(64) {
            let full = order_in_scratch(angle, full_len, nominal, 0);
            let lean = order_in_scratch(angle, full_len * 3 / 4, nominal, full_len);
            match (&full, &lean) {
                (Ok((f, fv)), Ok((l, lv))) => {
                    assert_eq!((f.segments, f.cost.to_bits()), (l.segments, l.cost.to_bits()));
                    assert_eq!(fv, lv, "angle {angle}, full scratch {full_len} words");
                    both_ordered += 1;
                }
                (Ok(_), Err(e)) => assert_eq!(e.buffer, Buffer::Scratch, "{e}"),
                (Err(_), Ok(_)) => {
                    panic!("angle {angle}, full scratch {full_len}: only the lean one ordered")
                }
                (Err(_), Err(_)) => full_failed += 1,
            }
        }
    }
    // both sides of the rule were met
    assert!(both_ordered > 0 && full_failed > 0, "{both_ordered} ordered, {full_failed} failed");
}
