//! The virtual environment of seed 001 (Sharifi et al., multi-operator tele-rehabilitation): a
//! ball grasped by three mirror manipulators and moved through mid-points, with a virtual-fixture
//! (VF) manipulator that resists (first `assist_after_s`) and then assists.
//!
//! - **Mirror manipulators**, eq. (1): each is the model crate's Phantom Premium 1.5A
//!   ([`Phantom`]). The paper's devices are 6-DOF Phantom Premiums with 3 actuated joints (the
//!   gimbal's 3 wrist joints are passive and unsensed for force); only the 3 actuated joints
//!   carry dynamics here and the wrist is ignored, so each mirror is the 3-DOF positional
//!   Phantom, its handle the grasp point. Mirror `i`'s base sits on a circle around the ball's
//!   home at angle `ψ_i`, its frame turned so the handle's +z (towards the user) faces the ball
//!   and its +y is world up; at `q = 0` its handle is at its grasp point on the ball at home.
//! - **Ball**, eq. (4): `m_o ẍ_o + g_o + d_o = f_ho + f_co`, a point mass. Every contact is a
//!   point contact whose force passes through the centre (the mirrors grasp on the equator, the
//!   VF at the centre), so the grasp matrices `J_oi` are the identity (eq. (5)) and the ball's
//!   rotation is neither driven nor observed: the object state is its position (n = 3).
//!   `d_o` is a viscous drag (the ball rolling on its support surface).
//! - **Grasp**: assumption (A1) (rigid contact) is simulated as a stiff spring–damper between
//!   each mirror's handle and its grasp point (a virtual coupling, Colgate et al. 1995): the
//!   coupling force is the measured contact force `f_hi` (force of mirror `i` on the ball).
//! - **Environment contact**, eq. (6): a floor below the ball, `f_co = n λ_c`, `n = +z`,
//!   `λ_c` from a penalty spring on the penetration.
//! - **VF manipulator**, eqs. (10)–(11): a Cartesian point mass whose control (11) makes its
//!   dynamics `ẍ_vf = a_vf = Ẍ_d − k1 Ẋ̃ − k2 X̃`; it holds the ball through a compliant
//!   coupling (the fixture's stiffness). `X_d` is the start of the current path segment while
//!   resistive, its end while assistive (the paper's `X_Origin` / `X_Point2`).
//!
//! Physical values: Phantom from [`PhantomParams`](crate::phantom::PhantomParams) (Cavusoglu et al. 2002). The coupling
//! stiffness 2 kN/m is below the Phantom Premium 1.5's rated 3.5 N/mm maximum closed-loop
//! stiffness (SensAble specification), as a virtual coupling to a real Phantom must be. The
//! ball, VF and floor are virtual objects without a physical source: a 0.25 kg, 4 cm radius
//! ball is a typical therapy ball (Fig. 1); the rest is stated beside each default.

#![allow(clippy::needless_range_loop)] // parallel fixed-size arrays (mirrors, axes) indexed together

use crate::phantom::Phantom;
use nalgebra::{Matrix3, Vector3};

/// The plant's named layouts: its `JointState` and its ground truth (`PlantTruth::values`).
pub mod layout {
    use core::ops::Range;
    /// Mirror manipulators (one per operator).
    pub const MIRRORS: usize = 3;
    /// Actuated joints of one mirror.
    pub const MIRROR_DOF: usize = 3;
    /// Actuated joints of the plant: the command's torque entries `0..9` (mirror `i` at
    /// `3i..3i+3`).
    pub const ACTUATED: usize = MIRRORS * MIRROR_DOF;
    /// Entries of the state (`count`): the 9 mirror joints, then the ball's position (q) and
    /// velocity (qd), world frame, m and m/s. Command entries 9..12 are not actuated (must be 0).
    pub const STATE_COUNT: usize = ACTUATED + 3;
    /// The ball in `q` / `qd`.
    pub const Q_BALL: Range<usize> = 9..12;
    /// Measured contact forces `f_hi` (force of mirror `i` on the ball, world frame, N):
    /// mirrors 0 and 1 in `wrench[0..3]` and `wrench[3..6]`; `JointState` has one 6-wrench, so
    /// mirror 2's force rides in `q[12..15]` (beyond `count`).
    pub const WRENCH_F_H: [Range<usize>; 2] = [0..3, 3..6];
    pub const Q_F_H2: Range<usize> = 12..15;

