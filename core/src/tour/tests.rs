//! Tests of the visiting order.

extern crate std;
use super::*;
use std::collections::HashSet;
use std::vec;
use std::vec::Vec;

pub(super) struct Rng(pub(super) u64);
impl Rng {
    pub(super) fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
    }
}

fn euclid(p: Point, q: Point) -> f32 {
    p.dist(q)
}

/// Shortest path around vertical walls `(x, y0, y1)`: through the nearer end of the first
/// wall crossed (symmetric, never below Euclid).
pub(super) fn wall_cost(walls: &[(f32, f32, f32)], p: Point, q: Point) -> f32 {
    for &(x, y0, y1) in walls {
        if (p.x - x) * (q.x - x) < 0.0 {
            let t = (x - p.x) / (q.x - p.x);
            let y = p.y + (q.y - p.y) * t;
            if y >= y0 && y <= y1 {
                let up = Point::new(x, y0 - 1.0);
                let down = Point::new(x, y1 + 1.0);
                return (p.dist(up) + up.dist(q)).min(p.dist(down) + down.dist(q));
            }
        }
    }
    p.dist(q)
}

fn run<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    cost: &mut F,
) -> (f32, Vec<Visit>) {
    let mut scratch = vec![0u32; order_scratch_words(segs.len())];
    let mut out = vec![Visit::new(0, false); segs.len()];
    let total = order_segments(segs, start, cost, &mut scratch, &mut out).unwrap();
    (total, out)
}

/// Asserts every segment is visited once and the returned total matches the order.
fn check<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    visits: &[Visit],
    total: f32,
    cost: &mut F,
) {
    let mut seen = vec![false; segs.len()];
    for v in visits {
        assert!(!seen[v.segment as usize], "segment {} twice", v.segment);
        seen[v.segment as usize] = true;
    }
    assert!(seen.iter().all(|&s| s));
    let recomputed = aux_length(segs, start, visits, cost);
    assert!((recomputed - total).abs() <= 1e-3 * recomputed.max(1.0), "{recomputed} vs {total}");
}

fn ends_of(s: &Item, v: &Visit) -> (Point, Point) {
    s.ends(*v)
}

fn aux_length<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    visits: &[Visit],
    cost: &mut F,
) -> f32 {
    let mut cur = start;
    let mut total = 0.0f64;
    for v in visits {
        let (en, ex) = ends_of(&segs[v.segment as usize], v);
        total += f64::from(cost(cur, en));
        cur = ex;
    }
    total as f32
}

/// Reference greedy nearest neighbour with exact costs over all unvisited ends.
fn greedy_reference<F: FnMut(Point, Point) -> f32>(
    segs: &[Item],
    start: Point,
    cost: &mut F,
) -> f32 {
    let mut left: Vec<usize> = (0..segs.len()).collect();
    let mut cur = start;
    let mut total = 0.0f64;
    while !left.is_empty() {
        let mut best = (f32::MAX, 0, false);
        for (k, &i) in left.iter().enumerate() {
            for rev in [false, true] {
                let en = if rev { segs[i].b } else { segs[i].a };
                let c = cost(cur, en);
                if c < best.0 {
                    best = (c, k, rev);
                }
            }
        }
        let i = left.swap_remove(best.1);
        total += f64::from(best.0);
        cur = if best.2 { segs[i].a } else { segs[i].b };
    }
    total as f32
}

/// A beam-like set: `lines` horizontal lines `gap` apart over [0, width], each split into
/// 1 to 4 segments by random gaps (obstacles); input order shuffled.
pub(super) fn beam(rng: &mut Rng, lines: usize, gap: f32, width: f32) -> Vec<Item> {
    let mut segs = Vec::new();
    for k in 0..lines {
        let y = 10.0 + k as f32 * gap;
        let cuts = (rng.next() % 4) as usize;
        let mut xs = vec![0.0f32, width];
        for _ in 0..cuts {
            let x = rng.f(0.1 * width, 0.9 * width);
            xs.push(x);
            xs.push(x + rng.f(5.0, 0.15 * width));
        }
        xs.sort_by(f32::total_cmp);
        for pair in xs.chunks(2) {
            if pair[1] - pair[0] > 2.0 {
                let (a, b) = (Point::new(pair[0], y), Point::new(pair[1], y));
                segs.push(if rng.next() & 1 == 0 {
                    Item::lane(MainSegment { a, b, line: k as u32 })
                } else {
                    Item::lane(MainSegment { a: b, b: a, line: k as u32 })
                });
            }
        }
    }
    for i in (1..segs.len()).rev() {
        let j = (rng.next() % (i as u64 + 1)) as usize;
        segs.swap(i, j);
    }
    segs
}

