//! The default deployment, started by `tandem up` as real processes over real iceoryx2 shared
//! memory. Asserts counts, ratios and bounds only — never wall-clock thresholds.

use tandem_tests::{json, process, summary, tandem, unique_name};

const PROCESSES: [&str; 6] = [
    "tandem-plant",
    "tandem-shim-phantom",
    "tandem-shim-quanser",
    "tandem-relay",
    "tandemd-remote",
    "tandemd-local",
];

fn check_report(r: &serde_json::Value, secs: f64) {
    assert_eq!(r["ok"], true, "deployment not ok: {r:#}");
    assert_eq!(
        r["leftover_resources"].as_array().map(Vec::len),
        Some(0),
        "resources left: {r:#}"
    );
    for name in PROCESSES {
        let p = process(r, name);
        assert_eq!(p["exit_code"], 0, "{name} exit code: {p:#}");
        let s = &p["summary"];
        let cycles = s["cycles"].as_f64().unwrap();
        let overruns = s["overruns"].as_f64().unwrap();
        let dur = s["duration_s"].as_f64().unwrap();
        // 1 kHz: every deadline of the process's own run is either a cycle or a counted overrun
        let deadlines = dur * 1000.0;
        assert!(dur > 0.5 * secs, "{name} ran only {dur} s");
        assert!(
            (cycles + overruns) / deadlines > 0.98 && (cycles + overruns) / deadlines < 1.01,
            "{name}: {cycles} cycles + {overruns} overruns in {dur} s"
        );
        assert_eq!(
            s["cycle_allocations"], 0,
            "{name} allocated inside cycles: {s:#}"
        );
    }
}

#[test]
fn default_deployment_runs_at_1khz_with_configured_delays_and_cleans_up() {
    let name = unique_name("default");
    let out = tandem(&["up", "--duration", "4", "--json", "--name", &name]);
    let r = json(&out);
    assert!(out.status.success(), "tandem up failed: {r:#}");
    check_report(&r, 4.0);
    // relay: measured delay (release − sender stamp) within one 1 ms cycle of the configured one
    for (dir, configured) in [("relay_t1", 50.0), ("relay_t2", 70.0)] {
        let d = &r[dir];
        assert_eq!(d["configured_ms"], configured);
        let p50 = d["measured_p50_ms"].as_f64().unwrap();
        assert!(
            (p50 - configured).abs() <= 1.0,
            "{dir}: median {p50} ms vs {configured} ms"
        );
        assert!(d["delivered"].as_u64().unwrap() > 2000, "{dir}: {d}");
    }
    // the sites exchanged packets and ran their laws
    for site in ["tandemd-local", "tandemd-remote"] {
        let s: tandem_daemon::summary::Summary = summary(&r, site);
        assert!(s.extra.kind.law_activations >= 1, "{site}: {s:#?}");
        assert!(s.samples_received > 3000, "{site}: {s:#?}");
    }
    check_phases(&r);
}

/// The host's phase grid (`runtime::lockstep::Phase::wall_offset_ns`): the shims and the plant
/// publish at the start of each period, the controllers read at 12 % of it, and the commands
/// are applied at the next period's start. So each local loop's sensor-to-actuator latency is
/// one period and the state a controller reads is a fraction of one old. Judged on medians, as
/// ratios to the period (with each process on its own random phase, as before the grid, the
/// medians fall anywhere in 0–2 periods and 0–1 period).
fn check_phases(r: &serde_json::Value) {
    let period_ns = 1e6;
    for name in ["tandem-plant", "tandem-shim-phantom", "tandem-shim-quanser"] {
        let s = &process(r, name)["summary"];
        let l = &s["loop_latency_ns"];
        let (n, cycles) = (l["count"].as_f64().unwrap(), s["cycles"].as_f64().unwrap());
        assert!(
            n > 0.5 * cycles,
            "{name}: {n} latencies in {cycles} cycles: {s:#}"
        );
        let p50 = l["p50_ns"].as_f64().unwrap() / period_ns;
        assert!(
            (p50 - 1.0).abs() <= 0.25,
            "{name}: loop latency p50 {p50} periods: {l}"
        );
    }
    for name in ["tandemd-local", "tandemd-remote"] {
        let a = &process(r, name)["summary"]["input_age_ns"];
        let p50 = a["p50_ns"].as_f64().unwrap() / period_ns;
        assert!(p50 <= 0.25, "{name}: state age p50 {p50} periods: {a}");
    }
}

#[test]
fn two_deployments_at_once_do_not_interfere() {
    let a = unique_name("a");
    let b = unique_name("b");
    let ta = std::thread::spawn(move || tandem(&["up", "--duration", "3", "--json", "--name", &a]));
    let tb = std::thread::spawn(move || tandem(&["up", "--duration", "3", "--json", "--name", &b]));
    let (oa, ob) = (ta.join().unwrap(), tb.join().unwrap());
    for out in [&oa, &ob] {
        let r = json(out);
        assert!(out.status.success(), "{r:#}");
        check_report(&r, 3.0);
        // each relay saw only its own deployment's packets: about one per local cycle, not two
        let relay: tandem_relay::summary::Summary = summary(&r, "tandem-relay");
        let local: tandem_daemon::summary::Summary = summary(&r, "tandemd-local");
        let t1_received = relay.extra.kind.link("t1").map_or(0, |h| h.received) as f64;
        let local_cycles = local.cycles as f64;
        assert!(
            t1_received <= local_cycles * 1.001 + 5.0,
            "relay t1 received {t1_received} > local cycles {local_cycles}"
        );
        assert!(
            t1_received >= local_cycles * 0.9,
            "relay t1 received {t1_received} of {local_cycles}"
        );
    }
}

#[test]
fn up_json_has_the_documented_fields() {
    let name = unique_name("json");
    let out = tandem(&["up", "--duration", "2", "--json", "--name", &name]);
    let r = json(&out);
    for k in [
        "deployment",
        "duration_s",
        "processes",
        "relay_t1",
        "relay_t2",
        "leftover_resources",
        "ok",
    ] {
        assert!(r.get(k).is_some(), "missing {k}");
    }
    let s = &process(&r, "tandemd-local")["summary"];
    for k in [
        "cycles",
        "overruns",
        "samples_received",
        "samples_rejected",
        "period_error_ns",
        "cycle_allocations",
    ] {
        assert!(s.get(k).is_some(), "summary missing {k}: {s:#}");
    }
    assert_eq!(r["deployment"], name.as_str());
}

#[test]
fn check_rejects_a_bad_config_naming_the_field() {
    let dir = std::env::temp_dir().join(unique_name("badcfg"));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let text = tandem_cli_default().replace("model = \"quanser\"", "model = \"falcon\"");
    std::fs::write(&bad, text).unwrap();
    let out = tandem(&["check", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("device[1].model") && err.contains("falcon") && err.contains("phantom"),
        "{err}"
    );
    let ok = tandem(&["check"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

fn tandem_cli_default() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/door-opening-delay.toml"
    ))
    .unwrap()
}
