//! What every tandem process shares: the [`Clock`], the absolute-deadline
//! [`Pacer`], per-process metrics, real-time set-up, the deployment config, the
//! iceoryx2 port helpers, signal handling and the exit summary.
//!
//! Every process binary runs the one skeleton of [`process`] (load, signals, service, ports,
//! task, RT set-up, supervise, run, summary) through its [`process::Process`] hooks; the cycle
//! runs in [`run_loop`]: the runtime owns the loop, the process owns only its step (copper-rs
//! style). Errors are [`Error`] (process code) and [`FieldError`] (config fields); [`cleanup`]
//! finds and removes a deployment's leftover iceoryx2 files.

pub mod alloc;
pub mod cleanup;
pub mod clock;
pub mod config;
pub mod cycle;
pub mod digest;
pub mod error;
pub mod host;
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
pub use error::{Context, Error, FieldError};
pub use metrics::LoopMetrics;
pub use pacer::Pacer;
pub use summary::ProcessSummary;
pub use topology::{LinkConfig, PlantConfig, SiteConfig};
