//! Configuration of the impairments: serde structs (TOML), defaults and validation.
//!
//! Every struct denies unknown fields, so a typo is an error rather than a silently ignored
//! setting. [`DirectionConfig::validate`] and [`RelayConfig::validate`] check ranges and return a
//! [`ConfigError`] naming the field path, the value and what is allowed. The schema is documented
//! with an example in the [module overview](super).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::trace::TraceError;

/// Largest delay (base + jitter) a link accepts, ms.
pub const MAX_DELAY_MS: f64 = 10_000.0;
/// Largest input sample rate a link can be sized for, Hz.
pub const MAX_INPUT_RATE_HZ: f64 = 100_000.0;
/// Largest rate-limit interval, ms.
pub const MAX_RATE_LIMIT_MS: f64 = 60_000.0;
/// Default queue headroom: a link can be reconfigured up to this delay without reallocating, ms.
pub const DEFAULT_MAX_DELAY_MS: f64 = 1_000.0;
/// Largest profile time (step/ramp instants, sine period), s (about 116 days).
pub const MAX_PROFILE_TIME_S: f64 = 1.0e7;
/// Jitter draws are clipped to ±`JITTER_CLIP` × `jitter.ms` (as netem's distribution tables).
pub const JITTER_CLIP: f64 = 4.0;

/// Which inter-site direction a link models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Operator site → robot site.
    T1,
    /// Robot site → operator site.
    T2,
}

impl Direction {
    /// Config path of this direction (`relay.t1` / `relay.t2`), used to scope errors.
    pub const fn scope(self) -> &'static str {
        match self {
            Direction::T1 => "relay.t1",
            Direction::T2 => "relay.t2",
        }
    }
}

/// The `[relay]` table: both directions and the seed of every random draw.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RelayConfig {
    /// Seed of every random draw; each direction derives its own streams from it.
    pub seed: u64,
    /// Operator → robot.
    pub t1: DirectionConfig,
    /// Robot → operator.
    pub t2: DirectionConfig,
}

/// Impairments of one direction. `Default` is a transparent link (0 delay, no impairment).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DirectionConfig {
    /// Constant delay, ms (with a `step` profile: the delay before the step; with other profiles
    /// it must be 0, the profile defines the delay).
    pub delay_ms: f64,
    /// Random variation around the base delay.
    pub jitter: Option<JitterConfig>,
    /// Time-varying base delay.
    pub profile: Option<ProfileConfig>,
    /// Loss model.
    pub loss: Option<LossConfig>,
    /// Probability that a sample is delivered twice.
    pub duplicate: Option<ProbabilityConfig>,
    /// Probability that a sample is corrupted (see `Corruptible`).
    pub corrupt: Option<ProbabilityConfig>,
    /// Probability that a sample keeps its own release time and may overtake earlier ones.
    /// Absent: the link preserves order.
    pub reorder: Option<ProbabilityConfig>,
    /// Deliver at most one sample per this many ms of release time (0 = off).
    pub rate_limit_ms: f64,
    /// Queue headroom: the largest delay a runtime reconfiguration may ask for without
    /// reallocating, ms. Default [`DEFAULT_MAX_DELAY_MS`]; the queue is always at least large
    /// enough for the configured delays.
    pub max_delay_ms: Option<f64>,
}

/// `[relay.tN.jitter]`: random delay variation, netem-like.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JitterConfig {
    /// Spread, ms: standard deviation for `normal`, half-width for `uniform`, scale for the
    /// Pareto shapes (as netem's tables).
    pub ms: f64,
    /// Shape of the variation.
    #[serde(default)]
    pub distribution: Distribution,
    /// Lag-one correlation of successive draws, 0..1.
    #[serde(default)]
    pub correlation: f64,
}

/// Jitter distribution (netem's names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform in ±ms (netem's default).
    #[default]
    Uniform,
    /// Normal with σ = ms.
    Normal,
    /// Pareto, shape 3, shifted to zero mean and scaled by 4/3 (netem's `pareto` table).
    Pareto,
    /// 0.75·normal + 0.25·pareto shape (netem's `paretonormal`).
    Paretonormal,
}

