//! The shim's exit summary: its command watchdog (`extra.watchdog`) and its counters
//! (`extra.shim`).

use crate::shim::{Shim, ShimCounters};
use crate::Driver;
use serde::{Deserialize, Serialize};
use tandem_runtime::watchdog::CommandWatchdogSummary;

/// A shim's summary: `ProcessSummary<ShimSummary>`.
pub type Summary = tandem_runtime::ProcessSummary<ShimSummary>;

/// The shim kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ShimSummary {
    pub watchdog: CommandWatchdogSummary,
    pub shim: ShimFigures,
}

/// The driver and the shim's counters.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShimFigures {
    /// The driver kind (`phantom`, `quanser`, `plugin`, …).
    pub driver: String,
    #[serde(flatten)]
    pub counters: ShimCounters,
}

impl ShimSummary {
    /// The figures of `shim` at the end of its run; `driver` names its driver kind.
    pub fn of<D: Driver>(shim: &Shim<D>, driver: &str) -> Self {
        Self {
            watchdog: shim
                .input
                .watchdog
                .summary(shim.input.resume_torque_ratio_max),
            shim: ShimFigures {
                driver: driver.to_owned(),
                counters: shim.counters,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_runtime::summary::{round_trip, NoExtra};
    use tandem_runtime::ProcessSummary;

    #[test]
    fn shim_summary_round_trips_with_its_json_keys() {
        let mut k = ShimSummary::default();
        k.shim.driver = "phantom".into();
        k.shim.counters.commands_applied = 900;
        k.watchdog.liveness.faults = 1;
        k.watchdog.resume_torque_ratio_max = 0.25;
        let s = ProcessSummary::<NoExtra>::default().with_kind(k);
        assert_eq!(round_trip(&s).unwrap(), s);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["extra"]["shim"]["driver"], "phantom");
        assert_eq!(v["extra"]["shim"]["commands_applied"], 900);
        assert_eq!(v["extra"]["watchdog"]["faults"], 1);
        assert_eq!(v["extra"]["watchdog"]["resume_torque_ratio_max"], 0.25);
    }
}
