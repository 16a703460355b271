//! `tandem-plant`: simulates the WMM and its environment for a deployment.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use tandem_plant::process::summary_json;
use tandem_plant::{Plant, PlantConfig, PlantProcess};
use tandem_runtime::ports::Ports;
use tandem_runtime::{alloc, clock::WallClock, cycle, rt, signals::Signals, Clock};
use tandem_runtime::{DeploymentConfig, LoopMetrics, Pacer, ProcessSummary};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Parser)]
#[command(
    name = "tandem-plant",
    about = "Simulated WMM (mecanum platform + Gen3) with door, obstacle and F/T sensor"
)]
struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    tandem_runtime::logging::init("tandem-plant");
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
    let cfg = PlantConfig::from_table(&dep.plant).map_err(|e| e.to_string())?;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let ports = Ports::open(&dep.name, "tandem-plant").map_err(|e| e.to_string())?;
    let timeout_ns = (dep.watchdog.command_timeout_ms * 1e6) as u64;
    let mut proc = PlantProcess::open(Plant::new(cfg), &ports, dep.rate_hz, timeout_ns)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(mode = ?proc.plant.cfg.wheel_mode, substeps = proc.plant.cfg.substeps, ?rt_report, "plant running");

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
        &mut proc,
    );
    let mut s = ProcessSummary::from_loop(
        "tandem-plant",
        &outcome,
        &metrics,
        (clock.now_ns() - start) as f64 * 1e-9,
    );
    s.extra.insert("plant".into(), summary_json(&proc));
    s.print();
    Ok(())
}
