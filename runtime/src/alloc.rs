//! A counting global allocator: every tandem binary installs it, and the loop counts the
//! allocations made *inside a cycle* on the cycle's thread — tandem's own code apart from the
//! iceoryx2 transport calls (see [`transport`]). The exit summary reports them, and the
//! integration tests assert zero after warm-up for every process kind.
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: tandem_runtime::alloc::CountingAlloc = tandem_runtime::alloc::CountingAlloc;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static IN_CYCLE_ALLOCS: AtomicU64 = AtomicU64::new(0);
static TRANSPORT_ALLOCS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static IN_CYCLE: Cell<bool> = const { Cell::new(false) };
    static IN_TRANSPORT: Cell<bool> = const { Cell::new(false) };
    static THREAD_ALLOCS: Cell<u64> = const { Cell::new(0) };
}

/// System allocator that counts allocations made while the current thread is in a cycle.
pub struct CountingAlloc;

// SAFETY: delegates to the system allocator; the bookkeeping touches only a const-initialised
// thread-local Cell and an atomic, neither of which allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[inline]
fn note() {
    if IN_CYCLE.try_with(|c| c.get()).unwrap_or(false) {
        if IN_TRANSPORT.try_with(|c| c.get()).unwrap_or(false) {
            TRANSPORT_ALLOCS.fetch_add(1, Ordering::Relaxed);
        } else {
            IN_CYCLE_ALLOCS.fetch_add(1, Ordering::Relaxed);
            let _ = THREAD_ALLOCS.try_with(|n| n.set(n.get() + 1));
        }
    }
}

/// Runs `f` (an iceoryx2 call) with its allocations counted as *transport* allocations, apart
/// from tandem's own. iceoryx2 0.10 allocates one small block per loaned sample (the `Arc` of
/// its `ChunkMutSharedState`, created in `Publisher::loan_uninit`), and a subscriber allocates
/// when it connects to a newly appeared publisher; `tests/port_alloc.rs` pins the first figure
/// to exactly one per publish and the steady-state receive to zero, so a change shows up.
#[inline]
pub fn transport<R>(f: impl FnOnce() -> R) -> R {
    let _ = IN_TRANSPORT.try_with(|c| c.set(true));
    let r = f();
    let _ = IN_TRANSPORT.try_with(|c| c.set(false));
    r
}

/// Allocations made by iceoryx2 calls inside cycles (see [`transport`]).
pub fn transport_allocations() -> u64 {
    TRANSPORT_ALLOCS.load(Ordering::Relaxed)
}

/// Marks the current thread as inside (or outside) a cycle.
#[inline]
pub fn set_in_cycle(on: bool) {
    let _ = IN_CYCLE.try_with(|c| c.set(on));
}

/// Runs `f` as if it were a cycle and returns how many allocations *this thread* made in it
/// (iceoryx2 transport allocations excepted). Per-thread, so parallel tests don't interfere;
/// only meaningful with [`CountingAlloc`] installed as the global allocator.
///
/// ```ignore
/// let (_, n) = tandem_runtime::alloc::counted(|| plant.step(dt));
/// assert_eq!(n, 0);
/// ```
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = THREAD_ALLOCS.try_with(Cell::get).unwrap_or(0);
    set_in_cycle(true);
    let r = f();
    set_in_cycle(false);
    (r, THREAD_ALLOCS.try_with(Cell::get).unwrap_or(0) - before)
}

/// Allocations counted inside cycles so far (only meaningful with [`CountingAlloc`] installed).
pub fn in_cycle_allocations() -> u64 {
    IN_CYCLE_ALLOCS.load(Ordering::Relaxed)
}
