//! `step` of both seed-001 site controllers (operator and VE) allocates nothing (counting global
//! allocator, per thread), with fresh, stale and returning links.

use tandem_daemon::controller::seed001::{RehabOperator, VeController, VeGains};
use tandem_daemon::scheme::RoleController;
use tandem_daemon::site::io::{SiteIn, SiteOut};
use tandem_model::telerehab::VeParams;
use tandem_runtime::alloc::counted;

fn input(k: usize) -> SiteIn {
    let mut i = SiteIn {
        t_s: k as f64 * 1e-3,
        dt_s: 1e-3,
        ..Default::default()
    };
    let s = (k as f64 * 1e-3).sin();
    for d in [&mut i.devices[0], &mut i.plants[0]] {
        d.present = true;
        d.fresh = true;
        d.state.count = 12;
        for j in 0..9 {
            d.state.q[j] = 0.05 * s + 0.01 * j as f64;
            d.state.qd[j] = 0.1;
        }
        d.state.q[12] = 0.3;
        d.state.wrench = [0.5, -0.2, 0.1, 0.0, 0.3, 0.0];
    }
    for l in 0..3 {
        i.links[l].present = true;
        // link 1 goes stale for a while: the VE holds, then re-couples
        i.links[l].fresh = !(l == 1 && (500..800).contains(&k));
        i.links[l].packet.channels[0].dim = 3;
        i.links[l].packet.channels[0].x[0] = 0.01 * s;
        i.links[l].packet.channels[0].f[1] = 0.2;
    }
    i
}

#[test]
fn seed001_steps_do_not_allocate() {
    let mut op = RehabOperator::default();
    let gains = VeGains {
        zeta: [0.45, 0.2, 0.35],
        ..Default::default()
    };
    let mut ve = VeController::new(gains, VeParams::default(), &[0, 1, 2], &[0, 1, 2]).unwrap();
    let mut out = SiteOut::default();
    op.activate(&input(0));
    ve.activate(&input(0));
    for k in 0..50 {
        op.step(&input(k), &mut out);
        ve.step(&input(k), &mut out);
    }
    let ((), n) = counted(|| {
        for k in 50..2050 {
            op.step(&input(k), &mut out);
            ve.step(&input(k), &mut out);
        }
    });
    assert_eq!(n, 0, "a seed-001 step allocated");
    assert_eq!(
        ve.figures.holds, 1,
        "the stale link's hold: {:?}",
        ve.figures
    );
    assert!(ve.figures.engaged && ve.figures.hold_cycles >= 300);
    assert!(out.plants[0].torque.iter().all(|t| t.is_finite()));
}
