//! Link statistics: counters and preallocated fixed-bin delay histograms.

/// Width of a histogram bin, ms.
pub const BIN_MS: f64 = 0.1;
/// Number of bins: 0.1 ms bins cover 0..2000 ms; larger values go to the overflow count.
pub const BIN_COUNT: usize = 20_000;

/// Fixed-bin histogram of delays in ms (0.1 ms bins up to 2 s, plus exact count, sum, min, max).
/// Allocated at construction; recording never allocates.
#[derive(Debug, Clone)]
pub struct DelayHistogram {
    bins: Vec<u64>,
    overflow: u64,
    count: u64,
    sum_ms: f64,
    min_ms: f64,
    max_ms: f64,
}

impl Default for DelayHistogram {
    fn default() -> Self {
        Self::new()
    }
}

/// Summary of a [`DelayHistogram`] (quantiles at bin resolution, [`BIN_MS`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DelaySummary {
    /// Number of recorded values.
    pub count: u64,
    /// Smallest, ms (0 if empty).
    pub min_ms: f64,
    /// Largest, ms (0 if empty).
    pub max_ms: f64,
    /// Mean, ms (0 if empty).
    pub mean_ms: f64,
    /// Median, ms.
    pub p50_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
}

impl DelayHistogram {
    /// An empty histogram.
    pub fn new() -> Self {
        DelayHistogram {
            bins: vec![0; BIN_COUNT],
            overflow: 0,
            count: 0,
            sum_ms: 0.0,
            min_ms: f64::INFINITY,
            max_ms: f64::NEG_INFINITY,
        }
    }

    /// Records one delay, ms (non-finite values are ignored, negative ones count as 0).
    #[inline]
    pub fn record(&mut self, ms: f64) {
        if !ms.is_finite() {
            return;
        }
        let ms = ms.max(0.0);
        let bin = (ms / BIN_MS) as usize;
        match self.bins.get_mut(bin) {
            Some(b) => *b += 1,
            None => self.overflow += 1,
        }
        self.count += 1;
        self.sum_ms += ms;
        self.min_ms = self.min_ms.min(ms);
        self.max_ms = self.max_ms.max(ms);
    }

    /// Counts per bin; bin `i` holds `[i·BIN_MS, (i+1)·BIN_MS)` ms.
    pub fn bins(&self) -> &[u64] {
        &self.bins
    }

    /// Values of 2000 ms or more.
    pub fn overflow(&self) -> u64 {
        self.overflow
    }

    /// Number of recorded values.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The `q`-quantile (0..1), ms, at bin resolution (upper edge of its bin, capped at the
    /// maximum); 0 if empty.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let q = if q.is_nan() { 0.5 } else { q.clamp(0.0, 1.0) };
        let rank = ((q * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return ((i + 1) as f64 * BIN_MS).min(self.max_ms).max(self.min_ms);
            }
        }
        self.max_ms
    }

    /// Count, min, max, mean, median and 99th percentile.
    pub fn summary(&self) -> DelaySummary {
        if self.count == 0 {
            return DelaySummary::default();
        }
        DelaySummary {
            count: self.count,
            min_ms: self.min_ms,
            max_ms: self.max_ms,
            mean_ms: self.sum_ms / self.count as f64,
            p50_ms: self.quantile(0.5),
            p99_ms: self.quantile(0.99),
        }
    }

    /// Forgets every value (no deallocation).
    pub fn reset(&mut self) {
        self.bins.iter_mut().for_each(|b| *b = 0);
        self.overflow = 0;
        self.count = 0;
        self.sum_ms = 0.0;
        self.min_ms = f64::INFINITY;
        self.max_ms = f64::NEG_INFINITY;
    }
}

/// Counters of one link. Invariant:
/// `received + duplicated = delivered + dropped_loss + dropped_overflow + dropped_rate + queue_depth`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkStats {
    /// Samples pushed.
    pub received: u64,
    /// Samples (copies) popped.
    pub delivered: u64,
    /// Dropped by the loss model.
    pub dropped_loss: u64,
    /// Dropped by the rate limit (on delivery).
    pub dropped_rate: u64,
    /// Dropped because the queue was full (original or duplicate copy).
    pub dropped_overflow: u64,
    /// Extra copies queued by duplication.
    pub duplicated: u64,
    /// Copies corrupted.
    pub corrupted: u64,
    /// Delivered copies that overtook an earlier sample (only with reordering enabled).
    pub reordered: u64,
    /// Samples selected for reordering (kept their own release time).
    pub reorder_selected: u64,
    /// Items queued now.
    pub queue_depth: usize,
    /// Largest queue depth seen.
    pub max_queue_depth: usize,
    /// Queue slots.
    pub capacity: usize,
    /// Largest `now − intended release` seen at delivery: the caller's polling lateness, ns.
    pub max_lateness_ns: u64,
    /// Delays drawn (base + jitter) for queued samples.
    pub drawn_delay: DelaySummary,
    /// Delays measured at delivery (`now − arrival`).
    pub measured_delay: DelaySummary,
}
