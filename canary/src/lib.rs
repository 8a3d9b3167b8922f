//! no_std canary: a static library that plans a small map from static memory and encodes a
//! Khepera III command, with its own panic handler and no global allocator. If `isoc-core` or
//! `khepera-protocol` pulled in `std`, the link would fail on a duplicate `panic_impl`; if they
//! pulled in `alloc`, on a missing global allocator.
#![no_std]

use core::panic::PanicInfo;

use isoc_core::grid::bitplane::{plane_words, BitPlane};
use isoc_core::geometry::Point;
use isoc_core::plan::{plan, PlanParams, Waypoint};
use isoc_core::tour::{End, Item, ItemKind, Visit};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use khepera_protocol as _;

const SIDE: usize = 64;
const LAYOUT: WorkspaceLayout = WorkspaceLayout::for_map(SIDE, SIDE, 8.0);
const NO_SEGMENT: Item = Item { a: Point::new(0.0, 0.0), b: Point::new(0.0, 0.0), line: 0, kind: ItemKind::Lane };
const NO_WAYPOINT: Waypoint = Waypoint { p: Point::new(0.0, 0.0), leg: isoc_core::plan::LegKind::Main };

/// Plans an empty 64 x 64 room for an 8 px robot from caller memory; returns the path length
/// in pixels, or -1 on error.
///
/// # Safety
/// Not reentrant: uses static buffers.
#[no_mangle]
pub unsafe extern "C" fn isoc_canary_plan() -> f32 {
    static mut MAP: [u64; plane_words(SIDE, SIDE)] = [u64::MAX; plane_words(SIDE, SIDE)];
    static mut WORDS: [u64; LAYOUT.words] = [0; LAYOUT.words];
    static mut SEGS: [Item; LAYOUT.segments] = [NO_SEGMENT; LAYOUT.segments];
    static mut VISITS: [Visit; LAYOUT.segments] = [Visit { segment: 0, entry: End::A }; LAYOUT.segments];
    static mut INTS: [u32; LAYOUT.ints] = [0; LAYOUT.ints];
    static mut OUT: [Waypoint; LAYOUT.max_waypoints] = [NO_WAYPOINT; LAYOUT.max_waypoints];
    // SAFETY: single-threaded canary, the statics are only borrowed here.
    let (map, words, segs, visits, ints, out) = unsafe {
        (
            &*core::ptr::addr_of!(MAP),
            &mut *core::ptr::addr_of_mut!(WORDS),
            &mut *core::ptr::addr_of_mut!(SEGS),
            &mut *core::ptr::addr_of_mut!(VISITS),
            &mut *core::ptr::addr_of_mut!(INTS),
            &mut *core::ptr::addr_of_mut!(OUT),
        )
    };
    let Some(map) = BitPlane::new(SIDE, SIDE, map) else { return -1.0 };
    let Ok(mut ws) = Workspace::new(&LAYOUT, words, segs, visits, ints) else { return -1.0 };
    let params = PlanParams { robot_width_px: 8.0, ..PlanParams::default() };
    match plan(&map, &params, &mut ws, out) {
        Ok(s) => s.stats.length_px,
        Err(_) => -1.0,
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
