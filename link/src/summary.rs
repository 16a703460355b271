//! `tandem-link`'s exit summary: per peer the clock offset, its bound and source, and the
//! network's round trip and one-way delays; per carried link its counts and network time; the
//! refused frames by kind.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A link endpoint's summary: `ProcessSummary<LinkSummary>`.
pub type Summary = tandem_runtime::ProcessSummary<LinkSummary>;

/// p50 / p99 / max of a latency, µs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub count: u64,
}

impl Latency {
    /// From a histogram of ns.
    pub fn of(h: &hdrhistogram::Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self::default();
        }
        Self {
            p50_us: h.value_at_quantile(0.5) as f64 * 1e-3,
            p99_us: h.value_at_quantile(0.99) as f64 * 1e-3,
            max_us: h.max() as f64 * 1e-3,
            count: h.len(),
        }
    }
}

/// One peer host at the end of the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PeerSummary {
    /// `connecting`, `syncing`, `up` or `lost` at the end.
    pub state: String,
    /// Peer clock − this host's clock, ms (0 when never known).
    pub offset_ms: f64,
    /// The true offset is within `offset_ms ± uncertainty_us`.
    pub uncertainty_us: f64,
    /// `exchange` (the fastest ping/pong) or `system` (both hosts' NTP/PTP clocks); empty when
    /// never known.
    pub source: String,
    /// Clock exchanges accepted and rejected, and clock steps detected.
    pub exchanges: u64,
    pub exchanges_rejected: u64,
    pub clock_steps: u64,
    /// Network round trip of the exchanges (the peer's hold time taken out).
    pub round_trip: Latency,
    /// One-way delays of the exchanges on the final offset: this host → peer, peer → this host.
    pub one_way_out: Latency,
    pub one_way_back: Latency,
}

/// One carried link at the end of the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CarriedSummary {
    /// `out` (this host's site sends it) or `in`.
    pub direction: String,
    pub peer: String,
    /// Samples taken from the site and queued for the network (`out`), or received from the
    /// network and published here (`in`).
    pub samples: u64,
    /// `out`: overwritten in the queue to the network before they were sent (keep-newest).
    pub dropped_queue: u64,
    /// `in`: publish failures here.
    pub publish_failures: u64,
    /// `in`: arrival − the sender's send time (both on this host's clock), µs.
    pub network: Latency,
}

/// The link kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LinkSummary {
    pub host: String,
    pub peers: BTreeMap<String, PeerSummary>,
    pub links: BTreeMap<String, CarriedSummary>,
    /// Refused frames by kind (`deployment`, `payload_type`, `wire_version`, …) and from hosts
    /// that are not configured peers (`unknown_peer`).
    pub refused: BTreeMap<String, u64>,
    /// Data frames dropped because the peer's clock offset was not known yet.
    pub unsynced: u64,
    /// Arrived samples overwritten before the loop published them.
    pub inbound_overwritten: u64,
    pub frames_sent: u64,
    pub send_errors: u64,
}

impl LinkSummary {
    /// All refused frames.
    pub fn refused_total(&self) -> u64 {
        self.refused.values().sum()
    }
}
