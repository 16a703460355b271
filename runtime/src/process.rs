//! What every tandem binary's `main` shares: logging, exit codes, and running its task at the
//! deployment's rate into an exit summary, on the wall clock or the deployment's stepped clock
//! ([`run_on_clock`]).

use crate::clock::{Clock, WallClock};
use crate::config::ClockMode;
use crate::cycle::{run_loop, CycleTask};
use crate::lockstep::{Phase, SteppedClock};
use crate::metrics::LoopMetrics;
use crate::pacer::Pacer;
use crate::ports::Ports;
use crate::signals::Signals;
use crate::summary::ProcessSummary;
use crate::DeploymentConfig;
use std::process::ExitCode;

/// Initialises logging, runs `run`, logs its error and maps it to a failing exit code.
pub fn main_with(process: &str, run: impl FnOnce() -> Result<(), String>) -> ExitCode {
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
/// returns the run's summary named `process` (callers add their `extra` figures and print it).
pub fn run_on_wall_clock<T: CycleTask>(
    process: &str,
    dep: &DeploymentConfig,
    duration_s: Option<f64>,
    signals: &Signals,
    task: &mut T,
) -> ProcessSummary {
    let mut clock = WallClock;
    let start = clock.now_ns();
    let mut pacer = Pacer::new(dep.period_ns(), start);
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
    ProcessSummary::from_loop(process, &outcome, &metrics, secs)
}

/// Runs `task` on the deployment's `clock`: the wall clock ([`run_on_wall_clock`]) or, with
/// `clock = "stepped"`, the lockstep coordinator's ticks in `phase` (see [`crate::lockstep`]).
/// Call it once every port of the process is open. The error is a lockstep failure (no
/// coordinator, coordinator gone, out of step); the summary of a stepped run carries
/// `extra.lockstep`: the digest of every payload published from the loop, their count, ticks.
pub fn run_on_clock<T: CycleTask>(
    process: &str,
    dep: &DeploymentConfig,
    ports: &Ports,
    phase: Phase,
    duration_s: Option<f64>,
    signals: &Signals,
    task: &mut T,
) -> Result<ProcessSummary, String> {
    match dep.clock_mode().map_err(|e| e.to_string())? {
        ClockMode::Wall => Ok(run_on_wall_clock(process, dep, duration_s, signals, task)),
        ClockMode::Stepped => {
            run_on_stepped_clock(process, dep, ports, phase, duration_s, signals, task)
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
) -> Result<ProcessSummary, String> {
    let mut clock =
        SteppedClock::join(ports, process, phase, signals.clone()).map_err(|e| e.to_string())?;
    let mut pacer = Pacer::new(dep.period_ns(), 0);
    let mut metrics = LoopMetrics::new();
    let max_cycles = duration_s.map(|d| (d * dep.rate_hz).round() as u64);
    crate::digest::start();
    let outcome = run_loop(
        &mut clock,
        &mut pacer,
        &mut metrics,
        signals,
        max_cycles,
        task,
    );
    crate::digest::stop();
    clock.finish().map_err(|e| e.to_string())?;
    let secs = clock.now_ns() as f64 * 1e-9;
    let mut s = ProcessSummary::from_loop(process, &outcome, &metrics, secs);
    let (digest, published) = crate::digest::value();
    s.extra.insert(
        "lockstep".into(),
        serde_json::json!({
            "digest": crate::digest::hex(digest),
            "published": published,
            "ticks": clock.ticks(),
            "simulated_s": secs,
        }),
    );
    Ok(s)
}
