//! The device-driver interface a shim drives every cycle.

use tandem_ipc::{DeviceDescriptor, JointState, MAX_JOINTS};

/// A driver failure, with a message for the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DriverError(pub String);

impl core::fmt::Display for DriverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for DriverError {}

/// What a driver implements. `read` and `write` run inside the 1 kHz cycle: no allocation, no
/// blocking, no logging.
pub trait Driver {
    /// The device's announcement: name, DOF, limits, units, rate.
    fn descriptor(&self) -> DeviceDescriptor;
    /// Connects to the device (outside the cycle).
    fn open(&mut self) -> Result<(), DriverError>;
    /// Reads the current state into `state` (count, q, q̇, handle wrench).
    fn read(&mut self, now_ns: u64, dt_s: f64, state: &mut JointState) -> Result<(), DriverError>;
    /// Applies joint torques (already finite and within the descriptor's limits).
    fn write(&mut self, torque: &[f64; MAX_JOINTS]) -> Result<(), DriverError>;
    /// Puts the device in its safe state (haptic device: zero force).
    fn safe(&mut self) -> Result<(), DriverError>;
    /// Disconnects (outside the cycle).
    fn close(&mut self);
}

/// A driver chosen at run time (the `tandem-shim` binary serves a plug-in or either simulated
/// device through one type).
impl<D: Driver + ?Sized> Driver for Box<D> {
    fn descriptor(&self) -> DeviceDescriptor {
        (**self).descriptor()
    }
    fn open(&mut self) -> Result<(), DriverError> {
        (**self).open()
    }
    fn read(&mut self, now_ns: u64, dt_s: f64, state: &mut JointState) -> Result<(), DriverError> {
        (**self).read(now_ns, dt_s, state)
    }
    fn write(&mut self, torque: &[f64; MAX_JOINTS]) -> Result<(), DriverError> {
        (**self).write(torque)
    }
    fn safe(&mut self) -> Result<(), DriverError> {
        (**self).safe()
    }
    fn close(&mut self) {
        (**self).close()
    }
}
