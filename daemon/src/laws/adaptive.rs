//! Joint-level adaptive control, Sec. II-C: the control laws (13)/(15), their regressor
//! arguments (14)/(16), the update signal (18) and the projection-based update (19) with the
//! 𝒫 function of Definition 1 (supplementary).
//!
//! Generic over N joints (or WMM velocity inputs), P parameters and the Cartesian dimension M
//! of the local robot's interaction point. The regressor Y (N×P) is an input: the model crate
//! computes it from (q, q̇, the reference velocity q̇ʳ − J†Υf̃ and its derivative), which
//! [`local_reference_joint_motion`] / [`remote_reference_joint_motion`] provide.
//!
//! # Reference accelerations without numerical differentiation
//! d/dt(q̇ʳ − J†Υf̃) = J̇†ẋʳ + J†ẍʳ − J̇†Υf̃ − J†Υf̃̇ with ẍʳ from the teleop law's own analytic
//! derivative (see `teleop_primary`), J̇† from J̇ (see `singularity::damped_weighted_pinv_and_derivative`)
//! and f̃̇ = C(f − f̃) from (17). Neither accelerations nor force derivatives are measured.
//!
//! # The one-cycle algebraic loop through the force sensor (DESIGN.md pitfall)
//! f̃̇ = C(f − f̃) contains the *raw* measured force f, and on a local robot f contains the
//! operator's inertial reaction −M_h ẍ_lo. The reference acceleration therefore feeds the
//! measured force back into the torque within one cycle: (60)'s f̃_1h term contributes
//! +Υ(k_f + k_p)k_p⁻¹ f̃̇ to ẍʳ and ρ's −J†Υf̃ contributes −Υ f̃̇, so q̈ʳ − d/dt(J†Υf̃) ∋ J†Υk_f k_p⁻¹ C f,
//! and f responds to the resulting acceleration through the hand's mass. In discrete time this
//! is a loop of gain about m_h·Υ·k_f k_p⁻¹·(1 − e^{−C dt})/dt ≈ m_h Υ k_f k_p⁻¹ C per cycle
//! (Table II: 0.3 kg · 0.01 · 2 · 50 = 0.3 for the primary, 0.05 for the secondary subsystem with
//! a hand on a stylus); near or above 1 it oscillates at the sampling rate (a whole arm of 2 kg on
//! the Phantom would reach 2). We rely on m_h Υ k_f k_p⁻¹ C < 1 (documented in the profiles) and
//! order each cycle causally: control from the previous cycle's filter states + current raw
//! measurements, then the plant, then the filters advance ([`super::Law::step`] contract);
//! the analyzer reports this gain per subsystem.

use nalgebra::{SMatrix, SVector};

use super::{check_finite, check_positive, Law, LawError};

/// Configuration of one adaptive joint controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveConfig<const N: usize, const P: usize> {
    /// 𝒦 (diagonal, N·m·s per rad/s), > 0.
    pub k_gain: SVector<f64, N>,
    /// ϱ_i, the update gains of (19), > 0.
    pub rate: SVector<f64, P>,
    /// θ_i lower bounds a_i of (19).
    pub lower: SVector<f64, P>,
    /// θ_i upper bounds b_i of (19), ≥ lower.
    pub upper: SVector<f64, P>,
    /// Initial estimate θ̂(0) (clamped into [lower, upper]).
    pub theta0: SVector<f64, P>,
    /// α_h of (13): gain of the robust term α_h Jᵀ sign(Jρ) (local robots only; 0 = off, the
    /// experiments' choice).
    pub sign_gain_alpha_h: f64,
}