    /// Ground truth (`PlantTruth::values`).
    pub const T_BALL: Range<usize> = 0..3;
    pub const T_BALL_V: Range<usize> = 3..6;
    pub const T_VF: Range<usize> = 6..9;
    /// The VF's `X_d` this cycle.
    pub const T_VF_TARGET: Range<usize> = 9..12;
    /// True contact forces `f_hi`, mirror `i` at `12 + 3i`.
    pub const T_F_H: Range<usize> = 12..21;
    /// Force of the VF on the ball.
    pub const T_F_VF: Range<usize> = 21..24;
    /// 0 resistive, 1 assistive.
    pub const T_MODE: usize = 24;
    /// Current path segment (from point k to point k+1), as a float.
    pub const T_SEGMENT: usize = 25;
    /// Floor contact force λ_c (6), N.
    pub const T_LAMBDA_C: usize = 26;
    /// Mirror handle positions, world, mirror `i` at `27 + 3i`.
    pub const T_EE: Range<usize> = 27..36;
    /// Entries used.
    pub const T_LEN: usize = 36;
}

/// At most this many points on the path (origin included).
pub const MAX_POINTS: usize = 9;

/// Physical and path parameters of the virtual environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VeParams {
    /// m_o, kg.
    pub ball_mass_kg: f64,
    /// Ball radius, m (the grasp points sit on its equator).
    pub ball_radius_m: f64,
    /// d_o: viscous drag of the ball, N·s/m (rolling on its support; a virtual value).
    pub ball_drag: f64,
    /// Grasp coupling stiffness, N/m, and damping, N·s/m.
    pub grasp_stiffness: f64,
    pub grasp_damping: f64,
    /// Angles ψ_i of the mirrors around the ball, rad.
    pub mirror_angles: [f64; layout::MIRRORS],
    /// Floor height (top surface), m, and its penalty stiffness, N/m.
    pub floor_z_m: f64,
    pub floor_stiffness: f64,
    /// Gravity, m/s² (along −z).
    pub gravity: f64,
    /// VF mass, kg.
    pub vf_mass_kg: f64,
    /// k1, k2 of a_vf (11).
    pub vf_k1: f64,
    pub vf_k2: f64,
    /// The fixture's coupling to the ball: stiffness N/m, damping N·s/m.
    pub vf_stiffness: f64,
    pub vf_damping: f64,
    /// Resistive until this time, assistive after, s.
    pub assist_after_s: f64,
    /// A point is reached within this distance, m; the next segment starts once the ball has
    /// left it by `release_m`.
    pub capture_m: f64,
    pub release_m: f64,
    /// Path: `points[0]` is the origin, `points[1..count]` the mid-points, in order; the path
    /// closes from the last mid-point back to the origin.
    pub points: [[f64; 3]; MAX_POINTS],
    pub point_count: usize,
}

impl Default for VeParams {
    fn default() -> Self {
        let mut points = [[0.0; 3]; MAX_POINTS];
        points[1] = [0.05, 0.0, 0.0];
        points[2] = [0.05, 0.05, 0.0];
        points[3] = [0.0, 0.05, 0.0];
        Self {
            ball_mass_kg: 0.25,
            ball_radius_m: 0.04,
            ball_drag: 2.0,
            grasp_stiffness: 2000.0,
            grasp_damping: 20.0,
            mirror_angles: [
                -std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_6,
                5.0 * std::f64::consts::FRAC_PI_6,
            ],
            floor_z_m: -0.1,
            floor_stiffness: 2000.0,
            gravity: 9.81,
            vf_mass_kg: 0.5,
            // critically damped, ω = 4 rad/s: the fixture's anchor moves in ~1 s after a switch
            vf_k1: 8.0,
            vf_k2: 16.0,
            // 40 N/m: 2 N at a 5 cm segment, well within every operator's force bound
            vf_stiffness: 40.0,
            vf_damping: 4.0,
            assist_after_s: 120.0,
            capture_m: 0.005,
            release_m: 0.01,
            points,
            point_count: 4,
        }
    }
}

