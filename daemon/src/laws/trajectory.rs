//! Sec. VI-B trajectory-tracking mode (redundancy-resolution experiments, Table I):
//! x_eeᵈ(t) = x_ee0 + [R_ee sin(πt/10), −R_ee/2 sin(πt/5), 0],
//! x_mpᵈ(t) = x_mp0 + [−R_mp cos(πt/10) + R_mp, −R_mp sin(πt/10)],
//! with the required velocities ẋʳ = ẋᵈ + Γ(xᵈ − x) (Γ_e = 3.2 I, Γ_p = 1.6 I) that feed (30).

use core::f64::consts::PI;

use nalgebra::{SVector, Vector2, Vector3};

use super::teleop_primary::RequiredMotion;
use super::LawError;

/// Radii of one experiment scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// R_ee (m).
    pub r_ee_m: f64,
    /// R_mp (m).
    pub r_mp_m: f64,
}

impl Scenario {
    /// Scenario 1: both trajectories trackable (R_ee = 0.2, R_mp = 0.2).
    pub const S1: Scenario = Scenario {
        r_ee_m: 0.2,
        r_mp_m: 0.2,
    };
    /// Scenario 2: MP held still, EE moves (R_ee = 0.25, R_mp = 0).
    pub const S2: Scenario = Scenario {
        r_ee_m: 0.25,
        r_mp_m: 0.0,
    };
    /// Scenario 3: EE held still, MP moves (R_ee = 0, R_mp = −0.15).
    pub const S3: Scenario = Scenario {
        r_ee_m: 0.0,
        r_mp_m: -0.15,
    };

    /// Scenario by number 1–3.
    pub fn by_number(n: u8) -> Result<Scenario, LawError> {
        match n {
            1 => Ok(Self::S1),
            2 => Ok(Self::S2),
            3 => Ok(Self::S3),
            _ => Err(LawError::InvalidGain {
                field: "scenario",
                value: f64::from(n),
                allowed: "must be 1, 2 or 3",
            }),
        }
    }
}

/// A desired trajectory sample: position, velocity, acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired<const N: usize> {
    /// xᵈ (m).
    pub x_m: SVector<f64, N>,
    /// ẋᵈ (m/s).
    pub xdot_m_s: SVector<f64, N>,
    /// ẍᵈ (m/s²).
    pub xddot_m_s2: SVector<f64, N>,
}

/// Sec. VI-B: the EE's desired trajectory x_eeᵈ(t) and its analytic derivatives.
pub fn desired_ee(x_ee0_m: &Vector3<f64>, r_ee_m: f64, t_s: f64) -> Desired<3> {
    let w1 = PI / 10.0;
    let w2 = PI / 5.0;
    let r = r_ee_m;
    Desired {
        x_m: x_ee0_m + Vector3::new(r * (w1 * t_s).sin(), -r / 2.0 * (w2 * t_s).sin(), 0.0),
        xdot_m_s: Vector3::new(
            r * w1 * (w1 * t_s).cos(),
            -r / 2.0 * w2 * (w2 * t_s).cos(),
            0.0,
        ),
        xddot_m_s2: Vector3::new(
            -r * w1 * w1 * (w1 * t_s).sin(),
            r / 2.0 * w2 * w2 * (w2 * t_s).sin(),
            0.0,
        ),
    }
}

/// Sec. VI-B: the MP's desired trajectory x_mpᵈ(t) and its analytic derivatives.
pub fn desired_mp(x_mp0_m: &Vector2<f64>, r_mp_m: f64, t_s: f64) -> Desired<2> {
    let w = PI / 10.0;
    let r = r_mp_m;
    let (s, c) = (w * t_s).sin_cos();
    Desired {
        x_m: x_mp0_m + Vector2::new(-r * c + r, -r * s),
        xdot_m_s: Vector2::new(r * w * s, -r * w * c),
        xddot_m_s2: Vector2::new(r * w * w * c, r * w * w * s),
    }
}

/// Sec. VI-B / supplementary V-D: ẋʳ = ẋᵈ + Γ(xᵈ − x), and ẍʳ = ẍᵈ + Γ(ẋᵈ − ẋ) with the
/// measured velocity ẋ (no differentiation).
pub fn tracking_required_motion<const N: usize>(
    desired: &Desired<N>,
    gamma_per_s: &SVector<f64, N>,
    x_m: &SVector<f64, N>,
    xdot_m_s: &SVector<f64, N>,
) -> RequiredMotion<N> {
    RequiredMotion {
        xdot_m_s: desired.xdot_m_s + gamma_per_s.component_mul(&(desired.x_m - x_m)),
        xddot_m_s2: desired.xddot_m_s2 + gamma_per_s.component_mul(&(desired.xdot_m_s - xdot_m_s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let x0 = Vector3::new(0.8435, -0.0246, 0.4921);
        let p0 = Vector2::zeros();
        let h = 1e-6;
        for t in [0.0, 1.3, 7.7] {
            let a = desired_ee(&x0, 0.2, t);
            let b = desired_ee(&x0, 0.2, t + h);
            assert!(((b.x_m - a.x_m) / h - a.xdot_m_s).norm() < 1e-5);
            assert!(((b.xdot_m_s - a.xdot_m_s) / h - a.xddot_m_s2).norm() < 1e-5);
            let a = desired_mp(&p0, -0.15, t);
            let b = desired_mp(&p0, -0.15, t + h);
            assert!(((b.x_m - a.x_m) / h - a.xdot_m_s).norm() < 1e-5);
            assert!(((b.xdot_m_s - a.xdot_m_s) / h - a.xddot_m_s2).norm() < 1e-5);
        }
        // both start at their initial positions
        assert!((desired_ee(&x0, 0.25, 0.0).x_m - x0).norm() < 1e-15);
        assert!(desired_mp(&p0, 0.2, 0.0).x_m.norm() < 1e-15);
    }

    #[test]
    fn tracking_converges_for_ideal_velocity_tracker() {
        let x0 = Vector3::new(0.8435, -0.0246, 0.4921);
        let gamma = Vector3::repeat(3.2);
        let mut x = x0 + Vector3::new(0.05, -0.05, 0.02);
        let dt = 0.001;
        let mut xd = Vector3::zeros();
        for k in 0..10_000 {
            let d = desired_ee(&x0, Scenario::S1.r_ee_m, k as f64 * dt);
            let r = tracking_required_motion(&d, &gamma, &x, &xd);
            xd = r.xdot_m_s;
            x += xd * dt;
        }
        let d = desired_ee(&x0, 0.2, 10_000.0 * dt);
        assert!((d.x_m - x).norm() < 1e-3);
    }
}
