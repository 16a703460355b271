//! One teleoperation site law for both subsystems and both sites: the filters (17) of the site's
//! Cartesian point, its required motion, the packet to the other site.
//!
//! The four site laws differ only in their equation: (60) (primary, operator site), (61)
//! (primary, robot site), (48d) and (49d) (secondary, delayed form, see
//! [`teleop_secondary`](super::teleop_secondary)). Each is a [`SiteEquation`];
//! [`TeleopSite`] runs any of them with the same lifecycle and cycle order. The named laws are
//! aliases: [`PrimaryOperatorSite`](super::teleop_primary::PrimaryOperatorSite),
//! [`PrimaryRobotSite`](super::teleop_primary::PrimaryRobotSite),
//! [`SecondaryOperatorSite`](super::teleop_secondary::SecondaryOperatorSite),
//! [`SecondaryRobotSite`](super::teleop_secondary::SecondaryRobotSite).

use nalgebra::SVector;

use super::force_filter::{FilteredForce, FilteredKinematics, PointFilters};
use super::{check_finite, check_positive, Law, LawError};

/// Diagonal gains of one teleoperation subsystem (i = 1 primary, i = 2 secondary), per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopGains<const N: usize> {
    /// Position scaling k_p (remote = k_p · local), dimensionless, > 0.
    pub k_p: SVector<f64, N>,
    /// Force scaling k_f (local force = k_f⁻¹ · remote force), dimensionless, > 0.
    pub k_f: SVector<f64, N>,
    /// Λ (1/s), > 0.
    pub lambda_per_s: SVector<f64, N>,
    /// Υ (s/kg), > 0.
    pub upsilon_s_per_kg: SVector<f64, N>,
    /// ε (dimensionless); must exceed −2 − C⁻¹Λ (42)/(43); Table II uses (45).
    pub epsilon: SVector<f64, N>,
    /// Filter bandwidth C of (17) (rad/s), > 0.
    pub bandwidth_rad_s: SVector<f64, N>,
}

impl<const N: usize> TeleopGains<N> {
    /// Checks ranges: k_p, k_f, Λ, Υ, C > 0 and finite; ε finite and > −2 − C⁻¹Λ.
    pub fn validate(&self) -> Result<(), LawError> {
        check_positive("k_p", &self.k_p)?;
        check_positive("k_f", &self.k_f)?;
        check_positive("lambda_per_s", &self.lambda_per_s)?;
        check_positive("upsilon_s_per_kg", &self.upsilon_s_per_kg)?;
        check_positive("bandwidth_rad_s", &self.bandwidth_rad_s)?;
        check_finite("epsilon", &self.epsilon)?;
        for i in 0..N {
            let bound =
                super::epsilon::epsilon_lower_bound(self.lambda_per_s[i], self.bandwidth_rad_s[i]);
            if self.epsilon[i] <= bound {
                return Err(LawError::InvalidGain {
                    field: "epsilon",
                    value: self.epsilon[i],
                    allowed: "must be > -2 - lambda/C (Eqs. (42)/(43))",
                });
            }
        }
        Ok(())
    }
}

/// What one site sends the other each cycle: its filtered position, velocity, acceleration and
/// force (with derivative). Both directions use this shape; the MP side sends a zero force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SitePacket<const N: usize> {
    /// x̃, x̃̇ = C(x − x̃), x̃̈ = C(ẋ − x̃̇).
    pub kin: FilteredKinematics<N>,
    /// f̃ and f̃̇ = C(f − f̃).
    pub force: FilteredForce<N>,
}

/// A required Cartesian velocity ẋʳ and its analytic time derivative ẍʳ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RequiredMotion<const N: usize> {
    /// ẋʳ (m/s).
    pub xdot_m_s: SVector<f64, N>,
    /// ẍʳ = d/dt ẋʳ (m/s²).
    pub xddot_m_s2: SVector<f64, N>,
}

impl<const N: usize> Default for RequiredMotion<N> {
    fn default() -> Self {
        Self {
            xdot_m_s: SVector::zeros(),
            xddot_m_s2: SVector::zeros(),
        }
    }
}

/// Measurements of one Cartesian point for one cycle (raw, unfiltered).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMeasurement<const N: usize> {
    /// x (m).
    pub x_m: SVector<f64, N>,
    /// ẋ (m/s), from the encoders via the Jacobian.
    pub xdot_m_s: SVector<f64, N>,
    /// Raw F/T force f (N): f_ih on a local robot (force the operator exerts), f_ee on the EE.
    pub f_n: SVector<f64, N>,
}

impl<const N: usize> Default for PointMeasurement<N> {
    fn default() -> Self {
        Self {
            x_m: SVector::zeros(),
            xdot_m_s: SVector::zeros(),
            f_n: SVector::zeros(),
        }
    }
}

