//! Property tests of the link in stepped time (1 ms steps, one sample per step, pop all due).

use crate::common::{run, Out, MS, S};
use proptest::prelude::*;
use tandem_relay::{
    DirectionConfig, Distribution, JitterConfig, Link, LossConfig, ProbabilityConfig,
    ProfileConfig, PushOutcome,
};

const RATE: f64 = 1000.0;

fn cfg_delay(ms: f64) -> DirectionConfig {
    DirectionConfig {
        delay_ms: ms,
        ..DirectionConfig::default()
    }
}

fn with_jitter(mut c: DirectionConfig, ms: f64, d: Distribution, rho: f64) -> DirectionConfig {
    c.jitter = Some(JitterConfig {
        ms,
        distribution: d,
        correlation: rho,
    });
    c
}

fn dist() -> impl Strategy<Value = Distribution> {
    prop_oneof![
        Just(Distribution::Uniform),
        Just(Distribution::Normal),
        Just(Distribution::Pareto),
        Just(Distribution::Paretonormal),
    ]
}

/// Checks the order-preserving schedule: each delivery is at its intended release (within one
/// step), the intended release is arrival + drawn delay held behind the previous one, and
/// sequence numbers increase.
fn check_serial(out: &[Out], n: u64) -> Result<(), TestCaseError> {
    let mut prev_release = 0u64;
    let mut prev_seq: Option<u64> = None;
    for o in out {
        let d = &o.d;
        prop_assert!(o.now_ns >= d.intended_release_ns, "delivered early: {o:?}");
        prop_assert!(
            o.now_ns - d.intended_release_ns < MS,
            "delivered late: {o:?}"
        );
        let own = d.arrival_ns + d.drawn_delay_ns;
        prop_assert_eq!(d.intended_release_ns, own.max(prev_release), "{:?}", o);
        prop_assert!(!d.reordered);
        if let Some(p) = prev_seq {
            prop_assert!(
                d.sample.seq > p,
                "order broken: {} after {}",
                d.sample.seq,
                p
            );
        }
        prop_assert_eq!(d.index, d.sample.seq);
        prev_seq = Some(d.sample.seq);
        prev_release = d.intended_release_ns;
    }
    prop_assert_eq!(out.len() as u64, n, "every sample delivered");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Constant delay: every sample is delivered exactly `delay` after arrival (within a step).
    #[test]
    fn constant_delay_is_exact(delay in 0.0f64..300.0, t0 in 0u64..1_000_000_000_000) {
        let mut link = Link::new(&cfg_delay(delay), RATE, 1).unwrap();
        let out = run(&mut link, t0, 2000, MS, 1000);
        let want = (delay * 1e6).round() as u64;
        for o in &out {
            prop_assert_eq!(o.d.drawn_delay_ns, want);
            let lat = o.now_ns - o.d.arrival_ns;
            prop_assert!(lat >= want && lat < want + MS, "latency {} for delay {}", lat, want);
        }
        check_serial(&out, 2000)?;
        let st = link.stats();
        prop_assert_eq!(st.delivered, 2000);
        prop_assert!(st.max_lateness_ns < MS);
    }

    /// Jitter (any distribution, any correlation): delivery follows the serial schedule built
    /// from the drawn delays, and the drawn delays stay in the distribution's range.
    #[test]
    fn jitter_serial_schedule(delay in 0.0f64..200.0, sigma in 0.01f64..30.0, d in dist(),
                              rho in 0.0f64..=1.0, seed in any::<u64>()) {
        let cfg = with_jitter(cfg_delay(delay), sigma, d, rho);
        let mut link = Link::new(&cfg, RATE, seed).unwrap();
        let out = run(&mut link, 0, 3000, MS, 2000);
        check_serial(&out, 3000)?;
        let (lo, hi) = match d {
            Distribution::Uniform => (-sigma, sigma),
            Distribution::Pareto => (-2.0 / 3.0 * sigma, 4.0 * sigma),
            _ => (-4.0 * sigma, 4.0 * sigma),
        };
        for o in &out {
            let ms = o.d.drawn_delay_ns as f64 * 1e-6;
            prop_assert!(ms >= (delay + lo).max(0.0) - 1e-6 && ms <= delay + hi + 1e-6,
                "drawn {ms} outside [{}, {}]", delay + lo, delay + hi);
        }
    }

    /// Profiles: the drawn delay is the profile's value at the sample's arrival.
    #[test]
    fn profiles_give_their_value(kind in 0usize..3, a in 0.0f64..200.0, b in 0.0f64..200.0,
                                 t0 in 0.0f64..1.5, len in 0.0f64..1.5, t_start in 0u64..1_000_000_000_000) {
        let mut cfg = DirectionConfig::default();
        let expect: Box<dyn Fn(f64) -> f64> = match kind {
            0 => {
                cfg.delay_ms = a;
                cfg.profile = Some(ProfileConfig::Step { at_s: t0, to_ms: b });
                Box::new(move |t| if t >= t0 { b } else { a })
            }
            1 => {
                cfg.profile = Some(ProfileConfig::Ramp { t0_s: t0, t1_s: t0 + len, from_ms: a, to_ms: b });
                Box::new(move |t| if t <= t0 { a } else if t >= t0 + len { b } else { a + (b - a) * (t - t0) / len })
            }
            _ => {
                let (mean, amp) = (a.max(b), a.min(b));
                let period = len + 0.05;
                cfg.profile = Some(ProfileConfig::Sine { mean_ms: mean, amplitude_ms: amp, period_s: period });
                Box::new(move |t| mean + amp * (std::f64::consts::TAU * t / period).sin())
            }
        };
        let mut link = Link::new(&cfg, RATE, 3).unwrap();
        let out = run(&mut link, t_start, 3000, MS, 1000);
        check_serial(&out, 3000)?;
        for o in &out {
            let t = (o.d.arrival_ns - t_start) as f64 * 1e-9;
            let want = expect(t);
            let got = o.d.drawn_delay_ns as f64 * 1e-6;
            // Step instants falling between integer ns may round either way: allow one step there.
            let near_edge = kind == 0 && (t - t0).abs() < 1e-6;
            prop_assert!(near_edge || (got - want).abs() < 1e-5, "t={t}: drawn {got}, profile {want}");
        }
    }

    /// Reordering: releases still come out earliest first, reorders happen at about the
    /// selected rate, and every sample is delivered once.
    #[test]
    fn reordering_happens_at_the_configured_rate(p in 0.05f64..0.5, seed in any::<u64>()) {
        let mut cfg = with_jitter(cfg_delay(100.0), 20.0, Distribution::Normal, 0.0);
        cfg.reorder = Some(ProbabilityConfig { probability: p });
        let mut link = Link::new(&cfg, RATE, seed).unwrap();
        let n = 20_000u64;
        let out = run(&mut link, 0, n, MS, 2000);
        prop_assert_eq!(out.len() as u64, n);
        let mut prev_release = 0;
        let mut late = 0u64;
        let mut max_seq = None;
        let mut seen = vec![false; n as usize];
        for o in &out {
            prop_assert!(o.d.intended_release_ns >= prev_release, "not earliest first");
            prop_assert!(o.now_ns - o.d.intended_release_ns < MS);
            prev_release = o.d.intended_release_ns;
            prop_assert!(!seen[o.d.sample.seq as usize]);
            seen[o.d.sample.seq as usize] = true;
            if let Some(m) = max_seq {
                if o.d.sample.seq < m { late += 1; }
            }
            max_seq = max_seq.max(Some(o.d.sample.seq));
        }
        let st = link.stats();
        let sel = st.reorder_selected as f64 / n as f64;
        let tol = 5.0 * (p * (1.0 - p) / n as f64).sqrt();
        prop_assert!((sel - p).abs() < tol, "selected {sel} vs {p}");
        // With 20 ms jitter on 1 ms steps almost every selected sample overtakes.
        let r = st.reordered as f64 / n as f64;
        prop_assert!(r <= sel && r > 0.8 * p, "reordered {r} vs p {p}");
        prop_assert!(late > 0, "no sample arrived after a later one");
    }

    /// Without reordering, any jitter keeps order; with reordering, order breaks.
    #[test]
    fn order_preserved_unless_reordering(sigma in 2.0f64..30.0, seed in any::<u64>()) {
        let cfg = with_jitter(cfg_delay(50.0), sigma, Distribution::Normal, 0.0);
        let mut link = Link::new(&cfg, RATE, seed).unwrap();
        let out = run(&mut link, 0, 5000, MS, 1000);
        check_serial(&out, 5000)?;
        prop_assert_eq!(link.stats().reordered, 0);
    }

    /// Bernoulli loss converges to p over 10^5 samples.
    #[test]
    fn bernoulli_loss_rate(p in 0.001f64..0.5, seed in any::<u64>()) {
        let mut cfg = cfg_delay(5.0);
        cfg.loss = Some(LossConfig::Bernoulli { p });
        let mut link = Link::new(&cfg, RATE, seed).unwrap();
        let n = 100_000u64;
        let out = run(&mut link, 0, n, MS, 100);
        let st = link.stats();
        prop_assert_eq!(st.received, n);
        prop_assert_eq!(st.delivered + st.dropped_loss, n);
        prop_assert_eq!(out.len() as u64, st.delivered);
        let rate = st.dropped_loss as f64 / n as f64;
        let tol = 5.0 * (p * (1.0 - p) / n as f64).sqrt();
        prop_assert!((rate - p).abs() < tol, "loss {rate} vs {p} (tol {tol})");
    }

    /// Gilbert–Elliott loss converges to its stationary rate over 2·10^5 samples.
    #[test]
    fn gilbert_elliott_loss_rate(p_gb in 0.005f64..0.1, p_bg in 0.05f64..0.9,
                                 lg in 0.0f64..0.05, lb in 0.5f64..=1.0, seed in any::<u64>()) {
        let mut cfg = cfg_delay(0.0);
        cfg.loss = Some(LossConfig::GilbertElliott {
            p_good_to_bad: p_gb, p_bad_to_good: p_bg, loss_in_good: lg, loss_in_bad: lb,
        });
        let mut link: Link<S> = Link::new(&cfg, RATE, seed).unwrap();
        let n = 200_000u64;
        for k in 0..n {
            link.push(k * MS, S::new(k));
            while link.pop_due(k * MS).is_some() {}
        }
        let st = link.stats();
        let (pi_b, pi_g) = (p_gb / (p_gb + p_bg), p_bg / (p_gb + p_bg));
        let pi = pi_g * lg + pi_b * lb;
        prop_assert!((link.expected_loss_rate() - pi).abs() < 1e-12);
        // Variance of the loss count of the Markov-modulated process.
        let lambda = 1.0 - p_gb - p_bg;
        let var1 = pi * (1.0 - pi) + 2.0 * (lb - lg).powi(2) * pi_g * pi_b * lambda / (1.0 - lambda);
        let tol = 5.0 * (var1.max(0.0) / n as f64).sqrt() + 1e-3;
        let rate = st.dropped_loss as f64 / n as f64;
        prop_assert!((rate - pi).abs() < tol, "loss {rate} vs stationary {pi} (tol {tol})");
    }

    /// Same seed and inputs: the same delivery sequence; another seed: a different one.
    #[test]
    fn seed_determines_the_sequence(seed in any::<u64>()) {
        let mut cfg = with_jitter(cfg_delay(30.0), 8.0, Distribution::Paretonormal, 0.3);
        cfg.loss = Some(LossConfig::GilbertElliott {
            p_good_to_bad: 0.02, p_bad_to_good: 0.3, loss_in_good: 0.0, loss_in_bad: 1.0,
        });
        cfg.duplicate = Some(ProbabilityConfig { probability: 0.02 });
        cfg.corrupt = Some(ProbabilityConfig { probability: 0.02 });
        cfg.reorder = Some(ProbabilityConfig { probability: 0.05 });
        let go = |s: u64| {
            let mut l = Link::new(&cfg, RATE, s).unwrap();
            let out = run(&mut l, 0, 3000, MS, 1000);
            (out, l.stats())
        };
        let (a, sa) = go(seed);
        let (b, sb) = go(seed);
        prop_assert_eq!(&a, &b);
        prop_assert_eq!(sa, sb);
        let (c, _) = go(seed ^ 0x5555);
        prop_assert_ne!(&a, &c);
    }

    /// Accounting: everything received is delivered, dropped or still queued.
    #[test]
    fn counters_balance(p_loss in 0.0f64..0.3, p_dup in 0.0f64..0.3, p_cor in 0.0f64..0.3,
                        rate_ms in 0.0f64..5.0, reorder in any::<bool>(), seed in any::<u64>()) {
        let mut cfg = with_jitter(cfg_delay(20.0), 5.0, Distribution::Normal, 0.5);
        cfg.loss = Some(LossConfig::Bernoulli { p: p_loss });
        cfg.duplicate = Some(ProbabilityConfig { probability: p_dup });
        cfg.corrupt = Some(ProbabilityConfig { probability: p_cor });
        cfg.rate_limit_ms = rate_ms;
        if reorder { cfg.reorder = Some(ProbabilityConfig { probability: 0.1 }); }
        let mut link = Link::new(&cfg, RATE, seed).unwrap();
        let out = run(&mut link, 0, 3000, MS, 0);
        let st = link.stats();
        prop_assert_eq!(st.received + st.duplicated,
            st.delivered + st.dropped_loss + st.dropped_rate + st.dropped_overflow + st.queue_depth as u64);
        prop_assert_eq!(out.len() as u64, st.delivered);
        let corrupted = out.iter().filter(|o| o.d.corrupted).count() as u64;
        prop_assert!(corrupted <= st.corrupted);
        for o in &out {
            prop_assert_eq!(o.d.corrupted, o.d.sample.corrupt, "flag and payload agree");
            prop_assert_eq!(o.d.corrupted, o.d.sample.data != S::new(o.d.sample.seq).data);
        }
    }
}

