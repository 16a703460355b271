//! A joint-space stand-in for a haptic device with an operator: per joint
//! `I q̈ = τ + τ_op − b q̇`, integrated semi-implicitly, with the operator a spring-damper pulling
//! the handle along a scripted slow sinusoid. It exercises the pipeline (state, commands, safe
//! state) until the Phantom/pantograph models with the eq. (1) operator replace it.

use crate::driver::{Driver, DriverError};
use tandem_ipc::{device_kind, units, write_name, DeviceDescriptor, JointState, MAX_JOINTS};

/// Parameters of the stand-in device and its operator.
#[derive(Debug, Clone, PartialEq)]
pub struct SimJointParams {
    pub name: String,
    pub dof: usize,
    /// Joint inertia, kg·m².
    pub inertia: f64,
    /// Joint viscous friction, N·m·s/rad.
    pub damping: f64,
    /// Torque limit, N·m.
    pub torque_max: f64,
    /// Operator stiffness and damping in joint space.
    pub op_stiffness: f64,
    pub op_damping: f64,
    /// Scripted target: amplitude (rad) and frequency (Hz) of the operator's motion.
    pub amplitude_rad: f64,
    pub frequency_hz: f64,
    pub rate_hz: f64,
}

impl SimJointParams {
    /// The stand-in for a device model name (`phantom`: 3 joints, `quanser`: 2 joints).
    pub fn for_model(model: &str, name: &str, rate_hz: f64) -> Self {
        let dof = if model == "quanser" { 2 } else { 3 };
        Self {
            name: name.to_owned(),
            dof,
            inertia: 2e-3,
            damping: 0.01,
            torque_max: 1.0,
            op_stiffness: 0.5,
            op_damping: 0.02,
            amplitude_rad: 0.2,
            frequency_hz: 0.1,
            rate_hz,
        }
    }
}

/// The stand-in device.
pub struct SimJointDevice {
    p: SimJointParams,
    q: [f64; MAX_JOINTS],
    qd: [f64; MAX_JOINTS],
    tau: [f64; MAX_JOINTS],
    op_force: [f64; MAX_JOINTS],
    t_s: f64,
}

impl SimJointDevice {
    pub fn new(p: SimJointParams) -> Self {
        Self {
            p,
            q: [0.0; MAX_JOINTS],
            qd: [0.0; MAX_JOINTS],
            tau: [0.0; MAX_JOINTS],
            op_force: [0.0; MAX_JOINTS],
            t_s: 0.0,
        }
    }
}

impl Driver for SimJointDevice {
    fn descriptor(&self) -> DeviceDescriptor {
        let mut d = DeviceDescriptor::zeroed();
        write_name(&mut d.name, &self.p.name);
        d.kind = device_kind::HAPTIC;
        d.dof = self.p.dof as u32;
        d.task_dim = self.p.dof as u32;
        d.units = units::SI;
        d.rate_hz = self.p.rate_hz;
        for i in 0..self.p.dof {
            d.q_min[i] = -core::f64::consts::PI;
            d.q_max[i] = core::f64::consts::PI;
            d.qd_max[i] = 20.0;
            d.torque_max[i] = self.p.torque_max;
        }
        d
    }
    fn open(&mut self) -> Result<(), DriverError> {
        Ok(())
    }
    fn read(&mut self, _now_ns: u64, dt_s: f64, s: &mut JointState) -> Result<(), DriverError> {
        let dt = dt_s.clamp(0.0, 0.02);
        self.t_s += dt;
        let w = 2.0 * core::f64::consts::PI * self.p.frequency_hz;
        for i in 0..self.p.dof {
            let phase = i as f64 * 0.7;
            let target = self.p.amplitude_rad * (w * self.t_s + phase).sin();
            let f_op = self.p.op_stiffness * (target - self.q[i]) - self.p.op_damping * self.qd[i];
            self.op_force[i] = f_op;
            let acc = (self.tau[i] + f_op - self.p.damping * self.qd[i]) / self.p.inertia;
            self.qd[i] += acc * dt;
            self.q[i] += self.qd[i] * dt;
        }
        s.count = self.p.dof as u32;
        s.q = self.q;
        s.qd = self.qd;
        s.wrench_count = self.p.dof.min(6) as u32;
        s.wrench[..self.p.dof.min(6)].copy_from_slice(&self.op_force[..self.p.dof.min(6)]);
        Ok(())
    }
    fn write(&mut self, torque: &[f64; MAX_JOINTS]) -> Result<(), DriverError> {
        self.tau = *torque;
        Ok(())
    }
    fn safe(&mut self) -> Result<(), DriverError> {
        self.tau = [0.0; MAX_JOINTS];
        Ok(())
    }
    fn close(&mut self) {}
}
