//! The transient-shaping gain ε of the teleoperation laws: its lower bound (42)/(43) and the
//! critical-damping choice (45). All gains are diagonal, so everything here is per axis.

/// Eq. (45): ε = 2√2 Λ^{1/2} C^{−1/2} − Λ C^{−1} − 2, the ε that makes the difference mode (42)
/// critically damped (a repeated root). Per axis; Λ (1/s) and C (rad/s) must be > 0.
pub fn critical_epsilon(lambda_per_s: f64, bandwidth_rad_s: f64) -> f64 {
    2.0 * 2f64.sqrt() * (lambda_per_s / bandwidth_rad_s).sqrt()
        - lambda_per_s / bandwidth_rad_s
        - 2.0
}

/// Eqs. (42)/(43): the lower bound −2 − C⁻¹Λ that ε must exceed for the difference mode
/// C⁻¹s² + (C⁻¹Λ + ε + 2)s + 2Λ to be Hurwitz.
pub fn epsilon_lower_bound(lambda_per_s: f64, bandwidth_rad_s: f64) -> f64 {
    -2.0 - lambda_per_s / bandwidth_rad_s
}

/// Eq. (42): the characteristic polynomial of the difference mode 𝒳̃ = k_p x̃_lo − x̃_re,
/// returned as (s², s¹, s⁰) coefficients: (C⁻¹, C⁻¹Λ + ε + 2, 2Λ).
pub fn difference_mode_polynomial(
    lambda_per_s: f64,
    bandwidth_rad_s: f64,
    epsilon: f64,
) -> [f64; 3] {
    [
        1.0 / bandwidth_rad_s,
        lambda_per_s / bandwidth_rad_s + epsilon + 2.0,
        2.0 * lambda_per_s,
    ]
}

/// Damping ratio ζ of the difference mode (42): ζ = 1 is the critical damping of (45).
pub fn difference_mode_damping_ratio(lambda_per_s: f64, bandwidth_rad_s: f64, epsilon: f64) -> f64 {
    let [a, b, c] = difference_mode_polynomial(lambda_per_s, bandwidth_rad_s, epsilon);
    b / (2.0 * (a * c).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_epsilons_come_from_45() {
        let e1 = critical_epsilon(4.8, 50.0);
        let e2 = critical_epsilon(3.2, 50.0);
        assert!((e1 - (-1.2197)).abs() < 1e-3, "{e1}");
        assert!((e2 - (-1.3485)).abs() < 1e-3, "{e2}");
        // Table II prints these rounded to one decimal (−1.35 appears as −1.3).
        assert!((e1 - -1.2).abs() < 0.05 && (e2 - -1.3).abs() < 0.05);
        assert!(e1 > epsilon_lower_bound(4.8, 50.0));
        assert!(e2 > epsilon_lower_bound(3.2, 50.0));
    }

    #[test]
    fn critical_epsilon_gives_repeated_root() {
        for (l, c) in [(4.8, 50.0), (3.2, 50.0), (1.0, 10.0)] {
            let e = critical_epsilon(l, c);
            let [a, b, k] = difference_mode_polynomial(l, c, e);
            let disc = b * b - 4.0 * a * k;
            assert!(disc.abs() < 1e-12, "discriminant {disc}");
            assert!((difference_mode_damping_ratio(l, c, e) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn bound_is_where_damping_vanishes() {
        let b = epsilon_lower_bound(4.8, 50.0);
        assert!(difference_mode_polynomial(4.8, 50.0, b)[1].abs() < 1e-15);
    }
}
