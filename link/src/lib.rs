//! tandem-link: carries the inter-site teleoperation stream between hosts over zenoh.
//!
//! - [`plan`]: what one host carries, from the deployment file (`[[host]]`, `[network]`);
//! - [`frame`]: the wire format (versioned, checked against the deployment and payload type);
//! - [`clock`]: the clock offset between two hosts, from an NTP-style exchange;
//! - [`net`]: the zenoh session and the network thread;
//! - [`process`]: the 1 kHz loop between iceoryx2 and the network;
//! - [`summary`]: the exit summary.

pub mod clock;
pub mod frame;
pub mod net;
pub mod plan;
pub mod process;
pub mod summary;
