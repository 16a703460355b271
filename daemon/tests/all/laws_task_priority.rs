//! Task-priority properties (8)–(11) of the supplementary, and the analytic derivative of (30),
//! on random full-rank J_1re (3×11) and J_2re = [J_p, 0] (2×11).

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use tandem_daemon::laws::singularity::{eq37_damping, min_singular_value_3xn};
use tandem_daemon::laws::task_priority::{
    eq29_joint_velocity, eq30_required_joint_motion, TaskPriorityTerms,
};

type J1 = SMatrix<f64, 3, 11>;
type J2 = SMatrix<f64, 2, 11>;

fn mats() -> impl Strategy<Value = (J1, J2, SVector<f64, 11>)> {
    (
        prop::collection::vec(-1.0..1.0f64, 33),
        prop::collection::vec(-1.0..1.0f64, 8),
        prop::collection::vec(0.2..5.0f64, 11),
    )
        .prop_map(|(a, b, w)| {
            let j1 = J1::from_column_slice(&a);
            let mut j2 = J2::zeros();
            for c in 0..4 {
                for r in 0..2 {
                    j2[(r, c)] = b[c * 2 + r];
                }
            }
            (j1, j2, SVector::from_column_slice(&w))
        })
}

fn well_conditioned(j1: &J1, j2: &J2) -> bool {
    let s1 = (j1 * j1.transpose()).symmetric_eigenvalues().min();
    let s2 = (j2 * j2.transpose()).symmetric_eigenvalues().min();
    s1 > 1e-2 && s2 > 1e-2
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    #[test]
    fn supplementary_properties_8_to_11((j1, j2, w) in mats()) {
        prop_assume!(well_conditioned(&j1, &j2));
        let w_inv = SMatrix::<f64, 11, 11>::from_diagonal(&w);
        let Ok(t) = TaskPriorityTerms::new(&j1, &SMatrix::zeros(), &j2, &SMatrix::zeros(), &w_inv, 0.0) else {
            return Err(TestCaseError::reject("J2 N1 rank-deficient"));
        };
        let m = j2 * t.n1;
        prop_assume!((m * m.transpose()).symmetric_eigenvalues().min() > 1e-4);
        let tol = 1e-8;
        // (8) J1 N1 = 0, J1 J1† = I
        prop_assert!((j1 * t.n1).norm() < tol);
        prop_assert!((j1 * t.j1_pinv - SMatrix::<f64, 3, 3>::identity()).norm() < tol);
        // (9) J2 N1 N2|1 = 0
        prop_assert!((j2 * t.n1 * t.n2_1).norm() < tol);
        // (10) N1 N2|1 N1 = N1 N2|1, N2|1 (J2 N1)† = 0
        prop_assert!((t.n1 * t.n2_1 * t.n1 - t.n1 * t.n2_1).norm() < tol);
        prop_assert!((t.n2_1 * t.j2n1_pinv).norm() < tol);
        // (11) N2|1 N2|1 = N2|1, N1 N2|1 J1† = 0
        prop_assert!((t.n2_1 * t.n2_1 - t.n2_1).norm() < tol);
        prop_assert!((t.n1 * t.n2_1 * t.j1_pinv).norm() < tol);
        // (32)–(34): premultiplying (30) recovers each task; the tertiary term is invisible to both
        let xe = SVector::<f64, 3>::new(0.1, -0.3, 0.2);
        let xm = SVector::<f64, 2>::new(0.5, 0.1);
        let mu = SVector::<f64, 11>::from_fn(|i, _| (i as f64 * 0.7).sin());
        let (v, _) = eq30_required_joint_motion(&t, &xe, &SVector::zeros(), &xm, &SVector::zeros(), &mu, &SVector::zeros());
        prop_assert!((j1 * v - xe).norm() < tol);
        prop_assert!((j2 * v - xm).norm() < tol);
        prop_assert!((v - eq29_joint_velocity(&t, &xe, &xm, &mu)).norm() < tol);
    }

    #[test]
    fn eq30_derivative_matches_finite_difference((j1, j2, w) in mats(), (j1d, j2d, _) in mats()) {
        prop_assume!(well_conditioned(&j1, &j2));
        let mut j2d = j2d;
        for c in 4..11 { j2d[(0, c)] = 0.0; j2d[(1, c)] = 0.0; }
        let w_inv = SMatrix::<f64, 11, 11>::from_diagonal(&w);
        for k_d in [0.0, 0.05] {
            let Ok(t) = TaskPriorityTerms::new(&j1, &j1d, &j2, &j2d, &w_inv, k_d) else {
                return Err(TestCaseError::reject("singular"));
            };
            let m = j2 * t.n1;
            prop_assume!((m * m.transpose()).symmetric_eigenvalues().min() > 1e-2);
            let xe = SVector::<f64, 3>::new(0.1, -0.3, 0.2);
            let xed = SVector::<f64, 3>::new(-0.5, 0.2, 0.4);
            let xm = SVector::<f64, 2>::new(0.5, 0.1);
            let xmd = SVector::<f64, 2>::new(0.1, -0.2);
            let mu = SVector::<f64, 11>::from_fn(|i, _| (i as f64 * 0.7).sin());
            let mud = SVector::<f64, 11>::from_fn(|i, _| (i as f64 * 0.3).cos());
            let (v, vd) = eq30_required_joint_motion(&t, &xe, &xed, &xm, &xmd, &mu, &mud);
            let h = 1e-6;
            let t2 = TaskPriorityTerms::new(&(j1 + j1d * h), &j1d, &(j2 + j2d * h), &j2d, &w_inv, k_d).unwrap();
            let (v2, _) = eq30_required_joint_motion(&t2, &(xe + xed * h), &xed, &(xm + xmd * h), &xmd, &(mu + mud * h), &mud);
            let fd = (v2 - v) / h;
            prop_assert!((fd - vd).norm() < 1e-3 * (1.0 + vd.norm()), "fd {} vs {}", fd, vd);
        }
    }
}

#[test]
fn damping_schedule_is_zero_away_from_singularity() {
    let mut j = SMatrix::<f64, 3, 7>::zeros();
    j[(0, 0)] = 1.0;
    j[(1, 1)] = 1.0;
    j[(2, 2)] = 0.05;
    let s = min_singular_value_3xn(&j);
    assert!((s - 0.05).abs() < 1e-12);
    let k = eq37_damping(s, 0.1, 0.1);
    assert!((k - (0.1 - 0.1 * (core::f64::consts::FRAC_PI_4).sin())).abs() < 1e-12);
    j[(2, 2)] = 0.5;
    assert_eq!(eq37_damping(min_singular_value_3xn(&j), 0.1, 0.1), 0.0);
}
