//! The adaptive hybrid position/force controller, Sec. 3.2: reference velocities (25)–(26),
//! the control law (44) and the update laws (45)–(49); [`Variant::Chpf`] is the conventional
//! scheme of Sec. 5 (same law and gains, no adaptation, no COM estimation).
//!
//! # Decisions where the paper is unclear (each also beside its code)
//! * `q̈_r` (28) and `d(J_o†J_D q̇_r)/dt` of (36)–(37) are taken by a filtered backward
//!   difference of `q̇_r` and `ẋ̄_or` (first-order filter, time constant `deriv_tau_s`) instead
//!   of the analytic derivative of the pseudo-inverses: (28) needs `d(Ĵ_D†)/dt`, `d𝓕/dt` and
//!   `d(R_t J_tᵀ)/dt`, which the paper does not spell out.
//! * `R_t` of (58) is the identity: with a penalty contact (K_t finite) the tip's position error
//!   has a normal component (Δd = λ_t/K_t), and (58)–(59) then rotate `J_tᵀ` by up to 90°
//!   (making the force act tangentially). With the rigid contact the analysis assumes, the
//!   position error is tangential and R_t = I satisfies (58) whenever the motion error and the
//!   force error are orthogonal.
//! * `θ_Jod` = (m_o, I_o) (M_o diagonal, C_o = 0, planar, Sec. 5), `Y_Jod = Ĵ_Dᵀ(Ĵ_oᵀ)†Y_odr`;
//!   `θ_ft`, `θ_fI` are scalar scale factors of `Y_ft = Ĵ_Dᵀ(Ĵ_oᵀ)†𝓡̂⁻ᵀJ_tᵀ` and
//!   `Y_fI = Ĵ_Dᵀ𝓕ᵀ` (true value 1, started at 1).
//! * `θ_mdr`: the 6 base parameters of each arm (`tandem_model::planar`), 12 in all.
//! * In (26) the first line writes `λ_FI` and the second `Δλ_FI`; the Lyapunov analysis (62)
//!   needs `Δλ_FI`, which is used. Likewise `Ĵ_o`, `𝓡̂` (the estimates) wherever (25)–(44) write
//!   `J_o`, `𝓡`: the true ones are unknown to the controller.
//! * Every update law (45)–(49) is followed by a projection onto a box around its initial
//!   estimate ([`project`]): the paper's laws are pure integrators, and without it a loss of
//!   stability overflowed them to a non-finite torque.
//! * The contact terms (`β`, the `R_t J_tᵀ` force term, `Y_ft`) are active only where the
//!   scenario has a surface (`λ_td` = 0 and `J_t` = 0 in free space).

use super::com::{ComEstimator, ComGains};
use super::dls::gaussian_dls;
use super::force::{constraint_jacobian, contact_force_estimate, internal_force};
use super::trajectory::{TipRef, Trajectory};
use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};
use tandem_model::dual_arm::rot;
use tandem_model::{DualArm, Planar3, Surface, PLANAR3_PARAMS};

/// Number of dynamic parameters θ_mdr (both arms).
pub const N_MDR: usize = 2 * PLANAR3_PARAMS;

/// Bounds of the projection of the update laws (45)–(49): each estimate stays within
/// `[PROJ_MIN, PROJ_MAX] × θ̂(0)`.
pub const PROJ_MIN: f64 = 0.5;
pub const PROJ_MAX: f64 = 2.0;

/// The projection that keeps the update laws (45)–(49) in the set of physically meaningful
/// parameters: componentwise `θ̂ ∈ [PROJ_MIN, PROJ_MAX] × θ̂(0)` (a convex box containing the
/// truth: the a-priori knowledge is that no link length, inertia or mass is off by more than a
/// factor 2 from its nominal value; Sec. 5 starts every estimate at 0.8 × the truth).
/// Projection onto a convex set that contains θ never increases `θ̃ᵀL⁻¹θ̃`, so the Lyapunov
/// argument (52)–(63) is unchanged (Ioannou & Sun \[38\], Sec. 4.6). A non-finite estimate is
/// reset to θ̂(0).
///
/// Why: the update laws are pure integrators. Once the closed loop loses stability (profile
/// `paper`'s L_k = 0.2 against the 7.8 cm initial tip error of (72); or an arm driven into its
/// elbow singularity), (49) drove θ̂_k to 10⁵ m within 10 s, and with it Ĵ_D, the regressors and
/// (45)–(46) overflowed: θ̂_mdr reached 10²⁴⁸ and the torque became non-finite (10.6 s into the
/// raw free-space run of `daemon/tests/all/seed003_closed_loop.rs`).
pub fn project<const N: usize>(theta: &mut SVector<f64, N>, theta0: &SVector<f64, N>) {
    for (t, t0) in theta.iter_mut().zip(theta0.iter()) {
        let (a, b) = (PROJ_MIN * t0, PROJ_MAX * t0);
        *t = if t.is_finite() {
            t.clamp(a.min(b), a.max(b))
        } else {
            *t0
        };
    }
}

