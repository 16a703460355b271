//! The seed-000 scheme (Xing et al.) as the two site controllers `tandemd` runs.
//!
//! * [`Seed000Operator`] (operator site): per device FK/J/J̇ from the model, the filters (17) and
//!   (60) (Phantom ↔ EE) / delayed (48) (Quanser ↔ MP) → ẋʳ, ẍʳ; q̇ʳ = J†ẋʳ (Sec. III-A); the
//!   adaptive law (13)–(14) with the projection update (18)–(19) → joint torques.
//! * [`Seed000Robot`] (robot site): WMM FK/Jacobians, (61) and delayed (49) → ẋʳ_ee, ẋʳ_mp (or the
//!   Sec. VI-B trajectories in [`Mode::Tracking`]); task-priority resolution (30) with the
//!   tertiary task (35) and the damped pseudoinverse (36)/(37) on J_2re N_1re; ρ_re (15) and the
//!   adaptive law (15)–(16) with the WMM regressor; E_re τ_re = τ_re (E_re = I): arm torques (7)
//!   straight to the arm, wheel torques (4) through the admittance interface (Sec. VI-B) into
//!   wheel velocity set-points.
//!
//! # Decisions where the paper is unclear or the system differs
//! - **Task coordinates are relative to each site's pose at activation.** The Phantom, the
//!   pantograph, the EE and the MP have unrelated origins; (38)–(49) couple k_p x_lo with x_re, so
//!   each site subtracts its own pose at its *first* activation (like the paper's figures
//!   subtract x_ee0). A later re-activation (after a stale input, an e-stop) keeps that origin:
//!   the other site cannot re-index at the same instant, so re-indexing one site alone would
//!   leave a permanent offset between k_p x_lo and x_re (seen: a 3 ms plant hiccup mid-sidestep
//!   shifted the MP by 0.1 m). The filters and the adaptive law restart from the measurement.
//!   In teleop the robot site indexes its origin once more, against the first fresh operator
//!   packet (x_re = k_p x̃_lo at that instant): a robot site restarted mid-task re-couples
//!   without a jump (at a normal start x̃_lo ≈ 0 and nothing changes).
//! - **Device → teleop frames.** Each device's FK frame is rotated into its task's teleop frame
//!   ([`TaskFrames`], from the scenario's `frame_rotation`) before any law sees it: x, J, J̇ and
//!   the handle force alike, so the torques computed with R·J need no back-rotation.
//! - **Weighting W = I** for every pseudoinverse (the paper leaves W_γ open).
//! - **Wire format carries x̃, x̃̇, f̃ only** (`TaskSignal`), not x̃̈ and f̃̇ of the other site.
//!   The reference accelerations therefore use zero for the *remote* x̃̈ and f̃̇ (their own-site
//!   counterparts are analytic). They only enter the feed-forward Y θ̂ through ẍʳ; no numerical
//!   differentiation of received packets (which would amplify packet jitter).
//! - **μ̇₂ʳ = 0** in d/dt v_reʳ (the Hessian of H is not computed); μ₂ʳ only acts in the null
//!   space and is slowly varying.
//! - **Robot packet channel 1 force = 0.** The MP's (48) at the operator site has no MP-force
//!   term; the J_2re J_1re† Υ1 f̃_ee coupling of (49) is evaluated, undelayed, at the robot site.
//! - **Local regressor = device regressor only** (Phantom 14, pantograph 7 columns); the
//!   operator-impedance columns of (6)/(14) are not adapted (their estimate would cancel the
//!   operator's damping, the one term the free-motion stability relies on, see DESIGN.md);
//!   f̂*_h feed-forward and the sign term are off (α_h = 0), as in the experiments.
//! - **The admittance is part of the WMM plant τ_mp drives** ([`wmm_nominal`]): D_mp, M_mp
//!   are added to the nominal wheel viscous / inertia parameters.
//! - **θ̂(0) = 90 % of the model's nominal parameters**, bounds sign-aware [0.5, 1.5]×θ widened by
//!   a small absolute margin (1e-3 devices, 1e-2 WMM, in the parameter's own unit) so that
//!   parameters that are nominally zero (products of inertia, friction) can adapt a little.
//! - **Device pseudoinverses** are damped with (37) on the device's own σ_min (k0 = 1e-4,
//!   σ_min = 0.02 m/rad) so a Phantom or pantograph singularity never produces a huge torque.
//! - **Link loss.** Operator site: the last fresh robot packet is held with x̃̇ = 0 (if none was
//!   ever received: k_p·x̃ of the own device, i.e. no pull), so the operator feels the spring to
//!   where the robot holds plus the damping. Robot site: ẋʳ = Λ(x_hold − x) with the pose at the
//!   moment of the loss, ẍʳ = −Λẋ. Own filters keep running, so recovery is bumpless on the
//!   own side; the remote term switches from the held to the fresh packet (both sites held
//!   still meanwhile, so the jump is only what moved during the outage).
//! - **Discrete-time cap on 𝒦_re of the arm joints** ([`discrete_gain_cap`]): the model has no
//!   actuator armature, and Table I's 𝒦 on the light wrist joints makes the sampled 1 kHz loop
//!   unstable; each arm joint's 𝒦_i is capped at 0.5·M_ii(q_re0)/dt.
//!   Near the shoulder alignment the coupled modes need more: [`discrete_gain_scales`] scales
//!   each arm joint's 𝒦ρ each cycle so that the sampled coupled loop stays stable (the update
//!   (18) keeps the unscaled ρ).
//! - **Discrete-time guard on the operator site** ([`discrete_gain_scales`]): the same scaling
//!   as the arm's on each device's 𝒦_lo ρ, with the bare device's inertia, so a released
//!   handle stays stable.
//! - In tracking mode Υ1 f̃_ee is not used (Table I has no Υ; no contact), so ρ_re = v_reʳ − v_re.

use nalgebra::{SMatrix, SVector, Vector2, Vector3, Vector4};
use tandem_ipc::{Header, TaskSignal};
use tandem_model::{
    manipulability, manipulability_gradient, min_singular_value, Pantograph, Phantom, Wmm,
    PANTOGRAPH_PARAMS, PHANTOM_PARAMS, WMM_PARAMS,
};

