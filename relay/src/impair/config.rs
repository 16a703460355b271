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
use tandem_runtime::FieldError;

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

/// The `[relay]` table as written: the settings every hop shares. The hops themselves are the
/// deployment's `[[link]]` entries (see [`RelayConfig::from_deployment`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RelaySettings {
    /// Seed of every random draw; each link derives its own streams from it
    /// (see [`link_seed`]).
    pub seed: u64,
}

/// What the relay runs: the shared seed and one entry per `[[link]]` of the deployment, in file
/// order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RelayConfig {
    /// Seed of every random draw; each link derives its own streams from it.
    pub seed: u64,
    /// One hop per link, in file order.
    pub links: Vec<LinkImpairments>,
}

/// One hop: the link's name (`[[link]] name`, also its service name component) and its
/// impairments (every key of the `[[link]]` entry other than `name`, `from` and `to`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkImpairments {
    /// The link's name, e.g. `t1`.
    pub name: String,
    /// The hop's impairments.
    pub cfg: DirectionConfig,
}

/// Impairments of one hop (one direction of one link). `Default` is a transparent link (0 delay,
/// no impairment).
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

/// `jitter` (`[link.jitter]`, earlier `[relay.tN.jitter]`): random delay variation, netem-like.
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

/// `profile` (`[link.profile]`, earlier `[relay.tN.profile]`): time-varying base delay; time 0
/// is the first sample after construction or after a reconfiguration that changes the profile
/// (or `Link::set_epoch`).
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

/// `loss` (`[link.loss]`, earlier `[relay.tN.loss]`): loss model.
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
        /// Config path the field is inside, empty if none (the relay names the link around it,
        /// see [`ConfigError::in_link`]).
        scope: &'static str,
        /// Field path inside the hop's impairments (`jitter.correlation`).
        field: &'static str,
        /// The refused value.
        value: FieldValue,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The preallocated queue of a running link cannot hold the requested delay.
    Capacity {
        /// Config path the field is inside, empty if none.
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
        /// Config path the field is inside, empty if none.
        scope: &'static str,
    },
    /// A delay trace file could not be read or parsed.
    Trace {
        /// Config path the field is inside, empty if none.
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

    /// The same error, scoped to a config path (prefixed to the field in the message).
    pub fn with_scope(mut self, new_scope: &'static str) -> Self {
        match &mut self {
            ConfigError::Invalid { scope, .. }
            | ConfigError::Capacity { scope, .. }
            | ConfigError::TraceNotLoaded { scope }
            | ConfigError::Trace { scope, .. } => *scope = new_scope,
        }
        self
    }

    /// Field path inside the hop's impairments that the error is about.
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

impl From<ConfigError> for tandem_runtime::Error {
    fn from(e: ConfigError) -> Self {
        Self::new(e)
    }
}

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
    /// Checks every field's range; the error names the field path (without the link,
    /// see [`RelayConfig::validate`]), the value and what is allowed.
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

/// Salt of the earlier relay's T1 (operator → robot) streams, kept for links named `t1`.
pub const T1_SALT: u64 = 0x7431_7431_7431_7431;
/// Salt of the earlier relay's T2 (robot → operator) streams, kept for links named `t2`.
pub const T2_SALT: u64 = 0x7432_7432_7432_7432;

/// The salt a link's seed is derived with: for `t1` and `t2` the salts of the earlier
/// two-direction relay ([`T1_SALT`], [`T2_SALT`]), so a file written before `[[link]]` entries
/// (migrated to links `t1` and `t2`) draws exactly the same random streams as before; for any
/// other name the 64-bit FNV-1a hash of the name's UTF-8 bytes (offset basis
/// `0xcbf2_9ce4_8422_2325`, prime `0x100_0000_01b3`). Link names are unique within a file, so
/// links draw independent streams.
pub fn link_salt(name: &str) -> u64 {
    match name {
        "t1" => T1_SALT,
        "t2" => T2_SALT,
        _ => name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        }),
    }
}

/// The seed of a link's random streams: `splitmix64(seed ^ link_salt(name))`.
pub fn link_seed(seed: u64, name: &str) -> u64 {
    splitmix64(seed ^ link_salt(name))
}

