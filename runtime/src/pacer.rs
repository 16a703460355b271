//! Absolute-deadline pacing of a fixed-rate loop.
//!
//! Deadlines are `start + k·period`; on the wall clock ([`Pacer::on_grid`]) `start` is a point
//! of the host's common grid — a multiple of the period of `CLOCK_MONOTONIC` plus the process's
//! phase offset — so every process of a host wakes in the stepped clock's order within each
//! period (see [`crate::lockstep::Phase::wall_offset_ns`]). If the loop wakes after one or more later deadlines have
//! already passed, those cycles are **skipped** (counted as overruns) and the next deadline is the
//! first one still in the future: the loop never bursts to catch up. The measured period (time
//! since the previous wake-up) is handed to the step so laws integrate with the real dt.

use crate::clock::Clock;

/// One wake-up of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Time of the wake-up, ns.
    pub now_ns: u64,
    /// Deadline this wake-up served, ns.
    pub deadline_ns: u64,
    /// Measured time since the previous wake-up, s (the nominal period on the first tick).
    pub dt_s: f64,
    /// Deadlines skipped before this one.
    pub skipped: u64,
}

/// Fixed-rate pacer with an explicit skip-on-overrun policy.
#[derive(Debug, Clone)]
pub struct Pacer {
    period_ns: u64,
    next_deadline_ns: u64,
    last_wake_ns: Option<u64>,
    /// Deadlines missed so far (cycles skipped).
    pub overruns: u64,
}

impl Pacer {
    /// A pacer whose first deadline is one period after `start_ns`.
    pub fn new(period_ns: u64, start_ns: u64) -> Self {
        let period_ns = period_ns.max(1);
        Self {
            period_ns,
            next_deadline_ns: start_ns + period_ns,
            last_wake_ns: None,
            overruns: 0,
        }
    }
    /// A pacer on the host's grid: its first deadline is the first instant after `start_ns`
    /// that is `offset_ns` past a multiple of the period (CLOCK_MONOTONIC is one clock for
    /// every process of the host, so their deadlines keep a fixed order). The skip-on-overrun
    /// rule keeps every later deadline on the same grid point of its period.
    pub fn on_grid(period_ns: u64, start_ns: u64, offset_ns: u64) -> Self {
        let period_ns = period_ns.max(1);
        let offset = offset_ns % period_ns;
        let mut first = (start_ns / period_ns) * period_ns + offset;
        while first <= start_ns {
            first += period_ns;
        }
        Self {
            period_ns,
            next_deadline_ns: first,
            last_wake_ns: None,
            overruns: 0,
        }
    }
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
    /// Sleeps to the next deadline and returns the tick.
    pub fn wait<C: Clock>(&mut self, clock: &mut C) -> Tick {
        let deadline = self.next_deadline_ns;
        clock.sleep_until(deadline);
        let now = clock.now_ns();
        self.after_wake(deadline, now)
    }
    /// Bookkeeping after waking at `now` for `deadline` (separate for tests).
    pub fn after_wake(&mut self, deadline: u64, now: u64) -> Tick {
        // deadlines in (deadline, now] are already missed: skip them
        let late_by = now.saturating_sub(deadline);
        let skipped = late_by / self.period_ns;
        self.overruns += skipped;
        self.next_deadline_ns = deadline + (skipped + 1) * self.period_ns;
        let dt_s = match self.last_wake_ns {
            Some(prev) => now.saturating_sub(prev) as f64 * 1e-9,
            None => self.period_ns as f64 * 1e-9,
        };
        self.last_wake_ns = Some(now);
        Tick {
            now_ns: now,
            deadline_ns: deadline,
            dt_s,
            skipped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::ManualClock;

    #[test]
    fn on_time_loop_never_skips() {
        let mut c = ManualClock { now_ns: 0 };
        let mut p = Pacer::new(1_000_000, 0);
        for k in 1..=100 {
            let t = p.wait(&mut c);
            assert_eq!(t.deadline_ns, k * 1_000_000);
            assert_eq!(t.skipped, 0);
        }
        assert_eq!(p.overruns, 0);
    }

    #[test]
    fn late_wake_skips_missed_deadlines_without_burst() {
        let mut p = Pacer::new(1_000_000, 0);
        let t = p.after_wake(1_000_000, 1_000_000);
        assert_eq!(t.skipped, 0);
        // wake 3.5 periods late: deadlines 2,3,4 ms are gone, next is 5 ms
        let t = p.after_wake(2_000_000, 5_500_000);
        assert_eq!(t.skipped, 3);
        assert_eq!(p.overruns, 3);
        assert!((t.dt_s - 4.5e-3).abs() < 1e-12);
        let mut c = ManualClock { now_ns: 5_500_000 };
        let t = p.wait(&mut c);
        assert_eq!(t.deadline_ns, 6_000_000);
        assert_eq!(t.skipped, 0);
    }

    #[test]
    fn slightly_late_is_not_an_overrun() {
        let mut p = Pacer::new(1_000_000, 0);
        let t = p.after_wake(1_000_000, 1_900_000);
        assert_eq!(t.skipped, 0);
        assert_eq!(p.overruns, 0);
    }

    #[test]
    fn grid_deadlines_sit_at_the_phase_offset_of_every_period() {
        // started anywhere, the first deadline is the next grid point after the start
        for (start, offset, first) in [
            (0, 0, 1_000_000),
            (1, 0, 1_000_000),
            (999_999, 120_000, 1_120_000),
            (1_119_999, 120_000, 1_120_000),
            (1_120_000, 120_000, 2_120_000),
            (5_400_000, 500_000, 5_500_000),
        ] {
            let p = Pacer::on_grid(1_000_000, start, offset);
            assert_eq!(p.next_deadline_ns, first, "start {start} offset {offset}");
        }
        // an overrun skips to the same grid point of a later period
        let mut p = Pacer::on_grid(1_000_000, 3_333_333, 120_000);
        let t = p.after_wake(4_120_000, 6_500_000);
        assert_eq!(t.skipped, 2);
        assert_eq!(p.next_deadline_ns % 1_000_000, 120_000);
        assert_eq!(p.next_deadline_ns, 7_120_000);
    }
}
