//! Proves the planning path allocates nothing: a counting global allocator around a full plan
//! of a shipped map, after a negative control that shows the counter works.
//! (`harness = false`: the test harness itself allocates on other threads.)

use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::plan::{plan, Approach, PlanParams, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use isoc_test_support::counted;

#[global_allocator]
static GLOBAL: isoc_test_support::Counting = isoc_test_support::Counting;

fn main() {
    // negative control: the counter sees an allocation
    let (b, n) = counted(|| Box::new(7u64));
    assert_eq!(*b, 7);
    assert!(n >= 1, "counting allocator is not live");

    // 03_001 with every approach; 02_001 with `auto`, where BCDC's plans are built in full and
    // BCDC's lanes lapped win as the runner-up (pruned; its path kept
    // in the output, or built again where it does not fit)
    let runs: [(&str, &[Approach]); 2] = [
        (
            "03_001__640x640.png",
            &[Approach::Auto, Approach::Exhaustive, Approach::Quadrant, Approach::Inertia],
        ),
        ("02_001__120x222.png", &[Approach::Auto]),
    ];
    for (name, approaches) in runs {
        let path = format!("{}/../maps/{name}", env!("CARGO_MANIFEST_DIR"));
        let img = image::open(&path).expect("map").to_luma8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut words = vec![0u64; plane_words(w, h)];
        {
            let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
            for (x, y, px) in img.enumerate_pixels() {
                p.set(x as i32, y as i32, px.0[0] >= 128);
            }
        }
        let layout = WorkspaceLayout::for_map(w, h, 17.0);
        let mut arena = vec![0u64; layout.arena_words()];
        let mut out = vec![Waypoint::default(); layout.max_waypoints];
        for &approach in approaches {
            let map = BitPlane::new(w, h, &words).unwrap();
            let mut ws = Workspace::new(&layout, &mut arena).unwrap();
            let params = PlanParams { approach, ..PlanParams::default() };
            let (res, n) = counted(|| plan(&map, &params, &mut ws, &mut out));
            let s = res.expect("plan");
            assert!(s.waypoints > 100);
            assert_eq!(n, 0, "{name}: {} allocated {n} times while planning", approach.name());
            println!(
                "no_alloc: {name} {} planned {} waypoints with 0 allocations",
                approach.name(),
                s.waypoints
            );
        }
    }
    println!("1 passed, 0 failed");
}
