//! The clock offset between this host and a peer, from NTP-style exchanges (RFC 5905's on-wire
//! protocol and clock filter) or from both hosts' synchronised system clocks.
//!
//! Convention: `offset = peer clock − local clock` (both `CLOCK_MONOTONIC`, ns), so a peer stamp
//! maps to the local clock as `local = peer − offset` ([`Estimate::to_local`]).
//!
//! An [`Exchange`] is one ping/pong: `t1` ping sent (local clock), `t2` ping received (peer),
//! `t3` pong sent (peer), `t4` pong received (local). With one-way delays `d_out`, `d_back ≥ 0`
//! and a true offset θ, `t2 = t1 + d_out + θ` and `t4 = t3 − θ + d_back`, so
//!
//! - `delay = (t4 − t1) − (t3 − t2) = d_out + d_back`, and
//! - `offset = ((t2 − t1) + (t3 − t4)) / 2 = θ + (d_out − d_back) / 2`.
//!
//! Whatever the path's asymmetry, `|d_out − d_back| ≤ d_out + d_back`, so the true offset lies
//! within `±delay/2` of the estimate: the fastest exchange gives the tightest bound. That is the
//! clock filter of [`OffsetEstimator`]: among the last `window` sane exchanges take the one of
//! smallest delay, and widen its bound by the crystals' combined frequency error (`drift_ppm`)
//! times the sample's age.

use core::fmt;

/// Longest round trip (`t4 − t1`) of a sane exchange, ns.
pub const MAX_ROUND_TRIP_NS: u64 = 10_000_000_000;

/// One ping/pong: `t1`, `t4` on the local clock; `t2`, `t3` on the peer's; ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exchange {
    /// Ping sent (local).
    pub t1: u64,
    /// Ping received (peer).
    pub t2: u64,
    /// Pong sent (peer).
    pub t3: u64,
    /// Pong received (local).
    pub t4: u64,
}

fn clamp_i64(v: i128) -> i64 {
    v.clamp(i64::MIN as i128, i64::MAX as i128) as i64
}

fn clamp_u64(v: i128) -> u64 {
    v.clamp(0, u64::MAX as i128) as u64
}

impl Exchange {
    fn raw_offset(&self) -> i128 {
        let (t1, t2, t3, t4) = (
            self.t1 as i128,
            self.t2 as i128,
            self.t3 as i128,
            self.t4 as i128,
        );
        ((t2 - t1) + (t3 - t4)) / 2
    }
    fn raw_delay(&self) -> i128 {
        (self.t4 as i128 - self.t1 as i128) - (self.t3 as i128 - self.t2 as i128)
    }
    /// `((t2 − t1) + (t3 − t4)) / 2`: peer − local, ns (saturated to `i64`).
    pub fn offset_ns(&self) -> i64 {
        clamp_i64(self.raw_offset())
    }
    /// Round-trip network delay `(t4 − t1) − (t3 − t2)`, ns (clamped at 0).
    pub fn delay_ns(&self) -> u64 {
        clamp_u64(self.raw_delay())
    }
    /// The bound on the offset's error from the path: `⌈delay / 2⌉` (the ceiling also covers the
    /// offset's integer rounding).
    pub fn half_delay_ns(&self) -> u64 {
        self.delay_ns().div_ceil(2)
    }
    /// True if the stamps can describe a real exchange: `t4 ≥ t1`, `t3 ≥ t2`, the responder
    /// held the ping no longer than the round trip (delay ≥ 0), the round trip is at most
    /// [`MAX_ROUND_TRIP_NS`], and the offset fits an `i64`.
    pub fn is_sane(&self) -> bool {
        self.t4 >= self.t1
            && self.t3 >= self.t2
            && self.t4 - self.t1 <= MAX_ROUND_TRIP_NS
            && self.raw_delay() >= 0
            && i64::try_from(self.raw_offset()).is_ok()
    }
}

/// One host's system clock: how `CLOCK_REALTIME` stands to `CLOCK_MONOTONIC`, and how far the
/// kernel says `CLOCK_REALTIME` may be off true time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SysClock {
    /// `CLOCK_REALTIME − CLOCK_MONOTONIC` at one instant, ns.
    pub rt_minus_mono_ns: i64,
    /// Bound on `CLOCK_REALTIME`'s error: the kernel's `maxerror` (set by the NTP/PTP daemon and
    /// growing between its updates) plus half the span of the clock reads, ns. `u64::MAX` on the
    /// wire means "not synchronised".
    pub maxerror_ns: u64,
}

