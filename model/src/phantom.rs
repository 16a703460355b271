//! SensAble/3D Systems Phantom Premium 1.5A, Cavusoglu et al. (2002) model (robots.md).
//!
//! Frame at the workspace centre, y up; `q3` is an absolute angle (parallel drive). `M(q)` and
//! gravity are robots.md's closed forms; `C(q, q̇)` comes from `M` by Christoffel symbols.
//! The dynamics are linear in eight lumped parameters ([`PhantomParams::lumped`]):
//! `M11 = p1 + p2 cos 2q2 + p3 cos 2q3 + p4 cos q2 sin q3`, `M22 = p5`, `M33 = p6`,
//! `M23 = −½ p4 sin(q2 − q3)`, `G2 = g p7 cos q2`, `G3 = g p8 sin q3`; the drives' armature
//! adds to `p1`, `p5` and `p6` (see the drive data below).
//! The regressor adds viscous (on `v`) and Coulomb (on `sgn q̇`) friction per joint.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::chain::{coulomb_sign, Friction, STANDARD_GRAVITY};
use crate::error::ModelError;
use crate::lagrange::christoffel_coriolis;

/// Number of lumped inertial/gravity parameters.
pub const PHANTOM_LUMPED: usize = 8;
/// Regressor columns: 8 lumped + 3 viscous + 3 Coulomb.
pub const PHANTOM_PARAMS: usize = PHANTOM_LUMPED + 6;

/// Drive data (robots.md): Maxon RE25 motors, torque constant, N·m/A.
pub const PHANTOM_MOTOR_KT: f64 = 23.4e-3;
/// Capstan reduction of joints 1..3.
pub const PHANTOM_CAPSTAN_RATIO: [f64; 3] = [13.3, 11.2, 11.2];
/// Encoder counts per motor revolution.
pub const PHANTOM_ENCODER_COUNTS: u32 = 1024;

// The drives' own dynamics, from the data sheet of the Phantom's motor, the Maxon RE 25
// 118743 (12 V, graphite brushes), as the mahilab/Phantom project (Rice University, a
// reverse-engineered Phantom Premium 1.0/1.5) lists it: rotor inertia 10.3 g·cm², no-load
// current 26.3 mA, torque constant 23.4 mN·m/A (robots.md's), terminal resistance 2.18 Ω,
// inductance 0.238 mH, continuous torque 28.6 mN·m, stall torque 129 mN·m.
//
// What follows from them, per joint (capstan ratio N):
// - armature N² J_rotor: 1.82e-4 kg·m² on joint 1 (N = 13.3), 1.29e-4 on joints 2 and 3
//   (N = 11.2): 5 % of the links' p5 (2.4e-3) and 14 % of p6 (9.3e-4); it is in
//   [`PhantomParams::armature`] (no body of robots.md's model turns at N q̇, so the links'
//   parameters do not hold it);
// - residual friction: the motor's no-load torque k_t I_0 = 0.62 mN·m, N times at the joint
//   (8.2 / 6.9 / 6.9 mN·m), [`phantom_drive_friction`]; the capstans' own losses are not
//   published and not added;
// - the torque loop: the amplifier drives current, whose electrical time constant L/R is
//   0.11 ms, a ninth of the 1 ms cycle: not modelled (a lag that short is below a substep);
// - the encoders (1024 lines, 4096 counts a motor turn): 0.12 / 0.14 / 0.14 mrad at the
//   joints, about 25 µm at the handle, below the errors at stake: not modelled;
// - torque range: 0.38 / 0.32 / 0.32 N·m continuous at the joints, 1.72 / 1.44 / 1.44 N·m
//   at stall; the shim's limits (1.0 / 0.8 / 0.8 N·m) lie between them.

/// Rotor inertia of the Maxon RE 25 118743, kg·m² (10.3 g·cm², data sheet).
pub const PHANTOM_ROTOR_INERTIA_KG_M2: f64 = 10.3e-7;
/// No-load current of the Maxon RE 25 118743, A (data sheet): its friction torque is k_t I_0.
pub const PHANTOM_MOTOR_NO_LOAD_CURRENT_A: f64 = 26.3e-3;

