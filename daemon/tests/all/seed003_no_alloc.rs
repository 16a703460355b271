//! `step` of the seed-003 site controller (AHPF and CHPF, on every surface) allocates nothing
//! after warm-up (counting global allocator), with the `dual-arm` plant closing the loop
//! outside the counted region.

use nalgebra::Vector3;
use tandem_daemon::controller::seed003::{NoTelemetry, Seed003Robot};
use tandem_daemon::laws::ahpf::control::{Ahpf, AhpfGains, Variant};
use tandem_daemon::laws::ahpf::trajectory::Trajectory;
use tandem_daemon::scheme::RoleController;
use tandem_daemon::site::io::{SiteIn, SiteOut};
use tandem_plant::dual_arm::{DualArmConfig, DualArmPlant, SurfaceKind};
use tandem_runtime::alloc::counted;

fn site_in(p: &DualArmPlant, k: usize) -> SiteIn {
    let mut s = SiteIn {
        t_s: k as f64 * 1e-3,
        dt_s: 1e-3,
        ..Default::default()
    };
    let j = &mut s.plants[0];
    j.present = true;
    j.fresh = true;
    j.state.count = 6;
    j.state.wrench_count = 6;
    j.state.q[..6].copy_from_slice(p.q.as_slice());
    j.state.qd[..6].copy_from_slice(p.qd.as_slice());
    let xe = p.model.flange_poses(p.q.as_slice());
    j.state.q[6..9].copy_from_slice(xe[0].as_slice());
    j.state.q[9..12].copy_from_slice(xe[1].as_slice());
    j.state.wrench.copy_from_slice(p.f_e.as_slice());
    let tip = p.tip();
    j.state.base_pose = [tip.x, tip.y, tip.z];
    s
}

#[test]
fn seed003_step_does_not_allocate() {
    for (surface, traj) in [
        (SurfaceKind::Free, Trajectory::Free),
        (SurfaceKind::Curved, Trajectory::Curved),
    ] {
        for variant in [Variant::Ahpf, Variant::Chpf] {
            let mut p = DualArmPlant::new(DualArmConfig {
                surface,
                ..Default::default()
            });
            let law = Ahpf::new(
                variant,
                AhpfGains {
                    l_k: 0.002,
                    ..AhpfGains::PAPER
                },
                traj,
                Vector3::zeros(),
                surface.surface(),
                &p.model,
            );
            let mut c = Seed003Robot::new(law, NoTelemetry);
            let mut out = SiteOut::default();
            c.activate(&site_in(&p, 0));
            let mut total = 0;
            for k in 0..1000 {
                let i = site_in(&p, k);
                let ((), n) = counted(|| c.step(&i, &mut out));
                if k >= 10 {
                    total += n;
                }
                let tau =
                    nalgebra::SVector::<f64, 6>::from_column_slice(&out.plants[0].torque[..6]);
                p.step(&tau.map(|t| t.clamp(-100.0, 100.0)), 1e-3);
            }
            assert_eq!(total, 0, "{variant:?} {surface:?} step allocated");
            assert_eq!(c.counters.safe_cycles, 0);
        }
    }
}
