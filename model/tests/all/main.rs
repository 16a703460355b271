//! The model crate's integration tests in one binary, one module per topic (iceoryx2 does the
//! same: one link instead of one per file). `tests/no_alloc.rs` stays a binary of its own: it
//! installs a counting global allocator.
//!
//! Proptest keeps its regressions next to this binary's root, in
//! `tests/proptest-regressions/<module>.txt`.

#[path = "../common/mod.rs"]
mod common;

mod devices;
mod dual_arm_props;
mod gen3_props;
mod gen3_reference;
mod misc;
mod urdf;
mod wmm_props;
