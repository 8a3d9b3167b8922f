//! What several crates' tests share, written once.
//!
//! [`Counting`]: the global allocator of the no-allocation proofs (the planner, the protocol's
//! hot paths, on-board planning). A test binary installs it and measures a closure with
//! [`counted`]:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: isoc_test_support::Counting = isoc_test_support::Counting;
//!
//! let (_, n) = isoc_test_support::counted(|| Box::new(7u64));
//! assert!(n >= 1, "the counter is live");
//! ```
//!
//! Such a binary runs with `harness = false`: the libtest harness allocates on its own threads
//! while a test runs, which the counter cannot tell from the measured code's.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Whether allocations are counted now.
static ARMED: AtomicBool = AtomicBool::new(false);
/// Allocations (and reallocations) counted since [`counted`] armed the counter.
static COUNT: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting every allocation and reallocation while armed. A
/// reallocation counts: growing a buffer is a trip to the heap like any other.
pub struct Counting;

impl Counting {
    fn count() {
        if ARMED.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only
// atomics, never the heap.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        Self::count();
        // SAFETY: forwarded unchanged (the caller upholds `alloc`'s contract).
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        Self::count();
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        Self::count();
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Run `f` with the counter armed: its result and the allocations it made. Meaningful only
/// in a binary whose global allocator is [`Counting`] (else the count is always 0: check it
/// with a negative control, an allocation the counter must see).
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.store(0, Ordering::SeqCst);
    ARMED.store(true, Ordering::SeqCst);
    let r = f();
    ARMED.store(false, Ordering::SeqCst);
    (r, COUNT.load(Ordering::SeqCst))
}
