//! Configuration: TOML schema (one hop per `[[link]]`, earlier `[relay.t1]`/`[relay.t2]` files
//! migrated), defaults, seeds, and validation errors that name the link and the field.

use crate::common::{MS, S};
use proptest::prelude::*;
use tandem_relay::{
    DirectionConfig, Distribution, JitterConfig, Link, LinkImpairments, LossConfig,
    ProbabilityConfig, ProfileConfig, PushOutcome, RelayConfig,
};

/// A deployment file of the earlier two-site layout (one device, so sites `local` and `remote`
/// and links `t1`, `t2`) with `relay` appended.
fn legacy(relay: &str) -> String {
    format!(
        "name = \"lab\"\n[[device]]\nname = \"phantom\"\nmodel = \"phantom\"\ntask = \"primary\"\n{relay}\n"
    )
}

/// A deployment file with `[[site]]` entries a, b, c and `links` appended.
fn v2(links: &str) -> String {
    format!(
        "name = \"lab\"\n\
         [[site]]\nname = \"a\"\nrole = \"operator\"\n\
         [[site]]\nname = \"b\"\nrole = \"robot\"\n\
         [[site]]\nname = \"c\"\nrole = \"robot\"\n{links}\n"
    )
}

/// The earlier relay's per-direction seed derivation, pinned: files of the earlier layout must
/// keep drawing the same streams.
fn old_seed(seed: u64, salt: u64) -> u64 {
    let mut x = (seed ^ salt).wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

const EXAMPLE: &str = r#"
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
    let c = RelayConfig::from_toml_str(&legacy(EXAMPLE)).unwrap();
    c.validate().unwrap();
    assert_eq!(c.seed, 42);
    assert_eq!(c.names(), ["t1", "t2"]);
    let t1 = c.get("t1").unwrap();
    let t2 = c.get("t2").unwrap();
    assert_eq!(t1.delay_ms, 50.0);
    assert_eq!(
        t1.jitter,
        Some(JitterConfig {
            ms: 5.0,
            distribution: Distribution::Normal,
            correlation: 0.25
        })
    );
    assert_eq!(
        t1.loss,
        Some(LossConfig::GilbertElliott {
            p_good_to_bad: 0.01,
            p_bad_to_good: 0.3,
            loss_in_good: 0.0,
            loss_in_bad: 1.0
        })
    );
    assert_eq!(t1.reorder, Some(ProbabilityConfig { probability: 0.01 }));
    assert_eq!(
        t2.profile,
        Some(ProfileConfig::Step {
            at_s: 10.0,
            to_ms: 120.0
        })
    );
    assert_eq!(t2.loss, Some(LossConfig::Bernoulli { p: 0.02 }));
    let l1: Link<S> = c.build_link(0, 1000.0).unwrap();
    let l2: Link<S> = c.build_link(1, 1000.0).unwrap();
    assert!(l1.capacity() >= 500);
    assert!(l2.capacity() >= 1000, "default headroom 1000 ms");
    assert_ne!(c.link_seed("t1"), c.link_seed("t2"));
    // an earlier file draws exactly the streams it drew before links were data
    assert_eq!(c.link_seed("t1"), old_seed(42, 0x7431_7431_7431_7431));
    assert_eq!(c.link_seed("t2"), old_seed(42, 0x7432_7432_7432_7432));
}

/// The same hops written as `[[link]]` entries give the same configuration (and seeds).
#[test]
fn links_as_data_match_the_earlier_layout() {
    let text = EXAMPLE
        .replace(
            "[relay.t1]",
            "[[link]]\nname = \"t1\"\nfrom = \"a\"\nto = \"b\"",
        )
        .replace(
            "[relay.t2]",
            "[[link]]\nname = \"t2\"\nfrom = \"b\"\nto = \"a\"",
        )
        .replace("[relay.t1.", "[link.")
        .replace("[relay.t2.", "[link.");
    let c = RelayConfig::from_toml_str(&v2(&text)).unwrap();
    let old = RelayConfig::from_toml_str(&legacy(EXAMPLE)).unwrap();
    assert_eq!(c, old);
}

