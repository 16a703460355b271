//! Seed 003's planar 3R arm and the dual-arm closed chain: J and J̇q̇ against finite
//! differences, M SPD, Ṁ − 2C skew, the dynamic and kinematic regressors reproducing the
//! dynamics and kinematics, the grasp geometry (closure at q_D(0), J_oᵀ𝓕ᵀ = 0, 𝓡 against
//! finite differences) and the paper's surfaces.

use crate::common::*;
use nalgebra::{SVector, Vector2, Vector3};
use proptest::prelude::*;
use tandem_model::dual_arm::{paper_lo, rot, PAPER_Q0};
use tandem_model::*;

const H: f64 = 1e-6;

fn arm() -> Planar3 {
    DualArm::paper().arms[0]
}

fn v3() -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(-3.0f64..3.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_and_jdot_match_finite_differences(q in v3(), qd in v3()) {
        let a = arm();
        let (q, qd) = (vec_of(q), vec_of(qd));
        let fd = central(|h| a.fk(&(q + qd * h)), H);
        prop_assert!(rel_err(&(a.jacobian(&q) * qd), &fd) < 1e-6);
        let jd = central(|h| a.jacobian(&(q + qd * h)) * qd, H);
        prop_assert!(rel_err(&a.jdot_qdot(&q, &qd), &jd) < 1e-5);
        // kinematic regressor (2): ẋ = Y_k θ_k
        let th = Vector3::from_column_slice(&a.l);
        let yk = (a.kin_regressor(&q, &qd) * th).fixed_rows::<2>(0).into_owned();
        let jq = (a.jacobian(&q) * qd).fixed_rows::<2>(0).into_owned();
        prop_assert!((yk - jq).amax() < 1e-12);
    }

    #[test]
    fn mass_spd_and_mdot_minus_2c_skew(q in v3(), qd in v3(), v in v3()) {
        let a = arm();
        let (q, qd, v) = (vec_of(q), vec_of(qd), vec_of(v));
        let m = a.mass_matrix(&q);
        prop_assert!((m - m.transpose()).amax() < 1e-12);
        prop_assert!(m.symmetric_eigenvalues().min() > 1e-4);
        let md = central(|h| a.mass_matrix(&(q + qd * h)), H);
        let n = md - a.coriolis_matrix(&q, &qd) * 2.0;
        prop_assert!(sym_part(&n).amax() < 1e-6);
        prop_assert!((v.transpose() * n * v)[0].abs() < 1e-6);
    }

    #[test]
    fn regressor_reproduces_the_dynamics(q in v3(), qd in v3(), v in v3(), acc in v3()) {
        let a = arm();
        let (q, qd, v, acc) = (vec_of(q), vec_of(qd), vec_of(v), vec_of(acc));
        let th = SVector::<f64, PLANAR3_PARAMS>::from_column_slice(&a.dyn_params());
        let lhs = a.mass_matrix(&q) * acc + a.coriolis_matrix(&q, &qd) * v;
        prop_assert!(rel_err(&(a.regressor(&q, &qd, &v, &acc) * th), &lhs) < 1e-9);
    }

    #[test]
    fn energy_rate_equals_power(q in v3(), qd in v3(), tau in v3()) {
        // d/dt ½ q̇ᵀ M q̇ = q̇ᵀ τ along the forward dynamics (no external force)
        let a = arm();
        let (q, qd, tau) = (vec_of(q), vec_of(qd), vec_of(tau));
        let qdd = a.forward_dynamics(&q, &qd, &tau, &Vector3::zeros()).unwrap();
        let e = |h: f64| {
            let (qh, vh) = (q + qd * h, qd + qdd * h);
            0.5 * (vh.transpose() * a.mass_matrix(&qh) * vh)[0]
        };
        let de = (e(H) - e(-H)) / (2.0 * H);
        prop_assert!((de - qd.dot(&tau)).abs() < 1e-5 * (1.0 + qd.dot(&tau).abs()));
    }

    #[test]
    fn ik_inverts_fk(q in proptest::array::uniform3(0.2f64..2.8)) {
        let a = arm();
        let q = vec_of(q);
        let x = a.fk(&q);
        let back = a.ik(&x, q[1].signum()).unwrap();
        prop_assert!((a.fk(&back) - x).amax() < 1e-9);
    }

    #[test]
    fn grasp_matrix_and_tip_map_match_finite_differences(x in v3(), xd in v3()) {
        let d = DualArm::paper();
        let (x, xd) = (vec_of(x), vec_of(xd));
        let jo = DualArm::grasp_matrix(x[2], &d.r);
        for i in 0..2 {
            let fd = central(|h| d.grasp_pose(&(x + xd * h), i), H);
            prop_assert!(rel_err(&(jo.fixed_rows::<3>(3 * i) * xd), &fd) < 1e-6);
            let jd = central(|h| DualArm::grasp_matrix(x[2] + xd[2] * h, &d.r) * xd, H);
            prop_assert!((d.grasp_dot_xo(&x, &xd) - jd).amax() < 1e-5);
        }
        // ẋ_o = 𝓡 ẋ_t
        let xt = d.tip_pose(&x);
        let xt_dot = central(|h| d.tip_pose(&(x + xd * h)), H);
        prop_assert!(rel_err(&(DualArm::tip_map(xt[2], &d.r[2]) * xt_dot), &xd) < 1e-6);
        // internal direction: J_oᵀ 𝓕ᵀ = 0, 𝓕𝓕ᵀ = 1
        let p1 = d.grasp_pose(&x, 0).fixed_rows::<2>(0).into_owned();
        let p2 = d.grasp_pose(&x, 1).fixed_rows::<2>(0).into_owned();
        let f = DualArm::internal_direction(&p1, &p2);
        prop_assert!((jo.transpose() * f).amax() < 1e-12);
        prop_assert!((f.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn paper_chain_closes_at_q0_with_tip_at_paper_position() {
    let d = DualArm::paper();
    assert!(d.residual(&PAPER_Q0).amax() < 1e-12);
    let x1 = d.flange_poses(&PAPER_Q0)[0];
    let tip = d.tip_pose(&d.object_from_flange1(&x1));
    assert!(
        (tip - Vector3::new(0.0, paper_lo(), 0.0)).amax() < 1e-12,
        "{tip}"
    );
    // r_oe1 + r_oe2 + r_ot = 0: the COM is the centroid of the three points (law (19))
    assert!((d.r[0] + d.r[1] + d.r[2]).amax() < 1e-12);
    // the flanges sit at the grasps
    for i in 0..2 {
        let x_o = d.object_from_flange1(&x1);
        let g = d.grasp_pose(&x_o, i);
        assert!((d.flange_poses(&PAPER_Q0)[i] - g).amax() < 1e-12);
    }
}

#[test]
fn paper_surfaces_touch_the_paper_trajectories() {
    let lo = paper_lo();
    // (73) at t = 0 and at its far end lies on the flat surface
    let flat = Surface::paper_flat();
    for (x, y) in [(0.0, lo + 0.03), (-0.16, lo + 0.08 + 0.03)] {
        let (depth, jt) = flat.contact(&Vector2::new(x, y + 1e-4));
        assert!((depth - 1e-4 / 1.25f64.sqrt()).abs() < 1e-9, "{depth}");
        assert!((jt - Vector2::new(-0.5, -1.0) / 1.25f64.sqrt()).amax() < 1e-12);
        assert_eq!(flat.contact(&Vector2::new(x, y - 1e-3)).0, 0.0);
    }
    // (75) lies on the cylinder, and the penalty (76) pushes the tip outwards (down)
    let cyl = Surface::paper_cylinder();
    for t in [0.0, 1.0, 2.3] {
        let s = 0.12 * std::f64::consts::PI * (0.2 * std::f64::consts::PI * t).sin();
        let p = Vector2::new(-0.4 * s.sin(), lo + 0.4 * (1.0 - s.cos()) + 0.03);
        assert!(cyl.contact(&p).0 < 1e-12);
        let f = cyl.penalty_force(&(p + rot(0.0, &Vector2::new(0.0, 1e-3))), 30000.0);
        assert!(
            f.y < 0.0 && f.norm() > 25.0 && f.norm() <= 30.0 + 1e-9,
            "{f}"
        );
    }
}
