//! The stack's high-water mark, measured by painting: every word between the stack's end
//! (cortex-m-rt's `_stack_end`, the lowest address it may reach) and a little below the current
//! stack pointer is filled with [`PAINT`] before the work; afterwards the lowest word that no
//! longer holds it marks the deepest the stack went. A word the program happened to write with
//! the paint value would hide at most itself, so the figure is exact to within 4 bytes.

/// The paint.
pub const PAINT: u32 = 0x5AC5_5AC5;

/// Bytes below the stack pointer left unpainted (the painting function's own frame).
const HEADROOM: usize = 256;

extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
}

/// The stack region: `(lowest address, top)`.
pub fn region() -> (usize, usize) {
    // Linker symbols: only their addresses are taken.
    (core::ptr::addr_of!(_stack_end) as usize, core::ptr::addr_of!(_stack_start) as usize)
}

/// Bytes of the stack region.
pub fn size() -> usize {
    let (lo, hi) = region();
    hi - lo
}

/// Paints the free part of the stack (call once, early, from a shallow frame).
#[inline(never)]
pub fn paint() {
    let (lo, _) = region();
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = lo;
    while p + 4 <= sp - HEADROOM {
        // SAFETY: below the stack pointer, inside the stack region: nobody's memory yet.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Bytes of stack used so far (from the top to the lowest word no longer painted).
pub fn high_water() -> usize {
    let (lo, hi) = region();
    let mut p = lo;
    // SAFETY: reads inside the stack region.
    while p < hi && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    hi - p
}

/// `true` when the paint is gone down to the region's end: the stack may have overflowed it.
pub fn exhausted() -> bool {
    high_water() >= size()
}
