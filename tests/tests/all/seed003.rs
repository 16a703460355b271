//! Seed 003 through the whole system: `config/dual-arm-*.toml` (one robot site, one `dual-arm`
//! plant, no device, no link) started by `tandem up` on the stepped clock as real processes
//! over real iceoryx2, recorded, and measured by `tandem report --json`; `tandem check` refuses
//! a non-positive stiffness, an unreachable trajectory and a singular start naming the field;
//! a torn grasp and a stale F/T sensor put the arms in their safe state, counted, with no
//! non-finite torque.

use std::path::PathBuf;
use tandem_tests::{json, process, tandem, unique_name};

fn config(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../config/{name}.toml"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(unique_name(tag));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The file `name` with `edit` applied, written into `dir`.
fn edited(dir: &std::path::Path, name: &str, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(config(name)).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p.display().to_string()
}

/// Runs `file` for `secs` on the stepped clock with a recording, then reports it; returns the
/// `up` summary and the report's `seed003` section.
fn run(file: &str, secs: &str, tag: &str) -> (serde_json::Value, serde_json::Value) {
    let dir = temp_dir(tag);
    let rec = dir.join("run.mcap").display().to_string();
    let name = unique_name(tag);
    let out = tandem(&[
        "up",
        file,
        "--clock",
        "stepped",
        "--duration",
        secs,
        "--json",
        "--name",
        &name,
        "--record",
        &rec,
    ]);
    let r = json(&out);
    assert!(
        out.status.success(),
        "tandem up failed: {r:#}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rd = dir.join("report").display().to_string();
    let out = tandem(&["report", &rec, "--out", &rd, "--json"]);
    let rep = json(&out);
    assert!(out.status.success(), "tandem report failed: {rep:#}");
    (r, rep["sections"]["seed003"]["table"].clone())
}

fn f(v: &serde_json::Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing: {v:#}"))
}

#[test]
fn ahpf_curved_meets_the_acceptance_bounds_through_the_system() {
    let (r, s) = run(
        config("dual-arm-curved-ahpf").to_str().unwrap(),
        "20",
        "s3-curved",
    );
    eprintln!("{s:#}");
    // 0 allocations in cycles in every process, the controller's telemetry publisher included
    for p in r["processes"].as_array().unwrap() {
        assert_eq!(
            p["summary"]["cycle_allocations"], 0,
            "{} allocated in a cycle",
            p["name"]
        );
    }
    let site = &process(&r, "tandemd-cell")["summary"]["extra"];
    assert_eq!(site["outputs"]["non_finite"], 0, "{site:#}");
    assert!(f(&s, "tip_rms_mm") <= 1.0, "{s:#}");
    assert!(f(&s, "internal_force_rms_n") <= 1.0, "{s:#}");
    assert!(f(&s, "contact_force_rms_n") <= 1.0, "{s:#}");
    assert!(f(&s, "com_error_end_rel") <= 0.01, "{s:#}");
    assert_eq!(f(&s, "safe_cycles"), 0.0, "{s:#}");
    assert!(f(&s, "law_cycles") > 19_000.0, "{s:#}");
    for fig in [
        "seed003-tip.png",
        "seed003-forces.png",
        "seed003-com.png",
        "seed003-params.png",
        "seed003-top.png",
    ] {
        assert!(
            s["plots"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p.as_str().unwrap().ends_with(fig)),
            "{fig}"
        );
    }
}

#[test]
fn torn_grasp_and_stale_sensor_put_the_arms_in_their_safe_state() {
    let dir = temp_dir("s3-faults");
    for (key, counter) in [("tear_at_s", "grasp_torn"), ("ft_stale_at_s", "ft_stale")] {
        let file = edited(&dir, "dual-arm-flat-ahpf", |t| {
            t.replace(
                "stiffness_n_m = 30000.0",
                &format!("stiffness_n_m = 30000.0\n{key} = 2.0"),
            )
        });
        let (r, s) = run(&file, "4", &format!("s3-{counter}"));
        eprintln!("{counter}: {s:#}");
        assert_eq!(f(&s, counter), 1.0, "{s:#}");
        assert!(f(&s, "safe_cycles") > 1000.0, "{s:#}");
        assert_eq!(f(&s, "non_finite"), 0.0, "{s:#}");
        let site = &process(&r, "tandemd-cell")["summary"]["extra"];
        assert_eq!(site["outputs"]["non_finite"], 0, "{site:#}");
    }
}

#[test]
fn check_refuses_bad_stiffness_unreachable_trajectory_and_singular_start() {
    let dir = temp_dir("s3-check");
    let cases: [(&str, &str, &str); 3] = [
        (
            "stiffness_n_m = 30000.0",
            "stiffness_n_m = -1.0",
            "plant[0].stiffness_n_m",
        ),
        (
            "trajectory = \"flat\"",
            "trajectory = \"flat\"\noffset_m = [0.0, 0.6, 0.0]",
            "scenario.offset_m",
        ),
        (
            "stiffness_n_m = 30000.0",
            "stiffness_n_m = 30000.0\ninitial_q = [1.0, 0.0, 0.0, -1.0, -1.5, 0.0]",
            "plant[0].initial_q",
        ),
    ];
    for (from, to, field) in cases {
        let file = edited(&dir, "dual-arm-flat-ahpf", |t| t.replace(from, to));
        let out = tandem(&["check", &file]);
        let err = String::from_utf8_lossy(&out.stderr).to_string()
            + &String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{field}: check accepted {file}");
        assert!(err.contains(field), "{field} not named: {err}");
    }
    for name in ["free", "flat", "curved"] {
        for c in ["ahpf", "chpf"] {
            let out = tandem(&[
                "check",
                config(&format!("dual-arm-{name}-{c}")).to_str().unwrap(),
            ]);
            assert!(
                out.status.success(),
                "{name}-{c}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}