impl ConfigError {
    /// The error as a [`FieldError`] of link `index` (file order) named `link`: the path is
    /// `link[index].<field>`, the link's name ends what is allowed. Allocates: for set-up and
    /// reload paths, not for cycles.
    pub fn in_link(&self, index: usize, link: &str) -> FieldError {
        let scope = format!("link[{index}]");
        let path = |field: &str| Scoped(&scope, field).to_string();
        let named = |allowed: String| format!("{allowed} (link {link:?})");
        match self {
            ConfigError::Invalid {
                field,
                value,
                allowed,
                ..
            } => FieldError::new(path(field), value.to_string(), named((*allowed).to_owned())),
            ConfigError::Capacity {
                needed_ms,
                capacity_ms,
                needed_slots,
                capacity_slots,
                ..
            } => FieldError::new(
                path("max_delay_ms"),
                format!("{needed_ms} ms ({needed_slots} queue slots)"),
                named(format!(
                    "at most {capacity_ms} ms ({capacity_slots} slots), what the link was built \
                     for; capacity limit — restart the relay with a larger max_delay_ms"
                )),
            ),
            ConfigError::TraceNotLoaded { .. } => FieldError::without_value(
                path("profile.path"),
                named(
                    "the trace loaded when the link was built: trace files are read at \
                     construction only"
                        .to_owned(),
                ),
            ),
            ConfigError::Trace {
                path: file, error, ..
            } => FieldError::new(
                path("profile.path"),
                format!("{:?}", file.display().to_string()),
                named(format!("a readable delay trace ({error})")),
            ),
        }
    }
}

/// Reads one link's impairments (`deny_unknown_fields` throughout). On error, finds the entry's
/// top-level key that is refused (each key alone, as every field has a default) so the error can
/// name it.
fn parse_link(
    index: usize,
    name: &str,
    params: &toml::Table,
) -> Result<DirectionConfig, FieldError> {
    let parse = |t: &toml::Table| toml::Value::Table(t.clone()).try_into::<DirectionConfig>();
    parse(params).map_err(|e| {
        let key = params.iter().find_map(|(k, v)| {
            let one: toml::Table = [(k.clone(), v.clone())].into_iter().collect();
            parse(&one).is_err().then(|| k.clone())
        });
        let path = match key {
            Some(k) => format!("link[{index}].{k}"),
            None => format!("link[{index}]"),
        };
        FieldError::without_value(path, format!("{} (link {name:?})", e.message().trim()))
    })
}

impl RelayConfig {
    /// The relay's configuration of a deployment: the seed from `[relay]` and one hop per
    /// `[[link]]` (in file order), each link's impairments read with unknown fields refused and
    /// validated. Errors name the link and the field. Relative trace paths are kept as written
    /// (see [`RelayConfig::resolve_paths`]).
    pub fn from_deployment(dep: &tandem_runtime::DeploymentConfig) -> Result<Self, FieldError> {
        let settings: RelaySettings = if dep.relay.is_empty() {
            RelaySettings::default()
        } else {
            toml::Value::Table(dep.relay.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    FieldError::without_value("relay", e.message().trim())
                })?
        };
        let links = dep
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                Ok(LinkImpairments {
                    name: l.name.clone(),
                    cfg: parse_link(i, &l.name, &l.params)?,
                })
            })
            .collect::<Result<Vec<_>, FieldError>>()?;
        let cfg = RelayConfig {
            seed: settings.seed,
            links,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses and validates a whole deployment file's text (see [`Self::from_deployment`]).
    pub fn from_toml_str(text: &str) -> Result<Self, FieldError> {
        let dep = tandem_runtime::DeploymentConfig::from_toml(text)?;
        Self::from_deployment(&dep)
    }

    /// Validates every link; errors name the link and the field (`link[0].jitter.ms = -1: … (link "t1")`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (i, l) in self.links.iter().enumerate() {
            l.cfg.validate().map_err(|e| e.in_link(i, &l.name))?;
        }
        Ok(())
    }

    /// Index of the link named `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The impairments of the link named `name`.
    pub fn get(&self, name: &str) -> Option<&DirectionConfig> {
        self.links.iter().find(|l| l.name == name).map(|l| &l.cfg)
    }

    /// The links' names, in file order.
    pub fn names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// The seed of a link's random streams, derived from [`RelayConfig::seed`] and the link's
    /// name (see [`link_salt`]: `t1`/`t2` keep the earlier relay's streams).
    pub fn link_seed(&self, name: &str) -> u64 {
        link_seed(self.seed, name)
    }

    /// Makes every link's relative trace path relative to `base_dir` (usually the config file's
    /// directory).
    pub fn resolve_paths(&mut self, base_dir: &Path) {
        for l in &mut self.links {
            if let Some(ProfileConfig::Trace { path, .. }) = &mut l.cfg.profile {
                if path.is_relative() {
                    *path = base_dir.join(&*path);
                }
            }
        }
    }
}
