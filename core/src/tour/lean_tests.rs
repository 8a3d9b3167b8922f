//! The nominal cost cache emulated in fewer slots (`costs.rs`, "A table smaller than its slot
//! count"): lookup for lookup the two-word table it stands for, orders the nominal scratch's,
//! and a capacity error, never another order, when its keys outgrow it.

extern crate std;

use super::costs::sparse_cache_words;
use super::tests::{beam, model_lookup, wall_cost, Rng};
use super::*;
use std::vec;
use std::vec::Vec;

fn segments(n: usize) -> Vec<Item> {
    (0..n)
        .map(|k| {
            let y = k as f32 * 3.0;
            Item::wall(Point::new(0.0, y), Point::new(50.0 + (k % 7) as f32, y + 1.0))
        })
        .collect()
}

#[test]
fn emulated_cache_hits_and_misses_as_two_word_slots() {
    // nominal tables of 1 024 and 4 096 slots in a half and a quarter of their slots; keys of
    // 20 and 24 bits
    for (n, rest, share) in [(300usize, 2 * 1024 + 7, 2usize), (2100, 8 * 1024, 4)] {
        let e = n_ends(n);
        let segs = segments(n);
        let ends = Ends { segs: &segs, start: Point::new(-5.0, -5.0), e };
        let slots = cache_slots_for(n, rest);
        let physical = slots / share;
        let words = sparse_cache_words(physical, e).unwrap();
        assert!(words < cache_words(slots, e), "fewer words than the compact table");
        let mut scratch = vec![0u32; words];
        let extra = rest - words;
        let mut model = vec![0u32; 2 * slots];
        let mut link = |p: Point, q: Point| p.dist(q);
        let mut c = Costs::new(ends, &mut link, &mut scratch, extra, usize::MAX).unwrap();
        assert_eq!(c.slots(), slots, "the nominal slot count");
        let mut rng = Rng(n as u64);
        let (mut misses, mut lookups) = (0usize, 0usize);
        while c.short_of().is_none() {
            // pairs from a window, so that many repeat and probe runs fill and evict
            let i = (rng.next() % e as u64) as u32;
            let j = ((i as u64 + rng.next() % 40) % e as u64) as u32;
            if i == j {
                continue;
            }
            let before = c.calls;
            let v = c.cost(i, j);
            let link_ij = || ends.pt(i.min(j)).dist(ends.pt(i.max(j)));
            let (hit, want) = model_lookup(&mut model, e as u32, i, j, link_ij);
            if c.short_of().is_some() {
                break; // this key found no physical slot: the cache is given up
            }
            assert_eq!(c.calls == before, hit, "pair ({i}, {j})");
            assert_eq!(v.to_bits(), want.to_bits());
            misses += usize::from(!hit);
            lookups += 1;
            assert!(lookups < 100 * slots, "the keys never outgrow the physical slots");
        }
        assert!(misses >= physical - 1, "every physical slot was filled ({misses} misses)");
        assert!(lookups > misses, "some lookups hit ({lookups} lookups)");
        assert_eq!(c.short_of(), Some(cache_words(slots, e)), "the compact table's words");
    }
}

#[test]
fn an_order_in_a_lean_scratch_is_the_nominal_scratchs_or_a_capacity_error() {
    // every segment count in what `order_scratch_words_lean` gives orders as in the nominal
    // scratch (the same visits, total and link calls) or fails with the scratch's capacity
    // error (its keys outgrew the emulated slots), never another order; a scratch with the
    // fewest emulated slots fails so
    let mut rng = Rng(23);
    let all = beam(&mut rng, 60, 10.0, 400.0);
    let walls = [(200.0, 50.0, 400.0)];
    let nominal = order_scratch_words(all.len() + all.len() / 2);
    let within = order_scratch_words_within(all.len(), nominal);
    let lean = order_scratch_words_lean(all.len(), nominal);
    assert!(lean < within, "{lean} of {within} words");
    let start = Point::new(0.0, 0.0);
    let go = |segs: &[Item], scratch: &mut [u32]| {
        let mut calls = 0u32;
        let mut cost = |p: Point, q: Point| {
            calls += 1;
            wall_cost(&walls, p, q)
        };
        let mut out = vec![Visit::new(0, false); segs.len()];
        let total = order_in(segs, start, &mut cost, scratch, nominal, &mut out, Mode::Build);
        total.map(|t| (t.to_bits(), out, calls))
    };
    let short = |e: CapacityError, capacity: usize| {
        assert_eq!(e.buffer, Buffer::Scratch);
        assert_eq!(e.capacity, capacity);
        assert!(e.needed > capacity && e.needed <= within, "{e:?}");
    };
    let mut same = 0; // orders in the emulated table
    for n in [3, all.len() / 8, all.len() / 5, all.len() / 2, all.len()] {
        let segs = &all[..n];
        let wide = go(segs, &mut vec![0u32; nominal]).unwrap();
        // the compact table does not fit: the order runs in the emulated one
        let slots = cache_slots_for(n, nominal - fixed_words(n));
        let emulated = fixed_words(n) + cache_words(slots, n_ends(n)) > lean;
        match go(segs, &mut vec![0u32; lean]) {
            Ok(got) => {
                assert_eq!(got, wide, "{n} segments");
                same += usize::from(emulated);
            }
            Err(e) => short(e, lean),
        }
    }
    assert!(same > 0, "no order in the emulated table came out");
    let n = all.len();
    let fewest = fixed_words(n) + sparse_cache_words(MIN_CACHE_SLOTS, n_ends(n)).unwrap();
    match go(&all, &mut vec![0u32; fewest]) {
        Err(e) => short(e, fewest),
        Ok(_) => panic!("{MIN_CACHE_SLOTS} emulated slots held every key of {n} segments"),
    }
}
