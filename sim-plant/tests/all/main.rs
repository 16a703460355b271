//! The plant's integration tests, one binary: the plant process over real shared memory and its
//! no-allocation proof.

use tandem_runtime::alloc::CountingAlloc;

// counts allocations per thread: the no-alloc tests use `alloc::counted`, which is
// unaffected by tests running in parallel threads
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

mod no_alloc;
mod plant;
