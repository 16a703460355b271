//! Impairments of one relay hop: what `tandem-relay` does to a sample between two sites.
//!
//! A [`Link`] models one hop: one `[[link]]` of the deployment, from one site to another (in a
//! two-site file, `t1` operator→robot and `t2` robot→operator). The caller pushes each sample as
//! it arrives together with its own clock's time (`now_ns`, monotonic nanoseconds, wall or
//! stepped) and pops whatever is due. Nothing here reads a clock, does I/O (except reading a trace
//! file at construction), logs, or allocates after construction; every outcome is returned as a
//! value or counted in [`LinkStats`].
//!
//! Per sample, in this order:
//! 1. **delay**: base delay from `delay_ms` or a time-varying [`ProfileConfig`], plus **jitter**
//!    drawn from a distribution with optional lag-one correlation (see [`jitter`]); the result is
//!    clamped to ≥ 0.
//! 2. **loss**: Bernoulli or Gilbert–Elliott; a lost sample is counted and not queued.
//! 3. **order**: by default the link is a serial line: release = max(arrival + delay, previous
//!    release). With `reorder.probability` a selected sample keeps its own release time and may
//!    overtake earlier ones.
//! 4. **corruption**: the stored copy is perturbed through [`Corruptible`], so the receiver can
//!    detect and reject it.
//! 5. **duplication**: a second copy follows the original with the same release time (own
//!    corruption draw).
//! 6. **rate limit** (on delivery): at most one sample per `rate_limit_ms` of release time; the
//!    others are dropped and counted.
//!
//! Every random draw comes from a per-concern PCG stream derived from one `seed`, so the same seed
//! and the same inputs give the same delivery sequence, and enabling e.g. loss does not change the
//! delays drawn for the samples (jitter is drawn for every received sample).
//!
//! # Configuration (TOML)
//!
//! ```toml
//! [relay]
//! seed = 42                       # every random draw derives from this (per link: see below)
//!
//! [[link]]                        # one hop; name, from and to are the topology's
//! name = "t1"
//! from = "local"
//! to = "remote"
//! delay_ms = 50.0                 # constant delay (default 0)
//! rate_limit_ms = 0.0             # deliver at most one sample per N ms (0 = off)
//! max_delay_ms = 1000.0           # queue headroom for runtime `set --delay` (default 1000)
//! jitter = { ms = 5.0, distribution = "normal", correlation = 0.25 }
//! #   ms: sigma (normal) / half-width (uniform), as netem
//! #   distribution: uniform (default) | normal | pareto | paretonormal
//! #   correlation: 0..1, lag-one correlation of successive draws
//! loss = { model = "gilbert-elliott", p_good_to_bad = 0.01, p_bad_to_good = 0.3 }
//! #   or { model = "bernoulli", p = 0.01 }; loss_in_good (default 0), loss_in_bad (default 1)
//! duplicate = { probability = 0.001 }
//! corrupt = { probability = 0.0001 }
//! reorder = { probability = 0.01 } # off unless present: order-preserving by default
//!
//! [[link]]
//! name = "t2"
//! from = "remote"
//! to = "local"
//! delay_ms = 70.0
//! [link.profile]                  # time-varying base delay of this link; time 0 = first sample
//! kind = "step"                   # step: delay_ms before at_s, to_ms after
//! at_s = 10.0
//! to_ms = 120.0
//! # kind = "ramp",  t0_s, t1_s, from_ms, to_ms      (delay_ms must be 0)
//! # kind = "sine",  mean_ms, amplitude_ms, period_s (delay_ms must be 0)
//! # kind = "trace", path = "delays.csv", repeat = false (delay_ms must be 0)
//! ```
//!
//! Every key of a `[[link]]` other than `name`, `from` and `to` is one of the hop's impairments
//! ([`DirectionConfig`]; unknown keys are refused, the error names the link and the field). A file
//! of the earlier layout (`[relay.t1]`, `[relay.t2]` tables of the same keys) is migrated by the
//! runtime into links `t1` and `t2`. Each link's random streams are seeded with
//! `splitmix64(seed ^ salt)`, where the salt of `t1`/`t2` is the earlier relay's (so earlier files
//! draw the same streams) and that of any other name is the FNV-1a hash of the name (see
//! [`link_salt`]). Relative trace paths are relative to the deployment file's directory.
//!
//! A trace file is either one delay in ms per line at the input sample rate, or CSV
//! `time_s,delay_ms` (optional header) interpolated linearly; `#` starts a comment. See
//! [`parse_trace`].
//!
//! # Jitter, correlation and order
//!
//! Jitter is drawn per sample (see [`jitter`]: a correlated standard-normal process mapped onto
//! the configured distribution, so `correlation` never changes the spread). The drawn delay gives
//! the sample's *own* release time `arrival + delay`. An order-preserving link then holds each
//! sample behind the previous one: `release = max(own, previous release)`. So with jitter much
//! larger than the sample period and little correlation, the delivered delay is close to the
//! running maximum of recent draws (mean shifted up, lower tail cut, spread reduced), as on a
//! real serial link; with strong correlation successive draws differ by less than a sample period
//! and the hold rarely engages. Both are visible in [`LinkStats`]: `drawn_delay` (the model) and
//! `measured_delay` (what left the link). [`Delivered`] carries `drawn_delay_ns` and the
//! scheduled `intended_release_ns`.
//!
//! With `reorder.probability = p`, a selected sample keeps its own release time; it overtakes
//! only if that is earlier than the previous release, so reordering needs jitter (or a falling
//! delay profile): with constant delay nothing reorders (unlike netem, which sends selected
//! packets without delay). `LinkStats::reordered` counts delivered samples that overtook.
//!
//! # Capacity
//!
//! A link's queue is allocated once: [`capacity_for`]`(max_delay_ms, input_rate_hz)` slots
//! (samples in flight, plus 1/8 + 16 margin), doubled with duplication, where `max_delay_ms` is
//! the larger of the configuration's worst case (largest base delay + 4·`jitter.ms`, the clip of
//! every distribution) and the `max_delay_ms` headroom (default 1 s). Order preservation cannot
//! grow the queue beyond that: every release is at most `arrival + max delay`. A runtime
//! [`Link::reconfigure`] that would need more slots is refused with [`ConfigError::Capacity`];
//! input faster than the nominal rate that fills the queue drops samples as `dropped_overflow`.

pub mod config;
pub mod jitter;
pub mod link;
pub mod loss;
pub mod profile;
pub mod queue;
pub mod rng;
pub mod stats;
pub mod trace;

pub use config::{
    link_salt, link_seed, ConfigError, DirectionConfig, Distribution, FieldValue, JitterConfig,
    LinkImpairments, LossConfig, ProbabilityConfig, ProfileConfig, RelayConfig, RelaySettings,
    DEFAULT_MAX_DELAY_MS, MAX_DELAY_MS, MAX_INPUT_RATE_HZ, MAX_RATE_LIMIT_MS, T1_SALT, T2_SALT,
};
pub use link::{Corruptible, Delivered, DropCause, Link, PushOutcome};
pub use queue::{capacity_for, DelayQueue, Entry, QueueFull};
pub use stats::{DelayHistogram, DelaySummary, LinkStats};
pub use trace::{parse_trace, Trace, TraceError, TraceErrorKind};
