//! `tandem-record`: records every channel of a deployment to MCAP until SIGTERM/SIGINT; its
//! stages are [`tandem_recorder::process`]'s.

use std::process::ExitCode;
use tandem_recorder::process::RecorderMain;
use tandem_runtime::{alloc, process};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main::<RecorderMain>()
}
