//! Seed 003 (Ren et al. 2017): two planar 3R arms rigidly holding one object, whose tip may
//! touch a flat or cylindrical surface. Geometry of the closed chain (grasp matrix `J_o`, the
//! tip map `𝓡`, eqs. (3), (4)), the surfaces (eqs. (5)–(7), (74), (76)), the paper's set-up
//! (Sec. 5) and the index layout of the plant's ground truth ([`layout`]).
//!
//! # Frames and the paper's set-up (decisions where the text is silent)
//! * Object pose `x_o = (x, y, θ)`: its COM and the angle of its frame. The tip pose is
//!   `x_t = (p_o + R(θ) r_t, θ)`, each flange `x_ei = (p_o + R(θ) r_ei, θ + δ_i)` (rigid grasp,
//!   Assumption 1). At θ = 0 the object frame is the world frame.
//! * The paper gives `r_oei = l_oi (cos a, sin a)` etc. with `a = b = π/6`, `c = 0` and
//!   `l_o1 = l_o2 = l_o3 = 0.81√3 − 0.505 m`. Read literally the two grasp vectors coincide, so
//!   the angles are read as measured from the tip axis backwards (the three vectors 120° apart):
//!   in a frame whose +x is the tip axis, `r_oe1 = l(−sin a, −cos a)`, `r_oe2 = l(−sin b, cos b)`,
//!   `r_ot = l(cos c, sin c)`. This is also the only reading under which law (19) can converge to
//!   the COM (its damped fixed point is the centroid of the three points, which is the COM iff
//!   `r_oe1 + r_oe2 + r_ot = 0`). The tip axis points along world +y (the surfaces (74), (76) lie
//!   above the initial tip `[0, 0.81√3 − 0.505]`), so these vectors are rotated by +90°.
//! * Arm 1 holds `e1`, arm 2 holds `e2`; each base is placed so that the chain closes at the
//!   paper's `q_D(0) = [π/3, π/2, 0, −π/3, −π/2, 0]` with the tip at `[0, 0.81√3 − 0.505]`.
//!   That leaves each base's angle free (the arm swings about its grasp); the paper's figure of
//!   the set-up is not in the seed's text. With the grasps 1.55 m from the tip, the rotation
//!   `θ_td = −t/60` (−t/50) of (72)–(75) moves them by up to 0.5 m in 20 s, and a mirror-
//!   symmetric placement (base angles 0 and π) drives arm 2 through its elbow singularity
//!   within 4–8 s. [`BASE_ANGLES`] (−135°, −5°) were chosen by a scan over 5° steps as the
//!   ones that keep both elbows farthest from singular over all three 20-s trajectories
//!   (|cos q₂| ≤ 0.77, q₂ ≥ 40° from 0 or π). Run longer, the monotone θ_td takes arm 2 below
//!   σ_min(J) = 0.05 at 21.4 s (curved), 23.9 s (flat) and 31.6 s (free), and out of its elbow
//!   branch's reach soon after; `tandem check` refuses such a run (seed 003's scheme,
//!   `SINGULAR_PATH_SIGMA`). The model has no collisions between the arms and the object (a
//!   planar abstraction).
//! * Masses and inertias: the paper's Appendix D table is missing from the seed's text. Chosen
//!   (not from a public source; plausible for a light table-top arm of these lengths built from
//!   aluminium tube with joint drives, and for a welding torch of ≈2 kg): links 2.0 / 1.4 /
//!   1.0 kg, COMs at mid-link, slender-rod inertias `m l²/12`; object 2.0 kg, 0.3 kg·m².
//!   The plane is horizontal (top view), so there is no gravity in it (`g_D = g_o = 0`).

use crate::planar::Planar3;
use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};

