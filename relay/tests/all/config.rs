//! Configuration: TOML schema, defaults, and validation errors that name the field.

use crate::common::{MS, S};
use proptest::prelude::*;
use tandem_relay::{
    Direction, DirectionConfig, Distribution, JitterConfig, Link, LossConfig, ProbabilityConfig,
    ProfileConfig, PushOutcome, RelayConfig,
};

const EXAMPLE: &str = r#"
[deployment]
name = "lab"

[relay]
seed = 42

[relay.t1]
delay_ms = 50.0
rate_limit_ms = 2.0
max_delay_ms = 500.0

[relay.t1.jitter]
ms = 5.0
distribution = "normal"
correlation = 0.25

[relay.t1.loss]
model = "gilbert-elliott"
p_good_to_bad = 0.01
p_bad_to_good = 0.3

[relay.t1.duplicate]
probability = 0.001
[relay.t1.corrupt]
probability = 0.0001
[relay.t1.reorder]
probability = 0.01

[relay.t2]
delay_ms = 70.0
[relay.t2.profile]
kind = "step"
at_s = 10.0
to_ms = 120.0
[relay.t2.loss]
model = "bernoulli"
p = 0.02
"#;

#[test]
fn example_parses_and_validates() {
    let c = RelayConfig::from_toml_str(EXAMPLE).unwrap();
    c.validate().unwrap();
    assert_eq!(c.seed, 42);
    assert_eq!(c.t1.delay_ms, 50.0);
    assert_eq!(
        c.t1.jitter,
        Some(JitterConfig {
            ms: 5.0,
            distribution: Distribution::Normal,
            correlation: 0.25
        })
    );
    assert_eq!(
        c.t1.loss,
        Some(LossConfig::GilbertElliott {
            p_good_to_bad: 0.01,
            p_bad_to_good: 0.3,
            loss_in_good: 0.0,
            loss_in_bad: 1.0
        })
    );
    assert_eq!(c.t1.reorder, Some(ProbabilityConfig { probability: 0.01 }));
    assert_eq!(
        c.t2.profile,
        Some(ProfileConfig::Step {
            at_s: 10.0,
            to_ms: 120.0
        })
    );
    assert_eq!(c.t2.loss, Some(LossConfig::Bernoulli { p: 0.02 }));
    let l1: Link<S> = c.link(Direction::T1, 1000.0).unwrap();
    let l2: Link<S> = c.link(Direction::T2, 1000.0).unwrap();
    assert!(l1.capacity() >= 500);
    assert!(l2.capacity() >= 1000, "default headroom 1000 ms");
    assert_ne!(c.link_seed(Direction::T1), c.link_seed(Direction::T2));
}

#[test]
fn other_profiles_parse() {
    for (text, want) in [
        (
            "kind = \"ramp\"\nt0_s = 1\nt1_s = 2\nfrom_ms = 10\nto_ms = 20",
            ProfileConfig::Ramp {
                t0_s: 1.0,
                t1_s: 2.0,
                from_ms: 10.0,
                to_ms: 20.0,
            },
        ),
        (
            "kind = \"sine\"\nmean_ms = 50\namplitude_ms = 20\nperiod_s = 4",
            ProfileConfig::Sine {
                mean_ms: 50.0,
                amplitude_ms: 20.0,
                period_s: 4.0,
            },
        ),
        (
            "kind = \"trace\"\npath = \"d.csv\"\nrepeat = true",
            ProfileConfig::Trace {
                path: "d.csv".into(),
                repeat: true,
            },
        ),
    ] {
        let doc = format!("[relay.t1.profile]\n{text}\n");
        let c = RelayConfig::from_toml_str(&doc).unwrap();
        assert_eq!(c.t1.profile, Some(want));
    }
    let mut c = RelayConfig::from_toml_str(
        "[relay.t2.profile]\nkind = \"trace\"\npath = \"traces/d.csv\"\n",
    )
    .unwrap();
    c.resolve_paths(std::path::Path::new("/etc/tandem"));
    assert_eq!(
        c.t2.trace_path(),
        Some(std::path::Path::new("/etc/tandem/traces/d.csv"))
    );
}

