//! The operator scripts of a deployment: `[scenario.primary]` (operator 1, the device with
//! `task = "primary"`) and `[scenario.secondary]` (operator 2), inline or from
//! `[scenario] file = "path"` (relative to the deployment file), plus the operator impedance
//! from the device's `[device.params.operator]`.

use super::operator::{OperatorParams, ScriptConfig};
use serde::Deserialize;
use std::path::Path;
use tandem_runtime::config::ConfigError;

/// `[device.params]` of a simulated device.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SimDeviceParams {
    pub operator: OperatorParams,
}

impl SimDeviceParams {
    pub fn from_table(t: &toml::Table, path: &str) -> Result<Self, ConfigError> {
        let p: Self = tandem_runtime::config::section(t, path)?;
        p.operator.validate(&format!("{path}.operator"))?;
        Ok(p)
    }
}

/// Reads the script for `task` (`primary`/`secondary`) from the scenario table. `None` if the
/// scenario has no script for it (the operator then holds the device still).
pub fn script_for_task(
    scenario: &toml::Table,
    task: &str,
    deployment_dir: &Path,
) -> Result<Option<(ScriptConfig, String)>, ConfigError> {
    let (table, prefix) = match scenario.get("file") {
        Some(toml::Value::String(f)) => {
            let path = deployment_dir.join(f);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                ConfigError::new(
                    "scenario.file",
                    path.display().to_string(),
                    format!("cannot read: {e}"),
                )
            })?;
            let t: toml::Table = toml::from_str(&text).map_err(|e| {
                ConfigError::new(
                    format!("scenario.file {}", path.display()),
                    "",
                    e.message().to_string(),
                )
            })?;
            let inner = match t.get("scenario") {
                Some(toml::Value::Table(s)) => s.clone(),
                _ => {
                    return Err(ConfigError::new(
                        "scenario.file",
                        path.display().to_string(),
                        "a TOML file with a [scenario] table",
                    ))
                }
            };
            (inner, format!("{}: scenario", path.display()))
        }
        Some(v) => {
            return Err(ConfigError::new(
                "scenario.file",
                v.to_string(),
                "a path string",
            ))
        }
        None => (scenario.clone(), "scenario".to_string()),
    };
    match table.get(task) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => {
            let path = format!("{prefix}.{task}");
            let c: ScriptConfig =
                toml::Value::Table(t.clone())
                    .try_into()
                    .map_err(|e: toml::de::Error| {
                        ConfigError::new(path.clone(), "", e.message().to_string())
                    })?;
            Ok(Some((c, path)))
        }
        Some(v) => Err(ConfigError::new(
            format!("{prefix}.{task}"),
            v.to_string(),
            "a table (a script)",
        )),
    }
}
