//! Seeded random streams: one independent PCG stream per concern, all derived from one seed.
//!
//! Separate streams keep the draws of one impairment independent of whether another is enabled
//! (turning on loss does not change the delays drawn), and make a run repeatable: same seed and
//! same inputs give the same delivery sequence.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::config::splitmix64;

/// A seeded, portable PRNG (PCG-64 MCG: small state, fast, value-stable across platforms).
pub type StreamRng = Pcg64Mcg;

/// The concerns that draw random numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stream {
    Jitter = 1,
    Loss = 2,
    Duplicate = 3,
    Corrupt = 4,
    Reorder = 5,
}

/// The stream of one concern for a link seed.
pub(crate) fn stream(seed: u64, which: Stream) -> StreamRng {
    let s = splitmix64(seed ^ splitmix64(which as u64));
    StreamRng::seed_from_u64(s)
}

/// A uniform draw in [0, 1).
#[inline]
pub(crate) fn unit(rng: &mut StreamRng) -> f64 {
    rng.gen::<f64>()
}

/// `true` with probability `p` (p ≤ 0: never, p ≥ 1: always).
#[inline]
pub(crate) fn chance(rng: &mut StreamRng, p: f64) -> bool {
    unit(rng) < p
}
