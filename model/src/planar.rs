//! A planar 3R arm (seed 003, Ren et al. 2017, Sec. 5): kinematics, dynamics and both
//! regressors, in the plane of motion (no gravity in that plane: the arms lie on a table and
//! are seen from above, which is what the paper's top-view snapshots, Figs. 5 and 8, show).
//!
//! Pose `x = (x, y, θ)`: the flange position and its absolute angle, world frame. Absolute link
//! angles `φ_k = β + Σ_{j≤k} q_j` (β the base angle), so `φ = β·1 + L q` with `L` lower
//! triangular of ones.
//!
//! # Dynamics (eq. (8), one arm)
//! The kinetic energy of a planar chain is `T = ½ Σ_ij D_ij cos(φ_i − φ_j) φ̇_i φ̇_j` with the
//! constant symmetric `D`:
//! `D_ii = I_i + m_i c_i² + l_i² Σ_{k>i} m_k`, `D_ij = l_i (m_j c_j + l_j Σ_{k>j} m_k)` (i < j),
//! `c_i` the distance of link i's COM from its joint, `I_i` its inertia about the COM.
//! Lagrange in φ gives `τ_φ,i = Σ_j D_ij (cos(φ_i−φ_j) φ̈_j + sin(φ_i−φ_j) φ̇_j²)`; with
//! `C_φ,ij = D_ij sin(φ_i−φ_j) φ̇_j` the matrix `Ṁ_φ − 2C_φ` is skew. In joint coordinates
//! `M = Lᵀ M_φ L`, `C = Lᵀ C_φ L`, `τ = Lᵀ τ_φ`.
//!
//! # Regressors
//! * Dynamic (Property 2, eq. (9)/(35)): `M a + C(q, q̇) v = Y(q, q̇, v, a) θ` with the six
//!   base parameters `θ = (D_11, D_22, D_33, D_12, D_13, D_23)` ([`Planar3::dyn_params`]): the
//!   lengths are absorbed into θ, so the regressor needs no kinematic parameter.
//! * Kinematic (eq. (2)): `ẋ = Y_k(q, q̇) θ_k`, `θ_k = (l_1, l_2, l_3)`; the angle row of
//!   `Y_k` is zero (θ̇ = Σ q̇ does not depend on the lengths).

use nalgebra::{Matrix3, SMatrix, Vector3};

/// One planar 3R arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar3 {
    /// Base position (x, y), m, and angle β, rad, world frame.
    pub base: [f64; 3],
    /// Link lengths l_1..l_3, m.
    pub l: [f64; 3],
    /// COM distances from each link's joint c_1..c_3, m.
    pub c: [f64; 3],
    /// Link masses, kg.
    pub m: [f64; 3],
    /// Link inertias about their COMs (axis normal to the plane), kg·m².
    pub inertia: [f64; 3],
}

/// Columns of [`Planar3::regressor`].
pub const PLANAR3_PARAMS: usize = 6;

fn l_mat() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0)
}

impl Planar3 {
    /// Absolute link angles φ.
    pub fn phi(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let b = self.base[2];
        Vector3::new(b + q[0], b + q[0] + q[1], b + q[0] + q[1] + q[2])
    }

    /// Flange pose (x, y, θ), world frame, with link lengths `l`.
    pub fn fk_with(&self, q: &Vector3<f64>, l: &[f64; 3]) -> Vector3<f64> {
        let p = self.phi(q);
        let mut x = Vector3::new(self.base[0], self.base[1], p[2]);
        for k in 0..3 {
            x[0] += l[k] * p[k].cos();
            x[1] += l[k] * p[k].sin();
        }
        x
    }

    /// Flange pose with the arm's own lengths.
    pub fn fk(&self, q: &Vector3<f64>) -> Vector3<f64> {
        self.fk_with(q, &self.l)
    }

    /// Geometric Jacobian `ẋ = J q̇` (eq. (1), one arm) with link lengths `l`.
    pub fn jacobian_with(&self, q: &Vector3<f64>, l: &[f64; 3]) -> Matrix3<f64> {
        let p = self.phi(q);
        let mut j = Matrix3::zeros();
        for col in 0..3 {
            for k in col..3 {
                j[(0, col)] -= l[k] * p[k].sin();
                j[(1, col)] += l[k] * p[k].cos();
            }
            j[(2, col)] = 1.0;
        }
        j
    }

