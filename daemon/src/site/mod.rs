//! The site runtime of `tandemd`: input tracking (validation, sequence, staleness watchdog),
//! component lifecycle, e-stop latch and output conditioning. [`run::Site`] is one site, serving
//! whatever its role declares; [`io`] what its controller sees.

pub mod io;
pub mod run;
pub mod startup;

use tandem_ipc::validate::SequenceGuard;
use tandem_ipc::{lifecycle, ControlRequest, HasHeader, Limits, Validate};
use tandem_runtime::metrics::LoopMetrics;
use tandem_runtime::ports::{drain, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::watchdog::Liveness;

pub use crate::summary::InputWatchdog;

/// How far a sender's stamp may lie in this receiver's future, ns (same host clock).
pub const STAMP_FUTURE_TOLERANCE_NS: u64 = 5_000_000;

/// Latest accepted sample of one input stream and its watchdog.
///
/// A sample is accepted when it is not already older than `timeout_ns` (sender stamp), its
/// content validates against `limits`, and its header passes the
/// [`SequenceGuard`] (sequence advances, stamp neither backwards nor beyond
/// [`STAMP_FUTURE_TOLERANCE_NS`] ahead); the input is fresh while the accepted sender stamp is at
/// most `timeout_ns` old. On going stale the sequence history is forgotten, so a restarted
/// sender (another sequence, another clock base) is taken again at once.
pub struct InputTrack<T: Copy> {
    pub latest: T,
    guard: SequenceGuard,
    /// Receiver time of the last accepted sample, ns.
    accepted_at_ns: Option<u64>,
    /// Sender stamp of the last accepted sample, ns.
    pub stamp_ns: u64,
    pub timeout_ns: u64,
    pub limits: Limits,
    pub received: u64,
    pub rejected: u64,
    /// Fresh → stale transitions (faults), the wait for the first sample, recoveries.
    pub liveness: Liveness,
    /// Largest age of the newest accepted sample when the input went stale, ns.
    pub detect_age_max_ns: u64,
    /// The age of each new sample goes into the loop's `input_age` (what the summary calls the
    /// state age a controller sees). Off for link packets: they are delayed on purpose (T1,
    /// T2; the relay measures them), and their age would drown the states'.
    pub records_age: bool,
    was_fresh: bool,
}

impl<
        T: Copy + HasHeader + Validate + core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static,
    > InputTrack<T>
{
    pub fn new(initial: T, limits: Limits, timeout_ns: u64) -> Self {
        Self {
            latest: initial,
            guard: SequenceGuard::default(),
            accepted_at_ns: None,
            stamp_ns: 0,
            timeout_ns,
            limits,
            received: 0,
            rejected: 0,
            liveness: Liveness::default(),
            detect_age_max_ns: 0,
            records_age: true,
            was_fresh: false,
        }
    }

    /// The same, for an input whose age is not a state's (see [`Self::records_age`]).
    pub fn without_age(mut self) -> Self {
        self.records_age = false;
        self
    }

    /// Judges one received sample: keeps it as the latest if valid, else counts it rejected.
    /// Returns whether it was accepted.
    pub fn offer(&mut self, s: &T, now_ns: u64) -> bool {
        self.received += 1;
        let ok = now_ns.saturating_sub(s.header().stamp_ns) <= self.timeout_ns
            && s.validate(&self.limits).is_ok()
            && self
                .guard
                .check(s.header(), now_ns, STAMP_FUTURE_TOLERANCE_NS)
                .is_ok();
        if ok {
            self.latest = *s;
            self.stamp_ns = s.header().stamp_ns;
            self.accepted_at_ns = Some(now_ns);
        } else {
            self.rejected += 1;
        }
        ok
    }

    /// Ends a cycle's input: updates the watchdog and returns whether the input is fresh.
    pub fn settle(&mut self, now_ns: u64, m: &mut LoopMetrics) -> bool {
        let age = now_ns.saturating_sub(self.stamp_ns);
        let fresh = self.accepted_at_ns.is_some() && age <= self.timeout_ns;
        if self.was_fresh && !fresh {
            m.watchdog_trips += 1;
            self.detect_age_max_ns = self.detect_age_max_ns.max(age);
            self.guard.reset();
        }
        self.liveness.update(now_ns, fresh, false);
        self.was_fresh = fresh;
        fresh
    }

    /// Takes every pending sample; keeps the newest valid one. Returns whether it is fresh:
    /// its sender stamp is at most `timeout_ns` old.
    pub fn poll(&mut self, sub: &Sub<T>, now_ns: u64, m: &mut LoopMetrics) -> bool {
        let (received, rejected) = (self.received, self.rejected);
        let mut got = false;
        drain(sub, |s| got |= self.offer(s, now_ns));
        m.samples_received += self.received - received;
        m.samples_rejected += self.rejected - rejected;
        if got && self.records_age {
            m.record_input_age(now_ns.saturating_sub(self.stamp_ns));
        }
        self.settle(now_ns, m)
    }

    /// The watchdog figures of the exit summary.
    pub fn summary(&self) -> InputWatchdog {
        InputWatchdog {
            received: self.received,
            rejected: self.rejected,
            liveness: self.liveness.counts,
            detect_age_max_ns: self.detect_age_max_ns,
            timeout_ns: self.timeout_ns,
            gaps: self.guard.gaps,
            bad_descriptors: None,
            activations: None,
        }
    }
}

/// Lifecycle of one component (device link, plant link, teleop link, law).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Component {
    pub state: u32,
    pub activations: u64,
}