impl<const N: usize, const P: usize> AdaptiveConfig<N, P> {
    /// Checks 𝒦, ϱ > 0, finite bounds with a ≤ b, α_h ≥ 0.
    pub fn validate(&self) -> Result<(), LawError> {
        check_positive("k_gain", &self.k_gain)?;
        check_positive("rate", &self.rate)?;
        check_finite("lower", &self.lower)?;
        check_finite("upper", &self.upper)?;
        check_finite("theta0", &self.theta0)?;
        for i in 0..P {
            if self.upper[i] < self.lower[i] {
                return Err(LawError::InvalidGain {
                    field: "upper",
                    value: self.upper[i],
                    allowed: "must be >= the lower bound of the same parameter",
                });
            }
        }
        if !(self.sign_gain_alpha_h.is_finite() && self.sign_gain_alpha_h >= 0.0) {
            return Err(LawError::InvalidGain {
                field: "sign_gain_alpha_h",
                value: self.sign_gain_alpha_h,
                allowed: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// Eq. (13), second line: ρ_ilo = q̇ʳ_ilo − q̇_ilo − J_ilo† Υ_i f̃_ih (local robots).
pub fn eq13_local_rho<const N: usize, const M: usize>(
    qdot_r: &SVector<f64, N>,
    qdot: &SVector<f64, N>,
    j_pinv: &SMatrix<f64, N, M>,
    upsilon_s_per_kg: &SVector<f64, M>,
    ft_n: &SVector<f64, M>,
) -> SVector<f64, N> {
    qdot_r - qdot - j_pinv * upsilon_s_per_kg.component_mul(ft_n)
}

/// Eq. (15), second line: ρ_re = v_reʳ − v_re − J_1re† Υ1 f̃_ee (the WMM).
pub fn eq15_remote_rho<const N: usize, const M: usize>(
    v_r: &SVector<f64, N>,
    v: &SVector<f64, N>,
    j1_pinv: &SMatrix<f64, N, M>,
    upsilon1_s_per_kg: &SVector<f64, M>,
    ft_ee_n: &SVector<f64, M>,
) -> SVector<f64, N> {
    v_r - v - j1_pinv * upsilon1_s_per_kg.component_mul(ft_ee_n)
}

/// The reference velocity and acceleration that the local regressor (14) is evaluated at:
/// q̇ʳ − J†Υf̃ and d/dt(q̇ʳ − J†Υf̃), with q̇ʳ = J†ẋʳ (Sec. III-A). Returns
/// (q̇ʳ, q̇ʳ − J†Υf̃, d/dt(q̇ʳ − J†Υf̃)).
#[allow(clippy::too_many_arguments)]
pub fn local_reference_joint_motion<const N: usize, const M: usize>(
    j_pinv: &SMatrix<f64, N, M>,
    j_pinv_dot: &SMatrix<f64, N, M>,
    xdot_r: &SVector<f64, M>,
    xddot_r: &SVector<f64, M>,
    upsilon_s_per_kg: &SVector<f64, M>,
    ft_n: &SVector<f64, M>,
    ft_dot_n_s: &SVector<f64, M>,
) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
    let qdot_r = j_pinv * xdot_r;
    let qddot_r = j_pinv_dot * xdot_r + j_pinv * xddot_r;
    let uf = upsilon_s_per_kg.component_mul(ft_n);
    let ufd = upsilon_s_per_kg.component_mul(ft_dot_n_s);
    (
        qdot_r,
        qdot_r - j_pinv * uf,
        qddot_r - j_pinv_dot * uf - j_pinv * ufd,
    )
}

/// The reference velocity and acceleration of the WMM regressor (16):
/// v_reʳ − J_1re†Υ1f̃_ee and its derivative, given v_reʳ, v̇_reʳ from (30). Returns (ref, ref_dot).
pub fn remote_reference_joint_motion<const N: usize, const M: usize>(
    v_r: &SVector<f64, N>,
    v_r_dot: &SVector<f64, N>,
    j1_pinv: &SMatrix<f64, N, M>,
    j1_pinv_dot: &SMatrix<f64, N, M>,
    upsilon1_s_per_kg: &SVector<f64, M>,
    ft_ee_n: &SVector<f64, M>,
    ft_ee_dot_n_s: &SVector<f64, M>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let uf = upsilon1_s_per_kg.component_mul(ft_ee_n);
    let ufd = upsilon1_s_per_kg.component_mul(ft_ee_dot_n_s);
    (
        v_r - j1_pinv * uf,
        v_r_dot - j1_pinv_dot * uf - j1_pinv * ufd,
    )
}

/// Eq. (18): the update signal s = Yᵀρ.
pub fn eq18_update_signal<const N: usize, const P: usize>(
    y: &SMatrix<f64, N, P>,
    rho: &SVector<f64, N>,
) -> SVector<f64, P> {
    y.transpose() * rho
}

/// Definition 1 (supplementary) / Eq. (19): one explicit step of the projection function 𝒫,
/// θ̂̇_i = ϱ_i s_i κ_i with κ_i = 0 if (θ̂_i ≤ a_i and s_i ≤ 0) or (θ̂_i ≥ b_i and s_i ≥ 0), else 1.
///
/// Discretisation: Euler step, then clamp into [a_i, b_i], so θ̂ never leaves its bounds even
/// for huge s·dt (the continuous 𝒫 stops exactly at the bound; the clamp is the discrete
/// equivalent and preserves property (2) of Definition 1). A non-finite s_i, or a non-finite or
/// non-positive dt, leaves θ̂_i unchanged (and a θ̂_i outside the bounds is pulled back in).
pub fn projection_step<const P: usize>(
    theta: &mut SVector<f64, P>,
    s: &SVector<f64, P>,
    rate: &SVector<f64, P>,
    lower: &SVector<f64, P>,
    upper: &SVector<f64, P>,
    dt_s: f64,
) {
    let dt_ok = dt_s.is_finite() && dt_s > 0.0;
    for i in 0..P {
        let (a, b) = (lower[i], upper[i]);
        let th = theta[i];
        let si = s[i];
        let kappa = if (th <= a && si <= 0.0) || (th >= b && si >= 0.0) || !si.is_finite() || !dt_ok
        {
            0.0
        } else {
            1.0
        };
        let next = if kappa == 0.0 {
            th
        } else {
            th + dt_s * rate[i] * si
        };
        // NaN-safe clamp: a NaN estimate (impossible from finite inputs) is reset to a.
        theta[i] = if next.is_nan() { a } else { next.clamp(a, b) };
    }
}

/// Eqs. (13)/(15), first line: τ = Y θ̂ + 𝒦 ρ [+ α_h Jᵀ sign(Jρ)] [− Jᵀ f̂*].
/// The bracketed terms are for the local robots (pass `alpha_h = 0`, `f_star_n = None` for the
/// WMM, for which the result is E_re τ_re). `f_star_n`: the experiments' feed-forward of the
/// operator's exogenous force f*_h ("included in the forward compensation term Yθ", Sec. II-C),
/// which compensates the Jᵀf*_h of (6); it replaces the chattering sign term in practice.
#[allow(clippy::too_many_arguments)]
pub fn eq13_eq15_torque<const N: usize, const P: usize, const M: usize>(
    y: &SMatrix<f64, N, P>,
    theta: &SVector<f64, P>,
    k_gain: &SVector<f64, N>,
    rho: &SVector<f64, N>,
    j: &SMatrix<f64, M, N>,
    alpha_h: f64,
    f_star_n: Option<&SVector<f64, M>>,
) -> SVector<f64, N> {
    let mut tau = y * theta + k_gain.component_mul(rho);
    if alpha_h > 0.0 {
        let jr = (j * rho).map(|v| {
            if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            }
        });
        tau += j.transpose() * jr * alpha_h;
    }
    if let Some(f) = f_star_n {
        tau -= j.transpose() * f;
    }
    tau
}

/// Input of [`AdaptiveLaw`] for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveInput<const N: usize, const P: usize, const M: usize> {
    /// Regressor Y of (14)/(16) evaluated at the reference motion.
    pub y: SMatrix<f64, N, P>,
    /// ρ of (13)/(15).
    pub rho: SVector<f64, N>,
    /// J (M×N) for the sign and feed-forward terms (unused when both are off).
    pub j: SMatrix<f64, M, N>,
    /// Optional f̂*_h feed-forward (local robots).
    pub f_star_n: Option<SVector<f64, M>>,
}

impl<const N: usize, const P: usize, const M: usize> Default for AdaptiveInput<N, P, M> {
    fn default() -> Self {
        Self {
            y: SMatrix::zeros(),
            rho: SVector::zeros(),
            j: SMatrix::zeros(),
            f_star_n: None,
        }
    }
}

/// Output of [`AdaptiveLaw`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOutput<const N: usize, const P: usize> {
    /// Joint torques τ (N·m) — for the WMM E_re τ_re.
    pub tau: SVector<f64, N>,
    /// The estimate θ̂ used for this cycle's τ (before the update).
    pub theta_hat: SVector<f64, P>,
}

impl<const N: usize, const P: usize> Default for AdaptiveOutput<N, P> {
    fn default() -> Self {
        Self {
            tau: SVector::zeros(),
            theta_hat: SVector::zeros(),
        }
    }
}

/// The adaptive joint controller (13)/(15) with update (18)/(19).
#[derive(Debug, Clone, Copy)]
pub struct AdaptiveLaw<const N: usize, const P: usize, const M: usize> {
    cfg: AdaptiveConfig<N, P>,
    theta: SVector<f64, P>,
    active: bool,
}

impl<const N: usize, const P: usize, const M: usize> AdaptiveLaw<N, P, M> {
    /// A law with a validated configuration; θ̂ = clamp(θ0).
    pub fn new(cfg: AdaptiveConfig<N, P>) -> Result<Self, LawError> {
        cfg.validate()?;
        let theta = cfg
            .theta0
            .zip_zip_map(&cfg.lower, &cfg.upper, |t, a, b| t.clamp(a, b));
        Ok(Self {
            cfg,
            theta,
            active: false,
        })
    }

