//! Sec. VI-B: the admittance interface of the velocity-driven mobile platform. The wheels take
//! velocity commands only, so the wheel torques τ_mp that (15) computes drive a virtual
//! per-wheel inertia/damper τ_mp = M_mp v̇_mp + D_mp v_mp whose velocity is the command
//! (experiments: M_mp = 0.75 N·m·s², D_mp = 2.4 N·m·s per wheel).
//!
//! Discretisation: exact for τ held over the measured step dt (ZOH):
//! v_{k+1} = e^{−(D/M)dt} v_k + (1 − e^{−(D/M)dt}) τ_k / D.

use nalgebra::SVector;

use super::{check_positive, Law, LawError};

/// Virtual inertia and damping per wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdmittanceConfig<const N: usize> {
    /// M_mp (N·m·s² per rad/s² ≡ kg·m²), > 0.
    pub inertia: SVector<f64, N>,
    /// D_mp (N·m·s per rad), > 0.
    pub damping: SVector<f64, N>,
}

impl<const N: usize> AdmittanceConfig<N> {
    /// Checks M, D > 0 and finite.
    pub fn validate(&self) -> Result<(), LawError> {
        check_positive("inertia", &self.inertia)?;
        check_positive("damping", &self.damping)
    }
}

/// The admittance state: the commanded wheel velocities v_mp (rad/s).
#[derive(Debug, Clone, Copy)]
pub struct Admittance<const N: usize> {
    cfg: AdmittanceConfig<N>,
    v_rad_s: SVector<f64, N>,
    active: bool,
}

impl<const N: usize> Admittance<N> {
    /// A validated admittance at rest.
    pub fn new(cfg: AdmittanceConfig<N>) -> Result<Self, LawError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            v_rad_s: SVector::zeros(),
            active: false,
        })
    }

    /// The current velocity command.
    pub fn velocity(&self) -> &SVector<f64, N> {
        &self.v_rad_s
    }
}

/// Input: the wheel torques τ_mp from (15) and the measured wheel velocities (for bumpless start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdmittanceInput<const N: usize> {
    /// τ_mp (N·m).
    pub tau_nm: SVector<f64, N>,
    /// Measured wheel velocities (rad/s); `activate` starts from them.
    pub v_measured_rad_s: SVector<f64, N>,
}

impl<const N: usize> Law for Admittance<N> {
    type Config = AdmittanceConfig<N>;
    type Input = AdmittanceInput<N>;
    /// The wheel velocity command for the next cycle (rad/s).
    type Output = SVector<f64, N>;

    fn configure(&mut self, cfg: &AdmittanceConfig<N>) -> Result<(), LawError> {
        cfg.validate()?;
        self.cfg = *cfg;
        Ok(())
    }

    fn activate(&mut self, input: &AdmittanceInput<N>) {
        self.v_rad_s = input.v_measured_rad_s;
        self.active = true;
    }

    /// Sec. VI-B admittance τ_mp = M_mp v̇_mp + D_mp v_mp, advanced exactly over `dt_s`.
    fn step(&mut self, dt_s: f64, input: &AdmittanceInput<N>, out: &mut SVector<f64, N>) {
        let ok = self.active
            && dt_s.is_finite()
            && dt_s > 0.0
            && input.tau_nm.iter().all(|t| t.is_finite());
        if ok {
            for i in 0..N {
                let (m, d) = (self.cfg.inertia[i], self.cfg.damping[i]);
                let e = (-d / m * dt_s).exp();
                self.v_rad_s[i] = e * self.v_rad_s[i] + (1.0 - e) * input.tau_nm[i] / d;
            }
        }
        *out = self.v_rad_s;
    }

    fn deactivate(&mut self) {
        self.active = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    #[test]
    fn matches_continuous_step_response() {
        let cfg = AdmittanceConfig {
            inertia: Vector4::repeat(0.75),
            damping: Vector4::repeat(2.4),
        };
        let mut a = Admittance::new(cfg).unwrap();
        let inp = AdmittanceInput {
            tau_nm: Vector4::new(2.4, -1.2, 0.0, 4.8),
            v_measured_rad_s: Vector4::zeros(),
        };
        a.activate(&inp);
        let mut out = Vector4::zeros();
        for _ in 0..500 {
            a.step(0.001, &inp, &mut out);
        }
        let expect = 1.0 - (-2.4 / 0.75 * 0.5f64).exp();
        assert!((out[0] - expect).abs() < 1e-12);
        assert!((out[1] + 0.5 * expect).abs() < 1e-12);
        assert_eq!(out[2], 0.0);
    }
}
