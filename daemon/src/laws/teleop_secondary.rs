//! Required Cartesian velocities of the secondary teleoperation subsystem (second local robot ↔
//! the WMM's mobile platform): Eqs. (48), (49) and their delayed form.
//!
//! Decisions where the paper is unclear:
//! - **(48) uses the filtered x̃̇_mp, not the raw ẋ_mp.** Printed (48) has ẋ_mp, but (50)–(51),
//!   which the paper derives from (48)/(49), only follow with x̃̇_mp (the same structure as
//!   x̃̇_ee in (38)); with the raw ẋ_mp the difference (50) picks up a spurious ẋ_mp − x̃̇_mp term.
//!   The raw ẋ_mp is also not available at the operator site. Tested in `eq50_identity_holds`.
//! - **Delayed form** (paper gives it only for the primary subsystem, (60)/(61)): derived the same
//!   way — every signal of the other site is delayed, every own signal is not:
//!   ẋʳ_2lo = k_p2⁻¹[e^{−sT2}(x̃̇_mp + Λ2 x̃_mp) − Λ2 k_p2 x_2lo + Υ2(k_f2 + k_p2) f̃_2h] − ε2 x̃̇_2lo,   (48d)
//!   ẋʳ_mp = e^{−sT1}[k_p2(x̃̇_2lo + Λ2 x̃_2lo) + Υ2 k_f2 f̃_2h] − Λ2 x_mp + J_2re J_1re† Υ1 f̃_ee − ε2 x̃̇_mp. (49d)
//!   The J_2re J_1re† Υ1 f̃_ee term is measured at the robot site, so it is not delayed. These
//!   give the secondary G-functions used by (77) (MP side m̆ = d̆ = k̆ = 0).
//! - (57) as printed has Υ2⁻¹ε2 outside the k_f2⁻¹k_p2 factor; (53) puts it inside
//!   (k_f2⁻¹k_p2Υ2⁻¹(C⁻¹Λ2 + ε2)). The analyzer follows (53).

use nalgebra::{SMatrix, SVector};

use super::force_filter::{FilteredForce, FilteredKinematics};
use super::teleop_site::{
    PointMeasurement, RequiredMotion, SiteEquation, SitePacket, TeleopGains, TeleopSite,
    TeleopSiteInput,
};
use super::LawError;

/// Eq. (48), no delay (with x̃̇_mp, see module doc): the second local robot's required velocity
/// ẋʳ_2lo = k_p2⁻¹[x̃̇_mp + Λ2(x̃_mp − k_p2 x_2lo) + Υ2(k_f2 + k_p2) f̃_2h] − ε2 x̃̇_2lo.
pub fn eq48_local_required_velocity<const N: usize>(
    g: &TeleopGains<N>,
    x_2lo_m: &SVector<f64, N>,
    xt_dot_2lo_m_s: &SVector<f64, N>,
    ft_2h_n: &SVector<f64, N>,
    xt_mp_m: &SVector<f64, N>,
    xt_dot_mp_m_s: &SVector<f64, N>,
) -> SVector<f64, N> {
    let brackets = xt_dot_mp_m_s
        + g.lambda_per_s
            .component_mul(&(xt_mp_m - g.k_p.component_mul(x_2lo_m)))
        + g.upsilon_s_per_kg
            .component_mul(&(g.k_f + g.k_p).component_mul(ft_2h_n));
    brackets.component_div(&g.k_p) - g.epsilon.component_mul(xt_dot_2lo_m_s)
}

