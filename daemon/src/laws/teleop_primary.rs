//! Required Cartesian velocities of the primary teleoperation subsystem (first local robot ↔ the
//! WMM's end-effector): Eqs. (38), (39) without delay and (60), (61) with delay.
//!
//! The delayed laws are split by site. Each site computes its law from its own signals and the
//! latest packet received from the other site, which is the other site's filtered signals
//! delayed by the channel: the operator site evaluates (60) with {x̃_ee, x̃̇_ee, f̃_ee}(t − T2), the
//! robot site evaluates (61) with {x̃_1lo, x̃̇_1lo, f̃_1h}(t − T1). With a current packet (T = 0)
//! (60)/(61) are algebraically (38)/(39) (tested).
//!
//! Reference accelerations: (60)/(61) are affine in their inputs with constant gains, so
//! d/dt ẋʳ is the same linear map applied to the input derivatives (x → ẋ measured,
//! x̃ → x̃̇, x̃̇ → x̃̈ = C(ẋ − x̃̇), f̃ → f̃̇ = C(f − f̃)); for a constant delay d/dt[y(t − T)] = ẏ(t − T),
//! which is why a [`SitePacket`] carries x̃̈ and f̃̇ too. No numerical differentiation anywhere.

use nalgebra::SVector;

use super::force_filter::{FilteredForce, FilteredKinematics};
pub use super::teleop_site::{
    PointMeasurement, RequiredMotion, SitePacket, TeleopGains, TeleopSiteInput, TeleopSiteOutput,
};
use super::teleop_site::{SiteEquation, TeleopSite};

/// Eq. (38), no delay: the first local robot's required velocity
/// ẋʳ_1lo = k_p1⁻¹{x̃̇_ee + Λ1(x̃_ee − k_p1 x_1lo) − Υ1[f̃_ee − (k_f1 + k_p1) f̃_1h]} − ε1 x̃̇_1lo.
#[allow(clippy::too_many_arguments)]
pub fn eq38_local_required_velocity<const N: usize>(
    g: &TeleopGains<N>,
    x_1lo_m: &SVector<f64, N>,
    xt_dot_1lo_m_s: &SVector<f64, N>,
    ft_1h_n: &SVector<f64, N>,
    xt_ee_m: &SVector<f64, N>,
    xt_dot_ee_m_s: &SVector<f64, N>,
    ft_ee_n: &SVector<f64, N>,
) -> SVector<f64, N> {
    let braces = xt_dot_ee_m_s
        + g.lambda_per_s
            .component_mul(&(xt_ee_m - g.k_p.component_mul(x_1lo_m)))
        - g.upsilon_s_per_kg
            .component_mul(&(ft_ee_n - (g.k_f + g.k_p).component_mul(ft_1h_n)));
    braces.component_div(&g.k_p) - g.epsilon.component_mul(xt_dot_1lo_m_s)
}

/// Eq. (39), no delay: the end-effector's required velocity
/// ẋʳ_ee = k_p1 x̃̇_1lo + Λ1(k_p1 x̃_1lo − x_ee) + Υ1 k_f1 f̃_1h − ε1 x̃̇_ee.
pub fn eq39_remote_required_velocity<const N: usize>(
    g: &TeleopGains<N>,
    x_ee_m: &SVector<f64, N>,
    xt_dot_ee_m_s: &SVector<f64, N>,
    xt_1lo_m: &SVector<f64, N>,
    xt_dot_1lo_m_s: &SVector<f64, N>,
    ft_1h_n: &SVector<f64, N>,
) -> SVector<f64, N> {
    g.k_p.component_mul(xt_dot_1lo_m_s)
        + g.lambda_per_s
            .component_mul(&(g.k_p.component_mul(xt_1lo_m) - x_ee_m))
        + g.upsilon_s_per_kg
            .component_mul(&g.k_f.component_mul(ft_1h_n))
        - g.epsilon.component_mul(xt_dot_ee_m_s)
}

