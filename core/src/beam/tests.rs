//! Tests of the beam and the paper's three approaches.

extern crate std;
use core::f32::consts::PI;

use super::*;
use crate::grid::bitplane::{plane_words, BitPlaneMut};
use std::vec;

fn rect(w: usize, h: usize, f: impl Fn(i32, i32) -> bool) -> std::vec::Vec<u64> {
    let mut words = vec![0u64; plane_words(w, h)];
    let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            p.set(x, y, f(x, y));
        }
    }
    words
}

#[test]
fn beam_spans_region_extremes() {
    let (w, h) = (100, 60);
    let words = rect(w, h, |x, y| (10..90).contains(&x) && (10..50).contains(&y));
    let region = BitPlane::new(w, h, &words).unwrap();
    let mut buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&region, &mut buf);
    let beam = Beam::new(&ext, 0.0, 17.0);
    // extent 39 px (centres 10.5 .. 49.5): 3 gaps of 13 px
    assert_eq!(beam.lines, 4);
    assert!(beam.spacing <= 17.0 && beam.spacing > 12.9);
    let c = beam_cost(&region, &ext, &beam, 0.5);
    assert_eq!(c.segments, 4);
    assert!((c.gamma - 4.0 * 79.0).abs() < 2.5, "{c:?}");
}

#[test]
fn inertia_of_long_bar_is_its_axis() {
    let (w, h) = (200, 200);
    // a bar along the diagonal y = x
    let words = rect(w, h, |x, y| (x - y).abs() < 10 && (20..180).contains(&x));
    let region = BitPlane::new(w, h, &words).unwrap();
    let a = inertia_axis(&region);
    assert!((a - PI / 4.0).abs() < 0.02, "{a}");
    let words = rect(w, h, |x, y| (80..120).contains(&x) && (10..190).contains(&y));
    let region = BitPlane::new(w, h, &words).unwrap();
    assert!((inertia_axis(&region) - PI / 2.0).abs() < 0.02);
}

#[test]
fn quadrant_angles_cover_half_turn() {
    let deg = |a: f32| a * 180.0 / PI;
    assert!((deg(Quadrant::I.angle(1.0)) - 45.0).abs() < 1e-3);
    assert!((deg(Quadrant::II.angle(0.5)) - (180.0 - 26.565)).abs() < 1e-2);
    assert!((deg(Quadrant::III.angle(0.0)) - 90.0).abs() < 1e-3);
    assert!((deg(Quadrant::IV.angle(1.0)) - 135.0).abs() < 1e-3);
}

#[test]
fn searches_return_the_minimum_gamma() {
    let (w, h) = (160, 120);
    let words = rect(w, h, |x, y| {
        (5..155).contains(&x)
            && (5..115).contains(&y)
            && !((60..90).contains(&x) && (40..70).contains(&y))
    });
    let region = BitPlane::new(w, h, &words).unwrap();
    let mut buf = vec![RowSpan::default(); h];
    let ext = RowExtents::compute(&region, &mut buf);
    let (a, c) = exhaustive_search(&region, &ext, 17.0);
    assert!(c.segments >= 1);
    for i in 0..EXHAUSTIVE_STEPS {
        let t = PI * i as f32 / EXHAUSTIVE_STEPS as f32;
        let other = beam_cost(&region, &ext, &Beam::new(&ext, t, 17.0), 1.0);
        assert!(c.gamma <= other.gamma, "angle {a} beaten by {t}");
    }
    let (qa, g) = quadrant_search(&region, 17.0);
    assert!((0.0..PI).contains(&qa));
    for quad in Quadrant::ALL {
        for q in 0..=QUADRANT_SLOPES {
            assert!(g <= discrete_gamma(&region, quad, q, QUADRANT_SLOPES, 17.0));
        }
    }
}
