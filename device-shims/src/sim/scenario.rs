//! The operator scripts of a deployment: `[scenario.primary]` (operator 1, the device with
//! `task = "primary"`) and `[scenario.secondary]` (operator 2), inline or from
//! `[scenario] file = "path"` (relative to the deployment file), or `[scenario.<device name>]`
//! for one device of several with the same task, plus the operator impedance
//! from the device's `[device.params.operator]`.

use super::haptic::{HapticInfo, HapticModel, SimHaptic};
use super::operator::{OperatorParams, Script, ScriptConfig};
use nalgebra::SVector;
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
    dep: &tandem_runtime::DeploymentConfig,
    task: &str,
    deployment_dir: &Path,
) -> Result<Option<(ScriptConfig, String)>, ConfigError> {
    let (table, prefix) = dep.resolved_scenario(deployment_dir)?;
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

/// The script of device `dev`: `[scenario.<device name>]` if the scenario has one (several
/// operators with the same task, each their own script: seed 001's three Phantoms), else the
/// script of its task.
pub fn script_for_device(
    dep: &tandem_runtime::DeploymentConfig,
    dev: &tandem_runtime::config::DeviceConfig,
    deployment_dir: &Path,
) -> Result<Option<(ScriptConfig, String)>, ConfigError> {
    let (table, _) = dep.resolved_scenario(deployment_dir)?;
    if table.get(&dev.name).is_some() {
        script_for_task(dep, &dev.name, deployment_dir)
    } else {
        script_for_task(dep, &dev.task, deployment_dir)
    }
}

/// The simulated device (with its scripted operator) of `dev`, the deployment's device number
/// `index`: operator parameters from `dev.params`, the script of its task from the scenario
/// (a still-holding operator if the scenario has none).
pub fn sim_device<M: HapticModel<N>, const N: usize>(
    model: M,
    info: HapticInfo,
    guess: [f64; N],
    dep: &tandem_runtime::DeploymentConfig,
    dev: &tandem_runtime::config::DeviceConfig,
    index: usize,
    dir: &Path,
) -> Result<SimHaptic<M, N>, tandem_runtime::Error> {
    let params = SimDeviceParams::from_table(&dev.params, &format!("device[{index}].params"))?;
    let script = match script_for_device(dep, dev, dir)? {
        Some((c, path)) => Script::<N>::from_config(&c, &path)?,
        None => {
            let guess_q = SVector::<f64, N>::from_column_slice(&guess);
            let home = model.fk(&guess_q).map_err(tandem_runtime::Error::new)?;
            Script::hold(home, home)
        }
    };
    SimHaptic::new(
        model,
        &params.operator,
        script,
        info,
        SVector::<f64, N>::from_column_slice(&guess),
    )
    .map_err(|e| format!("device[{index}]: {e}").into())
}
