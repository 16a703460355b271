//! Delay traces: parser (good files, bad lines with line numbers, fuzz) and replay through a link.

use crate::common::{run, MS, S};
use proptest::prelude::*;
use tandem_relay::{
    parse_trace, ConfigError, DirectionConfig, Link, ProfileConfig, Trace, TraceErrorKind,
};

#[test]
fn per_sample_file() {
    let t = parse_trace("# recorded 2024-01-01\n50\n 51.5 \n\n52 # spike\r\n50\n").unwrap();
    assert_eq!(t, Trace::PerSample(vec![50.0, 51.5, 52.0, 50.0]));
    assert_eq!(t.max_ms(), 52.0);
    assert_eq!(t.value_at(0.0, 1000.0, false), 50.0);
    assert_eq!(t.value_at(0.001, 1000.0, false), 51.5);
    assert_eq!(t.value_at(0.0025, 1000.0, false), 52.0);
    assert_eq!(
        t.value_at(10.0, 1000.0, false),
        50.0,
        "holds the last value"
    );
    assert_eq!(t.value_at(0.005, 1000.0, true), 51.5, "repeats");
    assert_eq!(
        parse_trace("delay_ms\n3\n").unwrap(),
        Trace::PerSample(vec![3.0])
    );
}

#[test]
fn csv_file() {
    let t = parse_trace("time_s,delay_ms\n0,50\n1.0, 70\n# gap\n3,70\n4,10\n").unwrap();
    assert_eq!(
        t,
        Trace::Timed(vec![(0.0, 50.0), (1.0, 70.0), (3.0, 70.0), (4.0, 10.0)])
    );
    assert_eq!(t.value_at(0.5, 1000.0, false), 60.0);
    assert_eq!(t.value_at(2.0, 1000.0, false), 70.0);
    assert_eq!(t.value_at(3.5, 1000.0, false), 40.0);
    assert_eq!(t.value_at(99.0, 1000.0, false), 10.0);
    assert_eq!(t.value_at(4.5, 1000.0, true), 60.0);
    let late = parse_trace("2,30\n3,40\n").unwrap();
    assert_eq!(
        late.value_at(0.0, 1000.0, false),
        30.0,
        "first value before the start"
    );
}

fn line_of(text: &str) -> (usize, TraceErrorKind) {
    let e = parse_trace(text).unwrap_err();
    (e.line, e.kind)
}

