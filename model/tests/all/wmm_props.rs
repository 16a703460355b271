//! WMM: x_ee0, J_1re / J_2re / J̇_1re v against finite differences, M_re SPD, Ṁ_re − 2C_re skew,
//! regressor, forward dynamics, prescribed wheels, the task-priority identities of the
//! supplementary (8)–(11), and the platform-only model against robots.md's base dynamics.

use crate::common::*;
use nalgebra::{SMatrix, SVector, Vector3, Vector4};
use proptest::prelude::*;
use tandem_model::*;

const H: f64 = 1e-6;

fn wmm() -> Wmm {
    let mut w = Wmm::default();
    for (i, f) in w.friction.iter_mut().enumerate() {
        f.viscous = 0.05 + 0.02 * i as f64;
        f.coulomb = 0.2 + 0.05 * i as f64;
    }
    w
}

fn qre() -> impl Strategy<Value = [f64; 10]> {
    proptest::array::uniform10(-3.0f64..3.0)
}
fn vre() -> impl Strategy<Value = [f64; 11]> {
    proptest::array::uniform11(-2.0f64..2.0)
}

#[test]
fn ee_at_q_re0_matches_paper() {
    let w = Wmm::default();
    let x = w.ee_position(&q_re0());
    let paper = Vector3::new(0.8435, -0.0246, 0.4921);
    assert!((x - paper).amax() < 5e-4, "x_ee0 = {x}");
    assert_eq!(Wmm::mp_position(&q_re0()), nalgebra::Vector2::zeros());
}

