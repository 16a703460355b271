//! The deployment file: one TOML describing a whole deployment (sites, devices, plant, relay,
//! controller). Every process loads the same file and takes its part. Sections owned by one
//! process kind (`controller`, `plant`, `relay`, `scenario`, a device's `params`) stay as TOML
//! tables here and are validated by their owner; `tandem check` runs every validator.
//!
//! Errors name the field path, the value and what is allowed.

use serde::Deserialize;
use std::path::Path;

/// A refused field of the deployment file, or of a section its owner validates (the name the
/// config code uses for [`crate::error::FieldError`]; the same type).
pub type ConfigError = crate::error::FieldError;

/// Real-time set-up policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RtMode {
    /// No RT scheduling, no memory locking.
    #[default]
    Off,
    /// Try SCHED_FIFO / affinity / mlock; warn once and run if not permitted.
    BestEffort,
    /// Fail with a clear message if any RT set-up step is not permitted.
    Enforce,
}

/// `[rt]`: real-time set-up of every loop thread.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RtConfig {
    pub mode: RtMode,
    /// SCHED_FIFO priority 1–99.
    pub priority: u8,
    /// CPUs the loop thread may run on (empty: no affinity).
    pub cpus: Vec<usize>,
    /// Lock memory (mlockall) after set-up.
    pub lock_memory: bool,
}

impl Default for RtConfig {
    fn default() -> Self {
        Self {
            mode: RtMode::Off,
            priority: 80,
            cpus: Vec::new(),
            lock_memory: true,
        }
    }
}

/// `[watchdog]`: staleness timeouts of every input.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WatchdogConfig {
    /// A local device's state older than this puts that device's law in safe state, ms.
    pub device_timeout_ms: f64,
    /// The plant's state older than this puts the robot site in safe state, ms.
    pub plant_timeout_ms: f64,
    /// A teleop packet older than (configured delay + this margin) counts as link lost, ms.
    pub teleop_margin_ms: f64,
    /// Shims and plant: no fresh command for this long → the device's own safe state, ms.
    pub command_timeout_ms: f64,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        Self {
            device_timeout_ms: 3.0,
            plant_timeout_ms: 3.0,
            teleop_margin_ms: 50.0,
            command_timeout_ms: 5.0,
        }
    }
}

/// One `[[device]]`: a local haptic device served by a shim at the operator site.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeviceConfig {
    /// Service name component, `[a-z0-9_-]`.
    pub name: String,
    /// Robot model: `phantom` or `quanser`.
    pub model: String,
    /// `sim` (simulated device + operator) or a path to a driver `.so`.
    #[serde(default = "default_driver")]
    pub driver: String,
    /// Which input of its site's role this device is (the scheme names them, e.g. seed 000's
    /// `primary` (EE) or `secondary` (MP)).
    pub task: String,
    /// The site whose `tandemd` serves this device (default: the only site with devices in a
    /// two-site file, `local`).
    #[serde(default)]
    pub site: String,
    /// Device/operator parameters for the owner (shim) to validate.
    #[serde(default)]
    pub params: toml::Table,
}

fn default_driver() -> String {
    "sim".into()
}

