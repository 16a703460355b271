#![allow(clippy::needless_range_loop)] // parallel fixed-size arrays indexed by joint read clearer
//! The shim SDK and the simulated devices.
//!
//! A shim is the process that serves one local device: it owns the loop, the iceoryx2 ports, the
//! descriptor announcement, the command watchdog and the device's safe state. A driver author
//! implements only [`Driver`] — open, read, write, safe, close — for their device
//! ([`sim`] has the simulated ones).

pub mod driver;
pub mod plugin;
pub mod process;
pub mod shim;
pub mod sim;
pub mod summary;

pub use driver::{Driver, DriverError};
pub use shim::{Shim, ShimConfig};
