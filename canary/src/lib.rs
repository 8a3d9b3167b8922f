//! no_std canary: a static library that plans a small map from static memory and encodes a
//! Khepera III command, with its own panic handler and no global allocator. If `isoc-core` or
//! `khepera-protocol` pulled in `std`, the link would fail on a duplicate `panic_impl`; if they
//! pulled in `alloc`, on a missing global allocator.
#![no_std]

use core::panic::PanicInfo;

use isoc_core::grid::bitplane::{plane_words, BitPlane};
use isoc_core::geometry::Point;
use isoc_core::plan::{plan, PlanParams, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use khepera_protocol as _;

const SIDE: usize = 64;
const LAYOUT: WorkspaceLayout = WorkspaceLayout::for_map(SIDE, SIDE, 8.0);
const NO_WAYPOINT: Waypoint = Waypoint { p: Point::new(0.0, 0.0), leg: isoc_core::plan::LegKind::Main };

/// Plans an empty 64 x 64 room for an 8 px robot from caller memory; returns the path length
/// in pixels, or -1 on error.
///
/// # Safety
/// Not reentrant: uses static buffers.
#[no_mangle]
pub unsafe extern "C" fn isoc_canary_plan() -> f32 {
    static mut MAP: [u64; plane_words(SIDE, SIDE)] = [u64::MAX; plane_words(SIDE, SIDE)];
    static mut ARENA: [u64; LAYOUT.arena_words()] = [0; LAYOUT.arena_words()];
    static mut OUT: [Waypoint; LAYOUT.max_waypoints] = [NO_WAYPOINT; LAYOUT.max_waypoints];
    // SAFETY: single-threaded canary, the statics are only borrowed here.
    let (map, arena, out) = unsafe {
        (
            &*core::ptr::addr_of!(MAP),
            &mut *core::ptr::addr_of_mut!(ARENA),
            &mut *core::ptr::addr_of_mut!(OUT),
        )
    };
    let Some(map) = BitPlane::new(SIDE, SIDE, map) else { return -1.0 };
    let Ok(mut ws) = Workspace::new(&LAYOUT, arena) else { return -1.0 };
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
