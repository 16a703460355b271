//! Step cost of the seed-000 laws (one 1 kHz cycle = 1 ms budget).
//! Run: `cargo bench -p tandem-daemon --bench laws`; each line reports ns per call; divide by
//! 1e6 ns for the fraction of the period.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector};
use tandem_daemon::gains::Gains;
use tandem_daemon::laws::adaptive::{AdaptiveConfig, AdaptiveInput, AdaptiveLaw, AdaptiveOutput};
use tandem_daemon::laws::admittance::{Admittance, AdmittanceInput};
use tandem_daemon::laws::singularity::{
    eq35_tertiary_velocity, eq37_damping, min_singular_value_3xn,
};
use tandem_daemon::laws::task_priority::{eq30_required_joint_motion, TaskPriorityTerms};
use tandem_daemon::laws::teleop_primary::{
    PrimaryOperatorSite, PrimaryRobotSite, TeleopSiteInput, TeleopSiteOutput,
};
use tandem_daemon::laws::teleop_secondary::{SecondaryRobotInput, SecondaryRobotSite};
use tandem_daemon::laws::Law;

fn jac<const R: usize, const C: usize>(seed: f64) -> SMatrix<f64, R, C> {
    // pseudo-random entries in [-1, 1] (full rank in practice)
    SMatrix::from_fn(|r, c| {
        let h = ((r as f64) * 12.9898 + (c as f64) * 78.233 + seed).sin() * 43758.5453;
        2.0 * (h - h.floor()) - 1.0
    })
}

fn bench(c: &mut Criterion) {
    let g = Gains::default_profile().unwrap();
    let pg = g.primary_gains().unwrap();
    let sg = g.secondary_gains().unwrap();

    let mut op = PrimaryOperatorSite::new(pg).unwrap();
    let mut inp = TeleopSiteInput::<3>::default();
    inp.own.x_m = SVector::repeat(0.01);
    inp.own.f_n = SVector::repeat(1.0);
    let mut out = TeleopSiteOutput::<3>::default();
    op.activate(&inp);
    c.bench_function("eq60 operator site (filters + law)", |b| {
        b.iter(|| {
            op.step(black_box(1e-3), black_box(&inp), &mut out);
            black_box(&out);
        })
    });
    let mut ee = PrimaryRobotSite::new(pg).unwrap();
    ee.activate(&inp);
    c.bench_function("eq61 robot site (filters + law)", |b| {
        b.iter(|| {
            ee.step(black_box(1e-3), black_box(&inp), &mut out);
            black_box(&out);
        })
    });
    let mut mp = SecondaryRobotSite::<2, 3>::new(sg, pg.upsilon_s_per_kg).unwrap();
    let in_mp = SecondaryRobotInput::<2, 3> {
        j2_j1pinv: jac(0.3),
        ..Default::default()
    };
    let mut o_mp = TeleopSiteOutput::<2>::default();
    mp.activate(&in_mp);
    c.bench_function("eq49 MP robot site (filters + law)", |b| {
        b.iter(|| {
            mp.step(black_box(1e-3), black_box(&in_mp), &mut o_mp);
            black_box(&o_mp);
        })
    });

    let j1 = jac::<3, 11>(0.1);
    let mut j2 = SMatrix::<f64, 2, 11>::zeros();
    j2.fixed_view_mut::<2, 4>(0, 0).copy_from(&jac::<2, 4>(2.0));
    let (j1d, j2d) = (j1 * 0.1, j2 * 0.1);
    let w_inv = SMatrix::<f64, 11, 11>::identity();
    let sing = g.singularity_gains();
    c.bench_function(
        "eq30 task priority + derivative (terms, (35), (37), (30))",
        |b| {
            b.iter(|| {
                let j_ma = black_box(&j1).fixed_view::<3, 7>(0, 4).into_owned();
                let k_d = eq37_damping(min_singular_value_3xn(&j_ma), sing.k0, sing.sigma_min);
                let t =
                    TaskPriorityTerms::new(black_box(&j1), &j1d, black_box(&j2), &j2d, &w_inv, k_d)
                        .unwrap();
                let mu: SVector<f64, 11> =
                    eq35_tertiary_velocity(sing.eta, &SVector::<f64, 7>::repeat(0.01));
                black_box(eq30_required_joint_motion(
                    &t,
                    &SVector::repeat(0.1),
                    &SVector::repeat(0.2),
                    &SVector::repeat(0.05),
                    &SVector::repeat(0.0),
                    &mu,
                    &SVector::zeros(),
                ))
            })
        },
    );

    const P: usize = 40;
    let mut wmm = AdaptiveLaw::<11, P, 3>::new(AdaptiveConfig {
        k_gain: g.remote_k_gain().unwrap(),
        rate: SVector::repeat(1.5),
        lower: SVector::repeat(-10.0),
        upper: SVector::repeat(10.0),
        theta0: SVector::zeros(),
        sign_gain_alpha_h: 0.0,
    })
    .unwrap();
    let w_in = AdaptiveInput::<11, P, 3> {
        y: jac(0.5),
        rho: SVector::repeat(0.01),
        ..Default::default()
    };
    let mut w_out = AdaptiveOutput::<11, P>::default();
    wmm.activate(&w_in);
    c.bench_function("eq15/(19) adaptive WMM, 11 inputs x 40 params", |b| {
        b.iter(|| {
            wmm.step(black_box(1e-3), black_box(&w_in), &mut w_out);
            black_box(&w_out);
        })
    });

    let mut adm = Admittance::new(g.admittance_config().unwrap()).unwrap();
    let a_in = AdmittanceInput {
        tau_nm: SVector::<f64, 4>::repeat(1.0),
        v_measured_rad_s: SVector::zeros(),
    };
    let mut v = SVector::<f64, 4>::zeros();
    adm.activate(&a_in);
    c.bench_function("admittance 4 wheels", |b| {
        b.iter(|| {
            adm.step(black_box(1e-3), black_box(&a_in), &mut v);
            black_box(&v);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
