//! Quanser 2-DOF planar pantograph (five-bar, two base motors), Campion & Hayward (2005)
//! kinematics (robots.md).
//!
//! Frame: motor 1 at the origin, motor 2 at `(−a5, 0)`, handle `P3` on the `+y` side
//! ("elbows out"). `θ = (θ1, θ5)` are the motor angles from `+x`, counter-clockwise.
//! `P2 = a1 (cos θ1, sin θ1)`, `P4 = (a4 cos θ5 − a5, a4 sin θ5)`, `d = |P4 − P2|`,
//! `b = (a2² − a3² + d²)/(2d)`, `h = √(a2² − b²)`,
//! `P3 = P2 + (b/d)(P4 − P2) + (h/d)·(Δy, −Δx)` with `(Δx, Δy) = P4 − P2`.
//!
//! Jacobian (derived here, not copied): differentiate the two closure constraints
//! `|P3 − P2|² = a2²`, `|P3 − P4|² = a3²`:
//! `[(P3 − P2)ᵀ; (P3 − P4)ᵀ] Ṗ3 = diag((P3 − P2)·∂P2/∂θ1, (P3 − P4)·∂P4/∂θ5) θ̇`,
//! so `J = A⁻¹ D`; `J̇ = A⁻¹ (Ḋ − Ȧ J)`. Tested against central finite differences.
//!
//! No public link dimensions exist; [`PantographParams::default`] is a plausible tabletop
//! device. The device works in a horizontal plane, so `G = 0`. Dynamics are the simplest
//! lumped model: proximal links (uniform rods) plus motor rotors as inertias `I1`, `I4` about
//! the motor axes, each distal link's mass split half to its elbow (carried by the proximal
//! link) and half to the handle, plus a handle mass: `M = diag(c1, c2) + m_e Jᵀ J`,
//! `C = m_e Jᵀ J̇` (`Ṁ − 2C = m_e (J̇ᵀJ − JᵀJ̇)` is skew).

use nalgebra::{Cholesky, Matrix2, SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

use crate::chain::{coulomb_sign, Friction};
use crate::error::ModelError;

/// Regressor columns: `c1, c2, m_e`, 2 viscous, 2 Coulomb.
pub const PANTOGRAPH_PARAMS: usize = 7;

/// Pantograph geometry and inertia (overridable from config).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PantographParams {
    /// Proximal link 1 (motor 1 → P2), m.
    pub a1: f64,
    /// Distal link P2 → P3, m.
    pub a2: f64,
    /// Distal link P4 → P3, m.
    pub a3: f64,
    /// Proximal link 2 (motor 2 → P4), m.
    pub a4: f64,
    /// Motor separation, m.
    pub a5: f64,
    /// Proximal link masses, kg.
    pub m1: f64,
    /// See `m1`.
    pub m4: f64,
    /// Distal link masses, kg.
    pub m2: f64,
    /// See `m2`.
    pub m3: f64,
    /// Handle mass at P3, kg.
    pub m_handle: f64,
    /// Rotor inertia of each motor (reflected), kg·m².
    pub rotor_inertia: f64,
}

impl Default for PantographParams {
    fn default() -> Self {
        Self {
            a1: 0.15,
            a2: 0.20,
            a3: 0.20,
            a4: 0.15,
            a5: 0.05,
            m1: 0.10,
            m4: 0.10,
            m2: 0.12,
            m3: 0.12,
            m_handle: 0.05,
            rotor_inertia: 5e-5,
        }
    }
}

impl PantographParams {
    /// Lumped `[c1, c2, m_e]` (module docs).
    pub fn lumped(&self) -> SVector<f64, 3> {
        let c1 = self.rotor_inertia
            + self.m1 * self.a1 * self.a1 / 3.0
            + 0.5 * self.m2 * self.a1 * self.a1;
        let c2 = self.rotor_inertia
            + self.m4 * self.a4 * self.a4 / 3.0
            + 0.5 * self.m3 * self.a4 * self.a4;
        let me = 0.5 * (self.m2 + self.m3) + self.m_handle;
        SVector::<f64, 3>::new(c1, c2, me)
    }
}

/// Kinematic state at one configuration: the joint positions and `A`, `D` of the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PantographKinematics {
    /// Elbow of link 1.
    pub p2: Vector2<f64>,
    /// Handle.
    pub p3: Vector2<f64>,
    /// Elbow of link 4.
    pub p4: Vector2<f64>,
    /// Handle Jacobian `Ṗ3 = J θ̇`.
    pub jacobian: Matrix2<f64>,
}

