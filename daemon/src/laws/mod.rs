//! The control laws of seed 000, one file per equation group.
//!
//! Every equation of the paper lives in exactly one function here, with its number in a doc
//! comment (`grep "(61)"` finds it). The laws are pure: no I/O, no clock, no heap allocation, no
//! panics reachable from input. They take the robot's Jacobians, regressors etc. as arguments
//! (computed by the `model` crate), so they know nothing about iceoryx2 or a particular robot.
//!
//! # The law interface
//!
//! A scheme is a pipeline of small [`Law`]s, each "given these inputs and this state, produce
//! these outputs" (copper-rs style). The runtime owns the order of the pipeline and the wiring
//! to channels; for the seed-000 operator site it is, per 1 kHz cycle:
//!
//! 1. [`teleop_primary::PrimaryOperatorSite`] / [`teleop_secondary::SecondaryOperatorSite`]:
//!    filter states → required Cartesian velocity/acceleration (60)/(48d) + outgoing packet;
//! 2. model: q̇ʳ = J†ẋʳ, q̈ʳ (via [`adaptive::local_reference_joint_motion`]), regressor Y;
//! 3. [`adaptive::AdaptiveLaw`]: (13)–(19) → joint torques;
//!
//! and for the robot site [`teleop_primary::PrimaryRobotSite`] +
//! [`teleop_secondary::SecondaryRobotSite`] → [`task_priority::eq30_required_joint_motion`] (30)
//! with [`singularity`] (35)–(37) → [`adaptive::remote_reference_joint_motion`] and
//! [`adaptive::AdaptiveLaw`] (15)–(16) → [`admittance::Admittance`] for the velocity-driven wheels.
//! All four teleop site laws are one [`teleop_site::TeleopSite`] running each its own equation.
//!
//! Later schemes (seed 001: several operators on one object with internal-force control; seed
//! 003: dual-arm adaptive hybrid position/force control) add new `Law` implementations and a
//! config; the daemon only needs the trait.
//!
//! Cycle ordering rule (see [`adaptive`] on the algebraic loop through the force sensor): each
//! law's `step` first computes its outputs from the filter states of the *previous* cycle and
//! the current raw measurements, then advances its filters with the measured `dt_s`.

pub mod adaptive;
pub mod admittance;
pub mod ahpf;
pub mod epsilon;
pub mod force_filter;
pub mod singularity;
pub mod task_priority;
pub mod teleop_primary;
pub mod teleop_secondary;
pub mod teleop_site;
pub mod telerehab;
pub mod trajectory;

use core::fmt;

/// A control law: a state machine stepped once per control cycle.
///
/// Lifecycle: `configure` (not real-time; may fail) → `activate` (initialise states from the
/// first input, e.g. filters to the current measurement, so there is no start-up transient) →
/// `step` every cycle (real-time: no allocation, no panic, no I/O) → `deactivate`.
pub trait Law {
    /// Configuration (gains) the law is built or reconfigured from.
    type Config;
    /// Everything the law reads in one cycle.
    type Input;
    /// Everything the law writes in one cycle (preallocated by the caller).
    type Output;

    /// Checks and applies a configuration; refuses invalid values without changing state.
    fn configure(&mut self, config: &Self::Config) -> Result<(), LawError>;
    /// Initialises the internal states from the current input (bumpless start).
    fn activate(&mut self, input: &Self::Input);
    /// Advances one cycle of measured length `dt_s` (seconds, > 0; non-positive or non-finite
    /// `dt_s` holds the states and still writes outputs).
    fn step(&mut self, dt_s: f64, input: &Self::Input, output: &mut Self::Output);
    /// Marks the law inactive; a later `activate` re-initialises it.
    fn deactivate(&mut self);
}

/// Why a law refused a configuration or could not compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawError {
    /// A gain is outside its allowed range: field name, value, what is allowed.
    InvalidGain {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// A matrix that must be inverted is singular or not positive definite.
    Singular { what: &'static str },
}

impl fmt::Display for LawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LawError::InvalidGain {
                field,
                value,
                allowed,
            } => write!(f, "{field} = {value}: {allowed}"),
            LawError::Singular { what } => write!(f, "{what} is singular"),
        }
    }
}

impl std::error::Error for LawError {}

/// Checks that every element of a diagonal gain is finite and > 0.
pub(crate) fn check_positive<const N: usize>(
    field: &'static str,
    v: &nalgebra::SVector<f64, N>,
) -> Result<(), LawError> {
    for &x in v.iter() {
        if !(x.is_finite() && x > 0.0) {
            return Err(LawError::InvalidGain {
                field,
                value: x,
                allowed: "must be finite and > 0",
            });
        }
    }
    Ok(())
}

/// Checks that every element is finite.
pub(crate) fn check_finite<const N: usize>(
    field: &'static str,
    v: &nalgebra::SVector<f64, N>,
) -> Result<(), LawError> {
    for &x in v.iter() {
        if !x.is_finite() {
            return Err(LawError::InvalidGain {
                field,
                value: x,
                allowed: "must be finite",
            });
        }
    }
    Ok(())
}
