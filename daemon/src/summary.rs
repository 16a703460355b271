//! A site's exit summary (`tandemd --site NAME`): its scheme and role, the law's and the teleop
//! link's activations, output conditioning, e-stop requests, and the watchdog of every input.

use crate::site::run::Site;
use crate::site::OutputCounters;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use tandem_runtime::watchdog::LivenessCounts;

/// A site's summary: `ProcessSummary<SiteSummary>`.
pub type Summary = tandem_runtime::ProcessSummary<SiteSummary>;

/// The site kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SiteSummary {
    pub scheme: String,
    pub role: String,
    pub outputs: OutputCounters,
    pub law_activations: u64,
    pub teleop_activations: u64,
    pub estop_requests: u64,
    pub watchdog: SiteWatchdog,
}

/// The input watchdogs of a site, keyed by endpoint (`primary`, `wmm`, …) and incoming link
/// (`link_t1`, …), and its own stalls.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SiteWatchdog {
    /// Cycle gaps longer than the shortest endpoint timeout (the law re-activates after each).
    pub stalls: u64,
    #[serde(flatten)]
    pub endpoints: BTreeMap<String, InputWatchdog>,
}

/// One input stream's watchdog ([`crate::site::InputTrack`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputWatchdog {
    pub received: u64,
    pub rejected: u64,
    /// Start-up wait, faults (fresh → stale) and recoveries.
    #[serde(flatten)]
    pub liveness: LivenessCounts,
    /// Largest age of the newest accepted sample when the input went stale, ns.
    pub detect_age_max_ns: u64,
    pub timeout_ns: u64,
    /// Samples missing between accepted ones.
    pub gaps: u64,
    /// Devices and plants: descriptors refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bad_descriptors: Option<u64>,
    /// Devices and plants: activations of the endpoint's component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activations: Option<u64>,
}

impl SiteSummary {
    /// The figures of `site` (running `scheme`) at the end of its run.
    pub fn of(site: &Site, scheme: &str) -> Self {
        Self {
            scheme: scheme.to_owned(),
            role: site.role.name.to_owned(),
            outputs: site.outputs,
            law_activations: site.law.activations,
            teleop_activations: site.teleop.activations,
            estop_requests: site.estop.requests,
            watchdog: site.watchdog_summary(),
        }
    }

    /// The watchdog of the incoming link `name` (`t1`, …).
    pub fn link(&self, name: &str) -> Option<&InputWatchdog> {
        self.watchdog.endpoints.get(&format!("link_{name}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_runtime::summary::{round_trip, NoExtra};
    use tandem_runtime::ProcessSummary;

    #[test]
    fn site_summary_round_trips_with_its_json_keys() {
        let mut k = SiteSummary {
            scheme: "seed000".into(),
            role: "robot".into(),
            law_activations: 2,
            ..Default::default()
        };
        k.outputs.sent_safe = 3;
        k.watchdog.stalls = 1;
        let mut wmm = InputWatchdog {
            timeout_ns: 4_000_000,
            activations: Some(1),
            ..Default::default()
        };
        wmm.liveness.startup_waits = 1;
        wmm.liveness.startup_wait_ns = Some(2_000_000);
        k.watchdog.endpoints.insert("wmm".into(), wmm);
        let mut t1 = InputWatchdog::default();
        t1.liveness.faults = 2;
        t1.liveness.recoveries = 2;
        k.watchdog.endpoints.insert("link_t1".into(), t1);
        let s = ProcessSummary::<NoExtra>::default().with_kind(k);
        assert_eq!(round_trip(&s).unwrap(), s);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["extra"]["outputs"]["sent_safe"], 3);
        assert_eq!(v["extra"]["watchdog"]["stalls"], 1);
        assert_eq!(v["extra"]["watchdog"]["wmm"]["timeout_ns"], 4_000_000);
        assert_eq!(v["extra"]["watchdog"]["wmm"]["startup_wait_ns"], 2_000_000);
        assert_eq!(v["extra"]["watchdog"]["link_t1"]["recoveries"], 2);
        assert!(v["extra"]["watchdog"]["link_t1"]
            .get("activations")
            .is_none());
        assert_eq!(s.extra.kind.link("t1").map(|w| w.liveness.faults), Some(2));
    }
}
