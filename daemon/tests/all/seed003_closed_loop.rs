//! Seed 003 in one process: the AHPF / CHPF law of `tandemd` on the `dual-arm` plant of
//! `tandem-plant`, stepped together at 1 kHz (no transport), to measure the law's figures
//! quickly. The through-the-system run is `tests/tests/all/seed003.rs`.

use nalgebra::{SVector, Vector3};
use tandem_daemon::laws::ahpf::control::{
    Ahpf, AhpfGains, AhpfIn, GraspSource, Variant, PROJ_MAX, PROJ_MIN,
};
use tandem_daemon::laws::ahpf::trajectory::Trajectory;
use tandem_plant::dual_arm::{DualArmConfig, DualArmPlant, SurfaceKind};

struct Run {
    tip_rms_mm: f64,
    li_rms: f64,
    lt_rms: f64,
    com_err: f64,
    /// Largest |τ| the law asked for, N·m (before the plant's limit).
    tau_max: f64,
    /// Every estimate stayed within the projection's box.
    in_box: bool,
}

fn run(
    gains: AhpfGains,
    variant: Variant,
    surface: SurfaceKind,
    traj: Trajectory,
    secs: f64,
) -> Run {
    let cfg = DualArmConfig {
        surface,
        ..Default::default()
    };
    let mut p = DualArmPlant::new(cfg);
    let mut law = Ahpf::new(
        variant,
        gains,
        traj,
        Vector3::zeros(),
        surface.surface(),
        &p.model,
    );
    if variant == Variant::Chpf {
        // the configs' conventional scheme (scheme::seed003, the CHPF study)
        law.grasp = GraspSource::Model;
        law.force_integrals = false;
    }
    let k0 = law.theta_k;
    let dt = 1e-3;
    let n = (secs / dt) as usize;
    let tail = (5.0 / dt) as usize;
    let (mut e2, mut li2, mut lt2, mut k) = (0.0, 0.0, 0.0, 0usize);
    let (mut tau_max, mut in_box) = (0.0f64, true);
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
        assert!(
            o.tau.iter().all(|x| x.is_finite()),
            "non-finite torque at step {step}"
        );
        tau_max = tau_max.max(o.tau.amax());
        in_box &= law
            .theta_k
            .iter()
            .zip(k0.iter())
            .all(|(t, t0)| (PROJ_MIN * t0..=PROJ_MAX * t0).contains(t));
        let tau: SVector<f64, 6> = o.tau.map(|t| t.clamp(-100.0, 100.0));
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
    let com = nalgebra::Vector2::new(p.x_o.x, p.x_o.y);
    Run {
        tip_rms_mm: (e2 / k as f64).sqrt() * 1e3,
        li_rms: (li2 / k as f64).sqrt(),
        lt_rms: (lt2 / k as f64).sqrt(),
        com_err: (law.com.x_o - com).norm() / (p.model.r[2].norm()),
        tau_max,
        in_box,
    }
}

fn show(name: &str, v: &str, r: &Run) {
    eprintln!(
        "{name} {v}: tip {:.3} mm, λ_I {:.3} N, λ_t {:.3} N, COM {:.5}, |τ|max {:.1} N·m",
        r.tip_rms_mm, r.li_rms, r.lt_rms, r.com_err, r.tau_max
    );
}

/// The acceptance of issue 16 on the shipped profile, every scenario, in process.
#[test]
fn ahpf_meets_the_acceptance_in_every_scenario() {
    for (name, surface, traj) in [
        ("free", SurfaceKind::Free, Trajectory::Free),
        ("flat", SurfaceKind::Flat, Trajectory::Flat),
        ("curved", SurfaceKind::Curved, Trajectory::Curved),
    ] {
        let r = run(AhpfGains::STABLE, Variant::Ahpf, surface, traj, 20.0);
        show(name, "AHPF", &r);
        assert!(r.tip_rms_mm <= 1.0, "{name}: tip {:.3} mm", r.tip_rms_mm);
        assert!(r.li_rms <= 1.0, "{name}: λ_I {:.3} N", r.li_rms);
        assert!(r.lt_rms <= 1.0, "{name}: λ_t {:.3} N", r.lt_rms);
        assert!(r.com_err <= 0.01, "{name}: COM {:.5}", r.com_err);
    }
}

/// The defect this replaces an `#[ignore]` of: with the paper's gains the raw law (no
/// supervisor) ran its estimates away and its torque became non-finite 10.6 s into the
/// free-space run. With the projection of (45)–(49) every torque is finite and θ̂_k stays in
/// its box, for 60 s (past the 32 s at which this trajectory drives arm 2 through its elbow
/// singularity, see `tandem_model::dual_arm`).
#[test]
fn ahpf_free_space() {
    let r = run(
        AhpfGains::PAPER,
        Variant::Ahpf,
        SurfaceKind::Free,
        Trajectory::Free,
        20.0,
    );
    show("free (paper)", "AHPF", &r);
    assert!(r.in_box);
    assert!(r.tip_rms_mm <= 1.0, "tip {:.3} mm", r.tip_rms_mm);
    let r = run(
        AhpfGains::PAPER,
        Variant::Ahpf,
        SurfaceKind::Free,
        Trajectory::Free,
        60.0,
    );
    show("free (paper, 60 s)", "AHPF", &r);
    assert!(r.in_box);
}

/// The paper's claim that the conventional scheme loses internal-force control: CHPF as the
/// configs run it (grasp geometry from its nominal kinematics, force errors proportional
/// only) against AHPF, internal-force error at least 5× (why it needs that CHPF:
/// `tandem_daemon::scheme::seed003`).
#[test]
fn chpf_internal_force_error_is_at_least_five_times_ahpf() {
    for (name, surface, traj) in [
        ("free", SurfaceKind::Free, Trajectory::Free),
        ("flat", SurfaceKind::Flat, Trajectory::Flat),
        ("curved", SurfaceKind::Curved, Trajectory::Curved),
    ] {
        let a = run(AhpfGains::STABLE, Variant::Ahpf, surface, traj, 20.0);
        let c = run(AhpfGains::STABLE, Variant::Chpf, surface, traj, 20.0);
        show(name, "CHPF", &c);
        let ratio = c.li_rms / a.li_rms;
        eprintln!("{name}: CHPF/AHPF internal-force error {ratio:.1}");
        assert!(ratio >= 5.0, "{name}: ratio {ratio:.2}");
    }
}
