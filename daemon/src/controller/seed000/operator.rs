//! The operator-site controller: the Phantom (device 0) drives the primary task with (60), the
//! Quanser pantograph (device 1) the secondary task with (48d); each device's torques come from
//! its adaptive joint controller (13)–(14), (18)–(19).

use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use tandem_ipc::Header;
use tandem_model::{Pantograph, Phantom, PANTOGRAPH_PARAMS, PHANTOM_PARAMS};

use super::channel::TaskChannel;
use super::device::{device_state, DeviceKin, LocalJoint};
use super::params::local_adaptive_config;
use crate::config::TaskFrames;
use crate::controller::{DeviceIn, OperatorController, OperatorIn, OperatorOut};
use crate::gains::Gains;
use crate::laws::teleop_primary::{Eq60, PointMeasurement, PrimaryOperatorSite};
use crate::laws::teleop_secondary::{Eq48d, SecondaryOperatorSite};
use tandem_runtime::Error;

/// Operator-site diagnostics (last cycle).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OperatorDiag {
    /// x_1lo (relative to activation), m.
    pub x1: Vector3<f64>,
    /// x_2lo (relative to activation), m.
    pub x2: Vector2<f64>,
    /// Using a held robot packet this cycle.
    pub holding: bool,
    /// Smallest discrete-time guard scale of each device's 𝒦ρ (1 = none), see
    /// [`discrete_gain_scales`](super::discrete_gain_scales).
    pub gain_scale: [f64; 2],
}

/// The seed-000 operator-site controller (Phantom = device 0, Quanser pantograph = device 1).
#[derive(Debug, Clone)]
pub struct Seed000Operator {
    phantom: Phantom,
    panto: Pantograph,
    /// Phantom ↔ EE, (60).
    primary: TaskChannel<Eq60, 3, PHANTOM_PARAMS>,
    /// Pantograph ↔ MP, (48d).
    secondary: TaskChannel<Eq48d, 2, PANTOGRAPH_PARAMS>,
    frames: TaskFrames,
    /// The activation origin is set (first activation).
    origin_set: bool,
    /// A fresh robot packet arrived since the activation.
    have_robot: bool,
    was_fresh: bool,
    seq: u64,
    /// Last cycle's diagnostics.
    pub diag: OperatorDiag,
}

impl Seed000Operator {
    /// Builds the controller from a gains profile (needs primary, secondary, local1, local2).
    pub fn new(gains: &Gains) -> Result<Self, String> {
        let g1 = gains.primary_gains()?;
        let g2 = gains.secondary_gains()?;
        let l1 = gains
            .local1
            .as_ref()
            .ok_or("profile.local1: section missing (required by the operator site)")?;
        let l2 = gains
            .local2
            .as_ref()
            .ok_or("profile.local2: section missing (required by the operator site)")?;
        let phantom = Phantom::default();
        let panto = Pantograph::default();
        let c1 = local_adaptive_config::<3, PHANTOM_PARAMS>(
            l1,
            "profile.local1",
            &phantom.parameters(),
        )?;
        let c2 = local_adaptive_config::<2, PANTOGRAPH_PARAMS>(
            l2,
            "profile.local2",
            &panto.parameters(),
        )?;
        let law1 = PrimaryOperatorSite::new(g1).map_err(|e| format!("profile.primary: {e}"))?;
        let law2 = SecondaryOperatorSite::new(g2).map_err(|e| format!("profile.secondary: {e}"))?;
        Ok(Self {
            phantom,
            panto,
            primary: TaskChannel::new(g1, law1, LocalJoint::new(c1, g1.upsilon_s_per_kg)?),
            secondary: TaskChannel::new(g2, law2, LocalJoint::new(c2, g2.upsilon_s_per_kg)?),
            frames: TaskFrames::default(),
            origin_set: false,
            have_robot: false,
            was_fresh: false,
            seq: 0,
            diag: OperatorDiag::default(),
        })
    }

    /// θ̂ of the Phantom and of the pantograph.
    pub fn theta_hat(
        &self,
    ) -> (
        SVector<f64, PHANTOM_PARAMS>,
        SVector<f64, PANTOGRAPH_PARAMS>,
    ) {
        (
            *self.primary.joint.law.theta_hat(),
            *self.secondary.joint.law.theta_hat(),
        )
    }

    /// Uses `frames` to map each device's FK frame to its teleop frame (default: identity).
    pub fn with_frames(mut self, frames: TaskFrames) -> Self {
        self.frames = frames;
        self
    }

    /// The Phantom in the primary teleop frame: x = R₁(p − p_activation), J = R₁ J_FK, f = R₁ f.
    fn phantom_kin(&self, d: &DeviceIn) -> DeviceKin<3> {
        let (q, qd, f) = device_state::<3>(d);
        let r = &self.frames.primary;
        DeviceKin {
            x: r * (self.phantom.position(&q) - self.primary.offset),
            j: r * self.phantom.jacobian(&q),
            jd: r * self.phantom.jacobian_dot(&q, &qd),
            q,
            qd,
            f: r * f,
        }
    }

    /// The pantograph in the secondary teleop frame (as [`Self::phantom_kin`] with R₂).
    fn panto_kin(&self, d: &DeviceIn) -> Option<DeviceKin<2>> {
        let (q, qd, f) = device_state::<2>(d);
        let k = self.panto.kinematics(&q).ok()?;
        let jd = self.panto.jacobian_dot_from(&k, &q, &qd).ok()?;
        let r = &self.frames.secondary;
        Some(DeviceKin {
            x: r * (k.p3 - self.secondary.offset),
            j: r * k.jacobian,
            jd: r * jd,
            q,
            qd,
            f: r * f,
        })
    }

