//! The one skeleton every tandem process runs: its stages in a fixed order, and the hooks a
//! process fills in ([`Process`]). A binary's `main` is `process::main::<P>()`.
//!
//! | stage | what happens | hook |
//! |---|---|---|
//! | load | logging, arguments, the deployment file and the process's part of it, validated | [`Process::load`] |
//! | signals | SIGTERM/SIGINT/SIGHUP handlers ([`Signals`]) | — |
//! | service | the systemd service thread and its SIGHUP loader, before the RT set-up so it stays an ordinary thread ([`Service`]) | [`Process::hooks`] (`None`: no service), [`Process::loader`] |
//! | ports | the process's iceoryx2 node ([`Ports::open`], named [`Setup::name`]) | — |
//! | task | the task's ports and state | [`Process::open`] |
//! | RT set-up | [`crate::rt::setup`] (best effort: warns and runs when not permitted), then the start-up log line | [`Process::rt_config`], [`Process::running`] |
//! | supervise | the task wrapped for the service: readiness, safe state, reloads at cycle boundaries ([`Supervised`](crate::service::Supervised)) | [`Process::hooks`] |
//! | run | the loop at the deployment's rate on the wall clock or in [`Setup::phase`] of the stepped clock ([`run_on_clock`]) | — |
//! | summary | the service's figures, then the process's extras, `TANDEM_SUMMARY {json}` and its exit result | [`Process::finish`] |
//!
//! An error in any stage ends the process with a failing exit code after logging it
//! ([`main_with`]); a failed run (a lockstep failure) still reaches [`Process::finish`], so a
//! process can put its outputs in their safe state or close its files.

use crate::clock::{Clock, WallClock};
use crate::config::{ClockMode, RtConfig};
use crate::cycle::{run_loop, CycleTask};
use crate::error::Error;
use crate::lockstep::{Phase, SteppedClock};
use crate::metrics::LoopMetrics;
use crate::pacer::Pacer;
use crate::ports::Ports;
use crate::rt::RtReport;
use crate::service::{Hooks, Loader, Service};
use crate::signals::Signals;
use crate::summary::{LockstepSummary, ProcessSummary};
use crate::DeploymentConfig;
use std::path::PathBuf;
use std::process::ExitCode;

/// What every process names at load: who it is, what it runs and for how long.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Node, service and summary name (`tandemd-local`, `tandem-relay`, …).
    pub name: String,
    /// The deployment.
    pub dep: DeploymentConfig,
    /// The deployment file (re-read on SIGHUP).
    pub config: PathBuf,
    /// Stop after this many seconds (`--duration`; `None`: until SIGTERM/SIGINT).
    pub duration_s: Option<f64>,
    /// The process's phase of a stepped tick.
    pub phase: Phase,
}

/// The hooks of one process kind, called by [`run`] in its stages.
pub trait Process: Sized {
    /// The command line.
    type Args: clap::Parser;
    /// What runs every cycle.
    type Task: CycleTask;
    /// What a SIGHUP reload prepares for the task (`()`: nothing).
    type Reload: Send + 'static;
    /// The binary's name, for the log before the process knows its own name.
    const BINARY: &'static str;

    /// Load: reads the deployment file and everything the process needs from it, before any
    /// resource is taken.
    fn load(args: Self::Args) -> Result<Self, Error>;
    /// The process's [`Setup`].
    fn setup(&self) -> &Setup;
    /// Service: the task's readiness, safe state and reload hooks; `None` runs without a
    /// service thread (and without [`Supervised`](crate::service::Supervised)).
    fn hooks(&self) -> Option<Hooks<Self::Task, Self::Reload>>;
    /// Service: re-reads and validates the file on SIGHUP (`None`: nothing to reload).
    fn loader(&mut self) -> Option<Loader<Self::Reload>> {
        None
    }
    /// Task: opens the task's ports on the process's node and builds it.
    fn open(&mut self, ports: &Ports) -> Result<Self::Task, Error>;
    /// RT set-up: the policy for the loop thread (default: the deployment's `[rt]`).
    fn rt_config(&self) -> RtConfig {
        self.setup().dep.rt.clone()
    }
    /// RT set-up: logs that the process runs (what it runs, the RT set-up achieved).
    fn running(&self, task: &Self::Task, rt: &RtReport);
    /// Summary: adds the process's figures to the run's summary (the service's are in already),
    /// prints it and returns the exit result; `ran` is the run's error when it failed.
    fn finish(self, task: Self::Task, ran: Result<ProcessSummary, Error>) -> Result<(), Error>;
}

/// A binary's whole `main`: logging, arguments, [`Process::load`], then [`run`].
pub fn main<P: Process>() -> ExitCode {
    main_with(P::BINARY, || {
        let args = <P::Args as clap::Parser>::parse();
        run(P::load(args)?)
    })
}

