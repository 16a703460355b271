//! The delay-independent stability condition of Sec. V-B, 1-D per axis: ‖𝒜/ℬ‖∞ < 1 (73) for
//! each side of a subsystem, i.e. |ℬ(jω)|² − |𝒜(jω)|² = a ω⁴ + b ω² + c > 0, (74)/(75) primary
//! and (77)/(78) secondary, with the closed-form condition (76)/(79).
//!
//! a, b, c are derived here by expanding (74) (the supplementary's printed b₁, b₂ contain a
//! typo; see [`quartic_coefficients`]). Writing L = Λ, U = Υ and (m, d, k) = (m̆, d̆, k̆):
//!
//! - ω⁴: (1 + CUm)² − (CUm)² = 1 + 2CUm
//! - ω⁰: (CL + CUk)² − (CL − CUk)² = 4C²LUk
//! - ω²: −2(CL + CUk)(1 + CUm) − 2(CL − CUk)CUm + (C + L + CUd + Cε)² − (C − CUd)²
//!   = −2CL − 2CUk − 4C²LUm + (L + Cε + 2CUd)(L + 2C + Cε)
//!   = L² + 2CLε + C²ε(2 + ε) + 2CU(Ld + 2Cd + Cεd − k − 2CLm).
//!
//! The printed b has "2CΥ(… + ε + …)" where the expansion gives 2CΛε (outside the 2CΥ factor);
//! the other terms agree.

use serde::Serialize;

/// A side's impedance seen through (73): (m̆, d̆, k̆). For (70) the environment (m_e, d_e, k_e);
/// for (71) (k_f/k_p)·(m_h, d_h, k_h); for the MP side of (77) zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BreveImpedance {
    /// m̆ (kg).
    pub m: f64,
    /// d̆ (N·s/m).
    pub d: f64,
    /// k̆ (N/m).
    pub k: f64,
}

/// The gains of one axis of one subsystem, as the condition needs them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisGains {
    /// k_p.
    pub k_p: f64,
    /// k_f.
    pub k_f: f64,
    /// Λ (1/s).
    pub lambda_per_s: f64,
    /// Υ (s/kg).
    pub upsilon_s_per_kg: f64,
    /// ε.
    pub epsilon: f64,
    /// C (rad/s).
    pub bandwidth_rad_s: f64,
}

/// A complex number (re, im); just enough for (73).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// |z|².
    pub fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
}

/// Eq. (73): 𝒜(jω) = −CΥm̆(jω)² + (C − CΥd̆)(jω) + (CΛ − CΥk̆) and
/// ℬ(jω) = (1 + CΥm̆)(jω)² + (C + Λ + CΥd̆ + Cε)(jω) + (CΛ + CΥk̆). Returns (𝒜, ℬ).
pub fn eq73_a_b(g: &AxisGains, z: &BreveImpedance, omega: f64) -> (Complex, Complex) {
    let (c, l, u, e) = (
        g.bandwidth_rad_s,
        g.lambda_per_s,
        g.upsilon_s_per_kg,
        g.epsilon,
    );
    let w2 = omega * omega;
    let a = Complex {
        re: c * u * z.m * w2 + (c * l - c * u * z.k),
        im: (c - c * u * z.d) * omega,
    };
    let b = Complex {
        re: (c * l + c * u * z.k) - (1.0 + c * u * z.m) * w2,
        im: (c + l + c * u * z.d + c * e) * omega,
    };
    (a, b)
}

/// Left side of (74)/(77) evaluated directly: |ℬ(jω)|² − |𝒜(jω)|².
pub fn eq74_lhs(g: &AxisGains, z: &BreveImpedance, omega: f64) -> f64 {
    let (a, b) = eq73_a_b(g, z, omega);
    b.norm_sqr() - a.norm_sqr()
}

/// Coefficients of (75)/(78): a ω⁴ + b ω² + c, derived from (74) (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quartic {
    /// a = 1 + 2CΥm̆.
    pub a: f64,
    /// b = Λ² + 2CΛε + C²ε(2 + ε) + 2CΥ(Λd̆ + 2Cd̆ + Cεd̆ − k̆ − 2CΛm̆).
    pub b: f64,
    /// c = 4C²ΛΥk̆.
    pub c: f64,
}

/// Eqs. (75)/(78): a, b, c from the expansion of (74)/(77).
pub fn quartic_coefficients(g: &AxisGains, z: &BreveImpedance) -> Quartic {
    let (c, l, u, e) = (
        g.bandwidth_rad_s,
        g.lambda_per_s,
        g.upsilon_s_per_kg,
        g.epsilon,
    );
    let (m, d, k) = (z.m, z.d, z.k);
    Quartic {
        a: 1.0 + 2.0 * c * u * m,
        b: l * l
            + 2.0 * c * l * e
            + c * c * e * (2.0 + e)
            + 2.0 * c * u * (l * d + 2.0 * c * d + c * e * d - k - 2.0 * c * l * m),
        c: 4.0 * c * c * l * u * k,
    }
}