/// Half-widths of the workspace the mid-points must lie in, around the origin, m: a box that
/// keeps every mirror's handle within ±20° of its home posture (the Phantom Premium 1.5's
/// workspace is 381 × 267 × 191 mm).
pub const WORKSPACE_HALF_M: [f64; 3] = [0.08, 0.08, 0.05];

impl VeParams {
    /// Whether `p` lies in the workspace around the origin.
    pub fn in_workspace(&self, p: &[f64; 3]) -> bool {
        (0..3).all(|k| (p[k] - self.points[0][k]).abs() <= WORKSPACE_HALF_M[k])
    }
    /// Unit vector from the ball centre to mirror `i`'s grasp point.
    pub fn grasp_normal(&self, i: usize) -> Vector3<f64> {
        let (s, c) = self.mirror_angles[i].sin_cos();
        Vector3::new(c, s, 0.0)
    }
    /// Path point `k` (wrapping).
    pub fn point(&self, k: usize) -> Vector3<f64> {
        let n = self.point_count.max(1);
        Vector3::from(self.points[k % n])
    }
}

/// Mirror `i`'s placement: handle world position = `base + R p(q)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MirrorFrame {
    pub base: Vector3<f64>,
    pub rot: Matrix3<f64>,
}

impl MirrorFrame {
    /// The frame of mirror `i`: handle +z facing the ball, +y world up, handle at its grasp
    /// point when `q = 0` and the ball is at the origin.
    pub fn new(p: &VeParams, i: usize) -> Self {
        let n = p.grasp_normal(i);
        let up = Vector3::z();
        let ez = -n;
        let ex = up.cross(&ez);
        let rot = Matrix3::from_columns(&[ex, up, ez]);
        Self {
            base: p.point(0) + n * p.ball_radius_m,
            rot,
        }
    }
}

/// Kinematics of the three mirrors in the world frame (what the VE's controller uses too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirrors {
    pub phantom: Phantom,
    pub frames: [MirrorFrame; layout::MIRRORS],
}

impl Mirrors {
    pub fn new(p: &VeParams) -> Self {
        let mut phantom = Phantom::default();
        phantom.params.gravity = p.gravity;
        Self {
            phantom,
            frames: core::array::from_fn(|i| MirrorFrame::new(p, i)),
        }
    }
    /// Handle position of mirror `i`, world.
    pub fn position(&self, i: usize, q: &Vector3<f64>) -> Vector3<f64> {
        let f = &self.frames[i];
        f.base + f.rot * self.phantom.position(q)
    }
    /// World Jacobian of mirror `i`.
    pub fn jacobian(&self, i: usize, q: &Vector3<f64>) -> Matrix3<f64> {
        self.frames[i].rot * self.phantom.jacobian(q)
    }
    /// World J̇ of mirror `i`.
    pub fn jacobian_dot(&self, i: usize, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        self.frames[i].rot * self.phantom.jacobian_dot(q, qd)
    }

    /// The safe hold of mirror `i`, the VE frozen: `τ_i = g_i(q_i) + J_iᵀ (m_o g / r) e_z − D q̇_i`,
    /// its own gravity compensation, an equal share of the ball's weight through (35)
    /// (`τ = Jᵀ u`; r = 3 mirrors) and joint damping D. Applied by the plant while its commands
    /// are stale or `SAFE_STATE`, so the grasped ball stays where it is (it does not drop and
    /// drag the mirrors down), and the VE controller's bumpless start begins from it. Not
    /// limited: the caller clamps to the joint limit.
    pub fn hold_torque(
        &self,
        p: &VeParams,
        i: usize,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        damping: f64,
    ) -> Vector3<f64> {
        let share = Vector3::new(
            0.0,
            0.0,
            p.ball_mass_kg * p.gravity / layout::MIRRORS as f64,
        );
        self.phantom.gravity_torque(q) + self.jacobian(i, q).transpose() * share - qd * damping
    }
}

