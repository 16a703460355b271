//! Delay-stability analyzer for the seed-000 scheme (Sec. V-B), the backend of `tandem check`.
//!
//! For each teleoperation subsystem (primary: Phantom ↔ EE, secondary: Quanser ↔ MP) and each
//! axis it reports:
//! - both sides of the delay-independent condition, (70)/(71) via (73)–(76) and (77)–(79):
//!   the a, b, c of a ω⁴ + b ω² + c derived from (74) (and the supplementary's printed b for
//!   comparison), the margin of (76)/(79), the minimum of |ℬ|² − |𝒜|² on a log grid, max |𝒜/ℬ|;
//! - the (69) loop gain max |𝒜₁/ℬ₁·𝒜₂/ℬ₂| over the grid;
//! - what the operator feels, (47)/(53): mass k_f⁻¹k_pΥ⁻¹C⁻¹, damping k_f⁻¹k_pΥ⁻¹(C⁻¹Λ + ε);
//! - the common mode (54)/(57) including the operator (and the environment for the primary):
//!   mass, damping, stiffness and whether all are positive — the free-motion problem of
//!   Table II shows up here as negative damping;
//! - ε of (45) next to the configured ε, the bound (42)/(43), the damping ratio of (42);
//! - the per-cycle gain of the algebraic loop through the force sensor (see `laws::adaptive`).
//!
//! Human and environment impedances are inputs ([`AnalysisInputs`]) with documented defaults.

pub mod delay_condition;

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::gains::{Gains, GainsError, N1, N2};
use crate::laws::epsilon::{critical_epsilon, difference_mode_damping_ratio, epsilon_lower_bound};
use crate::laws::teleop_primary::TeleopGains;
use delay_condition::{
    eq76_margin, grid_check, loop_gain_max, printed_b, quartic_coefficients, side_verdict,
    AxisGains, BreveImpedance, FrequencyGrid, GridResult, Quartic, SideVerdict,
};

/// A 1-D mass–damper–spring impedance (per axis), Eqs. (1)/(7)/(72).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impedance {
    /// Mass (kg), ≥ 0.
    pub mass_kg: f64,
    /// Damping (N·s/m), ≥ 0.
    pub damping_n_s_m: f64,
    /// Stiffness (N/m), ≥ 0.
    pub stiffness_n_m: f64,
}

impl Impedance {
    /// Default operator: a hand holding a stylus/handle, relaxed-to-moderate grasp.
    /// m_h ≈ 0.3 kg, d_h ≈ 10 N·s/m (range 5–20), k_h ≈ 200 N/m (range 100–300): the
    /// ranges reported for the human hand/arm at a haptic handle in the teleoperation
    /// literature (e.g. Speich, Shao & Goldfarb 2005; Tsuji et al. 1995; Dolan et al. 1993;
    /// the hand–stylus values used with Phantom-class devices).
    pub const DEFAULT_OPERATOR: Impedance = Impedance {
        mass_kg: 0.3,
        damping_n_s_m: 10.0,
        stiffness_n_m: 200.0,
    };
    /// Free motion (no contact).
    pub const FREE: Impedance = Impedance {
        mass_kg: 0.0,
        damping_n_s_m: 0.0,
        stiffness_n_m: 0.0,
    };

    fn validate(&self, path: &str) -> Result<(), GainsError> {
        for (f, v) in [
            ("mass_kg", self.mass_kg),
            ("damping_n_s_m", self.damping_n_s_m),
            ("stiffness_n_m", self.stiffness_n_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(GainsError::new(
                    format!("{path}.{f}"),
                    format!("{v}"),
                    "must be finite and >= 0",
                ));
            }
        }
        Ok(())
    }

    fn scaled(&self, s: f64) -> BreveImpedance {
        BreveImpedance {
            m: s * self.mass_kg,
            d: s * self.damping_n_s_m,
            k: s * self.stiffness_n_m,
        }
    }
}

