//! The `tandem` operator CLI as a library, so tests drive the same code as the binary.

pub mod chaos;
pub mod check;
pub mod control;
pub mod export;
pub mod hosted;
pub mod lockstep;
pub mod outcome;
pub mod report;
pub mod soak;
pub mod status;
pub mod summary;
pub mod up;

/// The embedded default deployment: door opening with T1 = 50 ms, T2 = 70 ms.
pub const DEFAULT_DEPLOYMENT: &str = include_str!("../../config/door-opening-delay.toml");
/// The operator scripts the default deployment refers to (`scenarios/door-opening.toml`).
pub const DEFAULT_SCENARIO: &str = include_str!("../../config/scenarios/door-opening.toml");
