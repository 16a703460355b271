//! `tandemd`: the tandem controller, one instance per site (`--site NAME`, a `[[site]]` of the
//! deployment file). The site's scheme and role decide which controller runs.

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tandem_daemon::config::ControllerConfig;
use tandem_daemon::reload::{apply, Reloader, SiteReload};
use tandem_daemon::scheme;
use tandem_daemon::site::run::Site;
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::service::{Hooks, Service};
use tandem_runtime::{alloc, rt, signals::Signals};
use tandem_runtime::{DeploymentConfig, ProcessSummary};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Parser)]
#[command(name = "tandemd", about = "tandem real-time controller (one per site)")]
struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// The site to run (a `[[site]] name`; `local` / `remote` in a two-site file).
    #[arg(long)]
    site: String,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    main_with("tandemd", || run(Args::parse()))
}

/// The figures a site adds to its exit summary.
fn summarize(site: &Site, scheme: &str, s: &mut ProcessSummary) {
    let o = &site.outputs;
    let outputs = serde_json::json!({ "sent": o.sent, "sent_safe": o.sent_safe, "non_finite": o.non_finite, "clamped": o.clamped, "packets_refused": o.packets_refused });
    s.extra.insert("outputs".into(), outputs);
    s.extra
        .insert("law_activations".into(), site.law.activations.into());
    s.extra
        .insert("teleop_activations".into(), site.teleop.activations.into());
    s.extra
        .insert("estop_requests".into(), site.estop.requests.into());
    s.extra.insert("scheme".into(), scheme.into());
    s.extra.insert("role".into(), site.role.name.into());
    s.extra.insert("watchdog".into(), site.watchdog_json());
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    let site = dep.site(&args.site).ok_or_else(|| {
        let names: Vec<_> = dep.sites.iter().map(|s| s.name.as_str()).collect();
        format!("--site {:?}: one of the file's sites {names:?}", args.site)
    })?;
    scheme::check_topology(&dep).map_err(|e| e.to_string())?;
    let dir = args.config.parent().unwrap_or(Path::new("."));
    let (ctl, gains) =
        ControllerConfig::for_site(&dep, site, Some(dir)).map_err(|e| e.to_string())?;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let (scheme, role, controller) = scheme::build_controller(&dep, site, &ctl, &gains, dir)?;
    let svc = Svc {
        config: &args.config,
        reloader: Reloader::new(&site.name, dep.clone(), ctl.clone(), gains.clone()),
    };
    let name = format!("tandemd-{}", site.name);
    let mut service = svc.start(&name, &signals)?;
    let ports = Ports::open(&dep.name, &name).map_err(|e| e.to_string())?;
    let mut s = Site::open(&dep, &ports, &site.name, role, controller)?;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(
        scheme = scheme.name(),
        role = role.name,
        ?rt_report,
        "{name} running"
    );
    // ready once the law runs (its endpoints fresh); safe while it does not
    let hooks = Hooks {
        ready: |s: &Site| s.law.active(),
        safe: |s: &Site| !s.law.active(),
        apply,
    };
    let mut run = service.supervise(&mut s, hooks);
    let mut summary = run_on_clock(
        &name,
        &dep,
        &ports,
        Phase::Control,
        args.duration,
        &signals,
        &mut run,
    )?;
    service.finish(run, &mut summary);
    summarize(&s, scheme.name(), &mut summary);
    summary.print();
    match s.mismatch_message() {
        Some(m) => Err(m),
        None => Ok(()),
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
