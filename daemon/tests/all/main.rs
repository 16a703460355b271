//! The daemon's integration tests, one binary (one link instead of one per file): the laws'
//! properties and closed loops, the analyzer, the seed-000 controllers in process, reload.

use tandem_runtime::alloc::CountingAlloc;

// counts allocations per thread: the no-alloc tests use `alloc::counted`, which is
// unaffected by tests running in parallel threads
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

mod analysis_report;
mod controller_reload;
mod door_inprocess;
mod laws_closed_loop;
mod laws_no_alloc;
mod laws_projection_prop;
mod laws_task_priority;
mod seed000_no_alloc;
mod seed000_sim;
mod seed000_teleop;
mod seed000_tracking;
mod seed001_no_alloc;
mod seed003_closed_loop;
mod seed003_no_alloc;
