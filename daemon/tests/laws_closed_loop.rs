//! Closed-loop sanity check of the primary subsystem on a reduced 1-D (one axis) model.
//!
//! Model: operator m_h ẍ + d_h ẋ + k_h x = f*_h − f_1h (1) holds a device whose joint-level
//! adaptive loop is replaced by ideal velocity tracking, ẋ_1lo = ẋʳ_1lo − Υ1 f̃_1h (ρ̄_1lo = 0 in
//! (25); the device's own mass then drops out: it is whatever the joint loop compensates); the
//! EE is an ideal velocity tracker ẋ_ee = ẋʳ_ee − Υ1 f̃_ee (ρ̄_1re = 0 in (32)) in free motion
//! (f_ee = 0). The force sensor measures f_1h = f* − m_h ẍ − d_h ẋ − k_h x, with ẍ the
//! velocity change over the cycle (this is the algebraic loop of DESIGN.md, gain ≈ 0.3 here).
//!
//! The laws run exactly as in the daemon: `PrimaryOperatorSite` (60) and `PrimaryRobotSite` (61)
//! at 1 kHz, their packets passing through delay lines of T1 = 50 ms and T2 = 70 ms (or none).
//!
//! Findings (asserted): with the `stable` profile (ε1 = 0) the position error k_p x_1lo − x_ee
//! converges and stays bounded with and without delay; with the literal Table II ε1 = −1.2 the
//! common mode (54) has damping D_1h − 55.2 N·s/m and the loop diverges for any realistic
//! operator damping (5–20 N·s/m), with and without delay, as the analyzer predicts.

use std::collections::VecDeque;

use nalgebra::Vector1;
use tandem_daemon::gains::Gains;
use tandem_daemon::laws::teleop_primary::{
    PrimaryOperatorSite, PrimaryRobotSite, SitePacket, TeleopGains, TeleopSiteInput,
    TeleopSiteOutput,
};
use tandem_daemon::laws::Law;

const DT: f64 = 1e-3;

struct Operator {
    m: f64,
    d: f64,
    k: f64,
}

/// Smooth push: 2 N from t = 0.5 s to 3 s (cosine ramps of 0.25 s), then let go.
fn f_star(t: f64) -> f64 {
    let ramp = |u: f64| 0.5 - 0.5 * (core::f64::consts::PI * u.clamp(0.0, 1.0)).cos();
    2.0 * (ramp((t - 0.5) / 0.25) - ramp((t - 3.0) / 0.25))
}

struct Outcome {
    diverged_at_s: Option<f64>,
    max_abs_x_m: f64,
    max_err_late_m: f64,
    final_err_m: f64,
    max_err_m: f64,
}

fn one_axis(g: &TeleopGains<3>) -> TeleopGains<1> {
    TeleopGains {
        k_p: Vector1::new(g.k_p[0]),
        k_f: Vector1::new(g.k_f[0]),
        lambda_per_s: Vector1::new(g.lambda_per_s[0]),
        upsilon_s_per_kg: Vector1::new(g.upsilon_s_per_kg[0]),
        epsilon: Vector1::new(g.epsilon[0]),
        bandwidth_rad_s: Vector1::new(g.bandwidth_rad_s[0]),
    }
}

