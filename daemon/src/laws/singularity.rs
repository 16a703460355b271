//! Singularity avoidance, Sec. III-C: the tertiary-task velocity (35), the damped weighted
//! pseudoinverse (36) and its damping schedule (37).
//!
//! The weighted pseudoinverse J† = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ of the paper (defined after (16)) is (36) with
//! k_d = 0, so both are computed here by one function.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::LawError;

/// Gains of the tertiary task and the damped pseudoinverse (Table I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityGains {
    /// η of (35), > 0.
    pub eta: f64,
    /// k0 of (37), ≥ 0 (the damping at σ = 0).
    pub k0: f64,
    /// σ_ma,min of (37), > 0 (the singular value below which damping starts).
    pub sigma_min: f64,
}

impl SingularityGains {
    /// Checks η > 0, k0 ≥ 0, σ_min > 0, all finite.
    pub fn validate(&self) -> Result<(), LawError> {
        let bad = |field, value, allowed| {
            Err(LawError::InvalidGain {
                field,
                value,
                allowed,
            })
        };
        if !(self.eta.is_finite() && self.eta > 0.0) {
            return bad("eta", self.eta, "must be finite and > 0");
        }
        if !(self.k0.is_finite() && self.k0 >= 0.0) {
            return bad("k0", self.k0, "must be finite and >= 0");
        }
        if !(self.sigma_min.is_finite() && self.sigma_min > 0.0) {
            return bad("sigma_min", self.sigma_min, "must be finite and > 0");
        }
        Ok(())
    }
}

/// Eq. (35): μ2ʳ = η [0_{n̄_mp}; (∇_{q_ma} H)ᵀ], the tertiary-task (manipulability) velocity.
/// `grad_h` (length NA = n_ma) fills the last NA entries of the NV-vector; the first NV − NA
/// (the MP's wheel velocities) are 0.
pub fn eq35_tertiary_velocity<const NV: usize, const NA: usize>(
    eta: f64,
    grad_h: &SVector<f64, NA>,
) -> SVector<f64, NV> {
    const { assert!(NA <= NV, "the arm cannot have more joints than the WMM") };
    let mut mu = SVector::<f64, NV>::zeros();
    for i in 0..NA {
        mu[NV - NA + i] = eta * grad_h[i];
    }
    mu
}

/// Eq. (36): the damped weighted pseudoinverse J† = W⁻¹Jᵀ(JW⁻¹Jᵀ + k_d I)⁻¹ (k_d = 0 gives the
/// paper's weighted pseudoinverse). `w_inv` is W⁻¹ (symmetric positive definite). Fails when
/// JW⁻¹Jᵀ + k_d I is not positive definite (J rank-deficient and k_d = 0).
pub fn damped_weighted_pinv<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
    k_d: f64,
) -> Result<SMatrix<f64, C, R>, LawError> {
    damped_weighted_pinv_with_inverse(j, w_inv, k_d).map(|(p, _)| p)
}

/// (36) plus (JW⁻¹Jᵀ + k_d I)⁻¹, which the derivative of J† needs.
pub(crate) fn damped_weighted_pinv_with_inverse<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
    k_d: f64,
) -> Result<(SMatrix<f64, C, R>, SMatrix<f64, R, R>), LawError> {
    let wjt = w_inv * j.transpose();
    let a = j * wjt + SMatrix::<f64, R, R>::identity() * k_d;
    let chol = a.cholesky().ok_or(LawError::Singular {
        what: "J W^-1 J^T + k_d I",
    })?;
    let a_inv = chol.inverse();
    if a_inv.iter().any(|x| !x.is_finite()) {
        return Err(LawError::Singular {
            what: "J W^-1 J^T + k_d I",
        });
    }
    Ok((wjt * a_inv, a_inv))
}

/// d/dt of (36) for constant W and k_d:
/// J̇† = W⁻¹J̇ᵀA⁻¹ − J† (J̇W⁻¹Jᵀ + JW⁻¹J̇ᵀ) A⁻¹, A = JW⁻¹Jᵀ + k_d I.
/// Returns (J†, J̇†). k̇_d is neglected (k_d is continuous but only piecewise smooth, (37)).
pub fn damped_weighted_pinv_and_derivative<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    j_dot: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
    k_d: f64,
) -> Result<(SMatrix<f64, C, R>, SMatrix<f64, C, R>), LawError> {
    let (p, a_inv) = damped_weighted_pinv_with_inverse(j, w_inv, k_d)?;
    let wjdt = w_inv * j_dot.transpose();
    let a_dot = j_dot * w_inv * j.transpose() + j * wjdt;
    Ok((p, wjdt * a_inv - p * a_dot * a_inv))
}

