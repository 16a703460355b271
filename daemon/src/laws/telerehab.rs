//! Seed 001 (Sharifi et al., haptic tele-cooperation of multiple robots), Sec. III: the
//! sliding-mode control of the object's motion (15)–(27), the optimal torque split (34)–(35) and
//! the internal-force computation and control (36)–(41), for `r` manipulators holding one object.
//!
//! Specialisation used by the tele-rehabilitation scenario, stated once here: every contact is a
//! point contact whose force passes through the object's centre, so the grasp matrices `J_oi`
//! (5) are the identity, `T_i = J_oi J_o1⁻¹ = I` (12) and `G_o = I` (7); the object's state is its
//! position (n = 3). The functions take the general quantities where it costs nothing (the
//! selection matrix `S` of (17)–(18), the load distribution ζ_i of (9)).
//!
//! Choices the paper leaves open, each decided here:
//! - **Chattering.** The paper's `d1 ⊙ sat(s_p)` is taken literally as a saturation with a
//!   boundary layer φ: `sat(s/φ)` (Slotine & Li, *Applied Nonlinear Control*, §7.2). Inside
//!   the layer the robust term is a linear high gain `d1/φ`, so the torque is a continuous,
//!   Lipschitz function of the state and its rate is bounded (no chattering); outside it is the
//!   paper's discontinuity-free bound `d1`. φ is sized so `d1/φ` stays below the gain at which the
//!   1 kHz discrete loop would itself oscillate (see [`SmcGains`]).
//! - **Pseudoinverse weights.** (34) minimises `Σ u_miᵀ u_mi`; we weight it by the load
//!   distribution, `Σ u_miᵀ u_mi / ζ_i`, whose minimiser is `u_mi = σ_i v` ([`optimal_split`]):
//!   the motion effort is then shared exactly as (9) shares the load, so the motion part adds
//!   nothing to the internal forces (38). With equal ζ_i it is the paper's unweighted split.
//! - **Gains**: [`SmcGains::default`] and [`InternalForceGains::default`], reasons beside them.

#![allow(clippy::needless_range_loop)] // parallel fixed-size arrays (mirrors, axes) indexed together

use nalgebra::{Matrix3, Vector3};

/// Most manipulators the laws take (fixed-size, no allocation).
pub const MAX_ARMS: usize = 4;

/// `s_p = ė + λ e` (the motion sliding surface, below (23)), e = X − X_d (15).
pub fn sliding_surface(e: &Vector3<f64>, e_dot: &Vector3<f64>, lambda: f64) -> Vector3<f64> {
    e_dot + e * lambda
}

/// `sat(s/φ)` element-wise: the saturation of (22) with boundary layer φ > 0.
pub fn sat(s: &Vector3<f64>, phi: f64) -> Vector3<f64> {
    s.map(|x| (x / phi).clamp(-1.0, 1.0))
}

/// σ_i = ζ_i / Σ ζ_j (36). `None` if a ζ is negative or not finite, or all are zero.
pub fn load_shares(zeta: &[f64]) -> Option<[f64; MAX_ARMS]> {
    if zeta.len() > MAX_ARMS || zeta.iter().any(|z| !z.is_finite() || *z < 0.0) {
        return None;
    }
    let sum: f64 = zeta.iter().sum();
    if sum <= 0.0 {
        return None;
    }
    let mut s = [0.0; MAX_ARMS];
    for (o, z) in s.iter_mut().zip(zeta) {
        *o = z / sum;
    }
    Some(s)
}

/// Reference joint motion of one manipulator (26): `q̇_t = J⁻¹ T ẋ_r`,
/// `q̈_t = J⁻¹ T ẍ_r − J⁻¹ J̇ J⁻¹ T ẋ_r`, with `ẋ_r = Ẋ_d − λ e`, `ẍ_r = Ẍ_d − λ ė` (T = I).
/// The printed (26) has `J⁻ᵀ` in front of `T Ẍ_d`; differentiating `q̇_t` gives `J⁻¹`, used here.
pub fn reference_joint_motion(
    j_inv: &Matrix3<f64>,
    j_dot: &Matrix3<f64>,
    xr_dot: &Vector3<f64>,
    xr_ddot: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let qd = j_inv * xr_dot;
    let qdd = j_inv * (xr_ddot - j_dot * qd);
    (qd, qdd)
}

