//! The delayed tele-rehabilitation deployment (`config/telerehab-delay.toml`: 20 / 50 / 100 ms
//! per operator) on the wall clock, started by `tandem up`: 9 processes over real iceoryx2
//! shared memory. Short (8 s; the 60 s run is measured by hand, README); asserts ratios and
//! counts only — 0 allocations inside cycles, and every process paced at 1 kHz: every deadline
//! of its own run a cycle or a counted overrun (the overrun share is printed: it is the
//! machine's load, not a property of the code).

use tandem_tests::{json, tandem, unique_name};

const SECS: f64 = 8.0;

#[test]
fn seed001_delayed_deployment_runs_at_1khz_without_cycle_allocations() {
    let cfg = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/telerehab-delay.toml"
    );
    let name = unique_name("s1wall");
    let out = tandem(&[
        "up",
        cfg,
        "--duration",
        &SECS.to_string(),
        "--json",
        "--name",
        &name,
    ]);
    let r = json(&out);
    assert!(
        out.status.success() && r["ok"] == true,
        "tandem up failed: {r:#}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let procs = r["processes"].as_array().unwrap();
    assert_eq!(procs.len(), 9, "plant, 3 shims, relay, 4 sites: {r:#}");
    for p in procs {
        let name = p["name"].as_str().unwrap();
        let s = &p["summary"];
        assert_eq!(
            s["cycle_allocations"], 0,
            "{name} allocated in a cycle: {s:#}"
        );
        let cycles = s["cycles"].as_f64().unwrap();
        let overruns = s["overruns"].as_f64().unwrap();
        let dur = s["duration_s"].as_f64().unwrap();
        assert!(dur > 0.5 * SECS, "{name} ran only {dur} s");
        // 1 kHz: every deadline of the process's own run is a cycle or a counted overrun (a
        // deadline missed and skipped); how many are overruns depends on the machine's load, so
        // it is printed, not gated
        let deadlines = dur * 1000.0;
        assert!(
            (cycles + overruns) / deadlines > 0.98 && (cycles + overruns) / deadlines < 1.01,
            "{name}: {cycles} cycles + {overruns} overruns in {dur} s"
        );
        eprintln!(
            "{name}: {cycles} cycles, {overruns} overruns ({:.2} %) in {dur:.2} s",
            100.0 * overruns / (cycles + overruns)
        );
    }
    // the sites that serve the ball: the VE site's law ran (no output refused as non-finite)
    let ve = procs
        .iter()
        .find(|p| p["name"] == "tandemd-ve")
        .expect("tandemd-ve");
    assert_eq!(ve["summary"]["extra"]["outputs"]["non_finite"], 0);
}
