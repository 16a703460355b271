//! No heap allocation in push / pop_due / reconfigure / stats after construction, proven with a
//! counting global allocator (per-thread counts, so parallel tests don't interfere).

use tandem_runtime::alloc::counted;

use crate::common::{MS, S};
use tandem_relay::{
    DirectionConfig, Distribution, JitterConfig, Link, LossConfig, ProbabilityConfig,
    ProfileConfig, Trace,
};

fn everything() -> DirectionConfig {
    DirectionConfig {
        delay_ms: 40.0,
        jitter: Some(JitterConfig {
            ms: 10.0,
            distribution: Distribution::Paretonormal,
            correlation: 0.3,
        }),
        profile: Some(ProfileConfig::Step {
            at_s: 2.0,
            to_ms: 90.0,
        }),
        loss: Some(LossConfig::GilbertElliott {
            p_good_to_bad: 0.02,
            p_bad_to_good: 0.3,
            loss_in_good: 0.01,
            loss_in_bad: 0.9,
        }),
        duplicate: Some(ProbabilityConfig { probability: 0.05 }),
        corrupt: Some(ProbabilityConfig { probability: 0.05 }),
        reorder: Some(ProbabilityConfig { probability: 0.1 }),
        rate_limit_ms: 2.0,
        max_delay_ms: Some(300.0),
    }
}

#[test]
fn the_counter_counts() {
    let (_, n) = counted(|| vec![1u8; 10]);
    assert!(n >= 1, "the counting allocator must see allocations");
}

#[test]
fn push_pop_reconfigure_stats_do_not_allocate() {
    let cfg = everything();
    let mut sine = DirectionConfig {
        jitter: Some(JitterConfig {
            ms: 3.0,
            distribution: Distribution::Normal,
            correlation: 0.0,
        }),
        profile: Some(ProfileConfig::Sine {
            mean_ms: 80.0,
            amplitude_ms: 30.0,
            period_s: 1.0,
        }),
        ..DirectionConfig::default()
    };
    sine.loss = Some(LossConfig::Bernoulli { p: 0.1 });
    let too_big = DirectionConfig {
        delay_ms: 5000.0,
        ..DirectionConfig::default()
    };
    let bad = DirectionConfig {
        delay_ms: f64::NAN,
        ..DirectionConfig::default()
    };
    let mut link: Link<S> = Link::new(&cfg, 1000.0, 7).unwrap();
    let (delivered, n) = counted(|| {
        let mut delivered = 0u64;
        for k in 0..10_000u64 {
            let now = k * MS;
            match k {
                3000 => assert!(link.reconfigure(&sine).is_ok()),
                5000 => assert!(link.reconfigure(&too_big).is_err()),
                5001 => assert!(link.reconfigure(&bad).is_err()),
                6000 => assert!(link.reconfigure(&cfg).is_ok()),
                _ => {}
            }
            link.push(now, S::new(k));
            while link.pop_due(now).is_some() {
                delivered += 1;
            }
            if k % 1000 == 0 {
                let st = link.stats();
                assert!(st.received > 0);
            }
        }
        delivered
    });
    assert_eq!(n, 0, "allocations in the cycle");
    assert!(delivered > 1000);

    // A trace profile replays without allocating too.
    let tcfg = DirectionConfig {
        profile: Some(ProfileConfig::Trace {
            path: "mem".into(),
            repeat: true,
        }),
        ..DirectionConfig::default()
    };
    let trace = Trace::Timed(vec![(0.0, 10.0), (0.5, 60.0), (1.0, 10.0)]);
    let mut link: Link<S> = Link::with_trace(&tcfg, 1000.0, 1, Some(trace)).unwrap();
    let (_, n) = counted(|| {
        for k in 0..3000u64 {
            link.push(k * MS, S::new(k));
            while link.pop_due(k * MS).is_some() {}
        }
        assert!(link.reconfigure(&tcfg).is_ok());
    });
    assert_eq!(n, 0, "allocations with a trace profile");
}
