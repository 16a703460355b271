//! The relay's exit summary: one entry per hop keyed by its link name (`t1`, `t2` in a two-site
//! file), beside `runtime_changes`. A link named like a process-level key (`runtime_changes`,
//! `service`, `lockstep`) is keyed `link/<name>` instead ([`link_key`]).

use crate::run::Hop;
use crate::RelayConfig;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A relay's summary: `ProcessSummary<RelaySummary>`.
pub type Summary = tandem_runtime::ProcessSummary<RelaySummary>;

/// Summary keys of the relay process itself.
pub const PROCESS_KEYS: [&str; 3] = ["runtime_changes", "service", "lockstep"];

/// The relay kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RelaySummary {
    /// Accepted runtime changes and reloads.
    pub runtime_changes: u64,
    /// Every hop by [`link_key`].
    #[serde(flatten)]
    pub links: BTreeMap<String, HopSummary>,
}

/// One hop at the end of the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct HopSummary {
    /// The delay the run started with, ms.
    pub configured_delay_ms: f64,
    /// The delay after runtime changes, ms.
    pub final_delay_ms: f64,
    /// Release − sender stamp, ms.
    pub measured_delay_ms: MeasuredDelay,
    /// Delivery − intended release (the relay's own latency), ms.
    pub relay_lateness_ms: Lateness,
    pub received: u64,
    pub delivered: u64,
    pub dropped_loss: u64,
    pub dropped_rate: u64,
    pub dropped_overflow: u64,
    pub duplicated: u64,
    pub corrupted: u64,
    pub reordered: u64,
    pub max_queue_depth: u64,
    pub publish_failures: u64,
}

/// Measured delay figures, ms.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MeasuredDelay {
    pub p50: f64,
    pub p99: f64,
    pub min: f64,
    pub max: f64,
    pub count: u64,
}

/// The relay's lateness figures, ms.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Lateness {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

/// The summary key of link `name`: the name, or `link/<name>` if it is a process-level key.
pub fn link_key(name: &str) -> String {
    if PROCESS_KEYS.contains(&name) {
        format!("link/{name}")
    } else {
        name.to_owned()
    }
}

impl HopSummary {
    /// The figures of `h`, which started with `configured_ms` and ends with `final_ms`.
    pub fn of(h: &Hop, configured_ms: f64, final_ms: f64) -> Self {
        let st = h.link.stats();
        let m = h.measured.summary();
        let l = h.lateness.summary();
        Self {
            configured_delay_ms: configured_ms,
            final_delay_ms: final_ms,
            measured_delay_ms: MeasuredDelay {
                p50: m.p50_ms,
                p99: m.p99_ms,
                min: m.min_ms,
                max: m.max_ms,
                count: m.count,
            },
            relay_lateness_ms: Lateness {
                p50: l.p50_ms,
                p99: l.p99_ms,
                max: l.max_ms,
            },
            received: st.received,
            delivered: st.delivered,
            dropped_loss: st.dropped_loss,
            dropped_rate: st.dropped_rate,
            dropped_overflow: st.dropped_overflow,
            duplicated: st.duplicated,
            corrupted: st.corrupted,
            reordered: st.reordered,
            max_queue_depth: st.max_queue_depth as u64,
            publish_failures: h.publish_failures,
        }
    }
}

impl RelaySummary {
    /// The figures of `hops` (in the order of the configs' links), which started with `start`
    /// and run `now`; `changes` counts accepted runtime changes and reloads.
    pub fn of(hops: &[Hop], start: &RelayConfig, now: &RelayConfig, changes: u64) -> Self {
        let mut links = BTreeMap::new();
        for ((h, s), n) in hops.iter().zip(&start.links).zip(&now.links) {
            let key = link_key(&h.name);
            if key != h.name {
                tracing::warn!(
                    "link {}: its summary entry is keyed {key} (the name is a process-level key)",
                    h.name
                );
            }
            links.insert(key, HopSummary::of(h, s.cfg.delay_ms, n.cfg.delay_ms));
        }
        Self {
            runtime_changes: changes,
            links,
        }
    }

    /// The hop of link `name`.
    pub fn link(&self, name: &str) -> Option<&HopSummary> {
        self.links.get(&link_key(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_runtime::summary::{round_trip, NoExtra};
    use tandem_runtime::ProcessSummary;

    #[test]
    fn relay_summary_round_trips_with_links_keyed_by_name() {
        let mut k = RelaySummary {
            runtime_changes: 1,
            ..Default::default()
        };
        let hop = HopSummary {
            configured_delay_ms: 50.0,
            final_delay_ms: 60.0,
            delivered: 990,
            measured_delay_ms: MeasuredDelay {
                p50: 50.2,
                count: 990,
                ..Default::default()
            },
            ..Default::default()
        };
        k.links.insert(link_key("t1"), hop);
        k.links.insert(link_key("service"), hop);
        let mut s = ProcessSummary::<NoExtra>::default().with_kind(k);
        s.extra.service = Some(Default::default());
        assert_eq!(round_trip(&s).unwrap(), s);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["extra"]["t1"]["measured_delay_ms"]["p50"], 50.2);
        assert_eq!(v["extra"]["link/service"]["final_delay_ms"], 60.0);
        assert_eq!(v["extra"]["runtime_changes"], 1);
        assert_eq!(s.extra.kind.link("service").map(|h| h.delivered), Some(990));
    }
}