/// Eq. (49), no delay: the mobile platform's required velocity
/// ẋʳ_mp = k_p2 x̃̇_2lo + Λ2(k_p2 x̃_2lo − x_mp) + Υ2 k_f2 f̃_2h + J_2re J_1re† Υ1 f̃_ee − ε2 x̃̇_mp.
/// `coupling_m_s` is J_2re J_1re† Υ1 f̃_ee (see [`ee_force_coupling`]).
pub fn eq49_remote_required_velocity<const N: usize>(
    g: &TeleopGains<N>,
    x_mp_m: &SVector<f64, N>,
    xt_dot_mp_m_s: &SVector<f64, N>,
    xt_2lo_m: &SVector<f64, N>,
    xt_dot_2lo_m_s: &SVector<f64, N>,
    ft_2h_n: &SVector<f64, N>,
    coupling_m_s: &SVector<f64, N>,
) -> SVector<f64, N> {
    g.k_p.component_mul(xt_dot_2lo_m_s)
        + g.lambda_per_s
            .component_mul(&(g.k_p.component_mul(xt_2lo_m) - x_mp_m))
        + g.upsilon_s_per_kg
            .component_mul(&g.k_f.component_mul(ft_2h_n))
        + coupling_m_s
        - g.epsilon.component_mul(xt_dot_mp_m_s)
}

/// The EE-force coupling term of (49), J_2re J_1re† Υ1 f̃_ee, and its time derivative
/// (d/dt(J_2re J_1re†)) Υ1 f̃_ee + J_2re J_1re† Υ1 f̃̇_ee. `j2_j1pinv` is the 2×3 (N2×N1) matrix
/// J_2re J_1re†; `j2_j1pinv_dot` its derivative (pass zeros to neglect it).
pub fn ee_force_coupling<const N2: usize, const N1: usize>(
    j2_j1pinv: &SMatrix<f64, N2, N1>,
    j2_j1pinv_dot: &SMatrix<f64, N2, N1>,
    upsilon1_s_per_kg: &SVector<f64, N1>,
    ft_ee: &FilteredForce<N1>,
) -> (SVector<f64, N2>, SVector<f64, N2>) {
    let uf = upsilon1_s_per_kg.component_mul(&ft_ee.f_n);
    let ufd = upsilon1_s_per_kg.component_mul(&ft_ee.fdot_n_s);
    (j2_j1pinv * uf, j2_j1pinv_dot * uf + j2_j1pinv * ufd)
}

/// Eq. (48), delayed form (48d) of the module doc, operator site. `remote` is the MP packet as
/// received (delayed by T2; its force is unused). Returns ẋʳ_2lo and its analytic derivative.
pub fn eq48_delayed_local_required_motion<const N: usize>(
    g: &TeleopGains<N>,
    x_2lo_m: &SVector<f64, N>,
    xdot_2lo_m_s: &SVector<f64, N>,
    own: &FilteredKinematics<N>,
    own_force: &FilteredForce<N>,
    remote: &SitePacket<N>,
) -> RequiredMotion<N> {
    let law = |x_lo: &SVector<f64, N>,
               xt_dot_lo: &SVector<f64, N>,
               ft_h: &SVector<f64, N>,
               rem_x: &SVector<f64, N>,
               rem_xdot: &SVector<f64, N>| {
        let brackets = (rem_xdot + g.lambda_per_s.component_mul(rem_x))
            - g.lambda_per_s.component_mul(&g.k_p.component_mul(x_lo))
            + g.upsilon_s_per_kg
                .component_mul(&(g.k_f + g.k_p).component_mul(ft_h));
        brackets.component_div(&g.k_p) - g.epsilon.component_mul(xt_dot_lo)
    };
    RequiredMotion {
        xdot_m_s: law(
            x_2lo_m,
            &own.xdot_m_s,
            &own_force.f_n,
            &remote.kin.x_m,
            &remote.kin.xdot_m_s,
        ),
        xddot_m_s2: law(
            xdot_2lo_m_s,
            &own.xddot_m_s2,
            &own_force.fdot_n_s,
            &remote.kin.xdot_m_s,
            &remote.kin.xddot_m_s2,
        ),
    }
}