#[test]
fn default_is_transparent() {
    let c = RelayConfig::from_toml_str("").unwrap();
    assert_eq!(c, RelayConfig::default());
    c.validate().unwrap();
    let mut l: Link<S> = Link::new(&c.t1, 1000.0, 0).unwrap();
    assert!(matches!(
        l.push(5 * MS, S::new(0)),
        PushOutcome::Queued {
            release_ns: 5_000_000,
            ..
        }
    ));
    let d = l.pop_due(5 * MS).unwrap();
    assert_eq!(d.sample, S::new(0));
}

#[test]
fn unknown_fields_are_rejected() {
    for doc in [
        "[relay]\nsed = 1",
        "[relay.t1]\ndelay = 5",
        "[relay.t1.jitter]\nms = 1\ncorelation = 0.5",
        "[relay.t1.loss]\nmodel = \"bernoulli\"\np = 0.1\nq = 0.2",
        "[relay.t1.loss]\nmodel = \"gilbert\"\np = 0.1",
        "[relay.t1.profile]\nkind = \"step\"\nat_s = 1\nto_ms = 2\nfrom_ms = 3",
        "[relay.t1.reorder]\nprobability = 0.1\ngap = 5",
        "[relay.t1.jitter]\nms = 1\ndistribution = \"gaussian\"",
    ] {
        let e = RelayConfig::from_toml_str(doc);
        assert!(e.is_err(), "accepted: {doc}");
    }
}

#[test]
fn errors_name_field_value_and_allowed() {
    let mut c = RelayConfig::default();
    c.t2.jitter = Some(JitterConfig {
        ms: 2.0,
        distribution: Distribution::Uniform,
        correlation: 1.5,
    });
    let e = c.validate().unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("relay.t2.jitter.correlation = 1.5"),
        "{msg}"
    );
    assert!(msg.contains("[0, 1]"), "{msg}");

    let mut d = DirectionConfig {
        delay_ms: 10.0,
        ..Default::default()
    };
    d.profile = Some(ProfileConfig::Sine {
        mean_ms: 10.0,
        amplitude_ms: 5.0,
        period_s: 1.0,
    });
    assert_eq!(d.validate().unwrap_err().field(), "delay_ms");
    d.delay_ms = 0.0;
    d.validate().unwrap();
    let e = Link::<S>::new(&d, f64::NAN, 0).unwrap_err();
    assert_eq!(e.field(), "input_rate_hz");
    let e = Link::<S>::new(&d, 0.0, 0).unwrap_err();
    assert_eq!(e.field(), "input_rate_hz");
    d.profile = Some(ProfileConfig::Ramp {
        t0_s: 2.0,
        t1_s: 1.0,
        from_ms: 0.0,
        to_ms: 1.0,
    });
    assert_eq!(d.validate().unwrap_err().field(), "profile.t1_s");
    let e = RelayConfig {
        t1: d,
        ..Default::default()
    }
    .link::<S>(Direction::T1, 1000.0)
    .unwrap_err();
    assert!(
        e.to_string().starts_with("relay.t1.profile.t1_s = 1"),
        "{e}"
    );
}

