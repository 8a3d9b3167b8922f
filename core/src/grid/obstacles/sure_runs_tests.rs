//! Tests of the sure pixels as run-length rows: every row's scan answers as over the bit planes
//! (either plane as runs, the other as bits too: the grown radius's), every clearance test
//! answers as the exact one, and too few words are a capacity error.

extern crate std;
use super::super::sure::{coarse_words, Row};
use super::super::sure_tests::{rooms, same_free_intervals, segments, sure_of};
use super::super::tests::{build, Rng};
use super::super::*;
use super::{sure_run_words, SureRuns};
use crate::grid::bitplane::plane_words;
use crate::grid::runrows::Plane;
use std::vec;
use std::vec::Vec;

/// The sure pixels of `plane` at `r` as run-length rows, in `words` (sized to their runs).
fn runs_of<'a>(plane: &BitPlane, r: f32, words: &'a mut Vec<u64>) -> SurePixels<'a> {
    let (w, h) = (plane.width(), plane.height());
    let counted = {
        let mut bits = Vec::new();
        sure_of(plane, r, &mut bits).runs()
    };
    words.resize(sure_run_words(w, h, counted), 0);
    let mut temp = vec![u64::MAX; plane_words(w, h)];
    let sure = SurePixels::build_runs(plane, r, words, &mut temp).unwrap();
    assert_eq!(sure.runs(), counted);
    sure
}

#[test]
fn run_rows_scan_every_row_as_the_bits() {
    // widths across word boundaries; radii whose planes have many runs and none
    for (w, h, seed, r) in
        [(70usize, 52usize, 3u64, 8.5f32), (130, 40, 5, 2.75), (129, 33, 7, 4.3), (64, 30, 9, 0.5)]
    {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut bw, mut rw) = (Vec::new(), Vec::new());
        let bits = sure_of(&plane, r, &mut bw);
        let runs = runs_of(&plane, r, &mut rw);
        assert_eq!(runs.coarse.words(), bits.coarse.words(), "coarse, r {r}");
        assert!(matches!((runs.clear, runs.blocked), (Plane::Runs(_), Plane::Runs(_))));
        // no pixel is both (the run scan relies on it: a row all sure clear has none blocked)
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                assert!(!(bits.clear.get(x, y) && bits.blocked.get(x, y)), "{x},{y} r {r}");
            }
        }
        // one plane of each kind (the grown radius's sure pixels: clear bits, blocked runs)
        let mixed = [
            SurePixels::from_planes(bits.clear, runs.blocked, bits.coarse, r),
            SurePixels::from_planes(runs.clear, bits.blocked, bits.coarse, r),
        ];
        let mut kinds = [0usize; 3];
        for y in 0..h {
            for c0 in 0..w {
                for c1 in c0..w {
                    let want = bits.row_scan(y, c0, c1);
                    assert_eq!(runs.row_scan(y, c0, c1), want, "r {r} y {y} {c0}..={c1}");
                    for m in &mixed {
                        assert_eq!(m.row_scan(y, c0, c1), want, "mixed, r {r} y {y} {c0}..={c1}");
                    }
                    kinds[match want {
                        Row::Clear => 0,
                        Row::Blocked => 1,
                        Row::Open(..) => 2,
                    }] += 1;
                }
            }
        }
        assert!(kinds[0] > 0 && kinds[2] > 0 && (r < 1.0 || kinds[1] > 0), "r {r}: {kinds:?}");
    }
}

#[test]
fn run_rows_change_no_answer() {
    // every test with the run-length rows answers as the exact test, bit for bit, at the sure
    // pixels' radius, at the lane cutting's, and at a grown radius (clear bits beside them)
    let (w, h) = (160usize, 120usize);
    for (seed, r, grow) in [(11u64, 8.5f32, 4.25f32), (13, 3.5, 1.75)] {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs, mut rw) = (Vec::new(), Vec::new(), Vec::new());
        let exact = build(&plane, &mut idx, &mut runs);
        let fast = exact.with_sure(runs_of(&plane, r, &mut rw));
        let rg = r + grow;
        let (mut cw, mut coarse) = (vec![0u64; plane_words(w, h)], vec![0u64; coarse_words(w, h)]);
        let grown = fast.with_grown_sure(rg, &mut cw, &mut coarse).unwrap();
        let mut rng = Rng(seed);
        let (mut clear, mut blocked) = (0, 0);
        for (a, b) in segments(w, h, &mut rng) {
            let c = exact.segment_clear(a, b, r);
            assert_eq!(fast.segment_clear(a, b, r), c, "{a:?} {b:?}");
            assert_eq!(fast.point_clear(a, r), exact.point_clear(a, r), "{a:?}");
            let (x0, y0) = (a.x.min(b.x), a.y.min(b.y));
            let (x1, y1) = (x0.max(a.x.max(b.x).min(x0 + 9.0)), y0.max(a.y.max(b.y).min(y0 + 9.0)));
            assert_eq!(fast.box_clear(x0, y0, x1, y1, r), exact.box_clear(x0, y0, x1, y1, r));
            let cg = exact.segment_clear(a, b, rg);
            assert_eq!(grown.segment_clear(a, b, rg), cg, "grown {a:?} {b:?}");
            clear += usize::from(c) + usize::from(cg);
            blocked += usize::from(!c) + usize::from(!cg);
        }
        assert!(clear > 100 && blocked > 100, "r {r}: {clear} clear, {blocked} blocked");
        same_free_intervals(&exact, &fast, &mut rng, (w, h), r, 200);
    }
}

#[test]
fn fewer_words_than_the_runs_are_a_capacity_error() {
    let (w, h, r) = (90usize, 64usize, 6.5f32);
    let words = rooms(w, h, 19);
    let plane = BitPlane::new(w, h, &words).unwrap();
    let mut bits = Vec::new();
    let counted = sure_of(&plane, r, &mut bits).runs();
    let mut temp = vec![0u64; plane_words(w, h)];
    // short of the clear plane's runs, of the blocked plane's, of the coarse plane
    let short_clear = SureRuns { clear: counted.clear - 2, ..counted };
    let short_blocked = SureRuns { blocked: counted.blocked - 2, ..counted };
    for short in [short_clear, short_blocked] {
        let mut store = vec![0u64; sure_run_words(w, h, short)];
        let e = SurePixels::build_runs(&plane, r, &mut store, &mut temp).unwrap_err();
        assert_eq!((e.buffer, e.capacity), (Buffer::SurePlanes, store.len()), "{short:?}");
        assert_eq!(e.needed, sure_run_words(w, h, counted), "{short:?}");
    }
    let mut store = vec![0u64; coarse_words(w, h) - 1];
    let e = SurePixels::build_runs(&plane, r, &mut store, &mut temp).unwrap_err();
    assert_eq!(e.buffer, Buffer::SurePlanes);
    // the temporary plane too small
    let mut store = vec![0u64; sure_run_words(w, h, counted)];
    let mut small = vec![0u64; plane_words(w, h) - 1];
    let e = SurePixels::build_runs(&plane, r, &mut store, &mut small).unwrap_err();
    assert_eq!(e.buffer, Buffer::CoverPlane);
    assert!(SurePixels::build_runs(&plane, r, &mut store, &mut temp).is_ok());
}