/// Input of a teleop site law: own raw measurement + the latest packet from the other site.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TeleopSiteInput<const N: usize> {
    /// This site's point (x, ẋ, raw f).
    pub own: PointMeasurement<N>,
    /// The other site's packet as received (already delayed by the channel).
    pub remote: SitePacket<N>,
}

/// Output of a teleop site law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TeleopSiteOutput<const N: usize> {
    /// ẋʳ and ẍʳ for this site's joint-level controller.
    pub required: RequiredMotion<N>,
    /// This site's filtered force f̃ and f̃̇ (for ρ of (13)/(15) and its derivative).
    pub force: FilteredForce<N>,
    /// The packet to send to the other site this cycle.
    pub packet: SitePacket<N>,
}

/// The part of a site law that differs between the four: which equation maps the filtered
/// signals and the other site's packet to ẋʳ, ẍʳ.
pub trait SiteEquation<const N: usize> {
    /// What the law reads each cycle: at least the own point and the other site's packet.
    type Input;
    /// Whether the point has a force sensor. If not (the MP), its force is taken as zero: the
    /// force filter sees 0 and the outputs carry f̃ = f̃̇ = 0.
    const SENSES_FORCE: bool = true;

    /// The own raw measurement in `input`.
    fn own(input: &Self::Input) -> &PointMeasurement<N>;

    /// ẋʳ, ẍʳ from the own measurement `m`, its filtered signals and the rest of `input`.
    fn required_motion(
        &self,
        g: &TeleopGains<N>,
        m: &PointMeasurement<N>,
        kin: &FilteredKinematics<N>,
        force: &FilteredForce<N>,
        input: &Self::Input,
    ) -> RequiredMotion<N>;
}

/// A teleop site law: the filters (17) of the site's point + the equation `E`.
#[derive(Debug, Clone, Copy)]
pub struct TeleopSite<E, const N: usize> {
    gains: TeleopGains<N>,
    filters: PointFilters<N>,
    equation: E,
    active: bool,
}

impl<E, const N: usize> TeleopSite<E, N> {
    /// A law running `equation` with validated gains, inactive until `activate`.
    pub fn with_equation(gains: TeleopGains<N>, equation: E) -> Result<Self, LawError> {
        gains.validate()?;
        Ok(Self {
            gains,
            filters: PointFilters::new(gains.bandwidth_rad_s),
            equation,
            active: false,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &TeleopGains<N> {
        &self.gains
    }
}

impl<E: Default, const N: usize> TeleopSite<E, N> {
    /// A law with validated gains, inactive until `activate`.
    pub fn new(gains: TeleopGains<N>) -> Result<Self, LawError> {
        Self::with_equation(gains, E::default())
    }
}

impl<E: SiteEquation<N>, const N: usize> TeleopSite<E, N> {
    /// The force the filter sees: the measured one, or zero without a sensor.
    fn sensed_force(m: &PointMeasurement<N>) -> SVector<f64, N> {
        if E::SENSES_FORCE {
            m.f_n
        } else {
            SVector::zeros()
        }
    }
}

impl<E: SiteEquation<N>, const N: usize> Law for TeleopSite<E, N> {
    type Config = TeleopGains<N>;
    type Input = E::Input;
    type Output = TeleopSiteOutput<N>;

    fn configure(&mut self, config: &TeleopGains<N>) -> Result<(), LawError> {
        config.validate()?;
        self.gains = *config;
        self.filters.position.set_bandwidth(config.bandwidth_rad_s);
        self.filters.force.set_bandwidth(config.bandwidth_rad_s);
        Ok(())
    }

    fn activate(&mut self, input: &E::Input) {
        let m = E::own(input);
        self.filters.reset(&m.x_m, &Self::sensed_force(m));
        self.active = true;
    }

    fn step(&mut self, dt_s: f64, input: &E::Input, out: &mut TeleopSiteOutput<N>) {
        let m = E::own(input);
        let f = Self::sensed_force(m);
        // 1. outputs from the previous filter states and the current raw measurement
        let (kin, force) = self.filters.read(&m.x_m, &m.xdot_m_s, &f);
        let force = if E::SENSES_FORCE {
            force
        } else {
            FilteredForce::default()
        };
        out.required = self
            .equation
            .required_motion(&self.gains, m, &kin, &force, input);
        out.force = force;
        out.packet = SitePacket { kin, force };
        // 2. then advance the filters over this cycle
        if self.active {
            self.filters.step(dt_s, &m.x_m, &f);
        }
    }

    fn deactivate(&mut self) {
        self.active = false;
    }
}