#[test]
fn input_matrix_is_identity() {
    assert_eq!(Wmm::input_matrix(), SMatrix::<f64, 11, 11>::identity());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn j1_j2_and_j1dot_match_finite_differences(q in qre(), v in vre()) {
        let w = wmm();
        let (q, v) = (vec_of(q), vec_of(v));
        let qd = w.q_dot(&q, &v);
        let fd = central(|h| w.ee_position(&(q + qd * h)), H);
        prop_assert!(rel_err(&(w.j1(&q) * v), &fd) < 1e-6);
        let fd2 = central(|h| Wmm::mp_position(&(q + qd * h)), H);
        prop_assert!(rel_err(&(w.j2(&q) * v), &fd2) < 1e-6);
        let j1d_fd = central(|h| w.j1(&(q + qd * h)), H);
        prop_assert!(rel_err(&w.j1_dot(&q, &v), &j1d_fd) < 1e-6);
        prop_assert!(rel_err(&w.j1_dot_v(&q, &v), &(j1d_fd * v)) < 1e-5);
        let j2d_fd = central(|h| w.j2(&(q + qd * h)), H);
        prop_assert!(rel_err(&w.j2_dot(&q, &v), &j2d_fd) < 1e-6);
        // S_ere stacks S_q and the wheel rates.
        let s = w.s_ere(q[2]);
        prop_assert!(rel_err(&(s.fixed_rows::<10>(0) * v), &qd) < 1e-14);
        prop_assert!(rel_err(&(s.fixed_rows::<4>(10) * v), &v.fixed_rows::<4>(0).into_owned()) < 1e-14);
    }

    #[test]
    fn mass_matrix_spd_and_mdot_minus_2c_skew(q in qre(), v in vre(), x in vre()) {
        let w = wmm();
        let (q, v, x) = (vec_of(q), vec_of(v), vec_of(x));
        let m = w.mass_matrix(&q);
        prop_assert!(rel_err(&m, &m.transpose()) < 1e-12);
        prop_assert!(m.symmetric_eigenvalues().min() > 1e-6);
        let qd = w.q_dot(&q, &v);
        let mdot = central(|h| w.mass_matrix(&(q + qd * h)), H);
        let s = mdot - w.coriolis_matrix(&q, &v) * 2.0;
        prop_assert!(sym_part(&s).amax() < 1e-6 * mdot.amax().max(1.0));
        prop_assert!((x.transpose() * s * x)[0].abs() < 1e-6 * x.norm_squared());
    }

    #[test]
    fn inverse_dynamics_regressor_and_forward_dynamics_agree(
        q in qre(), v_act in vre(), v in vre(), a in vre(), f in proptest::array::uniform3(-20.0f64..20.0),
    ) {
        let w = wmm();
        let (q, v_act, v, a) = (vec_of(q), vec_of(v_act), vec_of(v), vec_of(a));
        let m = w.mass_matrix(&q);
        let c = w.coriolis_matrix(&q, &v_act);
        let g = w.gravity(&q);
        // Newton–Euler path vs matrices.
        let id = w.inverse_dynamics(&q, &v_act, &a);
        prop_assert!(rel_err(&id, &(m * a + c * v_act + g)) < 1e-9);
        // Regressor with the true parameters, reference ≠ actual velocity.
        let y = w.regressor(&q, &v_act, &v, &a).unwrap();
        let expect = m * a + c * v + g + w.friction_torque(&v_act, &v);
        prop_assert!(rel_err(&(y * w.parameters()), &expect) < 1e-9);
        // Forward dynamics inverts inverse dynamics, with a contact force.
        let f = Vector3::from_column_slice(&f);
        let tau = id + w.friction_torque(&v_act, &v_act) + w.j1(&q).transpose() * f;
        let back = w.forward_dynamics(&q, &v_act, &tau, &f).unwrap();
        prop_assert!(rel_err(&back, &a) < 1e-7);
        // Prescribed wheels: same accelerations, and the returned wheel torques are tau's.
        let tau_arm = tau.fixed_rows::<7>(4).into_owned();
        let wa = Vector4::from_column_slice(&a.as_slice()[0..4]);
        let (vd, tw) = w.forward_dynamics_prescribed_wheels(&q, &v_act, &wa, &tau_arm, &f).unwrap();
        prop_assert!(rel_err(&vd, &a) < 1e-7);
        prop_assert!(rel_err(&tw, &tau.fixed_rows::<4>(0).into_owned()) < 1e-7);
    }

    #[test]
    fn task_priority_identities(q in qre()) {
        // Supplementary (8)–(11) with the plain pseudoinverse.
        let w = Wmm::default();
        let q = vec_of(q);
        let j1 = w.j1(&q);
        let j2 = w.j2(&q);
        let j1p = pinv(&j1).unwrap();
        let n1 = null_projector(&j1, &j1p);
        let j2n1 = j2 * n1;
        let j2n1p = pinv(&j2n1).unwrap();
        let n21 = null_projector(&j2n1, &j2n1p);
        let tol = 1e-9;
        prop_assert!((j1 * n1).amax() < tol);
        prop_assert!((j1 * j1p - SMatrix::<f64, 3, 3>::identity()).amax() < tol);
        prop_assert!((j2 * n1 * n21).amax() < tol);
        prop_assert!((n1 * n21 * n1 - n1 * n21).amax() < tol);
        prop_assert!((n21 * j2n1p).amax() < tol);
        prop_assert!((n21 * n21 - n21).amax() < tol);
        prop_assert!((n1 * n21 * j1p).amax() < tol);
    }

    #[test]
    fn platform_model_matches_robots_md_up_to_gyroscopic_term(
        phi in -3.0f64..3.0, wheels in proptest::array::uniform4(-5.0f64..5.0),
        tau in proptest::array::uniform4(-3.0f64..3.0),
    ) {
        // Platform alone in wheel space, eq. (11): (Pᵀ M P + I_w I) ω̇ + Pᵀ M Ṗ ω = τ.
        let p = MecanumParams::default();
        let body = p.body_inertial();
        let mb = nalgebra::Matrix3::from_diagonal(&Vector3::new(body.mass, body.mass, body.inertia_com[(2, 2)]
            + body.mass * (body.com.x.powi(2) + body.com.y.powi(2))));
        let w = Vector4::from_column_slice(&wheels);
        let tau = Vector4::from_column_slice(&tau);
        let pm = p.p_matrix(phi);
        let qd = pm * w;
        let pd = p.p_dot(phi, qd.z);
        let mw = pm.transpose() * mb * pm + nalgebra::Matrix4::identity() * p.wheel_spin_inertia;
        let wd = mw.cholesky().unwrap().solve(&(tau - pm.transpose() * mb * pd * w));
        let qdd = pm * wd + pd * w;
        // robots.md form (CoM on the z axis here: chassis and wheels are symmetric).
        prop_assert!(body.com.x.abs() < 1e-12 && body.com.y.abs() < 1e-12);
        let rm = p.world_dynamics(body.mass, mb[(2, 2)], phi, &qd, &tau, &Vector3::zeros());
        let gyro = p.wheel_gyroscopic_force(&qd);
        let mprime = body.mass + 4.0 * p.wheel_spin_inertia / p.wheel_radius_m.powi(2);
        let iprime = mb[(2, 2)] + 4.0 * p.wheel_spin_inertia * p.l_sum().powi(2) / p.wheel_radius_m.powi(2);
        let corrected = rm - Vector3::new(gyro.x / mprime, gyro.y / mprime, gyro.z / iprime);
        prop_assert!((qdd - corrected).amax() < 1e-9, "{} vs {}", qdd, corrected);
    }

    #[test]
    fn mecanum_inverse_kinematics_inverts_forward(phi in -3.0f64..3.0, t in proptest::array::uniform3(-1.0f64..1.0)) {
        let p = MecanumParams::default();
        let qd = Vector3::from_column_slice(&t);
        let w = p.inverse_world(phi, &qd);
        prop_assert!((p.p_matrix(phi) * w - qd).amax() < 1e-12);
        // robots.md's explicit formulas.
        let b = frame_rot(phi).transpose() * qd;
        let (r, l) = (p.wheel_radius_m, p.l_sum());
        prop_assert!((w[0] - (b.x - b.y - l * b.z) / r).abs() < 1e-12);
        prop_assert!((w[3] - (b.x - b.y + l * b.z) / r).abs() < 1e-12);
    }
}

