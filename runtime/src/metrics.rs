//! Per-process loop metrics: HDR histograms of period error, compute time and input age, plus
//! counters. Histograms are sized at construction; recording never allocates.

use hdrhistogram::Histogram;
use serde::Serialize;
use tandem_ipc::Status;

/// Percentiles of one histogram, ns.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Percentiles {
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
    pub count: u64,
}

pub(crate) fn histogram() -> Histogram<u64> {
    // 1 ns .. 100 s at 3 significant digits; fixed bounds, no auto-resize. These constant
    // arguments are valid, so construction cannot fail; abort rather than unwind if it ever did.
    Histogram::new_with_bounds(1, 100_000_000_000, 3).unwrap_or_else(|_| std::process::abort())
}

pub(crate) fn pct(h: &Histogram<u64>) -> Percentiles {
    Percentiles {
        p50_ns: h.value_at_quantile(0.5),
        p99_ns: h.value_at_quantile(0.99),
        p999_ns: h.value_at_quantile(0.999),
        max_ns: h.max(),
        count: h.len(),
    }
}

/// Loop metrics of one process.
pub struct LoopMetrics {
    period_err: Histogram<u64>,
    compute: Histogram<u64>,
    input_age: Histogram<u64>,
    loop_latency: Histogram<u64>,
    pub cycles: u64,
    pub samples_received: u64,
    pub samples_rejected: u64,
    pub watchdog_trips: u64,
}

impl Default for LoopMetrics {
    fn default() -> Self {
        Self::new()
    }
}

impl LoopMetrics {
    pub fn new() -> Self {
        Self {
            period_err: histogram(),
            compute: histogram(),
            input_age: histogram(),
            loop_latency: histogram(),
            cycles: 0,
            samples_received: 0,
            samples_rejected: 0,
            watchdog_trips: 0,
        }
    }
    /// Wake-up lateness: actual wake-up minus deadline.
    #[inline]
    pub fn record_period_error(&mut self, ns: u64) {
        self.period_err.saturating_record(ns.max(1));
    }
    #[inline]
    pub fn record_compute(&mut self, ns: u64) {
        self.compute.saturating_record(ns.max(1));
    }
    /// Age of an input at use (receiver's now minus sender's stamp).
    #[inline]
    pub fn record_input_age(&mut self, ns: u64) {
        self.input_age.saturating_record(ns.max(1));
    }
    /// Sensor-to-actuator latency of a local loop: from the stamp of the state a command was
    /// computed from to the moment this process applies the command.
    #[inline]
    pub fn record_loop_latency(&mut self, ns: u64) {
        self.loop_latency.saturating_record(ns.max(1));
    }
    /// A command applied at `now_ns`: its age, and the loop latency when it says how old the
    /// state it came from was.
    #[inline]
    pub fn record_command_applied(&mut self, now_ns: u64, c: &tandem_ipc::JointCommand) {
        let age = now_ns.saturating_sub(c.header.stamp_ns);
        self.record_input_age(age);
        if c.state_age_ns > 0 {
            self.record_loop_latency(age + u64::from(c.state_age_ns));
        }
    }
    pub fn period_error(&self) -> Percentiles {
        pct(&self.period_err)
    }
    pub fn compute(&self) -> Percentiles {
        pct(&self.compute)
    }
    pub fn input_age(&self) -> Percentiles {
        pct(&self.input_age)
    }
    pub fn loop_latency(&self) -> Percentiles {
        pct(&self.loop_latency)
    }
    /// Copies the figures into a status record (no allocation).
    pub fn fill_status(&self, s: &mut Status, overruns: u64) {
        let p = self.period_error();
        s.cycles = self.cycles;
        s.overruns = overruns;
        s.samples_received = self.samples_received;
        s.samples_rejected = self.samples_rejected;
        s.watchdog_trips = self.watchdog_trips;
        s.period_err_p50_ns = p.p50_ns;
        s.period_err_p99_ns = p.p99_ns;
        s.period_err_p999_ns = p.p999_ns;
        s.period_err_max_ns = p.max_ns;
        let c = self.compute();
        s.compute_p99_ns = c.p99_ns;
        s.compute_max_ns = c.max_ns;
        s.input_age_p99_ns = self.input_age().p99_ns;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_track_recorded_values() {
        let mut m = LoopMetrics::new();
        for v in 1..=1000u64 {
            m.record_period_error(v * 1000);
        }
        let p = m.period_error();
        assert_eq!(p.count, 1000);
        assert!((p.p50_ns as f64 - 500_000.0).abs() < 1000.0);
        assert!((p.p99_ns as f64 - 990_000.0).abs() < 2000.0);
        assert!(p.max_ns >= 999_000);
        m.record_period_error(u64::MAX); // saturates, no panic
    }
}
