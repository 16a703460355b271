//! The `dual-arm` plant (seed 003, Ren et al. 2017): two planar 3R arms rigidly holding one
//! object ([`tandem_model::DualArm`]), whose tip may touch a flat or cylindrical surface.
//!
//! # The rigid grasp: a closed chain with computed constraint forces
//! Coordinates `z = (q_D, x_o)` (6 joints + the object's planar pose), constraints
//! `Φ(z) = x_e(q_D) − x_e(x_o) = 0` (6: each flange rigidly at its grasp), `A = ∂Φ/∂z =
//! [J_D, −J_o]`. Each substep solves the KKT system
//! `[M, −Aᵀ; A, 0] [z̈; λ_c] = [f; −J̇_D q̇ + J̇_o ẋ_o − 2ζω Φ̇ − ω² Φ]`
//! with `M = blockdiag(M_D, M_o)`, `f = (τ − C_D q̇, 𝓡⁻ᵀ F_t)` (eqs. (8), (10)) and Baumgarte
//! stabilisation of the drift (ω = 2π·20 Hz, ζ = 1; the residual is published in the ground
//! truth). The flange wrenches on the object are `F_e = −λ_c` — what the wrist F/T sensors
//! measure. Semi-implicit Euler at `rate · substeps`.
//!
//! # Contact
//! Penalty models (74) (flat) and (76) (cylinder): `F_t = K_t Δd J_tᵀ` on the tip, with
//! optional viscous damping along J_t (0 in the paper).
//!
//! # Faults (for the bad-input tests)
//! * `tear_force_n`: a grasp whose flange force exceeds it tears (the object is dropped: the
//!   constraints are removed, the object flies on, the wrist sensors read 0); `tear_at_s`
//!   tears it at a given time.
//! * `ft_stale_at_s`: from that time the F/T sensors deliver no new sample (`wrench_count = 0`).

use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use serde::Deserialize;
use tandem_model::dual_arm::{layout, PAPER_Q0};
use tandem_model::{DualArm, Surface};
use tandem_runtime::config::{section, ConfigError};

/// Which surface the tip meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceKind {
    /// Free space (Sec. 5.1).
    #[default]
    Free,
    /// The flat surface of Sec. 5.2, (74).
    Flat,
    /// The cylinder of Sec. 5.3, (76).
    Curved,
}

impl SurfaceKind {
    pub fn surface(self) -> Surface {
        match self {
            SurfaceKind::Free => Surface::Free,
            SurfaceKind::Flat => Surface::paper_flat(),
            SurfaceKind::Curved => Surface::paper_cylinder(),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            SurfaceKind::Free => "free",
            SurfaceKind::Flat => "flat",
            SurfaceKind::Curved => "curved",
        }
    }
}

/// The `[[plant]]` parameters of a `dual-arm` plant.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DualArmConfig {
    /// Integration substeps per cycle.
    pub substeps: u32,
    pub surface: SurfaceKind,
    /// Environment stiffness K_t, N/m (Sec. 5: 30000).
    pub stiffness_n_m: f64,
    /// Contact damping along J_t, N·s/m (0: the paper's pure penalty).
    pub contact_damping_n_s_m: f64,
    /// Initial q_D (6); the bases are placed so the chain closes here with the tip at
    /// `[0, 0.81√3 − 0.505, 0]`.
    pub initial_q: [f64; 6],
    /// Joint torque limit, N·m (commands beyond are clamped and counted).
    pub torque_max_nm: f64,
    /// A flange force above this tears its grasp, N.
    pub tear_force_n: f64,
    /// Tear the grasp at this time, s (fault injection; negative: never).
    pub tear_at_s: f64,
    /// The F/T sensors go stale at this time, s (negative: never).
    pub ft_stale_at_s: f64,
    /// Safe state: joint damping, N·m·s/rad.
    pub safe_damping: f64,
}