/// Eq. (49), delayed form (49d) of the module doc, robot site. `remote` is the operator packet
/// as received (delayed by T1); `coupling` is (J_2re J_1re† Υ1 f̃_ee, its derivative).
pub fn eq49_delayed_remote_required_motion<const N: usize>(
    g: &TeleopGains<N>,
    x_mp_m: &SVector<f64, N>,
    xdot_mp_m_s: &SVector<f64, N>,
    own: &FilteredKinematics<N>,
    remote: &SitePacket<N>,
    coupling: &(SVector<f64, N>, SVector<f64, N>),
) -> RequiredMotion<N> {
    let law = |x_mp: &SVector<f64, N>,
               xt_dot_mp: &SVector<f64, N>,
               rem_x: &SVector<f64, N>,
               rem_xdot: &SVector<f64, N>,
               rem_f: &SVector<f64, N>,
               coupling: &SVector<f64, N>| {
        g.k_p
            .component_mul(&(rem_xdot + g.lambda_per_s.component_mul(rem_x)))
            + g.upsilon_s_per_kg
                .component_mul(&g.k_f.component_mul(rem_f))
            - g.lambda_per_s.component_mul(x_mp)
            + coupling
            - g.epsilon.component_mul(xt_dot_mp)
    };
    RequiredMotion {
        xdot_m_s: law(
            x_mp_m,
            &own.xdot_m_s,
            &remote.kin.x_m,
            &remote.kin.xdot_m_s,
            &remote.force.f_n,
            &coupling.0,
        ),
        xddot_m_s2: law(
            xdot_mp_m_s,
            &own.xddot_m_s2,
            &remote.kin.xdot_m_s,
            &remote.kin.xddot_m_s2,
            &remote.force.fdot_n_s,
            &coupling.1,
        ),
    }
}

/// (48d) as a [`SiteEquation`]: the operator-site secondary law.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Eq48d;

impl<const N: usize> SiteEquation<N> for Eq48d {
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
        eq48_delayed_local_required_motion(g, &m.x_m, &m.xdot_m_s, kin, force, &input.remote)
    }
}

/// Operator-site secondary law: filters of x_2lo and f_2h (17) + (48d).
pub type SecondaryOperatorSite<const N: usize> = TeleopSite<Eq48d, N>;

/// Input of the robot-site secondary law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondaryRobotInput<const N2: usize, const N1: usize> {
    /// MP position/velocity (x_mp, ẋ_mp); its force field is unused (no contact on the MP).
    pub own: PointMeasurement<N2>,
    /// The operator-2 packet as received (delayed by T1).
    pub remote: SitePacket<N2>,
    /// J_2re J_1re† (N2×N1).
    pub j2_j1pinv: SMatrix<f64, N2, N1>,
    /// d/dt(J_2re J_1re†); zeros neglect it.
    pub j2_j1pinv_dot: SMatrix<f64, N2, N1>,
    /// The EE's filtered force f̃_ee, f̃̇_ee (from the primary robot-site law).
    pub ft_ee: FilteredForce<N1>,
}

impl<const N2: usize, const N1: usize> Default for SecondaryRobotInput<N2, N1> {
    fn default() -> Self {
        Self {
            own: PointMeasurement::default(),
            remote: SitePacket::default(),
            j2_j1pinv: SMatrix::zeros(),
            j2_j1pinv_dot: SMatrix::zeros(),
            ft_ee: FilteredForce::default(),
        }
    }
}

/// (49d) as a [`SiteEquation`]: the robot-site secondary law. The MP has no force sensor;
/// Υ1 (the primary subsystem's, N1 axes) weighs the EE-force coupling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eq49d<const N1: usize> {
    /// Υ1 (s/kg).
    pub upsilon1_s_per_kg: SVector<f64, N1>,
}

impl<const N2: usize, const N1: usize> SiteEquation<N2> for Eq49d<N1> {
    type Input = SecondaryRobotInput<N2, N1>;
    const SENSES_FORCE: bool = false;

    fn own(input: &SecondaryRobotInput<N2, N1>) -> &PointMeasurement<N2> {
        &input.own
    }

