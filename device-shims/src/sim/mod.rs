//! Simulated devices with modelled operators: the Phantom Premium 1.5A and the Quanser 2-DOF
//! pantograph ([`haptic`]), the eq. (1) operator and its scripted task ([`operator`]), and the
//! scenario loader ([`scenario`]).

pub mod haptic;
pub mod operator;
pub mod scenario;

pub use haptic::{pantograph_info, phantom_info, HapticModel, SimHaptic};
pub use operator::{Operator, OperatorParams, Script, ScriptConfig};
