//! Closed loop, in process: operators (eq. (1) hands) on a simulated Phantom and pantograph,
//! both seed-000 site controllers, the WMM model plant, and a delay line T1 = 50 ms (operator →
//! robot), T2 = 70 ms (robot → operator).

use std::collections::VecDeque;

use crate::seed000_sim::{Hand, PantoPlant, PhantomPlant, WmmPlant};
use nalgebra::{Vector2, Vector3};
use tandem_daemon::controller::seed000::{RobotOptions, Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{
    OperatorController, OperatorIn, OperatorOut, RobotController, RobotOut,
};
use tandem_daemon::gains::Gains;
use tandem_ipc::TaskPacket;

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

#[derive(Default)]
struct Outcome {
    /// max over the last 3 s of ‖k_p1 x_1lo − x_ee‖, ‖k_p2 x_2lo − x_mp‖ (m); None = diverged.
    err: Option<(f64, f64)>,
    /// Final x_1lo, x_ee, x_2lo, x_mp (relative to the start), m.
    x: (Vector3<f64>, Vector3<f64>, Vector2<f64>, Vector2<f64>),
    /// Max device joint speed over the last 3 s, rad/s.
    v_max: f64,
    /// The operator site's last guard scales.
    scale: [f64; 2],
}

/// Runs `seconds` of teleoperation; both operators let go of their handles at `release_s`
/// (hand mass, damping and stiffness 0 from then on).
fn run(profile: &str, seconds: f64, release_s: Option<f64>) -> Outcome {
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
    let mut h1 = Hand::<3> {
        m: 0.3,
        d: 10.0,
        k: 100.0,
        target: x1_0 + Vector3::new(0.02, -0.01, 0.01),
    };
    let mut h2 = Hand::<2> {
        m: 0.3,
        d: 10.0,
        k: 100.0,
        target: x2_0 + Vector2::new(0.01, 0.01),
    };
    let (t1, t2) = (50usize, 70usize);
    let mut to_robot: VecDeque<TaskPacket> = VecDeque::new();
    let mut to_op: VecDeque<TaskPacket> = VecDeque::new();
    let mut oo = OperatorOut::default();
    let mut ro = RobotOut::default();
    let n = (seconds / dt) as usize;
    let (mut e1, mut e2, mut v_max) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = k as f64 * dt;
        if release_s.is_some_and(|r| t >= r) {
            (h1.m, h1.d, h1.k) = (0.0, 0.0, 0.0);
            (h2.m, h2.d, h2.k) = (0.0, 0.0, 0.0);
        }
        // operator site
        let (f1, f2) = (ph.f_h, pa.f_h);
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
            return Outcome::default();
        }
        ph.step(&tau1, &h1, dt);
        pa.step(&tau2, &h2, dt);
        wmm.step(&ro, dt);
        let x1 = ph.x() - x1_0;
        let x2 = pa.x() - x2_0;
        let d = rob.diag;
        let ea = (kp1.component_mul(&x1) - d.x_ee).norm();
        let eb = (kp2.component_mul(&x2) - d.x_mp).norm();
        if !(ea.is_finite() && eb.is_finite()) || ea > 1.0 || eb > 1.0 {
            return Outcome::default();
        }
        if t > seconds - 3.0 {
            e1 = e1.max(ea);
            e2 = e2.max(eb);
            v_max = v_max.max(ph.qd.amax()).max(pa.qd.amax());
        }
    }
    eprintln!(
        "{profile}: final x_1lo {:?} x_ee {:?} x_2lo {:?} x_mp {:?}",
        (ph.x() - x1_0).as_slice(),
        rob.diag.x_ee.as_slice(),
        (pa.x() - x2_0).as_slice(),
        rob.diag.x_mp.as_slice()
    );
    eprintln!(
        "{profile}: max |k_p1 x_1lo - x_ee| = {:.2} mm, max |k_p2 x_2lo - x_mp| = {:.2} mm (last 3 s)",
        e1 * 1e3,
        e2 * 1e3
    );
    Outcome {
        err: Some((e1, e2)),
        x: (ph.x() - x1_0, rob.diag.x_ee, pa.x() - x2_0, rob.diag.x_mp),
        v_max,
        scale: op.diag.gain_scale,
    }
}

/// `stable` converges: both position errors below 5 mm in the last 3 s of 10 s, and the robot
/// really follows (the operators move their handles 2.4 / 1.4 cm; the robot k_p = 3 times that).
/// This ran only after the test's hand became implicit (see `seed000_sim::Hand`): the explicit
/// −M_h ẍ of the last step with a 0.3 kg hand on a ≈ 75 g Phantom diverged by itself.
#[test]
fn stable_profile_teleop_converges_with_delay() {
    let r = run("stable", 10.0, None);
    let (e1, e2) = r.err.expect("stable profile diverged");
    assert!(e1 < 0.005, "primary error {e1}");
    assert!(e2 < 0.005, "secondary error {e2}");
    let (x1, xee, x2, xmp) = r.x;
    let target1 = Vector3::new(0.02, -0.01, 0.01);
    let target2 = Vector2::new(0.01, 0.01);
    assert!((x1 - target1).norm() < 0.2 * target1.norm(), "x_1lo {x1}");
    assert!((x2 - target2).norm() < 0.2 * target2.norm(), "x_2lo {x2}");
    assert!((xee - 3.0 * x1).norm() < 0.1 * xee.norm(), "x_ee {xee}");
    assert!((xmp - 3.0 * x2).norm() < 0.1 * xmp.norm(), "x_mp {xmp}");
    // the guard (bare-device inertia) is active on the Phantom
    assert!(r.scale[0] < 0.5, "guard scales {:?}", r.scale);
}

/// Both operators let go at 4 s: the bare devices (no hand inertia) stay stable under the
/// operator-site guard — bounded, settling joint speeds, no divergence, the guard active.
#[test]
fn released_handles_stay_stable() {
    let r = run("stable", 8.0, Some(4.0));
    assert!(r.err.is_some(), "diverged after the operators let go");
    assert!(r.v_max < 1.0, "device joint speed {} rad/s", r.v_max);
    assert!(
        r.scale.iter().any(|&s| s < 0.99),
        "guard not active: {:?}",
        r.scale
    );
}

/// `table2` (literal ε): reported, not asserted (DESIGN.md expects it to rely on operator damping).
#[test]
fn table2_profile_report() {
    match run("table2", 10.0, None).err {
        None => eprintln!("table2: diverged"),
        Some((a, b)) => eprintln!("table2: errors {a} / {b} m"),
    }
}