/// Every numeric field, one at a time.
fn set_field(which: usize, v: f64) -> (DirectionConfig, &'static str) {
    let mut c = DirectionConfig::default();
    let name = match which {
        0 => {
            c.delay_ms = v;
            "delay_ms"
        }
        1 => {
            c.jitter = Some(JitterConfig {
                ms: v,
                distribution: Distribution::Normal,
                correlation: 0.0,
            });
            "jitter.ms"
        }
        2 => {
            c.jitter = Some(JitterConfig {
                ms: 1.0,
                distribution: Distribution::Pareto,
                correlation: v,
            });
            "jitter.correlation"
        }
        3 => {
            c.loss = Some(LossConfig::Bernoulli { p: v });
            "loss.p"
        }
        4 => {
            c.loss = Some(LossConfig::GilbertElliott {
                p_good_to_bad: v,
                p_bad_to_good: 0.5,
                loss_in_good: 0.0,
                loss_in_bad: 1.0,
            });
            "loss.p_good_to_bad"
        }
        5 => {
            c.loss = Some(LossConfig::GilbertElliott {
                p_good_to_bad: 0.1,
                p_bad_to_good: 0.5,
                loss_in_good: 0.0,
                loss_in_bad: v,
            });
            "loss.loss_in_bad"
        }
        6 => {
            c.duplicate = Some(ProbabilityConfig { probability: v });
            "duplicate.probability"
        }
        7 => {
            c.corrupt = Some(ProbabilityConfig { probability: v });
            "corrupt.probability"
        }
        8 => {
            c.reorder = Some(ProbabilityConfig { probability: v });
            "reorder.probability"
        }
        9 => {
            c.rate_limit_ms = v;
            "rate_limit_ms"
        }
        10 => {
            c.max_delay_ms = Some(v);
            "max_delay_ms"
        }
        11 => {
            c.profile = Some(ProfileConfig::Step {
                at_s: v,
                to_ms: 5.0,
            });
            "profile.at_s"
        }
        12 => {
            c.profile = Some(ProfileConfig::Step {
                at_s: 1.0,
                to_ms: v,
            });
            "profile.to_ms"
        }
        13 => {
            c.profile = Some(ProfileConfig::Sine {
                mean_ms: 100.0,
                amplitude_ms: 10.0,
                period_s: v,
            });
            "profile.period_s"
        }
        _ => {
            c.profile = Some(ProfileConfig::Ramp {
                t0_s: 0.0,
                t1_s: 1.0,
                from_ms: v,
                to_ms: 1.0,
            });
            "profile.from_ms"
        }
    };
    (c, name)
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-0.0),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        Just(1e300),
        -1e6f64..1e6,
        -2.0f64..2.0,
        any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// NaN, negative or huge values never panic: they are validation errors naming the field;
    /// accepted values build a link that runs.
    #[test]
    fn bad_values_are_errors_naming_the_field(which in 0usize..15, v in any_f64(),
                                              rate in any_f64()) {
        let (c, name) = set_field(which, v);
        match c.validate() {
            Err(e) => {
                prop_assert_eq!(e.field(), name, "{}", e);
                let msg = e.to_string();
                prop_assert!(msg.contains(name) && msg.contains("not allowed"), "{}", msg);
                prop_assert!(Link::<S>::new(&c, 1000.0, 1).is_err());
            }
            Ok(()) => {
                prop_assert!(v.is_finite());
                let mut l = Link::<S>::new(&c, 1000.0, 1).unwrap();
                for k in 0..50u64 {
                    l.push(k * MS, S::new(k));
                    while l.pop_due(k * MS).is_some() {}
                }
            }
        }
        // Any rate: error or a working link, never a panic.
        if let Ok(mut l) = Link::<S>::new(&c, rate, 2) {
            l.push(u64::MAX - 5, S::new(0));
            let _ = l.pop_due(u64::MAX);
            let _ = l.stats();
        }
    }

    /// Extreme clocks (huge, backwards) never panic and never lose a sample silently.
    #[test]
    fn extreme_clock_values(times in proptest::collection::vec(any::<u64>(), 1..200)) {
        let mut c = DirectionConfig { delay_ms: 5.0, ..Default::default() };
        c.jitter = Some(JitterConfig { ms: 3.0, distribution: Distribution::Pareto, correlation: 0.5 });
        c.profile = Some(ProfileConfig::Step { at_s: 1.0, to_ms: 9.0 });
        c.reorder = Some(ProbabilityConfig { probability: 0.2 });
        c.rate_limit_ms = 1.0;
        let mut l = Link::<S>::new(&c, 1000.0, 3).unwrap();
        for (k, &t) in times.iter().enumerate() {
            l.push(t, S::new(k as u64));
            while l.pop_due(t).is_some() {}
        }
        while l.pop_due(u64::MAX).is_some() {}
        let st = l.stats();
        prop_assert_eq!(st.queue_depth, 0);
        prop_assert_eq!(st.received + st.duplicated,
            st.delivered + st.dropped_loss + st.dropped_rate + st.dropped_overflow);
    }
}
