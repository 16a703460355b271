//! Validation a consumer applies to every sample before use: finiteness, ranges, counts.
//! A rejected sample is counted by the caller and never used.

use crate::payload::*;

/// Why a sample was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    /// `VALID` is not set, or `CORRUPT` is.
    NotValid,
    /// A count field exceeds its capacity or disagrees with the expected DOF.
    BadCount {
        field: &'static str,
        value: u32,
        expected: u32,
    },
    /// A value is NaN or infinite.
    NonFinite { field: &'static str, index: usize },
    /// A value is outside its allowed range.
    OutOfRange { field: &'static str, index: usize },
    /// The sequence number did not advance (duplicate or replay).
    StaleSequence { last: u64, got: u64 },
    /// The sender's stamp lies in the receiver's future or went backwards.
    BadStamp,
}

impl core::fmt::Display for Reject {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Reject::NotValid => write!(f, "sample not flagged valid (or flagged corrupt)"),
            Reject::BadCount {
                field,
                value,
                expected,
            } => {
                write!(f, "{field} = {value}, expected {expected}")
            }
            Reject::NonFinite { field, index } => write!(f, "{field}[{index}] is not finite"),
            Reject::OutOfRange { field, index } => write!(f, "{field}[{index}] out of range"),
            Reject::StaleSequence { last, got } => {
                write!(f, "sequence {got} does not follow {last}")
            }
            Reject::BadStamp => write!(f, "sender timestamp jumped or went backwards"),
        }
    }
}

/// Expected DOF and per-joint bounds a consumer checks a sample against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub dof: u32,
    /// Absolute bound on any position entry (rad or m).
    pub q_abs_max: f64,
    /// Absolute bound on any velocity entry.
    pub qd_abs_max: f64,
    /// Absolute bound on any force/torque entry.
    pub effort_abs_max: f64,
    /// Absolute bound on a task-space position (m).
    pub x_abs_max: f64,
    /// Task packets: the dimension each channel must have (0: any up to [`MAX_TASK_DIM`]).
    pub channel_dims: [u32; MAX_CHANNELS],
}

impl Limits {
    /// Only finiteness and counts are checked.
    pub const fn unbounded(dof: u32) -> Self {
        Self {
            dof,
            q_abs_max: f64::INFINITY,
            qd_abs_max: f64::INFINITY,
            effort_abs_max: f64::INFINITY,
            x_abs_max: f64::INFINITY,
            channel_dims: [0; MAX_CHANNELS],
        }
    }
    /// Plausibility bounds for a physical device: |q| ≤ 1e3 (platform x/y in m included),
    /// |q̇| ≤ 1e3, |effort| ≤ 1e4, |x| ≤ 1e3.
    pub const fn physical(dof: u32) -> Self {
        Self {
            dof,
            q_abs_max: 1e3,
            qd_abs_max: 1e3,
            effort_abs_max: 1e4,
            x_abs_max: 1e3,
            channel_dims: [0; MAX_CHANNELS],
        }
    }
    /// The same bounds for a task packet whose channels have exactly these dimensions.
    pub fn with_channel_dims(mut self, dims: &[u32]) -> Self {
        self.dof = dims.len().min(MAX_CHANNELS) as u32;
        self.channel_dims = [0; MAX_CHANNELS];
        for (d, s) in self.channel_dims.iter_mut().zip(dims) {
            *d = *s;
        }
        self
    }
}

/// Checks `v[..n]` for finiteness and `|v| ≤ bound`.
pub fn check_slice(field: &'static str, v: &[f64], bound: f64) -> Result<(), Reject> {
    for (index, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Reject::NonFinite { field, index });
        }
        if x.abs() > bound {
            return Err(Reject::OutOfRange { field, index });
        }
    }
    Ok(())
}

fn check_count(
    field: &'static str,
    value: u32,
    expected: u32,
    cap: usize,
) -> Result<usize, Reject> {
    if value as usize > cap || value != expected {
        return Err(Reject::BadCount {
            field,
            value,
            expected,
        });
    }
    Ok(value as usize)
}

/// A payload that can be checked against [`Limits`].
pub trait Validate {
    fn validate(&self, limits: &Limits) -> Result<(), Reject>;
}

