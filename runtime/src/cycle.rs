//! The fixed-rate loop every tandem process runs: wait for the absolute deadline, run the step,
//! account time and allocations, publish status at ~10 Hz, stop on request.

use crate::alloc;
use crate::clock::Clock;
use crate::metrics::LoopMetrics;
use crate::pacer::{Pacer, Tick};
use crate::signals::Signals;

/// What the step sees of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// Cycle index from 0.
    pub index: u64,
    /// Wake-up time, ns (the clock's time base).
    pub now_ns: u64,
    /// Measured period, s.
    pub dt_s: f64,
    /// Deadlines skipped before this cycle.
    pub skipped: u64,
    /// A stop was requested: publish the safe output. The loop exits after
    /// [`SAFE_STOP_CYCLES`] such cycles.
    pub stopping: bool,
}

/// What the step asks the loop to do next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopControl {
    Continue,
    Stop,
}

/// Cycles after which allocations count (warm-up lets lazily initialised state settle).
pub const WARMUP_CYCLES: u64 = 100;

/// Cycles a process runs after a stop signal, publishing its safe output, before it exits.
pub const SAFE_STOP_CYCLES: u64 = 3;

/// Result of a loop run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopOutcome {
    pub cycles: u64,
    pub overruns: u64,
    /// tandem's allocations inside cycles after warm-up (must be 0).
    pub cycle_allocations: u64,
    /// iceoryx2's allocations inside cycles after warm-up (one per published sample in 0.10).
    pub transport_allocations: u64,
    /// True if a signal stopped the loop (rather than the step or the cycle limit).
    pub signalled: bool,
    /// Cycles run between noticing the stop signal and exiting (flagged `stopping`).
    pub stop_cycles: u64,
}

/// A process's work, driven by [`run_loop`]: the runtime owns the loop, the task its logic.
pub trait CycleTask {
    /// One cycle's work. Timed and allocation-checked: no allocation, no blocking, no I/O, no
    /// logging.
    fn step(&mut self, cycle: &Cycle, metrics: &mut LoopMetrics) -> LoopControl;
    /// Housekeeping outside the checked part, every [`CycleTask::housekeeping_every`] cycles
    /// (status publication, reload checks). Must not block.
    fn housekeeping(
        &mut self,
        _cycle: &Cycle,
        _metrics: &mut LoopMetrics,
        _overruns: u64,
    ) -> LoopControl {
        LoopControl::Continue
    }
    /// Cycles between housekeeping calls (100 = 10 Hz at 1 kHz).
    fn housekeeping_every(&self) -> u64 {
        100
    }
}

/// Runs `task` every period until it returns [`LoopControl::Stop`], `max_cycles` is reached, or a
/// stop signal arrives (checked at every cycle boundary; the loop then runs
/// [`SAFE_STOP_CYCLES`] more cycles flagged [`Cycle::stopping`] and exits).
pub fn run_loop<C: Clock, T: CycleTask>(
    clock: &mut C,
    pacer: &mut Pacer,
    metrics: &mut LoopMetrics,
    signals: &Signals,
    max_cycles: Option<u64>,
    task: &mut T,
) -> LoopOutcome {
    let mut run = LoopRun::new(task.housekeeping_every(), max_cycles);
    while run.goes_on(signals) {
        let tick = pacer.wait(clock);
        if clock.ended() {
            run.signalled = signals.stop_requested();
            break;
        }
        if !run.cycle(tick, clock, metrics, pacer.overruns, task) {
            break;
        }
    }
    run.outcome(pacer.overruns)
}

/// The state of one loop between its cycles: [`run_loop`] drives it from a clock; a host that
/// runs several processes' tasks in one thread ([`crate::host`]) drives one per task, cycle by
/// cycle, so both run a cycle the same way.
#[derive(Debug, Clone)]
pub struct LoopRun {
    every: u64,
    max_cycles: Option<u64>,
    signalled: bool,
    stop_cycles: u64,
    index: u64,
    cycle_allocations: u64,
    transport_allocations: u64,
}

impl LoopRun {
    /// A loop before its first cycle: housekeeping every `every` cycles, at most `max_cycles`.
    pub fn new(every: u64, max_cycles: Option<u64>) -> Self {
        Self {
            every,
            max_cycles,
            signalled: false,
            stop_cycles: 0,
            index: 0,
            cycle_allocations: 0,
            transport_allocations: 0,
        }
    }

