//! One direction of the impaired link: push samples as they arrive, pop them when due.

use std::path::PathBuf;

use super::config::{ConfigError, DirectionConfig, FieldValue, RelayConfig};
use super::config::{MAX_DELAY_MS, MAX_INPUT_RATE_HZ};
use super::jitter::{JitterParams, JitterState};
use super::loss::LossModel;
use super::profile::Profile;
use super::queue::{capacity_for, DelayQueue, MAX_CAPACITY};
use super::rng::{chance, stream, Stream, StreamRng};
use super::stats::{DelayHistogram, LinkStats};
use super::trace::{load_trace, Trace};
use rand::Rng;

/// A payload the link can corrupt, so that receivers can detect and reject it.
///
/// The relay glue implements this for the wire payloads: it sets the CORRUPT validity flag and
/// perturbs the data using `bits` (random, never 0).
pub trait Corruptible {
    /// Marks and perturbs the sample.
    fn corrupt(&mut self, bits: u64);
}

/// Why a sample was not delivered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DropCause {
    /// The loss model dropped it.
    Loss,
    /// The rate limit dropped it. This happens on delivery, so `push` never returns it; it is
    /// counted in `LinkStats::dropped_rate`.
    RateLimit,
    /// The queue was full.
    Overflow,
}

/// What [`Link::push`] did with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PushOutcome {
    /// Queued for delivery.
    Queued {
        /// When it will be due, caller's clock, ns.
        release_ns: u64,
        /// Delay drawn for it (base + jitter), ns; `release_ns − now` may be larger when the
        /// link holds it behind an earlier sample.
        drawn_delay_ns: u64,
        /// A second copy was queued too.
        duplicated: bool,
        /// The (original) copy was corrupted.
        corrupted: bool,
        /// Selected for reordering: keeps its own release time.
        reorder_selected: bool,
    },
    /// Not queued.
    Dropped(DropCause),
}

/// A sample leaving the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivered<T> {
    /// The sample (corrupted if `corrupted`).
    pub sample: T,
    /// 0-based input index: the number of samples pushed before it (a duplicate shares it).
    pub index: u64,
    /// When it was pushed, ns.
    pub arrival_ns: u64,
    /// When the link scheduled it (arrival + drawn delay, held behind earlier samples unless
    /// reordered), ns. `now − intended_release_ns` is the caller's own added latency.
    pub intended_release_ns: u64,
    /// Delay drawn for it (base + jitter), ns.
    pub drawn_delay_ns: u64,
    /// This is the extra copy of a duplicated sample.
    pub duplicate: bool,
    /// Corrupted through [`Corruptible`].
    pub corrupted: bool,
    /// Overtook an earlier sample (reordering).
    pub reordered: bool,
}

const FLAG_DUPLICATE: u8 = 1;
const FLAG_CORRUPTED: u8 = 2;
const FLAG_REORDERED: u8 = 4;

#[derive(Debug, Clone, Copy)]
struct InFlight<T> {
    sample: T,
    index: u64,
    drawn_delay_ns: u64,
    flags: u8,
}

/// Compiled impairment parameters (everything `reconfigure` replaces).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Params {
    profile: Profile,
    jitter: Option<JitterParams>,
    duplicate_p: f64,
    corrupt_p: f64,
    reorder_p: f64,
    rate_limit_ns: u64,
}

/// One direction of the link (T1 or T2). See the [module overview](super) for the order of the
/// impairments. All storage is allocated in the constructor; `push`, `pop_due` and
/// `reconfigure` never allocate, log or do I/O, and never panic.
#[derive(Debug)]
pub struct Link<T: Copy + Corruptible> {
    queue: DelayQueue<InFlight<T>>,
    params: Params,
    loss: LossModel,
    jitter_state: JitterState,
    trace: Option<(PathBuf, Trace)>,
    input_rate_hz: f64,
    capacity_ms: f64,
    rate_tolerance_ns: u64,
    epoch_ns: Option<u64>,
    last_release_ns: Option<u64>,
    next_index: u64,
    rate_next_ns: Option<u64>,
    rng_jitter: StreamRng,
    rng_loss: StreamRng,
    rng_duplicate: StreamRng,
    rng_corrupt: StreamRng,
    rng_reorder: StreamRng,
    counters: LinkStats,
    drawn: DelayHistogram,
    measured: DelayHistogram,
}