/// Index layout of the dual-arm plant's ground truth (`PlantTruth.values`).
pub mod layout {
    /// Joint positions q_D (6).
    pub const Q: usize = 0;
    /// Joint velocities (6).
    pub const QD: usize = 6;
    /// Tip pose x_t (x, y, θ).
    pub const TIP: usize = 12;
    /// Object COM pose x_o (x, y, θ).
    pub const COM: usize = 15;
    /// Flange wrenches on the object F_e1, F_e2 (fx, fy, mz each), world frame.
    pub const FE: usize = 18;
    /// Contact force on the tip F_t (fx, fy), world frame.
    pub const FT: usize = 24;
    /// True internal force λ_I = 𝓕 F_e.
    pub const LAMBDA_I: usize = 26;
    /// True contact force magnitude λ_t.
    pub const LAMBDA_T: usize = 27;
    /// Closure residual |Φ| of the rigid grasp (m + rad).
    pub const RESIDUAL: usize = 28;
    /// 1 while the tip touches the surface.
    pub const IN_CONTACT: usize = 29;
    /// Penetration depth of the tip, m.
    pub const PENETRATION: usize = 30;
    /// 1 once the grasp is torn (object dropped).
    pub const TORN: usize = 31;
    /// Values used.
    pub const COUNT: usize = 32;
    /// Names in index order (recorder and report).
    pub const NAMES: [&str; COUNT] = [
        "q1",
        "q2",
        "q3",
        "q4",
        "q5",
        "q6",
        "qd1",
        "qd2",
        "qd3",
        "qd4",
        "qd5",
        "qd6",
        "tip_x",
        "tip_y",
        "tip_th",
        "com_x",
        "com_y",
        "com_th",
        "fe1_x",
        "fe1_y",
        "fe1_m",
        "fe2_x",
        "fe2_y",
        "fe2_m",
        "ft_x",
        "ft_y",
        "lambda_i",
        "lambda_t",
        "residual",
        "in_contact",
        "penetration",
        "torn",
    ];
}

/// `l_o = 0.81√3 − 0.505` m (Sec. 5).
pub fn paper_lo() -> f64 {
    0.81 * 3f64.sqrt() - 0.505
}

/// The paper's initial joint configuration q_D(0).
pub const PAPER_Q0: [f64; 6] = [
    std::f64::consts::FRAC_PI_3,
    std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_3,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// Base angles of the two arms, rad (module doc).
pub const BASE_ANGLES: [f64; 2] = [
    -135.0 * std::f64::consts::PI / 180.0,
    -5.0 * std::f64::consts::PI / 180.0,
];

/// The contact surface of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// Free space (72).
    Free,
    /// `n·p = d` with unit `n` pointing into the surface's material (74): contact while
    /// `n·p − d ≥ 0`.
    Flat { n: [f64; 2], d: f64 },
    /// A cylinder of radius `r` about `center` (76): the tip below it touches while
    /// `|p − center| ≤ r` and is pushed radially outwards.
    Cylinder { center: [f64; 2], r: f64 },
}

impl Surface {
    /// The paper's flat surface `x/2 + y − 0.81√3 + 0.505 − 0.03 = 0` (Sec. 5.2).
    pub fn paper_flat() -> Self {
        let s = 1.25f64.sqrt();
        Surface::Flat {
            n: [0.5 / s, 1.0 / s],
            d: (paper_lo() + 0.03) / s,
        }
    }

    /// The paper's cylinder `x² + (y − 0.81√3 + 0.075)² = 0.4²` (Sec. 5.3).
    pub fn paper_cylinder() -> Self {
        Surface::Cylinder {
            center: [0.0, 0.81 * 3f64.sqrt() - 0.075],
            r: 0.4,
        }
    }

    /// Penetration depth Δd ≥ 0 of a tip at `p` (0 when not touching) and the constraint
    /// Jacobian `J_t` (7): the unit direction of the surface's force on the tip.
    pub fn contact(&self, p: &Vector2<f64>) -> (f64, Vector2<f64>) {
        match *self {
            Surface::Free => (0.0, Vector2::zeros()),
            Surface::Flat { n, d } => {
                let n = Vector2::new(n[0], n[1]);
                ((n.dot(p) - d).max(0.0), -n)
            }
            Surface::Cylinder { center, r } => {
                let v = p - Vector2::new(center[0], center[1]);
                let dist = v.norm();
                let dir = if dist > 1e-12 {
                    v / dist
                } else {
                    Vector2::new(0.0, -1.0)
                };
                ((r - dist).max(0.0), dir)
            }
        }
    }

