//! Phantom Premium 1.5A and Quanser pantograph: J, J̇, ∇H vs finite differences; M SPD;
//! Ṁ − 2C skew; regressor; forward dynamics inverts the model.

use crate::common::*;
use nalgebra::{Matrix2, Matrix3, SMatrix, Vector2, Vector3};
use proptest::prelude::*;
use tandem_model::manip::{gradient_from_partials2, gradient_from_partials3, manipulability2};
use tandem_model::*;

const H: f64 = 1e-6;

fn phantom() -> Phantom {
    Phantom {
        friction: [
            Friction {
                viscous: 1e-3,
                coulomb: 2e-3,
            },
            Friction {
                viscous: 2e-3,
                coulomb: 3e-3,
            },
            Friction {
                viscous: 1.5e-3,
                coulomb: 1e-3,
            },
        ],
        ..Phantom::default()
    }
}

fn panto() -> Pantograph {
    Pantograph {
        friction: [
            Friction {
                viscous: 2e-3,
                coulomb: 5e-3,
            },
            Friction {
                viscous: 3e-3,
                coulomb: 4e-3,
            },
        ],
        ..Pantograph::default()
    }
}

/// Motor angles around the nominal "elbows out" pose (θ1 ≈ 60°, θ5 ≈ 120°).
fn th() -> impl Strategy<Value = [f64; 2]> {
    (0.6f64..1.6, 1.6f64..2.6).prop_map(|(a, b)| [a, b])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn phantom_kinematics(q in proptest::array::uniform3(-1.2f64..1.2), qd in proptest::array::uniform3(-2.0f64..2.0)) {
        let p = phantom();
        let (q, qd) = (Vector3::from_column_slice(&q), Vector3::from_column_slice(&qd));
        let fd = central(|h| p.position(&(q + qd * h)), H);
        prop_assert!(rel_err(&(p.jacobian(&q) * qd), &fd) < 1e-7);
        let jd = central(|h| p.jacobian(&(q + qd * h)), H);
        prop_assert!(rel_err(&p.jacobian_dot(&q, &qd), &jd) < 1e-7);
        let j = p.jacobian(&q);
        let parts: [Matrix3<f64>; 3] = std::array::from_fn(|k| p.jacobian_partial(&q, k));
        let g = gradient_from_partials3(&j, &parts);
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = 1.0;
            let hf = |q: Vector3<f64>| manipulability(&p.jacobian(&q));
            let fd = (hf(q + e * H) - hf(q - e * H)) / (2.0 * H);
            prop_assert!((g[i] - fd).abs() < 1e-10 + 1e-5 * fd.abs());
        }
    }

    #[test]
    fn phantom_dynamics(q in proptest::array::uniform3(-1.2f64..1.2), qd in proptest::array::uniform3(-2.0f64..2.0),
                        v in proptest::array::uniform3(-2.0f64..2.0), a in proptest::array::uniform3(-5.0f64..5.0),
                        x in proptest::array::uniform3(-1.0f64..1.0)) {
        let p = phantom();
        let (q, qd, v, a, x) = (Vector3::from_column_slice(&q), Vector3::from_column_slice(&qd),
            Vector3::from_column_slice(&v), Vector3::from_column_slice(&a), Vector3::from_column_slice(&x));
        let m = p.mass_matrix(&q);
        prop_assert!(rel_err(&m, &m.transpose()) < 1e-14);
        prop_assert!(m.symmetric_eigenvalues().min() > 1e-6);
        let mdot = central(|h| p.mass_matrix(&(q + qd * h)), H);
        let s = mdot - p.coriolis_matrix(&q, &qd) * 2.0;
        prop_assert!(sym_part(&s).amax() < 1e-9);
        prop_assert!((x.transpose() * s * x)[0].abs() < 1e-9);
        let y = p.regressor(&q, &qd, &v, &a);
        let expect = m * a + p.coriolis_matrix(&q, &qd) * v + p.gravity_torque(&q) + p.friction_torque(&qd, &v);
        prop_assert!(rel_err(&(y * p.parameters()), &expect) < 1e-12);
        // Forward dynamics inverts (3) with an operator force.
        let f = Vector3::new(0.5, -1.0, 0.3);
        let tau = m * a + p.coriolis_matrix(&q, &qd) * qd + p.gravity_torque(&q) + p.friction_torque(&qd, &qd)
            - p.jacobian(&q).transpose() * f;
        let back = p.forward_dynamics(&q, &qd, &tau, &f).unwrap();
        prop_assert!(rel_err(&back, &a) < 1e-8);
    }

    #[test]
    fn pantograph_kinematics(t in th(), td in proptest::array::uniform2(-2.0f64..2.0)) {
        let p = panto();
        let (t, td) = (Vector2::from_column_slice(&t), Vector2::from_column_slice(&td));
        let k = p.kinematics(&t).unwrap();
        // Closure holds.
        prop_assert!(((k.p3 - k.p2).norm() - p.params.a2).abs() < 1e-12);
        prop_assert!(((k.p3 - k.p4).norm() - p.params.a3).abs() < 1e-12);
        prop_assert!(k.p3.y > k.p2.y.min(k.p4.y), "handle on the far side");
        let fd = central(|h| p.position(&(t + td * h)).unwrap(), H);
        prop_assert!(rel_err(&(k.jacobian * td), &fd) < 1e-6);
        let jd = central(|h| p.jacobian(&(t + td * h)).unwrap(), H);
        prop_assert!(rel_err(&p.jacobian_dot(&t, &td).unwrap(), &jd) < 1e-6);
        let parts = [p.jacobian_partial(&t, 0).unwrap(), p.jacobian_partial(&t, 1).unwrap()];
        let g = gradient_from_partials2(&k.jacobian, &parts);
        for i in 0..2 {
            let mut e = Vector2::zeros();
            e[i] = 1.0;
            let hf = |t: Vector2<f64>| manipulability2(&p.jacobian(&t).unwrap());
            let fd = (hf(t + e * H) - hf(t - e * H)) / (2.0 * H);
            prop_assert!((g[i] - fd).abs() < 1e-10 + 1e-5 * fd.abs());
        }
    }

    #[test]
    fn pantograph_dynamics(t in th(), td in proptest::array::uniform2(-2.0f64..2.0),
                           v in proptest::array::uniform2(-2.0f64..2.0), a in proptest::array::uniform2(-5.0f64..5.0)) {
        let p = panto();
        let (t, td, v, a) = (Vector2::from_column_slice(&t), Vector2::from_column_slice(&td),
            Vector2::from_column_slice(&v), Vector2::from_column_slice(&a));
        let m = p.mass_matrix(&t).unwrap();
        prop_assert!(m.symmetric_eigenvalues().min() > 0.0);
        let c = p.coriolis_matrix(&t, &td).unwrap();
        let mdot = central(|h| p.mass_matrix(&(t + td * h)).unwrap(), H);
        let s: Matrix2<f64> = mdot - c * 2.0;
        prop_assert!(sym_part(&s).amax() < 1e-8);
        // Kinetic energy of the lumped model: ½ θ̇ᵀ M θ̇ = ½ c1 θ̇1² + ½ c2 θ̇2² + ½ m_e |Ṗ3|².
        let l = p.params.lumped();
        let ke = 0.5 * (td.transpose() * m * td)[0];
        let p3d = p.jacobian(&t).unwrap() * td;
        prop_assert!((ke - 0.5 * (l[0] * td[0].powi(2) + l[1] * td[1].powi(2) + l[2] * p3d.norm_squared())).abs() < 1e-12);
        let y = p.regressor(&t, &td, &v, &a).unwrap();
        let expect = m * a + c * v + p.friction_torque(&td, &v);
        prop_assert!(rel_err(&(y * p.parameters()), &expect) < 1e-12);
        let f = Vector2::new(1.0, -0.5);
        let tau = m * a + c * td + p.friction_torque(&td, &td) - p.jacobian(&t).unwrap().transpose() * f;
        let back = p.forward_dynamics(&t, &td, &tau, &f).unwrap();
        prop_assert!(rel_err(&back, &a) < 1e-8);
    }
}