/// [`project`] of a scalar estimate.
fn project_scalar(theta: &mut f64, theta0: f64) {
    let mut v = SVector::<f64, 1>::new(*theta);
    project(&mut v, &SVector::<f64, 1>::new(theta0));
    *theta = v[0];
}

/// AHPF (adaptive) or CHPF (conventional, no adaptation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Ahpf,
    Chpf,
}

/// The gains of Sec. 5 (profile `paper`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct AhpfGains {
    pub phi: f64,
    pub upsilon: f64,
    pub kp: f64,
    pub alpha: f64,
    pub gamma: f64,
    pub k: f64,
    pub beta: f64,
    pub kappa: f64,
    pub l_k: f64,
    pub l_mdr: f64,
    pub l_ft: f64,
    pub l_fi: f64,
    pub l_jod: f64,
    /// Initial estimates as a fraction of the truth: θ̂_mdr(0), θ̂_Jod(0), θ̂_k(0), r̂ (CHPF).
    pub initial_fraction: f64,
    pub lambda_max: f64,
    pub eps: f64,
    pub lambda_id: f64,
    pub lambda_td: f64,
    /// Filter time constant of the numerical derivatives (see the module doc), s.
    pub deriv_tau_s: f64,
}

impl AhpfGains {
    /// Sec. 5.
    pub const PAPER: AhpfGains = AhpfGains {
        phi: 1000.0,
        upsilon: 5.0,
        kp: 20.0,
        alpha: 20.0,
        gamma: 15.0,
        k: 30.0,
        beta: 0.001,
        kappa: 0.0001,
        l_k: 0.2,
        l_mdr: 3.0,
        l_ft: 0.5,
        l_fi: 1.2,
        l_jod: 10.0,
        initial_fraction: 0.8,
        lambda_max: 0.1,
        eps: 0.05,
        lambda_id: 20.0,
        lambda_td: 15.0,
        deriv_tau_s: 0.005,
    };

    /// Profile `stable`: the Sec. 5 gains except `L_k` = 0.02 (not 0.2) and `K` = 150 (not 30).
    /// Why, measured in process (`daemon/tests/all/seed003_closed_loop.rs`, 20 s, RMS of the
    /// tip position error over the last 5 s, free / flat / curved, with the projection of
    /// (45)–(49), [`project`]):
    ///
    /// | gains | free | flat | curved | λ_I error (max of 3) |
    /// |---|---|---|---|---|
    /// | paper (L_k 0.2, K 30) | 0.124 mm | 0.943 mm | 0.637 mm | 0.29 N |
    /// | L_k 0.002, K 30 (the earlier `stable`) | 1.904 mm | 0.841 mm | 0.969 mm | 0.09 N |
    /// | L_k 0.02, K 30 | 0.283 mm | 0.870 mm | 0.909 mm | 0.32 N |
    /// | L_k 0.02, K 150 (`stable`) | 0.134 mm | 0.643 mm | 0.666 mm | 0.33 N |
    ///
    /// Error budget of the free-space run (same measure): with every estimate exact and no
    /// adaptation the law tracks to 0.006 mm (the discretisation and the tracking law itself
    /// are negligible); with the Sec. 5 start (0.8 × truth) and no adaptation 2.51 mm: the
    /// error is the kinematic estimate, the desired velocity ẋ_td mapped through a wrong Ĵ_D
    /// in (26); adapting only the dynamics (45)–(48) does not lower it (2.70 mm), adapting only
    /// θ̂_k (49) does (1.90 mm with L_k = 0.002, 0.12 mm with 0.2). The paper's gains meet every
    /// bound once the estimates are projected, but the flat run sits at 94 % of the 1 mm bound;
    /// a larger task-space gain K (the stiffness of (44) on Δx̂̇ + αx̃) and a tenth of the
    /// paper's L_k hold all three with a third of margin.
    pub const STABLE: AhpfGains = AhpfGains {
        l_k: 0.02,
        k: 150.0,
        ..AhpfGains::PAPER
    };