impl SysClock {
    /// The offset (peer − local monotonic) implied by both realtime clocks agreeing. At one
    /// instant `rt_l ≈ rt_p`; with `mono = rt − (rt − mono)`,
    /// `mono_p − mono_l = (rt_l − mono_l) − (rt_p − mono_p)`.
    pub fn offset_to(&self, peer: &SysClock) -> i64 {
        clamp_i64(self.rt_minus_mono_ns as i128 - peer.rt_minus_mono_ns as i128)
    }
}

/// This host's system clock, if the kernel says it is synchronised (`adjtimex` neither returns
/// `TIME_ERROR` nor has `STA_UNSYNC` set). `CLOCK_REALTIME − CLOCK_MONOTONIC` is read between two
/// monotonic reads; half their span adds to the error.
#[cfg(target_os = "linux")]
pub fn system_clock() -> Option<SysClock> {
    // SAFETY: `timex` is plain integers (and padding); all-zero is a valid value.
    let mut tx: libc::timex = unsafe { core::mem::zeroed() };
    tx.modes = 0; // read only
                  // SAFETY: a valid, exclusive pointer to a `timex`; with `modes == 0` nothing is changed.
    let state = unsafe { libc::adjtimex(&mut tx) };
    let kernel_ns = kernel_error_ns(state, tx.status, tx.maxerror as i64)?;
    let m1 = read_clock_ns(libc::CLOCK_MONOTONIC)?;
    let rt = read_clock_ns(libc::CLOCK_REALTIME)?;
    let m2 = read_clock_ns(libc::CLOCK_MONOTONIC)?;
    let (rt_minus_mono_ns, half_span_ns) = rt_minus_mono(m1, rt, m2);
    Some(SysClock {
        rt_minus_mono_ns,
        maxerror_ns: kernel_ns.saturating_add(half_span_ns).min(u64::MAX - 1),
    })
}

/// Not Linux: no `adjtimex`; never synchronised.
#[cfg(not(target_os = "linux"))]
pub fn system_clock() -> Option<SysClock> {
    None
}

/// The kernel's error bound in ns, `None` if not synchronised.
#[cfg(target_os = "linux")]
fn kernel_error_ns(state: libc::c_int, status: libc::c_int, maxerror_us: i64) -> Option<u64> {
    if state < 0 || state == libc::TIME_ERROR || status & libc::STA_UNSYNC != 0 {
        return None;
    }
    Some((maxerror_us.max(0) as u64).saturating_mul(1_000))
}

#[cfg(target_os = "linux")]
fn read_clock_ns(id: libc::clockid_t) -> Option<i128> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid, exclusive pointer to a `timespec`.
    let rc = unsafe { libc::clock_gettime(id, &mut ts) };
    (rc == 0).then(|| ts.tv_sec as i128 * 1_000_000_000 + ts.tv_nsec as i128)
}

/// `rt − mono` at the realtime read `rt` taken between monotonic reads `m1` and `m2`, and the
/// bound on its error, `⌈(m2 − m1) / 2⌉`.
fn rt_minus_mono(m1: i128, rt: i128, m2: i128) -> (i64, u64) {
    let (lo, hi) = (m1.min(m2), m1.max(m2));
    let mid = lo + (hi - lo) / 2;
    (clamp_i64(rt - mid), clamp_u64((hi - lo + 1) / 2))
}

/// Where an [`Estimate`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// The fastest recent ping/pong exchange.
    Exchange,
    /// Both hosts' synchronised system clocks.
    System,
}

impl Source {
    pub const fn name(self) -> &'static str {
        match self {
            Source::Exchange => "exchange",
            Source::System => "system",
        }
    }
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The clock offset to the peer at some local time, with a bound on its error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Estimate {
    /// Peer − local, ns.
    pub offset_ns: i64,
    /// The true offset lies within `offset_ns ± uncertainty_ns` (if the drift bound holds).
    pub uncertainty_ns: u64,
    pub source: Source,
    /// One-way delay local → peer of the exchange used (`t2 − t1 − offset`, clamped at 0): the
    /// fastest one for [`Source::Exchange`] (about half its round trip, by construction), the
    /// most recent one for [`Source::System`].
    pub delay_out_ns: u64,
    /// One-way delay peer → local of that exchange (`t4 − t3 + offset`, clamped at 0).
    pub delay_back_ns: u64,
    /// Round-trip delay of that exchange.
    pub round_trip_ns: u64,
    /// Local time of that exchange (its `t4`): the estimate's age is `now − at_local_ns`.
    pub at_local_ns: u64,
}

