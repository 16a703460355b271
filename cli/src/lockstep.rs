//! `tandem up` with `clock = "stepped"`: `up` is the deployment's lockstep coordinator (see
//! `tandem_runtime::lockstep`). It starts the processes one by one, each only after the previous
//! one joined (so even what a process publishes while it opens reaches the others in a fixed
//! way), then drives every process through the ticks of the run as fast as they go, and stops
//! them with the clock. A process that exits, dies or stalls fails the run with its name.

use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tandem_runtime::config::ClockMode;
use tandem_runtime::lockstep::{Coordinator, Supervision};
use tandem_runtime::DeploymentConfig;

/// How long a process may take to start and join.
pub const JOIN_TIMEOUT: Duration = Duration::from_secs(60);
/// How long one phase of one tick may take before the run fails as stalled.
pub const ACK_TIMEOUT: Duration = Duration::from_secs(10);

/// The stepped run in `up`'s report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LockstepReport {
    /// Ticks every process finished.
    pub ticks: u64,
    /// Simulated time of those ticks, s.
    pub simulated_s: f64,
    /// Wall time from the first tick to the stop, s.
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub speedup: f64,
    /// Stopped before its duration (Ctrl-C, SIGTERM).
    pub stopped_early: bool,
    /// Why the run failed (naming the process), if it did.
    pub error: Option<String>,
    /// `--single-process`: each task's cycle cost and the tick's compute floor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub host: Option<crate::hosted::HostFigures>,
}

/// One process `up` starts for a deployment: its name (the lockstep participant and the
/// summary's label), its binary, and its arguments after `--config FILE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Planned {
    pub name: String,
    pub bin: &'static str,
    pub args: Vec<String>,
}

/// Every process of a deployment in start order, as its topology names them: each plant, each
/// device's shim, the relay (when there are links), then the sites, those commanding a plant
/// first (in a two-site file: `tandemd-remote`, then `tandemd-local`); a site with nothing to
/// command is not started ([`DeploymentConfig::serves_nothing`]).
pub fn plan(dep: &DeploymentConfig) -> Vec<Planned> {
    plan_on(dep, None)
}

/// [`plan`] for one host of a `[[host]]` file (`tandem up --host NAME`): the plants, devices
/// and sites it runs, its relay for the links arriving at its sites, and its `tandem-link`
/// (started before the relay) when a link joins it to another host. `None`: the whole file.
pub fn plan_on(dep: &DeploymentConfig, host: Option<&str>) -> Vec<Planned> {
    let mut p = Vec::new();
    let one = |name: String, bin, args: &[&str]| Planned {
        name,
        bin,
        args: args.iter().map(|a| a.to_string()).collect(),
    };
    let here = |site: &str| dep.on_host(site, host);
    let host_args: Vec<&str> = host.map(|h| vec!["--host", h]).unwrap_or_default();
    for pl in dep.plants.iter().filter(|pl| here(&pl.site)) {
        p.push(one(
            dep.plant_process_name(&pl.name),
            "tandem-plant",
            &["--plant", &pl.name],
        ));
    }
    for d in dep.devices.iter().filter(|d| here(&d.site)) {
        p.push(one(
            format!("tandem-shim-{}", d.name),
            "tandem-shim",
            &["--device", &d.name],
        ));
    }
    let crossing = dep
        .links
        .iter()
        .any(|l| dep.crosses_hosts(l) && (here(&l.from) || here(&l.to)));
    if host.is_some() && crossing {
        p.push(one("tandem-link".into(), "tandem-link", &host_args));
    }
    if dep.links.iter().any(|l| here(&l.to)) {
        p.push(one("tandem-relay".into(), "tandem-relay", &host_args));
    }
    let mut sites: Vec<_> = dep
        .sites
        .iter()
        .filter(|s| here(&s.name) && !dep.serves_nothing(s))
        .collect();
    sites.sort_by_key(|s| dep.plants_at(&s.name).next().is_none());
    for s in sites {
        p.push(one(
            format!("tandemd-{}", s.name),
            "tandemd",
            &["--site", &s.name],
        ));
    }
    p
}

/// The processes `up` starts that follow the stepped clock, in start order: the recorder (when
/// recording; it runs last in each tick), then [`plan`].
pub fn participants(dep: &DeploymentConfig, recording: bool) -> Vec<String> {
    let mut p = Vec::new();
    if recording {
        p.push("tandem-record".to_owned());
    }
    p.extend(plan(dep).into_iter().map(|x| x.name));
    p
}

/// The coordinator of one `up` run.
pub struct Stepped {
    coordinator: Coordinator,
    period_s: f64,
    rate_hz: f64,
}

impl Stepped {
    /// The coordinator of `dep` if it runs on the stepped clock; open it before starting any
    /// process.
    pub fn open(
        dep: &DeploymentConfig,
        recording: bool,
    ) -> Result<Option<Self>, tandem_runtime::Error> {
        if dep.clock_mode().map_err(|e| format!("config: {e}"))? != ClockMode::Stepped {
            return Ok(None);
        }
        let coordinator = Coordinator::open(
            &dep.name,
            &participants(dep, recording),
            dep.period_ns(),
            ACK_TIMEOUT,
        )?;
        Ok(Some(Self {
            coordinator,
            period_s: dep.period_ns() as f64 * 1e-9,
            rate_hz: dep.rate_hz,
        }))
    }

    /// True for the processes that follow the clock.
    pub fn is_participant(&self, process: &str) -> bool {
        self.coordinator.is_participant(process)
    }

    /// Waits until `process` (just started) joined; `exited` names a process that exited
    /// meanwhile.
    pub fn joined(
        &mut self,
        process: &str,
        exited: &mut dyn FnMut() -> Option<String>,
    ) -> Result<(), tandem_runtime::Error> {
        let mut supervise = || match exited() {
            Some(why) => Supervision::Fail(why),
            None => Supervision::Continue,
        };
        self.coordinator
            .wait_for_participant(process, JOIN_TIMEOUT, &mut supervise)
            .map(|_| ())
            .map_err(tandem_runtime::Error::from)
    }

    /// Runs `duration_s` of simulated time (`None`: until `stop`), then stops every process.
    pub fn run(
        &mut self,
        duration_s: Option<f64>,
        stop: &AtomicBool,
        exited: &mut dyn FnMut() -> Option<String>,
    ) -> LockstepReport {
        let ticks = duration_s.map(|d| (d * self.rate_hz).round() as u64);
        let mut supervise = || {
            if stop.load(Ordering::Relaxed) {
                return Supervision::Stop;
            }
            match exited() {
                Some(why) => Supervision::Fail(why),
                None => Supervision::Continue,
            }
        };
        let t0 = Instant::now();
        let r = self.coordinator.run(ticks, &mut supervise);
        let wall_s = t0.elapsed().as_secs_f64();
        let done = self.coordinator.tick;
        let simulated_s = done as f64 * self.period_s;
        let (stopped_early, error) = match r {
            Ok(end) => (end.stopped_early, None),
            Err(e) => {
                tracing::error!("{e}; stopping the deployment");
                (false, Some(e.to_string()))
            }
        };
        LockstepReport {
            ticks: done,
            simulated_s,
            wall_s,
            speedup: if wall_s > 0.0 {
                simulated_s / wall_s
            } else {
                0.0
            },
            stopped_early,
            error,
            host: None,
        }
    }
}
