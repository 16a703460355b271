//! Shared helpers of the relay tests: a test payload and a stepped-time driver.
#![allow(dead_code)]

use tandem_relay::{Corruptible, Delivered, Link};

/// Test payload: a sequence number and some data the corruption perturbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct S {
    pub seq: u64,
    pub data: u64,
    pub corrupt: bool,
}

impl S {
    pub fn new(seq: u64) -> Self {
        S {
            seq,
            data: seq.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            corrupt: false,
        }
    }
}

impl Corruptible for S {
    fn corrupt(&mut self, bits: u64) {
        self.corrupt = true;
        self.data ^= bits;
    }
}

pub const MS: u64 = 1_000_000;

/// One delivery: the time it was popped and what came out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Out {
    pub now_ns: u64,
    pub d: Delivered<S>,
}

/// Stepped time: at step k (now = t0 + k·step) push sample k, then pop everything due; after `n`
/// samples keep stepping until the queue is empty (at most `drain_steps`).
pub fn run(link: &mut Link<S>, t0: u64, n: u64, step: u64, drain_steps: u64) -> Vec<Out> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < n || (!link.is_empty() && k < n + drain_steps) {
        let now = t0 + k * step;
        if k < n {
            link.push(now, S::new(k));
        }
        while let Some(d) = link.pop_due(now) {
            out.push(Out { now_ns: now, d });
        }
        k += 1;
    }
    out
}