/// Reflected rotor inertia of each joint's drive, N² J_rotor, kg·m².
pub fn phantom_armature() -> [f64; 3] {
    PHANTOM_CAPSTAN_RATIO.map(|n| n * n * PHANTOM_ROTOR_INERTIA_KG_M2)
}

/// The drives' residual friction at the joints: the motors' no-load torque k_t I_0 through the
/// capstans (Coulomb, N·m); no viscous part is published.
pub fn phantom_drive_friction() -> [Friction; 3] {
    PHANTOM_CAPSTAN_RATIO.map(|n| Friction {
        viscous: 0.0,
        coulomb: n * PHANTOM_MOTOR_KT * PHANTOM_MOTOR_NO_LOAD_CURRENT_A,
    })
}

/// Physical parameters (Cavusoglu et al. 2002, robots.md). Inertias `[xx, yy, zz]` in kg·m².
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhantomParams {
    /// Link lengths l1, l2, m.
    pub l1: f64,
    /// See `l1`.
    pub l2: f64,
    /// Offsets l3, l5, l6, m.
    pub l3: f64,
    /// See `l3`.
    pub l5: f64,
    /// See `l3`.
    pub l6: f64,
    /// Masses m_a, m_c, m_be, m_df, kg.
    pub m_a: f64,
    /// See `m_a`.
    pub m_c: f64,
    /// See `m_a`.
    pub m_be: f64,
    /// See `m_a`.
    pub m_df: f64,
    /// Inertia of body a.
    pub i_a: [f64; 3],
    /// Inertia of body c.
    pub i_c: [f64; 3],
    /// Inertia of body be.
    pub i_be: [f64; 3],
    /// Inertia of body df.
    pub i_df: [f64; 3],
    /// Base inertia about y.
    pub i_base_yy: f64,
    /// Gravity magnitude, m/s² (acts along −y).
    pub gravity: f64,
    /// Reflected rotor inertia of each joint's drive, kg·m² ([`phantom_armature`]): on M's
    /// diagonal, so in `p1`, `p5` and `p6`.
    pub armature: [f64; 3],
}

impl Default for PhantomParams {
    fn default() -> Self {
        Self {
            l1: 0.215,
            l2: 0.170,
            l3: 0.0325,
            l5: -0.0368,
            l6: 0.0527,
            m_a: 0.0202,
            m_c: 0.0249,
            m_be: 0.2359,
            m_df: 0.1906,
            i_a: [0.4864e-4, 0.001843e-4, 0.4864e-4],
            i_c: [0.959e-4, 0.959e-4, 0.0051e-4],
            i_be: [11.09e-4, 10.06e-4, 0.591e-4],
            i_df: [7.11e-4, 0.629e-4, 6.246e-4],
            i_base_yy: 11.87e-4,
            gravity: STANDARD_GRAVITY,
            armature: phantom_armature(),
        }
    }
}

impl PhantomParams {
    /// The eight lumped parameters `p1..p8` (module docs).
    pub fn lumped(&self) -> SVector<f64, PHANTOM_LUMPED> {
        let (l1, l2, l3, l5, l6) = (self.l1, self.l2, self.l3, self.l5, self.l6);
        let (ma, mc, mbe, mdf) = (self.m_a, self.m_c, self.m_be, self.m_df);
        let (ia, ic, ibe, idf) = (self.i_a, self.i_c, self.i_be, self.i_df);
        let p1 = (4.0 * ia[1]
            + 4.0 * ia[2]
            + 8.0 * self.i_base_yy
            + 4.0 * ibe[1]
            + 4.0 * ibe[2]
            + 4.0 * ic[1]
            + 4.0 * ic[2]
            + 4.0 * idf[1]
            + 4.0 * idf[2]
            + 4.0 * l1 * l1 * ma
            + l2 * l2 * ma
            + l1 * l1 * mc
            + 4.0 * l3 * l3 * mc)
            / 8.0
            + self.armature[0];
        let p2 = (4.0 * ibe[1] - 4.0 * ibe[2] + 4.0 * ic[1] - 4.0 * ic[2]
            + l1 * l1 * (4.0 * ma + mc))
            / 8.0;
        let p3 = (4.0 * ia[1] - 4.0 * ia[2] + 4.0 * idf[1]
            - 4.0 * idf[2]
            - l2 * l2 * ma
            - 4.0 * l3 * l3 * mc)
            / 8.0;
        let p4 = l1 * (l2 * ma + l3 * mc);
        let p5 = ibe[0] + ic[0] + l1 * l1 * ma + l1 * l1 * mc / 4.0 + self.armature[1];
        let p6 = ia[0] + idf[0] + l2 * l2 * ma / 4.0 + l3 * l3 * mc + self.armature[2];
        let p7 = 0.5 * (2.0 * l1 * ma + 2.0 * l5 * mbe + l1 * mc);
        let p8 = 0.5 * (l2 * ma + 2.0 * l3 * mc - 2.0 * l6 * mdf);
        SVector::<f64, PHANTOM_LUMPED>::from_column_slice(&[p1, p2, p3, p4, p5, p6, p7, p8])
    }
}