/// `[relay.tN.profile]`: time-varying base delay; time 0 is the first sample after construction
/// or after a reconfiguration that changes the profile (or `Link::set_epoch`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ProfileConfig {
    /// `delay_ms` until `at_s`, then `to_ms`.
    Step {
        /// Instant of the step, s.
        at_s: f64,
        /// Delay after the step, ms.
        to_ms: f64,
    },
    /// `from_ms` until `t0_s`, linear to `to_ms` at `t1_s`, then `to_ms`.
    Ramp {
        /// Start of the ramp, s.
        t0_s: f64,
        /// End of the ramp, s (≥ t0_s).
        t1_s: f64,
        /// Delay before and at the start, ms.
        from_ms: f64,
        /// Delay at the end and after, ms.
        to_ms: f64,
    },
    /// `mean_ms + amplitude_ms · sin(2π t / period_s)`.
    Sine {
        /// Mean delay, ms.
        mean_ms: f64,
        /// Amplitude, ms (≤ mean_ms).
        amplitude_ms: f64,
        /// Period, s (> 0).
        period_s: f64,
    },
    /// Replay of a delay trace file, read at construction (see `parse_trace`).
    Trace {
        /// File path (relative paths are relative to the process's working directory; see
        /// [`RelayConfig::resolve_paths`]).
        path: PathBuf,
        /// Start over at the end (default: hold the last value).
        #[serde(default)]
        repeat: bool,
    },
}

/// `[relay.tN.loss]`: loss model.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LossConfig {
    /// Independent loss with probability `p`.
    Bernoulli {
        /// Loss probability, 0..1.
        p: f64,
    },
    /// Two-state Markov (bursty) loss; stationary loss rate
    /// `(p_bg·loss_in_good + p_gb·loss_in_bad) / (p_gb + p_bg)`.
    GilbertElliott {
        /// Per-sample probability good → bad.
        p_good_to_bad: f64,
        /// Per-sample probability bad → good.
        p_bad_to_good: f64,
        /// Loss probability in the good state (default 0).
        #[serde(default)]
        loss_in_good: f64,
        /// Loss probability in the bad state (default 1).
        #[serde(default = "one")]
        loss_in_bad: f64,
    },
}

fn one() -> f64 {
    1.0
}

/// A table with a single `probability` (duplicate, corrupt, reorder).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbabilityConfig {
    /// Per-sample probability, 0..1.
    pub probability: f64,
}

/// A value named in a [`ConfigError`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldValue {
    /// A number.
    Num(f64),
    /// A short description of a non-numeric value.
    Text(&'static str),
}

impl fmt::Display for FieldValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FieldValue::Num(v) => write!(f, "{v}"),
            FieldValue::Text(t) => f.write_str(t),
        }
    }
}

/// Why a configuration was refused. Constructing one never allocates except for trace errors
/// (which only occur at construction).
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigError {
    /// A field's value is outside what is allowed.
    Invalid {
        /// Config path of the direction (`relay.t1`), empty if unknown.
        scope: &'static str,
        /// Field path inside the direction (`jitter.correlation`).
        field: &'static str,
        /// The refused value.
        value: FieldValue,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The preallocated queue of a running link cannot hold the requested delay.
    Capacity {
        /// Config path of the direction, empty if unknown.
        scope: &'static str,
        /// Largest delay the new configuration can produce, ms.
        needed_ms: f64,
        /// Largest delay the link was sized for, ms.
        capacity_ms: f64,
        /// Queue slots the new configuration needs.
        needed_slots: usize,
        /// Queue slots the link has.
        capacity_slots: usize,
    },
    /// A trace profile other than the one loaded at construction was requested at runtime.
    TraceNotLoaded {
        /// Config path of the direction, empty if unknown.
        scope: &'static str,
    },
    /// A delay trace file could not be read or parsed.
    Trace {
        /// Config path of the direction, empty if unknown.
        scope: &'static str,
        /// The file.
        path: PathBuf,
        /// What went wrong, with the line number.
        error: TraceError,
    },
}

impl ConfigError {
    /// Shorthand for [`ConfigError::Invalid`] without a scope.
    pub const fn invalid(field: &'static str, value: FieldValue, allowed: &'static str) -> Self {
        ConfigError::Invalid {
            scope: "",
            field,
            value,
            allowed,
        }
    }

    /// The same error, scoped to a direction's config path (e.g. `relay.t1`).
    pub fn with_scope(mut self, new_scope: &'static str) -> Self {
        match &mut self {
            ConfigError::Invalid { scope, .. }
            | ConfigError::Capacity { scope, .. }
            | ConfigError::TraceNotLoaded { scope }
            | ConfigError::Trace { scope, .. } => *scope = new_scope,
        }
        self
    }

    /// Field path inside the direction that the error is about.
    pub fn field(&self) -> &'static str {
        match self {
            ConfigError::Invalid { field, .. } => field,
            ConfigError::Capacity { .. } => "max_delay_ms",
            ConfigError::TraceNotLoaded { .. } | ConfigError::Trace { .. } => "profile.path",
        }
    }
}

struct Scoped<'a>(&'a str, &'a str);

