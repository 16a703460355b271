//! Logging through `tracing`: to the systemd journal (structured fields, `SYSLOG_IDENTIFIER` =
//! the process name) when the process runs as a service whose stderr is the journal
//! (`JOURNAL_STREAM` set) and the journal socket exists; plain text on stderr otherwise.
//! `TANDEM_LOG=journald` or `TANDEM_LOG=plain` overrides the choice. Never called from inside a
//! cycle: the loop thread logs only before and after the loop, the service thread the rest.
//!
//! Decision: the socket existing alone does not send logs to the journal, so `tandem up` in a
//! terminal on a systemd machine keeps its messages on the terminal.

use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

/// The journal's native socket.
pub const JOURNAL_SOCKET: &str = "/run/systemd/journal/socket";

/// Where log records go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sink {
    Journald,
    Plain,
}

/// Picks the sink from `JOURNAL_STREAM`, `TANDEM_LOG` and whether the journal socket exists.
pub fn choose(journal_stream: Option<&str>, tandem_log: Option<&str>, socket: bool) -> Sink {
    let wanted = match tandem_log {
        Some("plain") => false,
        Some("journald") => true,
        _ => journal_stream.is_some_and(|s| !s.is_empty()),
    };
    if wanted && socket {
        Sink::Journald
    } else {
        Sink::Plain
    }
}

/// Installs the subscriber; `RUST_LOG` overrides the default `info`.
pub fn init(process: &str) {
    let filter = || {
        tracing_subscriber::EnvFilter::try_from_default_env()
            .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"))
    };
    let sink = choose(
        std::env::var("JOURNAL_STREAM").ok().as_deref(),
        std::env::var("TANDEM_LOG").ok().as_deref(),
        std::path::Path::new(JOURNAL_SOCKET).exists(),
    );
    if sink == Sink::Journald {
        if let Ok(layer) = tracing_journald::layer() {
            let layer = layer.with_syslog_identifier(process.to_owned());
            if tracing_subscriber::registry()
                .with(filter())
                .with(layer)
                .try_init()
                .is_ok()
            {
                tracing::debug!(process, "logging to the journal");
                return;
            }
        }
    }
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter())
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    tracing::debug!(process, "logging initialised");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn journald_only_for_services_with_a_journal() {
        assert_eq!(choose(Some("8:1234"), None, true), Sink::Journald);
        assert_eq!(choose(Some("8:1234"), None, false), Sink::Plain);
        assert_eq!(choose(None, None, true), Sink::Plain);
        assert_eq!(choose(None, Some("journald"), true), Sink::Journald);
        assert_eq!(choose(Some("8:1234"), Some("plain"), true), Sink::Plain);
    }
}