fn random_segments(rng: &mut Rng, n: usize) -> Vec<Item> {
    (0..n)
        .map(|i| {
            let a = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
            let b = a.add(Point::new(rng.f(-40.0, 40.0), rng.f(-40.0, 40.0)));
            Item::lane(MainSegment { a, b, line: i as u32 })
        })
        .collect()
}

#[test]
fn parallel_beam_is_the_snake() {
    // 30 parallel segments 10 px apart, given out of order and in mixed directions.
    let mut rng = Rng(7);
    let mut segs: Vec<Item> = (0..30)
        .map(|k| {
            let (a, b) = (Point::new(0.0, 10.0 * k as f32), Point::new(200.0, 10.0 * k as f32));
            if k % 3 == 0 {
                Item::lane(MainSegment { a: b, b: a, line: k })
            } else {
                Item::lane(MainSegment { a, b, line: k })
            }
        })
        .collect();
    for i in (1..segs.len()).rev() {
        let j = (rng.next() % (i as u64 + 1)) as usize;
        segs.swap(i, j);
    }
    let start = Point::new(-5.0, 0.0);
    let (total, visits) = run(&segs, start, &mut euclid);
    check(&segs, start, &visits, total, &mut euclid);
    // Minimum: 5 px to the first end, then 29 rungs of 10 px.
    assert!((total - 295.0).abs() < 1e-3, "total {total}");
    let mut cur = start;
    for (k, v) in visits.iter().enumerate() {
        let s = &segs[v.segment as usize];
        assert_eq!(s.line, k as u32, "line order");
        let (en, ex) = ends_of(s, v);
        assert!((en.dist(cur) - if k == 0 { 5.0 } else { 10.0 }).abs() < 1e-3);
        // snake: even lines left to right, odd lines right to left
        assert_eq!(en.x < ex.x, (k & 1) == 0);
        cur = ex;
    }
}

#[test]
fn beats_greedy() {
    let mut rng = Rng(0xDEAD_BEEF);
    let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0), (500.0, 0.0, 260.0)];
    let mut sum_ours = 0.0f64;
    let mut sum_greedy = 0.0f64;
    for trial in 0..24 {
        let segs = match trial % 3 {
            0 => random_segments(&mut rng, 60 + 10 * trial),
            1 => beam(&mut rng, 40, 8.0, 600.0),
            _ => beam(&mut rng, 25, 15.0, 600.0),
        };
        let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 400.0));
        let with_walls = (trial & 1) == 1;
        let mut cost = |p: Point, q: Point| {
            if with_walls {
                wall_cost(&walls, p, q)
            } else {
                p.dist(q)
            }
        };
        let (ours, visits) = run(&segs, start, &mut cost);
        check(&segs, start, &visits, ours, &mut cost);
        let greedy = greedy_reference(&segs, start, &mut cost);
        assert!(ours <= greedy + 1e-2, "trial {trial}: ours {ours} > greedy {greedy}");
        sum_ours += f64::from(ours);
        sum_greedy += f64::from(greedy);
    }
    let gain = 1.0 - sum_ours / sum_greedy;
    std::println!("mean auxiliary length {:.1}% below greedy", 100.0 * gain);
    assert!(gain > 0.08, "only {:.1}% better than greedy", 100.0 * gain);
}

