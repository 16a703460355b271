//! Simulated devices with modelled operators.

pub mod joint_device;

pub use joint_device::{SimJointDevice, SimJointParams};
