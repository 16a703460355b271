//! The exit summary every process prints as one line on stdout, `TANDEM_SUMMARY {json}`, which
//! `tandem up` collects.
//!
//! [`ProcessSummary<E>`] holds the loop figures every process has and, in `extra`, the runtime's
//! own figures ([`LockstepSummary`], [`ServiceSummary`]) next to the process kind's typed figures
//! `E`, flattened into the same JSON object: a plant's door angle is `extra.plant.door_angle_rad`,
//! a stepped run's digest `extra.lockstep.digest`. Each process kind defines its `E` in its own
//! library (`tandem_daemon::summary::SiteSummary`, `tandem_plant::summary::PlantSummary`,
//! `tandem_shim::summary::ShimSummary`, `tandem_relay::summary::RelaySummary`,
//! `tandem_recorder::summary::RecorderSummary`), so the writer and every reader share one type.

use crate::metrics::Percentiles;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Marker that starts the summary line.
pub const SUMMARY_PREFIX: &str = "TANDEM_SUMMARY ";

/// What one process reports at exit: the loop figures, and in `extra` the runtime's and the
/// process kind's figures `E`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ProcessSummary<E = NoExtra> {
    pub process: String,
    pub cycles: u64,
    pub overruns: u64,
    pub samples_received: u64,
    pub samples_rejected: u64,
    /// Every trip of the process's input and command watchdogs (start-up waits are not trips;
    /// the kind's figures split the trips into faults and requested safe states).
    pub watchdog_trips: u64,
    /// tandem's allocations inside cycles after warm-up (must be 0).
    pub cycle_allocations: u64,
    /// iceoryx2's allocations inside cycles after warm-up (one per published sample in 0.10).
    #[serde(default)]
    pub transport_allocations: u64,
    pub period_error_ns: PercentilesDe,
    pub compute_ns: PercentilesDe,
    pub input_age_ns: PercentilesDe,
    /// A device's or plant's sensor-to-actuator latency (state stamp to the command computed
    /// from it applied; count 0 for a process that applies no commands).
    #[serde(default)]
    pub loop_latency_ns: PercentilesDe,
    pub duration_s: f64,
    /// CPU time the loop thread used over the run, s (`CLOCK_THREAD_CPUTIME_ID`: its steps, its
    /// waits' system calls, its housekeeping); over `cycles` it is the CPU a cycle costs,
    /// whatever else shares the cores. Hosted: the wall time of the task's cycles.
    #[serde(default)]
    pub loop_cpu_s: f64,
    #[serde(default)]
    pub extra: Extra<E>,
}

/// The `extra` object of a summary: the runtime's figures and the process kind's `kind`
/// (its fields appear in the same JSON object).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Extra<E> {
    /// A stepped run's digest (`clock = "stepped"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lockstep: Option<LockstepSummary>,
    /// The service thread's figures (systemd notifications, reloads, the stop).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub service: Option<ServiceSummary>,
    /// The process kind's figures.
    #[serde(flatten)]
    pub kind: E,
}

/// No kind-specific figures: the summary as the runtime makes it, before the process adds its
/// own (and what a reader takes when it wants only the loop figures).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct NoExtra {}

/// What a stepped run published from its loop.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct LockstepSummary {
    /// FNV-1a digest of every payload published from the loop, hex.
    pub digest: String,
    /// Payloads published.
    pub published: u64,
    pub ticks: u64,
    pub simulated_s: f64,
}

/// The service thread's figures ([`crate::service`]).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct ServiceSummary {
    pub ready: bool,
    pub reloads: u64,
    pub reload_refusals: u64,
    pub stop: StopSummary,
    pub notify: NotifySummary,
}

/// The stop phase: cycles flagged stopping, and those of them in the safe output.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct StopSummary {
    pub cycles: u64,
    pub safe_cycles: u64,
}

/// What the service thread sent to systemd.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct NotifySummary {
    pub enabled: bool,
    pub ready_sent: bool,
    pub watchdogs: u64,
    pub statuses: u64,
    pub stopping_sent: bool,
    pub unhealthy_checks: u64,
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
            loop_latency_ns: metrics.loop_latency().into(),
            duration_s,
            loop_cpu_s: 0.0,
            extra: Extra::default(),
        }
    }
}

impl<E> ProcessSummary<E> {
    /// The loop and runtime figures alone (what every process kind has).
    pub fn loop_figures(&self) -> ProcessSummary {
        ProcessSummary {
            process: self.process.clone(),
            cycles: self.cycles,
            overruns: self.overruns,
            samples_received: self.samples_received,
            samples_rejected: self.samples_rejected,
            watchdog_trips: self.watchdog_trips,
            cycle_allocations: self.cycle_allocations,
            transport_allocations: self.transport_allocations,
            period_error_ns: self.period_error_ns,
            compute_ns: self.compute_ns,
            input_age_ns: self.input_age_ns,
            loop_latency_ns: self.loop_latency_ns,
            duration_s: self.duration_s,
            loop_cpu_s: self.loop_cpu_s,
            extra: Extra {
                lockstep: self.extra.lockstep.clone(),
                service: self.extra.service.clone(),
                kind: NoExtra {},
            },
        }
    }
    /// The same summary with the process kind's figures `kind`.
    pub fn with_kind<F>(self, kind: F) -> ProcessSummary<F> {
        ProcessSummary {
            process: self.process,
            cycles: self.cycles,
            overruns: self.overruns,
            samples_received: self.samples_received,
            samples_rejected: self.samples_rejected,
            watchdog_trips: self.watchdog_trips,
            cycle_allocations: self.cycle_allocations,
            transport_allocations: self.transport_allocations,
            period_error_ns: self.period_error_ns,
            compute_ns: self.compute_ns,
            input_age_ns: self.input_age_ns,
            loop_latency_ns: self.loop_latency_ns,
            duration_s: self.duration_s,
            loop_cpu_s: self.loop_cpu_s,
            extra: Extra {
                lockstep: self.extra.lockstep,
                service: self.extra.service,
                kind,
            },
        }
    }
}