/// Exhaustive optimum of a small instance (every permutation and orientation).
fn brute_force<F: FnMut(Point, Point) -> f32>(segs: &[Item], start: Point, cost: &mut F) -> f32 {
    fn rec<F: FnMut(Point, Point) -> f32>(
        segs: &[Item],
        cur: Point,
        used: &mut Vec<bool>,
        acc: f32,
        best: &mut f32,
        cost: &mut F,
    ) {
        if acc >= *best {
            return;
        }
        if used.iter().all(|&u| u) {
            *best = acc;
            return;
        }
        for i in 0..segs.len() {
            if used[i] {
                continue;
            }
            used[i] = true;
            for (en, ex) in [(segs[i].a, segs[i].b), (segs[i].b, segs[i].a)] {
                rec(segs, ex, used, acc + cost(cur, en), best, cost);
            }
            used[i] = false;
        }
    }
    let mut best = f32::MAX;
    rec(segs, start, &mut vec![false; segs.len()], 0.0, &mut best, cost);
    best
}

/// On small instances the order is optimal or close to it.
#[test]
fn near_optimal_on_small_instances() {
    let mut rng = Rng(2024);
    let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
    let (mut sum_gap, mut worst, mut optimal) = (0.0f64, 0.0f32, 0);
    let trials = 40;
    for trial in 0..trials {
        let n = 5 + trial % 3;
        let segs = random_segments(&mut rng, n);
        let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
        let mut cost = |p: Point, q: Point| {
            if trial % 2 == 0 {
                p.dist(q)
            } else {
                wall_cost(&walls, p, q)
            }
        };
        let (ours, _) = run(&segs, start, &mut cost);
        let best = brute_force(&segs, start, &mut cost);
        assert!(ours >= best - 1e-2);
        let gap = ours / best - 1.0;
        sum_gap += f64::from(gap);
        worst = worst.max(gap);
        if gap < 1e-4 {
            optimal += 1;
        }
    }
    std::println!(
        "small instances: {optimal}/{trials} optimal, mean gap {:.2}%, worst {:.2}%",
        100.0 * sum_gap / f64::from(trials as u32),
        100.0 * worst
    );
    assert!(sum_gap / (trials as f64) < 0.02, "mean gap {}", sum_gap / trials as f64);
    assert!(optimal >= trials / 2, "{optimal} optimal");
}