/// One manipulator's share of p_t (25): `J⁻ᵀ [M q̈_t + C q̇_t + g]` (T = I).
pub fn p_t_arm(
    j_inv: &Matrix3<f64>,
    m: &Matrix3<f64>,
    c: &Matrix3<f64>,
    g: &Vector3<f64>,
    qd_t: &Vector3<f64>,
    qdd_t: &Vector3<f64>,
) -> Vector3<f64> {
    j_inv.transpose() * (m * qdd_t + c * qd_t + g)
}

/// p_o of (25) for a point-mass object (M_o = m_o I, C_o = 0, J_o1 = I):
/// `m_o ẍ_r + g_o`.
pub fn p_o_point_mass(m_o: f64, xr_ddot: &Vector3<f64>, g_o: &Vector3<f64>) -> Vector3<f64> {
    xr_ddot * m_o + g_o
}

/// Gains of the sliding-mode law (22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmcGains {
    /// λ of s_p, 1/s.
    pub lambda: f64,
    /// K_p (isotropic), N·s/m.
    pub k_p: f64,
    /// d1 (isotropic): bound on |J_o1⁻ᵀ d_o|, N.
    pub d1: f64,
    /// Boundary layer φ of sat(s_p/φ), m/s.
    pub phi: f64,
    /// K_f (force subspace), and the desired contact force λ_c^d (16), N.
    pub k_f: f64,
    pub lambda_c_d: f64,
}

impl Default for SmcGains {
    /// λ = 8/s: the ball's error decays in ~0.4 s, slower than the operators' intent (min-jerk
    /// moves of seconds) is never asked to be faster. d1 = 3 N bounds the unmodelled object
    /// forces (the fixture's coupling, ≤ 40 N/m × 7 cm ≈ 2.8 N, plus drag). K_p = 20 N·s/m and
    /// d1/φ = 3/0.02 = 150 N·s/m give a total s_p gain of 170 N·s/m; with the grasped mass
    /// (ball + the mirrors' task-space inertia ≈ 0.6 kg) the discrete loop's gain·dt/m =
    /// 170·1e-3/0.6 ≈ 0.3 ≪ 2 (the stability limit of the explicit 1 kHz update).
    fn default() -> Self {
        Self {
            lambda: 8.0,
            k_p: 20.0,
            d1: 3.0,
            phi: 0.02,
            k_f: 0.0,
            lambda_c_d: 0.0,
        }
    }
}

/// The task-space control signal `v = v_p + v_f` (19), (22):
/// `v_p = p − S [K_p s_p + L λ_c + d1 ⊙ sat(s_p)]`,
/// `v_f = f − S' [d1 ⊙ sat(s_f) − K_f (s_f + e_n)] − η λ_c^d`.
/// `s` is the diagonal of the selection matrix S (1 = motion, 0 = force), S' = I − S; `p` and
/// `f` the feed-forward of (23) (`p` already projected by S, `f` by S'); `l_lambda_c` is L λ_c
/// (21); `s_f` the force surface ∫ e_n (the printed `sat(s_p)` in v_f is read as `sat(s_f)`, as
/// the closed loop (24) has it); `eta_lambda_d` is η λ_c^d.
#[allow(clippy::too_many_arguments)]
pub fn control_signal(
    g: &SmcGains,
    s: &Vector3<f64>,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    s_p: &Vector3<f64>,
    l_lambda_c: &Vector3<f64>,
    s_f: &Vector3<f64>,
    e_n: &Vector3<f64>,
    eta_lambda_d: &Vector3<f64>,
) -> Vector3<f64> {
    let s_prime = Vector3::repeat(1.0) - s;
    let v_p = p - s.component_mul(&(s_p * g.k_p + l_lambda_c + sat(s_p, g.phi) * g.d1));
    let v_f =
        f - s_prime.component_mul(&(sat(s_f, g.phi) * g.d1 - (s_f + e_n) * g.k_f)) - eta_lambda_d;
    v_p + v_f
}

/// The optimal split (34) with the load-distribution weights: `u_mi = σ_i v` (T_i = I, so
/// `Σ T_iᵀ u_mi = v` holds since Σ σ_i = 1).
pub fn optimal_split(
    v: &Vector3<f64>,
    sigma: &[f64; MAX_ARMS],
    r: usize,
    out: &mut [Vector3<f64>; MAX_ARMS],
) {
    for i in 0..MAX_ARMS {
        out[i] = if i < r {
            v * sigma[i]
        } else {
            Vector3::zeros()
        };
    }
}