/// b as printed in the supplementary ("Detailed information of eq. (75)"), for comparison only:
/// Λ² + 2CΥ(Λd̆ − 2CΛm̆ + ε + 2Cd̆ − k̆ + Cεd̆) + C²(2 + ε)ε.
pub fn printed_b(g: &AxisGains, z: &BreveImpedance) -> f64 {
    let (c, l, u, e) = (
        g.bandwidth_rad_s,
        g.lambda_per_s,
        g.upsilon_s_per_kg,
        g.epsilon,
    );
    l * l
        + 2.0 * c * u * (l * z.d - 2.0 * c * l * z.m + e + 2.0 * c * z.d - z.k + c * e * z.d)
        + c * c * (2.0 + e) * e
}

/// Eqs. (76)/(79): the margin b + 2√(ac) (= b + 4C√(ΛΥk̆(1 + 2CΥm̆))). With a > 0, c ≥ 0 the
/// quartic is positive for every ω > 0 iff this margin is > 0 (when c > 0) or b ≥ 0 (when c = 0,
/// where the margin is b itself).
pub fn eq76_margin(q: &Quartic) -> f64 {
    q.b + 2.0 * (q.a * q.c).max(0.0).sqrt()
}

/// How one side of a subsystem fares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SideVerdict {
    /// |𝒜/ℬ| < 1 at every frequency including DC.
    Strict,
    /// |𝒜/ℬ| < 1 for ω > 0 and → 1 as ω → 0 (c = 0, b ≥ 0: no stiffness on this side).
    Marginal,
    /// |𝒜/ℬ| > 1 somewhere: the condition (76)/(79) fails.
    Fail,
}

/// Verdict from the closed form.
pub fn side_verdict(q: &Quartic) -> SideVerdict {
    if q.a.is_nan() || q.a <= 0.0 || q.c < 0.0 {
        return SideVerdict::Fail;
    }
    if q.c > 0.0 {
        if eq76_margin(q) > 0.0 {
            SideVerdict::Strict
        } else {
            SideVerdict::Fail
        }
    } else if q.b >= 0.0 {
        SideVerdict::Marginal
    } else {
        SideVerdict::Fail
    }
}

/// Log-spaced frequency grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrequencyGrid {
    /// Lowest ω (rad/s), > 0.
    pub omega_min_rad_s: f64,
    /// Highest ω (rad/s), > omega_min.
    pub omega_max_rad_s: f64,
    /// Number of points, ≥ 2.
    pub points: usize,
}

impl Default for FrequencyGrid {
    fn default() -> Self {
        Self {
            omega_min_rad_s: 1e-3,
            omega_max_rad_s: 1e4,
            points: 2000,
        }
    }
}

impl FrequencyGrid {
    /// The i-th frequency.
    pub fn omega(&self, i: usize) -> f64 {
        let n = self.points.max(2);
        let (l0, l1) = (self.omega_min_rad_s.ln(), self.omega_max_rad_s.ln());
        (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp()
    }
}

/// The numeric side of the check on a grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridResult {
    /// min over the grid of |ℬ|² − |𝒜|².
    pub min_lhs: f64,
    /// ω where it occurs (rad/s).
    pub omega_at_min_rad_s: f64,
    /// max over the grid of |𝒜/ℬ|.
    pub max_ratio: f64,
    /// ω where it occurs (rad/s).
    pub omega_at_max_ratio_rad_s: f64,
}

/// Evaluates (73)/(74) on the grid.
pub fn grid_check(g: &AxisGains, z: &BreveImpedance, grid: &FrequencyGrid) -> GridResult {
    let mut r = GridResult {
        min_lhs: f64::INFINITY,
        omega_at_min_rad_s: f64::NAN,
        max_ratio: 0.0,
        omega_at_max_ratio_rad_s: f64::NAN,
    };
    for i in 0..grid.points.max(2) {
        let w = grid.omega(i);
        let (a, b) = eq73_a_b(g, z, w);
        let lhs = b.norm_sqr() - a.norm_sqr();
        if lhs < r.min_lhs {
            r.min_lhs = lhs;
            r.omega_at_min_rad_s = w;
        }
        let ratio = (a.norm_sqr() / b.norm_sqr()).sqrt();
        if ratio > r.max_ratio {
            r.max_ratio = ratio;
            r.omega_at_max_ratio_rad_s = w;
        }
    }
    r
}

