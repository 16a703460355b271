//! Hot-path timings: FK+J, RNEA, M, C, regressor for the Gen3 and the full WMM.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector};
use tandem_model::*;

fn gen3(c: &mut Criterion) {
    let ch = gen3_chain();
    let q = SVector::<f64, 7>::from_fn(|i, _| 0.3 * i as f64 - 0.8);
    let qd = SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64);
    let a = SVector::<f64, 7>::from_fn(|i, _| 0.5 - 0.1 * i as f64);
    let base = BaseMotion::default();
    c.bench_function("gen3/fk+jacobian", |b| {
        b.iter(|| {
            let fr = ch.frames(black_box(&q));
            ch.jacobian(&fr)
        })
    });
    c.bench_function("gen3/rnea", |b| {
        b.iter(|| ch.rnea(black_box(&q), &qd, &a, &base))
    });
    c.bench_function("gen3/mass_matrix(fk+crba)", |b| {
        b.iter(|| ch.mass_matrix(&ch.frames(black_box(&q))))
    });
    c.bench_function("gen3/coriolis_matrix", |b| {
        let fr = ch.frames(&q);
        b.iter(|| ch.coriolis_matrix(black_box(&fr), &qd))
    });
    c.bench_function("gen3/regressor(fk+Y)", |b| {
        b.iter(|| {
            let fr = ch.frames(black_box(&q));
            let mut y = SMatrix::<f64, 7, GEN3_PARAMS>::zeros();
            let _ = ch.regressor_into(&fr, &qd, &qd, &a, &mut y, 0);
            y
        })
    });
    c.bench_function("gen3/grad_H", |b| {
        b.iter(|| manipulability_gradient(&ch, &ch.frames(black_box(&q))))
    });
}

fn wmm(c: &mut Criterion) {
    let w = Wmm::default();
    let q = q_re0();
    let v = SVector::<f64, 11>::from_fn(|i, _| 0.2 * (i as f64).cos());
    let a = SVector::<f64, 11>::from_fn(|i, _| 0.1 * i as f64);
    c.bench_function("wmm/j1+j2+j1dot_v", |b| {
        b.iter(|| {
            let q = black_box(&q);
            (w.j1(q), w.j2(q), w.j1_dot_v(q, &v))
        })
    });
    c.bench_function("wmm/terms(J1,J2,J1dot,M,C,G)", |b| {
        b.iter(|| w.terms(black_box(&q), &v))
    });
    c.bench_function("wmm/inverse_dynamics", |b| {
        b.iter(|| w.inverse_dynamics(black_box(&q), &v, &a))
    });
    c.bench_function("wmm/mass_matrix", |b| {
        b.iter(|| w.mass_matrix(black_box(&q)))
    });
    c.bench_function("wmm/coriolis_matrix", |b| {
        b.iter(|| w.coriolis_matrix(black_box(&q), &v))
    });
    c.bench_function("wmm/regressor", |b| {
        b.iter(|| w.regressor(black_box(&q), &v, &v, &a))
    });
    c.bench_function("wmm/forward_dynamics", |b| {
        b.iter(|| w.forward_dynamics(black_box(&q), &v, &a, &nalgebra::Vector3::zeros()))
    });
    c.bench_function("wmm/pinv_task_priority", |b| {
        b.iter(|| {
            let j1 = w.j1(black_box(&q));
            let j2 = w.j2(&q);
            let j1p = pinv(&j1)?;
            let n1 = null_projector(&j1, &j1p);
            let j2n1 = j2 * n1;
            let j2n1p = damped_pinv(&j2n1, &SMatrix::<f64, 11, 11>::identity(), 0.01)?;
            Some(null_projector(&j2n1, &j2n1p))
        })
    });
}

criterion_group!(benches, gen3, wmm);
criterion_main!(benches);