/// The whole deployment: shared settings, and the topology (sites, devices, plants, links) as
/// data. Parsed from [`RawDeployment`] by [`DeploymentConfig::from_toml`], which also migrates
/// the two-site layout of earlier files (see [`crate::topology`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DeploymentConfig {
    /// Deployment name: namespaces every service and shared-memory resource.
    pub name: String,
    pub description: String,
    /// Loop rate of every process, Hz.
    pub rate_hz: f64,
    /// How long `tandem up` runs this deployment when no `--duration` is given, s (absent: until
    /// Ctrl-C / SIGTERM).
    pub duration_s: Option<f64>,
    /// Time base of every process: `wall` (real time) or `stepped` (the whole deployment in
    /// lockstep by simulated time, as fast as the CPU allows; driven by `tandem up`, see
    /// [`crate::lockstep`]). Read it through [`DeploymentConfig::clock_mode`].
    pub clock: String,
    pub rt: RtConfig,
    pub watchdog: WatchdogConfig,
    pub devices: Vec<DeviceConfig>,
    /// Owned by `tandemd`.
    pub controller: toml::Table,
    /// Sites, each one `tandemd --site NAME`.
    pub sites: Vec<crate::topology::SiteConfig>,
    /// Plants, each one `tandem-plant --plant NAME`.
    pub plants: Vec<crate::topology::PlantConfig>,
    /// Inter-site links, each one relay hop.
    pub links: Vec<crate::topology::LinkConfig>,
    /// Owned by `tandem-relay`: settings of every hop (`seed`); the hops are [`Self::links`].
    pub relay: toml::Table,
    /// The machines the sites run on (`[[host]]`; empty: every site on one host).
    pub hosts: Vec<crate::topology::HostConfig>,
    /// Owned by `tandem-link`: the inter-host link's settings (`[network]`: key file, QoS).
    pub network: toml::Table,
    /// The task the operators/trajectories follow (owned by shims and tandemd).
    pub scenario: toml::Table,
}

/// The deployment file as written (before migration and validation).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDeployment {
    /// Deployment name: namespaces every service and shared-memory resource.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Loop rate of every process, Hz.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// How long `tandem up` runs this deployment when no `--duration` is given, s (absent: until
    /// Ctrl-C / SIGTERM).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Time base of every process: `wall` (real time) or `stepped` (the whole deployment in
    /// lockstep by simulated time, as fast as the CPU allows; driven by `tandem up`, see
    /// [`crate::lockstep`]). Read it through [`DeploymentConfig::clock_mode`].
    #[serde(default = "default_clock")]
    pub clock: String,
    #[serde(default)]
    pub rt: RtConfig,
    #[serde(default)]
    pub watchdog: WatchdogConfig,
    #[serde(default, rename = "device")]
    pub devices: Vec<DeviceConfig>,
    /// Owned by `tandemd`.
    #[serde(default)]
    pub controller: toml::Table,
    /// `[plant]` (one WMM plant at site `remote`, the earlier layout) or `[[plant]]` entries.
    #[serde(default)]
    pub plant: Option<toml::Value>,
    #[serde(default, rename = "site")]
    pub sites: Vec<crate::topology::SiteConfig>,
    #[serde(default, rename = "link")]
    pub links: Vec<toml::Table>,
    /// Owned by `tandem-relay`.
    #[serde(default)]
    pub relay: toml::Table,
    #[serde(default, rename = "host")]
    pub hosts: Vec<crate::topology::HostConfig>,
    /// Owned by `tandem-link`.
    #[serde(default)]
    pub network: toml::Table,
    /// The task the operators/trajectories follow (owned by shims and tandemd).
    #[serde(default)]
    pub scenario: toml::Table,
}

fn default_rate() -> f64 {
    1000.0
}

fn default_clock() -> String {
    "wall".into()
}

/// Allowed values of `clock`.
pub const CLOCK_MODES: [&str; 2] = ["wall", "stepped"];

/// The deployment's time base (`clock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockMode {
    /// Real time: every process paces itself on `CLOCK_MONOTONIC`.
    Wall,
    /// Simulated time: every process steps when the lockstep coordinator says so.
    Stepped,
}

/// Allowed device models.
pub const DEVICE_MODELS: [&str; 2] = ["phantom", "quanser"];