use super::*;
use crate::config::TaskFrames;
use crate::gains::{Gains, LocalAdaptiveGains};
use crate::laws::adaptive::{
    eq13_local_rho, eq15_remote_rho, local_reference_joint_motion, remote_reference_joint_motion,
    AdaptiveConfig, AdaptiveInput, AdaptiveLaw, AdaptiveOutput,
};
use crate::laws::admittance::{Admittance, AdmittanceInput};
use crate::laws::force_filter::{FilteredForce, FilteredKinematics};
use crate::laws::singularity::{
    damped_weighted_pinv_and_derivative, eq35_tertiary_velocity, eq37_damping, SingularityGains,
};
use crate::laws::task_priority::{eq30_required_joint_motion, TaskPriorityTerms};
use crate::laws::teleop_primary::{
    PointMeasurement, PrimaryOperatorSite, PrimaryRobotSite, RequiredMotion, SitePacket,
    TeleopGains, TeleopSiteInput, TeleopSiteOutput,
};
use crate::laws::teleop_secondary::{
    SecondaryOperatorSite, SecondaryRobotInput, SecondaryRobotSite,
};
use crate::laws::trajectory::{desired_ee, desired_mp, tracking_required_motion, Scenario};
use crate::laws::Law;

/// Damping of the device pseudoinverses, (37) applied to the device Jacobian.
const DEVICE_K0: f64 = 1e-4;
const DEVICE_SIGMA_MIN: f64 = 0.02;
/// θ̂(0) as a fraction of the nominal parameters.
pub const THETA0_FRACTION: f64 = 0.9;

/// Nominal control period the discrete-time gain cap assumes (the paper's 1 kHz).
pub const NOMINAL_DT_S: f64 = 1e-3;
/// Cap of the per-joint discrete loop gain 𝒦_i·dt / M_ii (stability needs < 2).
pub const DISCRETE_GAIN_KAPPA: f64 = 0.5;

/// The WMM arm's 𝒦_re with the discrete-time cap 𝒦_i ≤ κ M_ii / dt on the arm joints (wheels
/// pass through the admittance and are not capped). Without it Table I's 𝒦 = 3 on the Gen3's
/// wrist (M_77 ≈ 2.4e-4 kg·m², no actuator armature in the model) gives 𝒦 dt / M = 12.5: the
/// sampled velocity loop τ = 𝒦(v_r − v_k) diverges at the sampling rate within a few cycles.
/// With κ = 0.5 joint 7 gets 𝒦 = 0.12 N·m·s, joint 5 1.67; joints 1–4 and 6 keep Table I.
pub fn discrete_gain_cap(k: &SVector<f64, 11>, m_diag: &SVector<f64, 11>) -> SVector<f64, 11> {
    SVector::<f64, 11>::from_fn(|i, _| {
        let cap = DISCRETE_GAIN_KAPPA * m_diag[i] / NOMINAL_DT_S;
        if i >= 4 && cap.is_finite() && cap > 0.0 {
            k[i].min(cap)
        } else {
            k[i]
        }
    })
}

/// Nominal WMM parameters as the adaptive law (15) sees them. The wheels are velocity-driven
/// through the admittance, so what τ_mp actually drives is M_mp v̇ + D_mp v (known: our own
/// software): D_mp enters the wheels' viscous columns and M_mp (mean) the wheel-inertia column
/// on top of the model's values. Without it Yθ̂ has no D_mp v term, the wheels settle at
/// 𝒦/(𝒦 + D_mp) ≈ 0.68 of v_reʳ and the MP lags by ≈ 2 cm on Scenario 1.
pub fn wmm_nominal(
    wmm: &Wmm,
    adm: &crate::laws::admittance::AdmittanceConfig<4>,
) -> SVector<f64, WMM_PARAMS> {
    let mut p = wmm.parameters();
    p[80] += adm.inertia.mean();
    for i in 0..4 {
        p[81 + i] += adm.damping[i];
    }
    p
}

/// Bound on the sampled loop gain of a joint velocity loop (stability needs < 2).
pub const DISCRETE_MODE_KAPPA: f64 = 1.0;

/// Discrete-time guard of a joint velocity loop τ = 𝒦ρ (no actuator armature in the models):
/// per-joint scales s_j ≤ 1 of 𝒦_j ρ_j such that the sampled loop q̇ₖ₊₁ − q̇ʳ = (I − dt M⁻¹𝒦S)
/// (q̇ₖ − q̇ʳ) is stable. M⁻¹𝒦S is similar to the SPD (𝒦S)^½M⁻¹(𝒦S)^½, so its eigenvalues are
/// real, positive and at most its 1-norm max_j s_j 𝒦_j Σ_i |M⁻¹_ij|; s_j caps each column at
/// [`DISCRETE_MODE_KAPPA`]/dt. Only the joints whose torque drives a light mode are scaled:
/// e.g. near the Gen3's shoulder alignment (q2 → 0) joints 1 and 3 (their difference mode has
/// almost no inertia; a uniform scale of the whole arm there cut every joint to 4 %), or every
/// joint of a bare haptic device (dt·𝒦/M ≈ 6–12 at 1 kHz with Table II's 𝒦_lo, stable only
/// while a hand adds inertia, so a released handle would oscillate). A non-invertible M gives
/// s = 1 (nothing better to do).
pub fn discrete_gain_scales<const N: usize>(
    m: &SMatrix<f64, N, N>,
    k: &SVector<f64, N>,
    dt_s: f64,
) -> SVector<f64, N> {
    let Some(chol) = m.cholesky() else {
        return SVector::repeat(1.0);
    };
    let minv = chol.inverse();
    SVector::<f64, N>::from_fn(|j, _| {
        let col: f64 = minv.column(j).iter().map(|v| v.abs()).sum();
        let g = dt_s * k[j].max(0.0) * col;
        if g.is_finite() && g > DISCRETE_MODE_KAPPA {
            DISCRETE_MODE_KAPPA / g
        } else {
            1.0
        }
    })
}

/// Robot-site operating mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Dual-user teleoperation (61)/(49).
    Teleop,
    /// Sec. VI-B trajectory tracking without operators.
    Tracking(Scenario),
}

/// Robot-site options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotOptions {
    pub mode: Mode,
    /// Execute the tertiary task (35).
    pub tertiary: bool,
}

impl Default for RobotOptions {
    fn default() -> Self {
        Self {
            mode: Mode::Teleop,
            tertiary: true,
        }
    }
}

