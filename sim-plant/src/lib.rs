#![allow(clippy::needless_range_loop)] // parallel fixed-size arrays indexed by joint read clearer
//! `tandem-plant`: the WMM (mecanum platform + Kinova Gen3) and its environment (door with
//! handle and latch, ground obstacle, EE F/T sensor), simulated at the deployment rate.
//!
//! * [`config`]: the `[plant]` table (defaults = the seed-000 door-opening set-up).
//! * [`sim`]: the rigid-body simulation and its integration scheme.
//! * [`env`](mod@env): door, grasp impedance (eq. (7)), obstacle/collision (SAT), F/T sensor.
//! * [`process`]: the cycle (commands, watchdog, safe state, publication).
//! * [`reload`]: what SIGHUP changes in a running plant.
//! * [`summary`]: the exit summary's typed figures.
//! * [`dual_arm`], [`dual_arm_process`]: the `dual-arm` model of seed 003 (two planar 3R arms
//!   holding one object, closed chain with computed constraint forces).

pub mod config;
pub mod dual_arm;
pub mod dual_arm_process;
pub mod env;
pub mod process;
pub mod reload;
pub mod sim;
pub mod summary;
pub mod ve;

pub use config::{check_plant, PlantConfig, WheelMode};
pub use process::{CommandGate, PlantProcess};
pub use sim::{Plant, PlantInput};
