//! The relay's integration tests in one binary, one module per topic (iceoryx2 does the same:
//! one link instead of one per file). The counting allocator counts per thread: the no-alloc
//! tests use `alloc::counted`, which tests running in parallel threads do not disturb.

use tandem_runtime::alloc::CountingAlloc;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[path = "../common/mod.rs"]
mod common;

mod config;
mod hops;
mod link_props;
mod no_alloc;
mod queue;
mod trace;