/// The Phantom Premium 1.5A model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Phantom {
    /// Physical parameters.
    pub params: PhantomParams,
    /// Joint friction: zero in the default (nominal) model; the simulated device has its
    /// drives' residual friction ([`phantom_drive_friction`]).
    pub friction: [Friction; 3],
}

/// `M(q) = Σ_l p_l M_l(q)` for `l = 1..6`, and `∂M_l/∂q_i`.
fn mass_basis(q: &Vector3<f64>) -> ([Matrix3<f64>; 6], [[Matrix3<f64>; 3]; 6]) {
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = q[2].sin_cos();
    let (s23, c23) = (q[1] - q[2]).sin_cos();
    let e = |r: usize, c: usize, v: f64| {
        let mut m = Matrix3::zeros();
        m[(r, c)] = v;
        m
    };
    let sym = |v: f64| {
        let mut m = Matrix3::zeros();
        m[(1, 2)] = v;
        m[(2, 1)] = v;
        m
    };
    let z = Matrix3::zeros();
    let basis = [
        e(0, 0, 1.0),
        e(0, 0, (2.0 * q[1]).cos()),
        e(0, 0, (2.0 * q[2]).cos()),
        e(0, 0, c2 * s3) + sym(-0.5 * s23),
        e(1, 1, 1.0),
        e(2, 2, 1.0),
    ];
    let d = [
        [z, z, z],
        [z, e(0, 0, -2.0 * (2.0 * q[1]).sin()), z],
        [z, z, e(0, 0, -2.0 * (2.0 * q[2]).sin())],
        [
            z,
            e(0, 0, -s2 * s3) + sym(-0.5 * c23),
            e(0, 0, c2 * c3) + sym(0.5 * c23),
        ],
        [z, z, z],
        [z, z, z],
    ];
    (basis, d)
}

impl Phantom {
    /// The simulated device: the nominal model with its drives' residual friction
    /// ([`phantom_drive_friction`]), which the controllers' model does not know.
    pub fn as_built() -> Self {
        Self {
            friction: phantom_drive_friction(),
            ..Self::default()
        }
    }

    /// Forward kinematics: handle position, m.
    pub fn position(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (l1, l2) = (self.params.l1, self.params.l2);
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let a = l1 * c2 + l2 * s3;
        Vector3::new(s1 * a, l2 - l2 * c3 + l1 * s2, -l1 + c1 * a)
    }

