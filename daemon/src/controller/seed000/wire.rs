//! The controller's edges: the wire's [`TaskSignal`] ↔ law packets, non-finite values → 0.

use nalgebra::{SMatrix, SVector};
use tandem_ipc::TaskSignal;

use crate::laws::force_filter::FilteredKinematics;
use crate::laws::teleop_primary::SitePacket;

/// `v`, or 0 if it is not finite.
pub(super) fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// A received channel as a law packet (the remote x̃̈, f̃̇ are not on the wire → 0, see the
/// `seed000` module doc).
pub(super) fn packet_in<const N: usize>(s: &TaskSignal) -> SitePacket<N> {
    let mut p = SitePacket::<N>::default();
    let dim = (s.dim as usize).min(N);
    for i in 0..dim {
        p.kin.x_m[i] = finite_or_zero(s.x[i]);
        p.kin.xdot_m_s[i] = finite_or_zero(s.xd[i]);
        p.force.f_n[i] = finite_or_zero(s.f[i]);
    }
    p
}

/// A law packet as a wire channel (non-finite values sent as 0).
pub(super) fn signal_out<const N: usize>(
    kin: &FilteredKinematics<N>,
    f: &SVector<f64, N>,
) -> TaskSignal {
    let mut s = TaskSignal {
        dim: N as u32,
        ..Default::default()
    };
    for i in 0..N {
        s.x[i] = finite_or_zero(kin.x_m[i]);
        s.xd[i] = finite_or_zero(kin.xdot_m_s[i]);
        s.f[i] = finite_or_zero(f[i]);
    }
    s
}

/// Every entry of `m` is finite.
pub(super) fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}