#[test]
fn pantograph_nominal_pose_and_errors() {
    let p = Pantograph::default();
    let t = Vector2::new(
        std::f64::consts::FRAC_PI_3,
        2.0 * std::f64::consts::FRAC_PI_3,
    );
    let x = p.position(&t).unwrap();
    // Symmetric pose: handle midway between the motors, above the elbows.
    assert!((x.x + p.params.a5 / 2.0).abs() < 1e-12);
    assert!(x.y > 0.25 && x.y < 0.35, "{x}");
    // With the default links every motor pose closes (a1 + a4 + a5 < a2 + a3); short distal
    // links pointing apart cannot.
    let mut short = p;
    short.params.a2 = 0.1;
    short.params.a3 = 0.1;
    assert_eq!(
        short.position(&Vector2::new(0.0, std::f64::consts::PI)),
        Err(ModelError::NotAssemblable)
    );
}

#[test]
fn phantom_home_pose() {
    // At q = 0 the handle is at the workspace centre.
    let p = Phantom::default();
    assert!(p.position(&Vector3::zeros()).norm() < 1e-12);
    let _ = SMatrix::<f64, 3, 3>::identity();
}

/// The Phantom's drives (Maxon RE 25 118743 data sheet): armature N² J_rotor on M's diagonal,
/// at every pose, and the residual friction k_t I_0 N, both derived from the sheet's figures.
#[test]
fn phantom_drive_armature_and_friction_follow_the_motor_data() {
    let j_rotor = 10.3e-3 * 1e-4; // 10.3 g·cm²
    let kt_i0 = 23.4e-3 * 26.3e-3; // N·m/A × A
    let a = phantom_armature();
    let f = phantom_drive_friction();
    for (i, n) in [13.3, 11.2, 11.2].into_iter().enumerate() {
        assert!(
            (a[i] - n * n * j_rotor).abs() < 1e-15,
            "armature {i}: {}",
            a[i]
        );
        assert!((f[i].coulomb - n * kt_i0).abs() < 1e-15, "friction {i}");
        assert_eq!(f[i].viscous, 0.0);
    }
    assert!((a[0] - 1.822e-4).abs() < 1e-7 && (a[1] - 1.292e-4).abs() < 1e-7);
    assert!((f[0].coulomb - 8.19e-3).abs() < 1e-5 && (f[1].coulomb - 6.89e-3).abs() < 1e-5);
    let bare = Phantom {
        params: PhantomParams {
            armature: [0.0; 3],
            ..PhantomParams::default()
        },
        ..Phantom::default()
    };
    let built = Phantom::as_built();
    assert_eq!(built.friction, f);
    for q in [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.4, 0.9, -0.3),
        Vector3::new(-0.8, 0.2, 0.7),
    ] {
        let d = built.mass_matrix(&q) - bare.mass_matrix(&q);
        assert!(
            (d - Matrix3::from_diagonal(&Vector3::from(a))).norm() < 1e-15,
            "{d}"
        );
        // the rotors add inertia, not gravity
        assert_eq!(built.gravity_torque(&q), bare.gravity_torque(&q));
    }
}
