//! `tandemd`'s hooks of the process skeleton ([`tandem_runtime::process`]): one site of the
//! deployment (`--site NAME`); the site's scheme and role decide which controller runs.

use crate::config::ControllerConfig;
use crate::reload::{apply, Reloader, SiteReload};
use crate::scheme::{self, RoleController, RoleSpec, Scheme};
use crate::site::run::Site;
use clap::Parser;
use std::path::{Path, PathBuf};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{Process, Setup};
use tandem_runtime::rt::RtReport;
use tandem_runtime::service::{Hooks, Loader};
use tandem_runtime::{DeploymentConfig, Error, ProcessSummary};

#[derive(Parser)]
#[command(name = "tandemd", about = "tandem real-time controller (one per site)")]
pub struct Args {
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

/// A loaded `tandemd`: the site's scheme, role and controller.
pub struct SiteMain {
    setup: Setup,
    site: String,
    scheme: &'static dyn Scheme,
    role: &'static RoleSpec,
    /// Built at load, handed to the site when it opens.
    controller: Option<Box<dyn RoleController>>,
    reloader: Option<Reloader>,
}

impl Process for SiteMain {
    type Args = Args;
    type Task = Site;
    type Reload = SiteReload;
    const BINARY: &'static str = "tandemd";

    fn load(args: Args) -> Result<Self, Error> {
        let dep = DeploymentConfig::load(&args.config)?;
        let site = dep.site(&args.site).ok_or_else(|| {
            let names: Vec<_> = dep.sites.iter().map(|s| s.name.as_str()).collect();
            format!("--site {:?}: one of the file's sites {names:?}", args.site)
        })?;
        scheme::check_topology(&dep)?;
        let dir = args.config.parent().unwrap_or(Path::new("."));
        let (ctl, gains) = ControllerConfig::for_site(&dep, site, Some(dir))?;
        let (scheme, role, controller) = scheme::build_controller(&dep, site, &ctl, &gains, dir)?;
        let reloader = Reloader::new(&site.name, dep.clone(), ctl, gains);
        Ok(Self {
            setup: Setup {
                name: format!("tandemd-{}", site.name),
                dep: dep.clone(),
                config: args.config,
                duration_s: args.duration,
                phase: Phase::Control,
            },
            site: site.name.clone(),
            scheme,
            role,
            controller: Some(controller),
            reloader: Some(reloader),
        })
    }

    fn setup(&self) -> &Setup {
        &self.setup
    }

    /// Ready once the law runs (its endpoints fresh); safe while it does not.
    fn hooks(&self) -> Option<Hooks<Site, SiteReload>> {
        Some(Hooks {
            ready: |s: &Site| s.law.active(),
            safe: |s: &Site| !s.law.active(),
            apply,
        })
    }

    fn loader(&mut self) -> Option<Loader<SiteReload>> {
        let reloader = self.reloader.take()?;
        Some(Box::new(move |p: &Path| reloader.load(p)))
    }

    fn open(&mut self, ports: &Ports) -> Result<Site, Error> {
        let controller = self
            .controller
            .take()
            .ok_or("the controller is opened once")?;
        Ok(Site::open(
            &self.setup.dep,
            ports,
            &self.site,
            self.role,
            controller,
        )?)
    }

    fn running(&self, _: &Site, rt_report: &RtReport) {
        tracing::info!(
            scheme = self.scheme.name(),
            role = self.role.name,
            ?rt_report,
            "{} running",
            self.setup.name
        );
    }

    fn finish(self, site: Site, ran: Result<ProcessSummary, Error>) -> Result<(), Error> {
        ran?.with_kind(crate::summary::SiteSummary::of(&site, self.scheme.name()))
            .print();
        match site.mismatch_message() {
            Some(m) => Err(m.into()),
            None => Ok(()),
        }
    }
}
