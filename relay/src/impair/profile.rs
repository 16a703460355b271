//! Delay profiles: the base delay as a function of time since the profile's start.

use super::config::{DirectionConfig, ProfileConfig};
use super::trace::Trace;

const NS_PER_S: f64 = 1e9;

/// Compiled base-delay profile (validated parameters, times in ns since the epoch, delays ms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// Constant delay.
    Constant {
        /// Delay, ms.
        ms: f64,
    },
    /// `before_ms` until `at_ns`, then `after_ms`.
    Step {
        /// Step instant.
        at_ns: u64,
        /// Delay before, ms.
        before_ms: f64,
        /// Delay from the step on, ms.
        after_ms: f64,
    },
    /// Linear ramp between two instants.
    Ramp {
        /// Start.
        t0_ns: u64,
        /// End.
        t1_ns: u64,
        /// Delay up to the start, ms.
        from_ms: f64,
        /// Delay from the end on, ms.
        to_ms: f64,
    },
    /// Sinusoid.
    Sine {
        /// Mean, ms.
        mean_ms: f64,
        /// Amplitude, ms.
        amplitude_ms: f64,
        /// Period, s.
        period_s: f64,
    },
    /// Replay of the link's loaded trace.
    Trace {
        /// Start over at the end.
        repeat: bool,
    },
}

fn s_to_ns(s: f64) -> u64 {
    // Saturating float→int conversion; validated inputs are small and finite.
    (s * NS_PER_S).round() as u64
}

impl Profile {
    /// Compiles the base-delay part of a validated direction configuration.
    pub fn from_config(cfg: &DirectionConfig) -> Self {
        match &cfg.profile {
            None => Profile::Constant { ms: cfg.delay_ms },
            Some(ProfileConfig::Step { at_s, to_ms }) => Profile::Step {
                at_ns: s_to_ns(*at_s),
                before_ms: cfg.delay_ms,
                after_ms: *to_ms,
            },
            Some(ProfileConfig::Ramp {
                t0_s,
                t1_s,
                from_ms,
                to_ms,
            }) => Profile::Ramp {
                t0_ns: s_to_ns(*t0_s),
                t1_ns: s_to_ns(*t1_s),
                from_ms: *from_ms,
                to_ms: *to_ms,
            },
            Some(ProfileConfig::Sine {
                mean_ms,
                amplitude_ms,
                period_s,
            }) => Profile::Sine {
                mean_ms: *mean_ms,
                amplitude_ms: *amplitude_ms,
                period_s: *period_s,
            },
            Some(ProfileConfig::Trace { repeat, .. }) => Profile::Trace { repeat: *repeat },
        }
    }

    /// Whether the profile depends on time (and so on the epoch).
    pub fn is_time_varying(&self) -> bool {
        !matches!(self, Profile::Constant { .. })
    }

    /// Base delay at `t_ns` after the epoch, ms. `trace` is the link's loaded trace.
    pub fn base_ms(&self, t_ns: u64, trace: Option<&Trace>, rate_hz: f64) -> f64 {
        match *self {
            Profile::Constant { ms } => ms,
            Profile::Step {
                at_ns,
                before_ms,
                after_ms,
            } => {
                if t_ns >= at_ns {
                    after_ms
                } else {
                    before_ms
                }
            }
            Profile::Ramp {
                t0_ns,
                t1_ns,
                from_ms,
                to_ms,
            } => {
                if t_ns <= t0_ns {
                    from_ms
                } else if t_ns >= t1_ns {
                    to_ms
                } else {
                    let f = (t_ns - t0_ns) as f64 / (t1_ns - t0_ns) as f64;
                    from_ms + (to_ms - from_ms) * f
                }
            }
            Profile::Sine {
                mean_ms,
                amplitude_ms,
                period_s,
            } => {
                // f64 holds ns exactly up to ~104 days, enough for the phase of any run.
                let phase = (t_ns as f64 / (period_s * NS_PER_S)).fract();
                mean_ms + amplitude_ms * (std::f64::consts::TAU * phase).sin()
            }
            Profile::Trace { repeat } => trace.map_or(0.0, |tr| {
                tr.value_at(t_ns as f64 / NS_PER_S, rate_hz, repeat)
            }),
        }
    }

    /// Largest base delay the profile can produce, ms.
    pub fn max_ms(&self, trace: Option<&Trace>) -> f64 {
        match *self {
            Profile::Constant { ms } => ms,
            Profile::Step {
                before_ms,
                after_ms,
                ..
            } => before_ms.max(after_ms),
            Profile::Ramp { from_ms, to_ms, .. } => from_ms.max(to_ms),
            Profile::Sine {
                mean_ms,
                amplitude_ms,
                ..
            } => mean_ms + amplitude_ms,
            Profile::Trace { .. } => trace.map_or(0.0, Trace::max_ms),
        }
    }
}