/// The pantograph model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pantograph {
    /// Geometry and inertia.
    pub params: PantographParams,
    /// Motor friction (defaults to zero).
    pub friction: [Friction; 2],
}

impl Pantograph {
    /// Positions and Jacobian; `NotAssemblable` when the distal links cannot meet and
    /// `Singular` when they are aligned (`A` not invertible).
    pub fn kinematics(&self, th: &Vector2<f64>) -> Result<PantographKinematics, ModelError> {
        let p = &self.params;
        let (s1, c1) = th[0].sin_cos();
        let (s5, c5) = th[1].sin_cos();
        let p2 = Vector2::new(p.a1 * c1, p.a1 * s1);
        let p4 = Vector2::new(p.a4 * c5 - p.a5, p.a4 * s5);
        let dv = p4 - p2;
        let d = dv.norm();
        if !d.is_finite() || d <= 1e-12 || d > p.a2 + p.a3 || d < (p.a2 - p.a3).abs() {
            return Err(ModelError::NotAssemblable);
        }
        let b = (p.a2 * p.a2 - p.a3 * p.a3 + d * d) / (2.0 * d);
        let h2 = p.a2 * p.a2 - b * b;
        if h2 < 0.0 {
            return Err(ModelError::NotAssemblable);
        }
        let h = h2.sqrt();
        let p3 = p2 + dv * (b / d) + Vector2::new(dv.y, -dv.x) * (h / d);
        let dp2 = Vector2::new(-p.a1 * s1, p.a1 * c1);
        let dp4 = Vector2::new(-p.a4 * s5, p.a4 * c5);
        let u = p3 - p2;
        let w = p3 - p4;
        let a = Matrix2::new(u.x, u.y, w.x, w.y);
        let dm = Matrix2::new(u.dot(&dp2), 0.0, 0.0, w.dot(&dp4));
        let ainv = a.try_inverse().ok_or(ModelError::Singular {
            what: "pantograph closure matrix",
        })?;
        Ok(PantographKinematics {
            p2,
            p3,
            p4,
            jacobian: ainv * dm,
        })
    }

    /// Handle position `P3`, m.
    pub fn position(&self, th: &Vector2<f64>) -> Result<Vector2<f64>, ModelError> {
        Ok(self.kinematics(th)?.p3)
    }

    /// Handle Jacobian.
    pub fn jacobian(&self, th: &Vector2<f64>) -> Result<Matrix2<f64>, ModelError> {
        Ok(self.kinematics(th)?.jacobian)
    }

    /// `J̇` along `θ̇`: `A⁻¹ (Ḋ − Ȧ J)`.
    pub fn jacobian_dot(
        &self,
        th: &Vector2<f64>,
        thd: &Vector2<f64>,
    ) -> Result<Matrix2<f64>, ModelError> {
        let k = self.kinematics(th)?;
        self.jacobian_dot_from(&k, th, thd)
    }

    /// [`Pantograph::jacobian_dot`] from already computed kinematics.
    pub fn jacobian_dot_from(
        &self,
        k: &PantographKinematics,
        th: &Vector2<f64>,
        thd: &Vector2<f64>,
    ) -> Result<Matrix2<f64>, ModelError> {
        let p = &self.params;
        let (s1, c1) = th[0].sin_cos();
        let (s5, c5) = th[1].sin_cos();
        let dp2 = Vector2::new(-p.a1 * s1, p.a1 * c1);
        let dp4 = Vector2::new(-p.a4 * s5, p.a4 * c5);
        let v2 = dp2 * thd[0];
        let v4 = dp4 * thd[1];
        let v3 = k.jacobian * thd;
        let u = k.p3 - k.p2;
        let w = k.p3 - k.p4;
        let (ud, wd) = (v3 - v2, v3 - v4);
        let a = Matrix2::new(u.x, u.y, w.x, w.y);
        let ad = Matrix2::new(ud.x, ud.y, wd.x, wd.y);
        // d/dt[(P3−P2)·P2'] = (Ṗ3−Ṗ2)·P2' + (P3−P2)·P2'' θ̇1, P2'' = −P2.
        let dd = Matrix2::new(
            ud.dot(&dp2) - u.dot(&k.p2) * thd[0],
            0.0,
            0.0,
            wd.dot(&dp4) - w.dot(&(k.p4 + Vector2::new(p.a5, 0.0))) * thd[1],
        );
        let ainv = a.try_inverse().ok_or(ModelError::Singular {
            what: "pantograph closure matrix",
        })?;
        Ok(ainv * (dd - ad * k.jacobian))
    }

