//! The error budget of `tandem report` (`sections.seed000.budget`, `cli/src/report/budget.rs`)
//! on real recordings: a short stepped run of the door task with and without delay (hosted,
//! `--single-process`, over real iceoryx2 shared memory), recorded and reported. Asserts the
//! identities (the parts sum to Table III's error, the budget's total is Table III's) and
//! bounds (the operator part is there under delay and about nothing without); never times.

use std::io::Write;
use std::path::PathBuf;
use tandem_tests::{json, tandem, unique_name};

/// Simulated seconds per run: operator 2 sidesteps from 10.8 s, operator 1 reaches for the
/// handle from 26.5 s (`config/scenarios/door-opening.toml`); 34 s hold both motions.
const SECS: &str = "34";

/// Records `config/<name>.toml` for [`SECS`] on the stepped clock and reports it (JSON).
fn record_and_report(name: &str) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("tandem-budget-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap").display().to_string();
    let cfg = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(format!("{name}.toml"))
        .display()
        .to_string();
    let dep = unique_name(&format!("budget-{name}"));
    let out = tandem(&[
        "up",
        &cfg,
        "--clock",
        "stepped",
        "--single-process",
        "--duration",
        SECS,
        "--name",
        &dep,
        "--record",
        &file,
        "--json",
    ]);
    let up = json(&out);
    assert!(out.status.success(), "{name}: tandem up failed: {up:#}");
    let rd = dir.join("report").display().to_string();
    let out = tandem(&["report", &file, "--out", &rd, "--json"]);
    let rep = json(&out);
    assert!(
        out.status.success(),
        "{name}: tandem report failed: {rep:#}"
    );
    for fig in [
        "budget_primary.png",
        "budget_secondary.png",
        "budget_force.png",
    ] {
        let p = dir.join("report").join(fig);
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{name}: {}: {e}", p.display()));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}: {fig}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    rep
}

fn f(v: &serde_json::Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing or not a number: {v:#}"))
}

/// The identities every budget holds: its parts sum to the total at every sample (residual
/// below 1 µm, 1 µN), and its total is Table III's position and force error, sample for sample.
fn check_identities(name: &str, rep: &serde_json::Value) -> serde_json::Value {
    let sec = &rep["sections"]["seed000"];
    let (b, t) = (&sec["budget"], &sec["table"]);
    for task in ["primary", "secondary"] {
        let (p, row) = (&b[task], &t[task]);
        assert!(f(p, "residual_max_m") < 1e-6, "{name} {task}: {p:#}");
        assert_eq!(p["samples"], row["samples"], "{name} {task}: {p:#} {row:#}");
        for (ours, theirs) in [
            ("total_rms_mm", "position_error_rms_mm"),
            ("total_max_mm", "position_error_max_mm"),
        ] {
            let (a, c) = (f(p, ours), f(row, theirs));
            assert!(
                (a - c).abs() <= 1e-9 * c.max(1.0),
                "{name} {task}: {a} vs {c}"
            );
        }
        for part in ["operator", "law", "robot", "total"] {
            for stat in ["rms", "max"] {
                let v = f(p, &format!("{part}_{stat}_mm"));
                assert!(v.is_finite() && v >= 0.0, "{name} {task}: {p:#}");
            }
        }
        // the triangle inequality: the total's norm is at most the parts' norms summed
        let parts = f(p, "operator_max_mm") + f(p, "law_max_mm") + f(p, "robot_max_mm");
        assert!(f(p, "total_max_mm") <= parts + 1e-9, "{name} {task}: {p:#}");
    }
    let fb = &b["force"];
    assert!(f(fb, "residual_max_n") < 1e-6, "{name}: {fb:#}");
    let (a, c) = (f(fb, "total_rms_n"), f(&t["primary"], "force_error_rms_n"));
    assert!((a - c).abs() <= 1e-9 * c.max(1.0), "{name}: {a} vs {c}");
    b.clone()
}

fn note(name: &str, b: &serde_json::Value) {
    let row = |p: &serde_json::Value| {
        format!(
            "operator {:.2}/{:.2}, law {:.2}/{:.2}, robot {:.2}/{:.2}, total {:.2}/{:.2} mm (RMS/max)",
            f(p, "operator_rms_mm"),
            f(p, "operator_max_mm"),
            f(p, "law_rms_mm"),
            f(p, "law_max_mm"),
            f(p, "robot_rms_mm"),
            f(p, "robot_max_mm"),
            f(p, "total_rms_mm"),
            f(p, "total_max_mm")
        )
    };
    let fb = &b["force"];
    let _ = writeln!(
        std::io::stderr(),
        "{name} ({SECS} s): primary {}; secondary {}; force operator {:.2}, free motion {:.2}, contact {:.2}, total {:.2} N RMS",
        row(&b["primary"]),
        row(&b["secondary"]),
        f(fb, "operator_rms_n"),
        f(fb, "free_motion_rms_n"),
        f(fb, "contact_rms_n"),
        f(fb, "total_rms_n")
    );
}

/// With T1 = 50 ms the operator part is there (what the operator moved while the packet was in
/// flight); without delay it is the one-cycle transport only: under 5 % of the total.
#[test]
fn error_budget_sums_to_table_iii_and_sees_the_delay() {
    let _busy = crate::busy();
    let delayed = check_identities(
        "door-opening-delay",
        &record_and_report("door-opening-delay"),
    );
    note("door-opening-delay", &delayed);
    for task in ["primary", "secondary"] {
        let p = &delayed[task];
        assert!(f(p, "operator_rms_mm") > 0.1, "delay {task}: {p:#}");
    }
    assert!(f(&delayed["force"], "operator_rms_n") > 0.0, "{delayed:#}");

    let direct = check_identities("door-opening", &record_and_report("door-opening"));
    note("door-opening", &direct);
    let p = &direct["primary"];
    assert!(
        f(p, "operator_rms_mm") < 0.05 * f(p, "total_rms_mm"),
        "no delay: {p:#}"
    );
    // and well below the delayed run's
    assert!(
        f(p, "operator_rms_mm") < 0.2 * f(&delayed["primary"], "operator_rms_mm"),
        "{p:#} vs {delayed:#}"
    );
}
