//! `tandem-plant`: simulates a deployment's plant (the WMM and its environment, the seed-003
//! dual arm or the seed-001 virtual environment); its stages are [`tandem_plant::process`]'s.

use clap::Parser;
use std::process::ExitCode;
use tandem_plant::process::{run, Args};
use tandem_runtime::{alloc, process};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main_with("tandem-plant", || run(Args::parse()))
}
