//! What every tandem process shares: the [`Clock`], the absolute-deadline
//! [`Pacer`], per-process metrics, real-time set-up, the deployment config, the
//! iceoryx2 port helpers, signal handling and the exit summary.
//!
//! A process's `main` parses arguments, loads the [`DeploymentConfig`],
//! opens its ports, then runs its cycle through [`run_loop`]: the runtime owns the
//! loop, the process owns only its step (copper-rs style).

pub mod alloc;
pub mod clock;
pub mod config;
pub mod cycle;
pub mod digest;
pub mod lockstep;
pub mod logging;
pub mod metrics;
pub mod notify;
pub mod pacer;

pub mod ports;
pub mod process;
pub mod rt;
pub mod service;
pub mod signals;
pub mod status;
pub mod summary;
pub mod topology;
pub mod watchdog;

pub use clock::{Clock, WallClock};
pub use config::{ConfigError, DeploymentConfig};
pub use cycle::{run_loop, Cycle, CycleTask, LoopControl};
pub use metrics::LoopMetrics;
pub use pacer::Pacer;
pub use summary::ProcessSummary;
pub use topology::{LinkConfig, PlantConfig, SiteConfig};