/// (35): `τ_i = J_iᵀ u_i`, u_i = u_mi + u_fi (13).
pub fn joint_torque(j: &Matrix3<f64>, u_m: &Vector3<f64>, u_f: &Vector3<f64>) -> Vector3<f64> {
    j.transpose() * (u_m + u_f)
}

/// (38): `f_int,i = J_oiᵀ f_hi − σ_i Σ_j J_ojᵀ f_hj` (J_oi = I), and with G_o = I, (39)
/// `F_int = F_I`. `f_h[i]` is the force manipulator i exerts on the object.
pub fn internal_forces(
    f_h: &[Vector3<f64>; MAX_ARMS],
    sigma: &[f64; MAX_ARMS],
    r: usize,
) -> [Vector3<f64>; MAX_ARMS] {
    let total: Vector3<f64> = f_h[..r].iter().sum();
    core::array::from_fn(|i| {
        if i < r {
            f_h[i] - total * sigma[i]
        } else {
            Vector3::zeros()
        }
    })
}

/// Gains of β (41).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InternalForceGains {
    pub k1: f64,
    /// 1/s.
    pub k2: f64,
    /// 1/s².
    pub k3: f64,
    /// Bound on |∫e| per axis (anti-windup), N·s.
    pub integral_max: f64,
}

impl Default for InternalForceGains {
    /// The error dynamics (42) have the characteristic polynomial `(1+K1) s² + K2 s + K3`; with
    /// K1 = 0.5, K2 = 15/s, K3 = 30/s² its roots are −2.8 and −7.2 rad/s: real (no overshoot in
    /// the squeeze) and well below the grasp coupling's ≈ 140 rad/s, so the quasi-static reading
    /// of (42) holds. The anti-windup bound keeps a released grasp from accumulating (the paper's
    /// integrators are unbounded; a clamp is needed for the safe hold).
    fn default() -> Self {
        Self {
            k1: 0.5,
            k2: 15.0,
            k3: 30.0,
            integral_max: 2.0,
        }
    }
}

/// The internal-force controller (40)–(41) of one manipulator: `u_f = F_int^d − β(e)`,
/// `β = K1 e + K2 ∫e + K3 ∫∫e`, e = F_int − F_int^d.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InternalForceLaw {
    pub gains: InternalForceGains,
    int1: Vector3<f64>,
    int2: Vector3<f64>,
}