#[test]
fn bad_lines_report_their_number() {
    let (l, k) = line_of("50\n51\nfifty\n");
    assert_eq!(l, 3);
    assert!(matches!(
        k,
        TraceErrorKind::NotANumber {
            column: "delay_ms",
            ..
        }
    ));

    let (l, k) = line_of("# c\n50\n-1\n");
    assert_eq!(l, 3);
    assert!(matches!(k, TraceErrorKind::OutOfRange { .. }));

    assert_eq!(line_of("1\nNaN\n").0, 2);
    assert_eq!(line_of("1\ninf\n").0, 2);
    assert_eq!(line_of("1\n20000\n").0, 2);

    let (l, k) = line_of("50\n1,2\n");
    assert_eq!(
        (l, k),
        (
            2,
            TraceErrorKind::FieldCount {
                expected: 1,
                found: 2
            }
        )
    );

    let (l, k) = line_of("t,d\n0,1\n\n1,2,3\n");
    assert_eq!(
        (l, k),
        (
            4,
            TraceErrorKind::FieldCount {
                expected: 2,
                found: 3
            }
        )
    );

    let (l, k) = line_of("0,1\n1,2\n1,3\n");
    assert_eq!(l, 3);
    assert!(matches!(k, TraceErrorKind::NotIncreasing { .. }));

    let (l, k) = line_of("0,1\n-1,2\n");
    assert_eq!(l, 2);
    assert!(matches!(
        k,
        TraceErrorKind::OutOfRange {
            column: "time_s",
            ..
        }
    ));

    let (l, k) = line_of("0,1\n1,x\n");
    assert_eq!(l, 2);
    assert!(matches!(
        k,
        TraceErrorKind::NotANumber {
            column: "delay_ms",
            ..
        }
    ));

    assert_eq!(line_of(""), (0, TraceErrorKind::Empty));
    assert_eq!(line_of("# only a comment\n\n"), (0, TraceErrorKind::Empty));
    assert_eq!(line_of("time_s,delay_ms\n"), (0, TraceErrorKind::Empty));

    let msg = parse_trace("0,1\n1,2\n1,3\n").unwrap_err().to_string();
    assert!(msg.starts_with("line 3: "), "{msg}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// The parser never panics, whatever the input.
    #[test]
    fn parser_never_panics(text in "(?s).{0,400}") {
        let _ = parse_trace(&text);
    }

    /// Nor on line-structured near-miss input.
    #[test]
    fn parser_never_panics_on_lines(lines in proptest::collection::vec(
        "[0-9 .,eE+#inaf-]{0,12}", 0..40)) {
        let text = lines.join("\n");
        if let Ok(t) = parse_trace(&text) {
            prop_assert!(!t.is_empty());
            prop_assert!(t.max_ms().is_finite() && t.max_ms() <= 10_000.0);
        }
    }

    /// Written traces parse back to the same values.
    #[test]
    fn round_trip(vals in proptest::collection::vec(0.0f64..10_000.0, 1..100), csv in any::<bool>()) {
        if csv {
            let text: String = vals.iter().enumerate()
                .map(|(i, v)| format!("{},{v}\n", i as f64 * 0.01)).collect();
            let want: Vec<(f64, f64)> = vals.iter().enumerate()
                .map(|(i, v)| (i as f64 * 0.01, *v)).collect();
            prop_assert_eq!(parse_trace(&format!("time_s,delay_ms\n{text}")).unwrap(), Trace::Timed(want));
        } else {
            let text: String = vals.iter().map(|v| format!("{v}\n")).collect();
            prop_assert_eq!(parse_trace(&text).unwrap(), Trace::PerSample(vals));
        }
    }
}

fn trace_cfg(path: &std::path::Path, repeat: bool) -> DirectionConfig {
    DirectionConfig {
        profile: Some(ProfileConfig::Trace {
            path: path.to_path_buf(),
            repeat,
        }),
        ..Default::default()
    }
}

#[test]
fn link_replays_a_trace_file() {
    let dir = std::env::temp_dir().join(format!("tandem-relay-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let per_sample = dir.join("samples.txt");
    let values: Vec<f64> = (0..500).map(|i| 20.0 + f64::from(i % 50)).collect();
    let text: String = values.iter().map(|v| format!("{v}\n")).collect();
    std::fs::write(&per_sample, text).unwrap();

    let mut link = Link::new(&trace_cfg(&per_sample, true), 1000.0, 1).unwrap();
    let out = run(&mut link, 7 * MS, 1500, MS, 500);
    assert_eq!(out.len(), 1500);
    for o in &out {
        let k = o.d.sample.seq as usize;
        assert_eq!(
            o.d.drawn_delay_ns,
            (values[k % 500] * 1e6) as u64,
            "sample {k}"
        );
    }

    let csv = dir.join("delays.csv");
    std::fs::write(&csv, "time_s,delay_ms\n0,10\n1,110\n").unwrap();
    let mut link = Link::new(&trace_cfg(&csv, false), 1000.0, 1).unwrap();
    let out = run(&mut link, 0, 2000, MS, 500);
    for o in &out {
        let t = o.d.arrival_ns as f64 * 1e-9;
        let want = if t < 1.0 { 10.0 + 100.0 * t } else { 110.0 };
        assert!((o.d.drawn_delay_ns as f64 * 1e-6 - want).abs() < 1e-6);
    }
    // The loaded trace can be re-applied at runtime; another file cannot (no I/O in the cycle).
    link.reconfigure(&trace_cfg(&csv, true)).unwrap();
    let e = link
        .reconfigure(&trace_cfg(&per_sample, false))
        .unwrap_err();
    assert!(matches!(e, ConfigError::TraceNotLoaded { .. }));
    link.reconfigure(&DirectionConfig::default()).unwrap();
    link.reconfigure(&trace_cfg(&csv, false)).unwrap();

    // A bad file is a config error naming the path and the line.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "0,1\n0.5,2\n0.4,3\n").unwrap();
    let e = Link::<S>::new(&trace_cfg(&bad, false), 1000.0, 1).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("profile.path") && msg.contains("bad.csv") && msg.contains("line 3"),
        "{msg}"
    );
    let e = Link::<S>::new(&trace_cfg(&dir.join("missing.csv"), false), 1000.0, 1).unwrap_err();
    assert!(matches!(e, ConfigError::Trace { .. }), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();

    // An in-memory trace works without a file.
    let mut link = Link::<S>::with_trace(
        &trace_cfg(std::path::Path::new("mem"), false),
        1000.0,
        1,
        Some(Trace::PerSample(vec![3.0])),
    )
    .unwrap();
    assert!(matches!(
        link.push(0, S::new(0)),
        tandem_relay::PushOutcome::Queued {
            drawn_delay_ns: 3_000_000,
            ..
        }
    ));
}
