//! `tandem-shim`: serves one local device of a deployment (simulated device + operator, or a
//! driver plug-in through the C ABI of `include/tandem_driver.h`).

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tandem_ipc::source;
use tandem_model::{Pantograph, Phantom};
use tandem_runtime::config::ConfigError;
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::service::{Hooks, Service};
use tandem_runtime::DeploymentConfig;
use tandem_runtime::{alloc, rt, signals::Signals};
use tandem_shim::plugin::PluginDriver;
use tandem_shim::sim::haptic::{PANTOGRAPH_GUESS, PHANTOM_GUESS};
use tandem_shim::sim::scenario::sim_device;
use tandem_shim::sim::{pantograph_info, phantom_info};
use tandem_shim::{Driver, Shim, ShimConfig};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Parser)]
#[command(
    name = "tandem-shim",
    about = "Serves one local haptic device of a tandem deployment"
)]
struct Args {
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

fn main() -> ExitCode {
    main_with("tandem-shim", || run(Args::parse()))
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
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
    let process = format!("tandem-shim-{}", dev.name);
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
    let ctx = Ctx {
        args: &args,
        dep: &dep,
        process: &process,
    };
    match driver_path {
        Some(path) => {
            let json = serde_json::to_string(&dev.params).map_err(|e| e.to_string())?;
            let d = PluginDriver::load(&path, &json).map_err(|e| {
                ConfigError::new(format!("device[{index}].driver"), path.clone(), e).to_string()
            })?;
            serve(d, cfg, &ctx, "plugin")
        }
        None => match dev.model.as_str() {
            "phantom" => {
                let d = sim_device(
                    Phantom::default(),
                    phantom_info(&dev.name, dep.rate_hz),
                    PHANTOM_GUESS,
                    &dep,
                    dev,
                    index,
                    &dir,
                )?;
                serve(d, cfg, &ctx, "sim-phantom")
            }
            _ => {
                let d = sim_device(
                    Pantograph::default(),
                    pantograph_info(&dev.name, dep.rate_hz),
                    PANTOGRAPH_GUESS,
                    &dep,
                    dev,
                    index,
                    &dir,
                )?;
                serve(d, cfg, &ctx, "sim-pantograph")
            }
        },
    }
}

struct Ctx<'a> {
    args: &'a Args,
    dep: &'a DeploymentConfig,
    process: &'a str,
}

fn serve<D: Driver>(driver: D, cfg: ShimConfig, ctx: &Ctx, kind: &str) -> Result<(), String> {
    let dep = ctx.dep;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let device = cfg.device.clone();
    let (initial, name) = (dep.clone(), device.clone());
    let load = move |p: &Path| reload_timeout(&initial, &name, p);
    let mut service = Service::start(
        ctx.process,
        &ctx.args.config,
        &signals,
        Some(Box::new(load)),
    )?;
    let ports = Ports::open(&dep.name, ctx.process).map_err(|e| e.to_string())?;
    let mut shim = Shim::open(driver, cfg, &ports)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(device = %device, kind, ?rt_report, "shim running");

    // ready once the device is open and its state published (first cycle); safe while held
    let hooks = Hooks {
        ready: |_: &Shim<D>| true,
        safe: |s: &Shim<D>| s.in_safe_state(),
        apply: |s: &mut Shim<D>, timeout_ns: u64| {
            s.input.watchdog.timeout_ns = timeout_ns;
            Ok(format!("command timeout {} ms", timeout_ns as f64 * 1e-6))
        },
    };
    let mut run = service.supervise(&mut shim, hooks);
    let ran = run_on_clock(
        ctx.process,
        dep,
        &ports,
        Phase::Io,
        ctx.args.duration,
        &signals,
        &mut run,
    )
    .map(|mut s| {
        service.finish(run, &mut s);
        s
    });
    // stopping (or a failed stepped run): the device goes to its safe state before the exit
    let _ = shim.driver.safe();
    shim.driver.close();
    let mut s = ran?;
    let c = shim.counters;
    s.extra.insert("watchdog".into(), shim.watchdog_json());
    s.extra.insert(
        "shim".into(),
        serde_json::json!({
            "driver": kind,
            "commands_applied": c.commands_applied, "commands_rejected": c.commands_rejected,
            "torques_clamped": c.torques_clamped, "safe_entries": c.safe_entries,
            "cycles_in_safe": c.cycles_in_safe, "driver_errors": c.driver_errors,
        }),
    );
    s.print();
    Ok(())
}

/// SIGHUP: a running shim takes `watchdog.command_timeout_ms`; its `[[device]]` entry, the
/// deployment's name and rate need a restart.
fn reload_timeout(initial: &DeploymentConfig, device: &str, path: &Path) -> Result<u64, String> {
    let dep = DeploymentConfig::load(path).map_err(|e| e.to_string())?;
    let entry = |d: &DeploymentConfig| d.devices.iter().find(|x| x.name == device).cloned();
    if dep.name != initial.name || dep.rate_hz != initial.rate_hz {
        return Err("name, rate_hz: cannot change at runtime (restart)".into());
    }
    if entry(&dep) != entry(initial) {
        return Err(format!(
            "device {device:?}: its [[device]] entry cannot change at runtime (restart the shim)"
        ));
    }
    Ok((dep.watchdog.command_timeout_ms * 1e6) as u64)
}