impl DeploymentConfig {
    /// Parses and validates TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let raw: RawDeployment = toml::from_str(text).map_err(|e| parse_error(&e))?;
        let cfg = crate::topology::migrate(raw)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads, parses and validates a file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new(
                "file",
                path.display().to_string(),
                format!("cannot read: {e}"),
            )
        })?;
        Self::from_toml(&text)
    }

    /// Checks the shared sections.
    pub fn validate(&self) -> Result<(), ConfigError> {
        tandem_ipc::DeploymentName::new(&self.name).map_err(|_| {
            ConfigError::new(
                "name",
                format!("{:?}", self.name),
                "1–48 characters of [a-z0-9_-]",
            )
        })?;
        if !(self.rate_hz.is_finite() && (10.0..=10_000.0).contains(&self.rate_hz)) {
            return Err(ConfigError::new(
                "rate_hz",
                self.rate_hz.to_string(),
                "a rate in [10, 10000] Hz",
            ));
        }
        if let Some(d) = self.duration_s {
            if !(d.is_finite() && d > 0.0) {
                return Err(ConfigError::new(
                    "duration_s",
                    d.to_string(),
                    "a positive number of seconds",
                ));
            }
        }
        self.clock_mode()?;
        if !(1..=99).contains(&self.rt.priority) {
            return Err(ConfigError::new(
                "rt.priority",
                self.rt.priority.to_string(),
                "1–99 (SCHED_FIFO)",
            ));
        }
        let w = &self.watchdog;
        for (field, v) in [
            ("watchdog.device_timeout_ms", w.device_timeout_ms),
            ("watchdog.plant_timeout_ms", w.plant_timeout_ms),
            ("watchdog.teleop_margin_ms", w.teleop_margin_ms),
            ("watchdog.command_timeout_ms", w.command_timeout_ms),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 60_000.0) {
                return Err(ConfigError::new(
                    field,
                    v.to_string(),
                    "a time in (0, 60000] ms",
                ));
            }
        }
        let mut tasks = Vec::new();
        for (i, d) in self.devices.iter().enumerate() {
            let p = |f: &str| format!("device[{i}].{f}");
            if !tandem_ipc::names::is_component_name(&d.name) {
                return Err(ConfigError::new(
                    p("name"),
                    format!("{:?}", d.name),
                    "1–31 characters of [a-z0-9_-]",
                ));
            }
            if self.devices[..i].iter().any(|o| o.name == d.name) {
                return Err(ConfigError::new(
                    p("name"),
                    format!("{:?}", d.name),
                    "a name not used by another device",
                ));
            }
            if !DEVICE_MODELS.contains(&d.model.as_str()) {
                return Err(ConfigError::new(
                    p("model"),
                    format!("{:?}", d.model),
                    format!("one of {DEVICE_MODELS:?}"),
                ));
            }
            if !tandem_ipc::names::is_component_name(&d.task) {
                return Err(ConfigError::new(
                    p("task"),
                    format!("{:?}", d.task),
                    "an input name of the site's role, 1–31 characters of [a-z0-9_-]",
                ));
            }
            if tasks.contains(&(&d.site, &d.task)) {
                return Err(ConfigError::new(
                    p("task"),
                    format!("{:?}", d.task),
                    "each task is commanded by one device",
                ));
            }
            tasks.push((&d.site, &d.task));
            if d.driver != "sim" && !d.driver.ends_with(".so") {
                return Err(ConfigError::new(
                    p("driver"),
                    format!("{:?}", d.driver),
                    "\"sim\" or a path to a driver .so",
                ));
            }
        }
        crate::topology::validate(self)
    }

    /// The device commanding `task` (at any site), if any.
    pub fn device_for_task(&self, task: &str) -> Option<&DeviceConfig> {
        self.devices.iter().find(|d| d.task == task)
    }

    /// Period of every loop, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }

    /// The `[scenario]` table with `file = "…"` followed (relative to `deployment_dir`), and the
    /// field-path prefix to name in errors (`scenario` or `PATH: scenario`). Shims read their
    /// scripts from it, `tandemd` the device → teleop frame maps.
    pub fn resolved_scenario(
        &self,
        deployment_dir: &Path,
    ) -> Result<(toml::Table, String), ConfigError> {
        match self.scenario.get("file") {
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
                match t.get("scenario") {
                    Some(toml::Value::Table(s)) => {
                        Ok((s.clone(), format!("{}: scenario", path.display())))
                    }
                    _ => Err(ConfigError::new(
                        "scenario.file",
                        path.display().to_string(),
                        "a TOML file with a [scenario] table",
                    )),
                }
            }
            Some(v) => Err(ConfigError::new(
                "scenario.file",
                v.to_string(),
                "a path string",
            )),
            None => Ok((self.scenario.clone(), "scenario".to_string())),
        }
    }

    /// The time base, from `clock`.
    pub fn clock_mode(&self) -> Result<ClockMode, ConfigError> {
        match self.clock.as_str() {
            "wall" => Ok(ClockMode::Wall),
            "stepped" => Ok(ClockMode::Stepped),
            other => Err(ConfigError::new(
                "clock",
                format!("{other:?}"),
                format!("one of {CLOCK_MODES:?}"),
            )),
        }
    }
}

