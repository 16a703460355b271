//! Generic serial chain with `N` one-DOF joints: forward kinematics, Jacobians and their
//! derivatives, Newton–Euler inverse dynamics on a moving base, CRBA mass matrix, a Coriolis
//! matrix with `Ṁ − 2C` skew-symmetric, gravity and forward dynamics.
//!
//! Conventions (used by every function here):
//! * Each joint moves about (revolute) or along (prismatic) the local +z axis of its joint frame;
//!   the joint frame sits at a fixed `origin` transform in the parent link's frame (URDF style).
//!   Link `i`'s frame is the joint-`i` frame after the joint motion.
//! * Every vector is expressed in the chain's base frame; `ChainFrames::origin[i]` is `o_i`,
//!   the origin of link frame `i` (a point on joint axis `i`).
//! * Geometric Jacobians are 6×N with the linear part on top: `[v; ω] = J q̇`.
//! * Inertial parameters of link `i`: mass, CoM and inertia about the CoM, in link frame `i`.
//! * All hot-path functions work on fixed-size nalgebra types and never allocate.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector, Vector3};

use crate::error::ModelError;
use crate::frame::Frame;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Kind of a one-DOF joint (both act along the local z axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about local z, rad.
    Revolute,
    /// Translation along local z, m.
    Prismatic,
}

/// Position, velocity and effort limits of one joint (±∞ position for continuous joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad or m.
    pub lower: f64,
    /// Upper position limit, rad or m.
    pub upper: f64,
    /// Velocity limit (symmetric), rad/s or m/s.
    pub velocity: f64,
    /// Effort limit (symmetric), N·m or N.
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const UNLIMITED: JointLimits = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };
}

/// One joint of a serial chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Fixed transform from the parent link frame to this joint's frame (before its motion).
    pub origin: Frame,
    /// Limits from the robot description.
    pub limits: JointLimits,
}

impl Joint {
    /// A revolute joint with the given origin and limits.
    pub fn revolute(origin: Frame, limits: JointLimits) -> Self {
        Self {
            kind: JointKind::Revolute,
            origin,
            limits,
        }
    }

    /// A prismatic joint with the given origin and no limits.
    pub fn prismatic(origin: Frame) -> Self {
        Self {
            kind: JointKind::Prismatic,
            origin,
            limits: JointLimits::UNLIMITED,
        }
    }
}

/// Viscous and Coulomb friction of one joint: `τ_f = viscous · v + coulomb · sgn(q̇)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Friction {
    /// Viscous coefficient, N·m·s/rad (or N·s/m).
    pub viscous: f64,
    /// Coulomb level, N·m (or N).
    pub coulomb: f64,
}

/// Sign used by every Coulomb friction term: `0` at exactly zero velocity, else `±1`.
pub fn coulomb_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Rigid-body inertial parameters of a link, in the link's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia about the CoM, link-frame axes, kg·m².
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertial {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertial {
    /// A massless link.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// From URDF-style numbers: mass, CoM and `[ixx, iyy, izz, ixy, ixz, iyz]` about the CoM.
    pub fn new(mass: f64, com: [f64; 3], inertia: [f64; 6]) -> Self {
        let [ixx, iyy, izz, ixy, ixz, iyz] = inertia;
        Self {
            mass,
            com: Vector3::new(com[0], com[1], com[2]),
            inertia_com: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
        }
    }

    /// First moment `h = m·c`, kg·m.
    pub fn first_moment(&self) -> Vector3<f64> {
        self.com * self.mass
    }

    /// Inertia about the link-frame origin (parallel-axis theorem), kg·m².
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.inertia_com + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.mass
    }

    /// The 10 standard parameters that the regressors use:
    /// `[m, m·cx, m·cy, m·cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`, inertia about the link-frame origin.
    pub fn parameters(&self) -> SVector<f64, 10> {
        let h = self.first_moment();
        let i = self.inertia_origin();
        SVector::<f64, 10>::from_column_slice(&[
            self.mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)],
        ])
    }

    /// The same body described in a parent frame, where `f` maps this frame to the parent.
    pub fn transformed(&self, f: &Frame) -> Inertial {
        Inertial {
            mass: self.mass,
            com: f.apply(&self.com),
            inertia_com: f.rot * self.inertia_com * f.rot.transpose(),
        }
    }

    /// The composite of two bodies given in the same frame.
    pub fn combined(&self, other: &Inertial) -> Inertial {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertial::zero();
        }
        let c = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Inertial| {
            let d = b.com - c;
            b.inertia_com + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Inertial {
            mass: m,
            com: c,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// Motion of the chain's base frame, expressed in the base frame itself.
///
/// Linear quantities refer to the base-frame origin. `BaseMotion::default()` is a fixed base.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseMotion {
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Linear velocity of the origin, m/s.
    pub vel: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub alpha: Vector3<f64>,
    /// Linear acceleration of the origin, m/s².
    pub acc: Vector3<f64>,
}

/// Result of [`Chain::frames`]: pose of every link frame and of the tool, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainFrames<const N: usize> {
    /// Rotation of link frame `i`.
    pub rot: [Matrix3<f64>; N],
    /// Origin `o_i` of link frame `i`, m.
    pub origin: [Vector3<f64>; N],
    /// Joint axis `z_i` (unit), shared by the joint frame and link frame `i`.
    pub axis: [Vector3<f64>; N],
    /// Rotation of the tool frame.
    pub tool_rot: Matrix3<f64>,
    /// Tool point, m.
    pub tool_pos: Vector3<f64>,
}

