//! tandem-relay: impairment models and the delay queue.
//!
//! The library half of the relay is [`impair`]: a pure, transport- and clock-agnostic model of one
//! direction of the inter-site link (delay, jitter, delay profiles, loss, duplication, corruption,
//! reordering, rate limit). The process glue (iceoryx2 services, the loop) lives in `run` and
//! `main`, which feed it samples and the current time.

pub mod impair;

pub use impair::{
    capacity_for, parse_trace, ConfigError, Corruptible, DelayHistogram, DelayQueue, DelaySummary,
    Delivered, Direction, DirectionConfig, Distribution, DropCause, JitterConfig, Link, LinkStats,
    LossConfig, ProbabilityConfig, ProfileConfig, PushOutcome, QueueFull, RelayConfig, Trace,
    TraceError, TraceErrorKind,
};
pub mod run;
