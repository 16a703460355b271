//! `tandem-relay`: one delay-injection hop per `[[link]]` of the deployment; its stages are
//! [`tandem_relay::process`]'s.

use std::process::ExitCode;
use tandem_relay::process::RelayMain;
use tandem_runtime::{alloc, process};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main::<RelayMain>()
}