    /// The current estimate θ̂.
    pub fn theta_hat(&self) -> &SVector<f64, P> {
        &self.theta
    }
}

impl<const N: usize, const P: usize, const M: usize> Law for AdaptiveLaw<N, P, M> {
    type Config = AdaptiveConfig<N, P>;
    type Input = AdaptiveInput<N, P, M>;
    type Output = AdaptiveOutput<N, P>;

    /// Applies new gains/bounds and keeps θ̂ (clamped into the new bounds).
    fn configure(&mut self, cfg: &AdaptiveConfig<N, P>) -> Result<(), LawError> {
        cfg.validate()?;
        self.cfg = *cfg;
        self.theta = self
            .theta
            .zip_zip_map(&cfg.lower, &cfg.upper, |t, a, b| t.clamp(a, b));
        Ok(())
    }

    fn activate(&mut self, _input: &Self::Input) {
        self.active = true;
    }

    fn step(&mut self, dt_s: f64, input: &Self::Input, out: &mut Self::Output) {
        out.theta_hat = self.theta;
        out.tau = eq13_eq15_torque(
            &input.y,
            &self.theta,
            &self.cfg.k_gain,
            &input.rho,
            &input.j,
            self.cfg.sign_gain_alpha_h,
            input.f_star_n.as_ref(),
        );
        if self.active {
            let s = eq18_update_signal(&input.y, &input.rho);
            projection_step(
                &mut self.theta,
                &s,
                &self.cfg.rate,
                &self.cfg.lower,
                &self.cfg.upper,
                dt_s,
            );
        }
    }

