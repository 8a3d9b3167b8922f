//! Tests of the sure pixels at a grown radius: the planes are those [`SurePixels::build`] makes
//! at that radius (clear and coarse, bit for bit), and every test answers with them as the exact
//! tests do.

extern crate std;
use super::super::sure::coarse_words;
use super::super::sure_tests::{rooms, segments, sure_of};
use super::super::tests::{build, Rng};
use super::super::*;
use crate::grid::bitplane::plane_words;
use crate::grid::runrows::Plane;
use std::vec;
use std::vec::Vec;

/// The planes from the runs equal the planes from the free plane at the grown radius.
#[test]
fn grown_planes_are_the_sure_planes_of_their_radius() {
    for (w, h, seed, r, grow) in
        [(90usize, 64usize, 11u64, 8.5f32, 4.25f32), (130, 70, 3, 3.5, 8.0), (64, 48, 5, 6.05, 0.0)]
    {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs, mut sw, mut gw) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let own = build(&plane, &mut idx, &mut runs).with_sure(sure_of(&plane, r, &mut sw));
        let want = sure_of(&plane, r + grow, &mut gw);
        let mut cw = vec![0u64; plane_words(w, h)];
        let mut coarse = vec![0u64; coarse_words(w, h)];
        let grown = own.with_grown_sure(r + grow, &mut cw, &mut coarse).unwrap();
        let got = grown.sure.unwrap();
        let bits = |p: Plane<'_>| match p {
            Plane::Bits(b) => b.words().to_vec(),
            Plane::Runs(_) => panic!("run-length rows"),
        };
        assert_eq!(bits(got.clear), bits(want.clear), "clear, r {r} + {grow}");
        assert_eq!(got.coarse.words(), want.coarse.words(), "coarse, r {r} + {grow}");
        assert_eq!(got.radius(), want.radius());
        // the blocked plane is the own radius's: within the grown one's
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                assert!(!got.blocked.get(x, y) || want.blocked.get(x, y), "blocked {x},{y}");
            }
        }
    }
}

/// A grown radius below the own one, beyond the discs, or a plane too small: no grown sure
/// pixels.
#[test]
fn grown_sure_needs_a_larger_radius_and_room() {
    let (w, h) = (70usize, 52usize);
    let words = rooms(w, h, 7);
    let plane = BitPlane::new(w, h, &words).unwrap();
    let (mut idx, mut runs, mut sw) = (Vec::new(), Vec::new(), Vec::new());
    let exact = build(&plane, &mut idx, &mut runs);
    let mut cw = vec![0u64; plane_words(w, h)];
    assert!(exact.with_grown_sure(9.0, &mut cw, &mut []).is_none(), "no own sure pixels");
    let own = exact.with_sure(sure_of(&plane, 6.0, &mut sw));
    assert!(own.with_grown_sure(5.0, &mut cw, &mut []).is_none(), "a smaller radius");
    let mut short = vec![0u64; plane_words(w, h) - 1];
    assert!(own.with_grown_sure(9.0, &mut short, &mut []).is_none(), "a plane too small");
    // without the coarse plane's words: planes without it, the same answers
    assert!(own.with_grown_sure(9.0, &mut cw, &mut []).is_some());
    // beyond the largest disc (a disc cut to the limit would call pixels sure clear that are
    // not): none, and the lanes are measured run by run
    let beyond = crate::grid::morph::MAX_RADIUS_PX;
    assert!(own.with_grown_sure(beyond, &mut cw, &mut []).is_none(), "beyond the discs");
}

/// `segment_clear`, `point_clear` and `free_intervals` answer at the grown radius (and at the
/// lane cutting's, a thousandth more) as the exact tests do, bit for bit, with and without the
/// coarse plane.
#[test]
fn grown_sure_changes_no_answer() {
    // a map large enough for segments clear of the grown radius too
    let (w, h) = (160usize, 120usize);
    for (seed, r, grow) in [(11u64, 8.5f32, 4.25f32), (13, 3.5, 1.75), (17, 4.05, 2.5)] {
        let words = rooms(w, h, seed);
        let plane = BitPlane::new(w, h, &words).unwrap();
        let (mut idx, mut runs, mut sw) = (Vec::new(), Vec::new(), Vec::new());
        let exact = build(&plane, &mut idx, &mut runs);
        let own = exact.with_sure(sure_of(&plane, r, &mut sw));
        let rg = r + grow;
        let mut cw = vec![0u64; plane_words(w, h)];
        let mut coarse = vec![0u64; coarse_words(w, h)];
        let mut cw2 = vec![0u64; plane_words(w, h)];
        let with_coarse = own.with_grown_sure(rg, &mut cw, &mut coarse).unwrap();
        let without = own.with_grown_sure(rg, &mut cw2, &mut []).unwrap();
        let mut rng = Rng(seed);
        let (mut clear, mut blocked) = (0, 0);
        for (a, b) in segments(w, h, &mut rng) {
            let want = exact.segment_clear(a, b, rg);
            for fast in [&with_coarse, &without] {
                assert_eq!(fast.segment_clear(a, b, rg), want, "{a:?} {b:?}");
                assert_eq!(fast.point_clear(a, rg), exact.point_clear(a, rg), "{a:?}");
            }
            clear += usize::from(want);
            blocked += usize::from(!want);
        }
        // both answers among them
        assert!(clear > 20 && blocked > 20, "r {rg}: {clear} clear, {blocked} blocked");
        for _ in 0..300 {
            let ang = rng.unit() * core::f64::consts::PI;
            let u = (libm::cos(ang), libm::sin(ang));
            let origin = (rng.unit() * w as f64, rng.unit() * h as f64);
            let rl = f64::from(rg) + 1e-3;
            let mut want = Vec::new();
            let mut scratch = [[0.0; 2]; PIECE_INTERVALS];
            let s = &mut scratch;
            exact.free_intervals(s, origin, u, -150.0, 150.0, rl, |a, b| want.push((a, b)));
            for fast in [&with_coarse, &without] {
                let mut got = Vec::new();
                fast.free_intervals(s, origin, u, -150.0, 150.0, rl, |a, b| got.push((a, b)));
                assert_eq!(got, want, "line {origin:?} {u:?}");
            }
        }
    }
}
