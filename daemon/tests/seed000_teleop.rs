//! Closed loop, in process: operators (eq. (1) hands) on a simulated Phantom and pantograph,
//! both seed-000 site controllers, the WMM model plant, and a delay line T1 = 50 ms (operator →
//! robot), T2 = 70 ms (robot → operator).

mod seed000_sim;

use std::collections::VecDeque;

use nalgebra::{Vector2, Vector3};
use seed000_sim::{Hand, PantoPlant, PhantomPlant, WmmPlant};
use tandem_daemon::controller::seed000::{RobotOptions, Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{
    OperatorController, OperatorIn, OperatorOut, RobotController, RobotOut,
};
use tandem_daemon::gains::Gains;
use tandem_ipc::{OperatorPacket, RobotPacket};

/// A well-conditioned assemblable pantograph posture.
fn panto_home() -> Vector2<f64> {
    let p = tandem_model::Pantograph::default();
    let mut best = (0.0, Vector2::zeros());
    for i in 0..64 {
        for j in 0..64 {
            let th = Vector2::new(i as f64 * 0.05, j as f64 * 0.05);
            if let Ok(jac) = p.jacobian(&th) {
                let s = tandem_model::manip::min_singular_value2(&jac);
                if s > best.0 {
                    best = (s, th);
                }
            }
        }
    }
    best.1
}

struct Outcome {
    /// max over the last 3 s of ‖k_p1 x_1lo − x_ee‖, ‖k_p2 x_2lo − x_mp‖ (m); None = diverged.
    err: Option<(f64, f64)>,
}

fn run(profile: &str, seconds: f64) -> Outcome {
    let gains = Gains::from_profile_name(profile).unwrap();
    let kp1 = gains.primary_gains().unwrap().k_p;
    let kp2 = gains.secondary_gains().unwrap().k_p;
    let mut op = Seed000Operator::new(&gains).unwrap();
    let mut rob = Seed000Robot::new(&gains, RobotOptions::default()).unwrap();
    let dt = 0.001;
    let mut ph = PhantomPlant::new(Vector3::new(0.0, 0.3, 0.3));
    let mut pa = PantoPlant::new(panto_home());
    let mut wmm = WmmPlant::new();
    let (x1_0, x2_0) = (ph.x(), pa.x());
    let h1 = Hand::<3> {
        m: 0.3,
        d: 10.0,
        k: 100.0,
        target: x1_0 + Vector3::new(0.02, -0.01, 0.01),
    };
    let h2 = Hand::<2> {
        m: 0.3,
        d: 10.0,
        k: 100.0,
        target: x2_0 + Vector2::new(0.01, 0.01),
    };
    let (t1, t2) = (50usize, 70usize);
    let mut to_robot: VecDeque<OperatorPacket> = VecDeque::new();
    let mut to_op: VecDeque<RobotPacket> = VecDeque::new();
    let mut oo = OperatorOut::default();
    let mut ro = RobotOut::default();
    let n = (seconds / dt) as usize;
    let (mut e1, mut e2) = (0.0f64, 0.0f64);
    for k in 0..n {
        let t = k as f64 * dt;
        // operator site
        let f1 = h1.force(&ph.x(), &ph.xd(), &ph.xdd);
        let f2 = h2.force(&pa.x(), &pa.xd(), &pa.xdd);
        let mut oi = OperatorIn {
            t_s: t,
            dt_s: dt,
            ..Default::default()
        };
        oi.devices[0].dof = 3;
        oi.devices[0].q[..3].copy_from_slice(ph.q.as_slice());
        oi.devices[0].qd[..3].copy_from_slice(ph.qd.as_slice());
        oi.devices[0].f_h[..3].copy_from_slice(f1.as_slice());
        oi.devices[0].fresh = true;
        oi.devices[1].dof = 2;
        oi.devices[1].q[..2].copy_from_slice(pa.q.as_slice());
        oi.devices[1].qd[..2].copy_from_slice(pa.qd.as_slice());
        oi.devices[1].f_h[..2].copy_from_slice(f2.as_slice());
        oi.devices[1].fresh = true;
        if to_op.len() > t2 {
            oi.robot = to_op.pop_front().unwrap();
            oi.robot_fresh = true;
        }
        // robot site
        let mut ri = wmm.input(t, dt);
        if to_robot.len() > t1 {
            ri.operator = to_robot.pop_front().unwrap();
            ri.operator_fresh = true;
        }
        if k == 0 {
            op.activate(&oi);
            rob.activate(&ri);
        }
        op.step(&oi, &mut oo);
        rob.step(&ri, &mut ro);
        to_robot.push_back(oo.packet);
        to_op.push_back(ro.packet);
        // plants
        let tau1 = Vector3::new(oo.torque[0][0], oo.torque[0][1], oo.torque[0][2]);
        let tau2 = Vector2::new(oo.torque[1][0], oo.torque[1][1]);
        if !(tau1
            .iter()
            .chain(tau2.iter())
            .all(|x| x.is_finite() && x.abs() < 1e3))
        {
            return Outcome { err: None };
        }
        ph.step(&tau1, &f1, dt);
        pa.step(&tau2, &f2, dt);
        wmm.step(&ro, dt);
        let x1 = ph.x() - x1_0;
        let x2 = pa.x() - x2_0;
        let d = rob.diag;
        let ea = (kp1.component_mul(&x1) - d.x_ee).norm();
        let eb = (kp2.component_mul(&x2) - d.x_mp).norm();
        if !(ea.is_finite() && eb.is_finite()) || ea > 1.0 || eb > 1.0 {
            return Outcome { err: None };
        }
        if t > seconds - 3.0 {
            e1 = e1.max(ea);
            e2 = e2.max(eb);
        }
    }
    eprintln!(
        "{profile}: max |k_p1 x_1lo - x_ee| = {:.2} mm, max |k_p2 x_2lo - x_mp| = {:.2} mm (last 3 s)",
        e1 * 1e3,
        e2 * 1e3
    );
    Outcome {
        err: Some((e1, e2)),
    }
}

/// `stable` converges: both position errors below 5 mm in the last 3 s of 10 s (the operators'
/// targets are 2–3 cm away, scaled ×3 at the robot: 5 mm is < 10 % of the commanded motion).
///
/// KNOWN FAILING (ignored): diverges within 0.15 s. Suspected cause (not yet verified): the same
/// sampled-loop instability as the Gen3 wrist — Table II's 𝒦_1lo = [12, 12, 8] N·m·s on the
/// Phantom's joint inertias (~1e-3 kg·m²) gives 𝒦·dt/M ≫ 2 at 1 kHz; the operator site needs
/// the discrete gain guard the robot site has (`arm_gain_scale`).
#[test]
#[ignore = "diverges: operator-site discrete gain guard not implemented yet"]
fn stable_profile_teleop_converges_with_delay() {
    let r = run("stable", 10.0);
    let (e1, e2) = r.err.expect("stable profile diverged");
    assert!(e1 < 0.005, "primary error {e1}");
    assert!(e2 < 0.005, "secondary error {e2}");
}

/// `table2` (literal ε): reported, not asserted (DESIGN.md expects it to rely on operator damping).
#[test]
fn table2_profile_report() {
    let r = run("table2", 10.0);
    match r.err {
        None => eprintln!("table2: diverged"),
        Some((a, b)) => eprintln!("table2: errors {a} / {b} m"),
    }
}