impl Validate for JointState {
    fn validate(&self, l: &Limits) -> Result<(), Reject> {
        if !self.header.is_valid() {
            return Err(Reject::NotValid);
        }
        let n = check_count("count", self.count, l.dof, MAX_JOINTS)?;
        if self.wrench_count as usize > 6 {
            return Err(Reject::BadCount {
                field: "wrench_count",
                value: self.wrench_count,
                expected: 6,
            });
        }
        check_slice("q", &self.q[..n], l.q_abs_max)?;
        check_slice("qd", &self.qd[..n], l.qd_abs_max)?;
        check_slice(
            "wrench",
            &self.wrench[..self.wrench_count as usize],
            l.effort_abs_max,
        )
    }
}

impl Validate for JointCommand {
    fn validate(&self, l: &Limits) -> Result<(), Reject> {
        if !self.header.is_valid() {
            return Err(Reject::NotValid);
        }
        let n = check_count("count", self.count, l.dof, MAX_JOINTS)?;
        if self.mode > command_mode::MIXED {
            return Err(Reject::OutOfRange {
                field: "mode",
                index: 0,
            });
        }
        if self.mixed_split > self.count {
            return Err(Reject::OutOfRange {
                field: "mixed_split",
                index: 0,
            });
        }
        check_slice("torque", &self.torque[..n], l.effort_abs_max)?;
        check_slice("velocity", &self.velocity[..n], l.qd_abs_max)
    }
}

fn validate_channels(
    count: u32,
    ch: &[TaskSignal; MAX_CHANNELS],
    l: &Limits,
) -> Result<(), Reject> {
    if count as usize > MAX_CHANNELS || count != l.dof {
        return Err(Reject::BadCount {
            field: "channel_count",
            value: count,
            expected: l.dof,
        });
    }
    for (c, want) in ch[..count as usize].iter().zip(l.channel_dims) {
        if c.dim as usize > MAX_TASK_DIM || (want != 0 && c.dim != want) {
            return Err(Reject::BadCount {
                field: "channels.dim",
                value: c.dim,
                expected: if want != 0 { want } else { MAX_TASK_DIM as u32 },
            });
        }
        let d = c.dim as usize;
        check_slice("channels.x", &c.x[..d], l.x_abs_max)?;
        check_slice("channels.xd", &c.xd[..d], l.qd_abs_max)?;
        check_slice("channels.f", &c.f[..d], l.effort_abs_max)?;
    }
    Ok(())
}

impl Validate for TaskPacket {
    /// `limits.dof` is the expected channel count.
    fn validate(&self, l: &Limits) -> Result<(), Reject> {
        if !self.header.is_valid() {
            return Err(Reject::NotValid);
        }
        validate_channels(self.channel_count, &self.channels, l)
    }
}

/// Tracks one input stream's sequence numbers and stamps: rejects duplicates, replays and stamps
/// that go backwards; counts gaps (lost samples) without rejecting.
#[derive(Debug, Clone, Copy, Default)]
pub struct SequenceGuard {
    last_seq: u64,
    last_stamp_ns: u64,
    /// Samples missing between accepted ones (sum of gaps).
    pub gaps: u64,
    /// Times the sender was seen to restart its sequence.
    pub restarts: u64,
}

