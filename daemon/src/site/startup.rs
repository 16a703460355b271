//! The site's start-up report: every endpoint and incoming link still silent
//! [`STARTUP_REPORT_S`] after the site's first cycle is named once in the log, by its field in
//! the deployment file (`device[2] "trainee-phantom"`, `link[4] "trainee-up"`) and with the
//! process that should be feeding it. A deployment started unit by unit (systemd in a lab) with
//! one process missing — e.g. three operator sites in the file but only two shims running —
//! then says which one, instead of a site that silently never activates. Nothing else changes:
//! the site's rules already keep the run from starting half-configured (a law runs only while
//! every endpoint it serves is announced and fresh; a controller sees a silent link as stale).
//!
//! Runs from `housekeeping` (outside the counted part of the cycle), at most once per process,
//! while the law it concerns is not running on the missing input.

/// Seconds after the first cycle at which silent inputs are reported.
pub const STARTUP_REPORT_S: f64 = 2.0;

/// What is silent at the report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Silent {
    /// `field` (`device[i] "name"` / `plant[i] "name"`), announced (a descriptor arrived) or not.
    Endpoint {
        field: String,
        announced: bool,
        feeder: String,
    },
    /// `field` (`link[i] "name"`), from site `from`.
    Link { field: String, from: String },
}

impl Silent {
    /// The log line, naming the field, what was expected and the process that should send it.
    pub fn message(&self, site: &str) -> String {
        match self {
            Silent::Endpoint {
                field,
                announced: false,
                feeder,
            } => format!(
                "{field}: not announced {STARTUP_REPORT_S} s after site {site} started (no \
                 descriptor): is `{feeder}` running? Until it is, the site's law stays inactive \
                 and every command is zero torque flagged SAFE_STATE"
            ),
            Silent::Endpoint { field, feeder, .. } => format!(
                "{field}: announced but no fresh state {STARTUP_REPORT_S} s after site {site} \
                 started: is `{feeder}` cycling? Until it is, the site's law stays inactive"
            ),
            Silent::Link { field, from } => format!(
                "{field}: no fresh packet from site {from} {STARTUP_REPORT_S} s after site {site} \
                 started: are `tandemd --site {from}` (its law active) and `tandem-relay` \
                 running? Until then the controller sees the link stale and holds"
            ),
        }
    }
}

/// The one-shot report's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StartupReport {
    done: bool,
}

impl StartupReport {
    /// Whether the report is due at `since_start_s` (true once).
    pub fn due(&mut self, since_start_s: f64) -> bool {
        if self.done || since_start_s < STARTUP_REPORT_S {
            return false;
        }
        self.done = true;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn due_once_after_the_delay_and_names_the_field() {
        let mut r = StartupReport::default();
        assert!(!r.due(1.0));
        assert!(r.due(2.5));
        assert!(!r.due(3.0));
        let m = Silent::Endpoint {
            field: "device[2] \"trainee-phantom\"".into(),
            announced: false,
            feeder: "tandem-shim --device trainee-phantom".into(),
        }
        .message("trainee");
        assert!(m.contains("device[2] \"trainee-phantom\"") && m.contains("tandem-shim"));
        let m = Silent::Link {
            field: "link[4] \"trainee-up\"".into(),
            from: "trainee".into(),
        }
        .message("ve");
        assert!(m.contains("link[4] \"trainee-up\"") && m.contains("--site trainee"));
    }
}