    /// Analytic Jacobian `ẋ = J q̇`.
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let (l1, l2) = (self.params.l1, self.params.l2);
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let a = l1 * c2 + l2 * s3;
        Matrix3::new(
            c1 * a,
            -s1 * l1 * s2,
            s1 * l2 * c3,
            0.0,
            l1 * c2,
            l2 * s3,
            -s1 * a,
            -c1 * l1 * s2,
            c1 * l2 * c3,
        )
    }

    /// `∂J/∂q_k`, analytic.
    pub fn jacobian_partial(&self, q: &Vector3<f64>, k: usize) -> Matrix3<f64> {
        let (l1, l2) = (self.params.l1, self.params.l2);
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let a = l1 * c2 + l2 * s3;
        match k {
            0 => Matrix3::new(
                -s1 * a,
                -c1 * l1 * s2,
                c1 * l2 * c3,
                0.0,
                0.0,
                0.0,
                -c1 * a,
                s1 * l1 * s2,
                -s1 * l2 * c3,
            ),
            1 => Matrix3::new(
                -c1 * l1 * s2,
                -s1 * l1 * c2,
                0.0,
                0.0,
                -l1 * s2,
                0.0,
                s1 * l1 * s2,
                -c1 * l1 * c2,
                0.0,
            ),
            2 => Matrix3::new(
                c1 * l2 * c3,
                0.0,
                -s1 * l2 * s3,
                0.0,
                0.0,
                l2 * c3,
                -s1 * l2 * c3,
                0.0,
                -c1 * l2 * s3,
            ),
            _ => Matrix3::zeros(),
        }
    }

    /// `J̇ = Σ_k ∂J/∂q_k q̇_k`.
    pub fn jacobian_dot(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        self.jacobian_partial(q, 0) * qd[0]
            + self.jacobian_partial(q, 1) * qd[1]
            + self.jacobian_partial(q, 2) * qd[2]
    }

    /// `M(q)` (robots.md closed form).
    pub fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.params.lumped();
        let (b, _) = mass_basis(q);
        let mut m = Matrix3::zeros();
        for l in 0..6 {
            m += b[l] * p[l];
        }
        m
    }

    /// `C(q, q̇)` by Christoffel symbols of `M`.
    pub fn coriolis_matrix(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.params.lumped();
        let (_, d) = mass_basis(q);
        let mut dm = [Matrix3::zeros(); 3];
        for (i, dmi) in dm.iter_mut().enumerate() {
            for l in 0..6 {
                *dmi += d[l][i] * p[l];
            }
        }
        christoffel_coriolis(&dm, qd)
    }

    /// Gravity torque `(0, N2, N3)`.
    pub fn gravity_torque(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let p = self.params.lumped();
        let g = self.params.gravity;
        Vector3::new(0.0, g * p[6] * q[1].cos(), g * p[7] * q[2].sin())
    }

    /// Friction `F_v v + F_c sgn(q̇)`.
    pub fn friction_torque(&self, qd: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            self.friction[i].viscous * v[i] + self.friction[i].coulomb * coulomb_sign(qd[i])
        })
    }

    /// True parameters in regressor layout: lumped `p1..p8`, viscous ×3, Coulomb ×3.
    pub fn parameters(&self) -> SVector<f64, PHANTOM_PARAMS> {
        let mut th = SVector::<f64, PHANTOM_PARAMS>::zeros();
        th.fixed_rows_mut::<8>(0).copy_from(&self.params.lumped());
        for i in 0..3 {
            th[8 + i] = self.friction[i].viscous;
            th[11 + i] = self.friction[i].coulomb;
        }
        th
    }

    /// Eq. (14) without the operator terms: `Y θ = M a + C(q, q̇) v + G + F_f`.
    pub fn regressor(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        v: &Vector3<f64>,
        a: &Vector3<f64>,
    ) -> SMatrix<f64, 3, PHANTOM_PARAMS> {
        let (b, d) = mass_basis(q);
        let mut y = SMatrix::<f64, 3, PHANTOM_PARAMS>::zeros();
        for l in 0..6 {
            let c = christoffel_coriolis(&d[l], qd);
            y.set_column(l, &(b[l] * a + c * v));
        }
        let g = self.params.gravity;
        y[(1, 6)] = g * q[1].cos();
        y[(2, 7)] = g * q[2].sin();
        for i in 0..3 {
            y[(i, 8 + i)] = v[i];
            y[(i, 11 + i)] = coulomb_sign(qd[i]);
        }
        y
    }

    /// Forward dynamics (3): `q̈ = M⁻¹ (τ + Jᵀ f_h − C q̇ − G − F_f)`, `f_h` the operator's force
    /// on the handle.
    pub fn forward_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
        f_h: &Vector3<f64>,
    ) -> Result<Vector3<f64>, ModelError> {
        let rhs = tau + self.jacobian(q).transpose() * f_h
            - self.coriolis_matrix(q, qd) * qd
            - self.gravity_torque(q)
            - self.friction_torque(qd, qd);
        let chol = Cholesky::new(self.mass_matrix(q)).ok_or(ModelError::Singular {
            what: "Phantom mass matrix",
        })?;
        Ok(chol.solve(&rhs))
    }
}
