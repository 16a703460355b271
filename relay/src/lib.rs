//! tandem-relay: impairment models and the delay queue.
//!
//! The library half of the relay is [`impair`]: a pure, transport- and clock-agnostic model of one
//! relay hop, i.e. one `[[link]]` of the deployment (delay, jitter, delay profiles, loss,
//! duplication, corruption, reordering, rate limit). The process glue (iceoryx2 services, the loop) lives in `run` and
//! `main`, which feed it samples and the current time.

pub mod impair;

pub use impair::{
    capacity_for, link_seed, parse_trace, ConfigError, Corruptible, DelayHistogram, DelayQueue,
    DelaySummary, Delivered, DirectionConfig, Distribution, DropCause, JitterConfig, Link,
    LinkImpairments, LinkStats, LossConfig, ProbabilityConfig, ProfileConfig, PushOutcome,
    QueueFull, RelayConfig, Trace, TraceError, TraceErrorKind,
};
pub mod process;
pub mod run;
pub mod summary;