/// θ̂(0) and sign-aware bounds from nominal parameters (see module doc).
pub fn parameter_bounds<const P: usize>(
    nominal: &SVector<f64, P>,
    abs_margin: f64,
) -> (SVector<f64, P>, SVector<f64, P>, SVector<f64, P>) {
    let theta0 = nominal * THETA0_FRACTION;
    let lower = nominal.map(|p| (0.5 * p).min(1.5 * p) - abs_margin);
    let upper = nominal.map(|p| (0.5 * p).max(1.5 * p) + abs_margin);
    (theta0, lower, upper)
}

fn local_adaptive_config<const N: usize, const P: usize>(
    g: &LocalAdaptiveGains,
    path: &str,
    nominal: &SVector<f64, P>,
) -> Result<AdaptiveConfig<N, P>, String> {
    let (theta0, lower, upper) = parameter_bounds(nominal, 1e-3);
    let cfg = AdaptiveConfig {
        k_gain: g
            .k_gain_nm_s
            .to_svector(&format!("{path}.k_gain_nm_s"))
            .map_err(|e| e.to_string())?,
        rate: SVector::repeat(g.rate),
        lower,
        upper,
        theta0,
        sign_gain_alpha_h: g.sign_gain_alpha_h,
    };
    cfg.validate().map_err(|e| format!("{path}: {e}"))?;
    Ok(cfg)
}

fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// A received channel as a law packet (remote x̃̈, f̃̇ unknown → 0, see module doc).
fn packet_in<const N: usize>(s: &TaskSignal) -> SitePacket<N> {
    let mut p = SitePacket::<N>::default();
    let dim = (s.dim as usize).min(N);
    for i in 0..dim {
        p.kin.x_m[i] = finite_or_zero(s.x[i]);
        p.kin.xdot_m_s[i] = finite_or_zero(s.xd[i]);
        p.force.f_n[i] = finite_or_zero(s.f[i]);
    }
    p
}

fn signal_out<const N: usize>(kin: &FilteredKinematics<N>, f: &SVector<f64, N>) -> TaskSignal {
    let mut s = TaskSignal {
        dim: N as u32,
        ..Default::default()
    };
    for i in 0..N {
        s.x[i] = finite_or_zero(kin.x_m[i]);
        s.xd[i] = finite_or_zero(kin.xdot_m_s[i]);
        s.f[i] = finite_or_zero(f[i]);
    }
    s
}

fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}