/// What the analysis assumes about the people and the environment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisInputs {
    /// Operator 1 (on the Phantom, primary subsystem), per axis.
    pub operator1: Impedance,
    /// Operator 2 (on the Quanser, secondary subsystem), per axis.
    pub operator2: Impedance,
    /// The EE's environment (7); default free motion. (The MP never touches anything.)
    pub environment: Impedance,
    /// Frequency grid for the numeric check.
    pub grid: FrequencyGrid,
}

impl Default for AnalysisInputs {
    fn default() -> Self {
        Self {
            operator1: Impedance::DEFAULT_OPERATOR,
            operator2: Impedance::DEFAULT_OPERATOR,
            environment: Impedance::FREE,
            grid: FrequencyGrid::default(),
        }
    }
}

impl AnalysisInputs {
    /// Checks impedances ≥ 0 and the grid.
    pub fn validate(&self) -> Result<(), GainsError> {
        self.operator1.validate("analysis.operator1")?;
        self.operator2.validate("analysis.operator2")?;
        self.environment.validate("analysis.environment")?;
        let g = &self.grid;
        if !(g.omega_min_rad_s.is_finite()
            && g.omega_min_rad_s > 0.0
            && g.omega_max_rad_s.is_finite()
            && g.omega_max_rad_s > g.omega_min_rad_s)
        {
            return Err(GainsError::new(
                "analysis.grid",
                format!("[{}, {}]", g.omega_min_rad_s, g.omega_max_rad_s),
                "needs 0 < omega_min_rad_s < omega_max_rad_s",
            ));
        }
        if !(2..=1_000_000).contains(&g.points) {
            return Err(GainsError::new(
                "analysis.grid.points",
                format!("{}", g.points),
                "must be in 2..=1000000",
            ));
        }
        Ok(())
    }
}

/// One side of a subsystem: (70) robot side / (71) operator side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SideReport {
    /// The impedance (m̆, d̆, k̆) entering (73).
    pub breve: BreveImpedance,
    /// a, b, c derived from (74)/(77).
    pub quartic: Quartic,
    /// b as printed in the supplementary (contains a typo), for comparison.
    pub printed_b: f64,
    /// b + 2√(ac) of (76)/(79).
    pub margin: f64,
    /// Numeric check on the grid.
    pub grid: GridResult,
    /// Closed-form verdict.
    pub verdict: SideVerdict,
}

/// Sign of a net coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sign {
    /// > 0.
    Positive,
    /// = 0.
    Zero,
    /// < 0.
    Negative,
}

fn sign(v: f64) -> Sign {
    if v > 0.0 {
        Sign::Positive
    } else if v < 0.0 {
        Sign::Negative
    } else {
        Sign::Zero
    }
}

/// The common mode (54)/(57) in the filtered local position x̃_lo, per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CommonMode {
    /// M_h + k_f⁻¹k_p(M_e + Υ⁻¹C⁻¹) (kg).
    pub mass_kg: f64,
    /// D_h + k_f⁻¹k_p(D_e + Υ⁻¹C⁻¹Λ + Υ⁻¹ε) (N·s/m).
    pub damping_n_s_m: f64,
    /// Sign of the damping.
    pub damping_sign: Sign,
    /// K_h + k_f⁻¹k_p K_e (N/m).
    pub stiffness_n_m: f64,
    /// All three coefficients > 0 (Lemma 3 applies: the common mode is stable).
    pub stable: bool,
}

