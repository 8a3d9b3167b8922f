//! What a plan used of each region of its workspace and of the waypoint buffer, measured on
//! the target the way the stack is ([`crate::stack`]): everything painted before the plan, and
//! after it the highest byte that no longer holds the paint. `Workspace::new` zeroes the item
//! and visit regions itself (a valid value of each): there the highest non-zero byte counts, a
//! lower bound (an item written as all zeros at the very end would not count).

use core::mem::size_of;

use isoc_core::error::Buffer;
use isoc_core::geometry::Point;
use isoc_core::plan::{LegKind, Waypoint};
use isoc_core::workspace::WorkspaceLayout;

/// The arena's paint.
pub const PAINT: u64 = 0xA5A5_5A5A_C3C3_3C3C;

/// The waypoint buffer's paint: a waypoint no plan writes (its `x` is a NaN).
pub const PAINTED_WAYPOINT: Waypoint =
    Waypoint { p: Point::new(f32::from_bits(0x7FA5_A5A5), 0.0), leg: LegKind::Main };

/// Paints the arena and the waypoint buffer (before the workspace is made over them).
pub fn paint(arena: &mut [u64], out: &mut [Waypoint]) {
    arena.fill(PAINT);
    out.fill(PAINTED_WAYPOINT);
}

/// `true` for the regions `Workspace::new` zeroes.
fn zeroed(buffer: Buffer) -> bool {
    matches!(buffer, Buffer::Items | Buffer::BoundaryPieces | Buffer::Visits | Buffer::SavedVisits)
}

/// Bytes of `buffer`'s region of `arena` (split by `layout`, as `Workspace::new` splits it:
/// the regions in order, each from an 8-byte boundary) a plan used: the high-water mark.
pub fn region_used(layout: &WorkspaceLayout, arena: &[u64], buffer: Buffer) -> usize {
    let paint = PAINT.to_le_bytes();
    let mut at = 0usize;
    for b in WorkspaceLayout::REGIONS {
        let n = layout.region_bytes(b);
        if b == buffer {
            let byte = |k: usize| arena[k / 8].to_le_bytes()[k % 8];
            let untouched =
                |k: usize| if zeroed(b) { byte(k) == 0 } else { byte(k) == paint[k % 8] };
            return (0..n).rev().find(|&i| !untouched(at + i)).map_or(0, |i| i + 1);
        }
        at += n.div_ceil(8) * 8;
    }
    0
}

/// Bytes of `out` a plan used: up to the last waypoint that is not the paint.
pub fn waypoint_bytes_used(out: &[Waypoint]) -> usize {
    let paint = PAINTED_WAYPOINT.p.x.to_bits();
    out.iter()
        .rposition(|w| w.p.x.to_bits() != paint)
        .map_or(0, |i| (i + 1) * size_of::<Waypoint>())
}