/// One local robot's adaptive joint controller (13)–(14), (18)–(19): the part after the teleop law.
#[derive(Debug, Clone, Copy)]
struct LocalJoint<const N: usize, const P: usize> {
    law: AdaptiveLaw<N, P, N>,
    k_gain: SVector<f64, N>,
    /// Last cycle's discrete-time guard scale (1 = none).
    scale: f64,
    upsilon: SVector<f64, N>,
    last_pinv: (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
    out: AdaptiveOutput<N, P>,
}

impl<const N: usize, const P: usize> LocalJoint<N, P> {
    fn new(cfg: AdaptiveConfig<N, P>, upsilon: SVector<f64, N>) -> Result<Self, String> {
        Ok(Self {
            k_gain: cfg.k_gain,
            scale: 1.0,
            law: AdaptiveLaw::new(cfg).map_err(|e| e.to_string())?,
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
}

/// Per-device measurement in the device's relative task coordinates.
struct DeviceKin<const N: usize> {
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    x: SVector<f64, N>,
    j: SMatrix<f64, N, N>,
    jd: SMatrix<f64, N, N>,
    f: SVector<f64, N>,
}

fn device_state<const N: usize>(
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
    /// [`discrete_gain_scales`].
    pub gain_scale: [f64; 2],
}

/// The seed-000 operator-site controller (Phantom = device 0, Quanser pantograph = device 1).
#[derive(Debug, Clone)]
pub struct Seed000Operator {
    phantom: Phantom,
    panto: Pantograph,
    g1: TeleopGains<3>,
    g2: TeleopGains<2>,
    law1: PrimaryOperatorSite<3>,
    law2: SecondaryOperatorSite<2>,
    ad1: LocalJoint<3, PHANTOM_PARAMS>,
    ad2: LocalJoint<2, PANTOGRAPH_PARAMS>,
    off1: Vector3<f64>,
    off2: Vector2<f64>,
    frames: TaskFrames,
    /// The activation origin is set (first activation).
    origin_set: bool,
    hold1: SitePacket<3>,
    hold2: SitePacket<2>,
    have_robot: bool,
    was_fresh: bool,
    out1: TeleopSiteOutput<3>,
    out2: TeleopSiteOutput<2>,
    seq: u64,
    /// Last cycle's diagnostics.
    pub diag: OperatorDiag,
}

impl Seed000Operator {
    /// Builds the controller from a gains profile (needs primary, secondary, local1, local2).
    pub fn new(gains: &Gains) -> Result<Self, String> {
        let g1 = gains.primary_gains().map_err(|e| e.to_string())?;
        let g2 = gains.secondary_gains().map_err(|e| e.to_string())?;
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
        Ok(Self {
            phantom,
            panto,
            g1,
            g2,
            law1: PrimaryOperatorSite::new(g1).map_err(|e| format!("profile.primary: {e}"))?,
            law2: SecondaryOperatorSite::new(g2).map_err(|e| format!("profile.secondary: {e}"))?,
            ad1: LocalJoint::new(c1, g1.upsilon_s_per_kg)?,
            ad2: LocalJoint::new(c2, g2.upsilon_s_per_kg)?,
            off1: Vector3::zeros(),
            off2: Vector2::zeros(),
            frames: TaskFrames::default(),
            origin_set: false,
            hold1: SitePacket::default(),
            hold2: SitePacket::default(),
            have_robot: false,
            was_fresh: false,
            out1: TeleopSiteOutput::default(),
            out2: TeleopSiteOutput::default(),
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
        (*self.ad1.law.theta_hat(), *self.ad2.law.theta_hat())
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
            x: r * (self.phantom.position(&q) - self.off1),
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
            x: r * (k.p3 - self.off2),
            j: r * k.jacobian,
            jd: r * jd,
            q,
            qd,
            f: r * f,
        })
    }

    /// The robot channels to use this cycle: fresh, or held (see module doc).
    fn remote_packets(&mut self, input: &OperatorIn, x1: &Vector3<f64>, x2: &Vector2<f64>) {
        if input.robot_fresh {
            self.hold1 = packet_in::<3>(&input.robot.channels[0]);
            self.hold2 = packet_in::<2>(&input.robot.channels[1]);
            self.have_robot = true;
        } else {
            if self.was_fresh || !self.have_robot {
                if !self.have_robot {
                    self.hold1.kin.x_m = self.g1.k_p.component_mul(x1);
                    self.hold2.kin.x_m = self.g2.k_p.component_mul(x2);
                    self.hold1.force = FilteredForce::default();
                }
                self.hold1.kin.xdot_m_s = Vector3::zeros();
                self.hold2.kin.xdot_m_s = Vector2::zeros();
            }
            self.hold1.kin.xddot_m_s2 = Vector3::zeros();
            self.hold2.kin.xddot_m_s2 = Vector2::zeros();
        }
        self.was_fresh = input.robot_fresh;
        self.diag.holding = !input.robot_fresh;
    }
}

/// The part of a local robot's cycle after the teleop law: (13)/(14)/(19) → torques.
#[allow(clippy::too_many_arguments)]
fn local_torque<const N: usize, const P: usize>(
    ad: &mut LocalJoint<N, P>,
    dt: f64,
    k: &DeviceKin<N>,
    m: &SMatrix<f64, N, N>,
    sigma: f64,
    out: &TeleopSiteOutput<N>,
    regressor: impl Fn(&SVector<f64, N>, &SVector<f64, N>) -> Option<SMatrix<f64, N, P>>,
) -> SVector<f64, N> {
    let (jp, jpd) = ad.pinv(&k.j, &k.jd, sigma);
    let (qdr, refv, refa) = local_reference_joint_motion(
        &jp,
        &jpd,
        &out.required.xdot_m_s,
        &out.required.xddot_m_s2,
        &ad.upsilon,
        &out.force.f_n,
        &out.force.fdot_n_s,
    );
    let rho = eq13_local_rho(&qdr, &k.qd, &jp, &ad.upsilon, &out.force.f_n);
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
    ad.law.step(dt, &inp, &mut ad.out);
    // discrete-time guard, see `discrete_gain_scales` (bare device: a released handle is stable)
    let sc = discrete_gain_scales(
        m,
        &ad.k_gain,
        NOMINAL_DT_S.max(if dt.is_finite() { dt } else { 0.0 }),
    );
    ad.scale = sc.min();
    let mut tau = ad.out.tau;
    for i in 0..N {
        tau[i] -= (1.0 - sc[i]) * ad.k_gain[i] * inp.rho[i];
    }
    tau.map(finite_or_zero)
}

impl OperatorController for Seed000Operator {
    /// New gains between cycles: (60)/(48) and (13)/(19) through their `configure`, which keeps
    /// the filter states and θ̂ (clamped into the new bounds). Υ couples the two sites'
    /// reference motions, so a change of it is refused (restart both sites).
    fn reload(&mut self, gains: &Gains) -> Result<(), String> {
        let g1 = gains.primary_gains().map_err(|e| e.to_string())?;
        let g2 = gains.secondary_gains().map_err(|e| e.to_string())?;
        if g1.upsilon_s_per_kg != self.g1.upsilon_s_per_kg
            || g2.upsilon_s_per_kg != self.g2.upsilon_s_per_kg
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
        self.law1.configure(&g1).map_err(e)?;
        self.law2.configure(&g2).map_err(e)?;
        self.ad1.law.configure(&c1).map_err(e)?;
        self.ad2.law.configure(&c2).map_err(e)?;
        // the discrete-time guard scales the law's 𝒦ρ: it must see the same 𝒦
        self.ad1.k_gain = c1.k_gain;
        self.ad2.k_gain = c2.k_gain;
        self.g1 = g1;
        self.g2 = g2;
        Ok(())
    }

    fn activate(&mut self, input: &OperatorIn) {
        let (q1, _, f1) = device_state::<3>(&input.devices[0]);
        let (q2, _, f2) = device_state::<2>(&input.devices[1]);
        if !self.origin_set {
            self.off1 = self.phantom.position(&q1);
            self.off2 = self
                .panto
                .position(&q2)
                .unwrap_or_else(|_| Vector2::zeros());
            self.origin_set = true;
        }
        let m1 = PointMeasurement {
            x_m: self.frames.primary * (self.phantom.position(&q1) - self.off1),
            xdot_m_s: Vector3::zeros(),
            f_n: self.frames.primary * f1,
        };
        let m2 = PointMeasurement {
            x_m: self.frames.secondary
                * (self.panto.position(&q2).unwrap_or(self.off2) - self.off2),
            xdot_m_s: Vector2::zeros(),
            f_n: self.frames.secondary * f2,
        };
        self.law1.activate(&TeleopSiteInput {
            own: m1,
            remote: SitePacket::default(),
        });
        self.law2.activate(&TeleopSiteInput {
            own: m2,
            remote: SitePacket::default(),
        });
        self.ad1.law.activate(&AdaptiveInput::default());
        self.ad2.law.activate(&AdaptiveInput::default());
        self.have_robot = false;
        self.was_fresh = false;
        self.hold1 = SitePacket::default();
        self.hold2 = SitePacket::default();
    }

    fn step(&mut self, input: &OperatorIn, out: &mut OperatorOut) {
        let dt = input.dt_s;
        out.torque = [[0.0; tandem_ipc::MAX_JOINTS]; 2];
        let k1 = self.phantom_kin(&input.devices[0]);
        let k2 = self.panto_kin(&input.devices[1]);
        let x2 = k2.as_ref().map(|k| k.x).unwrap_or_else(Vector2::zeros);
        self.remote_packets(input, &k1.x, &x2);

        // device 0: Phantom ↔ EE, (60)
        let own1 = PointMeasurement {
            x_m: k1.x,
            xdot_m_s: k1.j * k1.qd,
            f_n: k1.f,
        };
        self.law1.step(
            dt,
            &TeleopSiteInput {
                own: own1,
                remote: self.hold1,
            },
            &mut self.out1,
        );
        let sigma1 = crate::laws::singularity::min_singular_value_3xn(&k1.j);
        let phantom = self.phantom;
        let m1 = self.phantom.mass_matrix(&k1.q);
        let tau1 = local_torque(&mut self.ad1, dt, &k1, &m1, sigma1, &self.out1, |v, a| {
            Some(phantom.regressor(&k1.q, &k1.qd, v, a))
        });
        if input.devices[0].dof == 3 {
            for i in 0..3 {
                out.torque[0][i] = tau1[i];
            }
        }

        // device 1: pantograph ↔ MP, delayed (48)
        if let Some(k2) = k2 {
            let own2 = PointMeasurement {
                x_m: k2.x,
                xdot_m_s: k2.j * k2.qd,
                f_n: k2.f,
            };
            self.law2.step(
                dt,
                &TeleopSiteInput {
                    own: own2,
                    remote: self.hold2,
                },
                &mut self.out2,
            );
            let sigma2 = tandem_model::manip::min_singular_value2(&k2.j);
            let panto = self.panto;
            let m2 = panto
                .mass_matrix(&k2.q)
                .unwrap_or_else(|_| SMatrix::<f64, 2, 2>::identity());
            let tau2 = local_torque(&mut self.ad2, dt, &k2, &m2, sigma2, &self.out2, |v, a| {
                panto.regressor(&k2.q, &k2.qd, v, a).ok()
            });
            if input.devices[1].dof == 2 {
                for i in 0..2 {
                    out.torque[1][i] = tau2[i];
                }
            }
        }
        self.diag.x1 = k1.x;
        self.diag.x2 = x2;
        self.diag.gain_scale = [self.ad1.scale, self.ad2.scale];

        self.seq += 1;
        out.packet.header = Header::valid(self.seq, 0, 0);
        out.packet.channel_count = 2;
        out.packet.channels[0] = signal_out(&self.out1.packet.kin, &self.out1.packet.force.f_n);
        out.packet.channels[1] = signal_out(&self.out2.packet.kin, &self.out2.packet.force.f_n);
    }
}

/// Robot-site diagnostics (last cycle).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RobotDiag {
    /// x_ee relative to activation, m.
    pub x_ee: Vector3<f64>,
    /// x_mp relative to activation, m.
    pub x_mp: Vector2<f64>,
    /// Tracking mode: x_eeᵈ − x_ee, x_mpᵈ − x_mp.
    pub e_ee: Vector3<f64>,
    pub e_mp: Vector2<f64>,
    /// H = det(J_ma J_maᵀ).
    pub h: f64,
    /// k_d of (37).
    pub k_d: f64,
    /// Wheel torques τ_mp fed to the admittance, N·m.
    pub tau_wheels: Vector4<f64>,
    /// Holding (operator link lost).
    pub holding: bool,
    /// Smallest per-joint scale of the arm's 𝒦ρ this cycle (1 = none), see
    /// [`discrete_gain_scales`].
    pub arm_gain_scale: f64,
    /// The arm torques' split: feedback 𝒦ρ (scaled) and model Y θ̂, N·m.
    pub arm_tau_feedback: SVector<f64, 7>,
    pub arm_tau_model: SVector<f64, 7>,
}

/// Teleop-mode robot-site laws.
#[derive(Debug, Clone, Copy)]
struct RobotTeleop {
    g1: TeleopGains<3>,
    g2: TeleopGains<2>,
    p1: PrimaryRobotSite<3>,
    p2: SecondaryRobotSite<2, 3>,
    o1: TeleopSiteOutput<3>,
    o2: TeleopSiteOutput<2>,
}

/// The seed-000 robot-site controller.
#[derive(Debug, Clone)]
pub struct Seed000Robot {
    wmm: Wmm,
    opts: RobotOptions,
    teleop: Option<RobotTeleop>,
    gamma_e: Vector3<f64>,
    gamma_p: Vector2<f64>,
    sing: SingularityGains,
    upsilon1: Vector3<f64>,
    adaptive: AdaptiveLaw<11, WMM_PARAMS, 3>,
    k_gain: SVector<f64, 11>,
    ad_out: AdaptiveOutput<11, WMM_PARAMS>,
    bounds: (SVector<f64, WMM_PARAMS>, SVector<f64, WMM_PARAMS>),
    admittance: Admittance<4>,
    last_terms: Option<TaskPriorityTerms<3, 2, 11>>,
    off_ee: Vector3<f64>,
    off_mp: Vector2<f64>,
    hold_ee: Vector3<f64>,
    hold_mp: Vector2<f64>,
    was_fresh: bool,
    /// The activation origin and t0 are set (first activation).
    origin_set: bool,
    /// The teleop origin was indexed against the first fresh operator packet.
    indexed: bool,
    t0: f64,
    seq: u64,
    /// Last cycle's diagnostics.
    pub diag: RobotDiag,
}

impl Seed000Robot {
    /// Builds the controller. Teleop needs `primary`/`secondary`; tracking needs `trajectory`.
    pub fn new(gains: &Gains, opts: RobotOptions) -> Result<Self, String> {
        let wmm = Wmm::default();
        let adm = gains.admittance_config().map_err(|e| e.to_string())?;
        let (theta0, lower, upper) = parameter_bounds(&wmm_nominal(&wmm, &adm), 1e-2);
        let k_gain = discrete_gain_cap(
            &gains.remote_k_gain().map_err(|e| e.to_string())?,
            &wmm.mass_matrix(&tandem_model::q_re0()).diagonal(),
        );
        let cfg = AdaptiveConfig {
            k_gain,
            rate: SVector::repeat(gains.remote.rate),
            lower,
            upper,
            theta0,
            sign_gain_alpha_h: 0.0,
        };
        let k_gain = cfg.k_gain;
        let adaptive = AdaptiveLaw::new(cfg).map_err(|e| format!("profile.remote: {e}"))?;
        let admittance = Admittance::new(gains.admittance_config().map_err(|e| e.to_string())?)
            .map_err(|e| format!("profile.admittance: {e}"))?;
        let sing = gains.singularity_gains();
        sing.validate()
            .map_err(|e| format!("profile.redundancy: {e}"))?;
        let (teleop, gamma_e, gamma_p, upsilon1) = match opts.mode {
            Mode::Teleop => {
                let g1 = gains.primary_gains().map_err(|e| e.to_string())?;
                let g2 = gains.secondary_gains().map_err(|e| e.to_string())?;
                let t = RobotTeleop {
                    g1,
                    g2,
                    p1: PrimaryRobotSite::new(g1).map_err(|e| format!("profile.primary: {e}"))?,
                    p2: SecondaryRobotSite::new(g2, g1.upsilon_s_per_kg)
                        .map_err(|e| format!("profile.secondary: {e}"))?,
                    o1: TeleopSiteOutput::default(),
                    o2: TeleopSiteOutput::default(),
                };
                (
                    Some(t),
                    Vector3::zeros(),
                    Vector2::zeros(),
                    g1.upsilon_s_per_kg,
                )
            }
            Mode::Tracking(_) => {
                let t = gains.trajectory.as_ref().ok_or(
                    "profile.trajectory: section missing (required by mode = \"tracking\")",
                )?;
                let ge = t
                    .gamma_e_per_s
                    .to_svector::<3>("profile.trajectory.gamma_e_per_s")
                    .map_err(|e| e.to_string())?;
                let gp = t
                    .gamma_p_per_s
                    .to_svector::<2>("profile.trajectory.gamma_p_per_s")
                    .map_err(|e| e.to_string())?;
                (None, ge, gp, Vector3::zeros())
            }
        };
        Ok(Self {
            wmm,
            opts,
            teleop,
            gamma_e,
            gamma_p,
            sing,
            upsilon1,
            adaptive,
            k_gain,
            ad_out: AdaptiveOutput::default(),
            bounds: (lower, upper),
            admittance,
            last_terms: None,
            off_ee: Vector3::zeros(),
            off_mp: Vector2::zeros(),
            hold_ee: Vector3::zeros(),
            hold_mp: Vector2::zeros(),
            was_fresh: false,
            origin_set: false,
            indexed: false,
            t0: 0.0,
            seq: 0,
            diag: RobotDiag::default(),
        })
    }

    /// θ̂ of the WMM.
    pub fn theta_hat(&self) -> &SVector<f64, WMM_PARAMS> {
        self.adaptive.theta_hat()
    }

    /// (lower, upper) bounds of θ̂.
    pub fn theta_bounds(&self) -> &(SVector<f64, WMM_PARAMS>, SVector<f64, WMM_PARAMS>) {
        &self.bounds
    }

    /// The activation poses (x_ee, x_mp) the task coordinates are relative to.
    pub fn origin(&self) -> (Vector3<f64>, Vector2<f64>) {
        (self.off_ee, self.off_mp)
    }

    fn inputs(input: &RobotIn) -> (SVector<f64, 10>, SVector<f64, 11>) {
        (
            SVector::<f64, 10>::from_fn(|i, _| finite_or_zero(input.q_re[i])),
            SVector::<f64, 11>::from_fn(|i, _| finite_or_zero(input.v_re[i])),
        )
    }
}

fn hold_motion<const N: usize>(
    lambda: &SVector<f64, N>,
    hold: &SVector<f64, N>,
    x: &SVector<f64, N>,
    xd: &SVector<f64, N>,
) -> RequiredMotion<N> {
    RequiredMotion {
        xdot_m_s: lambda.component_mul(&(hold - x)),
        xddot_m_s2: -lambda.component_mul(xd),
    }
}

impl RobotController for Seed000Robot {
    /// No ramp: the activation restarts the filters at the measurement, keeps θ̂ and the task
    /// origin, and the first torque already carries the model's gravity compensation Y θ̂
    /// (a ramp from 0 would drop the arm from the plant's gravity-compensated hold).
    fn ramp_in(&self) -> bool {
        false
    }

    /// New gains between cycles, as [`Seed000Operator`]'s reload: (15)/(19) keeps θ̂, the
    /// filters of (61)/(49) and the admittance velocity are kept; Υ1 cannot change.
    fn reload(&mut self, gains: &Gains) -> Result<(), String> {
        let adm = gains.admittance_config().map_err(|e| e.to_string())?;
        adm.validate()
            .map_err(|e| format!("profile.admittance: {e}"))?;
        let (_, lower, upper) = parameter_bounds(&wmm_nominal(&self.wmm, &adm), 1e-2);
        let k_gain = discrete_gain_cap(
            &gains.remote_k_gain().map_err(|e| e.to_string())?,
            &self.wmm.mass_matrix(&tandem_model::q_re0()).diagonal(),
        );
        let cfg = AdaptiveConfig {
            k_gain,
            rate: SVector::repeat(gains.remote.rate),
            lower,
            upper,
            theta0: *self.adaptive.theta_hat(),
            sign_gain_alpha_h: 0.0,
        };
        cfg.validate().map_err(|e| format!("profile.remote: {e}"))?;
        let sing = gains.singularity_gains();
        sing.validate()
            .map_err(|e| format!("profile.redundancy: {e}"))?;
        let teleop = match &self.teleop {
            Some(t) => {
                let g1 = gains.primary_gains().map_err(|e| e.to_string())?;
                let g2 = gains.secondary_gains().map_err(|e| e.to_string())?;
                if g1.upsilon_s_per_kg != t.g1.upsilon_s_per_kg {
                    return Err(
                        "profile.primary.upsilon_s_per_kg: cannot change at runtime (restart)"
                            .into(),
                    );
                }
                g1.validate().map_err(|e| format!("profile.primary: {e}"))?;
                g2.validate()
                    .map_err(|e| format!("profile.secondary: {e}"))?;
                Some((g1, g2))
            }
            None => None,
        };
        let tracking = match (&self.teleop, &gains.trajectory) {
            (Some(_), _) => None,
            (None, Some(t)) => Some((
                t.gamma_e_per_s
                    .to_svector::<3>("profile.trajectory.gamma_e_per_s")
                    .map_err(|e| e.to_string())?,
                t.gamma_p_per_s
                    .to_svector::<2>("profile.trajectory.gamma_p_per_s")
                    .map_err(|e| e.to_string())?,
            )),
            (None, None) => {
                return Err("profile.trajectory: required by mode = \"tracking\"".into())
            }
        };
        // all valid: nothing below can fail
        let e = |e: crate::laws::LawError| e.to_string();
        self.adaptive.configure(&cfg).map_err(e)?;
        self.admittance.configure(&adm).map_err(e)?;
        if let (Some(t), Some((g1, g2))) = (&mut self.teleop, teleop) {
            t.p1.configure(&g1).map_err(e)?;
            t.p2.configure(&g2).map_err(e)?;
            t.g1 = g1;
            t.g2 = g2;
        }
        if let Some((ge, gp)) = tracking {
            self.gamma_e = ge;
            self.gamma_p = gp;
        }
        self.k_gain = cfg.k_gain;
        self.bounds = (lower, upper);
        self.sing = sing;
        Ok(())
    }

    fn activate(&mut self, input: &RobotIn) {
        let (q, v) = Self::inputs(input);
        if !self.origin_set {
            // first activation: the task origin and the tracking clock (see module doc)
            self.off_ee = self.wmm.ee_position(&q);
            self.off_mp = Wmm::mp_position(&q);
            self.t0 = input.t_s;
            self.origin_set = true;
        }
        let x_ee = self.wmm.ee_position(&q) - self.off_ee;
        let x_mp = Wmm::mp_position(&q) - self.off_mp;
        // until a fresh operator packet arrives, hold where the robot is
        self.hold_ee = x_ee;
        self.hold_mp = x_mp;
        self.was_fresh = false;
        let f = Vector3::new(input.f_ee[0], input.f_ee[1], input.f_ee[2]).map(finite_or_zero);
        if let Some(t) = &mut self.teleop {
            t.p1.activate(&TeleopSiteInput {
                own: PointMeasurement {
                    x_m: x_ee,
                    xdot_m_s: Vector3::zeros(),
                    f_n: f,
                },
                remote: SitePacket::default(),
            });
            t.p2.activate(&SecondaryRobotInput {
                own: PointMeasurement {
                    x_m: x_mp,
                    xdot_m_s: Vector2::zeros(),
                    f_n: Vector2::zeros(),
                },
                ..SecondaryRobotInput::default()
            });
        }
        self.adaptive.activate(&AdaptiveInput::default());
        self.admittance.activate(&AdmittanceInput {
            tau_nm: Vector4::zeros(),
            v_measured_rad_s: Vector4::new(v[0], v[1], v[2], v[3]),
        });
    }

    fn step(&mut self, input: &RobotIn, out: &mut RobotOut) {
        let dt = input.dt_s;
        let (q, v) = Self::inputs(input);
        let f_ee = Vector3::new(input.f_ee[0], input.f_ee[1], input.f_ee[2]).map(finite_or_zero);
        let w = &self.wmm;

        // kinematics: x_ee, J_1re, J̇_1re (one FK pass), x_mp, J_2re, J̇_2re
        let fr = w.chain.frames(&q);
        let qdot_u = w.q_dot(&q, &v);
        let s = w.s_q(q[2]);
        let sd = w.s_q_dot(q[2], qdot_u[2]);
        let ju = w.chain.position_jacobian(&fr);
        let jud = w
            .chain
            .jacobian_dot(&fr, &qdot_u)
            .fixed_rows::<3>(0)
            .into_owned();
        let j1 = ju * s;
        let j1d = jud * s + ju * sd;
        let j2 = w.j2(&q);
        let j2d = w.j2_dot(&q, &v);
        // teleop: index the origin once against the first fresh operator packet, so that the
        // robot's pose now corresponds to k_p x̃_lo now (a robot site restarted mid-task would
        // otherwise take its current pose for the operator's origin and jump to close the gap)
        if input.operator_fresh && !self.indexed {
            if let Some(t) = &mut self.teleop {
                let r1 = packet_in::<3>(&input.operator.channels[0]);
                let r2 = packet_in::<2>(&input.operator.channels[1]);
                self.off_ee = fr.tool_pos - t.g1.k_p.component_mul(&r1.kin.x_m);
                self.off_mp = Wmm::mp_position(&q) - t.g2.k_p.component_mul(&r2.kin.x_m);
                let (xe, xm) = (
                    fr.tool_pos - self.off_ee,
                    Wmm::mp_position(&q) - self.off_mp,
                );
                t.p1.activate(&TeleopSiteInput {
                    own: PointMeasurement {
                        x_m: xe,
                        xdot_m_s: Vector3::zeros(),
                        f_n: f_ee,
                    },
                    remote: SitePacket::default(),
                });
                t.p2.activate(&SecondaryRobotInput {
                    own: PointMeasurement {
                        x_m: xm,
                        xdot_m_s: Vector2::zeros(),
                        f_n: Vector2::zeros(),
                    },
                    ..SecondaryRobotInput::default()
                });
                self.hold_ee = xe;
                self.hold_mp = xm;
            }
            self.indexed = true;
        }
        let x_ee = fr.tool_pos - self.off_ee;
        let x_mp = Wmm::mp_position(&q) - self.off_mp;
        let xd_ee = j1 * v;
        let xd_mp = j2 * v;

        // arm manipulability: H, ∇H (35), σ_ma → k_d (37)
        let fa = w.arm.frames(&Wmm::q_ma(&q));
        let jma = w.arm.position_jacobian(&fa);
        let h = manipulability(&jma);
        let sigma = min_singular_value(&jma);
        let k_d = eq37_damping(sigma, self.sing.k0, self.sing.sigma_min);
        let eye = SMatrix::<f64, 11, 11>::identity();
        if let Ok(t) = TaskPriorityTerms::new(&j1, &j1d, &j2, &j2d, &eye, k_d) {
            if all_finite(&t.j1_pinv) && all_finite(&t.j2n1_pinv) && all_finite(&t.j2n1_pinv_dot) {
                self.last_terms = Some(t);
            }
        }
        let Some(terms) = self.last_terms.as_ref() else {
            // no valid resolution yet: zero torques, wheels decelerate through the admittance
            out.arm_torque = [0.0; 7];
            let mut vw = Vector4::zeros();
            self.admittance.step(
                dt,
                &AdmittanceInput {
                    tau_nm: Vector4::zeros(),
                    v_measured_rad_s: Vector4::zeros(),
                },
                &mut vw,
            );
            out.wheel_velocity = [vw[0], vw[1], vw[2], vw[3]];
            return;
        };

        // required Cartesian motions
        let fresh = input.operator_fresh;
        if !fresh && self.was_fresh {
            self.hold_ee = x_ee;
            self.hold_mp = x_mp;
        }
        self.was_fresh = fresh;
        let (req_ee, req_mp, ft_ee, kin_ee, kin_mp);
        match (&mut self.teleop, self.opts.mode) {
            (Some(t), Mode::Teleop) => {
                t.p1.step(
                    dt,
                    &TeleopSiteInput {
                        own: PointMeasurement {
                            x_m: x_ee,
                            xdot_m_s: xd_ee,
                            f_n: f_ee,
                        },
                        remote: packet_in::<3>(&input.operator.channels[0]),
                    },
                    &mut t.o1,
                );
                t.p2.step(
                    dt,
                    &SecondaryRobotInput {
                        own: PointMeasurement {
                            x_m: x_mp,
                            xdot_m_s: xd_mp,
                            f_n: Vector2::zeros(),
                        },
                        remote: packet_in::<2>(&input.operator.channels[1]),
                        j2_j1pinv: terms.j2_j1pinv,
                        j2_j1pinv_dot: terms.j2_j1pinv_dot,
                        ft_ee: t.o1.force,
                    },
                    &mut t.o2,
                );
                if fresh {
                    req_ee = t.o1.required;
                    req_mp = t.o2.required;
                } else {
                    req_ee = hold_motion(&t.g1.lambda_per_s, &self.hold_ee, &x_ee, &xd_ee);
                    req_mp = hold_motion(&t.g2.lambda_per_s, &self.hold_mp, &x_mp, &xd_mp);
                }
                ft_ee = t.o1.force;
                kin_ee = t.o1.packet.kin;
                kin_mp = t.o2.packet.kin;
            }
            (_, mode) => {
                let sc = match mode {
                    Mode::Tracking(sc) => sc,
                    Mode::Teleop => Scenario::S1,
                };
                let tt = input.t_s - self.t0;
                let de = desired_ee(&Vector3::zeros(), sc.r_ee_m, tt);
                let dm = desired_mp(&Vector2::zeros(), sc.r_mp_m, tt);
                req_ee = tracking_required_motion(&de, &self.gamma_e, &x_ee, &xd_ee);
                req_mp = tracking_required_motion(&dm, &self.gamma_p, &x_mp, &xd_mp);
                self.diag.e_ee = de.x_m - x_ee;
                self.diag.e_mp = dm.x_m - x_mp;
                ft_ee = FilteredForce::default();
                kin_ee = FilteredKinematics {
                    x_m: x_ee,
                    xdot_m_s: xd_ee,
                    xddot_m_s2: Vector3::zeros(),
                };
                kin_mp = FilteredKinematics {
                    x_m: x_mp,
                    xdot_m_s: xd_mp,
                    xddot_m_s2: Vector2::zeros(),
                };
            }
        }

        // (35) tertiary task, (30) resolution
        let mu: SVector<f64, 11> = if self.opts.tertiary {
            let grad = manipulability_gradient(&w.arm, &fa);
            eq35_tertiary_velocity::<11, 7>(self.sing.eta, &grad)
        } else {
            SVector::zeros()
        };
        let (vr, vrd) = eq30_required_joint_motion(
            terms,
            &req_ee.xdot_m_s,
            &req_ee.xddot_m_s2,
            &req_mp.xdot_m_s,
            &req_mp.xddot_m_s2,
            &mu,
            &SVector::zeros(),
        );

        // (15)/(16): ρ_re, regressor at the reference motion, adaptive law
        let (refv, refa) = remote_reference_joint_motion(
            &vr,
            &vrd,
            &terms.j1_pinv,
            &terms.j1_pinv_dot,
            &self.upsilon1,
            &ft_ee.f_n,
            &ft_ee.fdot_n_s,
        );
        let rho = eq15_remote_rho(&vr, &v, &terms.j1_pinv, &self.upsilon1, &ft_ee.f_n);
        let rho = if all_finite(&rho) {
            rho
        } else {
            SVector::zeros()
        };
        let y = w
            .regressor(&q, &v, &refv, &refa)
            .ok()
            .filter(all_finite)
            .unwrap_or_else(SMatrix::zeros);
        let inp = AdaptiveInput {
            y,
            rho,
            j: j1,
            f_star_n: None,
        };
        self.adaptive.step(dt, &inp, &mut self.ad_out);
        // discrete-time guard on the coupled arm modes (see `discrete_gain_scales`)
        let m_u = w.chain.mass_matrix(&fr);
        let m_arm = m_u.fixed_view::<7, 7>(3, 3).into_owned();
        let k_arm = self.k_gain.fixed_rows::<7>(4).into_owned();
        let sc = discrete_gain_scales(
            &m_arm,
            &k_arm,
            NOMINAL_DT_S.max(if dt.is_finite() { dt } else { 0.0 }),
        );
        let mut tau = self.ad_out.tau;
        for i in 0..7 {
            tau[4 + i] -= (1.0 - sc[i]) * k_arm[i] * rho[4 + i];
        }
        let tau = tau.map(finite_or_zero);
        self.diag.arm_gain_scale = sc.min();
        for i in 0..7 {
            self.diag.arm_tau_feedback[i] = sc[i] * k_arm[i] * rho[4 + i];
            self.diag.arm_tau_model[i] = tau[4 + i] - self.diag.arm_tau_feedback[i];
        }

        // E_re τ_re: arm torques direct, wheel torques through the admittance
        for i in 0..7 {
            out.arm_torque[i] = tau[4 + i];
        }
        let tau_w = Vector4::new(tau[0], tau[1], tau[2], tau[3]);
        let mut vw = Vector4::zeros();
        self.admittance.step(
            dt,
            &AdmittanceInput {
                tau_nm: tau_w,
                v_measured_rad_s: Vector4::new(v[0], v[1], v[2], v[3]),
            },
            &mut vw,
        );
        for i in 0..4 {
            out.wheel_velocity[i] = finite_or_zero(vw[i]);
        }

        self.diag.x_ee = x_ee;
        self.diag.x_mp = x_mp;
        self.diag.h = h;
        self.diag.k_d = k_d;
        self.diag.tau_wheels = tau_w;
        self.diag.holding = !fresh && self.opts.mode == Mode::Teleop;

        self.seq += 1;
        out.packet.header = Header::valid(self.seq, 0, 0);
        out.packet.channel_count = 2;
        out.packet.channels[0] = signal_out(&kin_ee, &ft_ee.f_n);
        out.packet.channels[1] = signal_out(&kin_mp, &Vector2::zeros());
    }
}