impl<E: Serialize> ProcessSummary<E> {
    /// The summary line, `TANDEM_SUMMARY {json}`.
    pub fn line(&self) -> Result<String, serde_json::Error> {
        Ok(format!("{SUMMARY_PREFIX}{}", serde_json::to_string(self)?))
    }
    /// Prints the summary line on stdout (or hands it to [`capture`] when one runs on this
    /// thread).
    pub fn print(&self) {
        match self.line() {
            Ok(s) => {
                let taken = CAPTURED.with(|c| match c.borrow_mut().as_mut() {
                    Some(lines) => {
                        lines.push(s.clone());
                        true
                    }
                    None => false,
                });
                if !taken {
                    println!("{s}");
                }
            }
            Err(e) => eprintln!("cannot serialise summary: {e}"),
        }
    }
}

thread_local! {
    static CAPTURED: std::cell::RefCell<Option<Vec<String>>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with the summary lines it prints on this thread ([`ProcessSummary::print`]) taken
/// instead of printed: how a host that runs several processes in one ([`crate::host`]) gets
/// each one's summary, exactly as its own process would print it.
pub fn capture<R>(f: impl FnOnce() -> R) -> (R, Vec<String>) {
    let outer = CAPTURED.with(|c| c.borrow_mut().replace(Vec::new()));
    let r = f();
    let lines = CAPTURED.with(|c| std::mem::replace(&mut *c.borrow_mut(), outer));
    (r, lines.unwrap_or_default())
}

impl<E: DeserializeOwned + Default> ProcessSummary<E> {
    /// Parses a summary line, if `line` is one of this kind.
    pub fn parse_line(line: &str) -> Option<Self> {
        serde_json::from_str(line.strip_prefix(SUMMARY_PREFIX)?).ok()
    }
}

/// A typed summary's JSON round trip: serialises `s`, parses the line back, and returns the copy
/// (the summary types' unit tests assert it equals `s`).
pub fn round_trip<E: Serialize + DeserializeOwned + Default>(
    s: &ProcessSummary<E>,
) -> Result<ProcessSummary<E>, crate::Error> {
    let line = s.line()?;
    ProcessSummary::parse_line(&line).ok_or_else(|| format!("does not parse back: {line}").into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
    struct Kind {
        thing: u64,
        #[serde(flatten)]
        named: std::collections::BTreeMap<String, f64>,
    }

    fn sample() -> ProcessSummary {
        ProcessSummary {
            process: "p".into(),
            cycles: 1000,
            overruns: 2,
            watchdog_trips: 1,
            period_error_ns: PercentilesDe {
                p50_ns: 1,
                p99_ns: 2,
                p999_ns: 3,
                max_ns: 4,
                count: 5,
            },
            duration_s: 1.0,
            ..Default::default()
        }
    }

    #[test]
    fn runtime_figures_and_the_kind_share_extra() {
        let mut s = sample();
        s.extra.lockstep = Some(LockstepSummary {
            digest: "00ff".into(),
            published: 3,
            ticks: 1000,
            simulated_s: 1.0,
        });
        s.extra.service = Some(ServiceSummary {
            ready: true,
            reloads: 1,
            stop: StopSummary {
                cycles: 3,
                safe_cycles: 3,
            },
            ..Default::default()
        });
        let k = s.with_kind(Kind {
            thing: 7,
            named: [("t1".to_string(), 0.5)].into(),
        });
        let v: serde_json::Value = serde_json::to_value(&k).unwrap();
        assert_eq!(v["extra"]["thing"], 7);
        assert_eq!(v["extra"]["t1"], 0.5);
        assert_eq!(v["extra"]["lockstep"]["digest"], "00ff");
        assert_eq!(v["extra"]["service"]["stop"]["safe_cycles"], 3);
        assert_eq!(round_trip(&k).unwrap(), k);
    }

    #[test]
    fn a_wall_clock_summary_has_no_lockstep_and_parses_as_loop_figures_only() {
        let k = sample().with_kind(Kind::default());
        let line = k.line().unwrap();
        assert!(!line.contains("lockstep"), "{line}");
        let plain: ProcessSummary = ProcessSummary::parse_line(&line).unwrap();
        assert_eq!(plain.cycles, 1000);
        assert_eq!(round_trip(&k).unwrap(), k);
        assert!(ProcessSummary::<NoExtra>::parse_line("cycles 3").is_none());
    }
}
