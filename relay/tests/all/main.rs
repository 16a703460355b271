//! The relay's integration tests in one binary, one module per topic (iceoryx2 does the same:
//! one link instead of one per file). `tests/no_alloc.rs` stays a binary of its own: it installs
//! a counting global allocator. Both share `tests/common/`.

#[path = "../common/mod.rs"]
mod common;

mod config;
mod link_props;
mod queue;
mod trace;
