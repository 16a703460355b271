//! Coriolis matrices from a mass matrix by Christoffel symbols (used by the haptic devices,
//! whose `M(q)` is known in closed form).

use nalgebra::{SMatrix, SVector};

/// `C_kj = Σ_i Γ_kji q̇_i`, `Γ_kji = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`, from
/// `dm[i] = ∂M/∂q_i`. With this `C`, `Ṁ − 2C` is skew-symmetric (eq. (5)).
pub fn christoffel_coriolis<const N: usize>(
    dm: &[SMatrix<f64, N, N>; N],
    qd: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    SMatrix::<f64, N, N>::from_fn(|k, j| {
        let mut s = 0.0;
        for i in 0..N {
            s += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i];
        }
        s
    })
}
