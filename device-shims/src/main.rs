//! `tandem-shim`: serves one local device of a deployment; its stages are
//! [`tandem_shim::process`]'s.

use std::process::ExitCode;
use tandem_runtime::{alloc, process};
use tandem_shim::process::ShimMain;

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main::<ShimMain>()
}