    /// Every gain finite and positive (κ, β, the update gains may be 0), naming the field.
    pub fn validate(&self) -> Result<(), (String, f64)> {
        let positive = [
            ("phi", self.phi),
            ("kp", self.kp),
            ("alpha", self.alpha),
            ("gamma", self.gamma),
            ("k", self.k),
            ("initial_fraction", self.initial_fraction),
            ("eps", self.eps),
            ("deriv_tau_s", self.deriv_tau_s),
        ];
        let non_negative = [
            ("upsilon", self.upsilon),
            ("beta", self.beta),
            ("kappa", self.kappa),
            ("l_k", self.l_k),
            ("l_mdr", self.l_mdr),
            ("l_ft", self.l_ft),
            ("l_fi", self.l_fi),
            ("l_jod", self.l_jod),
            ("lambda_max", self.lambda_max),
            ("lambda_id", self.lambda_id),
            ("lambda_td", self.lambda_td),
        ];
        for (n, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((n.into(), v));
            }
        }
        for (n, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err((n.into(), v));
            }
        }
        Ok(())
    }
}

/// One cycle's measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AhpfIn {
    /// Time since the law's activation, s.
    pub t: f64,
    pub dt: f64,
    pub q: SVector<f64, 6>,
    pub qd: SVector<f64, 6>,
    /// Wrist F/T: flange wrenches on the object (f_x, f_y, m_z per flange).
    pub f_e: SVector<f64, 6>,
    /// Vision: flange poses and the tip pose.
    pub x_e: [Vector3<f64>; 2],
    pub x_t: Vector3<f64>,
}

/// What one cycle computed (telemetry for the report, and the torque).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AhpfOut {
    pub tau: SVector<f64, 6>,
    pub x_td: Vector3<f64>,
    /// x̃_t.
    pub tip_error: Vector3<f64>,
    pub lambda_i: f64,
    pub lambda_t: f64,
    pub com: Vector2<f64>,
}

/// Where the controller takes the grasp points `x_e1`, `x_e2` from, for the COM estimate (19),
/// its grasp matrix `Ĵ_o` and the internal-force direction `𝓕` (13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GraspSource {
    /// The vision system (Assumption 2): the measured flange positions.
    #[default]
    Vision,
    /// The controller's own kinematic model: `x̂_ei = FK_i(q_i; θ̂_k)`. The conventional scheme
    /// with the paper's model uncertainty: without adaptation its grasp geometry is what its
    /// nominal (0.8 × true) link lengths say (module `scheme::seed003`, the CHPF study).
    Model,
}

/// The initial estimates θ̂(0) (the centres of [`project`]'s box).
#[derive(Debug, Clone, Copy)]
struct Initial {
    k: SVector<f64, 6>,
    mdr: SVector<f64, N_MDR>,
    jod: Vector2<f64>,
}

/// The controller's state.
#[derive(Debug, Clone)]
pub struct Ahpf {
    pub variant: Variant,
    pub gains: AhpfGains,
    pub trajectory: Trajectory,
    pub offset: Vector3<f64>,
    pub surface: Surface,
    /// The arms' structure the regressors need (bases and joint layout; lengths are estimated).
    arms: [Planar3; 2],
    /// θ̂_k: link lengths of both arms.
    pub theta_k: SVector<f64, 6>,
    /// θ̂(0) of every estimate: what [`project`] is relative to.
    theta0: Initial,
    pub theta_mdr: SVector<f64, N_MDR>,
    /// θ̂_Jod = (m_o, I_o).
    pub theta_jod: Vector2<f64>,
    pub theta_ft: f64,
    pub theta_fi: f64,
    pub com: ComEstimator,
    /// Source of the grasp points (default: vision).
    pub grasp: GraspSource,
    /// Whether the force-error integrals (23)–(24) run (default: yes). Off, the force errors
    /// act only proportionally, through the Δλ_t, Δλ_I terms of (44): the conventional hybrid
    /// position/force scheme the paper compares against (`scheme::seed003`, the CHPF study).
    pub force_integrals: bool,
    /// Half-period of the reflected orientation reference ([`Trajectory::at_with`]); `None`:
    /// the paper's.
    pub theta_reflect_s: Option<f64>,
    /// ∫Δλ_t (23), ∫Δλ_I (24).
    pub int_t: f64,
    pub int_i: f64,
    prev_qr: Option<SVector<f64, 6>>,
    qr_dd: SVector<f64, 6>,
    prev_xor: Option<Vector3<f64>>,
    xor_dd: Vector3<f64>,
    prev_xt: Option<Vector3<f64>>,
    xt_dot: Vector3<f64>,
}

