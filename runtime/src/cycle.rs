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
}

/// What the step asks the loop to do next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopControl {
    Continue,
    Stop,
}

/// Cycles after which allocations count (warm-up lets lazily initialised state settle).
pub const WARMUP_CYCLES: u64 = 100;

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
/// stop signal arrives (checked at every cycle boundary).
pub fn run_loop<C: Clock, T: CycleTask>(
    clock: &mut C,
    pacer: &mut Pacer,
    metrics: &mut LoopMetrics,
    signals: &Signals,
    max_cycles: Option<u64>,
    task: &mut T,
) -> LoopOutcome {
    let every = task.housekeeping_every();
    let mut allocs_at_warmup = None;
    let mut signalled = false;
    let mut index = 0u64;
    loop {
        if signals.stop_requested() {
            signalled = true;
            break;
        }
        if max_cycles.is_some_and(|m| index >= m) {
            break;
        }
        let Tick {
            now_ns,
            deadline_ns,
            dt_s,
            skipped,
        } = pacer.wait(clock);
        metrics.record_period_error(now_ns.saturating_sub(deadline_ns));
        let cycle = Cycle {
            index,
            now_ns,
            dt_s,
            skipped,
        };
        if index == WARMUP_CYCLES {
            allocs_at_warmup = Some((
                alloc::in_cycle_allocations(),
                alloc::transport_allocations(),
            ));
        }
        alloc::set_in_cycle(true);
        let ctl = task.step(&cycle, metrics);
        alloc::set_in_cycle(false);
        metrics.record_compute(clock.now_ns().saturating_sub(now_ns));
        metrics.cycles += 1;
        index += 1;
        if ctl == LoopControl::Stop {
            break;
        }
        if every > 0
            && index.is_multiple_of(every)
            && task.housekeeping(&cycle, metrics, pacer.overruns) == LoopControl::Stop
        {
            break;
        }
    }
    let (cycle_allocations, transport_allocations) = allocs_at_warmup.map_or((0, 0), |(a, t)| {
        (
            alloc::in_cycle_allocations() - a,
            alloc::transport_allocations() - t,
        )
    });
    LoopOutcome {
        cycles: index,
        overruns: pacer.overruns,
        cycle_allocations,
        transport_allocations,
        signalled,
    }
}
