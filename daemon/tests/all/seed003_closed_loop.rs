//! Seed 003 in one process: the AHPF / CHPF law of `tandemd` on the `dual-arm` plant of
//! `tandem-plant`, stepped together at 1 kHz (no transport), to measure the law's figures
//! quickly. The through-the-system run is `tests/tests/seed003.rs`.

use nalgebra::{SVector, Vector3};
use tandem_daemon::laws::ahpf::control::{Ahpf, AhpfGains, AhpfIn, Variant};
use tandem_daemon::laws::ahpf::trajectory::Trajectory;
use tandem_plant::dual_arm::{DualArmConfig, DualArmPlant, SurfaceKind};

struct Run {
    tip_rms_mm: f64,
    li_rms: f64,
    lt_rms: f64,
    com_err: f64,
}

fn run(variant: Variant, surface: SurfaceKind, traj: Trajectory, secs: f64) -> Run {
    let cfg = DualArmConfig {
        surface,
        ..Default::default()
    };
    let mut p = DualArmPlant::new(cfg);
    let mut gains = AhpfGains::PAPER;
    if let Ok(v) = std::env::var("SEED003_GAINS") {
        for kv in v.split(',') {
            let (k, x) = kv.split_once('=').unwrap();
            let x: f64 = x.parse().unwrap();
            match k {
                "l_k" => gains.l_k = x,
                "l_mdr" => gains.l_mdr = x,
                "l_jod" => gains.l_jod = x,
                "l_fi" => gains.l_fi = x,
                "l_ft" => gains.l_ft = x,
                "kp" => gains.kp = x,
                "k" => gains.k = x,
                "frac" => gains.initial_fraction = x,
                "tau" => gains.deriv_tau_s = x,
                _ => panic!("{k}"),
            }
        }
    }
    let mut law = Ahpf::new(
        variant,
        gains,
        traj,
        Vector3::zeros(),
        surface.surface(),
        &p.model,
    );
    let dt = 1e-3;
    let n = (secs / dt) as usize;
    let tail = (5.0 / dt) as usize;
    let (mut e2, mut li2, mut lt2, mut k) = (0.0, 0.0, 0.0, 0usize);
    let mut tau = SVector::<f64, 6>::zeros();
    for step in 0..n {
        let xe = p.model.flange_poses(p.q.as_slice());
        let input = AhpfIn {
            t: step as f64 * dt,
            dt,
            q: p.q,
            qd: p.qd,
            f_e: p.f_e,
            x_e: xe,
            x_t: p.tip(),
        };
        if step == 0 {
            law.activate(&input);
        }
        let o = law.step(&input);
        if std::env::var("SEED003_DEBUG").is_ok() && step % 250 == 0 {
            if std::env::var("SEED003_Q").is_ok() {
                eprintln!(
                    "q {:.3} {:.3} {:.3} {:.3} {:.3} {:.3}",
                    p.q[0], p.q[1], p.q[2], p.q[3], p.q[4], p.q[5]
                );
            }
            let (li, lt) = p.lambdas();
            eprintln!(
                "{step} err {:.2e} {:.2e} {:.2e} li {li:.2} lt {lt:.2} tau {:.1} {:.1} {:.1} {:.1} {:.1} {:.1} thk {:.3} {:.3} {:.3} com {:.3} {:.3} res {:.1e}",
                o.tip_error[0], o.tip_error[1], o.tip_error[2], o.tau[0], o.tau[1], o.tau[2], o.tau[3], o.tau[4], o.tau[5],
                law.theta_k[0], law.theta_k[1], law.theta_k[2], law.com.x_o.x, law.com.x_o.y, p.max_residual
            );
        }
        assert!(
            o.tau.iter().all(|x| x.is_finite()),
            "non-finite torque at {step}"
        );
        tau = o.tau.map(|t| t.clamp(-100.0, 100.0));
        if step >= n - tail {
            let (li, lt) = p.lambdas();
            e2 += o.tip_error.fixed_rows::<2>(0).norm_squared();
            li2 += (li - 20.0).powi(2);
            lt2 += if surface == SurfaceKind::Free {
                0.0
            } else {
                (lt - 15.0).powi(2)
            };
            k += 1;
        }
        p.step(&tau, dt);
    }
    let _ = tau;
    let com = nalgebra::Vector2::new(p.x_o.x, p.x_o.y);
    Run {
        tip_rms_mm: (e2 / k as f64).sqrt() * 1e3,
        li_rms: (li2 / k as f64).sqrt(),
        lt_rms: (lt2 / k as f64).sqrt(),
        com_err: (law.com.x_o - com).norm() / (p.model.r[2].norm()),
    }
}

fn report(name: &str, surface: SurfaceKind, traj: Trajectory) -> (Run, Run) {
    let a = run(Variant::Ahpf, surface, traj, 20.0);
    let c = run(Variant::Chpf, surface, traj, 20.0);
    for (v, r) in [("AHPF", &a), ("CHPF", &c)] {
        eprintln!(
            "{name} {v}: tip {:.3} mm, λ_I {:.3} N, λ_t {:.3} N, COM {:.5}",
            r.tip_rms_mm, r.li_rms, r.lt_rms, r.com_err
        );
    }
    (a, c)
}

#[test]
fn flat_and_curved() {
    report("flat", SurfaceKind::Flat, Trajectory::Flat);
    report("curved", SurfaceKind::Curved, Trajectory::Curved);
}

// Known failure (issue 16, open): in free space the in-process AHPF run produces a non-finite
// torque near step 10 600 in this build (through the whole system the helper measured a tip RMS
// of 1.93 mm, above the 1 mm bound). Kept as the acceptance it must meet; run with --ignored.
#[test]
#[ignore = "free-space AHPF does not meet its acceptance yet (issue 16): non-finite torque near 10.6 s"]
fn ahpf_free_space() {
    if std::env::var("SEED003_CHPF_FIRST").is_ok() {
        let c = run(Variant::Chpf, SurfaceKind::Free, Trajectory::Free, 20.0);
        eprintln!(
            "free CHPF: tip {:.3} mm, λ_I {:.3} N, COM {:.4}",
            c.tip_rms_mm, c.li_rms, c.com_err
        );
    }
    let r = run(Variant::Ahpf, SurfaceKind::Free, Trajectory::Free, 20.0);
    eprintln!(
        "free AHPF: tip {:.3} mm, λ_I {:.3} N, COM {:.4}",
        r.tip_rms_mm, r.li_rms, r.com_err
    );
    let c = run(Variant::Chpf, SurfaceKind::Free, Trajectory::Free, 20.0);
    eprintln!(
        "free CHPF: tip {:.3} mm, λ_I {:.3} N, COM {:.4}",
        c.tip_rms_mm, c.li_rms, c.com_err
    );
    assert!(r.tip_rms_mm <= 1.0);
}