    fn deactivate(&mut self) {
        self.active = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Vector1, Vector2};

    #[test]
    fn projection_stops_at_bounds() {
        let mut th = Vector2::new(0.0, 1.0);
        let rate = Vector2::repeat(1.0);
        let (a, b) = (Vector2::repeat(-1.0), Vector2::repeat(1.0));
        projection_step(&mut th, &Vector2::new(1e9, 1.0), &rate, &a, &b, 0.001);
        assert_eq!(th, Vector2::new(1.0, 1.0));
        // at the upper bound, a negative s moves it back in
        projection_step(
            &mut th,
            &Vector2::new(-100.0, f64::NAN),
            &rate,
            &a,
            &b,
            0.001,
        );
        assert_eq!(th, Vector2::new(0.9, 1.0));
    }

    #[test]
    fn torque_hand_case_and_sign_term() {
        let y = Matrix1::new(2.0);
        let tau = eq13_eq15_torque(
            &y,
            &Vector1::new(0.5),
            &Vector1::new(3.0),
            &Vector1::new(0.1),
            &Matrix1::new(2.0),
            0.7,
            Some(&Vector1::new(1.0)),
        );
        // 2·0.5 + 3·0.1 + 0.7·2·sign(0.2) − 2·1
        assert!((tau[0] - (1.0 + 0.3 + 1.4 - 2.0)).abs() < 1e-12);
    }

