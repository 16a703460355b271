//! `tandem status`: a live view of a running deployment, from the status service every process
//! publishes at ~10 Hz. `--watch` keeps one subscriber open ([`Watch`]) and redraws a table
//! with each process's measured rate, overruns and faults, the processes that went silent, and
//! the relay's measured link delays.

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
    /// `tandem-link`'s record read out: the link's state and clock (see [`LinkView`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkView>,
    /// The sender's stamp of this record, ns.
    #[serde(skip)]
    pub stamp_ns: u64,
}

/// The inter-host link as `tandem-link` reports it (its first peer; `extra[]` of its record).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkView {
    /// `connecting`, `syncing`, `up` or `lost`.
    pub state: &'static str,
    /// Peer clock − this host's clock, ms, and the bound on its error, µs.
    pub offset_ms: f64,
    pub uncertainty_us: f64,
    /// One-way delays of the fastest clock exchange: this host → peer and back, µs.
    pub delay_out_us: f64,
    pub delay_back_us: f64,
    pub sent: u64,
    pub received: u64,
    pub refused: u64,
}

impl LinkView {
    fn of(x: &[f64; 8]) -> Self {
        Self {
            state: tandem_link::net::State::of_code(x[0]).map_or("?", |s| s.name()),
            offset_ms: x[1],
            uncertainty_us: x[2],
            delay_out_us: x[3],
            delay_back_us: x[4],
            sent: x[5] as u64,
            received: x[6] as u64,
            refused: x[7] as u64,
        }
    }

    /// One line: `link up: peer clock +1000000.000 ms ± 51 µs; one-way 82 / 76 µs; …`.
    pub fn line(&self) -> String {
        format!(
            "link {}: peer clock {:+.3} ms ± {:.0} µs; one-way {:.0} µs out, {:.0} µs back; \
             {} sent, {} received, {} refused",
            self.state,
            self.offset_ms,
            self.uncertainty_us,
            self.delay_out_us,
            self.delay_back_us,
            self.sent,
            self.received,
            self.refused
        )
    }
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
        link: (read_name(&s.process) == "tandem-link").then(|| LinkView::of(&s.extra)),
        stamp_ns: s.header.stamp_ns,
    }
}

/// Collects status records for `window`, keeping the newest per process.
pub fn snapshot(
    deployment: &str,
    window: Duration,
) -> Result<Vec<ProcessStatus>, tandem_runtime::Error> {
    let mut w = Watch::open(deployment)?;
    let t = Instant::now();
    while t.elapsed() < window {
        w.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(w.latest().cloned().collect())
}

/// A process seen by a [`Watch`].
#[derive(Debug, Clone)]
pub struct Seen {
    pub status: ProcessStatus,
    /// When its newest record arrived here.
    pub at: Instant,
    /// Cycles per second between its two newest records.
    pub rate_hz: Option<f64>,
}

/// A status subscriber kept open across refreshes.
pub struct Watch {
    // the node must outlive the subscriber
    sub: tandem_runtime::ports::Sub<Status>,
    _ports: Ports,
    seen: BTreeMap<String, Seen>,
}

/// A process whose newest record is older than this is shown as silent.
pub const SILENT_AFTER: Duration = Duration::from_secs(1);

impl Watch {
    pub fn open(deployment: &str) -> Result<Self, tandem_runtime::Error> {
        let ports = Ports::open(deployment, &format!("tandem-status-{}", std::process::id()))?;
        let sub = ports.subscriber::<Status>(&ports.names.status()?, ChannelKind::Shared)?;
        Ok(Self {
            sub,
            _ports: ports,
            seen: BTreeMap::new(),
        })
    }

    /// Takes every record that arrived; returns how many.
    pub fn poll(&mut self) -> u64 {
        let seen = &mut self.seen;
        drain(&self.sub, |s| {
            if !s.header.is_valid() {
                return;
            }
            let p = from_record(s);
            let now = Instant::now();
            match seen.get_mut(&p.process) {
                Some(e) if p.stamp_ns > e.status.stamp_ns => {
                    let dt = (p.stamp_ns - e.status.stamp_ns) as f64 * 1e-9;
                    // a restarted process counts from 0 again: no rate from that pair
                    e.rate_hz = (p.cycles >= e.status.cycles)
                        .then(|| (p.cycles - e.status.cycles) as f64 / dt);
                    e.status = p;
                    e.at = now;
                }
                Some(_) => {}
                None => {
                    seen.insert(
                        p.process.clone(),
                        Seen {
                            status: p,
                            at: now,
                            rate_hz: None,
                        },
                    );
                }
            }
        })
    }

    /// The newest record of every process seen, by name.
    pub fn latest(&self) -> impl Iterator<Item = &ProcessStatus> {
        self.seen.values().map(|s| &s.status)
    }

    /// Every process seen, by name.
    pub fn seen(&self) -> &BTreeMap<String, Seen> {
        &self.seen
    }
}

fn state_label(p: &ProcessStatus) -> &'static str {
    if p.estop {
        "ESTOP"
    } else if p.safe_state {
        "SAFE"
    } else {
        match p.lifecycle {
            tandem_ipc::lifecycle::ACTIVE => "active",
            tandem_ipc::lifecycle::INACTIVE => "inact",
            _ => "-",
        }
    }
}

