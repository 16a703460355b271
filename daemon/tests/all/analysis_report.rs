//! The analyzer's verdicts on the shipped profiles, and its building blocks against the paper.

use tandem_daemon::analysis::delay_condition::{
    eq74_lhs, quartic_coefficients, side_verdict, AxisGains, BreveImpedance, FrequencyGrid,
    SideVerdict,
};
use tandem_daemon::analysis::{analyze, render_text, AnalysisInputs, Impedance, Sign};
use tandem_daemon::gains::Gains;
use tandem_daemon::laws::epsilon::critical_epsilon;

fn report(name: &str, inputs: &AnalysisInputs) -> tandem_daemon::analysis::StabilityReport {
    analyze(&Gains::from_profile_name(name).unwrap(), inputs).unwrap()
}

#[test]
fn table2_fails_and_shows_why() {
    let r = report("table2", &AnalysisInputs::default());
    assert!(!r.ok);
    let p = &r.subsystems[0].axes[0];
    let s = &r.subsystems[1].axes[0];
    // felt damping k_f⁻¹k_pΥ⁻¹(C⁻¹Λ + ε): 0.5·100·(0.096 − 1.2) = −55.2; 3·100·(0.064 − 1.3) = −370.8
    assert!((p.felt_damping_n_s_m - -55.2).abs() < 1e-9);
    assert!((s.felt_damping_n_s_m - -370.8).abs() < 1e-9);
    // net common mode with the default operator (D_h = 10): negative
    assert_eq!(p.common_mode.damping_sign, Sign::Negative);
    assert_eq!(s.common_mode.damping_sign, Sign::Negative);
    assert!(!p.common_mode.stable && !s.common_mode.stable);
    // felt mass k_f⁻¹k_pΥ⁻¹C⁻¹ = 1 kg and 6 kg
    assert!((p.felt_mass_kg - 1.0).abs() < 1e-12 && (s.felt_mass_kg - 6.0).abs() < 1e-12);
    // the delay-independent condition fails on both sides, in closed form and on the grid
    for a in [p, s] {
        assert_eq!(a.robot_side.verdict, SideVerdict::Fail);
        assert_eq!(a.operator_side.verdict, SideVerdict::Fail);
        assert!(a.robot_side.grid.min_lhs < 0.0 && a.operator_side.grid.min_lhs < 0.0);
        assert!(a.loop_gain_max > 1.0);
        assert!(!a.delay_condition_holds);
    }
    // robot side, free motion: b = Λ² + 2CΛε + C²ε(2+ε) = 23.04 − 576 − 2400
    assert!((p.robot_side.quartic.b - (23.04 - 576.0 - 2400.0)).abs() < 1e-9);
    // ε of (45) next to the configured one
    assert!((p.epsilon_eq45 - critical_epsilon(4.8, 50.0)).abs() < 1e-15);
    assert!((p.epsilon_eq45 - -1.2).abs() < 0.05 && (s.epsilon_eq45 - -1.3).abs() < 0.05);
    assert!((p.difference_mode_damping_ratio - 1.0).abs() < 0.05);
}

#[test]
fn stable_profile_passes_with_default_operator() {
    let r = report("stable", &AnalysisInputs::default());
    assert!(r.ok, "{}", render_text(&r));
    for sub in &r.subsystems {
        for a in &sub.axes {
            assert_eq!(a.common_mode.damping_sign, Sign::Positive);
            assert!(a.common_mode.damping_n_s_m > 10.0);
            assert!(a.delay_condition_holds);
            assert!(a.loop_gain_max < 1.0);
            // free-motion robot side: c = 0, so |A/B| → 1 only at DC
            assert_eq!(a.robot_side.verdict, SideVerdict::Marginal);
            assert_eq!(a.operator_side.verdict, SideVerdict::Strict);
            assert!(a.algebraic_loop_gain < 1.0);
        }
    }
    // net damping D_h + k_f⁻¹k_pΥ⁻¹C⁻¹Λ: 10 + 4.8 and 10 + 19.2
    assert!((r.subsystems[0].axes[0].common_mode.damping_n_s_m - 14.8).abs() < 1e-9);
    assert!((r.subsystems[1].axes[1].common_mode.damping_n_s_m - 29.2).abs() < 1e-9);
}