    /// The Jacobian with the arm's own lengths.
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        self.jacobian_with(q, &self.l)
    }

    /// `J̇ q̇ = −Σ_k l_k φ̇_k² (cos φ_k, sin φ_k)`, angle row 0.
    pub fn jdot_qdot(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
        let p = self.phi(q);
        let w = l_mat() * qd;
        let mut a = Vector3::zeros();
        for k in 0..3 {
            a[0] -= self.l[k] * w[k] * w[k] * p[k].cos();
            a[1] -= self.l[k] * w[k] * w[k] * p[k].sin();
        }
        a
    }

    /// Kinematic regressor `Y_k(q, q̇)` of eq. (2): `ẋ = Y_k θ_k`, θ_k = (l_1, l_2, l_3).
    pub fn kin_regressor(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.phi(q);
        let w = l_mat() * qd;
        let mut y = Matrix3::zeros();
        for k in 0..3 {
            y[(0, k)] = -w[k] * p[k].sin();
            y[(1, k)] = w[k] * p[k].cos();
        }
        y
    }

    /// The symmetric constant `D` of the kinetic energy (module doc).
    pub fn d_matrix(&self) -> Matrix3<f64> {
        let (l, c, m, i) = (self.l, self.c, self.m, self.inertia);
        let beyond = |k: usize| (k + 1..3).map(|j| m[j]).sum::<f64>();
        let mut d = Matrix3::zeros();
        for a in 0..3 {
            d[(a, a)] = i[a] + m[a] * c[a] * c[a] + l[a] * l[a] * beyond(a);
            for b in a + 1..3 {
                let v = l[a] * (m[b] * c[b] + l[b] * beyond(b));
                d[(a, b)] = v;
                d[(b, a)] = v;
            }
        }
        d
    }

    /// The six base parameters θ of [`Planar3::regressor`]: D_11, D_22, D_33, D_12, D_13, D_23.
    pub fn dyn_params(&self) -> [f64; PLANAR3_PARAMS] {
        let d = self.d_matrix();
        [
            d[(0, 0)],
            d[(1, 1)],
            d[(2, 2)],
            d[(0, 1)],
            d[(0, 2)],
            d[(1, 2)],
        ]
    }

    /// Inertia matrix `M(q)` (symmetric positive definite).
    pub fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.phi(q);
        let d = self.d_matrix();
        let mphi = Matrix3::from_fn(|i, j| d[(i, j)] * (p[i] - p[j]).cos());
        l_mat().transpose() * mphi * l_mat()
    }

    /// Coriolis matrix `C(q, q̇)` with `Ṁ − 2C` skew.
    pub fn coriolis_matrix(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.phi(q);
        let w = l_mat() * qd;
        let d = self.d_matrix();
        let cphi = Matrix3::from_fn(|i, j| d[(i, j)] * (p[i] - p[j]).sin() * w[j]);
        l_mat().transpose() * cphi * l_mat()
    }

    /// Slotine–Li regressor: `M(q) a + C(q, q̇) v = Y(q, q̇, v, a) θ` (eqs. (9), (35)).
    pub fn regressor(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        v: &Vector3<f64>,
        a: &Vector3<f64>,
    ) -> SMatrix<f64, 3, PLANAR3_PARAMS> {
        let p = self.phi(q);
        let lm = l_mat();
        let (w, vp, ap) = (lm * qd, lm * v, lm * a);
        let mut y = SMatrix::<f64, 3, PLANAR3_PARAMS>::zeros();
        for i in 0..3 {
            y[(i, i)] = ap[i];
        }
        // off-diagonal parameters D_01, D_02, D_12 in columns 3, 4, 5
        for (col, (i, j)) in [(0usize, 1usize), (0, 2), (1, 2)].into_iter().enumerate() {
            let (cij, sij) = ((p[i] - p[j]).cos(), (p[i] - p[j]).sin());
            y[(i, 3 + col)] = cij * ap[j] + sij * w[j] * vp[j];
            y[(j, 3 + col)] = cij * ap[i] - sij * w[i] * vp[i];
        }
        lm.transpose() * y
    }

    /// Joint accelerations under torques `tau` and an external flange wrench `f` (the wrench
    /// the flange exerts on its environment: `M q̈ + C q̇ = τ − Jᵀ f`). `None` if M is singular.
    pub fn forward_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
        f: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let rhs = tau - self.coriolis_matrix(q, qd) * qd - self.jacobian(q).transpose() * f;
        self.mass_matrix(q).cholesky().map(|c| c.solve(&rhs))
    }

    /// Inverse kinematics of the flange pose `x` (elbow sign `elbow` = ±1), `None` when the
    /// wrist point is out of the annulus `|l_1 − l_2| ≤ r ≤ l_1 + l_2`.
    pub fn ik(&self, x: &Vector3<f64>, elbow: f64) -> Option<Vector3<f64>> {
        let [l1, l2, l3] = self.l;
        let wx = x[0] - self.base[0] - l3 * x[2].cos();
        let wy = x[1] - self.base[1] - l3 * x[2].sin();
        let r2 = wx * wx + wy * wy;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c2) {
            return None;
        }
        let q2 = elbow.signum() * c2.acos();
        let q1 = wy.atan2(wx) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos()) - self.base[2];
        let q3 = x[2] - self.base[2] - q1 - q2;
        Some(Vector3::new(q1, q2, q3))
    }
}