/// Eq. (60), operator site with delay:
/// ẋʳ_1lo = k_p1⁻¹{e^{−sT2}(x̃̇_ee + Λ1 x̃_ee) − Λ1 k_p1 x_1lo − Υ1[e^{−sT2} f̃_ee − (k_f1 + k_p1) f̃_1h]} − ε1 x̃̇_1lo.
///
/// `remote` is the robot packet as received (i.e. already delayed by T2); `x_1lo_m`,
/// `xdot_1lo_m_s` are the measured device position/velocity; `own`, `own_force` its filtered
/// signals. Returns ẋʳ_1lo and its analytic derivative.
pub fn eq60_local_required_motion<const N: usize>(
    g: &TeleopGains<N>,
    x_1lo_m: &SVector<f64, N>,
    xdot_1lo_m_s: &SVector<f64, N>,
    own: &FilteredKinematics<N>,
    own_force: &FilteredForce<N>,
    remote: &SitePacket<N>,
) -> RequiredMotion<N> {
    // The law is affine in its signals with constant gains: evaluate it on the values, then on
    // their derivatives.
    let law = |x_lo: &SVector<f64, N>,
               xt_dot_lo: &SVector<f64, N>,
               ft_h: &SVector<f64, N>,
               rem_x: &SVector<f64, N>,
               rem_xdot: &SVector<f64, N>,
               rem_f: &SVector<f64, N>| {
        let braces = (rem_xdot + g.lambda_per_s.component_mul(rem_x))
            - g.lambda_per_s.component_mul(&g.k_p.component_mul(x_lo))
            - g.upsilon_s_per_kg
                .component_mul(&(rem_f - (g.k_f + g.k_p).component_mul(ft_h)));
        braces.component_div(&g.k_p) - g.epsilon.component_mul(xt_dot_lo)
    };
    RequiredMotion {
        xdot_m_s: law(
            x_1lo_m,
            &own.xdot_m_s,
            &own_force.f_n,
            &remote.kin.x_m,
            &remote.kin.xdot_m_s,
            &remote.force.f_n,
        ),
        xddot_m_s2: law(
            xdot_1lo_m_s,
            &own.xddot_m_s2,
            &own_force.fdot_n_s,
            &remote.kin.xdot_m_s,
            &remote.kin.xddot_m_s2,
            &remote.force.fdot_n_s,
        ),
    }
}

/// Eq. (61), robot site with delay:
/// ẋʳ_ee = e^{−sT1} k_p1(x̃̇_1lo + Λ1 x̃_1lo) − Λ1 x_ee + e^{−sT1} k_f1 Υ1 f̃_1h − ε1 x̃̇_ee.
///
/// `remote` is the operator packet as received (delayed by T1); `x_ee_m`, `xdot_ee_m_s` the
/// measured EE position/velocity; `own` its filtered signals. Returns ẋʳ_ee and its derivative.
pub fn eq61_remote_required_motion<const N: usize>(
    g: &TeleopGains<N>,
    x_ee_m: &SVector<f64, N>,
    xdot_ee_m_s: &SVector<f64, N>,
    own: &FilteredKinematics<N>,
    remote: &SitePacket<N>,
) -> RequiredMotion<N> {
    let law = |x_ee: &SVector<f64, N>,
               xt_dot_ee: &SVector<f64, N>,
               rem_x: &SVector<f64, N>,
               rem_xdot: &SVector<f64, N>,
               rem_f: &SVector<f64, N>| {
        g.k_p
            .component_mul(&(rem_xdot + g.lambda_per_s.component_mul(rem_x)))
            - g.lambda_per_s.component_mul(x_ee)
            + g.k_f
                .component_mul(&g.upsilon_s_per_kg.component_mul(rem_f))
            - g.epsilon.component_mul(xt_dot_ee)
    };
    RequiredMotion {
        xdot_m_s: law(
            x_ee_m,
            &own.xdot_m_s,
            &remote.kin.x_m,
            &remote.kin.xdot_m_s,
            &remote.force.f_n,
        ),
        xddot_m_s2: law(
            xdot_ee_m_s,
            &own.xddot_m_s2,
            &remote.kin.xdot_m_s,
            &remote.kin.xddot_m_s2,
            &remote.force.fdot_n_s,
        ),
    }
}

/// (60) as a [`SiteEquation`]: the operator-site primary law.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Eq60;

impl<const N: usize> SiteEquation<N> for Eq60 {
    type Input = TeleopSiteInput<N>;

    fn own(input: &TeleopSiteInput<N>) -> &PointMeasurement<N> {
        &input.own
    }

