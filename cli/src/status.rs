//! `tandem status`: a live view of a running deployment, from the status service every process
//! publishes at ~10 Hz.

use serde::Serialize;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tandem_ipc::{read_name, Status};
use tandem_runtime::ports::{drain, ChannelKind, Ports};

/// One process's latest status.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessStatus {
    pub process: String,
    pub lifecycle: u32,
    pub safe_state: bool,
    pub estop: bool,
    pub cycles: u64,
    pub overruns: u64,
    pub samples_received: u64,
    pub samples_rejected: u64,
    pub watchdog_trips: u64,
    pub period_err_p50_us: f64,
    pub period_err_p99_us: f64,
    pub period_err_p999_us: f64,
    pub period_err_max_us: f64,
    pub compute_p99_us: f64,
    pub input_age_p99_ms: f64,
    pub extra: [f64; 8],
}

fn from_record(s: &Status) -> ProcessStatus {
    ProcessStatus {
        process: read_name(&s.process),
        lifecycle: s.lifecycle,
        safe_state: s.state_flags & tandem_ipc::flags::SAFE_STATE != 0,
        estop: s.state_flags & tandem_ipc::flags::ESTOP != 0,
        cycles: s.cycles,
        overruns: s.overruns,
        samples_received: s.samples_received,
        samples_rejected: s.samples_rejected,
        watchdog_trips: s.watchdog_trips,
        period_err_p50_us: s.period_err_p50_ns as f64 * 1e-3,
        period_err_p99_us: s.period_err_p99_ns as f64 * 1e-3,
        period_err_p999_us: s.period_err_p999_ns as f64 * 1e-3,
        period_err_max_us: s.period_err_max_ns as f64 * 1e-3,
        compute_p99_us: s.compute_p99_ns as f64 * 1e-3,
        input_age_p99_ms: s.input_age_p99_ns as f64 * 1e-6,
        extra: s.extra,
    }
}

/// Collects status records for `window`, keeping the newest per process.
pub fn snapshot(
    deployment: &str,
    window: Duration,
) -> Result<Vec<ProcessStatus>, tandem_runtime::Error> {
    let ports = Ports::open(deployment, &format!("tandem-status-{}", std::process::id()))?;
    let sub = ports.subscriber::<Status>(&ports.names.status()?, ChannelKind::Shared)?;
    let mut latest: BTreeMap<String, ProcessStatus> = BTreeMap::new();
    let t = Instant::now();
    while t.elapsed() < window {
        drain(&sub, |s| {
            if s.header.is_valid() {
                let p = from_record(s);
                latest.insert(p.process.clone(), p);
            }
        });
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(latest.into_values().collect())
}

/// A table of the snapshot.
pub fn render(v: &[ProcessStatus]) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "{:<22} {:>6} {:>9} {:>8} {:>9} {:>8} {:>6} {:>9} {:>9} {:>9}\n",
        "process",
        "state",
        "cycles",
        "overruns",
        "received",
        "rejected",
        "trips",
        "p99 µs",
        "p99.9 µs",
        "max µs"
    );
    for p in v {
        let state = if p.estop {
            "ESTOP"
        } else if p.safe_state {
            "SAFE"
        } else {
            match p.lifecycle {
                tandem_ipc::lifecycle::ACTIVE => "active",
                tandem_ipc::lifecycle::INACTIVE => "inact",
                _ => "-",
            }
        };
        let _ = writeln!(
            s,
            "{:<22} {:>6} {:>9} {:>8} {:>9} {:>8} {:>6} {:>9.0} {:>9.0} {:>9.0}",
            p.process,
            state,
            p.cycles,
            p.overruns,
            p.samples_received,
            p.samples_rejected,
            p.watchdog_trips,
            p.period_err_p99_us,
            p.period_err_p999_us,
            p.period_err_max_us
        );
    }
    if v.is_empty() {
        s.push_str("(no process of this deployment is publishing status)\n");
    }
    s
}
