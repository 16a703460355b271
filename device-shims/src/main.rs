//! `tandem-shim`: serves one local device of a deployment (simulated device + operator, or a
//! driver plug-in through the C ABI of `include/tandem_driver.h`).

use clap::Parser;
use nalgebra::SVector;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tandem_ipc::source;
use tandem_model::{Pantograph, Phantom};
use tandem_runtime::config::{ConfigError, DeviceConfig};
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_wall_clock};
use tandem_runtime::DeploymentConfig;
use tandem_runtime::{alloc, rt, signals::Signals};
use tandem_shim::plugin::PluginDriver;
use tandem_shim::sim::haptic::{PANTOGRAPH_GUESS, PHANTOM_GUESS};
use tandem_shim::sim::scenario::{script_for_task, SimDeviceParams};
use tandem_shim::sim::{pantograph_info, phantom_info, HapticModel, Script, SimHaptic};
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

fn sim_device<M: HapticModel<N>, const N: usize>(
    model: M,
    info: tandem_shim::sim::haptic::HapticInfo,
    guess: [f64; N],
    dep: &DeploymentConfig,
    dev: &DeviceConfig,
    index: usize,
    dir: &Path,
) -> Result<SimHaptic<M, N>, String> {
    let params = SimDeviceParams::from_table(&dev.params, &format!("device[{index}].params"))
        .map_err(|e| e.to_string())?;
    let script = match script_for_task(&dep.scenario, &dev.task, dir).map_err(|e| e.to_string())? {
        Some((c, path)) => Script::<N>::from_config(&c, &path).map_err(|e| e.to_string())?,
        None => {
            let guess_q = SVector::<f64, N>::from_column_slice(&guess);
            let home = model.fk(&guess_q).map_err(|e| e.to_string())?;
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
    .map_err(|e| format!("device[{index}]: {e}"))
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
    let ports = Ports::open(&dep.name, ctx.process).map_err(|e| e.to_string())?;
    let device = cfg.device.clone();
    let mut shim = Shim::open(driver, cfg, &ports)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(device = %device, kind, ?rt_report, "shim running");

    let mut s = run_on_wall_clock(ctx.process, dep, ctx.args.duration, &signals, &mut shim);
    // stopping: the device goes to its safe state before the process exits
    let _ = shim.driver.safe();
    shim.driver.close();
    let c = shim.counters;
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