#[test]
fn stable_profile_positive_damping_for_any_operator_damping() {
    for d in [0.0, 5.0, 20.0] {
        let mut i = AnalysisInputs::default();
        i.operator1.damping_n_s_m = d;
        i.operator2.damping_n_s_m = d;
        let r = report("stable", &i);
        for sub in &r.subsystems {
            assert!(sub.axes.iter().all(|a| a.common_mode.damping_n_s_m > 0.0));
        }
    }
}

#[test]
fn contact_with_stiff_environment() {
    // EE in contact with a wall: m_e = 1 kg, d_e = 50 N·s/m, k_e = 5000 N/m.
    let inputs = AnalysisInputs {
        environment: Impedance {
            mass_kg: 1.0,
            damping_n_s_m: 50.0,
            stiffness_n_m: 5000.0,
        },
        ..AnalysisInputs::default()
    };
    let r = report("stable", &inputs);
    let p = &r.subsystems[0].axes[0];
    // common mode gains k_f⁻¹k_p D_e = 25 N·s/m and k_f⁻¹k_p K_e = 2500 N/m
    assert!((p.common_mode.damping_n_s_m - (14.8 + 25.0)).abs() < 1e-9);
    assert!((p.common_mode.stiffness_n_m - 2700.0).abs() < 1e-9);
    // robot side now has stiffness: the closed form and the grid agree on the verdict
    let v = p.robot_side.verdict;
    assert_ne!(v, SideVerdict::Marginal);
    assert_eq!(v == SideVerdict::Fail, p.robot_side.grid.min_lhs < 0.0);
    println!("{}", render_text(&r));
}

#[test]
fn coefficients_match_lhs_of_74_for_profile_cases() {
    let grid = FrequencyGrid::default();
    for name in ["table2", "stable"] {
        let r = report(name, &AnalysisInputs::default());
        for sub in &r.subsystems {
            for a in &sub.axes {
                for s in [&a.robot_side, &a.operator_side] {
                    for i in (0..grid.points).step_by(7) {
                        let w = grid.omega(i);
                        let lhs = eq74_lhs(&a.gains, &s.breve, w);
                        let q = &s.quartic;
                        let poly = q.a * w.powi(4) + q.b * w * w + q.c;
                        assert!(
                            (lhs - poly).abs() <= 1e-9 * (1.0 + lhs.abs()),
                            "{lhs} {poly}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn mp_side_of_77_is_marginal_iff_b_nonnegative() {
    let g = AxisGains {
        k_p: 3.0,
        k_f: 1.0,
        lambda_per_s: 3.2,
        upsilon_s_per_kg: 0.01,
        epsilon: 0.0,
        bandwidth_rad_s: 50.0,
    };
    let zero = BreveImpedance {
        m: 0.0,
        d: 0.0,
        k: 0.0,
    };
    let q = quartic_coefficients(&g, &zero);
    assert_eq!((q.a, q.c), (1.0, 0.0));
    assert!((q.b - 3.2 * 3.2).abs() < 1e-12);
    assert_eq!(side_verdict(&q), SideVerdict::Marginal);
    let q = quartic_coefficients(
        &AxisGains {
            epsilon: -0.01,
            ..g
        },
        &zero,
    );
    assert_eq!(side_verdict(&q), SideVerdict::Fail);
}

#[test]
fn report_serializes_and_renders() {
    let r = report("table2", &AnalysisInputs::default());
    let json = serde_json::to_string(&r).unwrap();
    assert!(json.contains("\"damping_sign\":\"negative\""));
    let text = render_text(&r);
    assert!(
        text.contains("NEGATIVE") && text.contains("FAILS") && text.contains("overall: NOT OK")
    );
    let text = render_text(&report("stable", &AnalysisInputs::default()));
    assert!(text.contains("overall: OK"));
}

#[test]
fn inputs_deserialize_with_defaults_and_reject_bad_values() {
    let i: AnalysisInputs =
        toml::from_str("[operator1]\nmass_kg = 0.5\ndamping_n_s_m = 8.0\nstiffness_n_m = 150.0\n")
            .unwrap();
    assert_eq!(i.operator1.mass_kg, 0.5);
    assert_eq!(i.operator2, Impedance::DEFAULT_OPERATOR);
    let mut bad = AnalysisInputs::default();
    bad.operator2.damping_n_s_m = -1.0;
    let e = analyze(&Gains::from_profile_name("stable").unwrap(), &bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "analysis.operator2.damping_n_s_m = -1: must be finite and >= 0"
    );
    assert!(analyze(
        &Gains::from_profile_name("table1").unwrap(),
        &AnalysisInputs::default()
    )
    .is_err());
}