/// Turns a serde/toml error into a field-naming [`ConfigError`].
pub fn parse_error(e: &toml::de::Error) -> ConfigError {
    let msg = e.message().to_string();
    let field = match e.span() {
        Some(s) => format!("TOML at bytes {}..{}", s.start, s.end),
        None => "TOML".to_string(),
    };
    ConfigError::new(field, "", msg)
}

/// Reads an optional typed section of a raw table, naming the path on error.
pub fn section<T: serde::de::DeserializeOwned + Default>(
    table: &toml::Table,
    path: &str,
) -> Result<T, ConfigError> {
    if table.is_empty() {
        return Ok(T::default());
    }
    toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::new(path, "", e.message().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
name = "t"
[[device]]
name = "phantom"
model = "phantom"
task = "primary"
[[device]]
name = "quanser"
model = "quanser"
task = "secondary"
"#;

    #[test]
    fn valid_file_loads() {
        let c = DeploymentConfig::from_toml(OK).unwrap();
        assert_eq!(c.devices.len(), 2);
        assert_eq!(c.period_ns(), 1_000_000);
        assert_eq!(c.device_for_task("secondary").unwrap().name, "quanser");
    }

    #[test]
    fn errors_name_field_value_and_allowed() {
        let e =
            DeploymentConfig::from_toml(&OK.replace("model = \"quanser\"", "model = \"falcon\""))
                .unwrap_err();
        assert_eq!(e.path, "device[1].model");
        assert!(
            e.value.contains("falcon") && e.allowed.contains("phantom"),
            "{e}"
        );
        let e = DeploymentConfig::from_toml(&format!("rate_hz = -3.0\n{OK}")).unwrap_err();
        assert_eq!(e.path, "rate_hz");
        let e = DeploymentConfig::from_toml(&format!("clock = \"sim\"\n{OK}")).unwrap_err();
        assert_eq!(e.path, "clock");
        assert!(
            e.value.contains("sim") && e.allowed.contains("wall") && e.allowed.contains("stepped"),
            "{e}"
        );
        let c = DeploymentConfig::from_toml(&format!("clock = \"stepped\"\n{OK}")).unwrap();
        assert_eq!(c.clock_mode(), Ok(ClockMode::Stepped));
        assert_eq!(
            DeploymentConfig::from_toml(OK).unwrap().clock_mode(),
            Ok(ClockMode::Wall)
        );
        let e = DeploymentConfig::from_toml(&format!("bogus = 1\n{OK}")).unwrap_err();
        assert!(e.allowed.contains("bogus"), "{e}");
        let e = DeploymentConfig::from_toml(&OK.replace("name = \"t\"", "name = \"Bad Name\""))
            .unwrap_err();
        assert_eq!(e.path, "name");
        let e =
            DeploymentConfig::from_toml(&OK.replace("task = \"secondary\"", "task = \"primary\""))
                .unwrap_err();
        assert_eq!(e.path, "device[1].task");
    }

    proptest::proptest! {
        /// The loader never panics, whatever the bytes.
        #[test]
        fn loader_never_panics(s in ".{0,300}") {
            let _ = DeploymentConfig::from_toml(&s);
        }
        #[test]
        fn loader_never_panics_on_mutations(pos in 0usize..200, ch in proptest::char::any()) {
            let mut t: Vec<char> = OK.chars().collect();
            let p = pos % t.len();
            t[p] = ch;
            let s: String = t.into_iter().collect();
            let _ = DeploymentConfig::from_toml(&s);
        }
    }
}