#[inline]
fn ms_to_ns(ms: f64) -> u64 {
    // Saturating float→int conversion; NaN → 0.
    (ms * 1e6).round() as u64
}

fn check_rate(input_rate_hz: f64) -> Result<(), ConfigError> {
    if input_rate_hz.is_finite() && input_rate_hz > 0.0 && input_rate_hz <= MAX_INPUT_RATE_HZ {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            "input_rate_hz",
            FieldValue::Num(input_rate_hz),
            "a finite rate in (0, 100000] Hz",
        ))
    }
}

/// Compiles a validated configuration.
fn compile(cfg: &DirectionConfig) -> Params {
    Params {
        profile: Profile::from_config(cfg),
        jitter: cfg
            .jitter
            .as_ref()
            .map(JitterParams::from)
            .filter(|j| j.ms > 0.0),
        duplicate_p: cfg.duplicate.map_or(0.0, |d| d.probability),
        corrupt_p: cfg.corrupt.map_or(0.0, |c| c.probability),
        reorder_p: cfg.reorder.map_or(0.0, |r| r.probability),
        rate_limit_ns: ms_to_ns(cfg.rate_limit_ms),
    }
}

/// Largest delay (ms) and queue slots a compiled configuration needs.
fn needs(
    params: &Params,
    cfg: &DirectionConfig,
    trace: Option<&Trace>,
    rate_hz: f64,
) -> Result<(f64, usize), ConfigError> {
    let max_ms = params.profile.max_ms(trace) + cfg.jitter_margin_ms();
    if max_ms.is_nan() || max_ms > MAX_DELAY_MS {
        return Err(ConfigError::invalid(
            "jitter.ms",
            FieldValue::Num(cfg.jitter.map_or(0.0, |j| j.ms)),
            "small enough that the largest base delay + 4·jitter.ms stays ≤ 10000 ms",
        ));
    }
    let slots = capacity_for(max_ms, rate_hz);
    let slots = if params.duplicate_p > 0.0 {
        slots.saturating_mul(2)
    } else {
        slots
    };
    Ok((max_ms, slots))
}

impl<T: Copy + Corruptible> Link<T> {
    /// Builds a link for `cfg` at the given input sample rate. Validates the configuration, reads
    /// a trace file if the profile needs one, and sizes the queue for the largest configured delay
    /// or `max_delay_ms` headroom (see [`capacity_for`]), whichever is larger.
    pub fn new(cfg: &DirectionConfig, input_rate_hz: f64, seed: u64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let trace = match cfg.trace_path() {
            Some(path) => Some(load_trace(path).map_err(|error| ConfigError::Trace {
                scope: "",
                path: path.to_path_buf(),
                error,
            })?),
            None => None,
        };
        Self::with_trace(cfg, input_rate_hz, seed, trace)
    }

