//! The single-process host: every process of a stepped deployment run as a task of one process,
//! in one thread, tick by tick in the [`Phase`] order of the lockstep protocol.
//!
//! It is the multi-process lockstep ([`crate::lockstep`]) without its hand-shakes. Each process
//! kind is loaded and opened through its own [`Process`] hooks on a node of its own name, so the
//! same port code talks over the same iceoryx2 services; [`LoopRun`] runs each cycle exactly as
//! [`crate::cycle::run_loop`] does; each task's digest ([`digest::Slot`]), allocation counts and
//! summary are its own. Within a tick the tasks of one phase run one after the other. The
//! protocol forbids them to read each other's outputs, so that order changes nothing. A
//! deployment therefore gives the same digests hosted or as separate processes; the integration
//! tests hold both runs to that.
//!
//! What the host leaves out: the service thread (systemd notifications, SIGHUP reloads), the
//! RT set-up (a stepped run does not pace on the wall clock), and process isolation (a task
//! that panics ends the whole run). It is meant for sweeps and quick simulated runs; the
//! multi-process lockstep stays the reference.
//!
//! The host times every task's cycle on the wall clock ([`Hosted::cost`]). That time goes only
//! into the host's report, never into a task's clock or its published figures, so it leaves the
//! digests alone. It is the step cost that bounds how fast a tick can be.

use crate::clock::{monotonic_ns, ManualClock};
use crate::cycle::LoopRun;
use crate::digest;
use crate::error::Error;
use crate::lockstep::Phase;
use crate::metrics::{histogram, pct, LoopMetrics, Percentiles};
use crate::pacer::Pacer;
use crate::ports::Ports;
use crate::process::Process;
use crate::rt::RtReport;
use crate::signals::Signals;
use crate::summary::{capture, LockstepSummary, ProcessSummary};
use hdrhistogram::Histogram;

/// One process's task, opened in the host.
pub trait Hosted {
    /// The process's name (its node, and its summary's label).
    fn name(&self) -> &str;
    /// Its phase of a tick.
    fn phase(&self) -> Phase;
    /// Runs the task's cycle of the next tick. False when its loop ended on its own (the task
    /// asked to stop); it then runs no more cycles.
    fn tick(&mut self) -> bool;
    /// Wall time of its cycles so far, ns (step and housekeeping).
    fn cost(&self) -> Percentiles;
    /// Total wall time of its cycles so far, ns.
    fn cost_total_ns(&self) -> u64;
    /// Ends the task: its summary lines, as its process prints them, and its exit result.
    fn finish(self: Box<Self>) -> (Result<(), Error>, Vec<String>);
}

struct HostedProcess<P: Process> {
    name: String,
    phase: Phase,
    process: P,
    task: P::Task,
    run: LoopRun,
    pacer: Pacer,
    clock: ManualClock,
    metrics: LoopMetrics,
    signals: Signals,
    digest: digest::Slot,
    cost: Histogram<u64>,
    cost_total_ns: u64,
    ended: bool,
    // dropped last: the task's ports live on this node
    _ports: Ports,
}

/// Opens a loaded process as a hosted task: its node, its task's ports and state (the stages
/// *ports* and *task* of [`crate::process`]), then its start-up log line. Open the tasks in the
/// order the multi-process run starts them, so what they publish while they open reaches the
/// others the same way.
pub fn open<P: Process + 'static>(mut process: P) -> Result<Box<dyn Hosted>, Error> {
    let setup = process.setup().clone();
    let ports = Ports::open(&setup.dep.name, &setup.name)?;
    let task = process.open(&ports)?;
    process.running(&task, &RtReport::default());
    let every = crate::cycle::CycleTask::housekeeping_every(&task);
    Ok(Box::new(HostedProcess {
        name: setup.name.clone(),
        phase: setup.phase,
        process,
        task,
        run: LoopRun::new(every, None),
        pacer: Pacer::new(setup.dep.period_ns(), 0),
        clock: ManualClock::default(),
        metrics: LoopMetrics::new(),
        signals: Signals::detached(),
        digest: digest::Slot::default(),
        cost: histogram(),
        cost_total_ns: 0,
        ended: false,
        _ports: ports,
    }))
}

/// A process's command line (`argv[0]` first), parsed as its binary `binary` would.
pub fn parse<A: clap::Parser>(binary: &str, argv: &[String]) -> Result<A, Error> {
    A::try_parse_from(argv).map_err(|e| Error::from(format!("{binary}: {e}")))
}

/// [`open`] of the process `P` loaded from its command line ([`parse`], [`Process::load`]).
pub fn open_args<P: Process + 'static>(argv: &[String]) -> Result<Box<dyn Hosted>, Error> {
    open(P::load(parse(P::BINARY, argv)?)?)
}