impl fmt::Display for Scoped<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            f.write_str(self.1)
        } else {
            write!(f, "{}.{}", self.0, self.1)
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Invalid {
                scope,
                field,
                value,
                allowed,
            } => write!(
                f,
                "{} = {value} is not allowed: {allowed}",
                Scoped(scope, field)
            ),
            ConfigError::Capacity {
                scope,
                needed_ms,
                capacity_ms,
                needed_slots,
                capacity_slots,
            } => write!(
                f,
                "{}: delays up to {needed_ms} ms need {needed_slots} queue slots but the link was \
                 built for {capacity_ms} ms ({capacity_slots} slots); capacity limit — restart \
                 the relay with a larger max_delay_ms",
                Scoped(scope, "max_delay_ms")
            ),
            ConfigError::TraceNotLoaded { scope } => write!(
                f,
                "{}: this trace was not loaded when the link was built; trace files are read at \
                 construction only, so at runtime only the start-up trace can be applied",
                Scoped(scope, "profile.path")
            ),
            ConfigError::Trace { scope, path, error } => write!(
                f,
                "{} = {:?}: {error}",
                Scoped(scope, "profile.path"),
                path.display().to_string()
            ),
        }
    }
}

impl std::error::Error for ConfigError {}

/// Checks that `v` is finite and in `[lo, hi]`.
pub(crate) fn check_range(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, FieldValue::Num(v), allowed))
    }
}

fn check_prob(field: &'static str, v: f64) -> Result<(), ConfigError> {
    check_range(
        field,
        v,
        0.0,
        1.0,
        "a probability: a finite number in [0, 1]",
    )
}

const DELAY_ALLOWED: &str = "a finite delay in [0, 10000] ms";
const TIME_ALLOWED: &str = "a finite time in [0, 1e7] s";

fn check_delay(field: &'static str, v: f64) -> Result<(), ConfigError> {
    check_range(field, v, 0.0, MAX_DELAY_MS, DELAY_ALLOWED)
}

fn check_time(field: &'static str, v: f64) -> Result<(), ConfigError> {
    check_range(field, v, 0.0, MAX_PROFILE_TIME_S, TIME_ALLOWED)
}