/// Reconfiguration takes effect at the next sample; queued samples keep their schedule.
#[test]
fn reconfigure_applies_at_next_sample() {
    let mut link = Link::new(&cfg_delay(50.0), RATE, 9).unwrap();
    let mut out = Vec::new();
    for k in 0..2000u64 {
        let now = k * MS;
        if k == 1000 {
            link.reconfigure(&cfg_delay(20.0)).unwrap();
        }
        if k == 1500 {
            link.reconfigure(&with_jitter(
                cfg_delay(80.0),
                5.0,
                Distribution::Uniform,
                0.0,
            ))
            .unwrap();
        }
        link.push(now, S::new(k));
        while let Some(d) = link.pop_due(now) {
            out.push(Out { now_ns: now, d });
        }
    }
    let mut prev = 0;
    for o in &out {
        let seq = o.d.sample.seq;
        let ms = o.d.drawn_delay_ns as f64 * 1e-6;
        if seq < 1000 {
            assert_eq!(o.d.drawn_delay_ns, 50 * MS);
        } else if seq < 1500 {
            assert_eq!(o.d.drawn_delay_ns, 20 * MS, "seq {seq}");
        } else {
            assert!((75.0..=85.0).contains(&ms), "seq {seq}: {ms}");
        }
        // A delay decrease queues new samples behind the old ones (serial link).
        assert!(o.d.intended_release_ns >= prev);
        prev = o.d.intended_release_ns;
    }
    // Sample 1000 (20 ms) waits for sample 999 (50 ms): released at 1049 ms.
    let s1000 = out.iter().find(|o| o.d.sample.seq == 1000).unwrap();
    assert_eq!(s1000.d.intended_release_ns, 1049 * MS);
    let s1100 = out.iter().find(|o| o.d.sample.seq == 1100).unwrap();
    assert_eq!(s1100.d.intended_release_ns, 1120 * MS);
}

