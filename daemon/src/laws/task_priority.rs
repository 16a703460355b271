//! Task-priority redundancy resolution of the WMM, Sec. III-B: Eqs. (26)–(30) and the ρ_re
//! decomposition (31)–(34). EE motion (primary, J_1re) has priority over MP motion (secondary,
//! J_2re = [J_p, 0]); the rest of the redundancy serves the tertiary task μ2 (35).
//!
//! Dimensions: N1 = EE task (3), N2 = MP task (2), NV = WMM velocity inputs (4 wheels + 7 arm
//! joints = 11). All pseudoinverses are the weighted J† = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ with one W for the
//! whole WMM; (J_2re N_1re)† is the damped (36) with k_d from (37).

use nalgebra::{SMatrix, SVector};

use super::singularity::{damped_weighted_pinv, damped_weighted_pinv_and_derivative};
use super::LawError;

/// The weighted pseudoinverse J† = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ (paper, after (16)); `w_inv` = W⁻¹.
pub fn weighted_pinv<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    w_inv: &SMatrix<f64, C, C>,
) -> Result<SMatrix<f64, C, R>, LawError> {
    damped_weighted_pinv(j, w_inv, 0.0)
}

/// The projectors and pseudoinverses of (26)–(30), with their time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskPriorityTerms<const N1: usize, const N2: usize, const NV: usize> {
    /// J_1re† (NV×N1).
    pub j1_pinv: SMatrix<f64, NV, N1>,
    /// d/dt J_1re†.
    pub j1_pinv_dot: SMatrix<f64, NV, N1>,
    /// Eq. (26): N_1re = I − J_1re† J_1re.
    pub n1: SMatrix<f64, NV, NV>,
    /// d/dt N_1re.
    pub n1_dot: SMatrix<f64, NV, NV>,
    /// (J_2re N_1re)†, damped by k_d (36).
    pub j2n1_pinv: SMatrix<f64, NV, N2>,
    /// d/dt (J_2re N_1re)†.
    pub j2n1_pinv_dot: SMatrix<f64, NV, N2>,
    /// Eq. (28): N_2|1re = I − (J_2re N_1re)†(J_2re N_1re).
    pub n2_1: SMatrix<f64, NV, NV>,
    /// d/dt N_2|1re.
    pub n2_1_dot: SMatrix<f64, NV, NV>,
    /// J_2re J_1re† (N2×N1), the EE-force coupling matrix of (33)/(49).
    pub j2_j1pinv: SMatrix<f64, N2, N1>,
    /// d/dt (J_2re J_1re†).
    pub j2_j1pinv_dot: SMatrix<f64, N2, N1>,
}

impl<const N1: usize, const N2: usize, const NV: usize> TaskPriorityTerms<N1, N2, NV> {
    /// Computes every term from J_1re, J_2re, their derivatives, W⁻¹ and the damping k_d of
    /// (37) for (J_2re N_1re)†. k̇_d is neglected. Fails if J_1re is rank-deficient (the EE task
    /// is never damped) or if J_2re N_1re is rank-deficient with k_d = 0.
    pub fn new(
        j1: &SMatrix<f64, N1, NV>,
        j1_dot: &SMatrix<f64, N1, NV>,
        j2: &SMatrix<f64, N2, NV>,
        j2_dot: &SMatrix<f64, N2, NV>,
        w_inv: &SMatrix<f64, NV, NV>,
        k_d: f64,
    ) -> Result<Self, LawError> {
        let eye = SMatrix::<f64, NV, NV>::identity();
        let (j1_pinv, j1_pinv_dot) = damped_weighted_pinv_and_derivative(j1, j1_dot, w_inv, 0.0)?;
        let n1 = eye - j1_pinv * j1;
        let n1_dot = -(j1_pinv_dot * j1 + j1_pinv * j1_dot);
        let m = j2 * n1;
        let m_dot = j2_dot * n1 + j2 * n1_dot;
        let (j2n1_pinv, j2n1_pinv_dot) =
            damped_weighted_pinv_and_derivative(&m, &m_dot, w_inv, k_d)?;
        let n2_1 = eye - j2n1_pinv * m;
        let n2_1_dot = -(j2n1_pinv_dot * m + j2n1_pinv * m_dot);
        Ok(Self {
            j1_pinv,
            j1_pinv_dot,
            n1,
            n1_dot,
            j2n1_pinv,
            j2n1_pinv_dot,
            n2_1,
            n2_1_dot,
            j2_j1pinv: j2 * j1_pinv,
            j2_j1pinv_dot: j2_dot * j1_pinv + j2 * j1_pinv_dot,
        })
    }
}