/// One axis of one subsystem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisReport {
    /// Axis index (0 = x).
    pub axis: usize,
    /// Gains on this axis.
    pub gains: AxisGains,
    /// ε of (45) for this Λ and C (critical damping of (42)).
    pub epsilon_eq45: f64,
    /// The bound −2 − C⁻¹Λ of (42)/(43).
    pub epsilon_lower_bound: f64,
    /// Damping ratio of the difference mode (42) with the configured ε.
    pub difference_mode_damping_ratio: f64,
    /// What the operator feels, (47)/(53): apparent mass k_f⁻¹k_pΥ⁻¹C⁻¹ (kg).
    pub felt_mass_kg: f64,
    /// … and apparent damping k_f⁻¹k_pΥ⁻¹(C⁻¹Λ + ε) (N·s/m).
    pub felt_damping_n_s_m: f64,
    /// Common mode with the operator (and environment).
    pub common_mode: CommonMode,
    /// Robot side, (70) (EE with the environment) or the MP side of (77).
    pub robot_side: SideReport,
    /// Operator side, (71) or the operator side of (77).
    pub operator_side: SideReport,
    /// max over the grid of the (69) loop gain.
    pub loop_gain_max: f64,
    /// ω of that maximum (rad/s).
    pub loop_gain_max_omega_rad_s: f64,
    /// The delay-independent condition holds: no side fails and not both marginal.
    pub delay_condition_holds: bool,
    /// Per-cycle gain m_h Υ k_f k_p⁻¹ C of the force-sensor algebraic loop (must be < 1).
    pub algebraic_loop_gain: f64,
    /// All of: delay condition, common-mode stability, algebraic loop < 1, ε above bound.
    pub ok: bool,
}

/// One subsystem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubsystemReport {
    /// "primary" or "secondary".
    pub name: &'static str,
    /// Human-readable description.
    pub title: &'static str,
    /// Per-axis results.
    pub axes: Vec<AxisReport>,
    /// Every axis ok.
    pub ok: bool,
}

/// The analyzer's output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// Profile name.
    pub profile: String,
    /// Assumptions.
    pub inputs: AnalysisInputs,
    /// Primary and secondary subsystems.
    pub subsystems: Vec<SubsystemReport>,
    /// Every subsystem ok.
    pub ok: bool,
}

fn axis_gains<const N: usize>(g: &TeleopGains<N>, i: usize) -> AxisGains {
    AxisGains {
        k_p: g.k_p[i],
        k_f: g.k_f[i],
        lambda_per_s: g.lambda_per_s[i],
        upsilon_s_per_kg: g.upsilon_s_per_kg[i],
        epsilon: g.epsilon[i],
        bandwidth_rad_s: g.bandwidth_rad_s[i],
    }
}

fn side(g: &AxisGains, z: BreveImpedance, grid: &FrequencyGrid) -> SideReport {
    let q = quartic_coefficients(g, &z);
    SideReport {
        breve: z,
        quartic: q,
        printed_b: printed_b(g, &z),
        margin: eq76_margin(&q),
        grid: grid_check(g, &z, grid),
        verdict: side_verdict(&q),
    }
}

/// Analyzes one axis: `env` is the environment (None for the MP: m̆ = d̆ = k̆ = 0 and no D_e).
pub fn analyze_axis(
    axis: usize,
    g: &AxisGains,
    operator: &Impedance,
    env: &Impedance,
    grid: &FrequencyGrid,
) -> AxisReport {
    let (c, l, u, e) = (
        g.bandwidth_rad_s,
        g.lambda_per_s,
        g.upsilon_s_per_kg,
        g.epsilon,
    );
    let s = g.k_p / g.k_f; // k_f⁻¹ k_p
    let felt_mass = s / (u * c);
    let felt_damping = s / u * (l / c + e);
    let cm_mass = operator.mass_kg + s * env.mass_kg + felt_mass;
    let cm_damp = operator.damping_n_s_m + s * env.damping_n_s_m + felt_damping;
    let cm_stiff = operator.stiffness_n_m + s * env.stiffness_n_m;
    let common_mode = CommonMode {
        mass_kg: cm_mass,
        damping_n_s_m: cm_damp,
        damping_sign: sign(cm_damp),
        stiffness_n_m: cm_stiff,
        stable: cm_mass > 0.0 && cm_damp > 0.0 && cm_stiff > 0.0,
    };
    let robot = side(g, env.scaled(1.0), grid);
    let op = side(g, operator.scaled(g.k_f / g.k_p), grid);
    let (lg, lg_w) = loop_gain_max(g, &robot.breve, &op.breve, grid);
    let delay_ok = robot.verdict != SideVerdict::Fail
        && op.verdict != SideVerdict::Fail
        && !(robot.verdict == SideVerdict::Marginal && op.verdict == SideVerdict::Marginal);
    let alg = operator.mass_kg * u * (g.k_f / g.k_p) * (1.0 - (-c * 1e-3f64).exp()) / 1e-3;
    let bound = epsilon_lower_bound(l, c);
    AxisReport {
        axis,
        gains: *g,
        epsilon_eq45: critical_epsilon(l, c),
        epsilon_lower_bound: bound,
        difference_mode_damping_ratio: difference_mode_damping_ratio(l, c, e),
        felt_mass_kg: felt_mass,
        felt_damping_n_s_m: felt_damping,
        common_mode,
        robot_side: robot,
        operator_side: op,
        loop_gain_max: lg,
        loop_gain_max_omega_rad_s: lg_w,
        delay_condition_holds: delay_ok,
        algebraic_loop_gain: alg,
        ok: delay_ok && common_mode.stable && alg < 1.0 && e > bound,
    }
}

