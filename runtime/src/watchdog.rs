//! The command watchdog every actuator-side process (shim, plant) applies to its controller's
//! command stream: sequence/stamp checks, staleness timeout, safe state, and re-arming.
//!
//! No fresh valid command for `timeout_ns` ⇒ safe state (counted as an entry). The device leaves
//! the safe state only after [`RESUME_AFTER`] consecutive fresh, valid commands not flagged
//! `SAFE_STATE`, so a stale or one-off sample never re-arms it.
//!
//! A command is fresh when its sender stamp is at most `timeout_ns` old at arrival (a command a
//! stalled controller computed before it stalled is refused) and not in the future beyond
//! [`STAMP_FUTURE_TOLERANCE_NS`]. On entering the safe state the sequence history is forgotten,
//! so a restarted controller is taken again whatever its sequence numbers.

use tandem_ipc::validate::SequenceGuard;
use tandem_ipc::{flags, Header};

/// Consecutive good commands needed to leave the safe state.
pub const RESUME_AFTER: u32 = 3;

/// How far a sender's stamp may lie in the receiver's future, ns (same host clock: generous).
pub const STAMP_FUTURE_TOLERANCE_NS: u64 = 1_000_000_000;

/// What to do with one received command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// Apply it.
    Apply,
    /// Invalid content, duplicate/replayed sequence or bad stamp: count and drop it.
    Reject,
    /// The controller itself asks for the safe state.
    SafeRequested,
}

/// The watchdog state of one command stream; starts in the safe state.
#[derive(Debug, Clone, Copy)]
pub struct CommandWatchdog {
    guard: SequenceGuard,
    last_good_ns: Option<u64>,
    streak: u32,
    in_safe: bool,
    pub timeout_ns: u64,
    /// Entries into the safe state.
    pub safe_entries: u64,
    /// Exits from the safe state (the first activation included).
    pub resumes: u64,
    /// Largest age of the last good command when the watchdog tripped, ns (detection latency).
    pub detect_age_max_ns: u64,
    /// Commands refused because their stamp was older than the timeout at arrival.
    pub stale_rejected: u64,
    resumed: bool,
}

impl CommandWatchdog {
    pub fn new(timeout_ns: u64) -> Self {
        Self {
            guard: SequenceGuard::default(),
            last_good_ns: None,
            streak: 0,
            in_safe: true,
            timeout_ns,
            safe_entries: 0,
            resumes: 0,
            detect_age_max_ns: 0,
            stale_rejected: 0,
            resumed: false,
        }
    }

    /// Judges one command whose content check gave `content_ok`.
    pub fn admit(&mut self, h: &Header, content_ok: bool, now_ns: u64) -> Admit {
        if now_ns.saturating_sub(h.stamp_ns) > self.timeout_ns {
            self.stale_rejected += 1;
            self.streak = 0;
            return Admit::Reject;
        }
        if !content_ok
            || self
                .guard
                .check(h, now_ns, STAMP_FUTURE_TOLERANCE_NS)
                .is_err()
        {
            self.streak = 0;
            return Admit::Reject;
        }
        if h.flags & flags::SAFE_STATE != 0 {
            self.streak = 0;
            self.last_good_ns = None;
            return Admit::SafeRequested;
        }
        self.streak = self.streak.saturating_add(1);
        self.last_good_ns = Some(now_ns);
        Admit::Apply
    }

    /// Call once per cycle after the commands are in; returns true while in safe state.
    /// `entered` is set when this call entered the safe state.
    pub fn update(&mut self, now_ns: u64) -> (bool, bool) {
        let fresh = self
            .last_good_ns
            .is_some_and(|t| now_ns.saturating_sub(t) <= self.timeout_ns);
        let mut entered = false;
        self.resumed = false;
        if self.in_safe {
            if fresh && self.streak >= RESUME_AFTER {
                self.in_safe = false;
                self.resumed = true;
                self.resumes += 1;
            }
        } else if !fresh {
            if let Some(t) = self.last_good_ns {
                self.detect_age_max_ns = self.detect_age_max_ns.max(now_ns.saturating_sub(t));
            }
            self.in_safe = true;
            self.streak = 0;
            self.safe_entries += 1;
            self.guard.reset();
            entered = true;
        }
        (self.in_safe, entered)
    }

    /// True if the last [`update`](Self::update) left the safe state.
    pub fn just_resumed(&self) -> bool {
        self.resumed
    }

    pub fn in_safe(&self) -> bool {
        self.in_safe
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn cmd(seq: u64, t: u64) -> Header {
        Header::valid(seq, t, 0)
    }

    #[test]
    fn starts_safe_resumes_after_three_and_trips_on_silence() {
        let mut w = CommandWatchdog::new(5 * MS);
        assert!(w.update(0).0);
        for k in 1..=2 {
            assert_eq!(w.admit(&cmd(k, k * MS), true, k * MS), Admit::Apply);
            assert!(w.update(k * MS).0, "resumed after {k}");
        }
        assert_eq!(w.admit(&cmd(3, 3 * MS), true, 3 * MS), Admit::Apply);
        assert!(!w.update(3 * MS).0);
        // silence beyond the timeout
        assert_eq!(w.update(9 * MS), (true, true));
        assert_eq!(w.safe_entries, 1);
        assert_eq!(w.update(10 * MS), (true, false));
    }

    #[test]
    fn rejects_replays_and_honours_safe_requests() {
        let mut w = CommandWatchdog::new(5 * MS);
        for k in 1..=3 {
            w.admit(&cmd(k, k * MS), true, k * MS);
        }
        assert!(!w.update(3 * MS).0);
        assert_eq!(w.admit(&cmd(3, 3 * MS), true, 4 * MS), Admit::Reject);
        assert_eq!(w.admit(&cmd(4, 4 * MS), false, 4 * MS), Admit::Reject);
        let mut h = cmd(5, 5 * MS);
        h.flags |= flags::SAFE_STATE;
        assert_eq!(w.admit(&h, true, 5 * MS), Admit::SafeRequested);
        // no fresh good command since 3 ms: trips at 9 ms
        assert!(w.update(9 * MS).0);
    }

    #[test]
    fn stale_commands_are_refused_and_a_restarted_controller_is_taken_after_a_trip() {
        let mut w = CommandWatchdog::new(5 * MS);
        for k in 10..=12 {
            assert_eq!(w.admit(&cmd(k, k * MS), true, k * MS), Admit::Apply);
        }
        assert!(!w.update(12 * MS).0);
        assert!(w.just_resumed());
        assert!(!w.update(13 * MS).0);
        assert!(!w.just_resumed());
        // computed before a 10 ms stall: stale at arrival
        assert_eq!(w.admit(&cmd(13, 13 * MS), true, 23 * MS), Admit::Reject);
        assert_eq!(w.stale_rejected, 1);
        assert_eq!(w.update(23 * MS), (true, true));
        assert_eq!(w.detect_age_max_ns, 11 * MS);
        // the restarted controller counts from 1 again
        for k in 1..=3 {
            assert_eq!(
                w.admit(&cmd(k, (23 + k) * MS), true, (23 + k) * MS),
                Admit::Apply
            );
        }
        assert!(!w.update(26 * MS).0);
        assert_eq!((w.resumes, w.safe_entries), (2, 1));
    }
}