    fn required_motion(
        &self,
        g: &TeleopGains<N>,
        m: &PointMeasurement<N>,
        kin: &FilteredKinematics<N>,
        force: &FilteredForce<N>,
        input: &TeleopSiteInput<N>,
    ) -> RequiredMotion<N> {
        eq60_local_required_motion(g, &m.x_m, &m.xdot_m_s, kin, force, &input.remote)
    }
}

/// (61) as a [`SiteEquation`]: the robot-site primary law.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Eq61;

impl<const N: usize> SiteEquation<N> for Eq61 {
    type Input = TeleopSiteInput<N>;

    fn own(input: &TeleopSiteInput<N>) -> &PointMeasurement<N> {
        &input.own
    }

    fn required_motion(
        &self,
        g: &TeleopGains<N>,
        m: &PointMeasurement<N>,
        kin: &FilteredKinematics<N>,
        _force: &FilteredForce<N>,
        input: &TeleopSiteInput<N>,
    ) -> RequiredMotion<N> {
        eq61_remote_required_motion(g, &m.x_m, &m.xdot_m_s, kin, &input.remote)
    }
}

/// Operator-site primary law: filters of x_1lo and f_1h (17) + Eq. (60).
pub type PrimaryOperatorSite<const N: usize> = TeleopSite<Eq60, N>;