fn subsystem<const N: usize>(
    name: &'static str,
    title: &'static str,
    g: &TeleopGains<N>,
    operator: &Impedance,
    env: &Impedance,
    grid: &FrequencyGrid,
) -> SubsystemReport {
    let axes: Vec<AxisReport> = (0..N)
        .map(|i| analyze_axis(i, &axis_gains(g, i), operator, env, grid))
        .collect();
    let ok = axes.iter().all(|a| a.ok);
    SubsystemReport {
        name,
        title,
        axes,
        ok,
    }
}

/// Runs the analysis for a profile: every teleoperation subsystem it has (`primary`,
/// `secondary`); fails if it has neither (e.g. the trajectory-only `table1`).
/// The algebraic-loop gain assumes the 1 kHz period of the daemon.
pub fn analyze(gains: &Gains, inputs: &AnalysisInputs) -> Result<StabilityReport, GainsError> {
    gains.validate()?;
    inputs.validate()?;
    if gains.primary.is_none() && gains.secondary.is_none() {
        return Err(crate::gains::missing("primary / profile.secondary"));
    }
    let mut subsystems = Vec::with_capacity(2);
    if gains.primary.is_some() {
        subsystems.push(subsystem::<N1>(
            "primary",
            "primary: operator 1 (Phantom) <-> WMM end-effector, (70)/(71) via (73)-(76)",
            &gains.primary_gains()?,
            &inputs.operator1,
            &inputs.environment,
            &inputs.grid,
        ));
    }
    if gains.secondary.is_some() {
        subsystems.push(subsystem::<N2>(
            "secondary",
            "secondary: operator 2 (Quanser) <-> WMM mobile platform, (77)-(79)",
            &gains.secondary_gains()?,
            &inputs.operator2,
            &Impedance::FREE,
            &inputs.grid,
        ));
    }
    let ok = subsystems.iter().all(|s| s.ok);
    Ok(StabilityReport {
        profile: gains.name.clone(),
        inputs: *inputs,
        subsystems,
        ok,
    })
}

fn verdict_word(v: SideVerdict) -> &'static str {
    match v {
        SideVerdict::Strict => "holds",
        SideVerdict::Marginal => "holds for w > 0 (|A/B| -> 1 at DC: no stiffness on this side)",
        SideVerdict::Fail => "FAILS",
    }
}

fn same_axis(a: &AxisReport, b: &AxisReport) -> bool {
    a.gains == b.gains
}

