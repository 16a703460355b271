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

/// DESIGN.md pitfall 2: the raw force enters the next cycle's command through f̃ (17); with the
/// hand's inertia m_h in the measured force this is a loop of per-cycle gain
/// G = m_h Υ (k_f/k_p)(1 − e^{−C dt})/dt (the analyzer's `algebraic_loop_gain`). With G < 1 the
/// stable profile converges; a heavy handle mass with G > 1 makes the loop oscillate at the
/// sampling rate and diverge even though the continuous-time analysis says "stable".
#[test]
fn force_sensor_algebraic_loop_bound() {
    let g = profile("stable");
    let gain = |m: f64| {
        m * g.upsilon_s_per_kg[0] * g.k_f[0] / g.k_p[0] * (1.0 - (-g.bandwidth_rad_s[0] * DT).exp())
            / DT
    };
    for (m, expect_ok) in [(0.3, true), (0.8, true), (1.3, false), (4.0, false)] {
        let op = Operator {
            m,
            d: 10.0,
            k: 200.0,
        };
        let r = simulate(g, &op, 50, 70, 20.0);
        println!(
            "stable m_h={m} (loop gain {:.2}): diverged at {:?}",
            gain(m),
            r.diverged_at_s
        );
        assert_eq!(gain(m) < 1.0, expect_ok);
        assert_eq!(r.diverged_at_s.is_none(), expect_ok, "m_h = {m}");
    }
}

/// The secondary subsystem (48d)/(49d) on the same reduced model (MP as ideal velocity tracker,
/// no contact): the stable profile converges with delay; Table II's ε2 = −1.3 gives a common
/// mode damping of D_2h − 370.8 N·s/m and diverges.
#[test]
fn secondary_subsystem_closed_loop() {
    use tandem_daemon::laws::teleop_secondary::{
        SecondaryOperatorSite, SecondaryRobotInput, SecondaryRobotSite,
    };
    let run = |name: &str, t1: usize, t2: usize| -> (Option<f64>, f64) {
        let g3 = Gains::from_profile_name(name).unwrap();
        let g = one_axis_2(&g3.secondary_gains().unwrap());
        let mut lo = SecondaryOperatorSite::<1>::new(g).unwrap();
        let mut mp = SecondaryRobotSite::<1, 1>::new(g, Vector1::new(0.01)).unwrap();
        let u = g.upsilon_s_per_kg[0];
        let op = Operator {
            m: 0.3,
            d: 10.0,
            k: 200.0,
        };
        let mut q1: VecDeque<SitePacket<1>> = (0..t1).map(|_| SitePacket::default()).collect();
        let mut q2: VecDeque<SitePacket<1>> = (0..t2).map(|_| SitePacket::default()).collect();
        let (mut x_lo, mut v_lo, mut f_h, mut x_mp, mut v_mp) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut in_lo = TeleopSiteInput::<1>::default();
        let mut in_mp = SecondaryRobotInput::<1, 1>::default();
        let (mut o_lo, mut o_mp) = (
            TeleopSiteOutput::<1>::default(),
            TeleopSiteOutput::<1>::default(),
        );
        lo.activate(&in_lo);
        mp.activate(&in_mp);
        let (mut last1, mut last2) = (SitePacket::default(), SitePacket::default());
        let mut late_err: f64 = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * DT;
            in_lo.own.x_m[0] = x_lo;
            in_lo.own.xdot_m_s[0] = v_lo;
            in_lo.own.f_n[0] = f_h;
            in_lo.remote = last2;
            in_mp.own.x_m[0] = x_mp;
            in_mp.own.xdot_m_s[0] = v_mp;
            in_mp.remote = last1;
            lo.step(DT, &in_lo, &mut o_lo);
            mp.step(DT, &in_mp, &mut o_mp);
            q1.push_back(o_lo.packet);
            q2.push_back(o_mp.packet);
            last1 = q1.pop_front().unwrap_or(last1);
            last2 = q2.pop_front().unwrap_or(last2);
            let v_new = o_lo.required.xdot_m_s[0] - u * o_lo.force.f_n[0];
            let a = (v_new - v_lo) / DT;
            v_lo = v_new;
            x_lo += v_lo * DT;
            f_h = f_star(t + DT) - op.m * a - op.d * v_lo - op.k * x_lo;
            v_mp = o_mp.required.xdot_m_s[0]; // (33) with f̃_ee = 0
            x_mp += v_mp * DT;
            if !(x_lo.is_finite() && x_mp.is_finite()) || x_lo.abs().max(x_mp.abs()) > 10.0 {
                return (Some(t), f64::NAN);
            }
            if t > 15.0 {
                late_err = late_err.max((g.k_p[0] * x_lo - x_mp).abs());
            }
        }
        (None, late_err)
    };
    for (t1, t2) in [(0, 0), (50, 70)] {
        let (div, err) = run("stable", t1, t2);
        println!("secondary stable T1={t1} T2={t2}: diverged {div:?}, late err {err:.2e}");
        assert!(div.is_none() && err < 1e-4);
        let (div, _) = run("table2", t1, t2);
        println!("secondary table2 T1={t1} T2={t2}: diverged {div:?}");
        assert!(div.is_some());
    }
}

fn one_axis_2(g: &TeleopGains<2>) -> TeleopGains<1> {
    TeleopGains {
        k_p: Vector1::new(g.k_p[0]),
        k_f: Vector1::new(g.k_f[0]),
        lambda_per_s: Vector1::new(g.lambda_per_s[0]),
        upsilon_s_per_kg: Vector1::new(g.upsilon_s_per_kg[0]),
        epsilon: Vector1::new(g.epsilon[0]),
        bandwidth_rad_s: Vector1::new(g.bandwidth_rad_s[0]),
    }
}