/// The simulated virtual environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualEnv {
    pub params: VeParams,
    pub mirrors: Mirrors,
    pub q: [Vector3<f64>; layout::MIRRORS],
    pub qd: [Vector3<f64>; layout::MIRRORS],
    pub ball: Vector3<f64>,
    pub ball_v: Vector3<f64>,
    pub vf: Vector3<f64>,
    pub vf_v: Vector3<f64>,
    /// Contact forces of this step (force of mirror `i` on the ball), N.
    pub f_h: [Vector3<f64>; layout::MIRRORS],
    /// Force of the VF on the ball, N.
    pub f_vf: Vector3<f64>,
    /// λ_c of (6), N.
    pub lambda_c: f64,
    /// Path segment k (from point k to k+1) and whether its end has been reached.
    pub segment: usize,
    pub reached: bool,
    pub time_s: f64,
    /// Steps whose mirror dynamics failed (singular M; the mirror then holds still).
    pub model_errors: u64,
}

impl VirtualEnv {
    /// At rest: ball at the origin, every mirror at `q = 0` (on its grasp point), VF at the
    /// origin.
    pub fn new(params: VeParams) -> Self {
        let o = params.point(0);
        Self {
            params,
            mirrors: Mirrors::new(&params),
            q: [Vector3::zeros(); 3],
            qd: [Vector3::zeros(); 3],
            ball: o,
            ball_v: Vector3::zeros(),
            vf: o,
            vf_v: Vector3::zeros(),
            f_h: [Vector3::zeros(); 3],
            f_vf: Vector3::zeros(),
            lambda_c: 0.0,
            segment: 0,
            reached: false,
            time_s: 0.0,
            model_errors: 0,
        }
    }

    /// Whether the VF assists (after `assist_after_s`).
    pub fn assistive(&self) -> bool {
        self.time_s >= self.params.assist_after_s
    }

    /// `X_d` of the VF: the segment's start while resistive, its end while assistive.
    pub fn vf_target(&self) -> Vector3<f64> {
        if self.assistive() {
            self.params.point(self.segment + 1)
        } else {
            self.params.point(self.segment)
        }
    }

    /// Grasp-coupling force of mirror `i` on the ball (the measured contact force).
    pub fn grasp_force(&self, i: usize) -> Vector3<f64> {
        let p = &self.params;
        let m = &self.mirrors;
        let x_e = m.position(i, &self.q[i]);
        let v_e = m.jacobian(i, &self.q[i]) * self.qd[i];
        let c = self.ball + p.grasp_normal(i) * p.ball_radius_m;
        (x_e - c) * p.grasp_stiffness + (v_e - self.ball_v) * p.grasp_damping
    }

    /// λ_c of the floor contact (6): penalty on the ball's penetration below `floor_z_m`.
    pub fn floor_lambda(&self) -> f64 {
        let p = &self.params;
        let depth = p.floor_z_m + p.ball_radius_m - self.ball.z;
        if depth > 0.0 {
            p.floor_stiffness * depth
        } else {
            0.0
        }
    }

    /// One step of `dt` with the mirrors' joint torques `tau` (semi-implicit Euler).
    pub fn step(&mut self, tau: &[Vector3<f64>; layout::MIRRORS], dt: f64) {
        let p = self.params;
        for i in 0..3 {
            self.f_h[i] = self.grasp_force(i);
        }
        // VF (10)–(11): the coupling force on the VF is F_evf = −f_vf; (11) cancels it, so the
        // VF moves as a_vf
        self.f_vf =
            (self.vf - self.ball) * p.vf_stiffness + (self.vf_v - self.ball_v) * p.vf_damping;
        let x_d = self.vf_target();
        let a_vf = vf_accel(&self.vf, &self.vf_v, &x_d, p.vf_k1, p.vf_k2);
        // (6)
        self.lambda_c = self.floor_lambda();
        let f_co = Vector3::z() * self.lambda_c;
        // (4): m_o ẍ + g_o + d_o = f_ho + f_co, f_ho = Σ f_hi + f_vf (J_oi = I)
        let g_o = Vector3::new(0.0, 0.0, p.ball_mass_kg * p.gravity);
        let d_o = self.ball_v * p.ball_drag;
        let f_ho: Vector3<f64> = self.f_h.iter().sum::<Vector3<f64>>() + self.f_vf;
        let a_o = (f_ho + f_co - g_o - d_o) / p.ball_mass_kg;
        // (1) per mirror: the handle feels −f_hi (in its own frame)
        #[allow(clippy::needless_range_loop)] // i indexes five parallel per-mirror arrays
        for i in 0..3 {
            let f_handle = self.mirrors.frames[i].rot.transpose() * (-self.f_h[i]);
            let qdd = match self.mirrors.phantom.forward_dynamics(
                &self.q[i],
                &self.qd[i],
                &tau[i],
                &f_handle,
            ) {
                Ok(a) if a.iter().all(|v| v.is_finite()) => a,
                _ => {
                    self.model_errors += 1;
                    -self.qd[i] / dt.max(1e-9)
                }
            };
            self.qd[i] += qdd * dt;
            self.q[i] += self.qd[i] * dt;
        }
        self.ball_v += a_o * dt;
        self.ball += self.ball_v * dt;
        self.vf_v += a_vf * dt;
        self.vf += self.vf_v * dt;
        self.time_s += dt;
        self.advance_path();
    }

