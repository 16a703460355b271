//! `tandemd`: the tandem controller, one instance per site (`--site NAME`, a `[[site]]` of the
//! deployment file); its stages are [`tandem_daemon::process`]'s.

use std::process::ExitCode;
use tandem_daemon::process::SiteMain;
use tandem_runtime::{alloc, process};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

fn main() -> ExitCode {
    process::main::<SiteMain>()
}
