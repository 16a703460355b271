//! A 64-bit digest of every payload a process publishes from its loop: the determinism evidence of
//! stepped runs (two runs of the same scenario must give the same digest in every process).
//!
//! [`crate::ports::publish`] feeds each sample's bytes to [`record`]; the loop runner turns
//! recording on when the loop starts ([`start`]), so what a process announces while it opens (with
//! wall-clock stamps) stays out. FNV-1a over the payload's 64-bit words, in the cycle, without
//! allocation (four lanes for values of 32 bytes or more, see [`Fnv1a`]). tandem's payloads are `#[repr(C)]` without implicit padding (explicit `_reserved`
//! fields, pinned by `ipc-types/tests/all/layout.rs`), so their bytes are fully defined.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// FNV-1a 64-bit offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a 64-bit prime.
pub const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// A running FNV-1a digest over 64-bit words (tail bytes folded in one by one).
///
/// A value of 32 bytes or more is folded in four lanes at once (words 0, 4, 8, … in the first
/// lane, 1, 5, 9, … in the second, and so on), each lane an FNV-1a chain seeded from the
/// running digest, and the four lane values are then folded into the digest in lane order.
/// The lanes' multiplies do not wait on each other, so a 640-byte packet costs about a
/// quarter of one chain's latency. The digest stays a fixed function of the bytes and their
/// order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv1a(pub u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(FNV_OFFSET)
    }
}

/// Bytes per four-lane step.
const LANES_BYTES: usize = 32;

#[inline]
fn word(b: &[u8]) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[..8]);
    u64::from_le_bytes(w)
}

