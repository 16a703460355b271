//! `tandem-shim`'s hooks of the process skeleton ([`tandem_runtime::process`]): one local
//! device of a deployment (simulated device + operator, or a driver plug-in through the C ABI
//! of `include/tandem_driver.h`), served in the I/O phase.

use crate::plugin::PluginDriver;
use crate::sim::haptic::{PANTOGRAPH_GUESS, PHANTOM_GUESS};
use crate::sim::scenario::sim_device;
use crate::sim::{pantograph_info, phantom_info};
use crate::{Driver, Shim, ShimConfig};
use clap::Parser;
use std::path::{Path, PathBuf};
use tandem_ipc::source;
use tandem_model::{Pantograph, Phantom};
use tandem_runtime::config::ConfigError;
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{Process, Setup};
use tandem_runtime::rt::RtReport;
use tandem_runtime::service::{Hooks, Loader};
use tandem_runtime::{DeploymentConfig, Error, ProcessSummary};

#[derive(Parser)]
#[command(
    name = "tandem-shim",
    about = "Serves one local haptic device of a tandem deployment"
)]
pub struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// Name of the `[[device]]` entry to serve.
    #[arg(long)]
    device: String,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
    /// Driver plug-in (.so) to use instead of the entry's `driver`.
    #[arg(long)]
    driver: Option<PathBuf>,
}

/// The driver the binary serves, chosen by the deployment file at load.
pub type AnyDriver = Box<dyn Driver>;

/// A loaded `tandem-shim`: its device's driver, loaded (plug-in) or built (simulation).
pub struct ShimMain {
    setup: Setup,
    cfg: ShimConfig,
    /// Taken by the shim when it opens.
    driver: Option<AnyDriver>,
    /// `plugin`, `sim-phantom` or `sim-pantograph`.
    kind: &'static str,
}

impl Process for ShimMain {
    type Args = Args;
    type Task = Shim<AnyDriver>;
    type Reload = u64;
    const BINARY: &'static str = "tandem-shim";

    fn load(args: Args) -> Result<Self, Error> {
        let dep = DeploymentConfig::load(&args.config)?;
        let dir = args
            .config
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let (index, dev) = dep
            .devices
            .iter()
            .enumerate()
            .find(|(_, d)| d.name == args.device)
            .ok_or_else(|| {
                let names: Vec<&str> = dep.devices.iter().map(|d| d.name.as_str()).collect();
                format!(
                    "--device {:?}: not in the deployment; configured devices: {names:?}",
                    args.device
                )
            })?;
        let driver_path = match &args.driver {
            Some(p) => Some(p.display().to_string()),
            None if dev.driver != "sim" => {
                let p = Path::new(&dev.driver);
                Some(if p.is_absolute() {
                    p.display().to_string()
                } else {
                    dir.join(p).display().to_string()
                })
            }
            None => None,
        };
        let cfg = ShimConfig {
            device: dev.name.clone(),
            source_id: source::SHIM_BASE + index as u32,
            command_timeout_ns: (dep.watchdog.command_timeout_ms * 1e6) as u64,
        };
        let (driver, kind): (AnyDriver, _) = match driver_path {
            Some(path) => {
                let json = serde_json::to_string(&dev.params)?;
                let d = PluginDriver::load(&path, &json)
                    .map_err(|e| ConfigError::new(format!("device[{index}].driver"), path, e))?;
                (Box::new(d), "plugin")
            }
            None => match dev.model.as_str() {
                "phantom" => {
                    let info = phantom_info(&dev.name, dep.rate_hz);
                    let d = sim_device(
                        Phantom::as_built(),
                        info,
                        PHANTOM_GUESS,
                        &dep,
                        dev,
                        index,
                        &dir,
                    )?;
                    (Box::new(d), "sim-phantom")
                }
                _ => {
                    let info = pantograph_info(&dev.name, dep.rate_hz);
                    let d = sim_device(
                        Pantograph::default(),
                        info,
                        PANTOGRAPH_GUESS,
                        &dep,
                        dev,
                        index,
                        &dir,
                    )?;
                    (Box::new(d), "sim-pantograph")
                }
            },
        };
        Ok(Self {
            setup: Setup {
                name: format!("tandem-shim-{}", dev.name),
                dep: dep.clone(),
                config: args.config,
                duration_s: args.duration,
                phase: Phase::Io,
            },
            cfg,
            driver: Some(driver),
            kind,
        })
    }

    fn setup(&self) -> &Setup {
        &self.setup
    }

    /// Ready once the device is open and its state published (first cycle); safe while held.
    fn hooks(&self) -> Option<Hooks<Shim<AnyDriver>, u64>> {
        Some(Hooks {
            ready: |_: &Shim<AnyDriver>| true,
            safe: |s: &Shim<AnyDriver>| s.in_safe_state(),
            apply: |s: &mut Shim<AnyDriver>, timeout_ns: u64| {
                s.input.watchdog.timeout_ns = timeout_ns;
                Ok(format!("command timeout {} ms", timeout_ns as f64 * 1e-6))
            },
        })
    }

    fn loader(&mut self) -> Option<Loader<u64>> {
        let (initial, name) = (self.setup.dep.clone(), self.cfg.device.clone());
        Some(Box::new(move |p: &Path| {
            reload_timeout(&initial, &name, p).map_err(String::from)
        }))
    }

    fn open(&mut self, ports: &Ports) -> Result<Shim<AnyDriver>, Error> {
        let driver = self.driver.take().ok_or("the driver is opened once")?;
        Ok(Shim::open(driver, self.cfg.clone(), ports)?)
    }

    fn running(&self, _: &Shim<AnyDriver>, rt_report: &RtReport) {
        let kind = self.kind;
        tracing::info!(device = %self.cfg.device, kind, ?rt_report, "shim running");
    }

    /// Stopping (or a failed stepped run): the device goes to its safe state before the exit.
    fn finish(
        self,
        mut shim: Shim<AnyDriver>,
        ran: Result<ProcessSummary, Error>,
    ) -> Result<(), Error> {
        let _ = shim.driver.safe();
        shim.driver.close();
        ran?.with_kind(crate::summary::ShimSummary::of(&shim, self.kind))
            .print();
        Ok(())
    }
}

/// SIGHUP: a running shim takes `watchdog.command_timeout_ms`; its `[[device]]` entry, the
/// deployment's name and rate need a restart.
fn reload_timeout(initial: &DeploymentConfig, device: &str, path: &Path) -> Result<u64, Error> {
    let dep = DeploymentConfig::load(path)?;
    let entry = |d: &DeploymentConfig| d.devices.iter().find(|x| x.name == device).cloned();
    if dep.name != initial.name || dep.rate_hz != initial.rate_hz {
        return Err("name, rate_hz: cannot change at runtime (restart)".into());
    }
    if entry(&dep) != entry(initial) {
        return Err(format!(
            "device {device:?}: its [[device]] entry cannot change at runtime (restart the shim)"
        )
        .into());
    }
    Ok((dep.watchdog.command_timeout_ms * 1e6) as u64)
}
