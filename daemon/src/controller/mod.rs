//! Site controllers: what runs inside a `tandemd` cycle at each site, independent of transport.
//!
//! The site runtime ([`crate::site`]) receives, validates and ages every input, and conditions
//! and gates every output; a controller only maps "these measurements and this latest packet
//! from the other site" to "these commands and this packet to send". Schemes implement
//! [`OperatorController`] and [`RobotController`].

pub mod joint_pd;
pub mod seed000;
pub mod seed001;
pub mod seed003;

use crate::gains::Gains;
use tandem_ipc::{TaskPacket, MAX_JOINTS};
use tandem_runtime::Error;

/// A local device's measurement for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceIn {
    pub dof: usize,
    pub q: [f64; MAX_JOINTS],
    pub qd: [f64; MAX_JOINTS],
    /// Handle force f_h (task frame, N), `task_dim` entries.
    pub f_h: [f64; 6],
    /// The state is fresh and valid this cycle.
    pub fresh: bool,
}

impl Default for DeviceIn {
    fn default() -> Self {
        Self {
            dof: 0,
            q: [0.0; MAX_JOINTS],
            qd: [0.0; MAX_JOINTS],
            f_h: [0.0; 6],
            fresh: false,
        }
    }
}

/// Operator-site inputs: device 0 commands the primary task (EE), device 1 the secondary (MP).
#[derive(Debug, Clone, Copy, Default)]
pub struct OperatorIn {
    pub t_s: f64,
    pub dt_s: f64,
    pub devices: [DeviceIn; 2],
    /// Latest robot packet (delayed by T2) and whether it is within its budget.
    pub robot: TaskPacket,
    pub robot_fresh: bool,
}

/// Operator-site outputs.
#[derive(Debug, Clone, Copy)]
pub struct OperatorOut {
    /// Joint torques per device, N·m.
    pub torque: [[f64; MAX_JOINTS]; 2],
    /// The packet sent towards the robot (T1).
    pub packet: TaskPacket,
}

impl Default for OperatorOut {
    fn default() -> Self {
        Self {
            torque: [[0.0; MAX_JOINTS]; 2],
            packet: TaskPacket::zeroed(),
        }
    }
}

/// Robot-site inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotIn {
    pub t_s: f64,
    pub dt_s: f64,
    /// q_re = [x, y, φ, q1..q7].
    pub q_re: [f64; 10],
    /// v_re = [4 wheel speeds, 7 arm rates].
    pub v_re: [f64; 11],
    /// F/T force at the EE, world frame, N.
    pub f_ee: [f64; 3],
    pub plant_fresh: bool,
    /// The plant's newest state is flagged `SAFE_STATE`: it holds its own safe input (gravity
    /// compensation and damping), not this site's command.
    pub plant_safe: bool,
    /// The sequence number of the plant's newest state: how many cycles it has published (a
    /// site restarted in the middle of a run finds a plant that ran long before it).
    pub plant_seq: u64,
    /// Latest operator packet (delayed by T1) and whether it is within its budget.
    pub operator: TaskPacket,
    pub operator_fresh: bool,
}

/// Robot-site outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotOut {
    /// Wheel velocity set-points, rad/s (the MP is velocity-driven).
    pub wheel_velocity: [f64; 4],
    /// Arm joint torques, N·m.
    pub arm_torque: [f64; 7],
    /// The packet sent towards the operators (T2).
    pub packet: TaskPacket,
}

impl Default for RobotOut {
    fn default() -> Self {
        Self {
            wheel_velocity: [0.0; 4],
            arm_torque: [0.0; 7],
            packet: TaskPacket::zeroed(),
        }
    }
}

/// Why a controller refuses [`OperatorController::reload`] by default.
pub const NO_RELOAD: &str = "this law takes no gains profile, so it has nothing to reload";

/// The operator site's control scheme.
pub trait OperatorController {
    /// Called when inputs become valid (bumpless start from the current measurement).
    fn activate(&mut self, input: &OperatorIn);
    /// One cycle. No allocation, no I/O, no logging.
    fn step(&mut self, input: &OperatorIn, out: &mut OperatorOut);
    /// Takes new gains between two cycles (SIGHUP) without a torque jump: filter, integrator and
    /// estimator states are kept, the next cycle computes from the current state with the new
    /// gains. Everything is validated before anything changes; `Err` keeps the old gains.
    fn reload(&mut self, _gains: &Gains) -> Result<(), Error> {
        Err(NO_RELOAD.into())
    }
}

/// The robot site's control scheme.
pub trait RobotController {
    fn activate(&mut self, input: &RobotIn);
    fn step(&mut self, input: &RobotIn, out: &mut RobotOut);
    /// As [`OperatorController::reload`].
    fn reload(&mut self, _gains: &Gains) -> Result<(), Error> {
        Err(NO_RELOAD.into())
    }
    /// Whether the site ramps this law's commands in after an activation (`site::RAMP_S`).
    /// A law whose activation is bumpless by itself says no: scaling an arm's torques from 0
    /// also removes their gravity compensation, and the arm sags at every re-activation.
    fn ramp_in(&self) -> bool {
        true
    }
}

impl From<crate::laws::LawError> for tandem_runtime::Error {
    fn from(e: crate::laws::LawError) -> Self {
        Self::new(e)
    }
}