/// A reconfiguration beyond the queue's capacity is refused, naming the capacity limit, and the
/// link keeps working with its old settings.
#[test]
fn reconfigure_beyond_capacity_is_refused() {
    let mut cfg = cfg_delay(50.0);
    cfg.max_delay_ms = Some(100.0);
    let mut link = Link::new(&cfg, RATE, 1).unwrap();
    let slots = link.capacity();
    assert!(link.reconfigure(&cfg_delay(100.0)).is_ok());
    let err = link.reconfigure(&cfg_delay(400.0)).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("capacity limit"), "{msg}");
    assert!(msg.contains("max_delay_ms"), "{msg}");
    assert!(matches!(err, tandem_relay::ConfigError::Capacity { .. }));
    assert_eq!(link.capacity(), slots);
    match link.push(0, S::new(0)) {
        PushOutcome::Queued { drawn_delay_ns, .. } => assert_eq!(drawn_delay_ns, 100 * MS),
        o => panic!("{o:?}"),
    }
    // An invalid config is refused too, naming the field.
    let bad = with_jitter(cfg_delay(10.0), 1.0, Distribution::Normal, f64::NAN);
    let e = link.reconfigure(&bad).unwrap_err();
    assert_eq!(e.field(), "jitter.correlation");
}

/// Burst arrivals beyond the queue's capacity are dropped as overflow, not a panic.
#[test]
fn overflow_is_counted() {
    let mut cfg = cfg_delay(10.0);
    cfg.max_delay_ms = Some(10.0);
    let mut link = Link::new(&cfg, RATE, 1).unwrap();
    let cap = link.capacity() as u64;
    let mut overflow = 0;
    for k in 0..cap + 50 {
        if let PushOutcome::Dropped(tandem_relay::DropCause::Overflow) = link.push(0, S::new(k)) {
            overflow += 1;
        }
    }
    assert_eq!(overflow, 50);
    let st = link.stats();
    assert_eq!(st.dropped_overflow, 50);
    assert_eq!(st.max_queue_depth as u64, cap);
    let n = std::iter::from_fn(|| link.pop_due(10 * MS)).count() as u64;
    assert_eq!(n, cap);
}

