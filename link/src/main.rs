//! `tandem-link`: this host's end of the links to other hosts; its stages are
//! [`tandem_link::process`]'s.

use std::process::ExitCode;
use tandem_link::process::LinkMain;
use tandem_runtime::{alloc, process};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main::<LinkMain>()
}
