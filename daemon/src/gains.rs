//! Controller gains (Tables I and II of seed 000 as named profiles).
//!
//! A profile is a TOML file (`config/profiles/*.toml`); the three shipped ones are embedded in
//! the binary and loaded by name with [`Gains::from_profile_name`]: `stable` (the default:
//! Table II with ε1 = ε2 = 0), `table2` (Table II literally) and `table1` (Table I, trajectory
//! tracking mode only). [`Gains::from_path`] loads any other file. Every load validates; an
//! error names the field path, the value and what is allowed, e.g.
//! `profile.primary.lambda_per_s = -1: must be > 0`.
//!
//! Diagonal gains are written as a scalar (all axes equal, as the paper's tables do) or as an
//! array with one value per axis, e.g. `k_gain = [12.0, 12.0, 8.0]`.

use std::path::Path;
use tandem_runtime::error::FieldError;

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::laws::admittance::AdmittanceConfig;
use crate::laws::epsilon::epsilon_lower_bound;
use crate::laws::singularity::SingularityGains;
use crate::laws::teleop_primary::TeleopGains;

/// Cartesian dimension of the primary subsystem (Phantom / EE position): n1 = 3.
pub const N1: usize = 3;
/// Cartesian dimension of the secondary subsystem (Quanser / MP translation): n2 = 2.
pub const N2: usize = 2;
/// Joints of the first local robot (Phantom Premium 1.5A).
pub const N_1LO: usize = 3;
/// Joints of the second local robot (Quanser 2-DOF).
pub const N_2LO: usize = 2;
/// WMM velocity inputs: 4 mecanum wheels + 7 arm joints.
pub const N_RE: usize = 11;
/// Mecanum wheels.
pub const N_WHEELS: usize = 4;

const STABLE_TOML: &str = include_str!("../../config/profiles/stable.toml");
const TABLE1_TOML: &str = include_str!("../../config/profiles/table1.toml");
const TABLE2_TOML: &str = include_str!("../../config/profiles/table2.toml");

/// Names of the embedded profiles, default first.
pub const PROFILE_NAMES: [&str; 3] = ["stable", "table2", "table1"];

/// A diagonal gain: one value for every axis, or one per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AxisGain {
    /// Same value on every axis.
    Scalar(f64),
    /// One value per axis.
    PerAxis(Vec<f64>),
}

impl AxisGain {
    /// The values as an N-vector (a scalar is broadcast). Fails on a wrong length.
    pub fn to_svector<const N: usize>(&self, path: &str) -> Result<SVector<f64, N>, GainsError> {
        match self {
            AxisGain::Scalar(v) => Ok(SVector::repeat(*v)),
            AxisGain::PerAxis(v) if v.len() == N => Ok(SVector::from_column_slice(v)),
            AxisGain::PerAxis(v) => Err(invalid(
                path,
                format!("{v:?}"),
                format!(
                    "must be a number or an array of {N} numbers (got {})",
                    v.len()
                ),
            )),
        }
    }

    fn values(&self) -> &[f64] {
        match self {
            AxisGain::Scalar(v) => core::slice::from_ref(v),
            AxisGain::PerAxis(v) => v,
        }
    }

    fn check<const N: usize>(
        &self,
        path: &str,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<(), GainsError> {
        self.to_svector::<N>(path)?;
        for &v in self.values() {
            if !v.is_finite() || !ok(v) {
                return Err(invalid(path, fmt_num(v), allowed.to_string()));
            }
        }
        Ok(())
    }
}

fn fmt_num(v: f64) -> String {
    format!("{v}")
}

/// A refused gains file or profile field (the config-wide [`FieldError`]).
pub type GainsError = FieldError;

/// A field out of range: `path = value: allowed`.
fn invalid(path: &str, value: String, allowed: String) -> GainsError {
    FieldError::new(path, value, allowed)
}

/// No embedded profile has this name.
fn unknown_profile(name: &str) -> GainsError {
    FieldError::new(
        "profile",
        format!("{name:?}"),
        format!(
            "unknown profile, must be one of {}",
            PROFILE_NAMES.join(", ")
        ),
    )
}

/// A section this use needs is absent (e.g. `primary` in the Table I profile).
pub fn missing(section: &str) -> GainsError {
    FieldError::without_value(
        format!("profile.{section}"),
        "section missing (required here)",
    )
}

/// Filter (17) bandwidth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterGains {
    /// C (rad/s), > 0; one C for every filtered force and position (Table II: 50).
    pub bandwidth_rad_s: f64,
}

