//! Seed 003 through the whole system: `config/dual-arm-*.toml` (one robot site, one `dual-arm`
//! plant, no device, no link) run by `tandem up` on the stepped clock, hosted in one process
//! (`--single-process`, over real iceoryx2; `stepped.rs` holds it to the multi-process run
//! digest by digest), recorded, and measured by `tandem report --json`; `tandem check` refuses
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

/// Runs `file` for `secs` on the stepped clock with a recording; returns the `up` summary and
/// the recording's path.
fn record(file: &str, secs: &str, tag: &str) -> (serde_json::Value, String) {
    let dir = temp_dir(tag);
    let rec = dir.join("run.mcap").display().to_string();
    let name = unique_name(tag);
    let out = tandem(&[
        "up",
        file,
        "--single-process",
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
    (r, rec)
}

/// `tandem report REC [--compare C]… --json`'s `seed003` table.
fn report(rec: &str, compare: &[&str]) -> serde_json::Value {
    let rd = format!("{rec}-report");
    let mut args = vec!["report", rec, "--out", &rd, "--json"];
    for c in compare {
        args.extend(["--compare", c]);
    }
    let out = tandem(&args);
    let rep = json(&out);
    assert!(out.status.success(), "tandem report failed: {rep:#}");
    rep["sections"]["seed003"]["table"].clone()
}

/// Runs `file` for `secs` on the stepped clock with a recording, then reports it; returns the
/// `up` summary and the report's `seed003` table.
fn run(file: &str, secs: &str, tag: &str) -> (serde_json::Value, serde_json::Value) {
    let (r, rec) = record(file, secs, tag);
    (r, report(&rec, &[]))
}

fn f(v: &serde_json::Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing: {v:#}"))
}

#[test]
fn ahpf_curved_meets_the_acceptance_bounds_through_the_system() {
    let _busy = crate::busy();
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

/// Free space, AHPF against CHPF through the whole system: AHPF's tip error ≤ 1 mm and its COM
/// estimate within 1 %, and the comparison table of `tandem report --compare` with CHPF's
/// internal-force error at least 5× AHPF's (the configs' CHPF; why: `scheme::seed003`).
#[test]
fn free_space_ahpf_against_chpf_through_the_system() {
    let _busy = crate::busy();
    let (ra, a) = record(
        config("dual-arm-free-ahpf").to_str().unwrap(),
        "20",
        "s3-free-a",
    );
    let (_, c) = record(
        config("dual-arm-free-chpf").to_str().unwrap(),
        "20",
        "s3-free-c",
    );
    let s = report(&a, &[&c]);
    eprintln!("{s:#}");
    for p in ra["processes"].as_array().unwrap() {
        assert_eq!(p["summary"]["cycle_allocations"], 0, "{}", p["name"]);
    }
    assert!(f(&s, "tip_rms_mm") <= 1.0, "{s:#}");
    assert!(f(&s, "internal_force_rms_n") <= 1.0, "{s:#}");
    assert!(f(&s, "com_error_end_rel") <= 0.01, "{s:#}");
    let rows = s["comparison"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{s:#}");
    let row = &rows[0];
    assert_eq!(row["scenario"], "free");
    assert!(f(&row["ahpf"], "tip_rms_mm") <= 1.0, "{row:#}");
    assert!(row["chpf"]["tip_rms_mm"].as_f64().is_some(), "{row:#}");
    assert!(f(row, "internal_force_ratio") >= 5.0, "{row:#}");
}

/// A wall-clock run of the curved scenario next to the seed-000 default deployment, at the
/// same time on the same machine: no allocation in any seed-003 cycle, and the seed-003
/// site's wake-up jitter (p99 of the period error) within 3× the worst of the seed-000
/// processes' (a ratio: this machine is noisy, an absolute bound would not mean anything).
#[test]
fn curved_wall_clock_allocates_nothing_and_wakes_up_like_seed000() {
    let _wall = crate::wall();
    let a = unique_name("s3-wall");
    let b = unique_name("s0-wall");
    let file = config("dual-arm-curved-ahpf").display().to_string();
    let ta = std::thread::spawn(move || {
        tandem(&["up", &file, "--duration", "8", "--json", "--name", &a])
    });
    let tb = std::thread::spawn(move || tandem(&["up", "--duration", "8", "--json", "--name", &b]));
    let (oa, ob) = (ta.join().unwrap(), tb.join().unwrap());
    let (ra, rb) = (json(&oa), json(&ob));
    assert!(oa.status.success(), "{ra:#}");
    assert!(ob.status.success(), "{rb:#}");
    let p99 = |p: &serde_json::Value| f(&p["summary"]["period_error_ns"], "p99_ns");
    for p in ra["processes"].as_array().unwrap() {
        assert_eq!(
            p["summary"]["cycle_allocations"], 0,
            "{} allocated in a cycle",
            p["name"]
        );
    }
    let s3 = p99(process(&ra, "tandemd-cell"));
    let s0 = rb["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(p99)
        .fold(0.0f64, f64::max);
    eprintln!("period error p99: seed 003 site {s3:.0} ns, seed 000 worst {s0:.0} ns");
    assert!(s3 <= 3.0 * s0.max(1.0), "{s3} ns against {s0} ns");
}

#[test]
fn torn_grasp_and_stale_sensor_put_the_arms_in_their_safe_state() {
    let _busy = crate::busy();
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
        assert!(f(&s, "tau_max_nm").is_finite(), "{s:#}");
        let site = &process(&r, "tandemd-cell")["summary"]["extra"];
        assert_eq!(site["outputs"]["non_finite"], 0, "{site:#}");
    }
}

#[test]
fn check_refuses_bad_stiffness_unreachable_trajectory_and_singular_start() {
    let _busy = crate::busy();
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
        // `up` refuses it before it starts anything
        let name = unique_name("s3-bad");
        let out = tandem(&["up", &file, "--clock", "stepped", "--name", &name]);
        let err = String::from_utf8_lossy(&out.stderr).to_string()
            + &String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{field}: up accepted {file}");
        assert!(err.contains(field), "{field} not named by up: {err}");
        assert!(
            !err.contains("TANDEM_SUMMARY"),
            "{field}: a process ran: {err}"
        );
    }
    // the paper's monotone θ_td over 60 s takes arm 2 to its elbow singularity: refused,
    // naming duration_s; the 60-s file (θ_td reflected every 20 s) is accepted
    let file = edited(&dir, "dual-arm-curved-ahpf", |t| {
        t.replace("duration_s = 20.0", "duration_s = 60.0")
    });
    let out = tandem(&["check", &file]);
    let err =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success() && err.contains("duration_s"), "{err}");
    let out = tandem(&[
        "check",
        config("dual-arm-curved-ahpf-60s").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