#[test]
fn costs_are_cached() {
    let mut rng = Rng(99);
    let segs = beam(&mut rng, 40, 10.0, 500.0);
    let n = segs.len();
    let start = Point::new(0.0, 0.0);
    let mut asked: HashSet<(u32, u32, u32, u32)> = HashSet::new();
    let mut calls = 0usize;
    let mut dup = 0usize;
    let mut cost = |p: Point, q: Point| {
        calls += 1;
        let k = (p.x.to_bits(), p.y.to_bits(), q.x.to_bits(), q.y.to_bits());
        let r = (q.x.to_bits(), q.y.to_bits(), p.x.to_bits(), p.y.to_bits());
        if !asked.insert(k) || asked.contains(&r) && k != r {
            dup += 1;
        }
        p.dist(q)
    };
    // scratch with room for the grown cache: the cell tour prices many corner pairs, and
    // with the recommended scratch the table fills (which only costs repeated calls)
    let mut scratch = vec![0u32; order_scratch_words(CACHE_GROWTH * n)];
    let mut visits = vec![Visit::new(0, false); n];
    let total = order_segments(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
    assert_eq!(dup, 0, "a pair was priced twice");
    // Far fewer calls than pairs of ends ((2n+1)^2 / 2).
    assert!(calls < 30 * n, "{calls} calls for {n} segments");
    assert!(calls >= n, "every link of the result is priced");
    check(&segs, start, &visits, total, &mut euclid);
}

#[test]
fn scratch_sizes() {
    assert_eq!(order_scratch_words(500) * 4, 44_604);
    assert_eq!(order_scratch_words(1668) * 4, 159_604);
    assert_eq!(order_scratch_words(4000) * 4, 356_604);
    // 640 x 640's workspace: the order of its 1 112 item slots in the nominal scratch
    assert_eq!(order_scratch_words_within(1112, order_scratch_words(1668)) * 4, 135_000);
    assert!(order_min_scratch_words(500) < order_scratch_words(500));
    // A smaller cache still works (more repeated calls), down to the minimum.
    let mut rng = Rng(3);
    let segs = beam(&mut rng, 30, 10.0, 300.0);
    let start = Point::new(0.0, 0.0);
    let mut out = vec![Visit::new(0, false); segs.len()];
    let mut full = vec![0u32; order_scratch_words(segs.len())];
    let t_full = order_segments(&segs, start, &mut euclid, &mut full, &mut out).unwrap();
    let mut small = vec![0u32; order_min_scratch_words(segs.len())];
    let t_small = order_segments(&segs, start, &mut euclid, &mut small, &mut out).unwrap();
    check(&segs, start, &out, t_small, &mut euclid);
    assert!((t_small - t_full).abs() < 1e-3, "{t_small} vs {t_full}");
}

#[test]
fn errors_and_edge_cases() {
    let segs = [
        Item::lane(MainSegment { a: Point::new(0.0, 0.0), b: Point::new(10.0, 0.0), line: 0 }),
        Item::lane(MainSegment { a: Point::new(10.0, 5.0), b: Point::new(0.0, 5.0), line: 1 }),
    ];
    let start = Point::new(12.0, 0.0);
    let mut out = [Visit::new(9, false); 2];
    let mut small = vec![0u32; order_min_scratch_words(2) - 1];
    assert_eq!(
        order_segments(&segs, start, &mut euclid, &mut small, &mut out),
        Err(CapacityError {
            buffer: Buffer::Scratch,
            needed: order_min_scratch_words(2),
            capacity: order_min_scratch_words(2) - 1
        })
    );
    let mut scratch = vec![0u32; order_scratch_words(2)];
    assert_eq!(
        order_segments(&segs, start, &mut euclid, &mut scratch, &mut out[..1]),
        Err(CapacityError { buffer: Buffer::Visits, needed: 2, capacity: 1 })
    );
    assert_eq!(order_segments(&[], start, &mut euclid, &mut scratch, &mut []), Ok(0.0));
    let total = order_segments(&segs, start, &mut euclid, &mut scratch, &mut out).unwrap();
    // start (12,0) -> b of 0 (2 px), drive to (0,0), up to (0,5) = a... of segment 1 is
    // (10,5): enter at b (0,5): 5 px.
    assert!((total - 7.0).abs() < 1e-4, "{total}");
    assert_eq!(out[0], Visit::new(0, true));
    assert_eq!(out[1], Visit::new(1, true));
    // One segment, and degenerate (point) segments.
    let one =
        [Item::lane(MainSegment { a: Point::new(3.0, 4.0), b: Point::new(3.0, 4.0), line: 0 })];
    let mut o1 = [Visit::new(9, false)];
    let t = order_segments(&one, Point::new(0.0, 0.0), &mut euclid, &mut scratch, &mut o1);
    assert_eq!(t, Ok(5.0));
    assert_eq!(o1[0].segment, 0);
    // Unreachable pairs (infinite cost) are avoided when possible, never break the order.
    let mut inf =
        |p: Point, q: Point| if p.x > 11.0 || q.x > 11.0 { f32::INFINITY } else { p.dist(q) };
    let t = order_segments(&segs, start, &mut inf, &mut scratch, &mut out).unwrap();
    assert!((UNREACHABLE_COST..2.0 * UNREACHABLE_COST).contains(&t));
}

/// The grid neighbour lists hold the true nearest ends (brute force), also with duplicate
/// points and a degenerate (collinear) layout.
#[test]
fn neighbour_lists_are_exact() {
    let mut rng = Rng(5);
    for layout in 0..3 {
        let mut segs = random_segments(&mut rng, 150);
        if layout == 1 {
            for s in segs.iter_mut().take(40) {
                s.a = Point::new(100.0, 100.0); // many coincident ends
            }
        }
        if layout == 2 {
            for s in segs.iter_mut() {
                s.a.y = 50.0; // all on two horizontal lines
                s.b.y = 50.0 + (s.b.x as i32 % 2) as f32;
            }
        }
        let start = Point::new(300.0, 300.0);
        let ends = Ends { segs: &segs, start, e: 2 * segs.len() + 1 };
        let mut buf = vec![0u32; 2 * ends.e];
        let mut ids = vec![0u16; NEIGHBOURS * ends.e];
        build_neighbours(&ends, &mut buf, &mut ids);
        let neigh = Neighbours { ids: &ids };
        for q in 0..ends.e as u32 {
            let mate = if q == ends.start_id() { NONE } else { q ^ 1 };
            let mut all: Vec<f32> = (0..ends.e as u32)
                .filter(|&j| j != q && j != mate)
                .map(|j| ends.pt(q).dist2(ends.pt(j)))
                .collect();
            all.sort_by(f32::total_cmp);
            let row: Vec<u32> = neigh.of(q).collect();
            let got: Vec<f32> = row.iter().map(|&j| ends.pt(q).dist2(ends.pt(j))).collect();
            assert_eq!(&got[..], &all[..NEIGHBOURS], "layout {layout}, end {q}");
            let mut ids = row.to_vec();
            ids.sort();
            ids.dedup();
            assert_eq!(ids.len(), NEIGHBOURS, "duplicate neighbour");
        }
    }
}

/// Unreachable pairs, coincident ends and adversarial costs: the order stays valid and the
/// search terminates.
#[test]
fn adversarial_costs_terminate() {
    let mut rng = Rng(31);
    let mut segs = random_segments(&mut rng, 120);
    for s in segs.iter_mut().take(30) {
        s.a = Point::new(10.0, 10.0);
        s.b = Point::new(10.0, 10.0);
    }
    let start = Point::new(0.0, 0.0);
    let mut cost = |p: Point, q: Point| {
        let h = (p.x.to_bits() ^ q.x.to_bits().rotate_left(7) ^ q.y.to_bits()) % 5;
        match h {
            0 => f32::INFINITY,
            1 => f32::NAN,
            _ => p.dist(q) * (1.0 + h as f32),
        }
    };
    let (total, visits) = run(&segs, start, &mut cost);
    let mut seen = vec![false; segs.len()];
    for v in &visits {
        assert!(!core::mem::replace(&mut seen[v.segment as usize], true));
    }
    assert!(seen.iter().all(|&x| x));
    assert!(total.is_finite() && total > 0.0);
}

#[test]
fn quick_order_is_valid_and_near_the_thorough_one() {
    let mut rng = Rng(23);
    let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
    let mut cost = |p: Point, q: Point| wall_cost(&walls, p, q);
    let (mut quick_sum, mut full_sum) = (0.0, 0.0);
    for trial in 0..6 {
        let segs = if trial % 2 == 0 {
            beam(&mut rng, 30, 10.0, 500.0)
        } else {
            random_segments(&mut rng, 80)
        };
        let n = segs.len();
        let start = Point::new(0.0, 0.0);
        let mut scratch = vec![0u32; order_scratch_words(n)];
        let mut visits = vec![Visit::new(0, false); n];
        let quick =
            order_segments_quick(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
        check(&segs, start, &visits, quick, &mut cost);
        let full = order_segments(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
        check(&segs, start, &visits, full, &mut cost);
        quick_sum += quick;
        full_sum += full;
    }
    // the search phases pay for themselves, and the quick order is still a good one
    assert!(full_sum <= quick_sum, "{full_sum} vs {quick_sum}");
    assert!(quick_sum <= 1.1 * full_sum, "{full_sum} vs {quick_sum}");
}

#[test]
fn improve_order_improves_a_given_order() {
    let mut rng = Rng(11);
    let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
    let mut cost = |p: Point, q: Point| wall_cost(&walls, p, q);
    for trial in 0..6 {
        let segs = if trial % 2 == 0 {
            beam(&mut rng, 30, 10.0, 500.0)
        } else {
            random_segments(&mut rng, 80)
        };
        let n = segs.len();
        let start = Point::new(0.0, 0.0);
        // Input order: as given, every other segment reversed (a poor tour).
        let mut visits: Vec<Visit> = (0..n as u32).map(|i| Visit::new(i, i % 2 == 1)).collect();
        let before = aux_length(&segs, start, &visits, &mut cost);
        let mut scratch = vec![0u32; order_scratch_words(n)];
        let after = improve_order(&segs, start, &mut cost, &mut scratch, &mut visits).unwrap();
        check(&segs, start, &visits, after, &mut cost);
        assert!(after < 0.8 * before, "trial {trial}: {before} -> {after}");
    }
    // Not a permutation: built from scratch instead (still valid, no panic).
    let segs = beam(&mut rng, 10, 10.0, 200.0);
    let mut visits = vec![Visit::new(0, false); segs.len()];
    let mut scratch = vec![0u32; order_scratch_words(segs.len())];
    let t = improve_order(&segs, Point::new(0.0, 0.0), &mut euclid, &mut scratch, &mut visits);
    check(&segs, Point::new(0.0, 0.0), &visits, t.unwrap(), &mut euclid);
}

/// Every size from 0 to 40 segments, beams and random sets, plain and walled costs, fresh
/// and improved orders: always a valid order whose total matches its links.
#[test]
fn every_small_size_is_valid() {
    let mut rng = Rng(123);
    let walls = [(150.0, 0.0, 200.0), (330.0, 120.0, 400.0)];
    for n in 0..=40usize {
        for variant in 0..4 {
            let segs = if variant < 2 {
                random_segments(&mut rng, n)
            } else {
                let mut b = beam(&mut rng, n.div_ceil(2).max(1), 9.0, 400.0);
                b.truncate(n);
                b
            };
            let n = segs.len();
            let start = Point::new(rng.f(0.0, 600.0), rng.f(0.0, 600.0));
            let mut cost = |p: Point, q: Point| {
                if variant % 2 == 0 {
                    p.dist(q)
                } else {
                    wall_cost(&walls, p, q)
                }
            };
            let (total, visits) = run(&segs, start, &mut cost);
            check(&segs, start, &visits, total, &mut cost);
            let mut again = visits.clone();
            again.reverse();
            let mut scratch = vec![0u32; order_min_scratch_words(n)];
            let t = improve_order(&segs, start, &mut cost, &mut scratch, &mut again).unwrap();
            check(&segs, start, &again, t, &mut cost);
        }
    }
}

/// Timing in thread CPU time (run with `--release --ignored --nocapture`).
#[test]
#[ignore]
fn timing() {
    let mut rng = Rng(4242);
    for (lines, gap, width) in [(200usize, 3.0f32, 640.0f32), (1600, 2.5, 4000.0)] {
        let segs = beam(&mut rng, lines, gap, width);
        let start = Point::new(0.0, 0.0);
        let mut calls = 0usize;
        let mut cost = |p: Point, q: Point| {
            calls += 1;
            p.dist(q)
        };
        // CPU time is accounted at scheduler ticks: repeat small cases for a stable mean.
        let reps = if segs.len() < 1000 { 20 } else { 2 };
        let t = crate::route::tests::cpu_ns();
        let (mut total, mut visits) = run(&segs, start, &mut cost);
        for _ in 1..reps {
            (total, visits) = run(&segs, start, &mut cost);
        }
        let dt = std::time::Duration::from_nanos(crate::route::tests::cpu_ns() - t) / reps;
        calls /= reps as usize;
        check(&segs, start, &visits, total, &mut euclid);
        let g = greedy_reference(&segs, start, &mut euclid);
        std::println!(
            "{} segments: {:?}, {} link_cost calls, aux {:.0} vs greedy {:.0} ({:.1}% less)",
            segs.len(),
            dt,
            calls,
            total,
            g,
            100.0 * (1.0 - total / g)
        );
    }
}

/// The two-word table the compact cache stands for (a key word and a value word a slot, the
/// same home slot and probe run): whether a lookup hits, and the value.
pub(super) fn model_lookup(
    table: &mut [u32],
    e: u32,
    i: u32,
    j: u32,
    link: impl Fn() -> f32,
) -> (bool, f32) {
    let (lo, hi) = if i < j { (i, j) } else { (j, i) };
    let key = lo * e + hi + 1;
    let slots = table.len() / 2;
    let home = (key.wrapping_mul(0x9E37_79B1) >> 7) as usize & (slots - 1);
    let mut free = None;
    for k in 0..MAX_PROBE.min(slots) {
        let s = (home + k) & (slots - 1);
        if table[2 * s] == key {
            return (true, f32::from_bits(table[2 * s + 1]));
        }
        if table[2 * s] == 0 {
            free = Some(s);
            break;
        }
    }
    let v = link();
    let s = free.unwrap_or(home);
    table[2 * s] = key;
    table[2 * s + 1] = v.to_bits();
    (false, v)
}

#[test]
fn compact_cache_hits_and_misses_as_two_word_slots() {
    // keys of 20 and 24 bits, and of 32 (the most segments); a small nominal table, so that
    // probe runs fill and evict
    for (n, rest) in [(300usize, 2 * 512 + 7), (2100, 4 * 1024), (MAX_ORDER_SEGMENTS, 4096)] {
        let e = n_ends(n);
        let segs: Vec<Item> = (0..n)
            .map(|k| {
                let y = k as f32 * 3.0;
                Item::wall(Point::new(0.0, y), Point::new(50.0 + (k % 7) as f32, y + 1.0))
            })
            .collect();
        let ends = Ends { segs: &segs, start: Point::new(-5.0, -5.0), e };
        let slots = cache_slots_for(n, rest);
        let mut model = vec![0u32; 2 * slots];
        let mut scratch = vec![0u32; cache_words(slots, e)];
        // a value word and the key's bits a slot, and a word of padding
        assert_eq!(scratch.len(), slots + slots * key_bits(e) as usize / 32 + 1);
        assert!(scratch.len() <= model.len() + 1);
        let extra = rest.saturating_sub(scratch.len());
        let mut link = |p: Point, q: Point| p.dist(q);
        let mut c = Costs::new(ends, &mut link, &mut scratch, extra, 0).unwrap();
        assert_eq!(c.slots(), slots);
        let mut rng = Rng(n as u64);
        let mut misses = 0;
        for _ in 0..20 * slots {
            // pairs from a window, so that many repeat
            let i = (rng.next() % e as u64) as u32;
            let j = ((i as u64 + rng.next() % 40) % e as u64) as u32;
            if i == j {
                continue;
            }
            let before = c.calls;
            let v = c.cost(i, j);
            let link_ij = || ends.pt(i.min(j)).dist(ends.pt(i.max(j)));
            let (hit, want) = model_lookup(&mut model, e as u32, i, j, link_ij);
            assert_eq!(c.calls == before, hit, "pair ({i}, {j})");
            assert_eq!(v.to_bits(), want.to_bits());
            misses += usize::from(!hit);
        }
        assert!(misses > slots, "the table was filled and evicted ({misses} misses)");
    }
}

#[test]
fn an_order_in_the_compact_scratch_is_the_nominal_scratchs() {
    // every segment count up to the largest takes what `order_scratch_words_within` gives, and
    // orders as in the nominal scratch (which, with its own length as nominal, has the same
    // slot count): the same visits, total and link calls
    let mut rng = Rng(17);
    let all = beam(&mut rng, 60, 10.0, 400.0);
    let walls = [(200.0, 50.0, 400.0)];
    let nominal = order_scratch_words(all.len() + all.len() / 2);
    let within = order_scratch_words_within(all.len(), nominal);
    assert!(within < nominal, "{within} of {nominal} words");
    for n in [3, all.len() / 5, all.len() / 2, all.len()] {
        let segs = &all[..n];
        let start = Point::new(0.0, 0.0);
        let go = |scratch: &mut [u32], nominal: usize| {
            let mut calls = 0u32;
            let mut cost = |p: Point, q: Point| {
                calls += 1;
                wall_cost(&walls, p, q)
            };
            let mut out = vec![Visit::new(0, false); n];
            let total =
                order_in(segs, start, &mut cost, scratch, nominal, &mut out, Mode::Build).unwrap();
            (total.to_bits(), out, calls)
        };
        let wide = go(&mut vec![0u32; nominal], nominal);
        let compact = go(&mut vec![0u32; within], nominal);
        assert_eq!(wide, compact, "{n} segments");
    }
}
