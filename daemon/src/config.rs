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
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            law: "joint-pd".into(),
            profile: "stable".into(),
            analysis: AnalysisInputs::default(),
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
        Ok((cfg, gains))
    }
}
