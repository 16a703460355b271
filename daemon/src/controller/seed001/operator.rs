//! The operator site of seed 001: one Phantom, one link each way to the VE site.

use super::device_to_ve;
use crate::scheme::RoleController;
use crate::site::io::{SiteIn, SiteOut};
use nalgebra::{Matrix3, Vector3};
use tandem_ipc::{command_mode, TaskSignal};
use tandem_model::Phantom;

/// Bound on the rendered feedback force per axis, N: the Phantom Premium 1.5's peak force
/// (8.5 N, SensAble specification).
pub const FEEDBACK_MAX_N: f64 = 8.5;

/// The operator-site controller.
#[derive(Debug, Clone)]
pub struct RehabOperator {
    phantom: Phantom,
    r: Matrix3<f64>,
    /// Handle position at the first activation (device frame).
    home: Option<Vector3<f64>>,
    /// The last feedback rendered, VE frame.
    pub feedback: Vector3<f64>,
}

impl Default for RehabOperator {
    fn default() -> Self {
        Self {
            phantom: Phantom::default(),
            r: device_to_ve(),
            home: None,
            feedback: Vector3::zeros(),
        }
    }
}

fn v3(a: &[f64]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl RoleController for RehabOperator {
    /// The handle's posture at the first activation is the displacement origin (kept across
    /// re-activations, so the VE never sees a jump).
    fn activate(&mut self, input: &SiteIn) {
        if self.home.is_none() {
            let q = v3(&input.devices[0].state.q);
            self.home = Some(self.phantom.position(&q));
        }
    }

    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        let d = &input.devices[0].state;
        let q = v3(&d.q);
        let qd = v3(&d.qd);
        let home = self.home.unwrap_or_else(|| self.phantom.position(&q));
        let j = self.phantom.jacobian(&q);
        let x = self.r * (self.phantom.position(&q) - home);
        let xd = self.r * (j * qd);
        let f_h = self.r * v3(&d.wrench);
        let link = &input.links[0];
        self.feedback = if link.fresh {
            v3(&link.packet.channels[0].f).map(|f| f.clamp(-FEEDBACK_MAX_N, FEEDBACK_MAX_N))
        } else {
            Vector3::zeros()
        };
        // τ = g(q) + Jᵀ Rᵀ f_fb: gravity compensation plus the rendered force (device frame)
        let tau =
            self.phantom.gravity_torque(&q) + j.transpose() * (self.r.transpose() * self.feedback);
        let o = &mut out.devices[0];
        o.mode = command_mode::TORQUE;
        o.torque[..3].copy_from_slice(tau.as_slice());
        let p = &mut out.links[0];
        p.channel_count = 1;
        p.channels[0] = TaskSignal {
            dim: 3,
            ..Default::default()
        };
        p.channels[0].x[..3].copy_from_slice(x.as_slice());
        p.channels[0].xd[..3].copy_from_slice(xd.as_slice());
        p.channels[0].f[..3].copy_from_slice(f_h.as_slice());
    }

    /// Yes: the shim's safe state is zero torque (`driver.safe()`), so the site's activation
    /// ramp (0 → 1 over 0.5 s) starts the gravity compensation and the rendered force from
    /// exactly what the device applied: a bumpless start, |Δτ| ≤ |τ|/500 per cycle.
    fn ramp_in(&self) -> bool {
        true
    }
}