/// Runs a loaded process through the stages after load (signals … summary).
pub fn run<P: Process>(mut p: P) -> Result<(), Error> {
    let s = p.setup().clone();
    let signals = Signals::install()?;
    let hooks = p.hooks();
    let mut service = match hooks {
        Some(_) => Some(Service::start(&s.name, &s.config, &signals, p.loader())?),
        None => None,
    };
    let ports = Ports::open(&s.dep.name, &s.name)?;
    let mut task = p.open(&ports)?;
    let rt_report = crate::rt::setup(&p.rt_config())?;
    p.running(&task, &rt_report);
    let ran = match (service.as_mut(), hooks) {
        (Some(service), Some(hooks)) => {
            let mut run = service.supervise(&mut task, hooks);
            run_on_clock(&s, &ports, &signals, &mut run).map(|summary| (summary, Some(run)))
        }
        _ => run_on_clock(&s, &ports, &signals, &mut task).map(|summary| (summary, None)),
    };
    let ran = ran.map(|(mut summary, run)| {
        if let (Some(service), Some(run)) = (service.take(), run) {
            service.finish(run, &mut summary);
        }
        summary
    });
    p.finish(task, ran)
}

/// Initialises logging, runs `run`, logs its error and maps it to a failing exit code.
pub fn main_with<E: std::fmt::Display>(
    process: &str,
    run: impl FnOnce() -> Result<(), E>,
) -> ExitCode {
    crate::logging::init(process);
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// Runs `task` on the wall clock at `dep.rate_hz` until a stop signal (or for `duration_s`), and
/// returns the run's summary named `process` (callers add their kind's figures with
/// [`ProcessSummary::with_kind`] and print it).
pub fn run_on_wall_clock<T: CycleTask>(
    process: &str,
    dep: &DeploymentConfig,
    phase: Phase,
    duration_s: Option<f64>,
    signals: &Signals,
    task: &mut T,
) -> ProcessSummary {
    let mut clock = WallClock;
    let cpu0 = crate::clock::thread_cpu_ns();
    let start = clock.now_ns();
    let period = dep.period_ns();
    let mut pacer = Pacer::on_grid(period, start, phase.wall_offset_ns(period));
    let mut metrics = LoopMetrics::new();
    let max_cycles = duration_s.map(|d| (d * dep.rate_hz).round() as u64);
    let outcome = run_loop(
        &mut clock,
        &mut pacer,
        &mut metrics,
        signals,
        max_cycles,
        task,
    );
    let secs = clock.now_ns().saturating_sub(start) as f64 * 1e-9;
    let mut s = ProcessSummary::from_loop(process, &outcome, &metrics, secs);
    s.loop_cpu_s = crate::clock::thread_cpu_ns().saturating_sub(cpu0) as f64 * 1e-9;
    s
}

/// Runs `task` on the deployment's `clock`: the wall clock ([`run_on_wall_clock`]) or, with
/// `clock = "stepped"`, the lockstep coordinator's ticks in `setup.phase` (see
/// [`crate::lockstep`]). Call it once every port of the process is open. The error is a
/// lockstep failure (no coordinator, coordinator gone, out of step); the summary of a stepped
/// run carries `extra.lockstep`: the digest of every payload published from the loop, their
/// count, ticks.
pub fn run_on_clock<T: CycleTask>(
    setup: &Setup,
    ports: &Ports,
    signals: &Signals,
    task: &mut T,
) -> Result<ProcessSummary, Error> {
    let Setup {
        name,
        dep,
        duration_s,
        phase,
        ..
    } = setup;
    match dep.clock_mode()? {
        ClockMode::Wall => Ok(run_on_wall_clock(
            name,
            dep,
            *phase,
            *duration_s,
            signals,
            task,
        )),
        ClockMode::Stepped => {
            run_on_stepped_clock(name, dep, ports, *phase, *duration_s, signals, task)
        }
    }
}

fn run_on_stepped_clock<T: CycleTask>(
    process: &str,
    dep: &DeploymentConfig,
    ports: &Ports,
    phase: Phase,
    duration_s: Option<f64>,
    signals: &Signals,
    task: &mut T,
) -> Result<ProcessSummary, Error> {
    let mut clock = SteppedClock::join(ports, process, phase, signals.clone())?;
    let mut pacer = Pacer::new(dep.period_ns(), 0);
    let mut metrics = LoopMetrics::new();
    let max_cycles = duration_s.map(|d| (d * dep.rate_hz).round() as u64);
    crate::digest::start();
    let cpu0 = crate::clock::thread_cpu_ns();
    let outcome = run_loop(
        &mut clock,
        &mut pacer,
        &mut metrics,
        signals,
        max_cycles,
        task,
    );
    crate::digest::stop();
    clock.finish()?;
    let secs = clock.now_ns() as f64 * 1e-9;
    let mut s = ProcessSummary::from_loop(process, &outcome, &metrics, secs);
    s.loop_cpu_s = crate::clock::thread_cpu_ns().saturating_sub(cpu0) as f64 * 1e-9;
    let (digest, published) = crate::digest::value();
    s.extra.lockstep = Some(LockstepSummary {
        digest: crate::digest::hex(digest),
        published,
        ticks: clock.ticks(),
        simulated_s: secs,
    });
    Ok(s)
}