/// Eq. (37): the damping k_d(σ) = k0 − k0 sin(π/2 · σ/σ_min) for σ < σ_min, else 0.
/// Continuous at σ = σ_min (sin(π/2) = 1) and equal to k0 at σ = 0.
pub fn eq37_damping(sigma: f64, k0: f64, sigma_min: f64) -> f64 {
    if sigma < sigma_min {
        k0 - k0 * (core::f64::consts::FRAC_PI_2 * sigma / sigma_min).sin()
    } else {
        0.0
    }
}

/// The minimum singular value σ_ma of a 3×C Jacobian (the σ of (37) for the arm's J_ma), from
/// the eigenvalues of the 3×3 Gram matrix J Jᵀ. Returns 0 for C < 3.
pub fn min_singular_value_3xn<const C: usize>(j: &SMatrix<f64, 3, C>) -> f64 {
    let gram: Matrix3<f64> = j * j.transpose();
    let ev = gram.symmetric_eigenvalues();
    ev.min().max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2x3, Vector3};

    #[test]
    fn eq37_is_continuous_and_bounded() {
        let (k0, s_min) = (0.1, 0.1);
        assert_eq!(eq37_damping(s_min, k0, s_min), 0.0);
        assert!(eq37_damping(s_min * (1.0 - 1e-9), k0, s_min) < 1e-9);
        assert!((eq37_damping(0.0, k0, s_min) - k0).abs() < 1e-15);
        assert_eq!(eq37_damping(0.2, k0, s_min), 0.0);
        let mut prev = k0;
        for i in 1..=100 {
            let k = eq37_damping(i as f64 * s_min / 100.0, k0, s_min);
            assert!(k <= prev && k >= 0.0);
            prev = k;
        }
    }

    #[test]
    fn eq35_places_gradient_in_arm_joints() {
        let mu: SVector<f64, 11> =
            eq35_tertiary_velocity(10.0, &SVector::<f64, 7>::from_fn(|i, _| i as f64));
        assert_eq!(mu.fixed_rows::<4>(0).norm(), 0.0);
        assert_eq!(mu[4], 0.0);
        assert_eq!(mu[10], 60.0);
    }

    #[test]
    fn pinv_is_right_inverse_and_damped_is_bounded_at_singularity() {
        let j = Matrix2x3::new(1.0, 2.0, 0.5, 0.0, 1.0, -1.0);
        let w_inv = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 0.5));
        let p = damped_weighted_pinv(&j, &w_inv, 0.0).unwrap();
        assert!((j * p - nalgebra::Matrix2::identity()).norm() < 1e-12);
        let sing = Matrix2x3::new(1.0, 2.0, 0.5, 2.0, 4.0, 1.0);
        assert!(damped_weighted_pinv(&sing, &w_inv, 0.0).is_err());
        let pd = damped_weighted_pinv(&sing, &w_inv, 0.1).unwrap();
        assert!(pd.iter().all(|x| x.is_finite()) && pd.norm() < 100.0);
    }

    #[test]
    fn pinv_derivative_matches_finite_difference() {
        let j = Matrix2x3::new(1.0, 2.0, 0.5, 0.0, 1.0, -1.0);
        let jd = Matrix2x3::new(0.3, -0.1, 0.2, 0.5, 0.0, 0.4);
        let w_inv = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 0.5));
        for k_d in [0.0, 0.05] {
            let (p, pd) = damped_weighted_pinv_and_derivative(&j, &jd, &w_inv, k_d).unwrap();
            let h = 1e-7;
            let p2 = damped_weighted_pinv(&(j + jd * h), &w_inv, k_d).unwrap();
            assert!(((p2 - p) / h - pd).norm() < 1e-5);
        }
    }

    #[test]
    fn min_singular_value_of_diagonal() {
        let mut j = SMatrix::<f64, 3, 7>::zeros();
        j[(0, 0)] = 2.0;
        j[(1, 3)] = 0.5;
        j[(2, 6)] = 1.0;
        assert!((min_singular_value_3xn(&j) - 0.5).abs() < 1e-12);
    }
}
