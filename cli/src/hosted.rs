//! `tandem up --single-process`: the whole stepped deployment as tasks of this one process
//! ([`tandem_runtime::host`]), in the order and phases the multi-process lockstep uses, with no
//! hand-shake between ticks. It gives the same digests as the multi-process run (the reference),
//! many times faster: for sweeps and quick simulated runs. Its report adds what each task's
//! cycle cost and the tick's compute floor ([`HostFigures`]).

use crate::lockstep::{plan, LockstepReport};
use crate::summary::Summary;
use crate::up::ProcessReport;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use tandem_runtime::host::{self, Hosted};
use tandem_runtime::lockstep::{LockstepError, Phase};
use tandem_runtime::{DeploymentConfig, Error};

/// Cores the compute floor assumes (this development machine's; the tasks of one phase may
/// run in parallel on them in a multi-process run).
pub const FLOOR_CORES: usize = 2;

/// One hosted task's cycle cost.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TaskCost {
    pub name: String,
    pub phase: String,
    /// Mean wall time of its cycles, ns.
    pub mean_ns: f64,
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub max_ns: u64,
}

/// What a hosted run measured of its own speed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HostFigures {
    pub tasks: Vec<TaskCost>,
    /// Mean wall time of a tick, ns.
    pub tick_ns: f64,
    /// Sum of the tasks' mean cycle costs, ns: a tick's cost on one core.
    pub serial_ns: f64,
    /// The compute floor of a tick on [`FLOOR_CORES`] cores ([`host::floor_ns`]), ns.
    pub floor_ns: f64,
    /// `tick_ns / floor_ns`.
    pub tick_over_floor: f64,
    /// `tick_ns / serial_ns`: what the host adds to the steps themselves.
    pub tick_over_serial: f64,
}

/// The hosted run's processes, their figures and the lockstep report of `up`.
pub struct HostedRun {
    pub processes: Vec<ProcessReport>,
    pub elapsed_s: f64,
    pub lockstep: LockstepReport,
}

/// The command line of each process in start order: the recorder's (`recorder`, when
/// recording), then those of [`plan`], each as its binary would get it from `up`.
fn argv(
    dep: &DeploymentConfig,
    cfg: &str,
    recorder: Option<Vec<String>>,
) -> Vec<(String, String, Vec<String>)> {
    let mut v = Vec::new();
    if let Some(args) = recorder {
        let mut a = vec!["tandem-record".to_owned()];
        a.extend(args);
        v.push(("tandem-record".to_owned(), "tandem-record".to_owned(), a));
    }
    for x in plan(dep) {
        let mut a = vec![x.bin.to_owned(), "--config".to_owned(), cfg.to_owned()];
        a.extend(x.args);
        v.push((x.name, x.bin.to_owned(), a));
    }
    v
}

fn open(bin: &str, argv: &[String]) -> Result<Box<dyn Hosted>, Error> {
    use tandem_daemon::process::SiteMain;
    use tandem_recorder::process::RecorderMain;
    use tandem_relay::process::RelayMain;
    use tandem_shim::process::ShimMain;
    match bin {
        // the plant's model picks its process kind (as `tandem-plant` does)
        "tandem-plant" => tandem_plant::process::hosted(host::parse(bin, argv)?),
        "tandem-shim" => host::open_args::<ShimMain>(argv),
        "tandem-relay" => host::open_args::<RelayMain>(argv),
        "tandemd" => host::open_args::<SiteMain>(argv),
        "tandem-record" => host::open_args::<RecorderMain>(argv),
        other => Err(format!("no hosted process kind {other:?}").into()),
    }
}

/// Runs `dep` (its file at `cfg`) hosted for `duration_s` of simulated time (`None`: until
/// `stop`); `recorder`: the recorder's arguments after its binary name, when recording;
/// `between` runs every [`host::BETWEEN_EVERY`] ticks (the outcome observer's drain).
pub fn run(
    dep: &DeploymentConfig,
    cfg: &str,
    duration_s: Option<f64>,
    stop: &AtomicBool,
    recorder: Option<Vec<String>>,
    between: &mut dyn FnMut(),
) -> Result<HostedRun, String> {
    let mut tasks: Vec<Box<dyn Hosted>> = Vec::new();
    let mut bins = Vec::new();
    for (name, bin, a) in argv(dep, cfg, recorder) {
        let t = open(&bin, &a).map_err(|e| format!("{name}: {e}"))?;
        tasks.push(t);
        bins.push(bin);
    }
    let ticks = duration_s.map(|d| (d * dep.rate_hz).round() as u64);
    let ran = host::run(&mut tasks, ticks, &|| stop.load(Ordering::Relaxed), between);
    let figures = figures(&tasks, &ran);
    let mut processes = Vec::new();
    for (t, bin) in tasks.into_iter().zip(bins) {
        let name = t.name().to_owned();
        let (result, lines) = t.finish();
        if let Err(e) = &result {
            tracing::error!(process = %name, "{e}");
        }
        processes.push(ProcessReport {
            name,
            exit_code: Some(if result.is_ok() { 0 } else { 1 }),
            killed: false,
            exited_early: false,
            restarts: 0,
            summary: lines
                .iter()
                .rev()
                .find_map(|l| Summary::parse_line(&bin, l)),
        });
    }
    let simulated_s = ran.ticks as f64 * dep.period_ns() as f64 * 1e-9;
    let error = ran.left.as_ref().map(|(process, tick)| {
        LockstepError::Left {
            process: process.clone(),
            tick: *tick,
        }
        .to_string()
    });
    Ok(HostedRun {
        processes,
        elapsed_s: ran.wall_s,
        lockstep: LockstepReport {
            ticks: ran.ticks,
            simulated_s,
            wall_s: ran.wall_s,
            speedup: if ran.wall_s > 0.0 {
                simulated_s / ran.wall_s
            } else {
                0.0
            },
            stopped_early: ran.stopped_early,
            error,
            host: Some(figures),
        },
    })
}

fn figures(tasks: &[Box<dyn Hosted>], ran: &host::HostRun) -> HostFigures {
    let ticks = ran.ticks.max(1) as f64;
    let costs: Vec<TaskCost> = tasks
        .iter()
        .map(|t| {
            let p = t.cost();
            TaskCost {
                name: t.name().to_owned(),
                phase: format!("{:?}", t.phase()).to_lowercase(),
                mean_ns: t.cost_total_ns() as f64 / p.count.max(1) as f64,
                p50_ns: p.p50_ns,
                p99_ns: p.p99_ns,
                max_ns: p.max_ns,
            }
        })
        .collect();
    let means: Vec<f64> = costs.iter().map(|c| c.mean_ns).collect();
    let phases: Vec<Phase> = tasks.iter().map(|t| t.phase()).collect();
    let floor_ns = host::floor_ns(&means, &phases, FLOOR_CORES);
    let serial_ns: f64 = means.iter().sum();
    let tick_ns = ran.wall_s * 1e9 / ticks;
    HostFigures {
        tasks: costs,
        tick_ns,
        serial_ns,
        floor_ns,
        tick_over_floor: tick_ns / floor_ns.max(1.0),
        tick_over_serial: tick_ns / serial_ns.max(1.0),
    }
}