impl Estimate {
    /// A peer stamp on the local clock: `peer − offset`, saturating.
    pub fn to_local(&self, peer_ns: u64) -> u64 {
        clamp_u64(peer_ns as i128 - self.offset_ns as i128)
    }
    /// A local stamp on the peer's clock: `local + offset`, saturating.
    pub fn to_peer(&self, local_ns: u64) -> u64 {
        clamp_u64(local_ns as i128 + self.offset_ns as i128)
    }
}

#[derive(Debug, Clone, Copy)]
struct Latest {
    exchange: Exchange,
    local: Option<SysClock>,
    peer: Option<SysClock>,
}

/// Clock filter over the last `window` sane exchanges with a peer. Allocates only in
/// [`new`](Self::new).
///
/// A new exchange whose bound does not overlap the current estimate's bound means the peer's
/// clock jumped (its host rebooted) or the drift bound was broken: the window is then cleared and
/// restarts from that exchange (counted in [`steps`](Self::steps)).
#[derive(Debug, Clone)]
pub struct OffsetEstimator {
    ring: Box<[Exchange]>,
    len: usize,
    next: usize,
    drift_ppm: f64,
    latest: Option<Latest>,
    accepted: u64,
    rejected: u64,
    steps: u64,
}

impl OffsetEstimator {
    /// An estimator keeping the last `window` (at least 1) exchanges, whose uncertainty grows by
    /// `drift_ppm` (the bound on both crystals' combined frequency error; negative or NaN count
    /// as 0) times the age of the sample.
    pub fn new(window: usize, drift_ppm: f64) -> Self {
        Self {
            ring: vec![Exchange::default(); window.max(1)].into_boxed_slice(),
            len: 0,
            next: 0,
            drift_ppm: if drift_ppm >= 0.0 { drift_ppm } else { 0.0 },
            latest: None,
            accepted: 0,
            rejected: 0,
            steps: 0,
        }
    }