impl Fnv1a {
    /// Folds `bytes` in.
    #[inline]
    pub fn write(&mut self, bytes: &[u8]) {
        let mut h = self.0;
        let mut rest = bytes;
        if bytes.len() >= LANES_BYTES {
            let mut lanes = [h, h ^ 1, h ^ 2, h ^ 3];
            let mut blocks = bytes.chunks_exact(LANES_BYTES);
            for b in &mut blocks {
                for (i, lane) in lanes.iter_mut().enumerate() {
                    *lane = (*lane ^ word(&b[8 * i..])).wrapping_mul(FNV_PRIME);
                }
            }
            for lane in lanes {
                h = (h ^ lane).wrapping_mul(FNV_PRIME);
            }
            rest = blocks.remainder();
        }
        let mut words = rest.chunks_exact(8);
        for w in &mut words {
            h = (h ^ word(w)).wrapping_mul(FNV_PRIME);
        }
        for &b in words.remainder() {
            h = (h ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
        self.0 = h;
    }

    /// Folds in the bytes of a padding-free `Copy` value.
    #[inline]
    pub fn write_value<T: Copy>(&mut self, v: &T) {
        // SAFETY: `v` is a valid reference to `size_of::<T>()` bytes; callers pass padding-free
        // `#[repr(C)]` payloads (see the module doc), so every byte is initialised.
        let bytes = unsafe {
            core::slice::from_raw_parts((v as *const T).cast::<u8>(), core::mem::size_of::<T>())
        };
        self.write(bytes);
    }
}

static ON: AtomicBool = AtomicBool::new(false);
static DIGEST: AtomicU64 = AtomicU64::new(FNV_OFFSET);
static SAMPLES: AtomicU64 = AtomicU64::new(0);

/// Resets the process's digest and starts recording.
pub fn start() {
    DIGEST.store(FNV_OFFSET, Ordering::Relaxed);
    SAMPLES.store(0, Ordering::Relaxed);
    ON.store(true, Ordering::Relaxed);
}

/// Stops recording (the value stays readable).
pub fn stop() {
    ON.store(false, Ordering::Relaxed);
}

/// Folds one published sample into the process's digest (no-op unless recording). The loop
/// thread is the only writer in a tandem process.
#[inline]
pub fn record<T: Copy>(v: &T) {
    if !ON.load(Ordering::Relaxed) {
        return;
    }
    let mut h = Fnv1a(DIGEST.load(Ordering::Relaxed));
    h.write_value(v);
    DIGEST.store(h.0, Ordering::Relaxed);
    SAMPLES.fetch_add(1, Ordering::Relaxed);
}

/// The digest so far and how many samples went into it.
pub fn value() -> (u64, u64) {
    (
        DIGEST.load(Ordering::Relaxed),
        SAMPLES.load(Ordering::Relaxed),
    )
}

/// One loop's running digest and sample count, kept apart while another loop's is live: a
/// host that runs several processes' loops in one thread ([`crate::host`]) gives each its own
/// and [`swap`]s it in around that loop's cycle, so every task's digest is what its own process
/// would compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    pub digest: u64,
    pub samples: u64,
}

impl Default for Slot {
    fn default() -> Self {
        Self {
            digest: FNV_OFFSET,
            samples: 0,
        }
    }
}

/// Exchanges the live digest with `slot` (call once before a loop's cycle and once after).
pub fn swap(slot: &mut Slot) {
    let live = Slot {
        digest: DIGEST.swap(slot.digest, Ordering::Relaxed),
        samples: SAMPLES.swap(slot.samples, Ordering::Relaxed),
    };
    *slot = live;
}

/// Turns recording on without resetting the live digest (a host, once every task is open).
pub fn resume() {
    ON.store(true, Ordering::Relaxed);
}

/// The digest as it appears in summaries: `0x` and 16 hex digits.
pub fn hex(d: u64) -> String {
    format!("{d:#018x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_tail_matches_reference_fnv1a() {
        // reference FNV-1a 64 of "a" (a single tail byte takes the classic byte path)
        let mut h = Fnv1a::default();
        h.write(b"a");
        assert_eq!(h.0, 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn every_word_of_a_long_value_counts_in_its_place() {
        let base = [7u64; 21];
        let mut h0 = Fnv1a::default();
        h0.write_value(&base);
        for i in 0..base.len() {
            let mut v = base;
            v[i] ^= 1;
            let mut h = Fnv1a::default();
            h.write_value(&v);
            assert_ne!(h, h0, "word {i} left the digest unchanged");
            // swapping two words (in different lanes or the tail) changes it too
            let mut w = base;
            w[i] = 9;
            w.swap(i, (i + 1) % base.len());
            let mut a = Fnv1a::default();
            a.write_value(&w);
            let mut u = base;
            u[i] = 9;
            let mut b = Fnv1a::default();
            b.write_value(&u);
            assert_ne!(
                a,
                b,
                "order of words {i}, {} does not count",
                (i + 1) % base.len()
            );
        }
    }

    #[test]
    fn order_and_content_change_the_digest() {
        let (mut a, mut b, mut c) = (Fnv1a::default(), Fnv1a::default(), Fnv1a::default());
        a.write_value(&[1u64, 2]);
        b.write_value(&[2u64, 1]);
        c.write_value(&[1u64, 2]);
        assert_ne!(a, b);
        assert_eq!(a, c);
        c.write_value(&0u64);
        assert_ne!(a, c, "a zero word still counts");
        assert_eq!(hex(0xab), "0x00000000000000ab");
    }

    #[test]
    fn swapped_slots_keep_their_own_digests() {
        let (mut a, mut b) = (Slot::default(), Slot::default());
        start();
        swap(&mut a);
        record(&1u64);
        swap(&mut a);
        swap(&mut b);
        record(&2u64);
        swap(&mut b);
        stop();
        let mut one = Fnv1a::default();
        one.write_value(&1u64);
        let mut two = Fnv1a::default();
        two.write_value(&2u64);
        assert_eq!((a.digest, a.samples), (one.0, 1));
        assert_eq!((b.digest, b.samples), (two.0, 1));
    }
}