/// Eq. (30): the WMM's required joint velocity
/// v_reʳ = J_1re† ẋ_eeʳ + N_1re (J_2re N_1re)† (ẋ_mpʳ − J_2re J_1re† ẋ_eeʳ) + N_1re N_2|1re μ2ʳ,
/// and its analytic derivative v̇_reʳ (product rule over every factor; the inputs' derivatives
/// ẍ_eeʳ, ẍ_mpʳ come from the teleop laws, μ̇2ʳ from the model's Hessian of H, or 0).
/// Returns (v_reʳ, v̇_reʳ).
#[allow(clippy::too_many_arguments)]
pub fn eq30_required_joint_motion<const N1: usize, const N2: usize, const NV: usize>(
    t: &TaskPriorityTerms<N1, N2, NV>,
    xdot_ee_r: &SVector<f64, N1>,
    xddot_ee_r: &SVector<f64, N1>,
    xdot_mp_r: &SVector<f64, N2>,
    xddot_mp_r: &SVector<f64, N2>,
    mu2_r: &SVector<f64, NV>,
    mu2_r_dot: &SVector<f64, NV>,
) -> (SVector<f64, NV>, SVector<f64, NV>) {
    // e = ẋ_mpʳ − J_2re J_1re† ẋ_eeʳ, the part of the MP command the EE motion does not provide
    let e = xdot_mp_r - t.j2_j1pinv * xdot_ee_r;
    let e_dot = xddot_mp_r - t.j2_j1pinv_dot * xdot_ee_r - t.j2_j1pinv * xddot_ee_r;
    let n12 = t.n1 * t.n2_1;
    let n12_dot = t.n1_dot * t.n2_1 + t.n1 * t.n2_1_dot;
    let v = t.j1_pinv * xdot_ee_r + t.n1 * (t.j2n1_pinv * e) + n12 * mu2_r;
    let v_dot = t.j1_pinv_dot * xdot_ee_r
        + t.j1_pinv * xddot_ee_r
        + t.n1_dot * (t.j2n1_pinv * e)
        + t.n1 * (t.j2n1_pinv_dot * e)
        + t.n1 * (t.j2n1_pinv * e_dot)
        + n12_dot * mu2_r
        + n12 * mu2_r_dot;
    (v, v_dot)
}

/// Eq. (29) (forward form, for checks): the joint velocity that realises the EE velocity ẋ_ee,
/// the MP velocity ẋ_mp and the tertiary μ2 — (30) with actual instead of required values.
pub fn eq29_joint_velocity<const N1: usize, const N2: usize, const NV: usize>(
    t: &TaskPriorityTerms<N1, N2, NV>,
    xdot_ee: &SVector<f64, N1>,
    xdot_mp: &SVector<f64, N2>,
    mu2: &SVector<f64, NV>,
) -> SVector<f64, NV> {
    t.j1_pinv * xdot_ee
        + t.n1 * (t.j2n1_pinv * (xdot_mp - t.j2_j1pinv * xdot_ee))
        + t.n1 * t.n2_1 * mu2
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn eq30_velocity_realises_both_tasks() {
        let mut s = 7u64;
        let j1 = SMatrix::<f64, 3, 11>::from_fn(|_, _| lcg(&mut s));
        let mut j2 = SMatrix::<f64, 2, 11>::zeros();
        for r in 0..2 {
            for c in 0..4 {
                j2[(r, c)] = lcg(&mut s);
            }
        }
        let w_inv =
            SMatrix::<f64, 11, 11>::from_diagonal(&SVector::from_fn(|i, _| 1.0 + 0.1 * i as f64));
        let t = TaskPriorityTerms::new(&j1, &SMatrix::zeros(), &j2, &SMatrix::zeros(), &w_inv, 0.0)
            .unwrap();
        let xe = SVector::<f64, 3>::new(0.1, -0.2, 0.3);
        let xm = SVector::<f64, 2>::new(0.4, 0.05);
        let mu = SVector::<f64, 11>::from_fn(|_, _| lcg(&mut s));
        let (v, _) = eq30_required_joint_motion(
            &t,
            &xe,
            &SVector::zeros(),
            &xm,
            &SVector::zeros(),
            &mu,
            &SVector::zeros(),
        );
        assert!((j1 * v - xe).norm() < 1e-10);
        assert!((j2 * v - xm).norm() < 1e-10);
    }
}
