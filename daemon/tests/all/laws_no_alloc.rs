//! A full control cycle of every law allocates nothing (counting global allocator, per thread).

use tandem_runtime::alloc::counted;

use nalgebra::{SMatrix, SVector};
use tandem_daemon::gains::Gains;
use tandem_daemon::laws::adaptive::{
    eq13_local_rho, eq15_remote_rho, local_reference_joint_motion, remote_reference_joint_motion,
    AdaptiveConfig, AdaptiveInput, AdaptiveLaw, AdaptiveOutput,
};
use tandem_daemon::laws::admittance::{Admittance, AdmittanceInput};
use tandem_daemon::laws::singularity::{
    damped_weighted_pinv_and_derivative, eq35_tertiary_velocity, eq37_damping,
    min_singular_value_3xn,
};
use tandem_daemon::laws::task_priority::{eq30_required_joint_motion, TaskPriorityTerms};
use tandem_daemon::laws::teleop_primary::{
    PrimaryOperatorSite, PrimaryRobotSite, TeleopSiteInput, TeleopSiteOutput,
};
use tandem_daemon::laws::teleop_secondary::{
    SecondaryOperatorSite, SecondaryRobotInput, SecondaryRobotSite,
};
use tandem_daemon::laws::trajectory::{desired_ee, desired_mp, tracking_required_motion};
use tandem_daemon::laws::Law;

const P_RE: usize = 40;
const P_1LO: usize = 12;

fn jac<const R: usize, const C: usize>(seed: f64) -> SMatrix<f64, R, C> {
    // pseudo-random entries in [-1, 1] (full rank in practice)
    SMatrix::from_fn(|r, c| {
        let h = ((r as f64) * 12.9898 + (c as f64) * 78.233 + seed).sin() * 43758.5453;
        2.0 * (h - h.floor()) - 1.0
    })
}