    /// Penalty contact force on the tip, (74) / (76): `F_t = K_t Δd J_tᵀ`.
    pub fn penalty_force(&self, p: &Vector2<f64>, k_t: f64) -> Vector2<f64> {
        let (depth, jt) = self.contact(p);
        jt * (k_t * depth)
    }
}

/// 2-D rotation of `v` by `th`.
pub fn rot(th: f64, v: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = th.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// `J_oi = [I₂, S(R r_i); 0, 1]` with `S(r) = (−r_y, r_x)` (eq. (3), planar): `ẋ_ei = J_oi ẋ_o`.
pub fn grasp_block(r_world: &Vector2<f64>) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -r_world.y, 0.0, 1.0, r_world.x, 0.0, 0.0, 1.0)
}

/// The dual-arm closed chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualArm {
    pub arms: [Planar3; 2],
    /// Object-frame vectors from the COM to grasp 1, grasp 2 and the tip (`r_o` of (18)).
    pub r: [Vector2<f64>; 3],
    /// Flange angle minus object angle, per grasp.
    pub delta: [f64; 2],
    /// Object mass, kg, and inertia about its COM, kg·m² (`M_o = diag(m, m, I)`, `C_o = 0`).
    pub object_mass: f64,
    pub object_inertia: f64,
}

impl DualArm {
    /// The paper's set-up (module doc): arms closed at [`PAPER_Q0`], tip at `[0, l_o]`.
    pub fn paper() -> Self {
        let (m, l) = ([2.0, 1.4, 1.0], [0.4, 0.285, 0.22]);
        let arm = |base: [f64; 3]| Planar3 {
            base,
            l,
            c: [l[0] / 2.0, l[1] / 2.0, l[2] / 2.0],
            m,
            inertia: [
                m[0] * l[0] * l[0] / 12.0,
                m[1] * l[1] * l[1] / 12.0,
                m[2] * l[2] * l[2] / 12.0,
            ],
        };
        let lo = paper_lo();
        let (a, b, c) = (
            std::f64::consts::FRAC_PI_6,
            std::f64::consts::FRAC_PI_6,
            0.0f64,
        );
        let quarter = std::f64::consts::FRAC_PI_2;
        let r = [
            rot(quarter, &(Vector2::new(-a.sin(), -a.cos()) * lo)),
            rot(quarter, &(Vector2::new(-b.sin(), b.cos()) * lo)),
            rot(quarter, &(Vector2::new(c.cos(), c.sin()) * lo)),
        ];
        Self::closed_at(
            [
                arm([0.0, 0.0, BASE_ANGLES[0]]),
                arm([0.0, 0.0, BASE_ANGLES[1]]),
            ],
            r,
            &PAPER_Q0,
            &Vector3::new(0.0, lo, 0.0),
            2.0,
            0.3,
        )
    }

    /// Places the bases so that the chain closes at `q0` with the tip pose `tip0`.
    pub fn closed_at(
        mut arms: [Planar3; 2],
        r: [Vector2<f64>; 3],
        q0: &[f64; 6],
        tip0: &Vector3<f64>,
        object_mass: f64,
        object_inertia: f64,
    ) -> Self {
        let th = tip0[2];
        let p_o = Vector2::new(tip0[0], tip0[1]) - rot(th, &r[2]);
        let mut delta = [0.0; 2];
        for (i, arm) in arms.iter_mut().enumerate() {
            arm.base[0] = 0.0;
            arm.base[1] = 0.0;
            let q = Vector3::new(q0[3 * i], q0[3 * i + 1], q0[3 * i + 2]);
            let x = arm.fk(&q);
            let g = p_o + rot(th, &r[i]);
            arm.base[0] = g.x - x[0];
            arm.base[1] = g.y - x[1];
            delta[i] = x[2] - th;
        }
        Self {
            arms,
            r,
            delta,
            object_mass,
            object_inertia,
        }
    }