    /// Segment bookkeeping: the end is reached within `capture_m`; the next segment starts when
    /// the ball then leaves the end by `release_m` (the ball dwells at a mid-point inside the
    /// segment it arrived by).
    pub fn advance_path(&mut self) {
        let end = self.params.point(self.segment + 1);
        let d = (self.ball - end).norm();
        if !self.reached && d <= self.params.capture_m {
            self.reached = true;
        } else if self.reached && d > self.params.release_m {
            self.reached = false;
            self.segment = (self.segment + 1) % self.params.point_count.max(1);
        }
    }

    /// Everything finite.
    pub fn is_finite(&self) -> bool {
        let v = |x: &Vector3<f64>| x.iter().all(|a| a.is_finite());
        self.q.iter().chain(&self.qd).all(v)
            && v(&self.ball)
            && v(&self.ball_v)
            && v(&self.vf)
            && v(&self.vf_v)
    }

    /// Total energy of the mirrors and the ball (kinetic + gravity of the ball + couplings),
    /// J: with zero torques, no VF and no drag it never grows beyond its start (tests).
    pub fn grasp_energy(&self) -> f64 {
        let p = &self.params;
        let mut e = 0.5 * p.ball_mass_kg * self.ball_v.norm_squared()
            + p.ball_mass_kg * p.gravity * self.ball.z;
        for i in 0..3 {
            let m = self.mirrors.phantom.mass_matrix(&self.q[i]);
            e += 0.5 * self.qd[i].dot(&(m * self.qd[i]));
            let x_e = self.mirrors.position(i, &self.q[i]);
            let c = self.ball + p.grasp_normal(i) * p.ball_radius_m;
            e += 0.5 * p.grasp_stiffness * (x_e - c).norm_squared();
        }
        e
    }
}

/// a_vf of (11) with a piecewise-constant X_d (Ẍ_d = Ẋ_d = 0): `−k1 ẋ_vf − k2 (x_vf − X_d)`.
pub fn vf_accel(
    x: &Vector3<f64>,
    v: &Vector3<f64>,
    x_d: &Vector3<f64>,
    k1: f64,
    k2: f64,
) -> Vector3<f64> {
    -v * k1 - (x - x_d) * k2
}

