//! `tandemd`: the tandem controller, one instance per site (`--site local|remote`).

use clap::{Parser, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tandem_daemon::config::ControllerConfig;
use tandem_daemon::controller::joint_pd::{JointPdOperator, JointPdRobot};
use tandem_daemon::controller::seed000::{Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{OperatorController, RobotController};
use tandem_daemon::reload::{apply_local, apply_remote, Reloader, SiteReload};
use tandem_daemon::site::{
    local::LocalSite, remote::RemoteSite, Component, EstopLatch, OutputCounters,
};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::service::{Hooks, Service};
use tandem_runtime::{alloc, rt, signals::Signals};
use tandem_runtime::{DeploymentConfig, ProcessSummary};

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
    main_with("tandemd", || run(Args::parse()))
}

/// The figures both sites add to their exit summary.
fn site_extra(
    s: &mut ProcessSummary,
    o: &OutputCounters,
    law: &Component,
    teleop: &Component,
    estop: &EstopLatch,
) {
    let outputs = serde_json::json!({ "sent": o.sent, "sent_safe": o.sent_safe, "non_finite": o.non_finite, "clamped": o.clamped, "packets_refused": o.packets_refused });
    s.extra.insert("outputs".into(), outputs);
    s.extra
        .insert("law_activations".into(), law.activations.into());
    s.extra
        .insert("teleop_activations".into(), teleop.activations.into());
    s.extra
        .insert("estop_requests".into(), estop.requests.into());
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    let (ctl, gains) =
        ControllerConfig::from_deployment(&dep, args.config.parent()).map_err(|e| e.to_string())?;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let seed000 = ctl.law == "seed000";
    let svc = Svc {
        config: &args.config,
        reloader: Reloader::new(dep.clone(), ctl.clone(), gains.clone()),
    };
    match args.site {
        Site::Local => {
            if seed000 {
                let dir = args.config.parent().unwrap_or(std::path::Path::new("."));
                let frames = tandem_daemon::config::TaskFrames::from_deployment(&dep, dir)
                    .map_err(|e| e.to_string())?;
                let c = Seed000Operator::new(&gains)?.with_frames(frames);
                run_local(&dep, c, "seed000", args.duration, &signals, svc)
            } else {
                run_local(
                    &dep,
                    JointPdOperator::default(),
                    "joint-pd",
                    args.duration,
                    &signals,
                    svc,
                )
            }
        }
        Site::Remote => {
            if seed000 {
                let c = Seed000Robot::new(&gains, ctl.robot_options())?;
                run_remote(&dep, c, "seed000", args.duration, &signals, svc)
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
                    svc,
                )
            }
        }
    }
}

/// What the service (systemd notification, SIGHUP reload) needs.
struct Svc<'a> {
    config: &'a Path,
    reloader: Reloader,
}

impl Svc<'_> {
    /// Starts the service thread (before the RT set-up, so it stays an ordinary thread).
    fn start(self, name: &str, signals: &Signals) -> Result<Service<SiteReload>, String> {
        let reloader = self.reloader;
        let load = move |p: &Path| reloader.load(p);
        Service::start(name, self.config, signals, Some(Box::new(load)))
    }
}

/// What running either site as a service needs of it.
trait SiteProcess: tandem_runtime::CycleTask + Sized {
    /// Process name (`tandemd-local`, `tandemd-remote`).
    const NAME: &'static str;
    /// The law runs: READY=1 the first time; while it does not, every output is the safe one.
    fn law_active(&self) -> bool;
    /// Applies a SIGHUP reload at a cycle boundary (`Err`: nothing changed).
    fn apply_reload(&mut self, r: SiteReload) -> Result<String, String>;
    /// Adds the site's figures to its exit summary.
    fn summarize(&self, s: &mut ProcessSummary);
}

impl<C: OperatorController> SiteProcess for LocalSite<C> {
    const NAME: &'static str = "tandemd-local";
    fn law_active(&self) -> bool {
        self.law.active()
    }
    fn apply_reload(&mut self, r: SiteReload) -> Result<String, String> {
        apply_local(self, r)
    }
    fn summarize(&self, s: &mut ProcessSummary) {
        site_extra(s, &self.outputs, &self.law, &self.teleop, &self.estop);
        s.extra.insert("watchdog".into(), self.watchdog_json());
    }
}

impl<C: RobotController> SiteProcess for RemoteSite<C> {
    const NAME: &'static str = "tandemd-remote";
    fn law_active(&self) -> bool {
        self.law.active()
    }
    fn apply_reload(&mut self, r: SiteReload) -> Result<String, String> {
        apply_remote(self, r)
    }
    fn summarize(&self, s: &mut ProcessSummary) {
        site_extra(s, &self.outputs, &self.law, &self.teleop, &self.estop);
        s.extra.insert("watchdog".into(), self.watchdog_json());
    }
}

/// Runs one site as a service: the service thread, the ports, the site (`open`), RT set-up,
/// the loop on the deployment's clock, the exit summary.
fn run_site<S: SiteProcess>(
    dep: &DeploymentConfig,
    open: impl FnOnce(&Ports) -> Result<S, String>,
    law: &str,
    duration: Option<f64>,
    signals: &Signals,
    svc: Svc,
) -> Result<(), String> {
    let name = S::NAME;
    let mut service = svc.start(name, signals)?;
    let ports = Ports::open(&dep.name, name).map_err(|e| e.to_string())?;
    let mut site = open(&ports)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(law, ?rt_report, "{name} running");
    // ready once the law runs (its devices or the plant fresh); safe while it does not
    let hooks = Hooks {
        ready: |s: &S| s.law_active(),
        safe: |s: &S| !s.law_active(),
        apply: S::apply_reload,
    };
    let mut run = service.supervise(&mut site, hooks);
    let mut s = run_on_clock(
        name,
        dep,
        &ports,
        Phase::Control,
        duration,
        signals,
        &mut run,
    )?;
    service.finish(run, &mut s);
    site.summarize(&mut s);
    s.print();
    Ok(())
}

fn run_local<C: OperatorController>(
    dep: &DeploymentConfig,
    controller: C,
    law: &str,
    duration: Option<f64>,
    signals: &Signals,
    svc: Svc,
) -> Result<(), String> {
    let open = |ports: &Ports| LocalSite::open(dep, ports, controller);
    run_site(dep, open, law, duration, signals, svc)
}

fn run_remote<C: RobotController>(
    dep: &DeploymentConfig,
    controller: C,
    law: &str,
    duration: Option<f64>,
    signals: &Signals,
    svc: Svc,
) -> Result<(), String> {
    let open = |ports: &Ports| RemoteSite::open(dep, ports, controller);
    run_site(dep, open, law, duration, signals, svc)
}
