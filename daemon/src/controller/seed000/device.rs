//! One local device (Phantom, pantograph): its measurement in task coordinates and its
//! adaptive joint controller (13)–(14) with the update (18)–(19), the part of its cycle after
//! the teleop law.

use nalgebra::{SMatrix, SVector};

use super::guard::{discrete_gain_scales, guard_dt};
use super::wire::{all_finite, finite_or_zero};
use crate::controller::DeviceIn;
use crate::laws::adaptive::{
    eq13_local_rho, local_reference_joint_motion, AdaptiveConfig, AdaptiveInput, AdaptiveLaw,
    AdaptiveOutput,
};
use crate::laws::singularity::{damped_weighted_pinv_and_derivative, eq37_damping};
use crate::laws::teleop_primary::TeleopSiteOutput;
use crate::laws::Law;

/// Damping of the device pseudoinverses, (37) applied to the device Jacobian.
const DEVICE_K0: f64 = 1e-4;
const DEVICE_SIGMA_MIN: f64 = 0.02;

/// Per-device measurement in the device's relative task coordinates.
pub(super) struct DeviceKin<const N: usize> {
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
    pub x: SVector<f64, N>,
    pub j: SMatrix<f64, N, N>,
    pub jd: SMatrix<f64, N, N>,
    pub f: SVector<f64, N>,
}

/// (q, q̇, f_h) of a device, non-finite values → 0.
pub(super) fn device_state<const N: usize>(
    d: &DeviceIn,
) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
    let mut q = SVector::<f64, N>::zeros();
    let mut qd = SVector::<f64, N>::zeros();
    let mut f = SVector::<f64, N>::zeros();
    for i in 0..N {
        q[i] = finite_or_zero(d.q[i]);
        qd[i] = finite_or_zero(d.qd[i]);
        f[i] = finite_or_zero(d.f_h[i]);
    }
    (q, qd, f)
}

/// One local robot's adaptive joint controller (13)–(14), (18)–(19): the part after the teleop law.
#[derive(Debug, Clone, Copy)]
pub(super) struct LocalJoint<const N: usize, const P: usize> {
    pub law: AdaptiveLaw<N, P, N>,
    pub k_gain: SVector<f64, N>,
    /// Last cycle's discrete-time guard scale (1 = none).
    pub scale: f64,
    upsilon: SVector<f64, N>,
    last_pinv: (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
    out: AdaptiveOutput<N, P>,
}

impl<const N: usize, const P: usize> LocalJoint<N, P> {
    pub fn new(
        cfg: AdaptiveConfig<N, P>,
        upsilon: SVector<f64, N>,
    ) -> Result<Self, tandem_runtime::Error> {
        Ok(Self {
            k_gain: cfg.k_gain,
            scale: 1.0,
            law: AdaptiveLaw::new(cfg)?,
            upsilon,
            last_pinv: (SMatrix::zeros(), SMatrix::zeros()),
            out: AdaptiveOutput::default(),
        })
    }

    /// J† (damped by (37) near the device's singularities) and J̇†, the last valid on failure.
    fn pinv(
        &mut self,
        j: &SMatrix<f64, N, N>,
        jd: &SMatrix<f64, N, N>,
        sigma: f64,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        let kd = eq37_damping(sigma, DEVICE_K0, DEVICE_SIGMA_MIN);
        let eye = SMatrix::<f64, N, N>::identity();
        if let Ok(p) = damped_weighted_pinv_and_derivative(j, jd, &eye, kd) {
            if all_finite(&p.0) && all_finite(&p.1) {
                self.last_pinv = p;
            }
        }
        self.last_pinv
    }

    /// Eqs. (13)/(14)/(19) → joint torques, given the teleop law's output `out`: q̇ʳ = J†ẋʳ,
    /// ρ_lo (13), Y at the reference motion, the adaptive law, then the discrete-time guard on
    /// 𝒦ρ with the bare device's inertia `m` (a released handle stays stable).
    pub fn torque(
        &mut self,
        dt: f64,
        k: &DeviceKin<N>,
        m: &SMatrix<f64, N, N>,
        sigma: f64,
        out: &TeleopSiteOutput<N>,
        regressor: impl Fn(&SVector<f64, N>, &SVector<f64, N>) -> Option<SMatrix<f64, N, P>>,
    ) -> SVector<f64, N> {
        let (jp, jpd) = self.pinv(&k.j, &k.jd, sigma);
        let (qdr, refv, refa) = local_reference_joint_motion(
            &jp,
            &jpd,
            &out.required.xdot_m_s,
            &out.required.xddot_m_s2,
            &self.upsilon,
            &out.force.f_n,
            &out.force.fdot_n_s,
        );
        let rho = eq13_local_rho(&qdr, &k.qd, &jp, &self.upsilon, &out.force.f_n);
        let y = regressor(&refv, &refa)
            .filter(all_finite)
            .unwrap_or_else(SMatrix::zeros);
        let inp = AdaptiveInput {
            y,
            rho: if all_finite(&rho) {
                rho
            } else {
                SVector::zeros()
            },
            j: k.j,
            f_star_n: None,
        };
        self.law.step(dt, &inp, &mut self.out);
        let sc = discrete_gain_scales(m, &self.k_gain, guard_dt(dt));
        self.scale = sc.min();
        let mut tau = self.out.tau;
        for i in 0..N {
            tau[i] -= (1.0 - sc[i]) * self.k_gain[i] * inp.rho[i];
        }
        tau.map(finite_or_zero)
    }
}
