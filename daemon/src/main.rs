//! `tandemd`: the tandem controller, one instance per site (`--site local|remote`).

use clap::{Parser, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use tandem_daemon::config::ControllerConfig;
use tandem_daemon::controller::joint_pd::{JointPdOperator, JointPdRobot};
use tandem_daemon::controller::seed000::{Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{OperatorController, RobotController};
use tandem_daemon::site::{local::LocalSite, remote::RemoteSite, OutputCounters};
use tandem_runtime::ports::Ports;
use tandem_runtime::{alloc, clock::WallClock, cycle, rt, signals::Signals, Clock};
use tandem_runtime::{CycleTask, DeploymentConfig, LoopMetrics, Pacer, ProcessSummary};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Clone, Copy, ValueEnum)]
enum Site {
    /// Operator site: the haptic devices.
    Local,
    /// Robot site: the WMM.
    Remote,
}

#[derive(Parser)]
#[command(name = "tandemd", about = "tandem real-time controller (one per site)")]
struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    #[arg(long, value_enum)]
    site: Site,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    tandem_runtime::logging::init("tandemd");
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn outputs_json(o: &OutputCounters) -> serde_json::Value {
    serde_json::json!({ "sent": o.sent, "sent_safe": o.sent_safe, "non_finite": o.non_finite, "clamped": o.clamped })
}

fn drive<T: CycleTask>(
    dep: &DeploymentConfig,
    task: &mut T,
    duration: Option<f64>,
    signals: &Signals,
) -> (tandem_runtime::cycle::LoopOutcome, LoopMetrics, f64) {
    let mut clock = WallClock;
    let start = clock.now_ns();
    let mut pacer = Pacer::new(dep.period_ns(), start);
    let mut metrics = LoopMetrics::new();
    let max_cycles = duration.map(|d| (d * dep.rate_hz).round() as u64);
    let outcome = cycle::run_loop(
        &mut clock,
        &mut pacer,
        &mut metrics,
        signals,
        max_cycles,
        task,
    );
    let secs = (clock.now_ns() - start) as f64 * 1e-9;
    (outcome, metrics, secs)
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    let (ctl, gains) =
        ControllerConfig::from_deployment(&dep, args.config.parent()).map_err(|e| e.to_string())?;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let seed000 = ctl.law == "seed000";
    match args.site {
        Site::Local => {
            if seed000 {
                let c = Seed000Operator::new(&gains)?;
                run_local(&dep, c, "seed000", args.duration, &signals)
            } else {
                run_local(
                    &dep,
                    JointPdOperator::default(),
                    "joint-pd",
                    args.duration,
                    &signals,
                )
            }
        }
        Site::Remote => {
            if seed000 {
                let c = Seed000Robot::new(&gains, ctl.robot_options())?;
                run_remote(&dep, c, "seed000", args.duration, &signals)
            } else {
                let home = [
                    0.0,
                    std::f64::consts::FRAC_PI_6,
                    0.0,
                    std::f64::consts::FRAC_PI_2,
                    0.0,
                    -std::f64::consts::FRAC_PI_6,
                    0.0,
                ];
                run_remote(
                    &dep,
                    JointPdRobot::new(home),
                    "joint-pd",
                    args.duration,
                    &signals,
                )
            }
        }
    }
}

fn run_local<C: OperatorController>(
    dep: &DeploymentConfig,
    controller: C,
    law: &str,
    duration: Option<f64>,
    signals: &Signals,
) -> Result<(), String> {
    let name = "tandemd-local";
    let ports = Ports::open(&dep.name, name).map_err(|e| e.to_string())?;
    let mut site = LocalSite::open(dep, &ports, controller)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(law, ?rt_report, "operator site running");
    let (outcome, metrics, secs) = drive(dep, &mut site, duration, signals);
    let mut s = ProcessSummary::from_loop(name, &outcome, &metrics, secs);
    s.extra
        .insert("outputs".into(), outputs_json(&site.outputs));
    s.extra
        .insert("law_activations".into(), site.law.activations.into());
    s.extra
        .insert("teleop_activations".into(), site.teleop.activations.into());
    s.extra
        .insert("estop_requests".into(), site.estop.requests.into());
    s.print();
    Ok(())
}

fn run_remote<C: RobotController>(
    dep: &DeploymentConfig,
    controller: C,
    law: &str,
    duration: Option<f64>,
    signals: &Signals,
) -> Result<(), String> {
    let name = "tandemd-remote";
    let ports = Ports::open(&dep.name, name).map_err(|e| e.to_string())?;
    let mut site = RemoteSite::open(dep, &ports, controller)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(law, ?rt_report, "robot site running");
    let (outcome, metrics, secs) = drive(dep, &mut site, duration, signals);
    let mut s = ProcessSummary::from_loop(name, &outcome, &metrics, secs);
    s.extra
        .insert("outputs".into(), outputs_json(&site.outputs));
    s.extra
        .insert("law_activations".into(), site.law.activations.into());
    s.extra
        .insert("teleop_activations".into(), site.teleop.activations.into());
    s.extra
        .insert("estop_requests".into(), site.estop.requests.into());
    s.print();
    Ok(())
}
