//! The tandem wire contract: every payload that crosses a process boundary, the service names
//! built from a deployment name, and the validation a consumer applies before using a sample.
//!
//! Payloads are `#[repr(C)]`, `Copy` and [`ZeroCopySend`](iceoryx2::prelude::ZeroCopySend) with an explicit, versioned
//! `type_name`, so processes built separately (a C driver shim, a Rust controller) agree on the
//! layout. Capacities are fixed ([`MAX_JOINTS`], [`MAX_TASK_DIM`], [`MAX_CHANNELS`]). Every payload
//! starts with a [`Header`]: sequence number, the sender's monotonic timestamp, source id and
//! validity flags.
//!
//! ```
//! use tandem_ipc::{JointState, Validate};
//! let mut s = JointState::zeroed();
//! s.count = 3;
//! s.header.flags = tandem_ipc::flags::VALID;
//! assert!(s.validate(&tandem_ipc::Limits::unbounded(3)).is_ok());
//! s.q[0] = f64::NAN;
//! assert!(s.validate(&tandem_ipc::Limits::unbounded(3)).is_err());
//! ```

pub mod names;
pub mod payload;
pub mod validate;

pub use iceoryx2;
pub use names::{DeploymentName, NameError, ServiceNames};
pub use payload::*;
pub use validate::{Limits, Reject, Validate};