    /// 1-DOF mass with unknown mass m: Yθ = m·a_ref; the adaptive law tracks a reference and
    /// θ̂ converges toward m (persistent excitation by a sinusoid).
    #[test]
    fn one_dof_mass_tracks_and_adapts() {
        let m_true = 2.0;
        let cfg = AdaptiveConfig::<1, 1> {
            k_gain: Vector1::new(5.0),
            rate: Vector1::new(2.0),
            lower: Vector1::new(0.1),
            upper: Vector1::new(10.0),
            theta0: Vector1::new(0.5),
            sign_gain_alpha_h: 0.0,
        };
        let mut law = AdaptiveLaw::<1, 1, 1>::new(cfg).unwrap();
        let mut inp = AdaptiveInput::default();
        law.activate(&inp);
        let mut out = AdaptiveOutput::default();
        let (mut q, mut qd) = (0.0f64, 0.0f64);
        let dt = 0.001;
        let mut max_late_err: f64 = 0.0;
        for k in 0..40_000 {
            let t = k as f64 * dt;
            let (qr, qdr, qddr) = ((t).sin(), (t).cos(), -(t).sin());
            let qdot_ref = qdr + 1.0 * (qr - q);
            let qddot_ref = qddr + 1.0 * (qdr - qd);
            inp.y = Matrix1::new(qddot_ref);
            inp.rho = Vector1::new(qdot_ref - qd);
            law.step(dt, &inp, &mut out);
            let acc = out.tau[0] / m_true;
            qd += acc * dt;
            q += qd * dt;
            if t > 30.0 {
                max_late_err = max_late_err.max((qr - q).abs());
            }
        }
        assert!(max_late_err < 0.01, "tracking error {max_late_err}");
        assert!(
            (law.theta_hat()[0] - m_true).abs() < 0.1,
            "θ̂ = {}",
            law.theta_hat()[0]
        );
    }

    /// d/dt(q̇ʳ − J†Υf̃) from (J, J̇, ẋʳ, ẍʳ, f̃, f̃̇) matches a finite difference along the same
    /// trajectory, for the local (J† from J) and remote (given J†, J̇†) helpers.
    #[test]
    fn reference_accelerations_are_exact_derivatives() {
        use crate::laws::singularity::{damped_weighted_pinv, damped_weighted_pinv_and_derivative};
        use nalgebra::{Matrix3, Vector3};
        let j0 = Matrix3::new(1.0, 0.2, -0.1, 0.3, 0.9, 0.2, -0.2, 0.1, 1.1);
        let jd = Matrix3::new(0.1, -0.3, 0.2, 0.0, 0.4, -0.1, 0.2, 0.1, -0.2);
        let (xr, xrd) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(1.0, 0.5, -0.5));
        let (f, fd) = (Vector3::new(2.0, -1.0, 0.5), Vector3::new(10.0, 5.0, -3.0));
        let u = Vector3::repeat(0.01);
        let w = Matrix3::identity();
        let at = |h: f64| {
            let j = j0 + jd * h;
            let (p, pd) = damped_weighted_pinv_and_derivative(&j, &jd, &w, 0.0).unwrap();
            local_reference_joint_motion(&p, &pd, &(xr + xrd * h), &xrd, &u, &(f + fd * h), &fd)
        };
        let h = 1e-7;
        let (a, b) = (at(0.0), at(h));
        assert!(
            ((b.1 - a.1) / h - a.2).norm() < 1e-5,
            "{} vs {}",
            (b.1 - a.1) / h,
            a.2
        );
        assert!((a.0 - damped_weighted_pinv(&j0, &w, 0.0).unwrap() * xr).norm() < 1e-15);
        let (p, pd) = damped_weighted_pinv_and_derivative(&j0, &jd, &w, 0.0).unwrap();
        let (r, rd) = remote_reference_joint_motion(&xr, &xrd, &p, &pd, &u, &f, &fd);
        let p2 = damped_weighted_pinv(&(j0 + jd * h), &w, 0.0).unwrap();
        let (r2, _) =
            remote_reference_joint_motion(&(xr + xrd * h), &xrd, &p2, &pd, &u, &(f + fd * h), &fd);
        assert!(((r2 - r) / h - rd).norm() < 1e-5);
    }
}