    fn required_motion(
        &self,
        g: &TeleopGains<N2>,
        m: &PointMeasurement<N2>,
        kin: &FilteredKinematics<N2>,
        _force: &FilteredForce<N2>,
        input: &SecondaryRobotInput<N2, N1>,
    ) -> RequiredMotion<N2> {
        let coupling = ee_force_coupling(
            &input.j2_j1pinv,
            &input.j2_j1pinv_dot,
            &self.upsilon1_s_per_kg,
            &input.ft_ee,
        );
        eq49_delayed_remote_required_motion(g, &m.x_m, &m.xdot_m_s, kin, &input.remote, &coupling)
    }
}

/// Robot-site secondary law: filter of x_mp (17) + (49d).
pub type SecondaryRobotSite<const N2: usize, const N1: usize> = TeleopSite<Eq49d<N1>, N2>;

impl<const N2: usize, const N1: usize> SecondaryRobotSite<N2, N1> {
    /// A law with validated gains; `upsilon1_s_per_kg` is the primary subsystem's Υ1.
    pub fn new(
        gains: TeleopGains<N2>,
        upsilon1_s_per_kg: SVector<f64, N1>,
    ) -> Result<Self, LawError> {
        gains.validate()?;
        super::check_positive("upsilon1_s_per_kg", &upsilon1_s_per_kg)?;
        Self::with_equation(gains, Eq49d { upsilon1_s_per_kg })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2x3, Vector2, Vector3};

    fn table2_secondary() -> TeleopGains<2> {
        TeleopGains {
            k_p: Vector2::repeat(3.0),
            k_f: Vector2::repeat(1.0),
            lambda_per_s: Vector2::repeat(3.2),
            upsilon_s_per_kg: Vector2::repeat(0.01),
            epsilon: Vector2::repeat(-1.3),
            bandwidth_rad_s: Vector2::repeat(50.0),
        }
    }

    fn kin(x: Vector2<f64>, xd: Vector2<f64>) -> FilteredKinematics<2> {
        FilteredKinematics {
            x_m: x,
            xdot_m_s: xd,
            xddot_m_s2: Vector2::new(0.5, -0.25),
        }
    }

    #[test]
    fn eq48_eq49_hand_case() {
        let g = table2_secondary();
        // (48): [0.5 + 3.2(0.2 − 3·0.1) + 0.01·4·2]/3 + 1.3·0.1 = (0.5 − 0.32 + 0.08)/3 + 0.13
        let r = eq48_local_required_velocity(
            &g,
            &Vector2::repeat(0.1),
            &Vector2::repeat(0.1),
            &Vector2::repeat(2.0),
            &Vector2::repeat(0.2),
            &Vector2::repeat(0.5),
        );
        assert!((r[0] - (0.26 / 3.0 + 0.13)).abs() < 1e-12);
        // (49): 3·0.1 + 3.2(3·0.1 − 0.2) + 0.01·1·2 + 0.05 + 1.3·0.5 = 0.3+0.32+0.02+0.05+0.65
        let r = eq49_remote_required_velocity(
            &g,
            &Vector2::repeat(0.2),
            &Vector2::repeat(0.5),
            &Vector2::repeat(0.1),
            &Vector2::repeat(0.1),
            &Vector2::repeat(2.0),
            &Vector2::repeat(0.05),
        );
        assert!((r[1] - 1.34).abs() < 1e-12);
    }

