//! The Gaussian damped least-squares inverse (27) (Ren et al. \[36\]).

use nalgebra::Matrix6;

/// Eq. (27): `Ĵ† = Σ_i σ_i/(σ_i² + λ_Gi²) ν_i μ_iᵀ`, `λ_Gi = λ_max exp(−(σ_i/ε)²)`, over the
/// non-null singular values (σ_i > 0). `None` on a non-finite input.
pub fn gaussian_dls(j: &Matrix6<f64>, lambda_max: f64, eps: f64) -> Option<Matrix6<f64>> {
    const N: usize = 6;
    if !j.iter().all(|x| x.is_finite()) || eps <= 0.0 {
        return None;
    }
    let svd = j.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut out = Matrix6::zeros();
    for i in 0..N {
        let s = svd.singular_values[i];
        if s <= 0.0 {
            continue;
        }
        let lg = lambda_max * (-(s / eps).powi(2)).exp();
        let w = s / (s * s + lg * lg);
        // ν_i = i-th right singular vector (row i of Vᵀ), μ_i = i-th left (column i of U)
        out += vt.row(i).transpose() * u.column(i).transpose() * w;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector6};

    fn blocks(a: Matrix3<f64>) -> Matrix6<f64> {
        let mut m = Matrix6::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        m
    }

    #[test]
    fn is_the_inverse_away_from_singularity_and_bounded_at_it() {
        let j = blocks(Matrix3::new(0.5, -0.2, 0.1, 0.3, 0.4, 0.0, 1.0, 1.0, 1.0));
        let inv = gaussian_dls(&j, 0.1, 0.05).unwrap();
        assert!((inv * j - Matrix6::identity()).amax() < 1e-6);
        // rank-deficient: finite and bounded (gain ≤ 1/(2 λ_G) near σ = λ_G)
        let s = blocks(Matrix3::new(1.0, 1.0, 0.0, 1e-4, 1e-4, 0.0, 0.0, 0.0, 1.0));
        let inv = gaussian_dls(&s, 0.1, 0.05).unwrap();
        assert!(
            inv.iter().all(|x| x.is_finite()) && inv.amax() < 10.0,
            "{inv}"
        );
        // λ_G vanishes for σ ≫ ε: σ = 0.5 ⇒ λ_G = 0.1 e^{-100}
        let d = Matrix6::from_diagonal(&Vector6::new(0.5, 1.0, 2.0, 1.0, 1.0, 1.0));
        let inv = gaussian_dls(&d, 0.1, 0.05).unwrap();
        assert!((inv[(0, 0)] - 2.0).abs() < 1e-12);
        // exactly at σ = ε the damping is λ_max/e
        let d = Matrix6::from_diagonal(&Vector6::new(0.05, 1.0, 1.0, 1.0, 1.0, 1.0));
        let inv = gaussian_dls(&d, 0.1, 0.05).unwrap();
        let lg = 0.1 * (-1.0f64).exp();
        assert!((inv[(0, 0)] - 0.05 / (0.05 * 0.05 + lg * lg)).abs() < 1e-9);
    }
}