/// The `--watch` screen: per process its state, measured rate, overruns, faults (watchdog
/// trips), rejected samples and period error; a process silent for [`SILENT_AFTER`] is marked
/// so (killed, stalled or stopped); then the relay's measured link delays.
pub fn render_watch(deployment: &str, w: &Watch, now: Instant) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "deployment {deployment}: {} processes (Ctrl-C to quit)\n\n{:<30} {:>7} {:>8} {:>10} {:>8} {:>6} {:>8} {:>8}\n",
        w.seen.len(),
        "process",
        "state",
        "rate Hz",
        "cycles",
        "overruns",
        "faults",
        "rejected",
        "p99 µs"
    );
    for (name, e) in &w.seen {
        let p = &e.status;
        let age = now.saturating_duration_since(e.at);
        let state = if age > SILENT_AFTER {
            "SILENT"
        } else {
            state_label(p)
        };
        let rate = match e.rate_hz {
            Some(r) if age <= SILENT_AFTER => format!("{r:.0}"),
            _ => "-".into(),
        };
        let _ = write!(
            s,
            "{name:<30} {state:>7} {rate:>8} {:>10} {:>8} {:>6} {:>8} {:>8.0}",
            p.cycles, p.overruns, p.watchdog_trips, p.samples_rejected, p.period_err_p99_us,
        );
        if age > SILENT_AFTER {
            let _ = write!(s, "   (no status for {:.1} s)", age.as_secs_f64());
        }
        s.push('\n');
    }
    if w.seen.is_empty() {
        s.push_str("(no process of this deployment is publishing status)\n");
    }
    if let Some(l) = w
        .seen
        .get("tandem-link")
        .and_then(|e| e.status.link.as_ref())
    {
        let _ = writeln!(s, "\n{}", l.line());
    }
    if let Some(r) = w.seen.get("tandem-relay") {
        // the relay's status: extra[0..2] measured p50 of links 0 and 1, extra[2..4] queues
        let x = r.status.extra;
        s.push_str("\nlinks (relay, measured one-way delay p50):\n");
        for i in 0..2 {
            if x[i] > 0.0 || x[i + 2] > 0.0 {
                let _ = writeln!(
                    s,
                    "  link[{i}]  {:>8.2} ms   queue {:>5.0} samples",
                    x[i],
                    x[i + 2]
                );
            }
        }
    }
    s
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
        let state = state_label(p);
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
    for l in v.iter().filter_map(|p| p.link.as_ref()) {
        let _ = writeln!(s, "\n{}", l.line());
    }
    s
}

#[cfg(test)]
mod link_tests {
    use super::*;

    #[test]
    fn the_link_record_reads_out() {
        let v = LinkView::of(&[2.0, 1.0e6, 51.2, 82.0, 76.0, 1500.0, 1499.0, 3.0]);
        assert_eq!(v.state, "up");
        assert_eq!((v.sent, v.received, v.refused), (1500, 1499, 3));
        let line = v.line();
        assert!(
            line.starts_with("link up: peer clock +1000000.000 ms ± 51 µs"),
            "{line}"
        );
        assert!(line.contains("82 µs out, 76 µs back"), "{line}");
        assert_eq!(LinkView::of(&[3.0; 8]).state, "lost");
        assert_eq!(LinkView::of(&[9.0; 8]).state, "?");
    }
}