/// Robot-site primary law: filters of x_ee and f_ee (17) + Eq. (61).
pub type PrimaryRobotSite<const N: usize> = TeleopSite<Eq61, N>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::{Law, LawError};
    use nalgebra::Vector3;

    pub(crate) fn table2_primary() -> TeleopGains<3> {
        TeleopGains {
            k_p: Vector3::repeat(3.0),
            k_f: Vector3::repeat(6.0),
            lambda_per_s: Vector3::repeat(4.8),
            upsilon_s_per_kg: Vector3::repeat(0.01),
            epsilon: Vector3::repeat(-1.2),
            bandwidth_rad_s: Vector3::repeat(50.0),
        }
    }

    fn v(a: f64, b: f64, c: f64) -> Vector3<f64> {
        Vector3::new(a, b, c)
    }

    fn kin(x: Vector3<f64>, xd: Vector3<f64>, xdd: Vector3<f64>) -> FilteredKinematics<3> {
        FilteredKinematics {
            x_m: x,
            xdot_m_s: xd,
            xddot_m_s2: xdd,
        }
    }

    fn frc(f: Vector3<f64>, fd: Vector3<f64>) -> FilteredForce<3> {
        FilteredForce {
            f_n: f,
            fdot_n_s: fd,
        }
    }

    #[test]
    fn eq38_hand_case() {
        // 1-D by hand: k_p=3, k_f=6, Λ=4.8, Υ=0.01, ε=-1.2;
        // x_1lo=0.1, x̃̇_1lo=0.2, f̃_1h=1, x̃_ee=0.2, x̃̇_ee=0.5, f̃_ee=3
        // braces = 0.5 + 4.8(0.2 − 0.3) − 0.01(3 − 9·1) = 0.5 − 0.48 + 0.06 = 0.08
        // ẋʳ = 0.08/3 + 1.2·0.2 = 0.026667 + 0.24
        let g = table2_primary();
        let r = eq38_local_required_velocity(
            &g,
            &Vector3::repeat(0.1),
            &Vector3::repeat(0.2),
            &Vector3::repeat(1.0),
            &Vector3::repeat(0.2),
            &Vector3::repeat(0.5),
            &Vector3::repeat(3.0),
        );
        assert!((r[0] - (0.08 / 3.0 + 0.24)).abs() < 1e-12, "{r}");
    }

    #[test]
    fn eq39_hand_case() {
        // ẋʳ_ee = 3·0.2 + 4.8(3·0.1 − 0.25) + 0.01·6·1 + 1.2·0.4 = 0.6 + 0.24 + 0.06 + 0.48
        let g = table2_primary();
        let r = eq39_remote_required_velocity(
            &g,
            &Vector3::repeat(0.25),
            &Vector3::repeat(0.4),
            &Vector3::repeat(0.1),
            &Vector3::repeat(0.2),
            &Vector3::repeat(1.0),
        );
        assert!((r[1] - 1.38).abs() < 1e-12, "{r}");
    }

    #[test]
    fn delayed_laws_reduce_to_undelayed_with_current_packets() {
        let g = table2_primary();
        let lo = kin(v(0.1, -0.2, 0.05), v(0.3, 0.1, -0.2), v(1.0, 2.0, 3.0));
        let lo_f = frc(v(1.0, -2.0, 0.5), v(4.0, 5.0, 6.0));
        let ee = kin(v(0.31, -0.55, 0.2), v(0.8, 0.2, -0.7), v(-1.0, 0.0, 2.0));
        let ee_f = frc(v(3.0, 1.0, -4.0), v(0.0, 1.0, 2.0));
        let x_1lo = v(0.11, -0.19, 0.04);
        let x_ee = v(0.3, -0.56, 0.21);
        let op = eq60_local_required_motion(
            &g,
            &x_1lo,
            &v(0.0, 0.0, 0.0),
            &lo,
            &lo_f,
            &SitePacket {
                kin: ee,
                force: ee_f,
            },
        );
        let ref38 = eq38_local_required_velocity(
            &g,
            &x_1lo,
            &lo.xdot_m_s,
            &lo_f.f_n,
            &ee.x_m,
            &ee.xdot_m_s,
            &ee_f.f_n,
        );
        assert!((op.xdot_m_s - ref38).norm() < 1e-12);
        let rob = eq61_remote_required_motion(
            &g,
            &x_ee,
            &v(0.0, 0.0, 0.0),
            &ee,
            &SitePacket {
                kin: lo,
                force: lo_f,
            },
        );
        let ref39 = eq39_remote_required_velocity(
            &g,
            &x_ee,
            &ee.xdot_m_s,
            &lo.x_m,
            &lo.xdot_m_s,
            &lo_f.f_n,
        );
        assert!((rob.xdot_m_s - ref39).norm() < 1e-12);
    }

    /// Eq. (40): ρ̄_1re − k_p1 ρ̄_1lo = [(1 + ε1)s + Λ1] 𝒳̃1 + (Λ1 + s) 𝒳1 holds identically.
    #[test]
    fn eq40_identity_holds() {
        let g = table2_primary();
        let lo = kin(v(0.1, -0.2, 0.05), v(0.3, 0.1, -0.2), v(0.0, 0.0, 0.0));
        let lo_f = frc(v(1.0, -2.0, 0.5), v(0.0, 0.0, 0.0));
        let ee = kin(v(0.31, -0.55, 0.2), v(0.8, 0.2, -0.7), v(0.0, 0.0, 0.0));
        let ee_f = frc(v(3.0, 1.0, -4.0), v(0.0, 0.0, 0.0));
        let (x_1lo, xd_1lo) = (v(0.11, -0.19, 0.04), v(0.2, 0.3, -0.1));
        let (x_ee, xd_ee) = (v(0.3, -0.56, 0.21), v(0.7, 0.1, -0.3));
        let r_lo = eq38_local_required_velocity(
            &g,
            &x_1lo,
            &lo.xdot_m_s,
            &lo_f.f_n,
            &ee.x_m,
            &ee.xdot_m_s,
            &ee_f.f_n,
        );
        let r_ee = eq39_remote_required_velocity(
            &g,
            &x_ee,
            &ee.xdot_m_s,
            &lo.x_m,
            &lo.xdot_m_s,
            &lo_f.f_n,
        );
        let rho_lo = r_lo - xd_1lo - g.upsilon_s_per_kg.component_mul(&lo_f.f_n); // (25)
        let rho_re = r_ee - xd_ee - g.upsilon_s_per_kg.component_mul(&ee_f.f_n); // (32)
        let lhs = rho_re - g.k_p.component_mul(&rho_lo);
        let xt = g.k_p.component_mul(&lo.x_m) - ee.x_m;
        let xt_dot = g.k_p.component_mul(&lo.xdot_m_s) - ee.xdot_m_s;
        let x = g.k_p.component_mul(&x_1lo) - x_ee;
        let x_dot = g.k_p.component_mul(&xd_1lo) - xd_ee;
        let rhs = (Vector3::repeat(1.0) + g.epsilon).component_mul(&xt_dot)
            + g.lambda_per_s.component_mul(&xt)
            + g.lambda_per_s.component_mul(&x)
            + x_dot;
        assert!((lhs - rhs).norm() < 1e-12, "{lhs} vs {rhs}");
    }

    #[test]
    fn acceleration_is_derivative_of_velocity() {
        // Advance every input linearly along its stated derivative and compare the finite
        // difference of ẋʳ with the analytic ẍʳ (exact for an affine law).
        let g = table2_primary();
        let lo = kin(v(0.1, -0.2, 0.05), v(0.3, 0.1, -0.2), v(1.0, 2.0, 3.0));
        let lo_f = frc(v(1.0, -2.0, 0.5), v(4.0, 5.0, 6.0));
        let ee = kin(v(0.31, -0.55, 0.2), v(0.8, 0.2, -0.7), v(-1.0, 0.0, 2.0));
        let ee_f = frc(v(3.0, 1.0, -4.0), v(0.0, 1.0, 2.0));
        let (x, xd) = (v(0.11, -0.19, 0.04), v(0.2, 0.3, -0.1));
        let h = 1e-6;
        let adv_k = |k: &FilteredKinematics<3>| {
            kin(
                k.x_m + k.xdot_m_s * h,
                k.xdot_m_s + k.xddot_m_s2 * h,
                k.xddot_m_s2,
            )
        };
        let adv_f = |f: &FilteredForce<3>| frc(f.f_n + f.fdot_n_s * h, f.fdot_n_s);
        let pk = SitePacket {
            kin: ee,
            force: ee_f,
        };
        let pk2 = SitePacket {
            kin: adv_k(&ee),
            force: adv_f(&ee_f),
        };
        let a = eq60_local_required_motion(&g, &x, &xd, &lo, &lo_f, &pk);
        let b =
            eq60_local_required_motion(&g, &(x + xd * h), &xd, &adv_k(&lo), &adv_f(&lo_f), &pk2);
        assert!(((b.xdot_m_s - a.xdot_m_s) / h - a.xddot_m_s2).norm() < 1e-6);
        let pk = SitePacket {
            kin: lo,
            force: lo_f,
        };
        let pk2 = SitePacket {
            kin: adv_k(&lo),
            force: adv_f(&lo_f),
        };
        let a = eq61_remote_required_motion(&g, &x, &xd, &ee, &pk);
        let b = eq61_remote_required_motion(&g, &(x + xd * h), &xd, &adv_k(&ee), &pk2);
        assert!(((b.xdot_m_s - a.xdot_m_s) / h - a.xddot_m_s2).norm() < 1e-6);
    }

    #[test]
    fn validate_rejects_epsilon_below_bound() {
        let mut g = table2_primary();
        g.epsilon = Vector3::repeat(-2.2);
        assert!(matches!(
            g.validate(),
            Err(LawError::InvalidGain {
                field: "epsilon",
                ..
            })
        ));
        g.epsilon = Vector3::zeros();
        g.k_p[1] = 0.0;
        assert!(matches!(
            g.validate(),
            Err(LawError::InvalidGain { field: "k_p", .. })
        ));
    }

    #[test]
    fn lifecycle_configure_rejects_and_activate_is_bumpless() {
        let mut law = PrimaryOperatorSite::<3>::new(table2_primary()).unwrap();
        let mut bad = table2_primary();
        bad.lambda_per_s[0] = -1.0;
        assert!(law.configure(&bad).is_err());
        assert_eq!(law.gains(), &table2_primary());
        let mut inp = TeleopSiteInput::<3>::default();
        inp.own.x_m = v(0.1, 0.2, 0.3);
        inp.own.f_n = v(1.0, -1.0, 2.0);
        law.activate(&inp);
        let mut out = TeleopSiteOutput::<3>::default();
        law.step(1e-3, &inp, &mut out);
        // filters start at the measurement: no start-up transient in x̃̇ or f̃̇
        assert_eq!(out.packet.kin.x_m, inp.own.x_m);
        assert_eq!(out.packet.kin.xdot_m_s.norm(), 0.0);
        assert_eq!(out.force.fdot_n_s.norm(), 0.0);
        // a deactivated law still writes outputs but holds its filters
        law.deactivate();
        inp.own.x_m = v(0.5, 0.5, 0.5);
        law.step(1e-3, &inp, &mut out);
        law.step(1e-3, &inp, &mut out);
        assert_eq!(out.packet.kin.x_m, v(0.1, 0.2, 0.3));
    }
}
