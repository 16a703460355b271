//! The site runtime of `tandemd`: input tracking (validation, sequence, staleness watchdog),
//! component lifecycle, e-stop latch and output conditioning. [`local`] and [`remote`] are the
//! two sites.

pub mod local;
pub mod remote;

use tandem_ipc::validate::SequenceGuard;
use tandem_ipc::{lifecycle, ControlRequest, HasHeader, Limits, Validate};
use tandem_runtime::metrics::LoopMetrics;
use tandem_runtime::ports::{drain, Sub};
use tandem_runtime::status::StatusReporter;

/// Latest accepted sample of one input stream and its watchdog.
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
    /// Fresh → stale transitions.
    pub trips: u64,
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
            trips: 0,
            was_fresh: false,
        }
    }

    /// Takes every pending sample; keeps the newest valid one. Returns whether it is fresh:
    /// its sender stamp is at most `timeout_ns` old.
    pub fn poll(&mut self, sub: &Sub<T>, now_ns: u64, m: &mut LoopMetrics) -> bool {
        let (guard, limits, latest) = (&mut self.guard, &self.limits, &mut self.latest);
        let mut got = None;
        let mut rejected = 0;
        let n = drain(sub, |s| {
            if s.validate(limits).is_ok() && guard.check(s.header(), now_ns, 5_000_000).is_ok() {
                *latest = *s;
                got = Some(s.header().stamp_ns);
            } else {
                rejected += 1;
            }
        });
        self.received += n;
        self.rejected += rejected;
        m.samples_received += n;
        m.samples_rejected += rejected;
        if let Some(stamp) = got {
            self.stamp_ns = stamp;
            self.accepted_at_ns = Some(now_ns);
            m.record_input_age(now_ns.saturating_sub(stamp));
        }
        let fresh = self.accepted_at_ns.is_some()
            && now_ns.saturating_sub(self.stamp_ns) <= self.timeout_ns;
        if self.was_fresh && !fresh {
            self.trips += 1;
            m.watchdog_trips += 1;
        }
        self.was_fresh = fresh;
        fresh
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

/// Output-conditioning counters.
#[derive(Debug, Default, Clone, Copy)]
pub struct OutputCounters {
    pub non_finite: u64,
    pub clamped: u64,
    pub sent: u64,
    pub sent_safe: u64,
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
    fn component_counts_activations() {
        let mut c = Component::default();
        assert!(c.update(true));
        assert!(!c.update(true));
        assert!(!c.update(false));
        assert!(c.update(true));
        assert_eq!(c.activations, 2);
    }
}
