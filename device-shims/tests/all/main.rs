//! The shims' integration tests, one binary: the simulated devices (and their no-allocation proof)
//! and the C-driver plug-in.

use tandem_runtime::alloc::CountingAlloc;

// counts allocations per thread: the no-alloc tests use `alloc::counted`, which is
// unaffected by tests running in parallel threads
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

mod c_driver;
mod sim_devices;