    /// Joint vector of arm `i` from q_D.
    pub fn q_arm(q: &[f64], i: usize) -> Vector3<f64> {
        Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2])
    }

    /// Flange poses x_e = [x_e1; x_e2] from q_D.
    pub fn flange_poses(&self, q: &[f64]) -> [Vector3<f64>; 2] {
        [
            self.arms[0].fk(&Self::q_arm(q, 0)),
            self.arms[1].fk(&Self::q_arm(q, 1)),
        ]
    }

    /// Object pose held by flange 1 (pose `x_e1`).
    pub fn object_from_flange1(&self, x_e1: &Vector3<f64>) -> Vector3<f64> {
        let th = x_e1[2] - self.delta[0];
        let p = Vector2::new(x_e1[0], x_e1[1]) - rot(th, &self.r[0]);
        Vector3::new(p.x, p.y, th)
    }

    /// Flange `i`'s pose when the object is at `x_o`.
    pub fn grasp_pose(&self, x_o: &Vector3<f64>, i: usize) -> Vector3<f64> {
        let p = Vector2::new(x_o[0], x_o[1]) + rot(x_o[2], &self.r[i]);
        Vector3::new(p.x, p.y, x_o[2] + self.delta[i])
    }

    /// Tip pose x_t of an object at `x_o`.
    pub fn tip_pose(&self, x_o: &Vector3<f64>) -> Vector3<f64> {
        let p = Vector2::new(x_o[0], x_o[1]) + rot(x_o[2], &self.r[2]);
        Vector3::new(p.x, p.y, x_o[2])
    }

    /// Object pose from the tip pose.
    pub fn object_from_tip(&self, x_t: &Vector3<f64>) -> Vector3<f64> {
        let p = Vector2::new(x_t[0], x_t[1]) - rot(x_t[2], &self.r[2]);
        Vector3::new(p.x, p.y, x_t[2])
    }

    /// Grasp matrix `J_o` (6×3) at object angle `th` with object-frame vectors `r`.
    pub fn grasp_matrix(th: f64, r: &[Vector2<f64>; 3]) -> SMatrix<f64, 6, 3> {
        let mut j = SMatrix::<f64, 6, 3>::zeros();
        for (i, ri) in r.iter().take(2).enumerate() {
            j.fixed_view_mut::<3, 3>(3 * i, 0)
                .copy_from(&grasp_block(&rot(th, ri)));
        }
        j
    }

    /// `𝓡` of eq. (4): `ẋ_o = 𝓡 ẋ_t` (planar: the tip block inverted).
    pub fn tip_map(th: f64, r_t: &Vector2<f64>) -> Matrix3<f64> {
        let w = rot(th, r_t);
        grasp_block(&(-w))
    }

    /// `J̇_o ẋ_o` (6): `−θ̇² R r_i` for each grasp, 0 in the angle rows.
    pub fn grasp_dot_xo(&self, x_o: &Vector3<f64>, xd_o: &Vector3<f64>) -> SMatrix<f64, 6, 1> {
        let mut a = SMatrix::<f64, 6, 1>::zeros();
        let w2 = xd_o[2] * xd_o[2];
        for i in 0..2 {
            let v = rot(x_o[2], &self.r[i]) * (-w2);
            a[3 * i] = v.x;
            a[3 * i + 1] = v.y;
        }
        a
    }

    /// Unit internal-force direction `𝓕ᵀ` (13): opposite forces along the line between the
    /// grasps, positive when squeezing (each flange pushes towards the other). `J_oᵀ 𝓕ᵀ = 0`
    /// and `𝓕 𝓕ᵀ = 1` hold for any pair of distinct grasp points.
    pub fn internal_direction(p1: &Vector2<f64>, p2: &Vector2<f64>) -> SMatrix<f64, 6, 1> {
        let d = p2 - p1;
        let u = d / d.norm().max(1e-12) / 2f64.sqrt();
        SMatrix::<f64, 6, 1>::from_column_slice(&[u.x, u.y, 0.0, -u.x, -u.y, 0.0])
    }

    /// Closure residual Φ(q) (6): flange poses minus the grasp poses of the object held by
    /// flange 1 (zero on the rigid grasp; only the arm-2 rows can differ from 0).
    pub fn residual(&self, q: &[f64]) -> Vector3<f64> {
        let [x1, x2] = self.flange_poses(q);
        let x_o = self.object_from_flange1(&x1);
        x2 - self.grasp_pose(&x_o, 1)
    }
}