    /// `∂J/∂θ_k` (J̇ is linear in θ̇).
    pub fn jacobian_partial(
        &self,
        th: &Vector2<f64>,
        k: usize,
    ) -> Result<Matrix2<f64>, ModelError> {
        let mut e = Vector2::zeros();
        if k < 2 {
            e[k] = 1.0;
        }
        self.jacobian_dot(th, &e)
    }

    /// `M(θ) = diag(c1, c2) + m_e Jᵀ J`.
    pub fn mass_matrix(&self, th: &Vector2<f64>) -> Result<Matrix2<f64>, ModelError> {
        let l = self.params.lumped();
        let j = self.jacobian(th)?;
        Ok(Matrix2::new(l[0], 0.0, 0.0, l[1]) + j.transpose() * j * l[2])
    }

    /// `C(θ, θ̇) = m_e Jᵀ J̇`.
    pub fn coriolis_matrix(
        &self,
        th: &Vector2<f64>,
        thd: &Vector2<f64>,
    ) -> Result<Matrix2<f64>, ModelError> {
        let k = self.kinematics(th)?;
        let jd = self.jacobian_dot_from(&k, th, thd)?;
        Ok(k.jacobian.transpose() * jd * self.params.lumped()[2])
    }

    /// Gravity torque: zero (horizontal plane).
    pub fn gravity_torque(&self, _th: &Vector2<f64>) -> Vector2<f64> {
        Vector2::zeros()
    }

    /// Friction `F_v v + F_c sgn(θ̇)`.
    pub fn friction_torque(&self, thd: &Vector2<f64>, v: &Vector2<f64>) -> Vector2<f64> {
        Vector2::from_fn(|i, _| {
            self.friction[i].viscous * v[i] + self.friction[i].coulomb * coulomb_sign(thd[i])
        })
    }

    /// True parameters in regressor layout: `c1, c2, m_e`, viscous ×2, Coulomb ×2.
    pub fn parameters(&self) -> SVector<f64, PANTOGRAPH_PARAMS> {
        let l = self.params.lumped();
        SVector::<f64, PANTOGRAPH_PARAMS>::from_column_slice(&[
            l[0],
            l[1],
            l[2],
            self.friction[0].viscous,
            self.friction[1].viscous,
            self.friction[0].coulomb,
            self.friction[1].coulomb,
        ])
    }

    /// Eq. (14) without the operator terms: `Y θ = M a + C(θ, θ̇) v + F_f`.
    pub fn regressor(
        &self,
        th: &Vector2<f64>,
        thd: &Vector2<f64>,
        v: &Vector2<f64>,
        a: &Vector2<f64>,
    ) -> Result<SMatrix<f64, 2, PANTOGRAPH_PARAMS>, ModelError> {
        let k = self.kinematics(th)?;
        let jd = self.jacobian_dot_from(&k, th, thd)?;
        let j = k.jacobian;
        let mut y = SMatrix::<f64, 2, PANTOGRAPH_PARAMS>::zeros();
        y[(0, 0)] = a[0];
        y[(1, 1)] = a[1];
        y.set_column(2, &(j.transpose() * (j * a + jd * v)));
        y[(0, 3)] = v[0];
        y[(1, 4)] = v[1];
        y[(0, 5)] = coulomb_sign(thd[0]);
        y[(1, 6)] = coulomb_sign(thd[1]);
        Ok(y)
    }

    /// Forward dynamics: `θ̈ = M⁻¹ (τ + Jᵀ f_h − C θ̇ − F_f)`.
    pub fn forward_dynamics(
        &self,
        th: &Vector2<f64>,
        thd: &Vector2<f64>,
        tau: &Vector2<f64>,
        f_h: &Vector2<f64>,
    ) -> Result<Vector2<f64>, ModelError> {
        let k = self.kinematics(th)?;
        let jd = self.jacobian_dot_from(&k, th, thd)?;
        let l = self.params.lumped();
        let j = k.jacobian;
        let m = Matrix2::new(l[0], 0.0, 0.0, l[1]) + j.transpose() * j * l[2];
        let c = j.transpose() * jd * l[2];
        let rhs = tau + j.transpose() * f_h - c * thd - self.friction_torque(thd, thd);
        let chol = Cholesky::new(m).ok_or(ModelError::Singular {
            what: "pantograph mass matrix",
        })?;
        Ok(chol.solve(&rhs))
    }
}