    /// Adds one exchange with both sides' system clocks as they were at the exchange. Returns
    /// false (and counts it) if the exchange is not [sane](Exchange::is_sane).
    pub fn add(
        &mut self,
        e: Exchange,
        local_sys: Option<SysClock>,
        peer_sys: Option<SysClock>,
    ) -> bool {
        if !e.is_sane() {
            self.rejected += 1;
            return false;
        }
        if let Some(best) = self.best() {
            let gap = (e.offset_ns() as i128 - best.offset_ns() as i128).unsigned_abs();
            let room = self.bound(&best, e.t4) as u128 + self.bound(&e, e.t4) as u128;
            if gap > room {
                self.len = 0;
                self.next = 0;
                self.steps += 1;
            }
        }
        if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = e;
        }
        self.next = (self.next + 1) % self.ring.len();
        self.len = (self.len + 1).min(self.ring.len());
        self.latest = Some(Latest {
            exchange: e,
            local: local_sys,
            peer: peer_sys,
        });
        self.accepted += 1;
        true
    }

    /// The better (smaller uncertainty) of the exchange and system estimates at local time
    /// `now_local_ns`; the exchange one on a tie; `None` before any sane exchange.
    pub fn estimate(&self, now_local_ns: u64) -> Option<Estimate> {
        let from_exchange = self.best().map(|e| {
            Self::make(
                &e,
                e.offset_ns(),
                self.bound(&e, now_local_ns),
                Source::Exchange,
            )
        });
        let from_system = self.latest.and_then(|l| {
            let (local, peer) = (l.local?, l.peer?);
            let age = self.drift_ns(now_local_ns.saturating_sub(l.exchange.t1) as f64);
            let unc = local
                .maxerror_ns
                .saturating_add(peer.maxerror_ns)
                .saturating_add(age);
            Some(Self::make(
                &l.exchange,
                local.offset_to(&peer),
                unc,
                Source::System,
            ))
        });
        match (from_exchange, from_system) {
            (Some(x), Some(s)) if s.uncertainty_ns < x.uncertainty_ns => Some(s),
            (Some(x), _) => Some(x),
            (None, s) => s,
        }
    }

    /// Sane exchanges added.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }
    /// Insane exchanges refused.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
    /// Times the window was cleared because the peer's clock jumped.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Exchanges in the window.
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Forgets every exchange (e.g. when the peer restarted); the counters stay.
    pub fn reset(&mut self) {
        self.len = 0;
        self.next = 0;
        self.latest = None;
    }

    /// The window's exchange of smallest delay (the newest of equals).
    fn best(&self) -> Option<Exchange> {
        let n = self.ring.len();
        let oldest = (self.next + n - self.len) % n;
        (0..self.len)
            .filter_map(|i| self.ring.get((oldest + i) % n).copied())
            .reduce(|best, e| {
                if e.delay_ns() <= best.delay_ns() {
                    e
                } else {
                    best
                }
            })
    }

    /// `⌈drift_ppm · 1e-6 · span⌉`, saturating.
    fn drift_ns(&self, span_ns: f64) -> u64 {
        (span_ns * self.drift_ppm * 1e-6).ceil() as u64
    }

    /// Bound on the error of `e`'s offset as the offset at `now`: half its delay, plus the drift
    /// over its age (from `t1`) and over half its round trip (the peer's clock rate during the
    /// exchange may shorten the measured delay by up to that much).
    fn bound(&self, e: &Exchange, now: u64) -> u64 {
        let span = now.saturating_sub(e.t1) as f64 + e.t4.saturating_sub(e.t1) as f64 / 2.0;
        e.half_delay_ns().saturating_add(self.drift_ns(span))
    }

    fn make(e: &Exchange, offset_ns: i64, uncertainty_ns: u64, source: Source) -> Estimate {
        let off = offset_ns as i128;
        Estimate {
            offset_ns,
            uncertainty_ns,
            source,
            delay_out_ns: clamp_u64(e.t2 as i128 - e.t1 as i128 - off),
            delay_back_ns: clamp_u64(e.t4 as i128 - e.t3 as i128 + off),
            round_trip_ns: e.delay_ns(),
            at_local_ns: e.t4,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const MS: u64 = 1_000_000;
    const US: u64 = 1_000;
    const S: u64 = 1_000_000_000;

    /// An exchange over a path with the given one-way delays, a peer `offset` ahead, the ping sent
    /// at local `t1` and held `hold` by the peer.
    fn path(t1: u64, offset: i64, out: u64, back: u64, hold: u64) -> Exchange {
        let peer = |local: u64| (local as i128 + offset as i128) as u64;
        Exchange {
            t1,
            t2: peer(t1 + out),
            t3: peer(t1 + out + hold),
            t4: t1 + out + hold + back,
        }
    }

    /// A small deterministic generator (Knuth's MMIX LCG).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0 >> 33
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    #[test]
    fn symmetric_path_recovers_the_offset_exactly() {
        let e = path(5 * S, 1000 * S as i64, 40 * US, 40 * US, 20 * US);
        assert!(e.is_sane());
        assert_eq!(e.offset_ns(), 1000 * S as i64);
        assert_eq!(e.delay_ns(), 80 * US);
        let mut est = OffsetEstimator::new(32, 0.0);
        assert!(est.add(e, None, None));
        let x = est.estimate(e.t4).unwrap();
        assert_eq!(x.offset_ns, 1000 * S as i64);
        assert_eq!(x.uncertainty_ns, 40 * US);
        assert_eq!(x.source, Source::Exchange);
        assert_eq!((x.delay_out_ns, x.delay_back_ns), (40 * US, 40 * US));
        assert_eq!(x.round_trip_ns, 80 * US);
        assert_eq!(x.at_local_ns, e.t4);
        // The ping's arrival stamp maps back to its local arrival time.
        assert_eq!(x.to_local(e.t2), e.t1 + 40 * US);
        assert_eq!(x.to_peer(e.t1 + 40 * US), e.t2);
    }

    #[test]
    fn asymmetric_path_errs_by_half_the_asymmetry_within_the_bound() {
        let truth = -7 * S as i64;
        let e = path(100 * S, truth, 10 * US, 90 * US, 5 * US);
        assert_eq!(e.offset_ns() - truth, -40_000, "(10 µs − 90 µs) / 2");
        let mut est = OffsetEstimator::new(8, 0.0);
        est.add(e, None, None);
        let x = est.estimate(e.t4).unwrap();
        assert_eq!(x.uncertainty_ns, 50 * US);
        assert!((x.offset_ns - truth).unsigned_abs() <= x.uncertainty_ns);
        // One-way delays measured with the estimated offset look symmetric.
        assert_eq!((x.delay_out_ns, x.delay_back_ns), (50 * US, 50 * US));
    }

    #[test]
    fn odd_delays_round_within_the_bound() {
        for (out, back) in [(0, 1), (1, 0), (0, 3), (3, 0), (2, 5)] {
            for truth in [-3i64, 0, 3] {
                let e = path(1000, truth, out, back, 0);
                let err = (e.offset_ns() - truth).unsigned_abs();
                assert!(err <= e.half_delay_ns(), "{out} {back} {truth}: {err}");
            }
        }
    }

    #[test]
    fn filter_picks_the_fastest_noisy_exchange() {
        let truth = 123_456_789_012i64;
        let mut rng = Lcg(42);
        let mut est = OffsetEstimator::new(16, 0.0);
        let mut all = Vec::new();
        let mut t = S;
        for _ in 0..200 {
            let out = 50 * US + rng.below(5 * MS);
            let back = 50 * US + rng.below(5 * MS);
            let e = path(t, truth, out, back, rng.below(100 * US));
            assert!(est.add(e, None, None));
            all.push(e);
            t += 10 * MS;
            let recent = &all[all.len().saturating_sub(16)..];
            let fastest = recent.iter().map(Exchange::delay_ns).min().unwrap();
            let x = est.estimate(e.t4).unwrap();
            assert_eq!(x.round_trip_ns, fastest);
            assert!((x.offset_ns - truth).unsigned_abs() <= x.uncertainty_ns);
        }
        assert_eq!((est.accepted(), est.rejected(), est.steps()), (200, 0, 0));
        assert_eq!(est.len(), 16);
    }

    #[test]
    fn insane_exchanges_are_rejected_and_counted() {
        let mut est = OffsetEstimator::new(4, 100.0);
        let bad = [
            Exchange {
                t1: 10,
                t2: 0,
                t3: 0,
                t4: 9,
            }, // t4 < t1
            Exchange {
                t1: 0,
                t2: 10,
                t3: 9,
                t4: 100,
            }, // t3 < t2
            Exchange {
                t1: 0,
                t2: 0,
                t3: 101,
                t4: 100,
            }, // held longer than the trip
            Exchange {
                t1: 0,
                t2: 0,
                t3: 0,
                t4: MAX_ROUND_TRIP_NS + 1,
            }, // too slow
            Exchange {
                t1: 0,
                t2: u64::MAX,
                t3: u64::MAX,
                t4: 0,
            }, // offset beyond i64
        ];
        for e in bad {
            assert!(!e.is_sane(), "{e:?}");
            assert!(!est.add(e, None, None));
        }
        assert_eq!((est.accepted(), est.rejected()), (0, 5));
        assert_eq!(est.estimate(u64::MAX), None);
        assert!(est.is_empty());
        let ok = Exchange {
            t1: 0,
            t2: 0,
            t3: 0,
            t4: MAX_ROUND_TRIP_NS,
        };
        assert!(est.add(ok, None, None));
        assert_eq!((est.accepted(), est.rejected()), (1, 5));
    }

    #[test]
    fn extreme_stamps_never_panic() {
        let vals = [0, 1, u64::MAX / 2, u64::MAX - 1, u64::MAX];
        let mut est = OffsetEstimator::new(3, 1e6);
        for &t1 in &vals {
            for &t2 in &vals {
                for &t3 in &vals {
                    for &t4 in &vals {
                        let e = Exchange { t1, t2, t3, t4 };
                        let _ = (e.offset_ns(), e.delay_ns(), e.half_delay_ns());
                        let sys = Some(SysClock {
                            rt_minus_mono_ns: i64::MIN,
                            maxerror_ns: u64::MAX - 1,
                        });
                        assert_eq!(
                            est.add(
                                e,
                                sys,
                                Some(SysClock {
                                    rt_minus_mono_ns: i64::MAX,
                                    maxerror_ns: 0
                                })
                            ),
                            e.is_sane()
                        );
                        for now in vals {
                            if let Some(x) = est.estimate(now) {
                                let _ = (x.to_local(now), x.to_peer(now));
                            }
                        }
                    }
                }
            }
        }
        assert_eq!(est.accepted() + est.rejected(), 625);
        assert!(est.accepted() > 0);
    }

    #[test]
    fn old_fast_sample_falls_out_of_the_window() {
        let mut est = OffsetEstimator::new(4, 0.0);
        let fast = path(S, 500, 10 * US, 10 * US, 0);
        est.add(fast, None, None);
        for i in 0..4 {
            let x = est.estimate(10 * S).unwrap();
            assert_eq!(
                x.round_trip_ns,
                20 * US,
                "after {i} slow ones the fast one is kept"
            );
            est.add(path(2 * S + i * S, 500, MS, MS, 0), None, None);
        }
        let x = est.estimate(10 * S).unwrap();
        assert_eq!(x.round_trip_ns, 2 * MS);
        assert_eq!(x.uncertainty_ns, MS);
        assert_eq!(est.len(), 4);
    }

    #[test]
    fn uncertainty_grows_with_age_at_drift_ppm() {
        let mut est = OffsetEstimator::new(4, 100.0);
        let e = path(S, 0, 40 * US, 40 * US, 0);
        est.add(e, None, None);
        let at = |now| est.estimate(now).unwrap().uncertainty_ns;
        // At t1 + 10 s: 40 µs + 100 ppm · (10 s + 40 µs) = 40 µs + 1 ms + 4 ns.
        assert_eq!(at(e.t1 + 10 * S), 40 * US + MS + 4);
        assert_eq!(at(e.t1 + 20 * S) - at(e.t1 + 10 * S), MS);
        // A "now" before the exchange counts as no age.
        assert_eq!(at(0), 40 * US + 4);
    }

    #[test]
    fn drifting_peer_stays_within_the_bound() {
        // The peer's crystal is 50 ppm fast; the estimator assumes at most 100 ppm.
        let theta0 = 3_000 * S as i64;
        let peer = |local: u64| (local as f64 * (1.0 + 50e-6)) as u64 + theta0 as u64;
        let truth = |local: u64| peer(local) as i64 - local as i64;
        let mut rng = Lcg(7);
        let mut est = OffsetEstimator::new(8, 100.0);
        let mut t = 10 * S;
        for _ in 0..100 {
            let out = 100 * US + rng.below(2 * MS);
            let back = 100 * US + rng.below(2 * MS);
            let hold = rng.below(200 * US);
            let e = Exchange {
                t1: t,
                t2: peer(t + out),
                t3: peer(t + out + hold),
                t4: t + out + hold + back,
            };
            assert!(est.add(e, None, None));
            for later in [e.t4, e.t4 + S, e.t4 + 30 * S] {
                let x = est.estimate(later).unwrap();
                let err = (x.offset_ns - truth(later)).unsigned_abs();
                assert!(err <= x.uncertainty_ns, "{err} > {}", x.uncertainty_ns);
            }
            t += S;
        }
        assert_eq!(est.steps(), 0);
    }

    #[test]
    fn system_offset_sign() {
        // At one realtime R the local monotonic clock reads 100 s and the peer's 1100 s.
        let r = 1_700_000_000 * S as i64;
        let local = SysClock {
            rt_minus_mono_ns: r - 100 * S as i64,
            maxerror_ns: 0,
        };
        let peer = SysClock {
            rt_minus_mono_ns: r - 1100 * S as i64,
            maxerror_ns: 0,
        };
        assert_eq!(local.offset_to(&peer), 1000 * S as i64);
        assert_eq!(peer.offset_to(&local), -1000 * (S as i64));
        let x = Estimate {
            offset_ns: local.offset_to(&peer),
            uncertainty_ns: 0,
            source: Source::System,
            delay_out_ns: 0,
            delay_back_ns: 0,
            round_trip_ns: 0,
            at_local_ns: 0,
        };
        assert_eq!(x.to_local(1100 * S), 100 * S);
    }

    #[test]
    fn system_source_wins_only_when_tighter() {
        let truth = 1000 * S as i64;
        let r = 1_700_000_000 * S as i64;
        // The exchange is 1 ms out, 1 ms back: ±1 ms.
        let e = path(100 * S, truth, MS, MS, 0);
        let sys = |err_us: u64| {
            (
                Some(SysClock {
                    rt_minus_mono_ns: r - 100 * S as i64,
                    maxerror_ns: err_us * US,
                }),
                Some(SysClock {
                    rt_minus_mono_ns: r - 1100 * S as i64,
                    maxerror_ns: err_us * US,
                }),
            )
        };

        let mut est = OffsetEstimator::new(4, 0.0);
        let (l, p) = sys(100);
        est.add(e, l, p);
        let x = est.estimate(e.t4).unwrap();
        assert_eq!(x.source, Source::System);
        assert_eq!(x.offset_ns, truth);
        assert_eq!(x.uncertainty_ns, 200 * US);
        assert_eq!((x.delay_out_ns, x.delay_back_ns), (MS, MS));

        let mut est = OffsetEstimator::new(4, 0.0);
        let (l, p) = sys(600);
        est.add(e, l, p);
        let x = est.estimate(e.t4).unwrap();
        assert_eq!((x.source, x.uncertainty_ns), (Source::Exchange, MS));

        // Only one side synchronised: no system estimate.
        for (l, p) in [(sys(1).0, None), (None, sys(1).1)] {
            let mut est = OffsetEstimator::new(4, 0.0);
            est.add(e, l, p);
            assert_eq!(est.estimate(e.t4).unwrap().source, Source::Exchange);
        }

        // The system pair of the most recent exchange counts: a later unsynchronised one drops it.
        let mut est = OffsetEstimator::new(4, 0.0);
        let (l, p) = sys(100);
        est.add(e, l, p);
        est.add(path(101 * S, truth, 2 * MS, 2 * MS, 0), None, None);
        let x = est.estimate(101 * S).unwrap();
        assert_eq!((x.source, x.round_trip_ns), (Source::Exchange, 2 * MS));
    }

    #[test]
    fn system_source_shows_the_path_asymmetry() {
        let truth = 1000 * S as i64;
        let r = 1_700_000_000 * S as i64;
        let e = path(100 * S, truth, 100 * US, 900 * US, 50 * US);
        let l = SysClock {
            rt_minus_mono_ns: r - 100 * S as i64,
            maxerror_ns: 10 * US,
        };
        let p = SysClock {
            rt_minus_mono_ns: r - 1100 * S as i64,
            maxerror_ns: 10 * US,
        };
        let mut est = OffsetEstimator::new(4, 0.0);
        est.add(e, Some(l), Some(p));
        let x = est.estimate(e.t4).unwrap();
        assert_eq!(x.source, Source::System);
        assert_eq!((x.delay_out_ns, x.delay_back_ns), (100 * US, 900 * US));
    }

    #[test]
    fn peer_clock_jump_restarts_the_window() {
        let mut est = OffsetEstimator::new(8, 100.0);
        for i in 0..8 {
            est.add(
                path(S + i * S, 5 * S as i64, 10 * US, 10 * US, 0),
                None,
                None,
            );
        }
        // The peer rebooted: its clock is now 4 s behind ours.
        let after = path(20 * S, -4 * S as i64, 500 * US, 500 * US, 0);
        est.add(after, None, None);
        assert_eq!(est.steps(), 1);
        assert_eq!(est.len(), 1);
        let x = est.estimate(after.t4).unwrap();
        assert_eq!(x.offset_ns, -4 * S as i64);
        // Consistent slower exchanges do not restart it.
        est.add(
            path(21 * S, -4 * S as i64, 900 * US, 100 * US, 0),
            None,
            None,
        );
        assert_eq!((est.steps(), est.len()), (1, 2));
        est.reset();
        assert_eq!(est.estimate(u64::MAX), None);
        assert_eq!(est.accepted(), 10);
    }

    #[test]
    fn to_local_saturates() {
        let x = |offset_ns| Estimate {
            offset_ns,
            uncertainty_ns: 0,
            source: Source::Exchange,
            delay_out_ns: 0,
            delay_back_ns: 0,
            round_trip_ns: 0,
            at_local_ns: 0,
        };
        assert_eq!(x(10).to_local(3), 0);
        assert_eq!(x(-10).to_local(u64::MAX - 3), u64::MAX);
        assert_eq!(x(i64::MIN).to_local(u64::MAX), u64::MAX);
        assert_eq!(x(i64::MAX).to_peer(u64::MAX), u64::MAX);
        assert_eq!(x(-10).to_peer(3), 0);
        assert_eq!(x(-10).to_local(100), 110);
    }

    #[test]
    fn window_zero_and_bad_drift_are_tamed() {
        let mut est = OffsetEstimator::new(0, f64::NAN);
        est.add(path(S, 0, 10, 10, 0), None, None);
        est.add(path(2 * S, 0, 20, 20, 0), None, None);
        assert_eq!(est.len(), 1);
        let x = est.estimate(1000 * S).unwrap();
        assert_eq!((x.round_trip_ns, x.uncertainty_ns), (40, 20));
        let mut est = OffsetEstimator::new(2, -5.0);
        est.add(path(S, 0, 10, 10, 0), None, None);
        assert_eq!(est.estimate(1000 * S).unwrap().uncertainty_ns, 10);
    }

    #[test]
    fn kernel_state_decides_synchronisation() {
        assert_eq!(kernel_error_ns(libc::TIME_OK, 0, 250), Some(250 * US));
        assert_eq!(kernel_error_ns(libc::TIME_OK, 0, -1), Some(0));
        assert_eq!(kernel_error_ns(libc::TIME_ERROR, 0, 250), None);
        assert_eq!(kernel_error_ns(libc::TIME_OK, libc::STA_UNSYNC, 250), None);
        assert_eq!(kernel_error_ns(-1, 0, 250), None);
        assert_eq!(kernel_error_ns(libc::TIME_OK, 0, i64::MAX), Some(u64::MAX));
    }

    #[test]
    fn rt_minus_mono_takes_the_midpoint() {
        assert_eq!(rt_minus_mono(100, 1000, 110), (895, 5));
        // True monotonic at the realtime read is in [100, 101]: rt − mono ∈ [899, 900].
        assert_eq!(rt_minus_mono(100, 1000, 101), (900, 1));
        assert_eq!(rt_minus_mono(100, 1000, 100), (900, 0));
        assert_eq!(rt_minus_mono(0, i128::MAX, 0), (i64::MAX, 0));
    }

    #[test]
    fn system_clock_is_none_or_plausible() {
        if let Some(s) = system_clock() {
            assert_ne!(s.rt_minus_mono_ns, 0);
            assert!(
                s.maxerror_ns < u64::MAX,
                "u64::MAX means unsynchronised on the wire"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn true_offset_is_always_within_the_uncertainty(
            base in (1u64 << 62)..(1u64 << 63),
            truth in -(1i64 << 61)..(1i64 << 61),
            paths in prop::collection::vec((0..2 * S, 0..2 * S, 0..S, 0..10 * S), 1..40),
            window in 1usize..12,
            now_extra in 0..100 * S,
        ) {
            let mut est = OffsetEstimator::new(window, 100.0);
            let mut t1 = base;
            for (out, back, hold, gap) in paths {
                let e = path(t1, truth, out, back, hold.min(MAX_ROUND_TRIP_NS - out - back));
                prop_assert!(e.is_sane());
                prop_assert!(est.add(e, None, None));
                let x = est.estimate(e.t4 + now_extra).unwrap();
                prop_assert!((x.offset_ns - truth).unsigned_abs() <= x.uncertainty_ns);
                t1 = e.t4 + gap;
            }
            prop_assert_eq!(est.steps(), 0);
        }

        #[test]
        fn any_stamps_are_safe(t in any::<(u64, u64, u64, u64)>(), now in any::<u64>()) {
            let e = Exchange { t1: t.0, t2: t.1, t3: t.2, t4: t.3 };
            let mut est = OffsetEstimator::new(2, 100.0);
            prop_assert_eq!(est.add(e, None, None), e.is_sane());
            if e.is_sane() {
                prop_assert!(e.delay_ns() <= MAX_ROUND_TRIP_NS);
                let x = est.estimate(now).unwrap();
                prop_assert_eq!(x.offset_ns, e.offset_ns());
                let _ = x.to_local(now);
            }
        }
    }
}