    /// The robot channels to use this cycle: fresh, or held (see the module doc).
    fn remote_packets(&mut self, input: &OperatorIn, x1: &Vector3<f64>, x2: &Vector2<f64>) {
        let (fresh, was_fresh, have) = (input.robot_fresh, self.was_fresh, self.have_robot);
        let ch = &input.robot.channels;
        self.primary.hold_remote(&ch[0], fresh, was_fresh, have, x1);
        self.secondary
            .hold_remote(&ch[1], fresh, was_fresh, have, x2);
        if fresh {
            self.have_robot = true;
        }
        self.was_fresh = fresh;
        self.diag.holding = !fresh;
    }
}

impl OperatorController for Seed000Operator {
    /// New gains between cycles: (60)/(48d) and (13)/(19) through their `configure`, which keeps
    /// the filter states and θ̂ (clamped into the new bounds). Υ couples the two sites'
    /// reference motions, so a change of it is refused (restart both sites).
    fn reload(&mut self, gains: &Gains) -> Result<(), Error> {
        let g1 = gains.primary_gains()?;
        let g2 = gains.secondary_gains()?;
        if g1.upsilon_s_per_kg != self.primary.gains.upsilon_s_per_kg
            || g2.upsilon_s_per_kg != self.secondary.gains.upsilon_s_per_kg
        {
            return Err("profile.*.upsilon_s_per_kg: cannot change at runtime (restart)".into());
        }
        let (Some(l1), Some(l2)) = (&gains.local1, &gains.local2) else {
            return Err("profile.local1, profile.local2: required by the operator site".into());
        };
        let c1 = local_adaptive_config::<3, PHANTOM_PARAMS>(
            l1,
            "profile.local1",
            &self.phantom.parameters(),
        )?;
        let c2 = local_adaptive_config::<2, PANTOGRAPH_PARAMS>(
            l2,
            "profile.local2",
            &self.panto.parameters(),
        )?;
        g1.validate().map_err(|e| format!("profile.primary: {e}"))?;
        g2.validate()
            .map_err(|e| format!("profile.secondary: {e}"))?;
        // all valid: nothing below can fail
        let e = |e: crate::laws::LawError| e.to_string();
        self.primary.configure(&g1, &c1).map_err(e)?;
        self.secondary.configure(&g2, &c2).map_err(e)?;
        Ok(())
    }

    fn activate(&mut self, input: &OperatorIn) {
        let (q1, _, f1) = device_state::<3>(&input.devices[0]);
        let (q2, _, f2) = device_state::<2>(&input.devices[1]);
        if !self.origin_set {
            self.primary.offset = self.phantom.position(&q1);
            self.secondary.offset = self
                .panto
                .position(&q2)
                .unwrap_or_else(|_| Vector2::zeros());
            self.origin_set = true;
        }
        let off2 = self.secondary.offset;
        self.primary.activate(PointMeasurement {
            x_m: self.frames.primary * (self.phantom.position(&q1) - self.primary.offset),
            xdot_m_s: Vector3::zeros(),
            f_n: self.frames.primary * f1,
        });
        self.secondary.activate(PointMeasurement {
            x_m: self.frames.secondary * (self.panto.position(&q2).unwrap_or(off2) - off2),
            xdot_m_s: Vector2::zeros(),
            f_n: self.frames.secondary * f2,
        });
        self.have_robot = false;
        self.was_fresh = false;
    }

    fn step(&mut self, input: &OperatorIn, out: &mut OperatorOut) {
        let dt = input.dt_s;
        out.torque = [[0.0; tandem_ipc::MAX_JOINTS]; 2];
        let k1 = self.phantom_kin(&input.devices[0]);
        let k2 = self.panto_kin(&input.devices[1]);
        let x2 = k2.as_ref().map(|k| k.x).unwrap_or_else(Vector2::zeros);
        self.remote_packets(input, &k1.x, &x2);

        // device 0: Phantom ↔ EE, (60)
        let sigma1 = crate::laws::singularity::min_singular_value_3xn(&k1.j);
        let phantom = self.phantom;
        let m1 = phantom.mass_matrix(&k1.q);
        let tau1 = self.primary.step(dt, &k1, &m1, sigma1, |v, a| {
            Some(phantom.regressor(&k1.q, &k1.qd, v, a))
        });
        if input.devices[0].dof == 3 {
            out.torque[0][..3].copy_from_slice(tau1.as_slice());
        }

        // device 1: pantograph ↔ MP, delayed (48d)
        if let Some(k2) = k2 {
            let sigma2 = tandem_model::manip::min_singular_value2(&k2.j);
            let panto = self.panto;
            let m2 = panto
                .mass_matrix(&k2.q)
                .unwrap_or_else(|_| SMatrix::<f64, 2, 2>::identity());
            let tau2 = self.secondary.step(dt, &k2, &m2, sigma2, |v, a| {
                panto.regressor(&k2.q, &k2.qd, v, a).ok()
            });
            if input.devices[1].dof == 2 {
                out.torque[1][..2].copy_from_slice(tau2.as_slice());
            }
        }
        self.diag.x1 = k1.x;
        self.diag.x2 = x2;
        self.diag.gain_scale = [self.primary.joint.scale, self.secondary.joint.scale];

        self.seq += 1;
        out.packet.header = Header::valid(self.seq, 0, 0);
        out.packet.channel_count = 2;
        out.packet.channels[0] = self.primary.signal();
        out.packet.channels[1] = self.secondary.signal();
    }
}