/// The rate limit delivers at most one sample per interval of release time.
#[test]
fn rate_limit_decimates() {
    let mut cfg = with_jitter(cfg_delay(40.0), 0.3, Distribution::Uniform, 0.0);
    cfg.rate_limit_ms = 10.0;
    let mut link = Link::new(&cfg, RATE, 5).unwrap();
    let out = run(&mut link, 0, 10_000, MS, 200);
    let st = link.stats();
    assert!((990..=1001).contains(&out.len()), "{}", out.len());
    assert_eq!(st.dropped_rate + st.delivered, 10_000);
    for w in out.windows(2) {
        let gap = w[1].d.intended_release_ns - w[0].d.intended_release_ns;
        assert!(gap + MS / 2 >= 10 * MS, "gap {gap}");
    }
}

/// Duplication and corruption happen at their configured rates; duplicates follow their
/// original immediately.
#[test]
fn duplication_and_corruption_rates() {
    let mut cfg = cfg_delay(5.0);
    cfg.duplicate = Some(ProbabilityConfig { probability: 0.1 });
    cfg.corrupt = Some(ProbabilityConfig { probability: 0.05 });
    let mut link = Link::new(&cfg, RATE, 77).unwrap();
    let n = 100_000u64;
    let out = run(&mut link, 0, n, MS, 100);
    let st = link.stats();
    let dup = st.duplicated as f64 / n as f64;
    assert!(
        (dup - 0.1).abs() < 5.0 * (0.09f64 / n as f64).sqrt(),
        "dup {dup}"
    );
    let copies = n + st.duplicated;
    let cor = st.corrupted as f64 / copies as f64;
    assert!(
        (cor - 0.05).abs() < 5.0 * (0.0475f64 / copies as f64).sqrt(),
        "corrupt {cor}"
    );
    assert_eq!(out.len() as u64, copies);
    for (i, o) in out.iter().enumerate() {
        if o.d.duplicate {
            let prev = &out[i - 1].d;
            assert_eq!(prev.sample.seq, o.d.sample.seq);
            assert!(!prev.duplicate);
            assert_eq!(prev.intended_release_ns, o.d.intended_release_ns);
        }
    }
}

