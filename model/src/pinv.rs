//! Pseudoinverses and null-space projectors for the task-priority scheme (26)–(30), (36)–(37).
//!
//! All functions take `W⁻¹` (symmetric positive definite, usually a constant diagonal that the
//! caller inverts once, see [`inverse_weight`]) and return `None` instead of panicking when the
//! matrix to invert is singular or the input is not finite.

use nalgebra::{Cholesky, SMatrix};

/// `W⁻¹` for a symmetric positive-definite weight `W`; `None` if `W` is not SPD.
pub fn inverse_weight<const C: usize>(w: &SMatrix<f64, C, C>) -> Option<SMatrix<f64, C, C>> {
    Cholesky::new(*w).map(|c| c.inverse())
}

/// Weighted pseudoinverse `J† = W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹` (the paper's definition after (16)).
pub fn weighted_pinv<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
) -> Option<SMatrix<f64, C, R>> {
    damped_pinv(j, w_inv, 0.0)
}

/// Eq. (36): damped weighted pseudoinverse `J† = W⁻¹ Jᵀ (J W⁻¹ Jᵀ + k_d I)⁻¹`.
pub fn damped_pinv<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
    k_d: f64,
) -> Option<SMatrix<f64, C, R>> {
    if !k_d.is_finite() || k_d < 0.0 {
        return None;
    }
    let wjt = w_inv * j.transpose();
    let a = j * wjt + SMatrix::<f64, R, R>::identity() * k_d;
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Reject numerically rank-deficient J W⁻¹ Jᵀ (relative pivot test) rather than returning
    // huge entries.
    let scale = a.diagonal().amax();
    let chol = Cholesky::new(a)?;
    let l = chol.l_dirty();
    let min_pivot = (0..R).map(|i| l[(i, i)]).fold(f64::INFINITY, f64::min);
    if scale <= 0.0 || min_pivot * min_pivot <= 1e-14 * scale {
        return None;
    }
    Some(wjt * chol.inverse())
}

/// Plain (Moore–Penrose, full row rank) pseudoinverse `Jᵀ (J Jᵀ)⁻¹`.
pub fn pinv<const R: usize, const C: usize>(j: &SMatrix<f64, R, C>) -> Option<SMatrix<f64, C, R>> {
    weighted_pinv(j, &SMatrix::<f64, C, C>::identity())
}

/// Null-space projector `N = I − J† J` (eq. (26)'s `N_1re`, eq. (28)'s `N_2|1re`).
pub fn null_projector<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    j_pinv: &SMatrix<f64, C, R>,
) -> SMatrix<f64, C, C> {
    SMatrix::<f64, C, C>::identity() - j_pinv * j
}

/// Eq. (37): damping `k_d = k₀ (1 − sin(π/2 · σ/σ_min))` below `σ_min`, else 0.
pub fn singularity_damping(sigma: f64, sigma_min: f64, k0: f64) -> f64 {
    if sigma < sigma_min && sigma_min > 0.0 {
        let s = (sigma / sigma_min).max(0.0);
        k0 - k0 * (std::f64::consts::FRAC_PI_2 * s).sin()
    } else {
        0.0
    }
}