impl Ahpf {
    /// A controller for the chain `truth` (whose lengths, dynamics and object geometry it uses
    /// only to form the initial estimates `initial_fraction × truth`, as Sec. 5 does).
    pub fn new(
        variant: Variant,
        gains: AhpfGains,
        trajectory: Trajectory,
        offset: Vector3<f64>,
        surface: Surface,
        truth: &DualArm,
    ) -> Self {
        let f = gains.initial_fraction;
        let mut theta_k = SVector::<f64, 6>::zeros();
        let mut theta_mdr = SVector::<f64, N_MDR>::zeros();
        for i in 0..2 {
            for k in 0..3 {
                theta_k[3 * i + k] = f * truth.arms[i].l[k];
            }
            let p = truth.arms[i].dyn_params();
            for k in 0..PLANAR3_PARAMS {
                theta_mdr[PLANAR3_PARAMS * i + k] = f * p[k];
            }
        }
        // AHPF starts its COM estimate from r̂ = 0 (nothing known); CHPF keeps the nominal
        // r̂ = f × r (a grasp matrix off by the same fraction as the other estimates).
        let mut r0 = SVector::<f64, 6>::zeros();
        if variant == Variant::Chpf {
            for i in 0..3 {
                r0[2 * i] = f * truth.r[i].x;
                r0[2 * i + 1] = f * truth.r[i].y;
            }
        }
        let pts = [Vector2::zeros(); 3];
        Self {
            variant,
            gains,
            trajectory,
            offset,
            surface,
            arms: truth.arms,
            theta_k,
            theta0: Initial {
                k: theta_k,
                mdr: theta_mdr,
                jod: Vector2::new(f * truth.object_mass, f * truth.object_inertia),
            },
            theta_mdr,
            theta_jod: Vector2::new(f * truth.object_mass, f * truth.object_inertia),
            theta_ft: 1.0,
            theta_fi: 1.0,
            com: ComEstimator::new(r0, &pts, 0.0),
            grasp: GraspSource::Vision,
            force_integrals: true,
            theta_reflect_s: None,
            int_t: 0.0,
            int_i: 0.0,
            prev_qr: None,
            qr_dd: SVector::zeros(),
            prev_xor: None,
            xor_dd: Vector3::zeros(),
            prev_xt: None,
            xt_dot: Vector3::zeros(),
        }
    }

    /// The grasp points and the tip: `x_e1`, `x_e2` per [`GraspSource`], `x_t` from vision.
    fn points(&self, input: &AhpfIn) -> [Vector2<f64>; 3] {
        let e = |i: usize| match self.grasp {
            GraspSource::Vision => input.x_e[i].fixed_rows::<2>(0).into_owned(),
            GraspSource::Model => {
                let l = [
                    self.theta_k[3 * i],
                    self.theta_k[3 * i + 1],
                    self.theta_k[3 * i + 2],
                ];
                let qi = input.q.fixed_rows::<3>(3 * i).into_owned();
                self.arms[i]
                    .fk_with(&qi, &l)
                    .fixed_rows::<2>(0)
                    .into_owned()
            }
        };
        [e(0), e(1), input.x_t.fixed_rows::<2>(0).into_owned()]
    }

    /// Bumpless start: the COM estimate from the current measurement, derivative filters and
    /// force integrals reset.
    pub fn activate(&mut self, input: &AhpfIn) {
        let p = self.points(input);
        self.com.x_o = self.com.com(&p, input.x_t[2]);
        self.prev_qr = None;
        self.prev_xor = None;
        self.prev_xt = None;
        self.qr_dd = SVector::zeros();
        self.xor_dd = Vector3::zeros();
        self.xt_dot = Vector3::zeros();
        self.int_t = 0.0;
        self.int_i = 0.0;
    }