    /// Eq. (50): ρ̄_2re − k_p2 ρ̄_2lo = [(1 + ε2)s + Λ2] 𝒳̃2 + (Λ2 + s) 𝒳2, with ρ̄_2lo of (25) and
    /// ρ̄_2re of (33). Holds with x̃̇_mp in (48); fails with the raw ẋ_mp.
    #[test]
    fn eq50_identity_holds() {
        let g = table2_secondary();
        let lo = kin(Vector2::new(0.1, -0.2), Vector2::new(0.3, 0.1));
        let mp = kin(Vector2::new(0.31, -0.55), Vector2::new(0.8, 0.2));
        let f2h = Vector2::new(1.5, -0.5);
        let (x_2lo, xd_2lo) = (Vector2::new(0.11, -0.19), Vector2::new(0.2, 0.3));
        let (x_mp, xd_mp) = (Vector2::new(0.3, -0.56), Vector2::new(0.7, 0.1));
        let coupling = Vector2::new(0.02, -0.01);
        let check = |xdot_mp_in_48: &Vector2<f64>| {
            let r_lo = eq48_local_required_velocity(
                &g,
                &x_2lo,
                &lo.xdot_m_s,
                &f2h,
                &mp.x_m,
                xdot_mp_in_48,
            );
            let r_mp = eq49_remote_required_velocity(
                &g,
                &x_mp,
                &mp.xdot_m_s,
                &lo.x_m,
                &lo.xdot_m_s,
                &f2h,
                &coupling,
            );
            let rho_lo = r_lo - xd_2lo - g.upsilon_s_per_kg.component_mul(&f2h);
            let rho_re = r_mp - xd_mp - coupling;
            let lhs = rho_re - g.k_p.component_mul(&rho_lo);
            let xt = g.k_p.component_mul(&lo.x_m) - mp.x_m;
            let xt_dot = g.k_p.component_mul(&lo.xdot_m_s) - mp.xdot_m_s;
            let x = g.k_p.component_mul(&x_2lo) - x_mp;
            let x_dot = g.k_p.component_mul(&xd_2lo) - xd_mp;
            let rhs = (Vector2::repeat(1.0) + g.epsilon).component_mul(&xt_dot)
                + g.lambda_per_s.component_mul(&xt)
                + g.lambda_per_s.component_mul(&x)
                + x_dot;
            (lhs - rhs).norm()
        };
        assert!(check(&mp.xdot_m_s) < 1e-12);
        assert!(
            check(&xd_mp) > 1e-3,
            "the printed raw ẋ_mp would not give (50)"
        );
    }

    #[test]
    fn delayed_forms_reduce_to_undelayed() {
        let g = table2_secondary();
        let lo = kin(Vector2::new(0.1, -0.2), Vector2::new(0.3, 0.1));
        let mp = kin(Vector2::new(0.31, -0.55), Vector2::new(0.8, 0.2));
        let f2h = FilteredForce {
            f_n: Vector2::new(1.5, -0.5),
            fdot_n_s: Vector2::zeros(),
        };
        let x_2lo = Vector2::new(0.11, -0.19);
        let x_mp = Vector2::new(0.3, -0.56);
        let a = eq48_delayed_local_required_motion(
            &g,
            &x_2lo,
            &Vector2::zeros(),
            &lo,
            &f2h,
            &SitePacket {
                kin: mp,
                force: FilteredForce::default(),
            },
        );
        let b =
            eq48_local_required_velocity(&g, &x_2lo, &lo.xdot_m_s, &f2h.f_n, &mp.x_m, &mp.xdot_m_s);
        assert!((a.xdot_m_s - b).norm() < 1e-12);
        let j = Matrix2x3::new(1.0, 0.2, 0.0, -0.1, 0.9, 0.3);
        let fee = FilteredForce {
            f_n: Vector3::new(3.0, -1.0, 2.0),
            fdot_n_s: Vector3::zeros(),
        };
        let coupling = ee_force_coupling(&j, &Matrix2x3::zeros(), &Vector3::repeat(0.01), &fee);
        let a = eq49_delayed_remote_required_motion(
            &g,
            &x_mp,
            &Vector2::zeros(),
            &mp,
            &SitePacket {
                kin: lo,
                force: f2h,
            },
            &coupling,
        );
        let b = eq49_remote_required_velocity(
            &g,
            &x_mp,
            &mp.xdot_m_s,
            &lo.x_m,
            &lo.xdot_m_s,
            &f2h.f_n,
            &coupling.0,
        );
        assert!((a.xdot_m_s - b).norm() < 1e-12);
        assert!((coupling.0 - j * Vector3::new(0.03, -0.01, 0.02)).norm() < 1e-15);
    }
}
