//! SIGHUP reload of a running `tandem-plant`: the command limits (`plant.wheel_speed_max_rad_s`,
//! `plant.wheel_torque_max_nm`), the safe-state damping (`plant.safe_damping`) and the command
//! watchdog (`watchdog.command_timeout_ms`). Everything else in `[plant]` (geometry, masses,
//! environment) needs a restart. [`Reloader::load`] validates on the service thread, [`apply`]
//! runs at a cycle boundary.

use crate::config::PlantConfig;
use crate::process::PlantProcess;
use std::path::Path;
use tandem_runtime::DeploymentConfig;

/// The validated values the plant takes on reload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantReload {
    pub wheel_speed_max_rad_s: f64,
    pub wheel_torque_max_nm: f64,
    pub safe_damping: f64,
    pub command_timeout_ns: u64,
}

/// Re-reads the deployment file and checks it against what the plant started with.
#[derive(Debug, Clone)]
pub struct Reloader {
    dep: DeploymentConfig,
    /// The `[[plant]]` this process runs.
    name: String,
    plant: PlantConfig,
}

impl Reloader {
    pub fn new(dep: DeploymentConfig, name: &str, plant: PlantConfig) -> Self {
        Self {
            dep,
            name: name.to_owned(),
            plant,
        }
    }

    /// Loads and validates `path`; refuses changes the running plant cannot take.
    pub fn load(&self, path: &Path) -> Result<PlantReload, String> {
        let dep = DeploymentConfig::load(path)?;
        let (_, entry) = dep.plant_for_process(Some(&self.name))?;
        let cfg = PlantConfig::for_plant(entry)?;
        if dep.name != self.dep.name || dep.rate_hz != self.dep.rate_hz {
            return Err("name, rate_hz: cannot change at runtime (restart)".into());
        }
        let mut rest = cfg.clone();
        rest.wheel_speed_max_rad_s = self.plant.wheel_speed_max_rad_s;
        rest.wheel_torque_max_nm = self.plant.wheel_torque_max_nm;
        rest.safe_damping = self.plant.safe_damping;
        if rest != self.plant {
            return Err("plant: only wheel_speed_max_rad_s, wheel_torque_max_nm and safe_damping change at runtime; the other fields need a restart".into());
        }
        Ok(PlantReload {
            wheel_speed_max_rad_s: cfg.wheel_speed_max_rad_s,
            wheel_torque_max_nm: cfg.wheel_torque_max_nm,
            safe_damping: cfg.safe_damping,
            command_timeout_ns: (dep.watchdog.command_timeout_ms * 1e6) as u64,
        })
    }
}

/// Applies a reload between two cycles.
pub fn apply(p: &mut PlantProcess, r: PlantReload) -> Result<String, String> {
    p.gate.wheel_speed_max = r.wheel_speed_max_rad_s;
    p.gate.wheel_torque_max = r.wheel_torque_max_nm;
    p.gate.watchdog.timeout_ns = r.command_timeout_ns;
    let c = &mut p.plant.cfg;
    c.wheel_speed_max_rad_s = r.wheel_speed_max_rad_s;
    c.wheel_torque_max_nm = r.wheel_torque_max_nm;
    c.safe_damping = r.safe_damping;
    Ok(format!(
        "wheel speed max {} rad/s, wheel torque max {} N·m, safe damping {}, command timeout {} ms",
        r.wheel_speed_max_rad_s,
        r.wheel_torque_max_nm,
        r.safe_damping,
        r.command_timeout_ns as f64 * 1e-6
    ))
}
