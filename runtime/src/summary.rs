//! The exit summary every process prints as one line on stdout, `TANDEM_SUMMARY {json}`, which
//! `tandem up` collects.

use crate::metrics::Percentiles;
use serde::{Deserialize, Serialize};

/// Marker that starts the summary line.
pub const SUMMARY_PREFIX: &str = "TANDEM_SUMMARY ";

/// What one process reports at exit.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ProcessSummary {
    pub process: String,
    pub cycles: u64,
    pub overruns: u64,
    pub samples_received: u64,
    pub samples_rejected: u64,
    pub watchdog_trips: u64,
    /// tandem's allocations inside cycles after warm-up (must be 0).
    pub cycle_allocations: u64,
    /// iceoryx2's allocations inside cycles after warm-up (one per published sample in 0.10).
    #[serde(default)]
    pub transport_allocations: u64,
    pub period_error_ns: PercentilesDe,
    pub compute_ns: PercentilesDe,
    pub input_age_ns: PercentilesDe,
    pub duration_s: f64,
    /// Process-specific figures (relay: per-direction delays; plant: door angle, collisions).
    #[serde(default)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// [`Percentiles`] in a deserializable form.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct PercentilesDe {
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
    pub count: u64,
}

impl From<Percentiles> for PercentilesDe {
    fn from(p: Percentiles) -> Self {
        Self {
            p50_ns: p.p50_ns,
            p99_ns: p.p99_ns,
            p999_ns: p.p999_ns,
            max_ns: p.max_ns,
            count: p.count,
        }
    }
}

impl ProcessSummary {
    /// The summary of a finished loop.
    pub fn from_loop(
        process: &str,
        outcome: &crate::cycle::LoopOutcome,
        metrics: &crate::metrics::LoopMetrics,
        duration_s: f64,
    ) -> Self {
        Self {
            process: process.to_owned(),
            cycles: outcome.cycles,
            overruns: outcome.overruns,
            samples_received: metrics.samples_received,
            samples_rejected: metrics.samples_rejected,
            watchdog_trips: metrics.watchdog_trips,
            cycle_allocations: outcome.cycle_allocations,
            transport_allocations: outcome.transport_allocations,
            period_error_ns: metrics.period_error().into(),
            compute_ns: metrics.compute().into(),
            input_age_ns: metrics.input_age().into(),
            duration_s,
            extra: Default::default(),
        }
    }
    /// Prints the summary line on stdout.
    pub fn print(&self) {
        match serde_json::to_string(self) {
            Ok(s) => println!("{SUMMARY_PREFIX}{s}"),
            Err(e) => eprintln!("cannot serialise summary: {e}"),
        }
    }
    /// Parses a summary line, if `line` is one.
    pub fn parse_line(line: &str) -> Option<Self> {
        serde_json::from_str(line.strip_prefix(SUMMARY_PREFIX)?).ok()
    }
}
