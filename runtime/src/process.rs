//! What every tandem binary's `main` shares: logging, exit codes, and running its task on the
//! wall clock at the deployment's rate into an exit summary.

use crate::clock::{Clock, WallClock};
use crate::cycle::{run_loop, CycleTask};
use crate::metrics::LoopMetrics;
use crate::pacer::Pacer;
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