#[test]
fn three_links_give_three_hops_with_their_own_delays_and_seeds() {
    let c = RelayConfig::from_toml_str(&v2(r#"
[relay]
seed = 7
[[link]]
name = "ab"
from = "a"
to = "b"
delay_ms = 20.0
[[link]]
name = "bc"
from = "b"
to = "c"
delay_ms = 30.0
jitter = { ms = 2.0 }
[[link]]
name = "ca"
from = "c"
to = "a"
delay_ms = 40.0
"#))
    .unwrap();
    assert_eq!(c.names(), ["ab", "bc", "ca"]);
    let delays: Vec<_> = c.links.iter().map(|l| l.cfg.delay_ms).collect();
    assert_eq!(delays, [20.0, 30.0, 40.0]);
    assert_eq!(c.get("bc").unwrap().jitter.unwrap().ms, 2.0);
    let seeds: Vec<_> = c.names().iter().map(|n| c.link_seed(n)).collect();
    assert!(
        seeds[0] != seeds[1] && seeds[1] != seeds[2] && seeds[0] != seeds[2],
        "{seeds:x?}"
    );
    // seeds depend on the shared seed and the name only (not on the link's position)
    assert_eq!(seeds[2], tandem_relay::link_seed(7, "ca"));
    assert_ne!(seeds[2], tandem_relay::link_seed(8, "ca"));
    // other names salt with FNV-1a (64-bit test vector of "a")
    assert_eq!(tandem_relay::impair::link_salt("a"), 0xaf63_dc4c_8601_ec8c);
    // each hop delays by its own link's delay
    for (i, want) in [(0, 20), (1, 30), (2, 40)] {
        let mut l: Link<S> = c.build_link(i, 1000.0).unwrap();
        l.push(0, S::new(0));
        let out = l.pop_due(u64::MAX).unwrap();
        let ms = out.drawn_delay_ns as f64 * 1e-6;
        assert!((ms - want as f64).abs() <= 2.0 * 4.0, "link {i}: {ms} ms");
        if i != 1 {
            assert_eq!(out.drawn_delay_ns, want * MS, "link {i}");
        }
    }
    // the same impairments on two names draw different jitter
    let same = v2(r#"
[[link]]
name = "ab"
from = "a"
to = "b"
jitter = { ms = 5.0 }
[[link]]
name = "ba"
from = "b"
to = "a"
jitter = { ms = 5.0 }
"#);
    let c = RelayConfig::from_toml_str(&same).unwrap();
    let draws = |i| {
        let mut l: Link<S> = c.build_link(i, 1000.0).unwrap();
        (0..20u64)
            .map(|k| match l.push(k * MS, S::new(k)) {
                PushOutcome::Queued { release_ns, .. } => release_ns,
                o => panic!("{o:?}"),
            })
            .collect::<Vec<_>>()
    };
    assert_ne!(draws(0), draws(1));
}

#[test]
fn a_bad_impairment_names_the_link_and_the_field() {
    let link = |extra: &str| {
        v2(&format!(
            "[[link]]\nname = \"ab\"\nfrom = \"a\"\nto = \"b\"\n\
             [[link]]\nname = \"bc\"\nfrom = \"b\"\nto = \"c\"\n{extra}\n"
        ))
    };
    for (extra, field, text) in [
        (
            "jitter = { ms = 5.0, correlation = 1.5 }",
            "link[1].jitter.correlation",
            "link[1].jitter.correlation = 1.5: ",
        ),
        (
            "delay_ms = -3.0",
            "link[1].delay_ms",
            "link[1].delay_ms = -3: ",
        ),
        (
            "delai_ms = 3.0",
            "link[1].delai_ms",
            "link[1].delai_ms: unknown field",
        ),
        (
            "jitter = { ms = 1.0, corelation = 0.5 }",
            "link[1].jitter",
            "link[1].jitter: unknown field `corelation`",
        ),
        (
            "loss = { model = \"gilbert\", p = 0.1 }",
            "link[1].loss",
            "link[1].loss: unknown variant `gilbert`",
        ),
        (
            "delay_ms = \"5\"",
            "link[1].delay_ms",
            "link[1].delay_ms: invalid type",
        ),
    ] {
        let e = RelayConfig::from_toml_str(&link(extra)).unwrap_err();
        assert_eq!(e.path, field, "{e}");
        assert!(e.to_string().ends_with("(link \"bc\")"), "{e}");
        assert!(e.to_string().starts_with(text), "{e}");
    }
    // the [relay] table itself
    let e = RelayConfig::from_toml_str(&link("[relay]\nsed = 1")).unwrap_err();
    assert_eq!(e.path, "relay", "{e}");
    assert!(e.to_string().contains("sed"), "{e}");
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
        let doc = legacy(&format!("[relay.t1.profile]\n{text}\n"));
        let c = RelayConfig::from_toml_str(&doc).unwrap();
        assert_eq!(c.get("t1").unwrap().profile, Some(want));
    }
    // relative trace paths resolve per link
    let mut c =
        RelayConfig::from_toml_str(&v2("[[link]]\nname = \"ab\"\nfrom = \"a\"\nto = \"b\"\n\
         profile = { kind = \"trace\", path = \"traces/ab.csv\" }\n\
         [[link]]\nname = \"bc\"\nfrom = \"b\"\nto = \"c\"\n\
         profile = { kind = \"trace\", path = \"/abs/bc.csv\" }\n"))
        .unwrap();
    c.resolve_paths(std::path::Path::new("/etc/tandem"));
    assert_eq!(
        c.get("ab").unwrap().trace_path(),
        Some(std::path::Path::new("/etc/tandem/traces/ab.csv"))
    );
    assert_eq!(
        c.get("bc").unwrap().trace_path(),
        Some(std::path::Path::new("/abs/bc.csv"))
    );
}

#[test]
fn default_is_transparent() {
    let c = RelayConfig::from_toml_str(&legacy("")).unwrap();
    assert_eq!(c.names(), ["t1", "t2"]);
    assert!(c.links.iter().all(|l| l.cfg == DirectionConfig::default()));
    c.validate().unwrap();
    let mut l: Link<S> = Link::new(&c.links[0].cfg, 1000.0, 0).unwrap();
    assert!(matches!(
        l.push(5 * MS, S::new(0)),
        PushOutcome::Queued {
            release_ns: 5_000_000,
            ..
        }
    ));
    let d = l.pop_due(5 * MS).unwrap();
    assert_eq!(d.sample, S::new(0));
    // an earlier file without devices keeps both links, transparent
    let c = RelayConfig::from_toml_str("name = \"lab\"\n").unwrap();
    assert_eq!(c.names(), ["t1", "t2"]);
    assert!(c.links.iter().all(|l| l.cfg == DirectionConfig::default()));
}

#[test]
fn unknown_fields_are_rejected() {
    for (doc, field) in [
        ("[relay]\nsed = 1", "relay"),
        ("[relay.t1]\ndelay = 5", "link[0].delay"),
        (
            "[relay.t1.jitter]\nms = 1\ncorelation = 0.5",
            "link[0].jitter",
        ),
        (
            "[relay.t1.loss]\nmodel = \"bernoulli\"\np = 0.1\nq = 0.2",
            "link[0].loss",
        ),
        (
            "[relay.t1.loss]\nmodel = \"gilbert\"\np = 0.1",
            "link[0].loss",
        ),
        (
            "[relay.t2.profile]\nkind = \"step\"\nat_s = 1\nto_ms = 2\nfrom_ms = 3",
            "link[1].profile",
        ),
        (
            "[relay.t1.reorder]\nprobability = 0.1\ngap = 5",
            "link[0].reorder",
        ),
        (
            "[relay.t1.jitter]\nms = 1\ndistribution = \"gaussian\"",
            "link[0].jitter",
        ),
    ] {
        match RelayConfig::from_toml_str(&legacy(doc)) {
            Ok(_) => panic!("accepted: {doc}"),
            Err(e) => assert_eq!(e.path, field, "{doc}: {e}"),
        }
    }
}

#[test]
fn errors_name_field_value_and_allowed() {
    let mut c = RelayConfig::from_toml_str(&legacy("")).unwrap();
    c.links[1].cfg.jitter = Some(JitterConfig {
        ms: 2.0,
        distribution: Distribution::Uniform,
        correlation: 1.5,
    });
    let e = c.validate().unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("link[1].jitter.correlation = 1.5: ") && msg.ends_with("(link \"t2\")"),
        "{msg}"
    );
    assert!(msg.contains("[0, 1]"), "{msg}");
    assert_eq!(e.path, "link[1].jitter.correlation");
    assert_eq!(e.value, "1.5");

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
        links: vec![LinkImpairments {
            name: "t1".into(),
            cfg: d,
        }],
        ..Default::default()
    }
    .build_link::<S>(0, 1000.0)
    .unwrap_err();
    assert!(
        e.to_string().starts_with("link[0].profile.t1_s = 1: ")
            && e.to_string().ends_with("(link \"t1\")"),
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