    /// As [`Link::new`], with an already parsed trace for a trace profile (the configuration's
    /// path is kept only to recognise the trace on `reconfigure`). `trace` is ignored without a
    /// trace profile.
    pub fn with_trace(
        cfg: &DirectionConfig,
        input_rate_hz: f64,
        seed: u64,
        trace: Option<Trace>,
    ) -> Result<Self, ConfigError> {
        cfg.validate()?;
        check_rate(input_rate_hz)?;
        let trace = match (cfg.trace_path(), trace) {
            (Some(path), Some(t)) if !t.is_empty() => Some((path.to_path_buf(), t)),
            (Some(_), _) => return Err(ConfigError::TraceNotLoaded { scope: "" }),
            (None, _) => None,
        };
        let params = compile(cfg);
        let (max_ms, needed) = needs(&params, cfg, trace.as_ref().map(|t| &t.1), input_rate_hz)?;
        let headroom_ms = cfg
            .max_delay_ms
            .unwrap_or(super::config::DEFAULT_MAX_DELAY_MS);
        let slots = needed.max(capacity_for(headroom_ms, input_rate_hz));
        if slots > MAX_CAPACITY {
            return Err(ConfigError::invalid(
                "max_delay_ms",
                FieldValue::Num(headroom_ms.max(max_ms)),
                "small enough that the queue (delay × input rate, ×2 with duplication) stays \
                 within 16777216 slots",
            ));
        }
        Ok(Link {
            queue: DelayQueue::with_capacity(slots),
            params,
            loss: LossModel::from_config(cfg.loss.as_ref(), &LossModel::None),
            jitter_state: JitterState::default(),
            trace,
            input_rate_hz,
            capacity_ms: headroom_ms.max(max_ms),
            rate_tolerance_ns: ms_to_ns(500.0 / input_rate_hz),
            epoch_ns: None,
            last_release_ns: None,
            next_index: 0,
            rate_next_ns: None,
            rng_jitter: stream(seed, Stream::Jitter),
            rng_loss: stream(seed, Stream::Loss),
            rng_duplicate: stream(seed, Stream::Duplicate),
            rng_corrupt: stream(seed, Stream::Corrupt),
            rng_reorder: stream(seed, Stream::Reorder),
            counters: LinkStats {
                capacity: slots,
                ..LinkStats::default()
            },
            drawn: DelayHistogram::new(),
            measured: DelayHistogram::new(),
        })
    }

    /// Replaces the impairments from the next pushed sample on; samples already queued keep their
    /// release times (a serial link: a delay decrease lets new samples queue behind old ones).
    /// A changed profile restarts its time at the next sample. Loss (Gilbert–Elliott) and jitter
    /// correlation state carry over.
    ///
    /// Never allocates. Refused, with the link unchanged, if the configuration is invalid, needs
    /// more queue slots than the link was built with ([`ConfigError::Capacity`]), or names a trace
    /// other than the one loaded at construction.
    pub fn reconfigure(&mut self, cfg: &DirectionConfig) -> Result<(), ConfigError> {
        cfg.validate()?;
        if let Some(path) = cfg.trace_path() {
            match &self.trace {
                Some((loaded, _)) if loaded.as_path() == path => {}
                _ => return Err(ConfigError::TraceNotLoaded { scope: "" }),
            }
        }
        let params = compile(cfg);
        let trace = self.trace.as_ref().map(|t| &t.1);
        let (max_ms, needed) = needs(&params, cfg, trace, self.input_rate_hz)?;
        if needed > self.queue.capacity() {
            return Err(ConfigError::Capacity {
                scope: "",
                needed_ms: max_ms,
                capacity_ms: self.capacity_ms,
                needed_slots: needed,
                capacity_slots: self.queue.capacity(),
            });
        }
        if params.profile != self.params.profile {
            self.epoch_ns = None;
        }
        if params.jitter.is_none() {
            self.jitter_state.reset();
        }
        if params.rate_limit_ns == 0 {
            self.rate_next_ns = None;
        }
        self.loss = LossModel::from_config(cfg.loss.as_ref(), &self.loss);
        self.params = params;
        Ok(())
    }

    /// Sets time 0 of the delay profile (otherwise the first sample's arrival), e.g. to align
    /// both directions.
    pub fn set_epoch(&mut self, now_ns: u64) {
        self.epoch_ns = Some(now_ns);
    }

