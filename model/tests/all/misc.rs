//! Pseudoinverses, eq. (37), impedances (config parsing and the terms of (6)/(12)), the
//! impedance regressor, and the CLI report.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use tandem_model::*;

#[test]
fn weighted_and_damped_pinv() {
    let w = Wmm::default();
    let j = w.j1(&q_re0());
    let wdiag = SVector::<f64, 11>::from_fn(|i, _| 1.0 + i as f64);
    let winv = inverse_weight(&SMatrix::<f64, 11, 11>::from_diagonal(&wdiag)).unwrap();
    let jp = weighted_pinv(&j, &winv).unwrap();
    assert!((j * jp - Matrix3::identity()).amax() < 1e-10);
    // Weighted minimum norm: W-orthogonal to the null space.
    let n = null_projector(&j, &jp);
    let wm = SMatrix::<f64, 11, 11>::from_diagonal(&wdiag);
    assert!((n.transpose() * wm * jp).amax() < 1e-9);
    // Damped: J J† = A (A + k I)⁻¹ ≠ I, → I as k → 0.
    let jd = damped_pinv(&j, &winv, 0.1).unwrap();
    assert!((j * jd - Matrix3::identity()).amax() > 1e-3);
    let jd0 = damped_pinv(&j, &winv, 1e-12).unwrap();
    assert!((jd0 - jp).amax() < 1e-8);
    assert!(damped_pinv(&j, &winv, -1.0).is_none());
    assert!(damped_pinv(&j, &winv, f64::NAN).is_none());
}

#[test]
fn pinv_of_rank_deficient_is_none_but_damped_is_finite() {
    let j = SMatrix::<f64, 2, 3>::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0);
    assert!(pinv(&j).is_none());
    let jd = damped_pinv(&j, &Matrix3::identity(), 0.01).unwrap();
    assert!(jd.iter().all(|x| x.is_finite()));
    let nan = SMatrix::<f64, 2, 3>::from_element(f64::NAN);
    assert!(pinv(&nan).is_none());
    assert!(inverse_weight(&(-Matrix3::<f64>::identity())).is_none());
}

#[test]
fn singularity_damping_eq_37() {
    let (k0, smin) = (0.1, 0.1);
    assert_eq!(singularity_damping(0.2, smin, k0), 0.0);
    assert_eq!(singularity_damping(0.1, smin, k0), 0.0);
    assert!((singularity_damping(0.0, smin, k0) - k0).abs() < 1e-15);
    let mid = singularity_damping(0.05, smin, k0);
    assert!((mid - (k0 - k0 * (std::f64::consts::FRAC_PI_4).sin())).abs() < 1e-15);
    // Continuous at σ_min.
    assert!(singularity_damping(0.1 - 1e-9, smin, k0) < 1e-9);
}