    /// At a cycle boundary, before the wait: notes a stop signal; false once the loop is over
    /// (its safe-stop cycles run, or `max_cycles` reached).
    pub fn goes_on(&mut self, signals: &Signals) -> bool {
        if !self.signalled && signals.stop_requested() {
            self.signalled = true;
        }
        !(self.signalled && self.stop_cycles >= SAFE_STOP_CYCLES
            || self.max_cycles.is_some_and(|m| self.index >= m))
    }

    /// Runs one cycle woken by `tick`: the step (allocation-checked), then housekeeping when due.
    /// False when the task asked to stop. Allocations after [`WARMUP_CYCLES`] are counted as
    /// this loop's, step and housekeeping together.
    pub fn cycle<C: Clock, T: CycleTask>(
        &mut self,
        tick: Tick,
        clock: &C,
        metrics: &mut LoopMetrics,
        overruns: u64,
        task: &mut T,
    ) -> bool {
        let Tick {
            now_ns,
            deadline_ns,
            dt_s,
            skipped,
        } = tick;
        metrics.record_period_error(now_ns.saturating_sub(deadline_ns));
        let cycle = Cycle {
            index: self.index,
            now_ns,
            dt_s,
            skipped,
            stopping: self.signalled,
        };
        self.stop_cycles += u64::from(self.signalled);
        let counted = self.index >= WARMUP_CYCLES;
        let (a0, t0) = (
            alloc::in_cycle_allocations(),
            alloc::transport_allocations(),
        );
        alloc::set_in_cycle(true);
        let ctl = task.step(&cycle, metrics);
        alloc::set_in_cycle(false);
        metrics.record_compute(clock.now_ns().saturating_sub(now_ns));
        metrics.cycles += 1;
        self.index += 1;
        let goes_on = ctl == LoopControl::Continue
            && !(self.every > 0
                && self.index.is_multiple_of(self.every)
                && task.housekeeping(&cycle, metrics, overruns) == LoopControl::Stop);
        if counted {
            self.cycle_allocations += alloc::in_cycle_allocations() - a0;
            self.transport_allocations += alloc::transport_allocations() - t0;
        }
        goes_on
    }

    /// The run's outcome, `overruns` from its pacer.
    pub fn outcome(&self, overruns: u64) -> LoopOutcome {
        LoopOutcome {
            cycles: self.index,
            overruns,
            cycle_allocations: self.cycle_allocations,
            transport_allocations: self.transport_allocations,
            signalled: self.signalled,
            stop_cycles: self.stop_cycles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::ManualClock;

    /// Counts steps; requests a stop at step `stop_at` (as SIGTERM would).
    struct Task {
        signals: Signals,
        stop_at: u64,
        steps: u64,
        stopping_steps: u64,
    }

    impl CycleTask for Task {
        fn step(&mut self, c: &Cycle, _m: &mut LoopMetrics) -> LoopControl {
            self.steps += 1;
            self.stopping_steps += u64::from(c.stopping);
            if c.index + 1 == self.stop_at {
                self.signals.request_stop();
            }
            LoopControl::Continue
        }
    }

    #[test]
    fn a_stop_signal_runs_the_safe_stop_cycles_then_exits() {
        let signals = Signals::detached();
        let mut t = Task {
            signals: signals.clone(),
            stop_at: 10,
            steps: 0,
            stopping_steps: 0,
        };
        let mut clock = ManualClock::default();
        let mut pacer = Pacer::new(1_000_000, 0);
        let mut m = LoopMetrics::new();
        let o = run_loop(&mut clock, &mut pacer, &mut m, &signals, None, &mut t);
        assert!(o.signalled);
        assert_eq!(o.stop_cycles, SAFE_STOP_CYCLES);
        assert_eq!(t.stopping_steps, SAFE_STOP_CYCLES);
        assert_eq!(o.cycles, 10 + SAFE_STOP_CYCLES);
        // the cycle limit ends a run without a stop phase
        let mut t = Task {
            signals: Signals::detached(),
            stop_at: 0,
            steps: 0,
            stopping_steps: 0,
        };
        let o = run_loop(
            &mut clock,
            &mut pacer,
            &mut m,
            &Signals::detached(),
            Some(7),
            &mut t,
        );
        assert_eq!((o.cycles, t.stopping_steps), (7, 0));
    }
}