impl SequenceGuard {
    /// Accepts `h` if its sequence advances and its stamp does not go backwards nor lie more than
    /// `future_tolerance_ns` beyond `now_ns`. Sequence 0 is never valid (senders count from 1).
    ///
    /// Clock trouble: a stamp that goes backwards or jumps beyond the tolerance is rejected, so a
    /// sender whose clock misbehaves goes stale at its consumer (whose watchdog then applies the
    /// safe state) until its stamps advance again or the consumer [`reset`](Self::reset)s it.
    pub fn check(
        &mut self,
        h: &Header,
        now_ns: u64,
        future_tolerance_ns: u64,
    ) -> Result<(), Reject> {
        if h.seq == 0 {
            return Err(Reject::StaleSequence {
                last: self.last_seq,
                got: 0,
            });
        }
        // A restarted sender counts from 1 again with a newer stamp: accept it as a new stream.
        // A duplicate or replay carries an old stamp and is rejected. Nothing is changed
        // before every check passed (a rejected sample must not erase the history).
        let restarted = self.last_seq != 0 && h.seq <= self.last_seq;
        if restarted && !(h.seq < self.last_seq && h.stamp_ns > self.last_stamp_ns) {
            return Err(Reject::StaleSequence {
                last: self.last_seq,
                got: h.seq,
            });
        }
        if h.stamp_ns < self.last_stamp_ns
            || h.stamp_ns > now_ns.saturating_add(future_tolerance_ns)
        {
            return Err(Reject::BadStamp);
        }
        if self.last_seq != 0 && !restarted {
            self.gaps = self.gaps.saturating_add(h.seq - self.last_seq - 1);
        }
        self.restarts = self.restarts.saturating_add(u64::from(restarted));
        self.last_seq = h.seq;
        self.last_stamp_ns = h.stamp_ns;
        Ok(())
    }
    /// Forgets the stream's history, keeping the counters: the next valid sample starts a new
    /// stream whatever its sequence and stamp. Consumers call it when the input went stale, so a
    /// sender that restarted with another clock base (or whose clock was stepped back) is taken
    /// again; their own age check keeps an old sample from counting as fresh.
    pub fn reset(&mut self) {
        *self = Self {
            gaps: self.gaps,
            restarts: self.restarts,
            ..Self::default()
        };
    }
    pub fn last_seq(&self) -> u64 {
        self.last_seq
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn h(seq: u64, stamp: u64) -> Header {
        Header::valid(seq, stamp, 0)
    }

    #[test]
    fn clock_trouble_is_rejected_and_reset_takes_a_new_stream() {
        let mut g = SequenceGuard::default();
        assert!(g.check(&h(1, 1_000), 1_000, 10).is_ok());
        // the sender's clock jumps far ahead: rejected, history unchanged
        assert_eq!(g.check(&h(2, 1_000_000), 2_000, 10), Err(Reject::BadStamp));
        assert!(g.check(&h(3, 3_000), 3_000, 10).is_ok());
        assert_eq!(g.gaps, 1);
        // the sender's clock goes backwards: rejected until it passes the last stamp
        assert_eq!(g.check(&h(4, 2_500), 4_000, 10), Err(Reject::BadStamp));
        assert_eq!(g.check(&h(5, 2_900), 5_000, 10), Err(Reject::BadStamp));
        assert!(g.check(&h(6, 6_000), 6_000, 10).is_ok());
        // a restarted sender with an older clock base is refused until the consumer resets
        assert!(g.check(&h(1, 10), 7_000, 10).is_err());
        g.reset();
        assert!(g.check(&h(1, 10), 7_000, 10).is_ok());
        // sequence 0 is never valid, not even as the first sample
        let mut g = SequenceGuard::default();
        assert!(g.check(&h(0, 5), 5, 0).is_err());
        assert!(g.check(&h(0, 5), 5, 0).is_err());
        // huge gaps saturate instead of overflowing
        assert!(g.check(&h(1, 5), 5, 0).is_ok());
        assert!(g.check(&h(u64::MAX, 6), 6, 0).is_ok());
        g.reset();
        assert!(g.check(&h(1, 7), 7, 0).is_ok());
        assert!(g.check(&h(u64::MAX, 8), 8, 0).is_ok());
        assert_eq!(g.gaps, u64::MAX);
    }

    proptest! {
        /// Whatever headers arrive: no panic, accepted stamps never go backwards nor beyond the
        /// tolerance, an accepted sequence advances unless it is a restart with a newer stamp,
        /// and an exact repeat of the last accepted header is always rejected.
        #[test]
        fn accepted_headers_are_ordered(
            hs in proptest::collection::vec((0u64..40, 0u64..2_000, any::<bool>()), 1..200),
            tol in 0u64..300,
        ) {
            let mut g = SequenceGuard::default();
            let mut now = 0u64;
            let mut last: Option<Header> = None;
            for (seq, dt, big) in hs {
                now += 7;
                let seq = if big { seq.wrapping_mul(u64::MAX / 39) } else { seq };
                let hd = h(seq, dt.saturating_add(now).saturating_sub(1_000));
                if g.check(&hd, now, tol).is_ok() {
                    prop_assert!(hd.seq != 0);
                    prop_assert!(hd.stamp_ns <= now + tol);
                    if let Some(l) = last {
                        prop_assert!(hd.stamp_ns >= l.stamp_ns);
                        prop_assert!(hd.seq > l.seq || hd.stamp_ns > l.stamp_ns);
                    }
                    prop_assert!(g.check(&hd, now, tol).is_err(), "repeat accepted");
                    last = Some(hd);
                }
            }
        }

        /// An in-order stream with gaps is accepted whole and its gaps are counted exactly.
        #[test]
        fn gaps_are_counted(steps in proptest::collection::vec(1u64..5, 1..100)) {
            let mut g = SequenceGuard::default();
            let (mut seq, mut missing) = (0u64, 0u64);
            for (k, s) in steps.iter().enumerate() {
                if seq != 0 {
                    missing += s - 1;
                }
                seq += s;
                let t = 1 + k as u64;
                prop_assert!(g.check(&h(seq, t), t, 0).is_ok());
            }
            prop_assert_eq!(g.gaps, missing);
        }
    }
}
