//! Seed 001 (tele-rehabilitation, Sharifi et al.) through the whole system: `tandem up` on the
//! stepped clock, hosted in one process (`--single-process`; `stepped.rs` holds it to the
//! multi-process run digest by digest), runs the virtual-environment plant, three simulated Phantoms with their
//! operators, four `tandemd` (three operator sites, the VE site) and the relay with six links;
//! `tandem report --json` measures the acceptance figures from the recording.
//!
//! For CI the scenario runs at half its time scale (every script phase and the VF switch at
//! half their times, 120 s in all), which keeps each move, dwell and both VF modes: the figures
//! mean the same thing as in the 240 s file. Bad input: a negative ζ, a mid-point outside the
//! workspace, an operator count the plant cannot serve and an operator site without its device
//! fail `tandem check` naming the field, and `tandem up` starts nothing.

use std::path::{Path, PathBuf};
use tandem_tests::{json, process, tandem, unique_name};

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config")
}

/// Scales every time of a TOML tree: the keys `start_s`, `duration_s`, `assist_after_s`.
fn scale_times(v: &mut toml::Value, k: f64) {
    match v {
        toml::Value::Table(t) => {
            for (key, x) in t.iter_mut() {
                match (key.as_str(), x.as_float()) {
                    ("start_s" | "duration_s" | "assist_after_s", Some(f)) => {
                        *x = toml::Value::Float(f * k)
                    }
                    _ => scale_times(x, k),
                }
            }
        }
        toml::Value::Array(a) => a.iter_mut().for_each(|x| scale_times(x, k)),
        _ => {}
    }
}

/// A copy of `file` (and its scenario) in `dir`, time-scaled by `k`, edited by `edit`.
fn variant(file: &str, dir: &Path, k: f64, edit: impl Fn(&mut toml::Table)) -> PathBuf {
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    let mut dep: toml::Table = std::fs::read_to_string(config_dir().join(file))
        .unwrap()
        .parse()
        .unwrap();
    let mut sc: toml::Value =
        std::fs::read_to_string(config_dir().join("scenarios/telerehab.toml"))
            .unwrap()
            .parse()
            .unwrap();
    scale_times(&mut sc, k);
    let mut v = toml::Value::Table(dep.clone());
    scale_times(&mut v, k);
    if let toml::Value::Table(t) = v {
        dep = t;
    }
    edit(&mut dep);
    std::fs::write(
        dir.join("scenarios/telerehab.toml"),
        toml::to_string(&sc).unwrap(),
    )
    .unwrap();
    let path = dir.join(file);
    std::fs::write(&path, toml::to_string(&dep).unwrap()).unwrap();
    path
}