#[test]
fn impedance_config_parsing() {
    let h: HumanImpedance<3> =
        serde_json::from_str(r#"{"m": 0.3, "d": [5, 6, 7], "k": 0}"#).unwrap();
    assert_eq!(h.m, [0.3; 3]);
    assert_eq!(h.d, [5.0, 6.0, 7.0]);
    let bad = serde_json::from_str::<HumanImpedance<3>>(r#"{"m": 0.3, "d": [5, 6], "k": 0}"#);
    let msg = bad.unwrap_err().to_string();
    assert!(
        msg.contains("'d'") && msg.contains("expected 1 or 3"),
        "{msg}"
    );
    let neg = serde_json::from_str::<EnvironmentImpedance<3>>(r#"{"m": 0, "d": 1, "k": -5}"#);
    assert!(neg.unwrap_err().to_string().contains("'k'"));
    let unknown =
        serde_json::from_str::<EnvironmentImpedance<2>>(r#"{"m": 0, "d": 1, "k": 5, "x": 1}"#);
    assert!(unknown.is_err());
}

#[test]
fn impedance_terms_and_regressor_agree() {
    // WMM with the environment, eq. (12).
    let w = Wmm::default();
    let q = q_re0() + SVector::<f64, 10>::from_fn(|i, _| 0.1 * (i as f64).sin());
    let va = SVector::<f64, 11>::from_fn(|i, _| 0.3 * (i as f64 + 1.0).cos());
    let v = SVector::<f64, 11>::from_fn(|i, _| 0.2 * (i as f64 + 2.0).sin());
    let a = SVector::<f64, 11>::from_fn(|i, _| 0.5 - 0.1 * i as f64);
    let env = EnvironmentImpedance::<3> {
        m: [1.0, 2.0, 3.0],
        d: [10.0, 20.0, 30.0],
        k: [100.0, 200.0, 300.0],
    };
    let j = w.j1(&q);
    let jd = w.j1_dot(&q, &va);
    let dx = Vector3::new(0.01, -0.02, 0.005);
    let terms =
        env.mass_term(&j) * a + env.coriolis_term(&j, &jd) * v + env.stiffness_term(&j, &dx);
    let y = ImpedanceRegressor::<11, 3>::new(&j, &(jd * v), &v, &a, &dx);
    let (m, d, k) = env.diagonals();
    assert!((y.apply(&m, &d, &k) - terms).amax() < 1e-12);
    // Mass term keeps M_re + Jᵀ M_e J symmetric positive definite (property (4) preserved).
    let mc = w.mass_matrix(&q) + env.mass_term(&j);
    assert!(mc.symmetric_eigenvalues().min() > 0.0);
    // Force of the model itself.
    let f = env.force(&Vector3::new(1.0, 1.0, 1.0), &Vector3::zeros(), &dx);
    assert!((f - Vector3::new(1.0 + 1.0, 2.0 - 4.0, 3.0 + 1.5)).amax() < 1e-12);
}

#[test]
fn report_for_every_robot_and_errors() {
    let r = model_report("wmm", q_re0().as_slice()).unwrap();
    assert_eq!(r.position_jacobian.len(), 3);
    assert_eq!(r.position_jacobian[0].len(), 11);
    assert_eq!(r.manipulability_gradient.len(), 7);
    assert!((r.position[0] - 0.8435).abs() < 5e-4);
    assert!(r.manipulability > 0.0 && r.sigma_min > 0.0);
    // σ_min² is the smallest eigenvalue of J Jᵀ, so it is at most the geometric mean H^(1/3).
    assert!(r.sigma_min.powi(2) <= r.manipulability.cbrt() + 1e-12);
    let g = model_report("gen3", &[0.0, 0.5, 0.0, 1.5, 0.0, -0.5, 0.0]).unwrap();
    assert_eq!(g.position_jacobian[0].len(), 7);
    let p = model_report("phantom", &[0.1, 0.2, 0.3]).unwrap();
    assert_eq!(p.position_jacobian.len(), 3);
    let qz = model_report("quanser", &[1.0, 2.1]).unwrap();
    assert_eq!(qz.position.len(), 2);
    assert_eq!(qz.manipulability_gradient.len(), 2);
    let json = serde_json::to_string(&qz).unwrap();
    assert!(json.contains("\"sigma_min\""));

    let e = model_report("ur5", &[0.0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown robot 'ur5'; allowed: wmm, gen3, phantom, quanser"
    );
    let e = model_report("gen3", &[0.0; 6]).unwrap_err();
    assert_eq!(
        e,
        ModelError::WrongLength {
            robot: "gen3",
            expected: 7,
            got: 6
        }
    );
    assert!(e.to_string().contains("length 7"));
    assert_eq!(
        model_report("phantom", &[0.0, f64::NAN, 0.0]).unwrap_err(),
        ModelError::NonFinite { what: "q" }
    );
}

#[test]
fn inertial_parameters_round_trip() {
    let c = gen3_chain();
    for l in &c.links {
        let back = tandem_model::regressor::inertial_from_parameters(&l.parameters()).unwrap();
        assert!((back.com - l.com).amax() < 1e-15);
        assert!((back.inertia_com - l.inertia_com).amax() < 1e-15);
    }
    assert!(
        tandem_model::regressor::inertial_from_parameters(&SVector::<f64, 10>::zeros()).is_none()
    );
}

#[test]
fn combined_model_property_5_holds_up_to_damping() {
    // Eq. (12): 𝓜̇ − 2𝓒 = skew − 2 Jᵀ D_e J.
    let w = Wmm::default();
    let env = EnvironmentImpedance::<3> {
        m: [1.0, 2.0, 3.0],
        d: [10.0, 20.0, 30.0],
        k: [100.0, 0.0, 50.0],
    };
    let q = q_re0() + SVector::<f64, 10>::from_fn(|i, _| 0.15 * (2.0 * i as f64).cos());
    let v = SVector::<f64, 11>::from_fn(|i, _| 0.4 * (i as f64 + 0.5).sin());
    let mc = |q: &SVector<f64, 10>| w.mass_matrix(q) + env.mass_term(&w.j1(q));
    let qd = w.q_dot(&q, &v);
    let h = 1e-6;
    let mdot = (mc(&(q + qd * h)) - mc(&(q - qd * h))) / (2.0 * h);
    let j = w.j1(&q);
    let cc = w.coriolis_matrix(&q, &v) + env.coriolis_term(&j, &w.j1_dot(&q, &v));
    let s = mdot - cc * 2.0;
    let sym = (s + s.transpose()) * 0.5;
    let d = SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::from_column_slice(&env.d));
    let expect = -(j.transpose() * d * j) * 2.0;
    assert!((sym - expect).amax() < 1e-6, "{}", (sym - expect).amax());
    assert!(expect.amax() > 1.0, "damping term is not negligible here");
}
