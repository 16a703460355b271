//! tandemd: the real-time control daemon (one instance per site).

pub mod analysis;
pub mod gains;
pub mod laws;
