//! Manipulability of the arm for the singularity-avoidance task (35)–(37).

use nalgebra::{Matrix3, SMatrix, SVector};

use crate::chain::{Chain, ChainFrames};

/// `H = det(J Jᵀ)` of a 3×N position Jacobian — `w²` of Sec. III-C.
pub fn manipulability<const N: usize>(j: &SMatrix<f64, 3, N>) -> f64 {
    (j * j.transpose()).determinant()
}

/// Adjugate of a 3×3 matrix (`adj(A) = det(A) A⁻¹`, defined also when singular).
fn adjugate3(a: &Matrix3<f64>) -> Matrix3<f64> {
    let c = |r0: usize, r1: usize, c0: usize, c1: usize| {
        a[(r0, c0)] * a[(r1, c1)] - a[(r0, c1)] * a[(r1, c0)]
    };
    // Cofactor matrix transposed.
    Matrix3::new(
        c(1, 2, 1, 2),
        -c(0, 2, 1, 2),
        c(0, 1, 1, 2),
        -c(1, 2, 0, 2),
        c(0, 2, 0, 2),
        -c(0, 1, 0, 2),
        c(1, 2, 0, 1),
        -c(0, 2, 0, 1),
        c(0, 1, 0, 1),
    )
}

/// Eq. (35): `∇_i H = 2 det(J Jᵀ) tr[(∂J/∂q_i) J†]`, evaluated in the equivalent adjugate form
/// `2 tr[adj(J Jᵀ) (∂J/∂q_i) Jᵀ]`, which stays finite at singularities. `J` is the tool-point
/// position Jacobian of `chain`.
pub fn manipulability_gradient<const N: usize>(
    chain: &Chain<N>,
    fr: &ChainFrames<N>,
) -> SVector<f64, N> {
    let j = chain.position_jacobian(fr);
    let adj = adjugate3(&(j * j.transpose()));
    let adj_j = adj * j; // 3×N
    SVector::<f64, N>::from_fn(|i, _| {
        let dj = chain
            .jacobian_partial(fr, i)
            .fixed_rows::<3>(0)
            .into_owned();
        2.0 * dj.component_mul(&adj_j).sum()
    })
}

/// Smallest singular value of a 3×N Jacobian (`σ_ma` of (37)), from the eigenvalues of `J Jᵀ`.
pub fn min_singular_value<const N: usize>(j: &SMatrix<f64, 3, N>) -> f64 {
    let a = j * j.transpose();
    let eig = a.symmetric_eigenvalues();
    eig.min().max(0.0).sqrt()
}

/// `∇H` from the partials `∂J/∂q_i` of a 3×N Jacobian (adjugate form of eq. (35)).
pub fn gradient_from_partials3<const N: usize>(
    j: &SMatrix<f64, 3, N>,
    partials: &[SMatrix<f64, 3, N>; N],
) -> SVector<f64, N> {
    let adj_j = adjugate3(&(j * j.transpose())) * j;
    SVector::<f64, N>::from_fn(|i, _| 2.0 * partials[i].component_mul(&adj_j).sum())
}

/// `∇H` from the partials of a 2×N Jacobian (adjugate form of eq. (35)).
pub fn gradient_from_partials2<const N: usize>(
    j: &SMatrix<f64, 2, N>,
    partials: &[SMatrix<f64, 2, N>; N],
) -> SVector<f64, N> {
    let a = j * j.transpose();
    let adj = nalgebra::Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]);
    let adj_j = adj * j;
    SVector::<f64, N>::from_fn(|i, _| 2.0 * partials[i].component_mul(&adj_j).sum())
}

/// `H = det(J Jᵀ)` of a 2×N Jacobian.
pub fn manipulability2<const N: usize>(j: &SMatrix<f64, 2, N>) -> f64 {
    (j * j.transpose()).determinant()
}

/// Smallest singular value of a 2×N Jacobian.
pub fn min_singular_value2<const N: usize>(j: &SMatrix<f64, 2, N>) -> f64 {
    (j * j.transpose())
        .symmetric_eigenvalues()
        .min()
        .max(0.0)
        .sqrt()
}
