//! The exit summaries `tandem up` collects, typed by process kind: each kind's summary type
//! lives in that process's library, and this enum is only the dispatch on the binary that wrote
//! it. Serialised untagged, so `--json` shows each summary exactly as its process printed it.

use serde::Serialize;
use tandem_runtime::watchdog::LivenessCounts;
use tandem_runtime::ProcessSummary;

/// One process's exit summary.
// parsed once per process at exit, never in a cycle: the size difference costs nothing
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Summary {
    /// `tandemd --site NAME`.
    Site(tandem_daemon::summary::Summary),
    /// `tandem-plant`.
    Plant(tandem_plant::summary::Summary),
    /// `tandem-shim`.
    Shim(tandem_shim::summary::Summary),
    /// `tandem-relay`.
    Relay(tandem_relay::summary::Summary),
    /// `tandem-record`.
    Recorder(tandem_recorder::summary::Summary),
    /// `tandem-link`.
    Link(tandem_link::summary::Summary),
}

/// `$body` with `$s` bound to the summary, whatever its kind.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            Summary::Site($s) => $body,
            Summary::Plant($s) => $body,
            Summary::Shim($s) => $body,
            Summary::Relay($s) => $body,
            Summary::Recorder($s) => $body,
            Summary::Link($s) => $body,
        }
    };
}

impl Summary {
    /// Parses a summary line printed by the binary `bin` (`tandemd`, `tandem-plant`, …); `None`
    /// if the line is not a summary of that kind (or `bin` is not a tandem process).
    pub fn parse_line(bin: &str, line: &str) -> Option<Self> {
        Some(match bin {
            "tandemd" => Self::Site(ProcessSummary::parse_line(line)?),
            "tandem-plant" => Self::Plant(ProcessSummary::parse_line(line)?),
            "tandem-shim" => Self::Shim(ProcessSummary::parse_line(line)?),
            "tandem-relay" => Self::Relay(ProcessSummary::parse_line(line)?),
            "tandem-record" => Self::Recorder(ProcessSummary::parse_line(line)?),
            "tandem-link" => Self::Link(ProcessSummary::parse_line(line)?),
            _ => return None,
        })
    }

    /// The loop and runtime figures every kind has.
    pub fn loop_figures(&self) -> ProcessSummary {
        each!(self, s => s.loop_figures())
    }

    /// Start-up waits, faults, requested safe states and recoveries over every watchdog of the
    /// process (a site's inputs, a shim's or plant's command stream; none for relay, recorder).
    pub fn liveness(&self) -> LivenessCounts {
        let mut sum = LivenessCounts::default();
        match self {
            Self::Site(s) => {
                for w in s.extra.kind.watchdog.endpoints.values() {
                    sum += w.liveness;
                }
            }
            Self::Plant(s) => sum += s.extra.kind.plant.watchdog.liveness,
            Self::Shim(s) => sum += s.extra.kind.watchdog.liveness,
            Self::Relay(_) | Self::Recorder(_) | Self::Link(_) => {}
        }
        sum
    }

    pub fn relay(&self) -> Option<&tandem_relay::summary::Summary> {
        match self {
            Self::Relay(s) => Some(s),
            _ => None,
        }
    }

    pub fn link(&self) -> Option<&tandem_link::summary::Summary> {
        match self {
            Self::Link(s) => Some(s),
            _ => None,
        }
    }

    pub fn recorder(&self) -> Option<&tandem_recorder::summary::Summary> {
        match self {
            Self::Recorder(s) => Some(s),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_daemon::summary::{InputWatchdog, SiteSummary};

    #[test]
    fn a_line_parses_as_the_kind_of_its_binary_and_prints_back_unchanged() {
        let mut k = SiteSummary::default();
        let mut w = InputWatchdog::default();
        w.liveness.startup_waits = 1;
        w.liveness.faults = 2;
        w.liveness.recoveries = 2;
        k.watchdog.endpoints.insert("wmm".into(), w);
        k.watchdog.endpoints.insert("link_t1".into(), w);
        let s = ProcessSummary::<tandem_runtime::summary::NoExtra> {
            cycles: 5,
            ..Default::default()
        }
        .with_kind(k);
        let line = s.line().unwrap();
        let parsed = Summary::parse_line("tandemd", &line).unwrap();
        assert_eq!(parsed, Summary::Site(s.clone()));
        assert_eq!(
            serde_json::to_value(&parsed).unwrap(),
            serde_json::to_value(&s).unwrap()
        );
        assert_eq!(parsed.loop_figures().cycles, 5);
        let l = parsed.liveness();
        assert_eq!((l.startup_waits, l.faults, l.recoveries), (2, 4, 4));
        assert!(Summary::parse_line("cat", &line).is_none());
    }
}
