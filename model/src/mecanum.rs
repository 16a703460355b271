//! Four-wheel mecanum platform, 45° rollers, X configuration (robots.md).
//!
//! Wheels: FL = 1, FR = 2, RL = 3, RR = 4 (indices 0..3 here); `L = l_x + l_y`, `r` the wheel
//! radius. Wheel speeds `ω_i` (rad/s) are the platform's velocity inputs `v_mp` of eq. (8); the
//! platform coordinates are `q_mp = [x, y, φ]` in the world frame.
//!
//! No public data exist for the lab's custom base, so [`MecanumParams::default`] holds plausible
//! numbers for a base that carries a Gen3: 6-inch (r = 0.076 m) wheels, wheel centres ±0.25 m
//! (x) and ±0.20 m (y) from the platform origin, a 50 kg chassis (0.6 × 0.5 × 0.3 m box) and
//! 1.5 kg wheels. The platform frame origin is on the top plate, where the arm base sits
//! (0.40 m above the floor), so the paper's EE height is measured from there.

use nalgebra::{Matrix3, SMatrix, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::chain::Inertial;
use crate::frame::rot_z;

/// Geometry and inertia of the mecanum platform.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MecanumParams {
    /// Wheel radius r, m.
    pub wheel_radius_m: f64,
    /// Half wheelbase l_x (platform origin to front/rear axle), m.
    pub half_length_m: f64,
    /// Half track l_y (platform origin to a wheel's mid-plane), m.
    pub half_width_m: f64,
    /// Height of the platform frame (top plate) above the floor, m.
    pub top_height_m: f64,
    /// Chassis mass without wheels, kg.
    pub chassis_mass_kg: f64,
    /// Chassis CoM in the platform frame, m.
    pub chassis_com_m: [f64; 3],
    /// Chassis principal inertia about its CoM, `[Ixx, Iyy, Izz]`, kg·m².
    pub chassis_inertia: [f64; 3],
    /// Mass of one wheel, kg.
    pub wheel_mass_kg: f64,
    /// Inertia of one wheel about its axle (spin), kg·m² — `I_w` of robots.md.
    pub wheel_spin_inertia: f64,
    /// Inertia of one wheel about a diameter, kg·m².
    pub wheel_transverse_inertia: f64,
}

impl Default for MecanumParams {
    fn default() -> Self {
        let r = 0.076;
        let mw = 1.5;
        Self {
            wheel_radius_m: r,
            half_length_m: 0.25,
            half_width_m: 0.20,
            top_height_m: 0.40,
            chassis_mass_kg: 50.0,
            chassis_com_m: [0.0, 0.0, -0.20],
            // Box 0.6 × 0.5 × 0.3 m: m (b² + c²)/12 etc.
            chassis_inertia: [
                50.0 * (0.25 + 0.09) / 12.0,
                50.0 * (0.36 + 0.09) / 12.0,
                50.0 * (0.36 + 0.25) / 12.0,
            ],
            wheel_mass_kg: mw,
            // Solid disc: ½ m r², ¼ m r² + m w²/12 with width w = 0.05 m.
            wheel_spin_inertia: 0.5 * mw * r * r,
            wheel_transverse_inertia: 0.25 * mw * r * r + mw * 0.05 * 0.05 / 12.0,
        }
    }
}

impl MecanumParams {
    /// `L = l_x + l_y`, m.
    pub fn l_sum(&self) -> f64 {
        self.half_length_m + self.half_width_m
    }

    /// Wheel-centre positions in the platform frame (FL, FR, RL, RR), m.
    pub fn wheel_centres(&self) -> [Vector3<f64>; 4] {
        let (lx, ly) = (self.half_length_m, self.half_width_m);
        let z = self.wheel_radius_m - self.top_height_m;
        [
            Vector3::new(lx, ly, z),
            Vector3::new(lx, -ly, z),
            Vector3::new(-lx, ly, z),
            Vector3::new(-lx, -ly, z),
        ]
    }

    /// robots.md's `B = [[1,1,1,1], [−1,1,1,−1], [−L,L,−L,L]]`: body-frame generalized force
    /// `(F_x, F_y, M_z) = (1/r) B τ_w`.
    pub fn b_matrix(&self) -> SMatrix<f64, 3, 4> {
        let l = self.l_sum();
        SMatrix::<f64, 3, 4>::new(
            1.0, 1.0, 1.0, 1.0, //
            -1.0, 1.0, 1.0, -1.0, //
            -l, l, -l, l,
        )
    }