fn frame_rot(phi: f64) -> nalgebra::Matrix3<f64> {
    tandem_model::frame::rot_z(phi)
}

#[test]
fn mecanum_null_wheel_motion_does_not_move_platform() {
    let p = MecanumParams::default();
    let w = Vector4::new(1.0, 1.0, -1.0, -1.0);
    assert!((p.p_matrix(0.3) * w).amax() < 1e-12);
}

#[test]
fn wmm_regressor_shape() {
    let w = Wmm::default();
    let z = SVector::<f64, 11>::zeros();
    let y = w.regressor(&q_re0(), &z, &z, &z).unwrap();
    assert_eq!(y.ncols(), WMM_PARAMS);
    // Gravity only: G_re = Y θ with zero motion.
    assert!(rel_err(&(y * w.parameters()), &w.gravity(&q_re0())) < 1e-12);
    assert!(
        w.gravity(&q_re0()).fixed_rows::<4>(0).amax() < 1e-12,
        "planar base has no gravity load"
    );
}

#[test]
fn terms_equal_the_individual_functions() {
    let w = Wmm::default();
    let q = q_re0() + SVector::<f64, 10>::from_fn(|i, _| 0.2 * (i as f64).sin());
    let v = SVector::<f64, 11>::from_fn(|i, _| 0.3 * (i as f64).cos());
    let t = w.terms(&q, &v);
    assert_eq!(t.x_ee, w.ee_position(&q));
    assert!((t.j1 - w.j1(&q)).amax() < 1e-15);
    assert_eq!(t.j2, w.j2(&q));
    assert!((t.j1_dot - w.j1_dot(&q, &v)).amax() < 1e-15);
    assert!((t.j1_dot_v - w.j1_dot_v(&q, &v)).amax() < 1e-15);
    assert!((t.m - w.mass_matrix(&q)).amax() < 1e-12);
    assert!((t.c - w.coriolis_matrix(&q, &v)).amax() < 1e-12);
    assert!((t.g - w.gravity(&q)).amax() < 1e-12);
}
