//! Jitter: random delay variation with a netem distribution and lag-one correlation.
//!
//! Each draw is `ms · Q(Φ(z))`, clipped to ±4·`ms`, where `z` is a standard-normal AR(1)
//! process `z ← ρ·z + √(1−ρ²)·ε` and `Q` is the standardised quantile function of the chosen
//! distribution (a Gaussian copula).
//!
//! **Why not netem's recurrence.** netem correlates by averaging uniforms,
//! `u ← (1−ρ)·fresh + ρ·u`, before its table lookup. That narrows the spread (at ρ = 0.25 the
//! standard deviation drops to √((1−ρ)/(1+ρ)) ≈ 77 % of the configured one) and distorts the
//! shape. The copula keeps the meaning of `correlation` (lag-one correlation of successive
//! draws: exact for `normal`, close for the others) while the marginal distribution is exactly
//! the configured one at every ρ, so `jitter.ms` means the same thing with and without
//! correlation.
//!
//! Standardised shapes (before the ±4 clip, as netem's tables which saturate at ±4σ):
//! - `uniform`: `2u − 1` (±ms, netem's meaning of jitter without a table);
//! - `normal`: `z`;
//! - `pareto`: `(4/3)·(X − 1.5)`, `X = (1−u)^(−1/3)` (Pareto shape 3: netem's `pareto` table);
//! - `paretonormal`: `0.75·z + 0.25·pareto(u)` (same quantile: a comonotone blend).

use rand::Rng;
use rand_distr::StandardNormal;

use super::config::{Distribution, JitterConfig, JITTER_CLIP};
use super::rng::StreamRng;

/// Compiled jitter parameters (validated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JitterParams {
    /// Spread, ms.
    pub ms: f64,
    /// Shape.
    pub distribution: Distribution,
    /// Lag-one correlation, 0..1.
    pub correlation: f64,
}

impl From<&JitterConfig> for JitterParams {
    fn from(c: &JitterConfig) -> Self {
        JitterParams {
            ms: c.ms,
            distribution: c.distribution,
            correlation: c.correlation,
        }
    }
}

/// State of the correlated jitter process.
#[derive(Debug, Clone, Copy, Default)]
pub struct JitterState {
    z: f64,
    started: bool,
}

impl JitterState {
    /// Forgets the correlation memory (the next draw is fresh).
    pub fn reset(&mut self) {
        *self = JitterState::default();
    }

    /// Next jitter offset, ms (may be negative), in ±4·`p.ms`.
    pub fn draw_ms(&mut self, p: &JitterParams, rng: &mut StreamRng) -> f64 {
        let eps: f64 = rng.sample(StandardNormal);
        let rho = p.correlation.clamp(0.0, 1.0);
        self.z = if self.started {
            rho * self.z + (1.0 - rho * rho).sqrt() * eps
        } else {
            eps
        };
        self.started = true;
        p.ms * standardised(p.distribution, self.z)
    }
}

/// `Q(Φ(z))` of the distribution, clipped to ±[`JITTER_CLIP`].
pub fn standardised(d: Distribution, z: f64) -> f64 {
    if z.is_nan() {
        return 0.0;
    }
    let v = match d {
        Distribution::Normal => z,
        Distribution::Uniform => 2.0 * normal_cdf(z) - 1.0,
        Distribution::Pareto => pareto_shape(normal_cdf(z)),
        Distribution::Paretonormal => 0.75 * z + 0.25 * pareto_shape(normal_cdf(z)),
    };
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-JITTER_CLIP, JITTER_CLIP)
    }
}

/// netem's Pareto table shape at quantile `u`: `(4/3)·((1−u)^(−1/3) − 1.5)`, saturating at the
/// clip value.
fn pareto_shape(u: f64) -> f64 {
    let tail = (1.0 - u).max(1e-300);
    (4.0 / 3.0) * (tail.powf(-1.0 / 3.0) - 1.5)
}

/// Standard normal CDF Φ(z), |error| < 1.2e-7 (Numerical Recipes' Chebyshev erfc).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdf_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-6);
        assert!((normal_cdf(-1.96) - 0.024_997_895).abs() < 1e-6);
        assert!(normal_cdf(-40.0) >= 0.0 && normal_cdf(40.0) <= 1.0);
    }

    #[test]
    fn shapes_are_monotone_and_clipped() {
        for d in [
            Distribution::Uniform,
            Distribution::Normal,
            Distribution::Pareto,
            Distribution::Paretonormal,
        ] {
            let mut prev = f64::NEG_INFINITY;
            for i in -800..=800 {
                let v = standardised(d, f64::from(i) / 100.0);
                assert!(v >= prev - 1e-12, "{d:?} not monotone at {i}");
                assert!(v.abs() <= JITTER_CLIP);
                prev = v;
            }
            assert_eq!(standardised(d, f64::NAN), 0.0);
        }
        assert!((standardised(Distribution::Uniform, 50.0) - 1.0).abs() < 1e-9);
        assert!((standardised(Distribution::Pareto, -50.0) + 2.0 / 3.0).abs() < 1e-6);
    }
}
