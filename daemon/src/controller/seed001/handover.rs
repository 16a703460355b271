//! The VE controller's bumpless start: the hand-over from the plant's safe hold to the law.
//!
//! **Why.** Before the VE site's law is ACTIVE (and again after every re-activation: a stall, the
//! plant lost and back) the site sends `SAFE_STATE` commands and the plant applies its own safe
//! hold to the mirrors, `τ_hold` ([`tandem_model::telerehab::Mirrors::hold_torque`]: gravity
//! compensation, an equal third of the ball's weight, joint damping). The law's first output
//! differs from it at once: the squeeze demand, which the internal-force law (40) answers with
//! `(1 + K1) F_int^d` while no squeeze is measured yet, and the weight shared by σ_i (36)
//! instead of in thirds. At rest at the origin the law's first torque differs from the hold by
//! 52 % of the joint limit on the worst joint (`ve::tests`, mostly the squeeze); through the
//! whole system, before this hand-over, the recorded command stepped by 14 % of the limit in
//! one cycle when the law started (the bound is 5 %; the plant's hold then did not carry the
//! ball either, so its weight share stepped in too). The
//! sliding surface is not the cause: the law engages with `X_d` = the ball's position and
//! `Ẋ_d = 0`, so s_p is the ball's velocity, ≈ 0. The sliding-mode law has no integrator to
//! preload (the usual bumpless transfer of a PI law), so the start is a hand-over of the output
//! instead (Åström & Hägglund, *Advanced PID Control*, §13.5, "tracking" transfer):
//!
//! `τ = τ_hold + w(t) (τ_law − τ_hold)`, `w = 3x² − 2x³`, `x = t / T_h` clamped to [0, 1],
//!
//! t from the activation, T_h = [`HANDOVER_S`]. At the activation `τ = τ_hold`, exactly what the
//! plant was applying; the internal-force demand is introduced with the same weight
//! (`w F_int^d`) and its integrators (41) hold until `w = 1`, so nothing winds up while the law
//! is only partly applied and the law continues from zero integrals (continuous output).
//!
//! **Torque-rate bound during the hand-over.** Per cycle,
//! `|Δτ| ≤ max ẇ · dt · |τ_law − τ_hold| + |Δτ_law| + |Δτ_hold|` with `max ẇ = 1.5 / T_h`; with
//! both torques within the joint limit τ_max, the hand-over's own part is at most
//! `1.5 / 0.1 s × 1 ms × 2 τ_max = 3 %` of the limit per cycle, below the 5 % bound of the report
//! (`tandem report`'s `torque_step_bound_ratio`); with the 52 % difference measured at rest it is
//! 0.8 %.

/// Hand-over time T_h, s: short, because while the law is only partly applied the plant's hold
/// does not resist the fixture (a re-activation after a stall would let it pull the ball), and
/// long enough for the bound below.
pub const HANDOVER_S: f64 = 0.1;

/// Progress of the hand-over since the last activation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Handover {
    t_s: f64,
}

impl Default for Handover {
    /// Finished (w = 1) until the first [`Handover::restart`].
    fn default() -> Self {
        Self { t_s: HANDOVER_S }
    }
}

impl Handover {
    /// Starts from the hold (call on activation).
    pub fn restart(&mut self) {
        self.t_s = 0.0;
    }

    /// This cycle's weight w in [0, 1] (0 on the first cycle after [`Handover::restart`]), then
    /// advances by `dt_s` (a non-positive or non-finite `dt_s` holds).
    pub fn next(&mut self, dt_s: f64) -> f64 {
        let x = (self.t_s / HANDOVER_S).clamp(0.0, 1.0);
        if dt_s.is_finite() && dt_s > 0.0 {
            self.t_s = (self.t_s + dt_s).min(HANDOVER_S);
        }
        x * x * (3.0 - 2.0 * x)
    }

    /// Whether the law is fully applied.
    pub fn done(&self) -> bool {
        self.t_s >= HANDOVER_S
    }
}

/// `τ_hold + w (τ_law − τ_hold)`.
pub fn blend(hold: f64, law: f64, w: f64) -> f64 {
    hold + (law - hold) * w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_the_hold_and_ends_at_the_law_with_a_bounded_rate() {
        let mut h = Handover::default();
        assert!(h.done());
        assert_eq!(h.next(1e-3), 1.0);
        h.restart();
        let (hold, law) = (0.1, -0.9);
        let mut last = blend(hold, law, h.next(1e-3));
        assert_eq!(last, hold, "the first cycle applies exactly the hold");
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let tau = blend(hold, law, h.next(1e-3));
            worst = worst.max((tau - last).abs());
            last = tau;
        }
        assert!(h.done() && last == law);
        // max ẇ · dt · |law − hold| = 1.5 / 0.1 × 1e-3 × 1.0
        assert!(worst <= 1.5e-2 + 1e-12, "{worst}");
        // a bad dt holds
        h.restart();
        h.next(f64::NAN);
        h.next(-1.0);
        assert_eq!(h.next(1e-3), 0.0);
    }
}