impl Default for DualArmConfig {
    fn default() -> Self {
        Self {
            substeps: 4,
            surface: SurfaceKind::Free,
            stiffness_n_m: 30000.0,
            contact_damping_n_s_m: 0.0,
            initial_q: PAPER_Q0,
            torque_max_nm: 100.0,
            tear_force_n: 5000.0,
            tear_at_s: -1.0,
            ft_stale_at_s: -1.0,
            safe_damping: 2.0,
        }
    }
}

/// Smallest singular value of an arm's Jacobian below which a start is refused.
pub const SINGULAR_START_SIGMA: f64 = 0.02;

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(field, v.to_string(), "a finite value > 0"))
    }
}

impl DualArmConfig {
    /// Parses the `[[plant]]` parameters and validates them.
    pub fn from_table(t: &toml::Table, field: &str) -> Result<Self, ConfigError> {
        let c: Self = section(t, field)?;
        c.validate(field)?;
        Ok(c)
    }

    /// Range checks naming the field; refuses a singular start.
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        if !(1..=64).contains(&self.substeps) {
            return Err(ConfigError::new(
                format!("{field}.substeps"),
                self.substeps.to_string(),
                "1–64",
            ));
        }
        positive(&format!("{field}.stiffness_n_m"), self.stiffness_n_m)?;
        positive(&format!("{field}.torque_max_nm"), self.torque_max_nm)?;
        positive(&format!("{field}.tear_force_n"), self.tear_force_n)?;
        for (name, v) in [
            ("contact_damping_n_s_m", self.contact_damping_n_s_m),
            ("safe_damping", self.safe_damping),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::new(
                    format!("{field}.{name}"),
                    v.to_string(),
                    "a finite value ≥ 0",
                ));
            }
        }
        for (name, v) in [
            ("tear_at_s", self.tear_at_s),
            ("ft_stale_at_s", self.ft_stale_at_s),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::new(
                    format!("{field}.{name}"),
                    v.to_string(),
                    "finite",
                ));
            }
        }
        if self.initial_q.iter().any(|q| !q.is_finite()) {
            return Err(ConfigError::new(
                format!("{field}.initial_q"),
                format!("{:?}", self.initial_q),
                "finite angles, rad",
            ));
        }
        let d = self.model();
        for i in 0..2 {
            let q = DualArm::q_arm(&self.initial_q, i);
            let s = d.arms[i].jacobian(&q).singular_values().min();
            if s < SINGULAR_START_SIGMA {
                return Err(ConfigError::new(
                    format!("{field}.initial_q"),
                    format!("{:?} (arm {} σ_min(J) = {s:.4})", self.initial_q, i + 1),
                    format!(
                        "a non-singular start: σ_min(J_i) ≥ {SINGULAR_START_SIGMA} for both arms"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The closed chain this configuration starts in.
    pub fn model(&self) -> DualArm {
        let p = DualArm::paper();
        DualArm::closed_at(
            p.arms,
            p.r,
            &self.initial_q,
            &p.tip_pose(&p.object_from_flange1(&p.flange_poses(&PAPER_Q0)[0])),
            p.object_mass,
            p.object_inertia,
        )
    }
}

const BAUMGARTE_W: f64 = 2.0 * std::f64::consts::PI * 20.0;

/// The simulated closed chain.
#[derive(Debug, Clone)]
pub struct DualArmPlant {
    pub cfg: DualArmConfig,
    pub model: DualArm,
    pub surface: Surface,
    pub q: SVector<f64, 6>,
    pub qd: SVector<f64, 6>,
    pub x_o: Vector3<f64>,
    pub xd_o: Vector3<f64>,
    /// Flange wrenches on the object (F_e), world frame.
    pub f_e: SVector<f64, 6>,
    /// Contact force on the tip.
    pub f_t: Vector2<f64>,
    pub penetration: f64,
    pub torn: bool,
    pub time_s: f64,
    /// KKT solves that failed (step skipped).
    pub model_errors: u64,
    pub max_residual: f64,
    pub contacts: u64,
    in_contact: bool,
}

impl DualArmPlant {
    pub fn new(cfg: DualArmConfig) -> Self {
        let model = cfg.model();
        let q = SVector::<f64, 6>::from_column_slice(&cfg.initial_q);
        let x_o = model.object_from_flange1(&model.flange_poses(q.as_slice())[0]);
        Self {
            surface: cfg.surface.surface(),
            cfg,
            model,
            q,
            qd: SVector::zeros(),
            x_o,
            xd_o: Vector3::zeros(),
            f_e: SVector::zeros(),
            f_t: Vector2::zeros(),
            penetration: 0.0,
            torn: false,
            time_s: 0.0,
            model_errors: 0,
            max_residual: 0.0,
            contacts: 0,
            in_contact: false,
        }
    }

    pub fn tip(&self) -> Vector3<f64> {
        self.model.tip_pose(&self.x_o)
    }

    /// Contact force on the tip and its wrench about the COM (𝓡⁻ᵀ F_t).
    fn contact_wrench(&mut self) -> Vector3<f64> {
        let tip = self.tip();
        let p = Vector2::new(tip.x, tip.y);
        let (depth, jt) = self.surface.contact(&p);
        let mut f = jt * (self.cfg.stiffness_n_m * depth);
        if depth > 0.0 {
            let tip_v = DualArm::tip_map(self.x_o[2], &self.model.r[2])
                .try_inverse()
                .map(|r| r * self.xd_o)
                .unwrap_or_default();
            f -= jt * (self.cfg.contact_damping_n_s_m * jt.dot(&Vector2::new(tip_v.x, tip_v.y)));
        }
        if depth > 0.0 && !self.in_contact {
            self.contacts += 1;
        }
        self.in_contact = depth > 0.0;
        self.penetration = depth;
        self.f_t = f;
        let r = tandem_model::dual_arm::rot(self.x_o[2], &self.model.r[2]);
        Vector3::new(f.x, f.y, r.x * f.y - r.y * f.x)
    }

    /// Closure residual Φ (6).
    fn residual(&self) -> SVector<f64, 6> {
        let xe = self.model.flange_poses(self.q.as_slice());
        let mut r = SVector::<f64, 6>::zeros();
        for i in 0..2 {
            let g = self.model.grasp_pose(&self.x_o, i);
            r.fixed_rows_mut::<3>(3 * i).copy_from(&(xe[i] - g));
        }
        r
    }

    /// Advances by `dt` under joint torques `tau` (already limited).
    pub fn step(&mut self, tau: &SVector<f64, 6>, dt: f64) {
        let n = self.cfg.substeps as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            if !self.torn && self.cfg.tear_at_s >= 0.0 && self.time_s >= self.cfg.tear_at_s {
                self.tear();
            }
            self.substep(tau, h);
            self.time_s += h;
        }
    }

    fn tear(&mut self) {
        self.torn = true;
        self.f_e = SVector::zeros();
    }

    fn substep(&mut self, tau: &SVector<f64, 6>, h: f64) {
        let wrench_o = self.contact_wrench();
        let mut mm = SMatrix::<f64, 15, 15>::zeros();
        let mut rhs = SVector::<f64, 15>::zeros();
        for i in 0..2 {
            let arm = &self.model.arms[i];
            let q = self.q.fixed_rows::<3>(3 * i).into_owned();
            let qd = self.qd.fixed_rows::<3>(3 * i).into_owned();
            mm.fixed_view_mut::<3, 3>(3 * i, 3 * i)
                .copy_from(&arm.mass_matrix(&q));
            let f = tau.fixed_rows::<3>(3 * i) - arm.coriolis_matrix(&q, &qd) * qd;
            rhs.fixed_rows_mut::<3>(3 * i).copy_from(&f);
        }
        let (m, i_o) = (self.model.object_mass, self.model.object_inertia);
        mm[(6, 6)] = m;
        mm[(7, 7)] = m;
        mm[(8, 8)] = i_o;
        rhs.fixed_rows_mut::<3>(6).copy_from(&wrench_o);
        if self.torn {
            for k in 0..6 {
                mm[(9 + k, 9 + k)] = 1.0;
            }
        } else {
            let jo = DualArm::grasp_matrix(self.x_o[2], &self.model.r);
            let mut a = SMatrix::<f64, 6, 9>::zeros();
            let mut jd_qd = SVector::<f64, 6>::zeros();
            for i in 0..2 {
                let arm = &self.model.arms[i];
                let q = self.q.fixed_rows::<3>(3 * i).into_owned();
                let qd = self.qd.fixed_rows::<3>(3 * i).into_owned();
                a.fixed_view_mut::<3, 3>(3 * i, 3 * i)
                    .copy_from(&arm.jacobian(&q));
                jd_qd
                    .fixed_rows_mut::<3>(3 * i)
                    .copy_from(&arm.jdot_qdot(&q, &qd));
            }
            a.fixed_view_mut::<6, 3>(0, 6).copy_from(&(-jo));
            let mut zd = SVector::<f64, 9>::zeros();
            zd.fixed_rows_mut::<6>(0).copy_from(&self.qd);
            zd.fixed_rows_mut::<3>(6).copy_from(&self.xd_o);
            let phi = self.residual();
            let phid = a * zd;
            let b = -jd_qd + self.model.grasp_dot_xo(&self.x_o, &self.xd_o)
                - phid * (2.0 * BAUMGARTE_W)
                - phi * (BAUMGARTE_W * BAUMGARTE_W);
            mm.fixed_view_mut::<9, 6>(0, 9).copy_from(&(-a.transpose()));
            mm.fixed_view_mut::<6, 9>(9, 0).copy_from(&a);
            rhs.fixed_rows_mut::<6>(9).copy_from(&b);
            self.max_residual = self.max_residual.max(phi.amax());
        }
        let Some(sol) = mm.lu().solve(&rhs) else {
            self.model_errors += 1;
            return;
        };
        if !sol.iter().all(|x| x.is_finite()) {
            self.model_errors += 1;
            return;
        }
        if !self.torn {
            self.f_e = -sol.fixed_rows::<6>(9).into_owned();
            for i in 0..2 {
                let f = self.f_e.fixed_rows::<2>(3 * i).norm();
                if f > self.cfg.tear_force_n {
                    self.tear();
                }
            }
        }
        self.qd += sol.fixed_rows::<6>(0) * h;
        self.xd_o += sol.fixed_rows::<3>(6) * h;
        self.q += self.qd * h;
        self.x_o += self.xd_o * h;
    }

    /// Whether the sensors deliver a sample at this time.
    pub fn ft_fresh(&self) -> bool {
        self.cfg.ft_stale_at_s < 0.0 || self.time_s < self.cfg.ft_stale_at_s
    }

    /// True internal force λ_I = 𝓕 F_e and contact force magnitude λ_t.
    pub fn lambdas(&self) -> (f64, f64) {
        let xe = self.model.flange_poses(self.q.as_slice());
        let f = DualArm::internal_direction(
            &Vector2::new(xe[0].x, xe[0].y),
            &Vector2::new(xe[1].x, xe[1].y),
        );
        (f.dot(&self.f_e), self.f_t.norm())
    }

    /// The ground-truth values ([`layout`]).
    pub fn truth(&self, v: &mut [f64]) {
        v[layout::Q..layout::Q + 6].copy_from_slice(self.q.as_slice());
        v[layout::QD..layout::QD + 6].copy_from_slice(self.qd.as_slice());
        v[layout::TIP..layout::TIP + 3].copy_from_slice(self.tip().as_slice());
        v[layout::COM..layout::COM + 3].copy_from_slice(self.x_o.as_slice());
        v[layout::FE..layout::FE + 6].copy_from_slice(self.f_e.as_slice());
        v[layout::FT] = self.f_t.x;
        v[layout::FT + 1] = self.f_t.y;
        let (li, lt) = self.lambdas();
        v[layout::LAMBDA_I] = li;
        v[layout::LAMBDA_T] = lt;
        v[layout::RESIDUAL] = if self.torn {
            0.0
        } else {
            self.residual().amax()
        };
        v[layout::IN_CONTACT] = self.in_contact as u8 as f64;
        v[layout::PENETRATION] = self.penetration;
        v[layout::TORN] = self.torn as u8 as f64;
    }

    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(self.qd.iter())
            .chain(self.x_o.iter())
            .all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unforced_chain_stays_closed_and_still() {
        let mut p = DualArmPlant::new(DualArmConfig::default());
        for _ in 0..1000 {
            p.step(&SVector::zeros(), 1e-3);
        }
        assert!(
            p.qd.amax() < 1e-9 && p.f_e.amax() < 1e-6,
            "{} {}",
            p.qd,
            p.f_e
        );
    }

    #[test]
    fn opposing_torques_squeeze_without_motion_and_closure_holds() {
        // torques that press the flanges along the internal direction: J_Dᵀ 𝓕ᵀ λ
        let mut p = DualArmPlant::new(DualArmConfig::default());
        let xe = p.model.flange_poses(p.q.as_slice());
        let f = DualArm::internal_direction(
            &Vector2::new(xe[0].x, xe[0].y),
            &Vector2::new(xe[1].x, xe[1].y),
        );
        let mut jd = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..2 {
            let q = p.q.fixed_rows::<3>(3 * i).into_owned();
            jd.fixed_view_mut::<3, 3>(3 * i, 3 * i)
                .copy_from(&p.model.arms[i].jacobian(&q));
        }
        let tau = jd.transpose() * f * 20.0;
        for _ in 0..500 {
            p.step(&tau, 1e-3);
        }
        let (li, _) = p.lambdas();
        assert!((li - 20.0).abs() < 1e-3, "λ_I = {li}");
        assert!(p.qd.amax() < 1e-6);
        assert!(p.max_residual < 1e-9);
    }

    #[test]
    fn energy_is_conserved_under_free_motion() {
        // an initial joint-space kick compatible with the grasp; no torques, no contact
        let mut p = DualArmPlant::new(DualArmConfig::default());
        p.xd_o = Vector3::new(0.05, -0.03, 0.02);
        for i in 0..2 {
            let q = p.q.fixed_rows::<3>(3 * i).into_owned();
            let xe_d = DualArm::grasp_matrix(p.x_o[2], &p.model.r).fixed_rows::<3>(3 * i) * p.xd_o;
            let qd = p.model.arms[i].jacobian(&q).try_inverse().unwrap() * xe_d;
            p.qd.fixed_rows_mut::<3>(3 * i).copy_from(&qd);
        }
        let energy = |p: &DualArmPlant| {
            let mut e = 0.5 * p.model.object_mass * (p.xd_o.x.powi(2) + p.xd_o.y.powi(2))
                + 0.5 * p.model.object_inertia * p.xd_o.z.powi(2);
            for i in 0..2 {
                let q = p.q.fixed_rows::<3>(3 * i).into_owned();
                let qd = p.qd.fixed_rows::<3>(3 * i).into_owned();
                e += 0.5 * (qd.transpose() * p.model.arms[i].mass_matrix(&q) * qd)[0];
            }
            e
        };
        let e0 = energy(&p);
        for _ in 0..500 {
            p.step(&SVector::zeros(), 1e-3);
        }
        assert!((energy(&p) - e0).abs() < 0.02 * e0, "{e0} → {}", energy(&p));
        assert!(p.max_residual < 1e-4);
    }

    #[test]
    fn config_refuses_bad_stiffness_and_singular_start() {
        let t: toml::Table = toml::from_str("stiffness_n_m = 0.0").unwrap();
        let e = DualArmConfig::from_table(&t, "plant[0]").unwrap_err();
        assert_eq!(e.path, "plant[0].stiffness_n_m");
        let t: toml::Table =
            toml::from_str("initial_q = [1.0, 0.0, 0.0, -1.0, -1.5, 0.0]").unwrap();
        let e = DualArmConfig::from_table(&t, "plant[0]").unwrap_err();
        assert_eq!(e.path, "plant[0].initial_q");
        assert!(DualArmConfig::from_table(&toml::Table::new(), "plant[0]").is_ok());
    }
}