impl<P: Process + 'static> Hosted for HostedProcess<P> {
    fn name(&self) -> &str {
        &self.name
    }
    fn phase(&self) -> Phase {
        self.phase
    }
    fn tick(&mut self) -> bool {
        if self.ended || !self.run.goes_on(&self.signals) {
            self.ended = true;
            return false;
        }
        // the manual clock jumps to the deadline: now = tick · period, as a stepped tick's
        let tick = self.pacer.wait(&mut self.clock);
        digest::swap(&mut self.digest);
        let t0 = monotonic_ns();
        let goes_on = self.run.cycle(
            tick,
            &self.clock,
            &mut self.metrics,
            self.pacer.overruns,
            &mut self.task,
        );
        let spent = monotonic_ns().saturating_sub(t0);
        digest::swap(&mut self.digest);
        self.cost.saturating_record(spent.max(1));
        self.cost_total_ns += spent;
        self.ended = !goes_on;
        goes_on
    }
    fn cost(&self) -> Percentiles {
        pct(&self.cost)
    }
    fn cost_total_ns(&self) -> u64 {
        self.cost_total_ns
    }
    fn finish(self: Box<Self>) -> (Result<(), Error>, Vec<String>) {
        let me = *self;
        let secs = me.clock.now_ns as f64 * 1e-9;
        let outcome = me.run.outcome(me.pacer.overruns);
        let mut s = ProcessSummary::from_loop(&me.name, &outcome, &me.metrics, secs);
        s.loop_cpu_s = me.cost_total_ns as f64 * 1e-9;
        s.extra.lockstep = Some(LockstepSummary {
            digest: digest::hex(me.digest.digest),
            published: me.digest.samples,
            ticks: outcome.cycles,
            simulated_s: secs,
        });
        let (process, task) = (me.process, me.task);
        let (result, lines) = capture(move || process.finish(task, Ok(s)));
        (result, lines)
    }
}

/// How a hosted run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct HostRun {
    /// Ticks every task finished.
    pub ticks: u64,
    /// Wall time of the ticks, s.
    pub wall_s: f64,
    /// `stop` ended the run before its tick count.
    pub stopped_early: bool,
    /// A task whose loop ended on its own, and after which tick.
    pub left: Option<(String, u64)>,
}

/// How often, in ticks, the host asks `stop` and runs `between`: well inside the 128 samples a
/// recorder's subscriber buffers ([`crate::ports::RECORDER_BUFFER`]), so an observer drained
/// there misses nothing.
pub const BETWEEN_EVERY: u64 = 32;

/// Runs `ticks` ticks (`None`: until `stop`) of every task: each tick runs the [`Phase::Io`]
/// tasks, then the [`Phase::Control`] ones, then [`Phase::Record`], each group in the order
/// given. Recording of the digests starts with the first tick. A task whose loop ends on its own
/// ends the run (as it fails a multi-process one). Every [`BETWEEN_EVERY`] ticks, and after the
/// last, it runs `between` (outside every task's cycle) and asks `stop`.
pub fn run(
    tasks: &mut [Box<dyn Hosted>],
    ticks: Option<u64>,
    stop: &dyn Fn() -> bool,
    between: &mut dyn FnMut(),
) -> HostRun {
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by_key(|&i| tasks[i].phase());
    digest::resume();
    let t0 = monotonic_ns();
    let mut done = 0u64;
    let mut stopped_early = false;
    let mut left = None;
    'run: while ticks.is_none_or(|n| done < n) {
        if done.is_multiple_of(BETWEEN_EVERY) {
            between();
            if stop() {
                stopped_early = true;
                break;
            }
        }
        for &i in &order {
            if !tasks[i].tick() {
                left = Some((tasks[i].name().to_owned(), done));
                break 'run;
            }
        }
        done += 1;
    }
    digest::stop();
    between();
    HostRun {
        ticks: done,
        wall_s: monotonic_ns().saturating_sub(t0) as f64 * 1e-9,
        stopped_early,
        left,
    }
}

/// The compute floor of a tick from the tasks' measured cycle costs, ns: per phase, the larger
/// of its longest task and half its total (the tasks of one phase may run in parallel on two
/// cores, so a phase lasts at least that long), summed over the phases (which run one after the
/// other). `mean_ns` holds each task's mean cycle cost, `phases` its phase.
pub fn floor_ns(mean_ns: &[f64], phases: &[Phase], cores: usize) -> f64 {
    let cores = cores.max(1) as f64;
    Phase::ALL
        .iter()
        .map(|ph| {
            let costs = mean_ns
                .iter()
                .zip(phases)
                .filter(|(_, p)| *p == ph)
                .map(|(c, _)| *c);
            let (sum, max) = costs.fold((0.0, 0.0_f64), |(s, m), c| (s + c, m.max(c)));
            max.max(sum / cores)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_counts_parallel_tasks_of_a_phase_once() {
        let ph = [
            Phase::Io,
            Phase::Io,
            Phase::Io,
            Phase::Control,
            Phase::Control,
        ];
        // io: max(10, 16/2) = 10; control: max(5, 9/2) = 5
        assert_eq!(floor_ns(&[10.0, 3.0, 3.0, 5.0, 4.0], &ph, 2), 15.0);
        // io: max(6, 18/2) = 9
        assert_eq!(floor_ns(&[6.0, 6.0, 6.0, 0.0, 0.0], &ph, 2), 9.0);
        // one core: everything in a row
        assert_eq!(floor_ns(&[6.0, 6.0, 6.0, 1.0, 1.0], &ph, 1), 20.0);
    }
}