#[test]
fn full_cycles_allocate_nothing() {
    // set-up (may allocate: configuration is not real-time)
    let g = Gains::default_profile().unwrap();
    let pg = g.primary_gains().unwrap();
    let sg = g.secondary_gains().unwrap();
    let mut op1 = PrimaryOperatorSite::new(pg).unwrap();
    let mut op2 = SecondaryOperatorSite::new(sg).unwrap();
    let mut ee = PrimaryRobotSite::new(pg).unwrap();
    let mut mp = SecondaryRobotSite::<2, 3>::new(sg, pg.upsilon_s_per_kg).unwrap();
    let mut wmm = AdaptiveLaw::<11, P_RE, 3>::new(AdaptiveConfig {
        k_gain: g.remote_k_gain().unwrap(),
        rate: SVector::repeat(g.remote.rate),
        lower: SVector::repeat(-10.0),
        upper: SVector::repeat(10.0),
        theta0: SVector::zeros(),
        sign_gain_alpha_h: 0.0,
    })
    .unwrap();
    let mut dev1 = AdaptiveLaw::<3, P_1LO, 3>::new(AdaptiveConfig {
        k_gain: SVector::from([12.0, 12.0, 8.0]),
        rate: SVector::repeat(2.0),
        lower: SVector::repeat(-10.0),
        upper: SVector::repeat(10.0),
        theta0: SVector::zeros(),
        sign_gain_alpha_h: 0.5,
    })
    .unwrap();
    let mut adm = Admittance::new(g.admittance_config().unwrap()).unwrap();
    let w_inv = SMatrix::<f64, 11, 11>::identity();
    let sing = g.singularity_gains();

    let mut in1 = TeleopSiteInput::<3>::default();
    let mut in2 = TeleopSiteInput::<2>::default();
    let mut in_ee = TeleopSiteInput::<3>::default();
    let mut in_mp = SecondaryRobotInput::<2, 3>::default();
    let (mut o1, mut o2, mut o_ee, mut o_mp) = (
        TeleopSiteOutput::<3>::default(),
        TeleopSiteOutput::<2>::default(),
        TeleopSiteOutput::<3>::default(),
        TeleopSiteOutput::<2>::default(),
    );
    let mut wmm_in = AdaptiveInput::<11, P_RE, 3>::default();
    let mut wmm_out = AdaptiveOutput::<11, P_RE>::default();
    let mut dev_in = AdaptiveInput::<3, P_1LO, 3>::default();
    let mut dev_out = AdaptiveOutput::<3, P_1LO>::default();
    let mut adm_in = AdmittanceInput {
        tau_nm: SVector::<f64, 4>::zeros(),
        v_measured_rad_s: SVector::zeros(),
    };
    let mut wheel_cmd = SVector::<f64, 4>::zeros();
    op1.activate(&in1);
    op2.activate(&in2);
    ee.activate(&in_ee);
    mp.activate(&in_mp);
    wmm.activate(&wmm_in);
    dev1.activate(&dev_in);
    adm.activate(&adm_in);
    let mut sink = 0.0;

    let ((), n) = counted(|| {
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            // operator site
            in1.own.x_m = SVector::repeat(0.01 * t.sin());
            in1.own.f_n = SVector::repeat(t.cos());
            in1.remote = o_ee.packet;
            op1.step(1e-3, &in1, &mut o1);
            in2.remote = o_mp.packet;
            op2.step(1e-3, &in2, &mut o2);
            let j_lo: SMatrix<f64, 3, 3> = SMatrix::identity() + jac::<3, 3>(t) * 0.1;
            let jd_lo = jac::<3, 3>(t + 1.0) * 0.1;
            let (jp, jpd) =
                damped_weighted_pinv_and_derivative(&j_lo, &jd_lo, &SMatrix::identity(), 0.0)
                    .unwrap();
            let (qr, _qref, _qref_dot) = local_reference_joint_motion(
                &jp,
                &jpd,
                &o1.required.xdot_m_s,
                &o1.required.xddot_m_s2,
                &pg.upsilon_s_per_kg,
                &o1.force.f_n,
                &o1.force.fdot_n_s,
            );
            dev_in.rho = eq13_local_rho(
                &qr,
                &SVector::zeros(),
                &jp,
                &pg.upsilon_s_per_kg,
                &o1.force.f_n,
            );
            dev_in.y = jac::<3, P_1LO>(t);
            dev_in.j = j_lo;
            dev_in.f_star_n = Some(SVector::repeat(0.1));
            dev1.step(1e-3, &dev_in, &mut dev_out);
            // robot site
            in_ee.remote = o1.packet;
            ee.step(1e-3, &in_ee, &mut o_ee);
            let j1 = jac::<3, 11>(t);
            let mut j2 = SMatrix::<f64, 2, 11>::zeros();
            j2.fixed_view_mut::<2, 4>(0, 0)
                .copy_from(&jac::<2, 4>(t + 2.0));
            let j_ma = j1.fixed_view::<3, 7>(0, 4).into_owned();
            let k_d = eq37_damping(min_singular_value_3xn(&j_ma), sing.k0, sing.sigma_min);
            let terms =
                TaskPriorityTerms::new(&j1, &(j1 * 0.1), &j2, &(j2 * 0.1), &w_inv, k_d).unwrap();
            in_mp.remote = o2.packet;
            in_mp.j2_j1pinv = terms.j2_j1pinv;
            in_mp.j2_j1pinv_dot = terms.j2_j1pinv_dot;
            in_mp.ft_ee = o_ee.force;
            mp.step(1e-3, &in_mp, &mut o_mp);
            let mu: SVector<f64, 11> =
                eq35_tertiary_velocity(sing.eta, &SVector::<f64, 7>::repeat(0.01));
            let (v, vd) = eq30_required_joint_motion(
                &terms,
                &o_ee.required.xdot_m_s,
                &o_ee.required.xddot_m_s2,
                &o_mp.required.xdot_m_s,
                &o_mp.required.xddot_m_s2,
                &mu,
                &SVector::zeros(),
            );
            let (_r, _rd) = remote_reference_joint_motion(
                &v,
                &vd,
                &terms.j1_pinv,
                &terms.j1_pinv_dot,
                &pg.upsilon_s_per_kg,
                &o_ee.force.f_n,
                &o_ee.force.fdot_n_s,
            );
            wmm_in.rho = eq15_remote_rho(
                &v,
                &SVector::zeros(),
                &terms.j1_pinv,
                &pg.upsilon_s_per_kg,
                &o_ee.force.f_n,
            );
            wmm_in.y = jac::<11, P_RE>(t);
            wmm.step(1e-3, &wmm_in, &mut wmm_out);
            adm_in.tau_nm = wmm_out.tau.fixed_rows::<4>(0).into_owned();
            adm.step(1e-3, &adm_in, &mut wheel_cmd);
            // trajectory mode
            let d = desired_ee(&SVector::zeros(), 0.2, t);
            let r = tracking_required_motion(
                &d,
                &SVector::repeat(3.2),
                &SVector::zeros(),
                &SVector::zeros(),
            );
            let dm = desired_mp(&SVector::zeros(), 0.2, t);
            let rm = tracking_required_motion(
                &dm,
                &SVector::repeat(1.6),
                &SVector::zeros(),
                &SVector::zeros(),
            );
            sink += r.xdot_m_s[0] + rm.xdot_m_s[1] + wheel_cmd[0] + dev_out.tau[0];
        }
    });
    // the counter does count on this thread
    let (v, m) = counted(|| std::hint::black_box(vec![1u8; 16]));
    assert!(m > 0 && v.len() == 16);
    assert!(sink.is_finite());
    assert_eq!(n, 0, "a control cycle allocated {} times", n);
}