fn run_and_report(cfg: &Path, tag: &str) -> (serde_json::Value, serde_json::Value) {
    let name = unique_name(tag);
    let rec = cfg.with_extension("mcap");
    let out = tandem(&[
        "up",
        cfg.to_str().unwrap(),
        "--single-process",
        "--json",
        "--name",
        &name,
        "--record",
        rec.to_str().unwrap(),
    ]);
    let up = json(&out);
    assert!(
        out.status.success() && up["ok"] == true,
        "tandem up failed: {up:#}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep_dir = cfg.with_extension("report");
    let out = tandem(&[
        "report",
        rec.to_str().unwrap(),
        "--out",
        rep_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep = json(&out);
    (up, rep["sections"]["seed001"]["table"].clone())
}

/// The acceptance bounds every run must meet.
fn check_acceptance(up: &serde_json::Value, s: &serde_json::Value) {
    for p in up["processes"].as_array().unwrap() {
        let sm = &p["summary"];
        assert_eq!(
            sm["cycle_allocations"], 0,
            "{} allocated in a cycle",
            p["name"]
        );
    }
    let ve = &process(up, "tandemd-ve")["summary"]["extra"];
    assert_eq!(ve["scheme"], "seed001");
    assert_eq!(ve["outputs"]["non_finite"], 0);
    for mode in [
        "midpoint_closest_resistive_mm",
        "midpoint_closest_assistive_mm",
    ] {
        let d: Vec<f64> = s[mode]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(d.len(), 3, "{s:#}");
        assert!(
            d.iter().all(|x| *x <= 5.0),
            "{mode}: every mid-point within 5 mm: {d:?}"
        );
    }
    let ops = s["operators"].as_array().unwrap();
    assert_eq!(ops.len(), 3);
    for o in ops {
        let r = o["ratio"].as_f64().unwrap();
        assert!(o["mean_force_resistive_n"].as_f64().unwrap() > 0.05, "{o}");
        assert!(r <= 0.6, "Fig. 5 effect: assistive ≤ 0.6 × resistive: {o}");
    }
    let rms = s["internal_force_error_rms_n"].as_f64().unwrap();
    assert!(rms <= 1.0, "internal-force error RMS {rms} N");
    let bound = s["torque_step_bound_ratio"].as_f64().unwrap();
    for (k, v) in s["torque_step_max_ratio"].as_object().unwrap() {
        assert!(
            v.as_f64().unwrap() <= bound,
            "{k}: torque step {v} of its limit > {bound}"
        );
    }
    assert_eq!(s["links"].as_array().unwrap().len(), 6, "{s:#}");
}

#[test]
fn telerehab_meets_its_acceptance_bounds() {
    let _busy = crate::busy();
    let dir = std::env::temp_dir().join(unique_name("s1-accept"));
    let cfg = variant("telerehab.toml", &dir, 0.5, |_| {});
    let (up, s) = run_and_report(&cfg, "s1a");
    check_acceptance(&up, &s);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn telerehab_with_delays_is_stable_and_reaches_every_midpoint() {
    let _busy = crate::busy();
    let dir = std::env::temp_dir().join(unique_name("s1-delay"));
    let cfg = variant("telerehab-delay.toml", &dir, 0.5, |_| {});
    let (up, s) = run_and_report(&cfg, "s1d");
    check_acceptance(&up, &s);
    for l in s["links"].as_array().unwrap() {
        let (c, m) = (
            l["configured_ms"].as_f64().unwrap(),
            l["measured_p50_ms"].as_f64().unwrap(),
        );
        assert!(
            (m - c).abs() <= 1.0,
            "link {}: measured {m} ms, configured {c} ms",
            l["link"]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_fails(cfg: &Path, field: &str) {
    let out = tandem(&["check", cfg.to_str().unwrap()]);
    let err =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "check accepted a bad file ({field})");
    assert!(err.contains(field), "the error names {field}: {err}");
    let out = tandem(&[
        "up",
        cfg.to_str().unwrap(),
        "--clock",
        "stepped",
        "--duration",
        "1",
        "--json",
        "--name",
        &unique_name("s1bad"),
    ]);
    assert!(!out.status.success(), "up started a bad file ({field})");
}

#[test]
fn bad_telerehab_files_fail_naming_the_field() {
    let _busy = crate::busy();
    let dir = std::env::temp_dir().join(unique_name("s1-bad"));
    // a negative ζ (the scenario's [telerehab.zeta]: edited in the scenario copy)
    let cfg = variant("telerehab.toml", &dir, 1.0, |_| {});
    let sc = dir.join("scenarios/telerehab.toml");
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("patient = 0.2", "patient = -0.2");
    std::fs::write(&sc, text).unwrap();
    check_fails(&cfg, "scenario.telerehab.zeta.patient");
    // a mid-point outside the workspace
    let cfg = variant("telerehab.toml", &dir, 1.0, |d| {
        let p = d["plant"].as_array_mut().unwrap()[0]
            .as_table_mut()
            .unwrap();
        p["midpoints"].as_array_mut().unwrap()[1] = toml::Value::try_from([0.3, 0.0, 0.0]).unwrap();
    });
    check_fails(&cfg, "midpoints[1]");
    // three operators in the plant, two operator sites in the file (a third never configured)
    let cfg = variant("telerehab.toml", &dir, 1.0, |d| {
        d["site"]
            .as_array_mut()
            .unwrap()
            .retain(|s| s["name"].as_str() != Some("trainee"));
        d["device"]
            .as_array_mut()
            .unwrap()
            .retain(|s| s["site"].as_str() != Some("trainee"));
        d["link"]
            .as_array_mut()
            .unwrap()
            .retain(|l| !l["name"].as_str().unwrap().starts_with("trainee"));
    });
    check_fails(&cfg, "operator sites");
    // three operator sites, but only two shims (the trainee's [[device]] missing): the static
    // form of "only two shims running" (the running form: seed001_faults.rs)
    let cfg = variant("telerehab.toml", &dir, 1.0, |d| {
        d["device"]
            .as_array_mut()
            .unwrap()
            .retain(|s| s["site"].as_str() != Some("trainee"));
    });
    check_fails(
        &cfg,
        "device = no device with site = \"trainee\", task = \"primary\"",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