    /// Takes a sample arriving at `now_ns` (caller's monotonic clock).
    pub fn push(&mut self, now_ns: u64, sample: T) -> PushOutcome {
        self.counters.received += 1;
        let index = self.next_index;
        self.next_index = self.next_index.wrapping_add(1);

        // 1. Delay: profile + jitter (drawn for every received sample, so the delay sequence
        // does not depend on the loss settings).
        let epoch = *self.epoch_ns.get_or_insert(now_ns);
        let t = now_ns.saturating_sub(epoch);
        let p = self.params;
        let base = p
            .profile
            .base_ms(t, self.trace.as_ref().map(|t| &t.1), self.input_rate_hz);
        let jitter = match &p.jitter {
            Some(j) => self.jitter_state.draw_ms(j, &mut self.rng_jitter),
            None => 0.0,
        };
        let delay_ms = base + jitter;
        let delay_ms = if delay_ms.is_nan() {
            0.0
        } else {
            delay_ms.clamp(0.0, MAX_DELAY_MS)
        };
        let drawn_delay_ns = ms_to_ns(delay_ms);

        // 2. Loss.
        if self.loss.is_lost(&mut self.rng_loss) {
            self.counters.dropped_loss += 1;
            return PushOutcome::Dropped(DropCause::Loss);
        }

        // 3. Order: hold behind the previous release unless selected for reordering.
        let intended = now_ns.saturating_add(drawn_delay_ns);
        let selected = p.reorder_p > 0.0 && chance(&mut self.rng_reorder, p.reorder_p);
        let floor = self.last_release_ns.unwrap_or(0);
        let (release_ns, overtakes) = if selected {
            (intended, intended < floor)
        } else {
            (intended.max(floor), false)
        };

        // 4. Corruption of the stored copy.
        let mut first = sample;
        let corrupted = self.maybe_corrupt(&mut first);
        let mut flags = if corrupted { FLAG_CORRUPTED } else { 0 };
        if overtakes {
            flags |= FLAG_REORDERED;
        }
        let item = InFlight {
            sample: first,
            index,
            drawn_delay_ns,
            flags,
        };
        if self.queue.push(release_ns, now_ns, item).is_err() {
            self.counters.dropped_overflow += 1;
            return PushOutcome::Dropped(DropCause::Overflow);
        }
        self.last_release_ns = Some(floor.max(release_ns));
        self.drawn.record(delay_ms);
        if selected {
            self.counters.reorder_selected += 1;
        }

        // 5. Duplication: a second copy right behind the original.
        let mut duplicated = false;
        if p.duplicate_p > 0.0 && chance(&mut self.rng_duplicate, p.duplicate_p) {
            let mut copy = sample;
            let copy_corrupted = self.maybe_corrupt(&mut copy);
            let mut flags = FLAG_DUPLICATE | if overtakes { FLAG_REORDERED } else { 0 };
            if copy_corrupted {
                flags |= FLAG_CORRUPTED;
            }
            let dup = InFlight {
                sample: copy,
                index,
                drawn_delay_ns,
                flags,
            };
            if self.queue.push(release_ns, now_ns, dup).is_ok() {
                self.counters.duplicated += 1;
                duplicated = true;
            } else {
                self.counters.dropped_overflow += 1;
            }
        }
        self.counters.max_queue_depth = self.counters.max_queue_depth.max(self.queue.len());
        PushOutcome::Queued {
            release_ns,
            drawn_delay_ns,
            duplicated,
            corrupted,
            reorder_selected: selected,
        }
    }

    fn maybe_corrupt(&mut self, s: &mut T) -> bool {
        let p = self.params.corrupt_p;
        if p > 0.0 && chance(&mut self.rng_corrupt, p) {
            let bits = self.rng_corrupt.gen::<u64>() | 1;
            s.corrupt(bits);
            self.counters.corrupted += 1;
            true
        } else {
            false
        }
    }