/// Gains of one teleoperation subsystem, (38)/(39) or (48)/(49).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeleopSubsystemGains {
    /// k_p, position scaling, > 0.
    pub k_p: AxisGain,
    /// k_f, force scaling, > 0.
    pub k_f: AxisGain,
    /// Λ (1/s), > 0.
    pub lambda_per_s: AxisGain,
    /// Υ (s/kg), > 0.
    pub upsilon_s_per_kg: AxisGain,
    /// ε, > −2 − Λ/C (Eqs. (42)/(43)).
    pub epsilon: AxisGain,
}

/// Gains of a local robot's adaptive controller (13)/(19).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalAdaptiveGains {
    /// 𝒦_ilo (N·m·s), > 0, per joint.
    pub k_gain_nm_s: AxisGain,
    /// ϱ_ilo, > 0 (all parameters).
    pub rate: f64,
    /// α_h of (13), ≥ 0 (0: off, as in the experiments).
    #[serde(default)]
    pub sign_gain_alpha_h: f64,
}

/// Gains of the WMM's adaptive controller (15)/(19).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemoteAdaptiveGains {
    /// 𝒦_re (N·m·s), > 0: 4 wheels then 7 arm joints.
    pub k_gain_nm_s: AxisGain,
    /// ϱ_re, > 0.
    pub rate: f64,
}

/// Tertiary task and damped pseudoinverse, (35)–(37).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RedundancyGains {
    /// η, > 0.
    pub eta: f64,
    /// k0, ≥ 0.
    pub k0: f64,
    /// σ_ma,min, > 0.
    pub sigma_min: f64,
}

/// Trajectory-tracking mode gains (Sec. VI-B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryGains {
    /// Γ_e (1/s), > 0.
    pub gamma_e_per_s: AxisGain,
    /// Γ_p (1/s), > 0.
    pub gamma_p_per_s: AxisGain,
}

/// MP admittance interface (Sec. VI-B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdmittanceGains {
    /// M_mp (N·m·s²), > 0, per wheel.
    pub inertia: AxisGain,
    /// D_mp (N·m·s), > 0, per wheel.
    pub damping: AxisGain,
}

/// A complete gains profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Short name (e.g. "stable").
    pub name: String,
    /// What the profile is and how it differs from the paper.
    pub description: String,
    /// Filter (17).
    pub filter: FilterGains,
    /// Primary subsystem (Phantom ↔ EE); absent in trajectory-only profiles.
    pub primary: Option<TeleopSubsystemGains>,
    /// Secondary subsystem (Quanser ↔ MP); absent in trajectory-only profiles.
    pub secondary: Option<TeleopSubsystemGains>,
    /// First local robot's adaptive controller.
    pub local1: Option<LocalAdaptiveGains>,
    /// Second local robot's adaptive controller.
    pub local2: Option<LocalAdaptiveGains>,
    /// WMM adaptive controller.
    pub remote: RemoteAdaptiveGains,
    /// Redundancy resolution.
    pub redundancy: RedundancyGains,
    /// Trajectory-tracking mode.
    pub trajectory: Option<TrajectoryGains>,
    /// MP admittance.
    pub admittance: AdmittanceGains,
}

fn positive(v: f64) -> bool {
    v > 0.0
}

fn check_scalar(
    path: &str,
    v: f64,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), GainsError> {
    if v.is_finite() && ok(v) {
        Ok(())
    } else {
        Err(invalid(path, fmt_num(v), allowed.to_string()))
    }
}

impl TeleopSubsystemGains {
    fn validate<const N: usize>(&self, path: &str, c: f64) -> Result<(), GainsError> {
        let p = |f: &str| format!("{path}.{f}");
        self.k_p.check::<N>(&p("k_p"), positive, "must be > 0")?;
        self.k_f.check::<N>(&p("k_f"), positive, "must be > 0")?;
        self.lambda_per_s
            .check::<N>(&p("lambda_per_s"), positive, "must be > 0")?;
        self.upsilon_s_per_kg
            .check::<N>(&p("upsilon_s_per_kg"), positive, "must be > 0")?;
        self.epsilon
            .check::<N>(&p("epsilon"), |_| true, "must be finite")?;
        let lam = self.lambda_per_s.to_svector::<N>(&p("lambda_per_s"))?;
        let eps = self.epsilon.to_svector::<N>(&p("epsilon"))?;
        for i in 0..N {
            let bound = epsilon_lower_bound(lam[i], c);
            if eps[i] <= bound {
                return Err(invalid(
                    &p("epsilon"),
                    fmt_num(eps[i]),
                    format!("must be > -2 - lambda/C = {bound:.4} (Eqs. (42)/(43)) on axis {i}"),
                ));
            }
        }
        Ok(())
    }