    /// Ĵ_D from θ̂_k.
    fn j_d(&self, q: &SVector<f64, 6>) -> SMatrix<f64, 6, 6> {
        let mut j = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..2 {
            let l = [
                self.theta_k[3 * i],
                self.theta_k[3 * i + 1],
                self.theta_k[3 * i + 2],
            ];
            let qi = q.fixed_rows::<3>(3 * i).into_owned();
            j.fixed_view_mut::<3, 3>(3 * i, 3 * i)
                .copy_from(&self.arms[i].jacobian_with(&qi, &l));
        }
        j
    }

    /// Filtered backward difference (module doc).
    fn deriv<const N: usize>(
        prev: &mut Option<SVector<f64, N>>,
        filt: &mut SVector<f64, N>,
        x: &SVector<f64, N>,
        dt: f64,
        tau: f64,
    ) {
        if let Some(p) = prev {
            if dt > 0.0 {
                let raw = (x - *p) / dt;
                let a = dt / (tau + dt);
                *filt += (raw - *filt) * a;
            }
        }
        *prev = Some(*x);
    }

    /// One cycle: (19), (15), (25)–(26), (44), then (45)–(49).
    pub fn step(&mut self, input: &AhpfIn) -> AhpfOut {
        let g = self.gains;
        let dt = input.dt;
        let adapt = self.variant == Variant::Ahpf;
        let th = input.x_t[2];
        // (19): COM estimate → Ĵ_o, 𝓡̂
        let pts = self.points(input);
        if adapt {
            let cg = ComGains {
                phi: g.phi,
                upsilon: g.upsilon,
            };
            self.com.step(&cg, &pts, th, dt);
        } else {
            self.com.x_o = self.com.com(&pts, th);
        }
        let r_hat = [
            Vector2::new(self.com.r[0], self.com.r[1]),
            Vector2::new(self.com.r[2], self.com.r[3]),
            Vector2::new(self.com.r[4], self.com.r[5]),
        ];
        let jo = DualArm::grasp_matrix(th, &r_hat);
        let jtj = jo.transpose() * jo;
        let jtj_inv = jtj.try_inverse().unwrap_or_else(Matrix3::identity);
        let jo_pinv = jtj_inv * jo.transpose(); // J_o† (3×6)
        let jot_pinv = jo * jtj_inv; // (J_oᵀ)† (6×3)
        let rr = DualArm::tip_map(th, &r_hat[2]); // 𝓡̂
        let rr_inv = rr.try_inverse().unwrap_or_else(Matrix3::identity);
        // Ĵ_D and its Gaussian DLS inverse (27)
        let jd = self.j_d(&input.q);
        let jd_pinv = gaussian_dls(&jd, g.lambda_max, g.eps).unwrap_or_else(SMatrix::zeros);
        // internal force direction (13) from the estimated grasp points, λ_I (12)–(13)
        // (with GraspSource::Model the modelled grasp points themselves)
        let (p1, p2) = match self.grasp {
            GraspSource::Vision => (
                self.com.x_o + rot(th, &r_hat[0]),
                self.com.x_o + rot(th, &r_hat[1]),
            ),
            GraspSource::Model => (pts[0], pts[1]),
        };
        let fdir = DualArm::internal_direction(&p1, &p2);
        let lambda_i = internal_force(&fdir, &input.f_e);
        // contact: J_t (7) and λ_t (15)
        let jt = constraint_jacobian(&self.surface, &input.x_t);
        let contact = jt.norm_squared() > 0.0;
        let lambda_t = contact_force_estimate(&jt, &input.f_e, &Vector3::zeros());
        let lambda_td = if contact { g.lambda_td } else { 0.0 };
        // errors (20)–(24)
        let r: TipRef = self
            .trajectory
            .at_with(input.t, &self.offset, self.theta_reflect_s);
        let xt_err = r.x - input.x_t;
        Self::deriv(
            &mut self.prev_xt,
            &mut self.xt_dot,
            &input.x_t,
            dt,
            g.deriv_tau_s,
        );
        let m_tip = rr_inv * jo_pinv; // 𝓡̂⁻ J_o† (3×6)
        let xt_hat_dot = m_tip * jd * input.qd; // (17)
        let d_xhat = r.xd - xt_hat_dot; // (20)
        let xt_err_dot = r.xd - self.xt_dot;
        let d_lt = if contact { lambda_td - lambda_t } else { 0.0 }; // (21)
        let d_li = g.lambda_id - lambda_i; // (22)
                                           // (25) with R_t = I (module doc)
        let rt_jt = jt;
        let xtr_dot = r.xd + xt_err * g.alpha - rt_jt * (g.beta * self.int_t);
        // (26), ψ = 0
        let qr_dot = jd_pinv * (jo * rr * xtr_dot + fdir * (g.kappa * self.int_i));
        Self::deriv(
            &mut self.prev_qr,
            &mut self.qr_dd,
            &qr_dot,
            dt,
            g.deriv_tau_s,
        );
        let qr_ddot = self.qr_dd;
        // (29)
        let s = qr_dot - input.qd;
        // (35): Y_mdr
        let mut y_mdr = SMatrix::<f64, 6, N_MDR>::zeros();
        for i in 0..2 {
            let seg = |v: &SVector<f64, 6>| v.fixed_rows::<3>(3 * i).into_owned();
            let y = self.arms[i].regressor(
                &seg(&input.q),
                &seg(&input.qd),
                &seg(&qr_dot),
                &seg(&qr_ddot),
            );
            y_mdr
                .fixed_view_mut::<3, PLANAR3_PARAMS>(3 * i, PLANAR3_PARAMS * i)
                .copy_from(&y);
        }
        // (36)–(38): Y_Jod from the reference object acceleration d(J_o† Ĵ_D q̇_r)/dt
        let xor_dot = jo_pinv * jd * qr_dot;
        Self::deriv(
            &mut self.prev_xor,
            &mut self.xor_dd,
            &xor_dot,
            dt,
            g.deriv_tau_s,
        );
        let a = self.xor_dd;
        let y_odr = SMatrix::<f64, 3, 2>::new(a.x, 0.0, a.y, 0.0, 0.0, a.z);
        let jdt_jotp = jd.transpose() * jot_pinv; // Ĵ_Dᵀ (J_oᵀ)† (6×3)
        let y_jod = jdt_jotp * y_odr;
        // (39), (40)
        let y_ft = jdt_jotp * rr_inv.transpose() * jt;
        let y_fi = jd.transpose() * fdir;
        // (44)
        let tip_force = (d_xhat + xt_err * g.alpha) * g.k - rt_jt * (d_lt + g.gamma * self.int_t);
        let tau = s * g.kp + y_mdr * self.theta_mdr + y_jod * self.theta_jod
            - y_ft * (self.theta_ft * lambda_t)
            + y_fi * (self.theta_fi * lambda_i)
            + jd.transpose() * fdir * (d_li + g.gamma * self.int_i)
            + (m_tip * jd).transpose() * tip_force;
        // update laws (45)–(49) and the integrals (23)–(24)
        if adapt {
            self.theta_mdr += y_mdr.transpose() * s * (g.l_mdr * dt); // (45)
            self.theta_jod += y_jod.transpose() * s * (g.l_jod * dt); // (46)
            self.theta_ft -= (y_ft.transpose() * s)[0] * lambda_t * g.l_ft * dt; // (47)
            self.theta_fi += (y_fi.transpose() * s)[0] * lambda_i * g.l_fi * dt; // (48)
                                                                                 // (49): Y_k of both arms with the measured q̇
            let mut y_k = SMatrix::<f64, 6, 6>::zeros();
            for i in 0..2 {
                let seg = |v: &SVector<f64, 6>| v.fixed_rows::<3>(3 * i).into_owned();
                let yk = self.arms[i].kin_regressor(&seg(&input.q), &seg(&input.qd));
                y_k.fixed_view_mut::<3, 3>(3 * i, 3 * i).copy_from(&yk);
            }
            let dk = y_k.transpose() * m_tip.transpose() * (xt_err_dot + xt_err * g.alpha) * g.k;
            self.theta_k -= dk * (2.0 * g.l_k * dt);
            let i = &self.theta0;
            project(&mut self.theta_k, &i.k);
            project(&mut self.theta_mdr, &i.mdr);
            project(&mut self.theta_jod, &i.jod);
            project_scalar(&mut self.theta_ft, 1.0);
            project_scalar(&mut self.theta_fi, 1.0);
        }
        if self.force_integrals {
            if contact {
                self.int_t += d_lt * dt;
            }
            self.int_i += d_li * dt;
        }
        AhpfOut {
            tau,
            x_td: r.x,
            tip_error: xt_err,
            lambda_i,
            lambda_t,
            com: self.com.x_o,
        }
    }
}