/// A serial chain of `N` joints with link inertials, a tool frame and gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain<const N: usize> {
    /// Joints from base to tip.
    pub joints: [Joint; N],
    /// Inertial of link `i` (moved by joint `i`), in link frame `i`.
    pub links: [Inertial; N],
    /// Friction of joint `i`.
    pub friction: [Friction; N],
    /// Tool frame relative to the last link frame.
    pub tool: Frame,
    /// Gravity acceleration in the base frame, m/s² (e.g. `(0, 0, −9.81)`).
    pub gravity: Vector3<f64>,
}

/// Wrench of each link in the modified Newton–Euler pass, base frame, at `o_i`.
struct LinkWrenches<const N: usize> {
    force: [Vector3<f64>; N],
    moment: [Vector3<f64>; N],
}

impl<const N: usize> Chain<N> {
    /// Number of joints.
    pub const DOF: usize = N;

    /// Poses of all link frames and the tool at `q`. Eq. (8) starts from these.
    pub fn frames(&self, q: &SVector<f64, N>) -> ChainFrames<N> {
        let mut rot = [Matrix3::identity(); N];
        let mut origin = [Vector3::zeros(); N];
        let mut axis = [Vector3::z(); N];
        let mut r_prev = Matrix3::identity();
        let mut o_prev = Vector3::zeros();
        for i in 0..N {
            let j = &self.joints[i];
            let r_joint = r_prev * j.origin.rot;
            let o_joint = r_prev * j.origin.trans + o_prev;
            let z = r_joint.column(2).into_owned();
            match j.kind {
                JointKind::Revolute => {
                    rot[i] = r_joint * crate::frame::rot_z(q[i]);
                    origin[i] = o_joint;
                }
                JointKind::Prismatic => {
                    rot[i] = r_joint;
                    origin[i] = o_joint + z * q[i];
                }
            }
            axis[i] = z;
            r_prev = rot[i];
            o_prev = origin[i];
        }
        ChainFrames {
            rot,
            origin,
            axis,
            tool_rot: r_prev * self.tool.rot,
            tool_pos: r_prev * self.tool.trans + o_prev,
        }
    }

    /// Tool point position at `q`, m.
    pub fn tool_position(&self, q: &SVector<f64, N>) -> Vector3<f64> {
        self.frames(q).tool_pos
    }

