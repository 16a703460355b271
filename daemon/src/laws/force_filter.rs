//! Eq. (17): the first-order filter dQ̃/dt + C Q̃ = C Q used on every teleoperation signal.
//!
//! Which signals are filtered (decision, from (38)–(41) and Fig. 1):
//! - forces: f̃_1h, f̃_2h, f̃_ee are (17) applied to the raw F/T-sensor forces;
//! - positions: x̃_1lo, x̃_2lo, x̃_ee, x̃_mp are (17) applied to the measured Cartesian positions;
//! - velocities: x̃̇ is the *time derivative of the filtered position*, obtained analytically from
//!   (17) itself as x̃̇ = C (x − x̃) — no numerical differentiation. This is what (40)–(42) need:
//!   the derivation replaces x by (C⁻¹s + 1) x̃, which only holds if x̃̇ is d/dt of x̃.
//! - the teleop laws' own time derivatives (for the reference accelerations of (14)/(16)) follow
//!   the same way: Q̃̇ = C (Q − Q̃) and x̃̈ = C (ẋ − x̃̇), with ẋ the measured velocity.
//!
//! Discretisation: exact for a zero-order-held input over the measured step dt:
//! Q̃ₖ₊₁ = e^{−C dt} Q̃ₖ + (1 − e^{−C dt}) Qₖ. Unconditionally stable for every dt > 0.

use nalgebra::SVector;

/// A bank of N independent first-order low-pass filters, Eq. (17), bandwidth C per channel (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderFilter<const N: usize> {
    bandwidth_rad_s: SVector<f64, N>,
    state: SVector<f64, N>,
    cached_dt_s: f64,
    cached_decay: SVector<f64, N>,
}

impl<const N: usize> FirstOrderFilter<N> {
    /// A filter with bandwidth C (rad/s per channel, must be > 0; checked by the owning law's
    /// `configure`) and state 0.
    pub fn new(bandwidth_rad_s: SVector<f64, N>) -> Self {
        Self {
            bandwidth_rad_s,
            state: SVector::zeros(),
            cached_dt_s: f64::NAN,
            cached_decay: SVector::zeros(),
        }
    }

    /// Sets the state Q̃ (e.g. to the first measurement, for a bumpless start).
    pub fn reset(&mut self, state: &SVector<f64, N>) {
        self.state = *state;
    }

    /// Changes the bandwidth, keeping the state.
    pub fn set_bandwidth(&mut self, bandwidth_rad_s: SVector<f64, N>) {
        self.bandwidth_rad_s = bandwidth_rad_s;
        self.cached_dt_s = f64::NAN;
    }

    /// The bandwidth C (rad/s).
    pub fn bandwidth(&self) -> &SVector<f64, N> {
        &self.bandwidth_rad_s
    }

    /// The filtered value Q̃.
    pub fn value(&self) -> &SVector<f64, N> {
        &self.state
    }

    /// Eq. (17) solved for the derivative: Q̃̇ = C (Q − Q̃), for the current input Q.
    pub fn derivative(&self, input: &SVector<f64, N>) -> SVector<f64, N> {
        self.bandwidth_rad_s.component_mul(&(input - self.state))
    }

    /// Advances Eq. (17) by `dt_s` with the input held at `input` (exact ZOH step).
    /// A non-finite input or non-positive/non-finite `dt_s` holds the state (a rejected sample
    /// is never used).
    pub fn step(&mut self, dt_s: f64, input: &SVector<f64, N>) {
        if !(dt_s.is_finite() && dt_s > 0.0) || input.iter().any(|x| !x.is_finite()) {
            return;
        }
        if dt_s != self.cached_dt_s {
            self.cached_decay = self.bandwidth_rad_s.map(|c| (-c * dt_s).exp());
            self.cached_dt_s = dt_s;
        }
        for i in 0..N {
            let e = self.cached_decay[i];
            self.state[i] = e * self.state[i] + (1.0 - e) * input[i];
        }
    }
}