    /// The earliest sample due at `now_ns`, if any (call until `None` each cycle). Samples the
    /// rate limit refuses are dropped and counted on the way.
    pub fn pop_due(&mut self, now_ns: u64) -> Option<Delivered<T>> {
        while let Some(e) = self.queue.pop_due(now_ns) {
            let rate = self.params.rate_limit_ns;
            if rate > 0 {
                if let Some(next) = self.rate_next_ns {
                    if e.release_ns.saturating_add(self.rate_tolerance_ns) < next {
                        self.counters.dropped_rate += 1;
                        continue;
                    }
                }
                self.rate_next_ns = Some(e.release_ns.saturating_add(rate));
            }
            let measured_ns = now_ns.saturating_sub(e.arrival_ns);
            self.measured.record(measured_ns as f64 * 1e-6);
            let lateness = now_ns.saturating_sub(e.release_ns);
            self.counters.max_lateness_ns = self.counters.max_lateness_ns.max(lateness);
            self.counters.delivered += 1;
            let f = e.item.flags;
            let reordered = f & FLAG_REORDERED != 0;
            if reordered {
                self.counters.reordered += 1;
            }
            return Some(Delivered {
                sample: e.item.sample,
                index: e.item.index,
                arrival_ns: e.arrival_ns,
                intended_release_ns: e.release_ns,
                drawn_delay_ns: e.item.drawn_delay_ns,
                duplicate: f & FLAG_DUPLICATE != 0,
                corrupted: f & FLAG_CORRUPTED != 0,
                reordered,
            });
        }
        None
    }

    /// Release time of the next queued sample (to sleep until it), ns.
    pub fn next_release_ns(&self) -> Option<u64> {
        self.queue.peek_release_ns()
    }

    /// Samples queued now.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// Whether nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// Queue slots.
    pub fn capacity(&self) -> usize {
        self.queue.capacity()
    }

    /// Largest delay the link was sized for (configured maximum or `max_delay_ms`), ms.
    pub fn capacity_ms(&self) -> f64 {
        self.capacity_ms
    }

    /// Input sample rate the link was built for, Hz.
    pub fn input_rate_hz(&self) -> f64 {
        self.input_rate_hz
    }

    /// Long-run loss rate of the current loss model.
    pub fn expected_loss_rate(&self) -> f64 {
        self.loss.stationary_loss()
    }

    /// Counters and delay summaries. Scans the histograms (O(bins), tens of µs): call it from a
    /// reporter at a low rate, not every cycle. Never allocates.
    pub fn stats(&self) -> LinkStats {
        LinkStats {
            queue_depth: self.queue.len(),
            drawn_delay: self.drawn.summary(),
            measured_delay: self.measured.summary(),
            ..self.counters
        }
    }

    /// Histogram of drawn delays (base + jitter) of queued samples.
    pub fn drawn_histogram(&self) -> &DelayHistogram {
        &self.drawn
    }

    /// Histogram of measured delays (`now − arrival` at delivery).
    pub fn measured_histogram(&self) -> &DelayHistogram {
        &self.measured
    }

    /// Zeroes counters and histograms (the queue and the random streams are kept).
    pub fn reset_stats(&mut self) {
        self.counters = LinkStats {
            capacity: self.queue.capacity(),
            ..LinkStats::default()
        };
        self.drawn.reset();
        self.measured.reset();
    }
}

impl RelayConfig {
    /// Builds the link of hop `index` (file order) with its derived seed (see
    /// [`RelayConfig::link_seed`]); errors name the link and the field (`link[1].loss.p = …`).
    ///
    /// # Panics
    /// If `index` is not a link of the configuration.
    pub fn build_link<T: Copy + Corruptible>(
        &self,
        index: usize,
        input_rate_hz: f64,
    ) -> Result<Link<T>, tandem_runtime::FieldError> {
        let l = &self.links[index];
        Link::new(&l.cfg, input_rate_hz, self.link_seed(&l.name))
            .map_err(|e| e.in_link(index, &l.name))
    }
}