    /// The law gains for an N-axis subsystem with filter bandwidth C.
    pub fn to_teleop_gains<const N: usize>(
        &self,
        path: &str,
        bandwidth_rad_s: f64,
    ) -> Result<TeleopGains<N>, GainsError> {
        let p = |f: &str| format!("{path}.{f}");
        Ok(TeleopGains {
            k_p: self.k_p.to_svector(&p("k_p"))?,
            k_f: self.k_f.to_svector(&p("k_f"))?,
            lambda_per_s: self.lambda_per_s.to_svector(&p("lambda_per_s"))?,
            upsilon_s_per_kg: self.upsilon_s_per_kg.to_svector(&p("upsilon_s_per_kg"))?,
            epsilon: self.epsilon.to_svector(&p("epsilon"))?,
            bandwidth_rad_s: SVector::repeat(bandwidth_rad_s),
        })
    }
}

impl LocalAdaptiveGains {
    fn validate<const N: usize>(&self, path: &str) -> Result<(), GainsError> {
        self.k_gain_nm_s
            .check::<N>(&format!("{path}.k_gain_nm_s"), positive, "must be > 0")?;
        check_scalar(&format!("{path}.rate"), self.rate, positive, "must be > 0")?;
        check_scalar(
            &format!("{path}.sign_gain_alpha_h"),
            self.sign_gain_alpha_h,
            |v| v >= 0.0,
            "must be >= 0",
        )
    }
}

impl Gains {
    /// Loads an embedded profile: "stable" (default), "table2" or "table1".
    /// Loads an embedded profile, one of [`PROFILES`].
    pub fn from_profile_name(name: &str) -> Result<Gains, GainsError> {
        let text = match name {
            "stable" => STABLE_TOML,
            "table1" => TABLE1_TOML,
            "table2" => TABLE2_TOML,
            other => return Err(unknown_profile(other)),
        };
        Self::from_toml_str(text)
    }

    /// The default profile ("stable").
    pub fn default_profile() -> Result<Gains, GainsError> {
        Self::from_profile_name(PROFILE_NAMES[0])
    }

    /// Loads and validates a profile file.
    pub fn from_path(path: &Path) -> Result<Gains, GainsError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            FieldError::without_value(
                "gains",
                format!("cannot read gains file {}: {e}", path.display()),
            )
        })?;
        Self::from_toml_str(&text)
    }

    /// Parses and validates profile TOML.
    pub fn from_toml_str(text: &str) -> Result<Gains, GainsError> {
        let g: Gains = toml::from_str(text)
            .map_err(|e| FieldError::without_value("gains", format!("invalid gains file: {e}")))?;
        g.validate()?;
        Ok(g)
    }

    /// Checks every field; the error names `profile.<section>.<field>`, the value and the range.
    pub fn validate(&self) -> Result<(), GainsError> {
        let c = self.filter.bandwidth_rad_s;
        check_scalar("profile.filter.bandwidth_rad_s", c, positive, "must be > 0")?;
        if let Some(p) = &self.primary {
            p.validate::<N1>("profile.primary", c)?;
        }
        if let Some(s) = &self.secondary {
            s.validate::<N2>("profile.secondary", c)?;
        }
        if let Some(l) = &self.local1 {
            l.validate::<N_1LO>("profile.local1")?;
        }
        if let Some(l) = &self.local2 {
            l.validate::<N_2LO>("profile.local2")?;
        }
        self.remote.k_gain_nm_s.check::<N_RE>(
            "profile.remote.k_gain_nm_s",
            positive,
            "must be > 0",
        )?;
        check_scalar(
            "profile.remote.rate",
            self.remote.rate,
            positive,
            "must be > 0",
        )?;
        let r = &self.redundancy;
        check_scalar("profile.redundancy.eta", r.eta, positive, "must be > 0")?;
        check_scalar("profile.redundancy.k0", r.k0, |v| v >= 0.0, "must be >= 0")?;
        check_scalar(
            "profile.redundancy.sigma_min",
            r.sigma_min,
            positive,
            "must be > 0",
        )?;
        if let Some(t) = &self.trajectory {
            t.gamma_e_per_s.check::<N1>(
                "profile.trajectory.gamma_e_per_s",
                positive,
                "must be > 0",
            )?;
            t.gamma_p_per_s.check::<N2>(
                "profile.trajectory.gamma_p_per_s",
                positive,
                "must be > 0",
            )?;
        }
        self.admittance.inertia.check::<N_WHEELS>(
            "profile.admittance.inertia",
            positive,
            "must be > 0",
        )?;
        self.admittance.damping.check::<N_WHEELS>(
            "profile.admittance.damping",
            positive,
            "must be > 0",
        )?;
        Ok(())
    }

    /// Primary-subsystem law gains (fails if the section is absent).
    pub fn primary_gains(&self) -> Result<TeleopGains<N1>, GainsError> {
        self.primary
            .as_ref()
            .ok_or_else(|| missing("primary"))?
            .to_teleop_gains("profile.primary", self.filter.bandwidth_rad_s)
    }

    /// Secondary-subsystem law gains (fails if the section is absent).
    pub fn secondary_gains(&self) -> Result<TeleopGains<N2>, GainsError> {
        self.secondary
            .as_ref()
            .ok_or_else(|| missing("secondary"))?
            .to_teleop_gains("profile.secondary", self.filter.bandwidth_rad_s)
    }

    /// Gains of (35)–(37).
    pub fn singularity_gains(&self) -> SingularityGains {
        SingularityGains {
            eta: self.redundancy.eta,
            k0: self.redundancy.k0,
            sigma_min: self.redundancy.sigma_min,
        }
    }

    /// The MP admittance for the 4 wheels.
    pub fn admittance_config(&self) -> Result<AdmittanceConfig<N_WHEELS>, GainsError> {
        Ok(AdmittanceConfig {
            inertia: self
                .admittance
                .inertia
                .to_svector("profile.admittance.inertia")?,
            damping: self
                .admittance
                .damping
                .to_svector("profile.admittance.damping")?,
        })
    }

    /// 𝒦_re for the 11 WMM inputs.
    pub fn remote_k_gain(&self) -> Result<SVector<f64, N_RE>, GainsError> {
        self.remote
            .k_gain_nm_s
            .to_svector("profile.remote.k_gain_nm_s")
    }
}

