//! `tandem-shim`: serves one local device of a deployment (simulated, or a driver plug-in).

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use tandem_ipc::source;
use tandem_runtime::ports::Ports;
use tandem_runtime::{alloc, clock::WallClock, cycle, rt, signals::Signals, Clock};
use tandem_runtime::{DeploymentConfig, LoopMetrics, Pacer, ProcessSummary};
use tandem_shim::sim::{SimJointDevice, SimJointParams};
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
}

fn main() -> ExitCode {
    tandem_runtime::logging::init("tandem-shim");
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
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
    if dev.driver != "sim" {
        return Err(format!("device[{index}].driver = {:?}: driver plug-ins are not available in this build; use \"sim\"", dev.driver));
    }
    let process = format!("tandem-shim-{}", dev.name);
    let driver = SimJointDevice::new(SimJointParams::for_model(
        &dev.model,
        &dev.name,
        dep.rate_hz,
    ));
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let ports = Ports::open(&dep.name, &process).map_err(|e| e.to_string())?;
    let cfg = ShimConfig {
        device: dev.name.clone(),
        source_id: source::SHIM_BASE + index as u32,
        command_timeout_ns: (dep.watchdog.command_timeout_ms * 1e6) as u64,
    };
    let mut shim = Shim::open(driver, cfg, &ports)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(device = %dev.name, model = %dev.model, ?rt_report, "shim running");

    let mut clock = WallClock;
    let start = clock.now_ns();
    let mut pacer = Pacer::new(dep.period_ns(), start);
    let mut metrics = LoopMetrics::new();
    let max_cycles = args.duration.map(|d| (d * dep.rate_hz).round() as u64);
    let outcome = cycle::run_loop(
        &mut clock,
        &mut pacer,
        &mut metrics,
        &signals,
        max_cycles,
        &mut shim,
    );
    // stopping: the device goes to its safe state before the process exits
    let _ = shim.driver.safe();
    shim.driver.close();
    let c = shim.counters;
    let mut s = ProcessSummary::from_loop(
        &process,
        &outcome,
        &metrics,
        (clock.now_ns() - start) as f64 * 1e-9,
    );
    s.extra.insert(
        "shim".into(),
        serde_json::json!({
            "commands_applied": c.commands_applied, "commands_rejected": c.commands_rejected,
            "torques_clamped": c.torques_clamped, "safe_entries": c.safe_entries,
            "cycles_in_safe": c.cycles_in_safe, "driver_errors": c.driver_errors,
        }),
    );
    s.print();
    Ok(())
}
