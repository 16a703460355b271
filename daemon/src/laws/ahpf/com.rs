//! The object's COM estimator, Sec. 3.1.
//!
//! Planar reading of (18): `R_o r_o = R(x_o) r` with `R_i = R(θ_o)` (the object's rotation,
//! seen by the vision system as the tip's angle) and `r = [r_1; r_2; r_3]` the object-frame
//! vectors from the COM to grasp 1, grasp 2 and the tip (6 parameters).
//!
//! Note (a property of (19), checked by the tests): with the damping `υ r̂` the fixed point of
//! (19) is `x̂_o = (x_e1 + x_e2 + x_t)/3`, the centroid of the three points, and
//! `R r̂_i = (p_i − x̂_o)/(1 + υ/φ)`. It is the COM when `r_1 + r_2 + r_3 = 0`, as in the paper's
//! set-up (three vectors of equal length 120° apart, see `tandem_model::dual_arm`); the
//! estimated lever arms are then shorter than the true ones by the factor `1/(1 + υ/φ)`
//! (0.5 % with the paper's φ = 1000, υ = 5).

use nalgebra::{SVector, Vector2};
use tandem_model::dual_arm::rot;

/// Gains of (19).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComGains {
    /// φ > 0.
    pub phi: f64,
    /// υ ≥ 0.
    pub upsilon: f64,
}

/// State of the estimator (19).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComEstimator {
    /// r̂ (object frame): grasp 1, grasp 2, tip.
    pub r: SVector<f64, 6>,
    /// x̂_o (position).
    pub x_o: Vector2<f64>,
}

impl ComEstimator {
    /// Starts from `r̂(0) = r0` with `x̂_o` consistent with the measurement.
    pub fn new(r0: SVector<f64, 6>, p: &[Vector2<f64>; 3], th: f64) -> Self {
        let mut s = Self {
            r: r0,
            x_o: Vector2::zeros(),
        };
        s.x_o = s.com(p, th);
        s
    }

    /// The vector `R_i r̂_i` (world frame) of point i.
    pub fn lever(&self, i: usize, th: f64) -> Vector2<f64> {
        rot(th, &Vector2::new(self.r[2 * i], self.r[2 * i + 1]))
    }

    /// Last line of (19): `x̂_o = ⅓ (x_e1 + x_e2 + x_t − Σ R_i r̂_i)`.
    pub fn com(&self, p: &[Vector2<f64>; 3], th: f64) -> Vector2<f64> {
        let mut s = Vector2::zeros();
        for (i, pi) in p.iter().enumerate() {
            s += pi - self.lever(i, th);
        }
        s / 3.0
    }

    /// (19): `X̂_et = X̂_o + R r̂`, `e = X_et − X̂_et`, `r̂̇ = φ Rᵀ e − υ r̂`, then x̂_o. `p` holds the
    /// measured positions `x_e1, x_e2, x_t`, `th` the object's angle, `dt` the step (explicit
    /// Euler; with φ·dt ≤ 1 the update is stable).
    ///
    /// Discretisation: `X̂_o` is formed from this cycle's measurement (with the previous r̂), so
    /// that `Σ e_i = 0` holds exactly as in continuous time. Using the previous cycle's `x̂_o`
    /// instead, with φ·dt = 1 the update is deadbeat in the common mode of r̂ and `x̂_o` freezes
    /// (it then follows the object only through υ, lagging by v/υ).
    pub fn step(&mut self, g: &ComGains, p: &[Vector2<f64>; 3], th: f64, dt: f64) {
        self.x_o = self.com(p, th);
        let mut rd = SVector::<f64, 6>::zeros();
        for (i, pi) in p.iter().enumerate() {
            let e = pi - (self.x_o + self.lever(i, th));
            let rte = rot(-th, &e);
            rd[2 * i] = g.phi * rte.x - g.upsilon * self.r[2 * i];
            rd[2 * i + 1] = g.phi * rte.y - g.upsilon * self.r[2 * i + 1];
        }
        self.r += rd * dt;
        self.x_o = self.com(p, th);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_the_centroid_which_is_the_com_when_the_levers_sum_to_zero() {
        // three levers 120° apart, rotating object
        let l = 0.9;
        let r: [Vector2<f64>; 3] = [0.0, 2.0, 4.0].map(|k: f64| {
            let a = k * std::f64::consts::FRAC_PI_3;
            Vector2::new(l * a.cos(), l * a.sin())
        });
        let com = Vector2::new(0.3, -0.2);
        let g = ComGains {
            phi: 1000.0,
            upsilon: 5.0,
        };
        let pts = |th: f64| r.map(|ri| com + rot(th, &ri));
        let mut e = ComEstimator::new(SVector::zeros(), &pts(0.0), 0.0);
        for k in 0..3000 {
            let th = -(k as f64) * 1e-3 / 60.0;
            e.step(&g, &pts(th), th, 1e-3);
        }
        assert!((e.x_o - com).norm() < 1e-9, "{}", e.x_o);
        let shrink = 1.0 / (1.0 + g.upsilon / g.phi);
        for (i, ri) in r.iter().enumerate() {
            let est = Vector2::new(e.r[2 * i], e.r[2 * i + 1]);
            assert!((est - ri * shrink).norm() < 1e-6, "{est} vs {ri}");
        }
    }

    #[test]
    fn off_centroid_com_is_not_identified_with_damping() {
        // the property the paper's set-up avoids: levers not summing to zero
        let r = [
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, 1.0),
            Vector2::new(1.0, 1.0),
        ];
        let g = ComGains {
            phi: 1000.0,
            upsilon: 5.0,
        };
        let p = r.map(|ri| ri);
        let mut e = ComEstimator::new(SVector::zeros(), &p, 0.0);
        for _ in 0..3000 {
            e.step(&g, &p, 0.0, 1e-3);
        }
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        assert!((e.x_o - centroid).norm() < 1e-9);
    }
}