impl Default for Component {
    fn default() -> Self {
        Self {
            state: lifecycle::INACTIVE,
            activations: 0,
        }
    }
}

impl Component {
    /// Moves to ACTIVE when `ok`, else to INACTIVE; returns true on the transition to ACTIVE.
    pub fn update(&mut self, ok: bool) -> bool {
        let was = self.state == lifecycle::ACTIVE;
        self.state = if ok {
            lifecycle::ACTIVE
        } else {
            lifecycle::INACTIVE
        };
        let rising = ok && !was;
        if rising {
            self.activations += 1;
        }
        rising
    }
    pub fn active(&self) -> bool {
        self.state == lifecycle::ACTIVE
    }
}

/// E-stop latch fed by the control service.
#[derive(Debug, Default)]
pub struct EstopLatch {
    pub latched: bool,
    pub requests: u64,
}

impl EstopLatch {
    pub fn poll(&mut self, sub: &Sub<ControlRequest>) {
        drain(sub, |r| {
            if !r.header.is_valid() {
                return;
            }
            self.requests += 1;
            match r.command {
                tandem_ipc::control_command::ESTOP => self.latched = true,
                tandem_ipc::control_command::RESET => self.latched = false,
                _ => {}
            }
        });
    }
}

/// Publishes a site's status record: lifecycle of its law, SAFE_STATE/ESTOP flags, and in
/// `extra[0]` whether the teleop link is up, `extra[1]` the age of the newest packet from the
/// other site (ms).
#[allow(clippy::too_many_arguments)]
pub fn publish_status(
    status: &mut StatusReporter,
    law: &Component,
    teleop: &Component,
    estop: &EstopLatch,
    teleop_age_ms: f64,
    now_ns: u64,
    m: &LoopMetrics,
    overruns: u64,
) {
    let r = &mut status.record;
    r.lifecycle = law.state;
    r.state_flags = if law.active() {
        0
    } else {
        tandem_ipc::flags::SAFE_STATE
    };
    if estop.latched {
        r.state_flags |= tandem_ipc::flags::ESTOP;
    }
    r.extra[0] = f64::from(u8::from(teleop.active()));
    r.extra[1] = teleop_age_ms;
    status.publish(now_ns, m, overruns);
}

/// Makes a command value safe to send: non-finite → 0 (counted), then clamped to ±limit
/// (counted). Returns the conditioned value.
#[inline]
pub fn condition(v: f64, limit: f64, non_finite: &mut u64, clamped: &mut u64) -> f64 {
    if !v.is_finite() {
        *non_finite += 1;
        return 0.0;
    }
    let l = limit.abs();
    if v > l || v < -l {
        *clamped += 1;
        return v.clamp(-l, l);
    }
    v
}

/// How long a law's commands ramp in after each (re-)activation, s.
pub const RAMP_S: f64 = 0.5;

/// Bumpless (re-)activation at the output boundary: after each activation the law's commands
/// are scaled from 0 up to 1 over `cycles` cycles, so a law that re-couples onto a state that
/// moved while it was inactive (a restarted plant, a stalled site) cannot jump the torque.
#[derive(Debug, Clone, Copy)]
pub struct Ramp {
    k: u64,
    cycles: u64,
}

impl Ramp {
    /// A ramp of [`RAMP_S`] at `rate_hz`, finished (scale 1) until the first restart.
    pub fn new(rate_hz: f64) -> Self {
        let cycles = ((RAMP_S * rate_hz).round() as u64).max(1);
        Self { k: cycles, cycles }
    }
    /// Starts ramping in from 0 (call on activation).
    pub fn restart(&mut self) {
        self.k = 0;
    }
    /// This cycle's scale in (0, 1]; advances the ramp.
    pub fn next_scale(&mut self) -> f64 {
        self.k = self.k.saturating_add(1).min(self.cycles);
        self.k as f64 / self.cycles as f64
    }
}

/// Output-conditioning counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputCounters {
    pub non_finite: u64,
    pub clamped: u64,
    pub sent: u64,
    pub sent_safe: u64,
    /// Teleop packets not sent because they would not validate at the other site.
    pub packets_refused: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditioning_is_finite_and_bounded() {
        let (mut nf, mut cl) = (0, 0);
        assert_eq!(condition(f64::NAN, 1.0, &mut nf, &mut cl), 0.0);
        assert_eq!(condition(f64::INFINITY, 1.0, &mut nf, &mut cl), 0.0);
        assert_eq!(condition(5.0, 1.0, &mut nf, &mut cl), 1.0);
        assert_eq!(condition(-5.0, -1.0, &mut nf, &mut cl), -1.0);
        assert_eq!(condition(0.5, 1.0, &mut nf, &mut cl), 0.5);
        assert_eq!((nf, cl), (2, 2));
    }

    #[test]
    fn ramp_scales_in_after_activation() {
        let mut r = Ramp::new(1000.0);
        assert_eq!(r.next_scale(), 1.0);
        r.restart();
        assert!((r.next_scale() - 0.002).abs() < 1e-12);
        for _ in 0..600 {
            r.next_scale();
        }
        assert_eq!(r.next_scale(), 1.0);
    }

    #[test]
    fn component_counts_activations() {
        let mut c = Component::default();
        assert!(c.update(true));
        assert!(!c.update(true));
        assert!(!c.update(false));
        assert!(c.update(true));
        assert_eq!(c.activations, 2);
    }
}