/// The embedded gain profiles of seed 000 (`config/profiles/*.toml`).
pub const PROFILES: &[&str] = &["stable", "table1", "table2"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_profiles_load() {
        for name in PROFILE_NAMES {
            let g = Gains::from_profile_name(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(g.name, name);
        }
        let e = Gains::from_profile_name("nope").unwrap_err();
        assert_eq!((e.path.as_str(), e.value.as_str()), ("profile", "\"nope\""));
        assert!(e.allowed.contains("table2"), "{e}");
    }

    #[test]
    fn table_values_are_literal() {
        let t2 = Gains::from_profile_name("table2").unwrap();
        let p = t2.primary_gains().unwrap();
        assert_eq!(p.epsilon[0], -1.2);
        assert_eq!(p.k_f[2], 6.0);
        let s = t2.secondary_gains().unwrap();
        assert_eq!(s.epsilon[1], -1.3);
        assert_eq!(s.lambda_per_s[0], 3.2);
        let k = t2.remote_k_gain().unwrap();
        assert_eq!((k[3], k[4], k[10]), (5.0, 3.0, 3.0));
        let st = Gains::from_profile_name("stable").unwrap();
        assert_eq!(st.primary_gains().unwrap().epsilon[0], 0.0);
        assert_eq!(st.secondary_gains().unwrap().epsilon[0], 0.0);
        let t1 = Gains::from_profile_name("table1").unwrap();
        assert!(t1.primary.is_none());
        let e = t1.primary_gains().unwrap_err();
        assert_eq!(
            e.to_string(),
            "profile.primary: section missing (required here)"
        );
        assert_eq!(t1.redundancy.eta, 10.0);
    }

    #[test]
    fn errors_name_path_value_and_range() {
        let text = STABLE_TOML.replace("lambda_per_s = 4.8", "lambda_per_s = -1");
        let e = Gains::from_toml_str(&text).unwrap_err().to_string();
        assert_eq!(e, "profile.primary.lambda_per_s = -1: must be > 0");
        let text = STABLE_TOML.replace(
            "k_gain_nm_s = [12.0, 12.0, 8.0]",
            "k_gain_nm_s = [12.0, 8.0]",
        );
        let e = Gains::from_toml_str(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("profile.local1.k_gain_nm_s = [12.0, 8.0]: must be"),
            "{e}"
        );
        let text = STABLE_TOML.replace("[filter]", "[filter]\nbogus = 1");
        let e = Gains::from_toml_str(&text).unwrap_err();
        assert_eq!(e.path, "gains");
        assert!(
            e.allowed.starts_with("invalid gains file: ") && e.allowed.contains("bogus"),
            "{e}"
        );
        let text = STABLE_TOML.replacen("epsilon = 0.0", "epsilon = -2.5", 1);
        let e = Gains::from_toml_str(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("profile.primary.epsilon = -2.5: must be > -2"),
            "{e}"
        );
    }
}