impl InternalForceLaw {
    pub fn new(gains: InternalForceGains) -> Self {
        Self {
            gains,
            ..Self::default()
        }
    }
    /// Clears the integrators (activation).
    pub fn reset(&mut self) {
        self.int1 = Vector3::zeros();
        self.int2 = Vector3::zeros();
    }
    /// One step of (40)–(41).
    pub fn step(&mut self, f_int: &Vector3<f64>, f_int_d: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let g = &self.gains;
        let e = f_int - f_int_d;
        let m = g.integral_max;
        self.int1 = (self.int1 + e * dt).map(|x| x.clamp(-m, m));
        self.int2 = (self.int2 + self.int1 * dt).map(|x| x.clamp(-m, m));
        f_int_d - (e * g.k1 + self.int1 * g.k2 + self.int2 * g.k3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_surface_and_boundary_layer() {
        let s = sliding_surface(
            &Vector3::new(0.01, 0.0, -0.02),
            &Vector3::new(0.1, 0.2, 0.0),
            8.0,
        );
        assert!((s - Vector3::new(0.18, 0.2, -0.16)).norm() < 1e-12);
        let sat_s = sat(&Vector3::new(0.01, -0.5, 0.0), 0.02);
        assert_eq!(sat_s, Vector3::new(0.5, -1.0, 0.0));
    }

    #[test]
    fn load_shares_refuse_negative_zeta() {
        let s = load_shares(&[0.45, 0.2, 0.35]).unwrap();
        assert!((s[0] + s[1] + s[2] - 1.0).abs() < 1e-12 && (s[1] - 0.2).abs() < 1e-12);
        assert!(load_shares(&[0.5, -0.1, 0.6]).is_none());
        assert!(load_shares(&[0.0, 0.0]).is_none());
        assert!(load_shares(&[f64::NAN, 1.0]).is_none());
    }

    #[test]
    fn weighted_split_sums_to_v_and_minimises_the_weighted_cost() {
        let sigma = load_shares(&[0.45, 0.2, 0.35]).unwrap();
        let v = Vector3::new(1.0, -2.0, 0.5);
        let mut u = [Vector3::zeros(); MAX_ARMS];
        optimal_split(&v, &sigma, 3, &mut u);
        let sum: Vector3<f64> = u.iter().sum();
        assert!((sum - v).norm() < 1e-12, "(34): Σ T_iᵀ u_mi = v");
        // any other split with the same sum costs more: Σ |u_i|²/ζ_i
        let cost = |u: &[Vector3<f64>]| {
            u.iter()
                .zip(&sigma)
                .map(|(u, s)| u.norm_squared() / s)
                .sum::<f64>()
        };
        let c0 = cost(&u[..3]);
        let d = Vector3::new(0.1, 0.05, -0.2);
        let other = [u[0] + d, u[1] - d, u[2]];
        assert!(cost(&other) > c0);
    }

    #[test]
    fn internal_forces_sum_to_zero_and_vanish_for_a_shared_load() {
        let sigma = load_shares(&[0.45, 0.2, 0.35]).unwrap();
        let load = Vector3::new(0.0, 0.0, 3.0);
        let f: [Vector3<f64>; MAX_ARMS] = core::array::from_fn(|i| load * sigma[i]);
        let fi = internal_forces(&f, &sigma, 3);
        assert!(
            fi.iter().all(|x| x.norm() < 1e-12),
            "a load shared per σ has no internal part"
        );
        let squeeze = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::zeros(),
        ];
        let mut f2 = f;
        for i in 0..3 {
            f2[i] += squeeze[i];
        }
        let fi = internal_forces(&f2, &sigma, 3);
        let sum: Vector3<f64> = fi.iter().sum();
        assert!(sum.norm() < 1e-12, "(8): J_Iᵀ F_I = 0");
        assert!((fi[0] - squeeze[0]).norm() < 1e-12);
    }

    #[test]
    fn internal_force_law_removes_a_constant_disturbance() {
        // algebraic plant of (42): F_int = u_f + φ with a constant φ; the type-2 β drives e → 0
        let mut law = InternalForceLaw::new(InternalForceGains::default());
        let d = Vector3::new(0.8, -0.5, 0.3);
        let target = Vector3::new(-2.0, 0.0, 0.0);
        let mut f = Vector3::zeros();
        for _ in 0..10_000 {
            let u = law.step(&f, &target, 1e-3);
            f = u + d;
        }
        assert!((f - target).norm() < 1e-3, "e = {}", (f - target).norm());
    }

    #[test]
    fn reference_motion_matches_the_task_velocity() {
        let j = Matrix3::new(0.2, 0.01, 0.0, 0.0, 0.21, 0.03, 0.02, 0.0, 0.17);
        let j_inv = j.try_inverse().unwrap();
        let (qd, qdd) = reference_joint_motion(
            &j_inv,
            &Matrix3::zeros(),
            &Vector3::new(0.1, 0.0, -0.1),
            &Vector3::new(0.0, 1.0, 0.0),
        );
        assert!((j * qd - Vector3::new(0.1, 0.0, -0.1)).norm() < 1e-12);
        assert!((j * qdd - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn control_signal_in_free_motion_is_feedforward_minus_feedback() {
        let g = SmcGains::default();
        let s = Vector3::repeat(1.0);
        let z = Vector3::zeros();
        let p = Vector3::new(0.0, 0.0, 2.45);
        let sp = Vector3::new(0.01, 0.0, 0.0);
        let v = control_signal(&g, &s, &p, &z, &sp, &z, &z, &z, &z);
        let want = p - Vector3::new(g.k_p * 0.01 + g.d1 * 0.5, 0.0, 0.0);
        assert!((v - want).norm() < 1e-12);
        // Lipschitz in s_p: |Δv| ≤ (K_p + d1/φ) |Δs_p| (the torque-rate bound)
        let v2 = control_signal(&g, &s, &p, &z, &(sp * 1.1), &z, &z, &z, &z);
        assert!((v2 - v).norm() <= (g.k_p + g.d1 / g.phi) * 0.001 + 1e-12);
    }
}