impl DirectionConfig {
    /// Checks every field's range; the error names the field path (without the direction
    /// scope, see [`RelayConfig::validate`]), the value and what is allowed.
    ///
    /// A trace profile's file is checked when the link is built.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_delay("delay_ms", self.delay_ms)?;
        if let Some(j) = &self.jitter {
            check_range(
                "jitter.ms",
                j.ms,
                0.0,
                MAX_DELAY_MS,
                "a finite spread in [0, 10000] ms",
            )?;
            check_range(
                "jitter.correlation",
                j.correlation,
                0.0,
                1.0,
                "a finite correlation in [0, 1]",
            )?;
        }
        if let Some(p) = &self.profile {
            let needs_zero_delay = !matches!(p, ProfileConfig::Step { .. });
            if needs_zero_delay && self.delay_ms != 0.0 {
                return Err(ConfigError::invalid(
                    "delay_ms",
                    FieldValue::Num(self.delay_ms),
                    "0 (or absent) with a ramp, sine or trace profile: the profile defines the \
                     delay",
                ));
            }
            match p {
                ProfileConfig::Step { at_s, to_ms } => {
                    check_time("profile.at_s", *at_s)?;
                    check_delay("profile.to_ms", *to_ms)?;
                }
                ProfileConfig::Ramp {
                    t0_s,
                    t1_s,
                    from_ms,
                    to_ms,
                } => {
                    check_time("profile.t0_s", *t0_s)?;
                    check_time("profile.t1_s", *t1_s)?;
                    if t1_s < t0_s {
                        return Err(ConfigError::invalid(
                            "profile.t1_s",
                            FieldValue::Num(*t1_s),
                            "a time ≥ profile.t0_s",
                        ));
                    }
                    check_delay("profile.from_ms", *from_ms)?;
                    check_delay("profile.to_ms", *to_ms)?;
                }
                ProfileConfig::Sine {
                    mean_ms,
                    amplitude_ms,
                    period_s,
                } => {
                    check_delay("profile.mean_ms", *mean_ms)?;
                    check_range(
                        "profile.amplitude_ms",
                        *amplitude_ms,
                        0.0,
                        *mean_ms,
                        "a finite amplitude in [0, profile.mean_ms] (a delay cannot be negative)",
                    )?;
                    if !(period_s.is_finite() && *period_s > 0.0 && *period_s <= MAX_PROFILE_TIME_S)
                    {
                        return Err(ConfigError::invalid(
                            "profile.period_s",
                            FieldValue::Num(*period_s),
                            "a finite period in (0, 1e7] s",
                        ));
                    }
                    check_delay(
                        "profile.mean_ms + profile.amplitude_ms",
                        mean_ms + amplitude_ms,
                    )?;
                }
                ProfileConfig::Trace { path, .. } => {
                    if path.as_os_str().is_empty() {
                        return Err(ConfigError::invalid(
                            "profile.path",
                            FieldValue::Text("\"\""),
                            "the path of a delay trace file",
                        ));
                    }
                }
            }
        }
        match &self.loss {
            None => {}
            Some(LossConfig::Bernoulli { p }) => check_prob("loss.p", *p)?,
            Some(LossConfig::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_in_good,
                loss_in_bad,
            }) => {
                check_prob("loss.p_good_to_bad", *p_good_to_bad)?;
                check_prob("loss.p_bad_to_good", *p_bad_to_good)?;
                check_prob("loss.loss_in_good", *loss_in_good)?;
                check_prob("loss.loss_in_bad", *loss_in_bad)?;
            }
        }
        if let Some(d) = &self.duplicate {
            check_prob("duplicate.probability", d.probability)?;
        }
        if let Some(c) = &self.corrupt {
            check_prob("corrupt.probability", c.probability)?;
        }
        if let Some(r) = &self.reorder {
            check_prob("reorder.probability", r.probability)?;
        }
        check_range(
            "rate_limit_ms",
            self.rate_limit_ms,
            0.0,
            MAX_RATE_LIMIT_MS,
            "a finite interval in [0, 60000] ms (0 = off)",
        )?;
        if let Some(m) = self.max_delay_ms {
            check_delay("max_delay_ms", m)?;
        }
        let worst = self.jitter_margin_ms() + self.static_max_base_ms().unwrap_or(0.0);
        if worst.is_nan() || worst > MAX_DELAY_MS {
            return Err(ConfigError::invalid(
                "jitter.ms",
                FieldValue::Num(self.jitter.map_or(0.0, |j| j.ms)),
                "small enough that the largest base delay + 4·jitter.ms stays ≤ 10000 ms",
            ));
        }
        Ok(())
    }

    /// Largest amount jitter can add to the base delay, ms.
    pub(crate) fn jitter_margin_ms(&self) -> f64 {
        self.jitter.map_or(0.0, |j| JITTER_CLIP * j.ms)
    }

    /// Largest base delay of the constant or analytic profile, ms; `None` for a trace (known once
    /// the file is loaded).
    pub(crate) fn static_max_base_ms(&self) -> Option<f64> {
        match &self.profile {
            None => Some(self.delay_ms),
            Some(ProfileConfig::Step { to_ms, .. }) => Some(self.delay_ms.max(*to_ms)),
            Some(ProfileConfig::Ramp { from_ms, to_ms, .. }) => Some(from_ms.max(*to_ms)),
            Some(ProfileConfig::Sine {
                mean_ms,
                amplitude_ms,
                ..
            }) => Some(mean_ms + amplitude_ms),
            Some(ProfileConfig::Trace { .. }) => None,
        }
    }

    /// The trace file this configuration needs, if any.
    pub fn trace_path(&self) -> Option<&Path> {
        match &self.profile {
            Some(ProfileConfig::Trace { path, .. }) => Some(path),
            _ => None,
        }
    }
}

/// splitmix64: decorrelates seeds derived from one another.
pub(crate) fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

impl RelayConfig {
    /// Parses the `[relay]` table of a TOML document (other top-level tables are ignored; a
    /// missing `[relay]` table gives the default). Does not validate.
    pub fn from_toml_str(text: &str) -> Result<Self, toml::de::Error> {
        #[derive(Deserialize)]
        struct Doc {
            #[serde(default)]
            relay: RelayConfig,
        }
        toml::from_str::<Doc>(text).map(|d| d.relay)
    }

    /// Validates both directions; errors are scoped (`relay.t1.jitter.ms`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.t1
            .validate()
            .map_err(|e| e.with_scope(Direction::T1.scope()))?;
        self.t2
            .validate()
            .map_err(|e| e.with_scope(Direction::T2.scope()))
    }

    /// The configuration of one direction.
    pub fn direction(&self, d: Direction) -> &DirectionConfig {
        match d {
            Direction::T1 => &self.t1,
            Direction::T2 => &self.t2,
        }
    }

    /// The seed of one direction's link, derived from [`RelayConfig::seed`] so the directions
    /// draw independent streams.
    pub fn link_seed(&self, d: Direction) -> u64 {
        let salt = match d {
            Direction::T1 => 0x7431_7431_7431_7431,
            Direction::T2 => 0x7432_7432_7432_7432,
        };
        splitmix64(self.seed ^ salt)
    }

    /// Makes relative trace paths relative to `base_dir` (usually the config file's directory).
    pub fn resolve_paths(&mut self, base_dir: &Path) {
        for d in [&mut self.t1, &mut self.t2] {
            if let Some(ProfileConfig::Trace { path, .. }) = &mut d.profile {
                if path.is_relative() {
                    *path = base_dir.join(&*path);
                }
            }
        }
    }
}
