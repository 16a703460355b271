//! The `[controller]` section of a deployment: which scheme runs, with which gain profile, and
//! the operator/environment impedances the stability analysis assumes.

use crate::analysis::AnalysisInputs;
use crate::gains::Gains;
use serde::Deserialize;
use tandem_runtime::config::{section, ConfigError};
use tandem_runtime::DeploymentConfig;

/// Control schemes `tandemd` can run.
pub const LAWS: [&str; 2] = ["seed000", "joint-pd"];

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Scheme: `seed000` (the paper's laws) or `joint-pd` (the stand-in coupling).
    pub law: String,
    /// Gain profile: an embedded name (`stable`, `table2`, `table1`) or a path to a TOML file.
    pub profile: String,
    /// Impedances assumed by `tandem check`'s delay-stability analysis.
    pub analysis: AnalysisInputs,
    /// Robot-site mode of `seed000`: `teleop` (dual-user teleoperation) or `tracking` (the
    /// Sec. VI-B trajectory experiments, no operators; needs a profile with `[trajectory]`).
    pub mode: String,
    /// Tracking scenario 1, 2 or 3 (Sec. VI-B); used in `mode = "tracking"`.
    pub scenario: u8,
    /// Execute the tertiary (manipulability) task (35).
    pub tertiary: bool,
}

/// Robot-site modes of `seed000`.
pub const MODES: [&str; 2] = ["teleop", "tracking"];

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            law: "joint-pd".into(),
            profile: "stable".into(),
            analysis: AnalysisInputs::default(),
            mode: "teleop".into(),
            scenario: 1,
            tertiary: true,
        }
    }
}

impl ControllerConfig {
    /// Reads and validates `[controller]` of a deployment (profile paths relative to `base`).
    pub fn from_deployment(
        dep: &DeploymentConfig,
        base: Option<&std::path::Path>,
    ) -> Result<(Self, Gains), ConfigError> {
        let cfg: Self = section(&dep.controller, "controller")?;
        if !LAWS.contains(&cfg.law.as_str()) {
            return Err(ConfigError::new(
                "controller.law",
                format!("{:?}", cfg.law),
                format!("one of {LAWS:?}"),
            ));
        }
        if !MODES.contains(&cfg.mode.as_str()) {
            return Err(ConfigError::new(
                "controller.mode",
                format!("{:?}", cfg.mode),
                format!("one of {MODES:?}"),
            ));
        }
        if !(1..=3).contains(&cfg.scenario) {
            return Err(ConfigError::new(
                "controller.scenario",
                cfg.scenario.to_string(),
                "1, 2 or 3",
            ));
        }
        let gains = if cfg.profile.ends_with(".toml") {
            let p = std::path::Path::new(&cfg.profile);
            let p = match base {
                Some(b) if p.is_relative() => b.join(p),
                _ => p.to_path_buf(),
            };
            Gains::from_path(&p)
        } else {
            Gains::from_profile_name(&cfg.profile)
        }
        .map_err(|e| {
            ConfigError::new(
                "controller.profile",
                format!("{:?}", cfg.profile),
                e.to_string(),
            )
        })?;
        cfg.analysis
            .validate()
            .map_err(|e| ConfigError::new("controller.analysis", "", e.to_string()))?;
        if cfg.law == "seed000" {
            let missing = if cfg.mode == "tracking" {
                gains.trajectory.is_none().then_some("trajectory")
            } else if gains.primary.is_none() {
                Some("primary")
            } else if gains.secondary.is_none() {
                Some("secondary")
            } else if gains.local1.is_none() {
                Some("local1")
            } else if gains.local2.is_none() {
                Some("local2")
            } else {
                None
            };
            if let Some(sec) = missing {
                return Err(ConfigError::new(
                    "controller.profile",
                    format!("{:?}", cfg.profile),
                    format!(
                        "a profile with a [{sec}] section (required by law = \"seed000\", mode = {:?})",
                        cfg.mode
                    ),
                ));
            }
        }
        Ok((cfg, gains))
    }

    /// The seed-000 robot-site options of this section.
    pub fn robot_options(&self) -> crate::controller::seed000::RobotOptions {
        use crate::controller::seed000::{Mode, RobotOptions};
        use crate::laws::trajectory::Scenario;
        let mode = if self.mode == "tracking" {
            Mode::Tracking(Scenario::by_number(self.scenario).unwrap_or(Scenario::S1))
        } else {
            Mode::Teleop
        };
        RobotOptions {
            mode,
            tertiary: self.tertiary,
        }
    }
}
