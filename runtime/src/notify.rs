//! The systemd notification protocol (`sd_notify(3)`), hand-written: one datagram per message to
//! the Unix socket named by `NOTIFY_SOCKET` (a path, or `@name` in the abstract namespace).
//! Without `NOTIFY_SOCKET` every call is a no-op, so the same binary runs under systemd and from
//! a shell. Only the service thread ([`crate::service`]) sends; the loop thread never does I/O.
//!
//! ```no_run
//! let n = tandem_runtime::notify::Notifier::from_env();
//! n.send("READY=1\nSTATUS=running");
//! ```

use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::time::Duration;

/// A connection to the service manager's notification socket (or nothing).
pub struct Notifier {
    target: Option<(UnixDatagram, SocketAddr)>,
    watchdog: Option<Duration>,
}

/// Parses `NOTIFY_SOCKET`: an absolute path or `@abstract-name`.
fn socket_addr(s: &str) -> Option<SocketAddr> {
    if let Some(name) = s.strip_prefix('@') {
        use std::os::linux::net::SocketAddrExt;
        SocketAddr::from_abstract_name(name.as_bytes()).ok()
    } else if s.starts_with('/') {
        SocketAddr::from_pathname(s).ok()
    } else {
        None
    }
}

/// The keep-alive interval asked for by `WATCHDOG_USEC` (half of it, as `sd_watchdog_enabled(3)`
/// recommends), if the watchdog is meant for this process (`WATCHDOG_PID` absent or ours).
fn watchdog_interval(usec: Option<&str>, pid: Option<&str>) -> Option<Duration> {
    let usec: u64 = usec?.trim().parse().ok().filter(|&u| u > 0)?;
    if let Some(p) = pid {
        if p.trim().parse::<u32>().ok() != Some(std::process::id()) {
            return None;
        }
    }
    Some(Duration::from_micros(usec / 2))
}

impl Notifier {
    /// Reads `NOTIFY_SOCKET`, `WATCHDOG_USEC` and `WATCHDOG_PID`.
    pub fn from_env() -> Self {
        let target = std::env::var("NOTIFY_SOCKET")
            .ok()
            .and_then(|s| socket_addr(&s))
            .and_then(|addr| {
                let sock = UnixDatagram::unbound().ok()?;
                sock.set_nonblocking(true).ok()?;
                Some((sock, addr))
            });
        let watchdog = watchdog_interval(
            std::env::var("WATCHDOG_USEC").ok().as_deref(),
            std::env::var("WATCHDOG_PID").ok().as_deref(),
        );
        Self { target, watchdog }
    }

    /// A notifier that sends nothing.
    pub fn disabled() -> Self {
        Self {
            target: None,
            watchdog: None,
        }
    }

    /// True when a service manager listens.
    pub fn enabled(&self) -> bool {
        self.target.is_some()
    }

    /// How often to send `WATCHDOG=1` (half of `WATCHDOG_USEC`); `None`: no watchdog configured.
    pub fn watchdog_interval(&self) -> Option<Duration> {
        self.watchdog
    }

    /// Sends one message (newline-separated `KEY=value` lines). Returns whether it was sent.
    pub fn send(&self, msg: &str) -> bool {
        match &self.target {
            Some((sock, addr)) => sock.send_to_addr(msg.as_bytes(), addr).is_ok(),
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn watchdog_interval_is_half_and_respects_the_pid() {
        let me = std::process::id().to_string();
        assert_eq!(
            watchdog_interval(Some("2000000"), None),
            Some(Duration::from_secs(1))
        );
        assert_eq!(
            watchdog_interval(Some("400000"), Some(&me)),
            Some(Duration::from_millis(200))
        );
        assert_eq!(watchdog_interval(Some("400000"), Some("1")), None);
        assert_eq!(watchdog_interval(Some("0"), None), None);
        assert_eq!(watchdog_interval(Some("x"), None), None);
        assert_eq!(watchdog_interval(None, None), None);
    }

    #[test]
    fn socket_names_path_or_abstract() {
        assert!(socket_addr("/run/systemd/notify").is_some());
        assert!(socket_addr("@tandem-test").is_some());
        assert!(socket_addr("relative").is_none());
    }

    #[test]
    fn messages_arrive_at_a_real_datagram_peer() {
        let dir = std::env::temp_dir().join(format!("tandem-notify-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("notify.sock");
        let _ = std::fs::remove_file(&path);
        let peer = UnixDatagram::bind(&path).unwrap();
        let n = Notifier {
            target: Some((
                UnixDatagram::unbound().unwrap(),
                SocketAddr::from_pathname(&path).unwrap(),
            )),
            watchdog: None,
        };
        assert!(n.send("READY=1\nSTATUS=ok"));
        let mut buf = [0u8; 64];
        let len = peer.recv(&mut buf).unwrap();
        assert_eq!(&buf[..len], b"READY=1\nSTATUS=ok");
        assert!(!Notifier::disabled().send("READY=1"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