/// Human-readable rendering of a report (for `tandem check`).
pub fn render_text(r: &StabilityReport) -> String {
    let mut o = String::new();
    let i = &r.inputs;
    let _ = writeln!(o, "stability check of profile {:?}", r.profile);
    let imp = |z: &Impedance| {
        format!(
            "m = {} kg, d = {} N*s/m, k = {} N/m",
            z.mass_kg, z.damping_n_s_m, z.stiffness_n_m
        )
    };
    let _ = writeln!(o, "  operator 1: {}", imp(&i.operator1));
    let _ = writeln!(o, "  operator 2: {}", imp(&i.operator2));
    let _ = writeln!(o, "  environment (EE): {}", imp(&i.environment));
    let _ = writeln!(
        o,
        "  grid: {} points, {:e}..{:e} rad/s",
        i.grid.points, i.grid.omega_min_rad_s, i.grid.omega_max_rad_s
    );
    for s in &r.subsystems {
        let _ = writeln!(o, "\n{}", s.title);
        let mut k = 0;
        while k < s.axes.len() {
            let a = &s.axes[k];
            let mut j = k + 1;
            while j < s.axes.len() && same_axis(a, &s.axes[j]) {
                j += 1;
            }
            let names: Vec<String> = (k..j)
                .map(|n| {
                    ["x", "y", "z"]
                        .get(n)
                        .map_or(n.to_string(), |s| s.to_string())
                })
                .collect();
            render_axis(&mut o, a, &names.join(","));
            k = j;
        }
        let _ = writeln!(o, "  => {}: {}", s.name, if s.ok { "OK" } else { "NOT OK" });
    }
    let _ = writeln!(o, "\noverall: {}", if r.ok { "OK" } else { "NOT OK" });
    o
}

fn render_axis(o: &mut String, a: &AxisReport, axes: &str) {
    let g = &a.gains;
    let _ = writeln!(
        o,
        "  axes {axes}: k_p = {}, k_f = {}, lambda = {} 1/s, upsilon = {} s/kg, epsilon = {}, C = {} rad/s",
        g.k_p, g.k_f, g.lambda_per_s, g.upsilon_s_per_kg, g.epsilon, g.bandwidth_rad_s
    );
    let _ = writeln!(
        o,
        "    epsilon: configured {:.4}, Eq. (45) critical {:.4}, bound (42) > {:.4}; difference mode (42) damping ratio {:.3}",
        g.epsilon, a.epsilon_eq45, a.epsilon_lower_bound, a.difference_mode_damping_ratio
    );
    let _ = writeln!(
        o,
        "    operator feels (47)/(53): mass {:.3} kg, damping {:.3} N*s/m",
        a.felt_mass_kg, a.felt_damping_n_s_m
    );
    let cm = &a.common_mode;
    let _ = writeln!(
        o,
        "    common mode (54)/(57) with operator: mass {:.3} kg, damping {:.3} N*s/m ({}), stiffness {:.3} N/m -> {}",
        cm.mass_kg,
        cm.damping_n_s_m,
        match cm.damping_sign {
            Sign::Positive => "positive",
            Sign::Zero => "ZERO",
            Sign::Negative => "NEGATIVE",
        },
        cm.stiffness_n_m,
        if cm.stable { "stable" } else { "UNSTABLE" }
    );
    for (name, s) in [
        ("robot side", &a.robot_side),
        ("operator side", &a.operator_side),
    ] {
        let q = &s.quartic;
        let _ = writeln!(
            o,
            "    {name}: a = {:.6}, b = {:.6} (printed formula: {:.6}), c = {:.6}; margin b + 2 sqrt(ac) = {:.6} -> {}",
            q.a, q.b, s.printed_b, q.c, s.margin, verdict_word(s.verdict)
        );
        let _ = writeln!(
            o,
            "      grid: min |B|^2 - |A|^2 = {:.6e} at w = {:.4e} rad/s, max |A/B| = {:.6} at w = {:.4e} rad/s",
            s.grid.min_lhs, s.grid.omega_at_min_rad_s, s.grid.max_ratio, s.grid.omega_at_max_ratio_rad_s
        );
    }
    let _ = writeln!(
        o,
        "    loop gain (69): max {:.6} at w = {:.4e} rad/s; delay-independent condition {}",
        a.loop_gain_max,
        a.loop_gain_max_omega_rad_s,
        if a.delay_condition_holds {
            "holds"
        } else {
            "FAILS"
        }
    );
    let _ = writeln!(
        o,
        "    force-sensor algebraic loop gain per cycle (1 kHz): {:.3} ({})",
        a.algebraic_loop_gain,
        if a.algebraic_loop_gain < 1.0 {
            "< 1, ok"
        } else {
            ">= 1: oscillates at the sampling rate"
        }
    );
}
