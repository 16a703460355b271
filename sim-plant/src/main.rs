//! `tandem-plant`: simulates the WMM and its environment for a deployment.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use tandem_plant::process::summary_json;
use tandem_plant::reload::{self, Reloader};
use tandem_plant::{Plant, PlantConfig, PlantProcess};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::service::{Hooks, Service};
use tandem_runtime::DeploymentConfig;
use tandem_runtime::{alloc, rt, signals::Signals};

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
    /// The `[[plant]]` to run (default: the file's only plant).
    #[arg(long)]
    plant: Option<String>,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    main_with("tandem-plant", || run(Args::parse()))
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    let (index, plant) = dep.plant_for_process(args.plant.as_deref())?;
    let cfg = PlantConfig::for_plant(plant).map_err(|e| e.to_string())?;
    let name = dep.plant_process_name(&plant.name);
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let reloader = Reloader::new(dep.clone(), &plant.name, cfg.clone());
    let load = move |p: &std::path::Path| reloader.load(p);
    let mut service = Service::start(&name, &args.config, &signals, Some(Box::new(load)))?;
    let ports = Ports::open(&dep.name, &name).map_err(|e| e.to_string())?;
    let timeout_ns = (dep.watchdog.command_timeout_ms * 1e6) as u64;
    let id = tandem_plant::process::PlantId {
        name: &plant.name,
        process: &name,
        index,
    };
    let mut proc = PlantProcess::open(Plant::new(cfg), &ports, id, dep.rate_hz, timeout_ns)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(mode = ?proc.plant.cfg.wheel_mode, substeps = proc.plant.cfg.substeps, ?rt_report, "plant running");

    // ready once it has published (after its first cycle); safe while its watchdog holds
    let hooks = Hooks {
        ready: |_: &PlantProcess| true,
        safe: |p: &PlantProcess| p.gate.watchdog.in_safe(),
        apply: reload::apply,
    };
    let mut run = service.supervise(&mut proc, hooks);
    let mut s = run_on_clock(
        &name,
        &dep,
        &ports,
        Phase::Io,
        args.duration,
        &signals,
        &mut run,
    )?;
    service.finish(run, &mut s);
    s.extra.insert("plant".into(), summary_json(&proc));
    s.print();
    Ok(())
}
