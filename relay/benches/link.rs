//! Cost of one relay cycle on a link: push one sample and pop everything due.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use tandem_relay::{
    Corruptible, DelayQueue, DirectionConfig, Distribution, JitterConfig, Link, LossConfig,
    ProbabilityConfig,
};

/// A payload of roughly wire size (256 bytes).
#[derive(Clone, Copy)]
struct Payload {
    seq: u64,
    flags: u64,
    data: [f64; 30],
}

impl Corruptible for Payload {
    fn corrupt(&mut self, bits: u64) {
        self.flags |= 1;
        self.data[(bits % 30) as usize] = f64::from_bits(bits);
    }
}

const MS: u64 = 1_000_000;

fn cycle(link: &mut Link<Payload>, k: &mut u64) -> usize {
    let now = *k * MS;
    *k += 1;
    link.push(
        now,
        Payload {
            seq: *k,
            flags: 0,
            data: [0.0; 30],
        },
    );
    let mut n = 0;
    while let Some(d) = link.pop_due(now) {
        black_box(d.sample.seq);
        n += 1;
    }
    n
}

fn bench_link(c: &mut Criterion, name: &str, cfg: &DirectionConfig) {
    let mut link: Link<Payload> = Link::new(cfg, 1000.0, 1).expect("valid config");
    let mut k = 0u64;
    // Fill the pipe so the queue holds its steady-state depth.
    for _ in 0..2000 {
        cycle(&mut link, &mut k);
    }
    c.bench_function(name, |b| b.iter(|| black_box(cycle(&mut link, &mut k))));
}

fn benches(c: &mut Criterion) {
    let constant = DirectionConfig {
        delay_ms: 50.0,
        ..DirectionConfig::default()
    };
    bench_link(c, "push+pop constant 50 ms", &constant);

    let full = DirectionConfig {
        delay_ms: 70.0,
        jitter: Some(JitterConfig {
            ms: 5.0,
            distribution: Distribution::Paretonormal,
            correlation: 0.25,
        }),
        loss: Some(LossConfig::GilbertElliott {
            p_good_to_bad: 0.01,
            p_bad_to_good: 0.3,
            loss_in_good: 0.0,
            loss_in_bad: 1.0,
        }),
        duplicate: Some(ProbabilityConfig { probability: 0.01 }),
        corrupt: Some(ProbabilityConfig { probability: 0.01 }),
        reorder: Some(ProbabilityConfig { probability: 0.05 }),
        ..DirectionConfig::default()
    };
    bench_link(c, "push+pop 70 ms + jitter/GE/dup/corrupt/reorder", &full);

    let deep = DirectionConfig {
        delay_ms: 900.0,
        jitter: Some(JitterConfig {
            ms: 20.0,
            distribution: Distribution::Normal,
            correlation: 0.0,
        }),
        ..DirectionConfig::default()
    };
    bench_link(c, "push+pop 900 ms + 20 ms normal jitter", &deep);

    c.bench_function("stats() summary", |b| {
        let mut link: Link<Payload> = Link::new(&full, 1000.0, 1).expect("valid config");
        let mut k = 0;
        for _ in 0..5000 {
            cycle(&mut link, &mut k);
        }
        b.iter(|| black_box(link.stats()))
    });

    c.bench_function("DelayQueue push+pop, depth 1000", |b| {
        b.iter_batched_ref(
            || {
                let mut q = DelayQueue::<Payload>::with_capacity(1100);
                for i in 0..1000u64 {
                    let p = Payload {
                        seq: i,
                        flags: 0,
                        data: [0.0; 30],
                    };
                    q.push(i, i, p).expect("room");
                }
                (q, 1000u64)
            },
            |(q, i)| {
                let p = Payload {
                    seq: *i,
                    flags: 0,
                    data: [0.0; 30],
                };
                let _ = q.push(*i, *i, p);
                *i += 1;
                black_box(q.pop())
            },
            BatchSize::LargeInput,
        )
    });
}

criterion_group!(group, benches);
criterion_main!(group);
