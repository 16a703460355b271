//! Property tests of the generic chain on the Gen3: Jacobians, J̇, ∂J/∂q, ∇H against central
//! differences; M SPD; Ṁ − 2C skew; CRBA vs Newton–Euler; regressor vs RNEA; FD inverts RNEA;
//! moving-base RNEA vs the WMM's unified chain; DH vs URDF FK.

use crate::common::*;
use nalgebra::{SMatrix, SVector, Vector3};
use proptest::prelude::*;
use tandem_model::frame::rot_z;
use tandem_model::*;

const H: f64 = 1e-6;

fn arm() -> Chain<7> {
    let mut c = gen3_chain();
    for (i, f) in c.friction.iter_mut().enumerate() {
        f.viscous = 0.1 + 0.05 * i as f64;
        f.coulomb = 0.3 + 0.1 * i as f64;
    }
    c
}

fn q7() -> impl Strategy<Value = [f64; 7]> {
    proptest::array::uniform7(-3.0f64..3.0)
}
fn v7() -> impl Strategy<Value = [f64; 7]> {
    proptest::array::uniform7(-2.0f64..2.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_matches_finite_differences(q in q7(), dq in v7()) {
        let c = arm();
        let (q, dq) = (vec_of(q), vec_of(dq));
        let fr = c.frames(&q);
        let j = c.jacobian(&fr);
        let fd = central(|h| c.tool_position(&(q + dq * h)), H);
        prop_assert!(rel_err(&(j.fixed_rows::<3>(0) * dq), &fd) < 1e-6);
        // Angular part: R(q + h dq) Rᵀ ≈ I + h [ω]×.
        let r0 = fr.tool_rot;
        let dr = central(|h| c.frames(&(q + dq * h)).tool_rot, H) * r0.transpose();
        let w = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
        prop_assert!(rel_err(&(j.fixed_rows::<3>(3) * dq), &w) < 1e-6);
    }

    #[test]
    fn jdot_and_partials_match_finite_differences(q in q7(), qd in v7()) {
        let c = arm();
        let (q, qd) = (vec_of(q), vec_of(qd));
        let fr = c.frames(&q);
        let jd = c.jacobian_dot(&fr, &qd);
        let fd = central(|h| c.jacobian(&c.frames(&(q + qd * h))), H);
        prop_assert!(rel_err(&jd, &fd) < 1e-6);
        for k in 0..7 {
            let mut e = SVector::<f64, 7>::zeros();
            e[k] = 1.0;
            let fdk = central(|h| c.jacobian(&c.frames(&(q + e * h))), H);
            prop_assert!(rel_err(&c.jacobian_partial(&fr, k), &fdk) < 1e-6);
        }
        let jdqd = c.jacobian_dot_times_qd(&fr, &qd);
        prop_assert!(rel_err(&jdqd, &(fd * qd)) < 1e-5);
    }

    #[test]
    fn manipulability_gradient_matches_finite_differences(q in q7()) {
        let c = arm();
        let q = vec_of(q);
        let fr = c.frames(&q);
        let g = manipulability_gradient(&c, &fr);
        let hval = |q: &SVector<f64, 7>| manipulability(&c.position_jacobian(&c.frames(q)));
        for i in 0..7 {
            let mut e = SVector::<f64, 7>::zeros();
            e[i] = 1.0;
            let fd = (hval(&(q + e * H)) - hval(&(q - e * H))) / (2.0 * H);
            prop_assert!((g[i] - fd).abs() < 1e-7 + 1e-5 * fd.abs(), "i={} {} {}", i, g[i], fd);
        }
        // Eq. (35) as printed, where J is well conditioned: 2 det(JJᵀ) tr(∂J_i J†).
        let j = c.position_jacobian(&fr);
        if min_singular_value(&j) > 0.05 {
            let jp = pinv(&j).unwrap();
            for i in 0..7 {
                let dj = c.jacobian_partial(&fr, i).fixed_rows::<3>(0).into_owned();
                let printed = 2.0 * manipulability(&j) * (dj * jp).trace();
                prop_assert!((g[i] - printed).abs() < 1e-9 + 1e-7 * printed.abs());
            }
        }
    }

    #[test]
    fn mass_matrix_spd_and_matches_newton_euler(q in q7()) {
        let c = arm();
        let q = vec_of(q);
        let fr = c.frames(&q);
        let m = c.mass_matrix(&fr);
        prop_assert!(rel_err(&m, &m.transpose()) < 1e-12);
        prop_assert!(m.symmetric_eigenvalues().min() > 1e-6);
        let zero = SVector::<f64, 7>::zeros();
        for k in 0..7 {
            let mut e = SVector::<f64, 7>::zeros();
            e[k] = 1.0;
            let col = c.modified_rnea(&fr, &zero, &zero, &e, &BaseMotion::default(), false);
            prop_assert!(rel_err(&col, &m.column(k).into_owned()) < 1e-10);
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew(q in q7(), qd in v7(), x in v7()) {
        let c = arm();
        let (q, qd, x) = (vec_of(q), vec_of(qd), vec_of(x));
        let fr = c.frames(&q);
        let cm = c.coriolis_matrix(&fr, &qd);
        let mdot = central(|h| c.mass_matrix(&c.frames(&(q + qd * h))), H);
        let s = mdot - cm * 2.0;
        prop_assert!(sym_part(&s).amax() < 1e-6 * mdot.amax().max(1.0));
        prop_assert!((x.transpose() * s * x)[0].abs() < 1e-6 * x.norm_squared());
        // C q̇ + G is the Newton–Euler bias.
        let zero = SVector::<f64, 7>::zeros();
        let bias = c.rnea(&q, &qd, &zero, &BaseMotion::default());
        prop_assert!(rel_err(&(cm * qd + c.gravity_torque(&fr)), &bias) < 1e-10);
    }

    #[test]
    fn regressor_reproduces_dynamics(q in q7(), qd in v7(), v in v7(), a in v7()) {
        let c = arm();
        let (q, qd, v, a) = (vec_of(q), vec_of(qd), vec_of(v), vec_of(a));
        let fr = c.frames(&q);
        let mut y = SMatrix::<f64, 7, GEN3_PARAMS>::zeros();
        c.regressor_into(&fr, &qd, &v, &a, &mut y, 0).unwrap();
        let mut th = SVector::<f64, GEN3_PARAMS>::zeros();
        c.parameters_into(&mut th, 0).unwrap();
        let expect = c.mass_matrix(&fr) * a
            + c.coriolis_matrix(&fr, &qd) * v
            + c.gravity_torque(&fr)
            + c.friction_torque(&qd, &v);
        prop_assert!(rel_err(&(y * th), &expect) < 1e-10);
        // With v = q̇, a = q̈ it is inverse dynamics (plus friction).
        c.regressor_into(&fr, &qd, &qd, &a, &mut y, 0).unwrap();
        let tau = c.rnea(&q, &qd, &a, &BaseMotion::default()) + c.friction_torque(&qd, &qd);
        prop_assert!(rel_err(&(y * th), &tau) < 1e-10);
    }

    #[test]
    fn forward_dynamics_inverts_rnea(q in q7(), qd in v7(), qdd in v7()) {
        let c = arm();
        let (q, qd, qdd) = (vec_of(q), vec_of(qd), vec_of(qdd));
        let tau = c.rnea(&q, &qd, &qdd, &BaseMotion::default()) + c.friction_torque(&qd, &qd);
        let back = c.forward_dynamics(&q, &qd, &tau).unwrap();
        prop_assert!(rel_err(&back, &qdd) < 1e-8);
    }

    #[test]
    fn moving_base_rnea_matches_unified_wmm_chain(
        q in q7(), qd in v7(), qdd in v7(),
        base in proptest::array::uniform7(-1.0f64..1.0),
    ) {
        let w = Wmm::default();
        let c = gen3_chain();
        let (q, qd, qdd) = (vec_of(q), vec_of(qd), vec_of(qdd));
        let [x, y, phi, vx, vy, wz, az] = base;
        let (ax, ay) = (0.7 * vx - 0.3, 0.2 - vy);
        let mut qu = SVector::<f64, 10>::zeros();
        let mut qdu = SVector::<f64, 10>::zeros();
        let mut qddu = SVector::<f64, 10>::zeros();
        qu.fixed_rows_mut::<3>(0).copy_from(&Vector3::new(x, y, phi));
        qdu.fixed_rows_mut::<3>(0).copy_from(&Vector3::new(vx, vy, wz));
        qddu.fixed_rows_mut::<3>(0).copy_from(&Vector3::new(ax, ay, az));
        qu.fixed_rows_mut::<7>(3).copy_from(&q);
        qdu.fixed_rows_mut::<7>(3).copy_from(&qd);
        qddu.fixed_rows_mut::<7>(3).copy_from(&qdd);
        let tau_u = w.chain.rnea(&qu, &qdu, &qddu, &BaseMotion::default());
        // Same motion seen from the arm base frame.
        let rt = rot_z(phi).transpose();
        let m = Vector3::new(tandem_model::wmm::WMM_ARM_MOUNT_X_M, 0.0, 0.0);
        let om = Vector3::new(0.0, 0.0, wz);
        let al = Vector3::new(0.0, 0.0, az);
        let bm = BaseMotion {
            omega: om,
            vel: rt * Vector3::new(vx, vy, 0.0) + om.cross(&m),
            alpha: al,
            acc: rt * Vector3::new(ax, ay, 0.0) + al.cross(&m) + om.cross(&om.cross(&m)),
        };
        let tau = c.rnea(&q, &qd, &qdd, &bm);
        prop_assert!(rel_err(&tau, &tau_u.fixed_rows::<7>(3).into_owned()) < 1e-10);
        // The Gen3 regressor on the moving base agrees too.
        let fr = c.frames(&q);
        let mut y = SMatrix::<f64, 7, GEN3_PARAMS>::zeros();
        c.regressor_moving_base_into(&fr, &qd, &qd, &qdd, &bm, &mut y, 0).unwrap();
        let mut th = SVector::<f64, GEN3_PARAMS>::zeros();
        c.parameters_into(&mut th, 0).unwrap();
        prop_assert!(rel_err(&(y * th), &tau) < 1e-10);
    }

    #[test]
    fn dh_table_agrees_with_urdf_chain(q in q7()) {
        let c = gen3_chain();
        let q = vec_of(q);
        let t = gen3_dh_flange(&q);
        // Flange = tool frame minus the 0.120 m tool offset.
        let fr = c.frames(&q);
        let flange = fr.tool_pos - fr.tool_rot.column(2) * tandem_model::gen3::GEN3_TOOL_LENGTH_M;
        let p_dh = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        // The two sources round the link offsets differently (≤ 0.5 mm per offset).
        prop_assert!((flange - p_dh).norm() < 1.5e-3, "{} vs {}", flange, p_dh);
        let r_dh = t.fixed_view::<3, 3>(0, 0).into_owned();
        prop_assert!((fr.tool_rot - r_dh).amax() < 1e-9);
    }
}

#[test]
fn flange_at_zero_configuration() {
    let c = gen3_chain();
    let fr = c.frames(&SVector::<f64, 7>::zeros());
    let flange = fr.tool_pos - fr.tool_rot.column(2) * 0.120;
    assert!(
        (flange - Vector3::new(0.0, -0.0246, 1.187)).norm() < 1e-3,
        "{flange}"
    );
    let t = gen3_dh_flange(&SVector::<f64, 7>::zeros());
    assert!((t[(2, 3)] - 1.1873).abs() < 1e-9);
}

#[test]
fn regressor_rejects_too_small_output() {
    let c = gen3_chain();
    let fr = c.frames(&SVector::<f64, 7>::zeros());
    let z = SVector::<f64, 7>::zeros();
    let mut y = SMatrix::<f64, 7, 50>::zeros();
    assert!(matches!(
        c.regressor_into(&fr, &z, &z, &z, &mut y, 0),
        Err(ModelError::RegressorSize {
            needed: 84,
            got: 50
        })
    ));
}