    /// Forward kinematics, body frame: `(v_x, v_y, ω) = r/4 · (Σ, −ω1+ω2+ω3−ω4, (−ω1+ω2−ω3+ω4)/L)`.
    pub fn body_matrix(&self) -> SMatrix<f64, 3, 4> {
        let k = self.wheel_radius_m / 4.0;
        let kl = k / self.l_sum();
        SMatrix::<f64, 3, 4>::new(
            k, k, k, k, //
            -k, k, k, -k, //
            -kl, kl, -kl, kl,
        )
    }

    /// Body twist `(v_x, v_y, ω)` from wheel speeds.
    pub fn forward_body(&self, wheels: &Vector4<f64>) -> Vector3<f64> {
        self.body_matrix() * wheels
    }

    /// Inverse kinematics, body frame: wheel speeds for a body twist `(v_x, v_y, ω)`.
    pub fn inverse_body(&self, twist: &Vector3<f64>) -> Vector4<f64> {
        let (vx, vy, w) = (twist.x, twist.y, twist.z);
        let l = self.l_sum();
        Vector4::new(
            vx - vy - l * w,
            vx + vy + l * w,
            vx + vy - l * w,
            vx - vy + l * w,
        ) / self.wheel_radius_m
    }

    /// Eq. (8)'s constraint matrix: `q̇_mp = P(q_mp) v_mp`, `P = Rot_z(φ) · body_matrix`, 3×4.
    pub fn p_matrix(&self, phi: f64) -> SMatrix<f64, 3, 4> {
        rot_z(phi) * self.body_matrix()
    }

    /// `Ṗ = ∂P/∂φ · φ̇`.
    pub fn p_dot(&self, phi: f64, phi_dot: f64) -> SMatrix<f64, 3, 4> {
        let (s, c) = phi.sin_cos();
        let drot = Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0);
        drot * self.body_matrix() * phi_dot
    }

    /// Inverse kinematics, world frame: wheel speeds producing `q̇_mp = (ẋ, ẏ, φ̇)`; the
    /// minimum-norm solution (no roller-only "null" wheel motion `[1, 1, −1, −1]`).
    pub fn inverse_world(&self, phi: f64, qd_mp: &Vector3<f64>) -> Vector4<f64> {
        self.inverse_body(&(rot_z(phi).transpose() * qd_mp))
    }

    /// The chassis and the four wheels (not their spin) as one rigid body, platform frame.
    pub fn body_inertial(&self) -> Inertial {
        let [ixx, iyy, izz] = self.chassis_inertia;
        let mut body = Inertial::new(
            self.chassis_mass_kg,
            self.chassis_com_m,
            [ixx, iyy, izz, 0.0, 0.0, 0.0],
        );
        let it = self.wheel_transverse_inertia;
        for c in self.wheel_centres() {
            // Axle along y.
            let w = Inertial::new(
                self.wheel_mass_kg,
                [c.x, c.y, c.z],
                [it, self.wheel_spin_inertia, it, 0.0, 0.0, 0.0],
            );
            body = body.combined(&w);
        }
        body
    }

    /// robots.md's world-frame base dynamics with free rollers:
    /// `diag(m′, m′, I′) q̈ = (1/r) Rot(φ) B τ_w − D q̇`, `m′ = m + 4 I_w / r²`,
    /// `I′ = I_z + 4 I_w L² / r²`. `mass`/`izz` are of everything the wheels carry.
    ///
    /// This form drops the wheels' gyroscopic term [`MecanumParams::wheel_gyroscopic_force`]
    /// (zero when φ̇ = 0); the WMM uses the exact reduced form (11) instead (tested equal up to
    /// that term).
    pub fn world_dynamics(
        &self,
        mass: f64,
        izz: f64,
        phi: f64,
        qd_mp: &Vector3<f64>,
        tau_w: &Vector4<f64>,
        damping: &Vector3<f64>,
    ) -> Vector3<f64> {
        let r = self.wheel_radius_m;
        let l = self.l_sum();
        let iw = self.wheel_spin_inertia;
        let mp = mass + 4.0 * iw / (r * r);
        let ip = izz + 4.0 * iw * l * l / (r * r);
        let rhs = rot_z(phi) * self.b_matrix() * tau_w / r - damping.component_mul(qd_mp);
        Vector3::new(rhs.x / mp, rhs.y / mp, rhs.z / ip)
    }

    /// Wheel-spin gyroscopic generalized force `(4 I_w / r²) φ̇ (ẏ, −ẋ, 0)` that the exact
    /// wheel-space model adds to robots.md's form: the wheels' spin rates follow the *body*-frame
    /// velocity, which turns when the platform yaws.
    pub fn wheel_gyroscopic_force(&self, qd_mp: &Vector3<f64>) -> Vector3<f64> {
        let r = self.wheel_radius_m;
        let k = 4.0 * self.wheel_spin_inertia / (r * r) * qd_mp.z;
        Vector3::new(k * qd_mp.y, -k * qd_mp.x, 0.0)
    }
}