/// U_vf of (11) for a Cartesian point-mass VF (C_vf = 0, ḡ_vf = m g): `M a_vf + ḡ − F_evf`.
pub fn vf_control(m: f64, g: f64, a_vf: &Vector3<f64>, f_e: &Vector3<f64>) -> Vector3<f64> {
    a_vf * m + Vector3::new(0.0, 0.0, m * g) - f_e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zero_g() -> VeParams {
        VeParams {
            gravity: 0.0,
            ..VeParams::default()
        }
    }

    #[test]
    fn mirrors_start_on_their_grasp_points() {
        let ve = VirtualEnv::new(VeParams::default());
        for i in 0..3 {
            assert!(ve.grasp_force(i).norm() < 1e-12);
            let r = ve.mirrors.frames[i].rot;
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn world_jacobian_matches_finite_differences() {
        let m = Mirrors::new(&VeParams::default());
        let q = Vector3::new(0.1, -0.2, 0.15);
        let h = 1e-6;
        for i in 0..3 {
            let j = m.jacobian(i, &q);
            for k in 0..3 {
                let mut dq = Vector3::zeros();
                dq[k] = h;
                let fd = (m.position(i, &(q + dq)) - m.position(i, &(q - dq))) / (2.0 * h);
                assert!((fd - j.column(k)).norm() < 1e-8, "mirror {i} column {k}");
            }
        }
    }

    #[test]
    fn vf_control_gives_its_internal_dynamics() {
        // (10) with (11): M ẍ + ḡ = U + F_e ⇒ ẍ = a_vf, whatever F_e
        let (m, g) = (0.5, 9.81);
        let a = Vector3::new(0.3, -0.1, 0.2);
        let f_e = Vector3::new(2.0, 1.0, -4.0);
        let u = vf_control(m, g, &a, &f_e);
        let xdd = (u + f_e - Vector3::new(0.0, 0.0, m * g)) / m;
        assert!((xdd - a).norm() < 1e-12);
    }

    #[test]
    fn vf_settles_on_its_target_and_switches_with_the_mode() {
        let mut p = zero_g();
        p.assist_after_s = 1.0;
        let mut ve = VirtualEnv::new(p);
        assert_eq!(ve.vf_target(), p.point(0));
        ve.time_s = 1.0;
        assert_eq!(ve.vf_target(), p.point(1));
        // the VF alone (ball clamped by the mirrors' couplings) settles on X_d
        let tau = [Vector3::zeros(); 3];
        for _ in 0..4000 {
            ve.step(&tau, 1e-3);
        }
        assert!((ve.vf - p.point(1)).norm() < 1e-3, "vf {:?}", ve.vf);
    }

    #[test]
    fn the_grasp_dissipates_energy_without_torques() {
        let mut p = zero_g();
        p.vf_stiffness = 0.0;
        p.vf_damping = 0.0;
        p.ball_drag = 0.0;
        let mut ve = VirtualEnv::new(p);
        ve.ball_v = Vector3::new(0.05, -0.02, 0.01);
        let e0 = ve.grasp_energy();
        // semi-implicit Euler conserves a shadow energy: it may wiggle by ~1e-5 relative
        // per step, but never climbs above the start and the dampers drain it
        let mut e = e0;
        for _ in 0..20000 {
            ve.step(&[Vector3::zeros(); 3], 1e-4);
            e = ve.grasp_energy();
            assert!(e <= e0 * (1.0 + 1e-3), "energy grew: {e0} → {e}");
        }
        assert!(e < 0.9 * e0 && ve.is_finite(), "{e0} → {e}");
    }

    #[test]
    fn the_hold_keeps_the_ball_where_it_is() {
        // the hold alone, from rest at the origin: the ball stays within a millimetre for 2 s
        // (the couplings take an equal third of its weight each; the damping settles them)
        let mut ve = VirtualEnv::new(VeParams {
            vf_stiffness: 0.0,
            vf_damping: 0.0,
            ..VeParams::default()
        });
        let p = ve.params;
        for _ in 0..20_000 {
            let tau: [Vector3<f64>; 3] =
                core::array::from_fn(|i| ve.mirrors.hold_torque(&p, i, &ve.q[i], &ve.qd[i], 0.02));
            ve.step(&tau, 1e-4);
        }
        assert!((ve.ball - p.point(0)).norm() < 1e-3, "ball {:?}", ve.ball);
    }

    #[test]
    fn the_floor_pushes_up_only_when_penetrated() {
        let mut ve = VirtualEnv::new(VeParams::default());
        assert_eq!(ve.floor_lambda(), 0.0);
        ve.ball.z = ve.params.floor_z_m + ve.params.ball_radius_m - 0.01;
        assert!((ve.floor_lambda() - 20.0).abs() < 1e-9);
    }

    #[test]
    fn segments_advance_after_the_ball_leaves_a_reached_point() {
        let mut ve = VirtualEnv::new(zero_g());
        ve.ball = ve.params.point(1);
        ve.advance_path();
        assert!(ve.reached && ve.segment == 0);
        ve.ball = ve.params.point(1) + Vector3::new(0.0, 0.02, 0.0);
        ve.advance_path();
        assert!(!ve.reached && ve.segment == 1);
        assert!(ve.params.in_workspace(&[0.05, 0.05, 0.0]));
        assert!(!ve.params.in_workspace(&[0.2, 0.0, 0.0]));
    }
}