fn simulate(
    g: TeleopGains<1>,
    op: &Operator,
    t1_steps: usize,
    t2_steps: usize,
    t_end_s: f64,
) -> Outcome {
    let mut local = PrimaryOperatorSite::<1>::new(g).unwrap();
    let mut remote = PrimaryRobotSite::<1>::new(g).unwrap();
    let u = g.upsilon_s_per_kg[0];
    let k_p = g.k_p[0];
    // delay lines, prefilled with the (consistent, at-rest) initial packets
    let mut to_robot: VecDeque<SitePacket<1>> =
        (0..t1_steps).map(|_| SitePacket::default()).collect();
    let mut to_operator: VecDeque<SitePacket<1>> =
        (0..t2_steps).map(|_| SitePacket::default()).collect();
    let (mut x_lo, mut v_lo, mut f_h) = (0.0f64, 0.0f64, 0.0f64);
    let (mut x_ee, mut v_ee) = (0.0f64, 0.0f64);
    let mut in_lo = TeleopSiteInput::<1>::default();
    let mut in_ee = TeleopSiteInput::<1>::default();
    let mut out_lo = TeleopSiteOutput::<1>::default();
    let mut out_ee = TeleopSiteOutput::<1>::default();
    local.activate(&in_lo);
    remote.activate(&in_ee);
    let mut last_to_robot = SitePacket::default();
    let mut last_to_operator = SitePacket::default();
    let mut res = Outcome {
        diverged_at_s: None,
        max_abs_x_m: 0.0,
        max_err_late_m: 0.0,
        final_err_m: 0.0,
        max_err_m: 0.0,
    };
    let steps = (t_end_s / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        // 1. controllers: own measurements + the packets that have arrived by now
        in_lo.own.x_m[0] = x_lo;
        in_lo.own.xdot_m_s[0] = v_lo;
        in_lo.own.f_n[0] = f_h;
        in_lo.remote = last_to_operator;
        in_ee.own.x_m[0] = x_ee;
        in_ee.own.xdot_m_s[0] = v_ee;
        in_ee.own.f_n[0] = 0.0;
        in_ee.remote = last_to_robot;
        local.step(DT, &in_lo, &mut out_lo);
        remote.step(DT, &in_ee, &mut out_ee);
        // 2. channels
        to_robot.push_back(out_lo.packet);
        to_operator.push_back(out_ee.packet);
        if let Some(p) = to_robot.pop_front() {
            last_to_robot = p;
        }
        if let Some(p) = to_operator.pop_front() {
            last_to_operator = p;
        }
        // 3. plant: ideal velocity tracking, then the sensors
        let v_lo_new = out_lo.required.xdot_m_s[0] - u * out_lo.force.f_n[0];
        let a_lo = (v_lo_new - v_lo) / DT;
        v_lo = v_lo_new;
        x_lo += v_lo * DT;
        f_h = f_star(t + DT) - op.m * a_lo - op.d * v_lo - op.k * x_lo;
        v_ee = out_ee.required.xdot_m_s[0] - u * out_ee.force.f_n[0];
        x_ee += v_ee * DT;

        let err = (k_p * x_lo - x_ee).abs();
        res.max_abs_x_m = res.max_abs_x_m.max(x_lo.abs()).max(x_ee.abs());
        res.max_err_m = res.max_err_m.max(err);
        if t > t_end_s - 5.0 {
            res.max_err_late_m = res.max_err_late_m.max(err);
        }
        res.final_err_m = err;
        if !(x_lo.is_finite() && x_ee.is_finite()) || res.max_abs_x_m > 10.0 {
            res.diverged_at_s = Some(t);
            break;
        }
    }
    res
}

fn profile(name: &str) -> TeleopGains<1> {
    one_axis(
        &Gains::from_profile_name(name)
            .unwrap()
            .primary_gains()
            .unwrap(),
    )
}

const OPERATORS: [Operator; 3] = [
    Operator {
        m: 0.3,
        d: 5.0,
        k: 100.0,
    },
    Operator {
        m: 0.3,
        d: 10.0,
        k: 200.0,
    },
    Operator {
        m: 0.3,
        d: 20.0,
        k: 300.0,
    },
];

#[test]
fn stable_profile_converges_with_and_without_delay() {
    for op in &OPERATORS {
        for (t1, t2) in [(0, 0), (50, 70)] {
            let r = simulate(profile("stable"), op, t1, t2, 20.0);
            println!(
                "stable d_h={} T1={t1}ms T2={t2}ms: max|x|={:.4} m, max err={:.2e} m, late max err={:.2e} m, final err={:.2e} m",
                op.d, r.max_abs_x_m, r.max_err_m, r.max_err_late_m, r.final_err_m
            );
            assert!(r.diverged_at_s.is_none());
            assert!(r.max_abs_x_m < 0.1, "bounded: {}", r.max_abs_x_m);
            // error of the push phase has decayed: last 5 s well below the peak, near zero
            assert!(r.max_err_late_m < 1e-4, "late error {}", r.max_err_late_m);
            assert!(r.max_err_late_m < 0.01 * r.max_err_m.max(1e-9) || r.max_err_m < 1e-6);
        }
    }
}

#[test]
fn literal_table2_epsilon_diverges_with_realistic_operator() {
    for op in &OPERATORS {
        for (t1, t2) in [(0, 0), (50, 70)] {
            let r = simulate(profile("table2"), op, t1, t2, 20.0);
            println!(
                "table2 d_h={} T1={t1}ms T2={t2}ms: diverged at {:?} s (max|x| {:.3e} m)",
                op.d, r.diverged_at_s, r.max_abs_x_m
            );
            assert!(
                r.diverged_at_s.is_some(),
                "expected divergence, d_h = {}",
                op.d
            );
        }
    }
}

/// With an (unrealistically) heavily damped operator, D_1h > 55.2 N·s/m, the literal Table II
/// common mode is damped again: the instability is the operator-damping deficit, not the delay.
#[test]
fn literal_table2_needs_operator_damping_above_55() {
    let op = Operator {
        m: 0.3,
        d: 80.0,
        k: 200.0,
    };
    let r = simulate(profile("table2"), &op, 0, 0, 20.0);
    println!(
        "table2 d_h=80 no delay: diverged {:?}, late err {:.2e}",
        r.diverged_at_s, r.max_err_late_m
    );
    assert!(r.diverged_at_s.is_none());
}
