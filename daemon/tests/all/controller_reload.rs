//! SIGHUP reload of the seed-000 site controllers: new gains apply from the current state (filter,
//! integrator and estimator states kept), so the first torque after a reload differs from what
//! the old gains would have produced by a bounded amount; invalid gains are refused and change
//! nothing.

use tandem_daemon::controller::seed000::{RobotOptions, Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{
    OperatorController, OperatorIn, OperatorOut, RobotController, RobotIn, RobotOut,
};
use tandem_daemon::gains::{AxisGain, Gains};

fn operator_input(k: usize) -> OperatorIn {
    let mut i = OperatorIn {
        t_s: k as f64 * 1e-3,
        dt_s: 1e-3,
        robot_fresh: true,
        ..Default::default()
    };
    let s = (k as f64 * 2e-3).sin();
    i.devices[0].dof = 3;
    i.devices[0].q[..3].copy_from_slice(&[0.1 * s, 0.2 + 0.1 * s, 0.3]);
    i.devices[0].qd[..3].copy_from_slice(&[0.2 * s, -0.1, 0.05]);
    i.devices[0].f_h[..3].copy_from_slice(&[0.5, -0.2, 0.1]);
    i.devices[0].fresh = true;
    i.devices[1].dof = 2;
    i.devices[1].q[..2].copy_from_slice(&[1.9 + 0.05 * s, 1.2]);
    i.devices[1].qd[..2].copy_from_slice(&[0.1 * s, 0.0]);
    i.devices[1].fresh = true;
    i.robot.channels[0].dim = 3;
    i.robot.channels[0].x[0] = 0.01 * s;
    i.robot.channels[1].dim = 2;
    i.robot.channels[1].x[1] = 0.005 * s;
    i
}

fn robot_input(k: usize) -> RobotIn {
    let s = (k as f64 * 2e-3).sin();
    let q0 = tandem_model::q_re0();
    let mut q_re = [0.0; 10];
    q_re.copy_from_slice(q0.as_slice());
    q_re[4] += 0.05 * s;
    q_re[0] += 0.01 * s;
    let mut v_re = [0.0; 11];
    v_re[5] = 0.1 * s;
    v_re[0] = 0.2 * s;
    let mut i = RobotIn {
        t_s: k as f64 * 1e-3,
        dt_s: 1e-3,
        q_re,
        v_re,
        f_ee: [1.0, 0.0, -0.5],
        plant_fresh: true,
        plant_safe: false,
        plant_seq: 0,
        operator: Default::default(),
        operator_fresh: true,
    };
    i.operator.channels[0].dim = 3;
    i.operator.channels[0].x[0] = 0.02 * s;
    i.operator.channels[1].dim = 2;
    i.operator.channels[1].x[0] = 0.01 * s;
    i
}

/// The gains scaled by 1.1 where a running site can change them.
fn stiffer(g: &Gains) -> Gains {
    let mut g = g.clone();
    let up = |a: &mut AxisGain| match a {
        AxisGain::Scalar(v) => *v *= 1.1,
        AxisGain::PerAxis(v) => v.iter_mut().for_each(|x| *x *= 1.1),
    };
    for t in [g.primary.as_mut(), g.secondary.as_mut()]
        .into_iter()
        .flatten()
    {
        up(&mut t.lambda_per_s);
        up(&mut t.k_p);
    }
    for l in [g.local1.as_mut(), g.local2.as_mut()].into_iter().flatten() {
        up(&mut l.k_gain_nm_s);
    }
    up(&mut g.remote.k_gain_nm_s);
    g
}

fn inf_norm(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn operator_reload_keeps_state_and_bounds_the_torque_change() {
    let gains = Gains::from_profile_name("stable").unwrap();
    let mut a = Seed000Operator::new(&gains).unwrap();
    a.activate(&operator_input(0));
    let mut out = OperatorOut::default();
    for k in 0..500 {
        a.step(&operator_input(k), &mut out);
    }
    let torques = |c: &mut Seed000Operator| {
        let mut o = OperatorOut::default();
        c.step(&operator_input(500), &mut o);
        o.torque
    };
    let reference = torques(&mut a.clone());
    let scale = inf_norm(reference.iter().flatten().copied());
    assert!(
        scale > 1e-4,
        "the test needs a non-trivial torque: {reference:?}"
    );

    // same gains: bit-identical next torque (nothing reset)
    let mut same = a.clone();
    same.reload(&gains).unwrap();
    assert_eq!(torques(&mut same), reference);
    // 10 % stiffer: the next torque moves by a bounded fraction, not a reset-size jump
    let mut b = a.clone();
    b.reload(&stiffer(&gains)).unwrap();
    assert_eq!(b.theta_hat(), a.theta_hat(), "estimates kept");
    let t = torques(&mut b);
    let diff = inf_norm(
        t.iter()
            .flatten()
            .zip(reference.iter().flatten())
            .map(|(x, y)| x - y),
    );
    assert!(diff <= 0.25 * scale, "jump {diff} vs torque {scale}");
    // invalid or structural changes are refused and change nothing
    let mut bad = gains.clone();
    bad.primary.as_mut().unwrap().lambda_per_s = AxisGain::Scalar(-1.0);
    let mut c = a.clone();
    assert!(c.reload(&bad).is_err());
    let mut ups = gains.clone();
    ups.primary.as_mut().unwrap().upsilon_s_per_kg = AxisGain::Scalar(0.02);
    assert!(c.reload(&ups).unwrap_err().to_string().contains("upsilon"));
    assert_eq!(torques(&mut c), reference);
}

#[test]
fn robot_reload_keeps_state_and_bounds_the_torque_change() {
    let gains = Gains::from_profile_name("stable").unwrap();
    let mut a = Seed000Robot::new(&gains, RobotOptions::default()).unwrap();
    a.activate(&robot_input(0));
    let mut out = RobotOut::default();
    for k in 0..500 {
        a.step(&robot_input(k), &mut out);
    }
    let command = |c: &mut Seed000Robot| {
        let mut o = RobotOut::default();
        c.step(&robot_input(500), &mut o);
        (o.arm_torque, o.wheel_velocity)
    };
    let (tau, wheels) = command(&mut a.clone());
    let scale = inf_norm(tau.iter().copied());
    assert!(scale > 1e-4, "the test needs a non-trivial torque: {tau:?}");

    let mut same = a.clone();
    same.reload(&gains).unwrap();
    assert_eq!(command(&mut same), (tau, wheels));
    let mut b = a.clone();
    b.reload(&stiffer(&gains)).unwrap();
    assert_eq!(b.theta_hat(), a.theta_hat(), "estimates kept");
    let (t, w) = command(&mut b);
    let diff = inf_norm(t.iter().zip(&tau).map(|(x, y)| x - y));
    assert!(diff <= 0.25 * scale, "arm torque jump {diff} vs {scale}");
    let wscale = inf_norm(wheels.iter().copied()).max(1e-6);
    let wdiff = inf_norm(w.iter().zip(&wheels).map(|(x, y)| x - y));
    assert!(
        wdiff <= 0.25 * wscale + 1e-9,
        "wheel command jump {wdiff} vs {wscale}"
    );
    let mut bad = gains.clone();
    bad.redundancy.sigma_min = -1.0;
    let mut c = a.clone();
    assert!(c.reload(&bad).is_err());
    assert_eq!(command(&mut c), (tau, wheels));
}