/// Correlated normal jitter keeps its spread and has the configured lag-one correlation;
/// correlated uniform jitter stays uniform (unlike netem's recurrence, which narrows it).
#[test]
fn jitter_correlation_keeps_the_distribution() {
    for &rho in &[0.0, 0.25, 0.5, 0.9] {
        let cfg = with_jitter(cfg_delay(100.0), 5.0, Distribution::Normal, rho);
        let mut link: Link<S> = Link::new(&cfg, RATE, 11).unwrap();
        let n = 100_000;
        let mut x = Vec::with_capacity(n);
        for k in 0..n as u64 {
            if let PushOutcome::Queued { drawn_delay_ns, .. } = link.push(k * MS, S::new(k)) {
                x.push(drawn_delay_ns as f64 * 1e-6 - 100.0);
            }
            while link.pop_due(k * MS).is_some() {}
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let lag1 = x
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (n - 1) as f64
            / var;
        assert!(
            (var.sqrt() - 5.0).abs() < 0.15,
            "rho {rho}: std {}",
            var.sqrt()
        );
        assert!((lag1 - rho).abs() < 0.03, "rho {rho}: lag1 {lag1}");
        assert!(mean.abs() < 0.3, "rho {rho}: mean {mean}");
    }
    let cfg = with_jitter(cfg_delay(100.0), 8.0, Distribution::Uniform, 0.9);
    let mut link: Link<S> = Link::new(&cfg, RATE, 12).unwrap();
    let mut quart = [0u32; 4];
    let n = 200_000u64;
    for k in 0..n {
        if let PushOutcome::Queued { drawn_delay_ns, .. } = link.push(k * MS, S::new(k)) {
            let j = drawn_delay_ns as f64 * 1e-6 - 100.0;
            assert!((-8.0..=8.0).contains(&j));
            quart[(((j + 8.0) / 4.0) as usize).min(3)] += 1;
        }
        while link.pop_due(k * MS).is_some() {}
    }
    for q in quart {
        let f = f64::from(q) / n as f64;
        assert!((f - 0.25).abs() < 0.03, "uniform quartiles {quart:?}");
    }
}

/// Histograms record drawn and measured delays.
#[test]
fn stats_histograms() {
    let mut link = Link::new(&cfg_delay(42.0), RATE, 1).unwrap();
    let out = run(&mut link, 0, 1000, MS, 100);
    assert_eq!(out.len(), 1000);
    let st = link.stats();
    assert_eq!(st.drawn_delay.count, 1000);
    assert!((st.drawn_delay.mean_ms - 42.0).abs() < 1e-9);
    assert!((st.drawn_delay.p50_ms - 42.0).abs() <= 0.1 + 1e-9);
    assert!((st.measured_delay.p99_ms - 42.0).abs() <= 0.1 + 1e-9);
    assert_eq!(link.measured_histogram().count(), 1000);
    assert_eq!(link.drawn_histogram().bins().iter().sum::<u64>(), 1000);
    link.reset_stats();
    assert_eq!(link.stats().delivered, 0);
}

/// Gilbert–Elliott losses come in bursts of mean length 1/p_bad_to_good (loss_in_bad = 1,
/// loss_in_good = 0), unlike Bernoulli losses of the same rate.
#[test]
fn gilbert_elliott_is_bursty() {
    let burst_len = |loss: LossConfig| {
        let cfg = DirectionConfig {
            loss: Some(loss),
            ..DirectionConfig::default()
        };
        let mut link: Link<S> = Link::new(&cfg, RATE, 21).unwrap();
        let (mut bursts, mut lost, mut in_burst) = (0u64, 0u64, false);
        for k in 0..200_000u64 {
            let dropped = matches!(link.push(k * MS, S::new(k)), PushOutcome::Dropped(_));
            while link.pop_due(k * MS).is_some() {}
            if dropped {
                lost += 1;
                if !in_burst {
                    bursts += 1;
                }
            }
            in_burst = dropped;
        }
        lost as f64 / bursts as f64
    };
    let ge = burst_len(LossConfig::GilbertElliott {
        p_good_to_bad: 0.01,
        p_bad_to_good: 0.2,
        loss_in_good: 0.0,
        loss_in_bad: 1.0,
    });
    assert!((ge - 5.0).abs() < 0.4, "mean burst {ge}");
    let bern = burst_len(LossConfig::Bernoulli { p: 0.01 / 0.21 });
    assert!(bern < 1.2, "Bernoulli mean burst {bern}");
}
