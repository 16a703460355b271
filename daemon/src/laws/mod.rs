//! The control laws of seed 000, one file per equation group.