/// The filtered kinematic signals of one Cartesian point: x̃, x̃̇ = C(x − x̃), x̃̈ = C(ẋ − x̃̇).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredKinematics<const N: usize> {
    /// x̃ (m).
    pub x_m: SVector<f64, N>,
    /// x̃̇ = d/dt x̃ (m/s).
    pub xdot_m_s: SVector<f64, N>,
    /// x̃̈ = d/dt x̃̇ (m/s²).
    pub xddot_m_s2: SVector<f64, N>,
}

impl<const N: usize> Default for FilteredKinematics<N> {
    fn default() -> Self {
        Self {
            x_m: SVector::zeros(),
            xdot_m_s: SVector::zeros(),
            xddot_m_s2: SVector::zeros(),
        }
    }
}

/// A filtered force and its analytic derivative f̃̇ = C(f − f̃).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredForce<const N: usize> {
    /// f̃ (N).
    pub f_n: SVector<f64, N>,
    /// f̃̇ = d/dt f̃ (N/s).
    pub fdot_n_s: SVector<f64, N>,
}

impl<const N: usize> Default for FilteredForce<N> {
    fn default() -> Self {
        Self {
            f_n: SVector::zeros(),
            fdot_n_s: SVector::zeros(),
        }
    }
}

/// Filters of one site's Cartesian point: position x → x̃ and force f → f̃, both Eq. (17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointFilters<const N: usize> {
    /// Position filter.
    pub position: FirstOrderFilter<N>,
    /// Force filter.
    pub force: FirstOrderFilter<N>,
}

impl<const N: usize> PointFilters<N> {
    /// Both filters with bandwidth C.
    pub fn new(bandwidth_rad_s: SVector<f64, N>) -> Self {
        Self {
            position: FirstOrderFilter::new(bandwidth_rad_s),
            force: FirstOrderFilter::new(bandwidth_rad_s),
        }
    }

    /// Bumpless start: x̃ = x, f̃ = f.
    pub fn reset(&mut self, x_m: &SVector<f64, N>, f_n: &SVector<f64, N>) {
        self.position.reset(x_m);
        self.force.reset(f_n);
    }

    /// The filtered signals for the current measurement (x, ẋ, f), from the current states.
    pub fn read(
        &self,
        x_m: &SVector<f64, N>,
        xdot_m_s: &SVector<f64, N>,
        f_n: &SVector<f64, N>,
    ) -> (FilteredKinematics<N>, FilteredForce<N>) {
        let xdot = self.position.derivative(x_m);
        let c = self.position.bandwidth();
        let kin = FilteredKinematics {
            x_m: *self.position.value(),
            xdot_m_s: xdot,
            xddot_m_s2: c.component_mul(&(xdot_m_s - xdot)),
        };
        let force = FilteredForce {
            f_n: *self.force.value(),
            fdot_n_s: self.force.derivative(f_n),
        };
        (kin, force)
    }

    /// Advances both filters by `dt_s` with the inputs held.
    pub fn step(&mut self, dt_s: f64, x_m: &SVector<f64, N>, f_n: &SVector<f64, N>) {
        self.position.step(dt_s, x_m);
        self.force.step(dt_s, f_n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn zoh_step_matches_exact_solution_for_constant_input() {
        let c = 50.0;
        let mut f = FirstOrderFilter::<1>::new(Vector1::new(c));
        let q = Vector1::new(2.0);
        let mut t = 0.0;
        for k in 0..100 {
            // irregular steps: the exact solution does not depend on the step pattern
            let dt = if k % 3 == 0 { 0.0013 } else { 0.0007 };
            f.step(dt, &q);
            t += dt;
        }
        let exact = 2.0 * (1.0 - (-c * t).exp());
        assert!((f.value()[0] - exact).abs() < 1e-12);
    }

    #[test]
    fn derivative_is_c_times_error() {
        let mut f = FirstOrderFilter::<1>::new(Vector1::new(10.0));
        f.reset(&Vector1::new(1.0));
        assert!((f.derivative(&Vector1::new(3.0))[0] - 20.0).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_samples() {
        let mut f = FirstOrderFilter::<1>::new(Vector1::new(10.0));
        f.reset(&Vector1::new(1.0));
        f.step(0.001, &Vector1::new(f64::NAN));
        f.step(-0.001, &Vector1::new(5.0));
        f.step(f64::INFINITY, &Vector1::new(5.0));
        assert_eq!(f.value()[0], 1.0);
    }
}