    /// 6×N geometric Jacobian of the tool point, `[ṗ_tool; ω_N] = J q̇`.
    pub fn jacobian(&self, fr: &ChainFrames<N>) -> SMatrix<f64, 6, N> {
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let z = fr.axis[i];
            match self.joints[i].kind {
                JointKind::Revolute => {
                    let lin = z.cross(&(fr.tool_pos - fr.origin[i]));
                    jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
                    jac.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
                }
                JointKind::Prismatic => {
                    jac.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
                }
            }
        }
        jac
    }

    /// 3×N position Jacobian of the tool point, `ṗ_tool = J_p q̇`.
    pub fn position_jacobian(&self, fr: &ChainFrames<N>) -> SMatrix<f64, 3, N> {
        self.jacobian(fr).fixed_rows::<3>(0).into_owned()
    }

    /// Time derivative `J̇` of [`Chain::jacobian`] along joint velocity `qd` (fixed base).
    ///
    /// `J̇` is linear in `qd`, so `jacobian_dot(fr, e_k)` is `∂J/∂q_k`.
    pub fn jacobian_dot(&self, fr: &ChainFrames<N>, qd: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        let mut od = [Vector3::zeros(); N];
        let mut zd = [Vector3::zeros(); N];
        let mut w_prev = Vector3::zeros();
        let mut od_prev = Vector3::zeros();
        let mut o_prev = Vector3::zeros();
        for i in 0..N {
            let z = fr.axis[i];
            let d = fr.origin[i] - o_prev;
            zd[i] = w_prev.cross(&z);
            od[i] = od_prev + w_prev.cross(&d);
            match self.joints[i].kind {
                JointKind::Revolute => w_prev += z * qd[i],
                JointKind::Prismatic => od[i] += z * qd[i],
            }
            od_prev = od[i];
            o_prev = fr.origin[i];
        }
        let od_tool = od_prev + w_prev.cross(&(fr.tool_pos - o_prev));
        let mut jd = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            match self.joints[i].kind {
                JointKind::Revolute => {
                    let r = fr.tool_pos - fr.origin[i];
                    let lin = zd[i].cross(&r) + fr.axis[i].cross(&(od_tool - od[i]));
                    jd.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
                    jd.fixed_view_mut::<3, 1>(3, i).copy_from(&zd[i]);
                }
                JointKind::Prismatic => {
                    jd.fixed_view_mut::<3, 1>(0, i).copy_from(&zd[i]);
                }
            }
        }
        jd
    }

    /// `∂J/∂q_k` of the 6×N tool Jacobian.
    pub fn jacobian_partial(&self, fr: &ChainFrames<N>, k: usize) -> SMatrix<f64, 6, N> {
        let mut e = SVector::<f64, N>::zeros();
        if k < N {
            e[k] = 1.0;
        }
        self.jacobian_dot(fr, &e)
    }

    /// `J̇ q̇`, the velocity-product part of the tool acceleration `[p̈; ω̇] = J q̈ + J̇ q̇`.
    pub fn jacobian_dot_times_qd(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, 6> {
        self.jacobian_dot(fr, qd) * qd
    }

    /// Forward pass of the modified (Slotine–Li) Newton–Euler algorithm.
    ///
    /// Evaluates, link by link, `W_i = Φ_i A_i + B_i(ω_i) U_i` with `U = J v`, `A = J a + J̇ v`
    /// (J̇ along the actual `qd`), base motion added to both and `−g` added to the base
    /// acceleration when `with_gravity`. `B_i` is chosen so that `Σ J_iᵀ B_i J_i` gives a Coriolis
    /// matrix with `Ṁ − 2C` skew-symmetric (see [`Chain::coriolis_matrix`]).
    /// Returns the per-link quantities in link coordinates via the callback-free struct.
    pub(crate) fn forward_pass(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        base: &BaseMotion,
        with_gravity: bool,
    ) -> LinkKinematics<N> {
        let mut out = LinkKinematics {
            acc_lin: [Vector3::zeros(); N],
            acc_ang: [Vector3::zeros(); N],
            vel_ang_ref: [Vector3::zeros(); N],
            vel_ang: [Vector3::zeros(); N],
        };
        let mut w_prev = base.omega;
        let mut uw_prev = base.omega;
        let mut aw_prev = base.alpha;
        let mut ap_prev = if with_gravity {
            base.acc - self.gravity
        } else {
            base.acc
        };
        let mut o_prev = Vector3::zeros();
        for i in 0..N {
            let z = fr.axis[i];
            let d = fr.origin[i] - o_prev;
            let mut ap = ap_prev + aw_prev.cross(&d) + uw_prev.cross(&w_prev.cross(&d));
            let (w, uw, aw);
            match self.joints[i].kind {
                JointKind::Revolute => {
                    w = w_prev + z * qd[i];
                    uw = uw_prev + z * v[i];
                    aw = aw_prev + z * a[i] + w_prev.cross(&z) * v[i];
                }
                JointKind::Prismatic => {
                    w = w_prev;
                    uw = uw_prev;
                    aw = aw_prev;
                    ap += z * a[i] + w_prev.cross(&z) * v[i] + uw_prev.cross(&z) * qd[i];
                }
            }
            let rt = fr.rot[i].transpose();
            out.acc_lin[i] = rt * ap;
            out.acc_ang[i] = rt * aw;
            out.vel_ang_ref[i] = rt * uw;
            out.vel_ang[i] = rt * w;
            w_prev = w;
            uw_prev = uw;
            aw_prev = aw;
            ap_prev = ap;
            o_prev = fr.origin[i];
        }
        out
    }

    /// Per-link `(m, h, I_O)` in link coordinates.
    fn link_constants(&self) -> [LinkConstants; N] {
        std::array::from_fn(|i| LinkConstants {
            mass: self.links[i].mass,
            first_moment: self.links[i].first_moment(),
            inertia_origin: self.links[i].inertia_origin(),
        })
    }

    fn link_wrenches(
        &self,
        fr: &ChainFrames<N>,
        lk: &LinkKinematics<N>,
        consts: &[LinkConstants; N],
    ) -> LinkWrenches<N> {
        let mut force = [Vector3::zeros(); N];
        let mut moment = [Vector3::zeros(); N];
        for i in 0..N {
            let LinkConstants {
                mass: m,
                first_moment: h,
                inertia_origin: io,
            } = consts[i];
            let (ap, aw, uw, w) = (
                lk.acc_lin[i],
                lk.acc_ang[i],
                lk.vel_ang_ref[i],
                lk.vel_ang[i],
            );
            // f = m A_p − h × A_w + h × (ω × U_w) − ω × (h × U_w)
            let f = ap * m - h.cross(&aw) + h.cross(&w.cross(&uw)) - w.cross(&h.cross(&uw));
            // n = h × A_p + I_O A_w + ω × (I_O U_w)
            let n = h.cross(&ap) + io * aw + w.cross(&(io * uw));
            force[i] = fr.rot[i] * f;
            moment[i] = fr.rot[i] * n;
        }
        LinkWrenches { force, moment }
    }

    /// Backward pass: project link wrenches onto the joint axes. Also returns the total wrench
    /// the chain exerts on its base (force, moment about the base origin), base frame.
    fn backward_pass(
        &self,
        fr: &ChainFrames<N>,
        w: &LinkWrenches<N>,
    ) -> (SVector<f64, N>, Vector3<f64>, Vector3<f64>) {
        let mut tau = SVector::<f64, N>::zeros();
        let mut f_acc = Vector3::zeros();
        let mut n_acc = Vector3::zeros();
        for i in (0..N).rev() {
            if i + 1 < N {
                n_acc += (fr.origin[i + 1] - fr.origin[i]).cross(&f_acc);
            }
            f_acc += w.force[i];
            n_acc += w.moment[i];
            tau[i] = match self.joints[i].kind {
                JointKind::Revolute => fr.axis[i].dot(&n_acc),
                JointKind::Prismatic => fr.axis[i].dot(&f_acc),
            };
        }
        if N > 0 {
            n_acc += fr.origin[0].cross(&f_acc);
        }
        (tau, f_acc, n_acc)
    }

    /// Modified Newton–Euler: `M(q) a + C(q, q̇) v + G(q)` (gravity optional), plus base-motion
    /// terms. With `v = q̇`, `a = q̈` this is ordinary inverse dynamics. No friction.
    pub fn modified_rnea(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        base: &BaseMotion,
        with_gravity: bool,
    ) -> SVector<f64, N> {
        self.modified_rnea_with(fr, qd, v, a, base, with_gravity, &self.link_constants())
    }

    #[allow(clippy::too_many_arguments)]
    fn modified_rnea_with(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        base: &BaseMotion,
        with_gravity: bool,
        consts: &[LinkConstants; N],
    ) -> SVector<f64, N> {
        let lk = self.forward_pass(fr, qd, v, a, base, with_gravity);
        let w = self.link_wrenches(fr, &lk, consts);
        self.backward_pass(fr, &w).0
    }

    /// Inverse dynamics on a moving base (recursive Newton–Euler, no friction):
    /// joint torques for `q, q̇, q̈` and the given base motion, with gravity.
    pub fn rnea(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        base: &BaseMotion,
    ) -> SVector<f64, N> {
        let fr = self.frames(q);
        self.modified_rnea(&fr, qd, qd, qdd, base, true)
    }

    /// Like [`Chain::rnea`], also returning the wrench the chain exerts on its base
    /// (force N, moment N·m about the base origin; base frame) — what a mounting F/T sees.
    pub fn rnea_with_base_wrench(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        base: &BaseMotion,
    ) -> (SVector<f64, N>, Vector3<f64>, Vector3<f64>) {
        let fr = self.frames(q);
        let lk = self.forward_pass(&fr, qd, qd, qdd, base, true);
        let w = self.link_wrenches(&fr, &lk, &self.link_constants());
        self.backward_pass(&fr, &w)
    }

    /// Joint-space inertia matrix `M(q)` by the composite-rigid-body algorithm (fixed base).
    pub fn mass_matrix(&self, fr: &ChainFrames<N>) -> SMatrix<f64, N, N> {
        // Spatial inertia of each subtree about the base origin, base axes, ordering (v, ω):
        // Φ = [[m I, −[h]], [[h], I_0]].
        let mut m_c = 0.0;
        let mut h_c = Vector3::zeros();
        let mut i_c = Matrix3::zeros();
        let mut mm = SMatrix::<f64, N, N>::zeros();
        // Motion subspaces about the base origin.
        let mut s_lin = [Vector3::zeros(); N];
        let mut s_ang = [Vector3::zeros(); N];
        for j in 0..N {
            let z = fr.axis[j];
            match self.joints[j].kind {
                JointKind::Revolute => {
                    s_lin[j] = fr.origin[j].cross(&z);
                    s_ang[j] = z;
                }
                JointKind::Prismatic => {
                    s_lin[j] = z;
                }
            }
        }
        for j in (0..N).rev() {
            let link = &self.links[j];
            let c0 = fr.rot[j] * link.com + fr.origin[j];
            let m = link.mass;
            m_c += m;
            h_c += c0 * m;
            i_c += fr.rot[j] * link.inertia_com * fr.rot[j].transpose()
                + (Matrix3::identity() * c0.dot(&c0) - c0 * c0.transpose()) * m;
            // F = Φ_c S_j
            let f_lin = s_lin[j] * m_c - h_c.cross(&s_ang[j]);
            let f_ang = h_c.cross(&s_lin[j]) + i_c * s_ang[j];
            for i in 0..=j {
                let v = s_lin[i].dot(&f_lin) + s_ang[i].dot(&f_ang);
                mm[(i, j)] = v;
                mm[(j, i)] = v;
            }
        }
        mm
    }

    /// Coriolis/centrifugal matrix `C(q, q̇)` of the factorization used by the regressor:
    /// `C = Σ_i J_iᵀ (Φ_i J̇_i + B_i J_i)`, `B_i = [[0, [h][ω] − [ω][h]], [0, [ω] I_O]]`, so that
    /// `C q̇` is the true velocity-product torque and `Ṁ − 2C` is skew-symmetric (eq. (5)).
    pub fn coriolis_matrix(&self, fr: &ChainFrames<N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let mut c = SMatrix::<f64, N, N>::zeros();
        let zero = SVector::<f64, N>::zeros();
        let base = BaseMotion::default();
        let consts = self.link_constants();
        for k in 0..N {
            let mut e = SVector::<f64, N>::zeros();
            e[k] = 1.0;
            let col = self.modified_rnea_with(fr, qd, &e, &zero, &base, false, &consts);
            c.set_column(k, &col);
        }
        c
    }

    /// Gravity torque `G(q)` (fixed base).
    pub fn gravity_torque(&self, fr: &ChainFrames<N>) -> SVector<f64, N> {
        let zero = SVector::<f64, N>::zeros();
        self.modified_rnea(fr, &zero, &zero, &zero, &BaseMotion::default(), true)
    }

    /// Friction torque `F_v v + F_c sgn(q̇)` (see [`coulomb_sign`]).
    pub fn friction_torque(&self, qd: &SVector<f64, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| {
            self.friction[i].viscous * v[i] + self.friction[i].coulomb * coulomb_sign(qd[i])
        })
    }

    /// Forward dynamics on a fixed base: `q̈ = M⁻¹ (τ − C q̇ − G − F_f(q̇))` by Cholesky.
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, ModelError> {
        self.forward_dynamics_moving_base(q, qd, tau, &BaseMotion::default())
    }

    /// Forward dynamics with a prescribed base motion.
    pub fn forward_dynamics_moving_base(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        base: &BaseMotion,
    ) -> Result<SVector<f64, N>, ModelError> {
        let fr = self.frames(q);
        let zero = SVector::<f64, N>::zeros();
        let bias =
            self.modified_rnea(&fr, qd, qd, &zero, base, true) + self.friction_torque(qd, qd);
        let m = self.mass_matrix(&fr);
        let chol = Cholesky::new(m).ok_or(ModelError::Singular {
            what: "chain mass matrix",
        })?;
        Ok(chol.solve(&(tau - bias)))
    }
}

/// Inertial constants of one link in the form the Newton–Euler pass uses.
#[derive(Clone, Copy)]
struct LinkConstants {
    mass: f64,
    first_moment: Vector3<f64>,
    inertia_origin: Matrix3<f64>,
}

/// Per-link velocities/accelerations of the modified Newton–Euler forward pass, link frame.
pub(crate) struct LinkKinematics<const N: usize> {
    /// `A_p`: reference acceleration of `o_i` (with `−g` if requested).
    pub acc_lin: [Vector3<f64>; N],
    /// `A_w`: reference angular acceleration.
    pub acc_ang: [Vector3<f64>; N],
    /// `U_w`: reference angular velocity.
    pub vel_ang_ref: [Vector3<f64>; N],
    /// `ω`: actual angular velocity.
    pub vel_ang: [Vector3<f64>; N],
}