/// max over the grid of the (69) loop gain |𝒜₁/ℬ₁|·|𝒜₂/ℬ₂| (product of both sides' ratios):
/// the sufficient condition (69) for stability under any delay is that this is < 1.
pub fn loop_gain_max(
    g: &AxisGains,
    robot: &BreveImpedance,
    operator: &BreveImpedance,
    grid: &FrequencyGrid,
) -> (f64, f64) {
    let mut best = (0.0, f64::NAN);
    for i in 0..grid.points.max(2) {
        let w = grid.omega(i);
        let (a1, b1) = eq73_a_b(g, robot, w);
        let (a2, b2) = eq73_a_b(g, operator, w);
        let l = (a1.norm_sqr() / b1.norm_sqr() * a2.norm_sqr() / b2.norm_sqr()).sqrt();
        if l > best.0 {
            best = (l, w);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table2() -> AxisGains {
        AxisGains {
            k_p: 3.0,
            k_f: 6.0,
            lambda_per_s: 4.8,
            upsilon_s_per_kg: 0.01,
            epsilon: -1.2,
            bandwidth_rad_s: 50.0,
        }
    }

    #[test]
    fn coefficients_match_numeric_expansion_on_grid() {
        let cases = [
            (
                table2(),
                BreveImpedance {
                    m: 0.6,
                    d: 20.0,
                    k: 400.0,
                },
            ),
            (
                table2(),
                BreveImpedance {
                    m: 0.0,
                    d: 0.0,
                    k: 0.0,
                },
            ),
            (
                AxisGains {
                    epsilon: 0.3,
                    lambda_per_s: 2.0,
                    upsilon_s_per_kg: 0.05,
                    ..table2()
                },
                BreveImpedance {
                    m: 2.0,
                    d: 7.0,
                    k: 1000.0,
                },
            ),
        ];
        let grid = FrequencyGrid::default();
        for (g, z) in cases {
            let q = quartic_coefficients(&g, &z);
            for i in 0..grid.points {
                let w = grid.omega(i);
                let lhs = eq74_lhs(&g, &z, w);
                let poly = q.a * w.powi(4) + q.b * w * w + q.c;
                let scale = 1.0 + lhs.abs().max(poly.abs());
                assert!((lhs - poly).abs() / scale < 1e-9, "ω={w}: {lhs} vs {poly}");
            }
        }
    }

    #[test]
    fn hand_checked_case() {
        // C = Λ = Υ = 1, ε = 0, no impedance: 𝒜 = jω + 1, ℬ = (jω + 1)²,
        // |ℬ|² − |𝒜|² = (1 + ω²)² − (1 + ω²) = ω⁴ + ω²  →  a = 1, b = 1, c = 0.
        let g = AxisGains {
            k_p: 1.0,
            k_f: 1.0,
            lambda_per_s: 1.0,
            upsilon_s_per_kg: 1.0,
            epsilon: 0.0,
            bandwidth_rad_s: 1.0,
        };
        let q = quartic_coefficients(
            &g,
            &BreveImpedance {
                m: 0.0,
                d: 0.0,
                k: 0.0,
            },
        );
        assert_eq!((q.a, q.b, q.c), (1.0, 1.0, 0.0));
        assert_eq!(side_verdict(&q), SideVerdict::Marginal);
        // with k̆ = 1: a = 1, c = 4, b = 1 − 2 = −1, margin = −1 + 2·2 = 3 > 0
        let q = quartic_coefficients(
            &g,
            &BreveImpedance {
                m: 0.0,
                d: 0.0,
                k: 1.0,
            },
        );
        assert_eq!((q.a, q.b, q.c), (1.0, -1.0, 4.0));
        assert_eq!(eq76_margin(&q), 3.0);
        assert_eq!(side_verdict(&q), SideVerdict::Strict);
    }

    #[test]
    fn printed_b_differs_only_in_the_epsilon_term() {
        let g = table2();
        let z = BreveImpedance {
            m: 0.6,
            d: 20.0,
            k: 400.0,
        };
        let q = quartic_coefficients(&g, &z);
        let (c, l, u, e) = (50.0, 4.8, 0.01, -1.2);
        let diff = q.b - printed_b(&g, &z);
        assert!((diff - (2.0 * c * l * e - 2.0 * c * u * e)).abs() < 1e-9);
        // and the printed form does not match the numeric expansion
        let w: f64 = 3.0;
        let lhs = eq74_lhs(&g, &z, w);
        let printed = q.a * w.powi(4) + printed_b(&g, &z) * w * w + q.c;
        assert!((lhs - printed).abs() > 1.0);
    }

    #[test]
    fn closed_form_agrees_with_grid() {
        for eps in [-1.2, -0.5, 0.0, 0.5] {
            for k in [0.0, 100.0, 400.0] {
                let g = AxisGains {
                    epsilon: eps,
                    ..table2()
                };
                let z = BreveImpedance { m: 0.6, d: 20.0, k };
                let q = quartic_coefficients(&g, &z);
                let v = side_verdict(&q);
                let r = grid_check(&g, &z, &FrequencyGrid::default());
                match v {
                    SideVerdict::Fail => assert!(r.min_lhs < 0.0, "eps={eps} k={k}"),
                    _ => assert!(r.min_lhs > 0.0 && r.max_ratio < 1.0, "eps={eps} k={k}"),
                }
            }
        }
    }
}
