//! Every scenario of `config/` (seed 000, Sec. VI) run to completion on the stepped clock, its
//! processes hosted in one (`tandem up --single-process`, over real iceoryx2 shared memory;
//! `stepped.rs` holds it to the multi-process run digest by digest), recorded (`--record`, the
//! recorder runs last in each tick, so nothing is lost), and reported (`tandem report --json`). Asserts
//! what each experiment must show: the Sec. VI-B tracking errors against the desired
//! trajectories, the door opened without collision in Sec. VI-C/D, every cycle recorded. Counts,
//! bounds and ratios only; the figures measured are printed for the notes.

use std::io::Write;
use std::path::PathBuf;
use tandem_tests::{json, summary, tandem, unique_name};

fn config(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}

/// Runs `name` for `secs` simulated seconds (stepped clock), recorded; returns the up summary
/// and the report (JSON).
fn run_and_report(name: &str, secs: u32) -> (serde_json::Value, serde_json::Value) {
    let dir = std::env::temp_dir().join(format!("tandem-scn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap").display().to_string();
    let dep = unique_name(&format!("scn-{name}"));
    let d = secs.to_string();
    let cfg = config(name);
    let out = tandem(&[
        "up",
        &cfg,
        "--single-process",
        "--duration",
        &d,
        "--name",
        &dep,
        "--record",
        &file,
        "--json",
    ]);
    let up = json(&out);
    assert!(out.status.success(), "{name}: tandem up failed: {up:#}");
    assert_eq!(up["lockstep"]["ticks"], u64::from(secs) * 1000, "{name}");
    let rd = dir.join("report").display().to_string();
    let out = tandem(&["report", &file, "--out", &rd, "--json"]);
    let rep = json(&out);
    assert!(
        out.status.success(),
        "{name}: tandem report failed: {rep:#}"
    );
    // every cycle channel recorded in full: the stepped recorder loses nothing
    let rec = summary::<tandem_recorder::summary::Summary>(&up, "tandem-record")
        .extra
        .kind;
    assert_eq!(rec.queue_drops, 0, "{name}: {rec:#?}");
    for c in &rec.channels {
        assert_eq!(c.recorded, c.expected, "{name}: {c:?}");
    }
    let d = (rep["duration_s"].as_f64().unwrap() - f64::from(secs)).abs();
    assert!(d < 0.01, "{name}: report span {}", rep["duration_s"]);
    for p in rep["plots"].as_array().unwrap() {
        let bytes = std::fs::read(p.as_str().unwrap()).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{p}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    (up, rep)
}

fn note(line: String) {
    // libtest captures print!; the figures go to stderr so the CI log keeps them
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// Sec. VI-B, Scenarios 1–3 with and without the tertiary task (20 s, one trajectory period).
/// The MP is tracked in every scenario (S3 sacrifices it for the EE: it only stays bounded);
/// the EE error includes what Table I's gains leave of the plant's joint friction.
#[test]
fn redundancy_scenarios_track_and_report() {
    let _busy = crate::busy();
    let mut s1_paper_rms_mm = f64::NAN;
    for sc in 1..=3u8 {
        let mut mean_h = [0.0; 2];
        for (run, suffix) in ["", "-no-tertiary"].into_iter().enumerate() {
            let name = format!("redundancy-s{sc}{suffix}");
            let (_, rep) = run_and_report(&name, 20);
            let t = &rep["sections"]["seed000"]["table"];
            let tr = &t["tracking"];
            assert_eq!(tr["scenario"], sc, "{name}: {t:#}");
            assert_eq!(tr["samples"], 20_000, "{name}: {t:#}");
            let f = |k: &str| tr[k].as_f64().unwrap();
            for k in ["ee_error_max_mm", "mp_error_max_mm"] {
                assert!(f(k).is_finite() && f(k) > 0.0, "{name}: {k} {tr}");
            }
            // the EE stays near its trajectory in every scenario (R_ee = 0.2 m)
            assert!(f("ee_error_max_mm") < 150.0, "{name}: {tr}");
            if sc < 3 {
                // S1, S2: the MP trajectory is tracked once the transient is over
                assert!(f("mp_error_max_second_half_mm") < 5.0, "{name}: {tr}");
            }
            let h = t["mean_h"].as_f64().unwrap();
            assert!(h > 0.0, "{name}: {t:#}");
            mean_h[run] = h;
            if name == "redundancy-s1" {
                s1_paper_rms_mm = f("ee_error_rms_mm");
            }
            note(format!(
                "{name}: EE max {:.1} mm (2nd half {:.1}), RMS {:.1}; MP max {:.1} mm (2nd half {:.1}), RMS {:.1}; mean H {h:.4}",
                f("ee_error_max_mm"),
                f("ee_error_max_second_half_mm"),
                f("ee_error_rms_mm"),
                f("mp_error_max_mm"),
                f("mp_error_max_second_half_mm"),
                f("mp_error_rms_mm"),
            ));
        }
        // the tertiary task raises the mean manipulability by at least 1.3× (paper: 1.46×)
        assert!(
            mean_h[0] >= 1.3 * mean_h[1],
            "S{sc}: mean H {} with, {} without the tertiary task",
            mean_h[0],
            mean_h[1]
        );
    }
    // Scenario 1 with `[controller] friction = "adaptive"` (the extension: the arm joints'
    // friction columns of (16) adapt from 0) over two trajectory periods: once the estimates
    // have built up (the second period) the EE tracks within the paper's 6 mm, and its RMS error
    // over the whole run is below the paper law's on the same plant.
    let name = "redundancy-s1-adaptive-friction";
    let (_, rep) = run_and_report(name, 40);
    let tr = &rep["sections"]["seed000"]["table"]["tracking"];
    let f = |k: &str| tr[k].as_f64().unwrap();
    assert!(f("ee_error_max_second_half_mm") < 6.0, "{name}: {tr}");
    assert!(f("mp_error_max_second_half_mm") < 5.0, "{name}: {tr}");
    assert!(f("ee_error_rms_mm") < s1_paper_rms_mm, "{name}: {tr}");
    note(format!(
        "{name}: EE max {:.1} mm (2nd period {:.2}), RMS {:.1} (paper law {s1_paper_rms_mm:.1})",
        f("ee_error_max_mm"),
        f("ee_error_max_second_half_mm"),
        f("ee_error_rms_mm"),
    ));
}

/// Scenario 1 on a frictionless arm (`config/redundancy-s1-frictionless.toml`): the laws track
/// the desired trajectories to a fraction of a millimetre once the start transient is over, so
/// the centimetres of `redundancy-s1` are the plant's joint friction, which Table I's gains and
/// the law (no friction term) leave uncompensated.
#[test]
fn frictionless_scenario_1_tracks_to_a_fraction_of_a_millimetre() {
    let _busy = crate::busy();
    let (_, rep) = run_and_report("redundancy-s1-frictionless", 20);
    let tr = &rep["sections"]["seed000"]["table"]["tracking"];
    let f = |k: &str| tr[k].as_f64().unwrap();
    assert!(f("ee_error_max_second_half_mm") < 1.0, "{tr}");
    assert!(f("mp_error_max_second_half_mm") < 1.0, "{tr}");
    assert!(f("ee_error_max_mm") < 20.0, "{tr}");
    note(format!(
        "redundancy-s1-frictionless: EE max {:.1} mm (2nd half {:.2}), MP max {:.1} mm (2nd half {:.2}); mean H {:.4}",
        f("ee_error_max_mm"),
        f("ee_error_max_second_half_mm"),
        f("mp_error_max_mm"),
        f("mp_error_max_second_half_mm"),
        rep["sections"]["seed000"]["table"]["mean_h"].as_f64().unwrap()
    ));
}

/// Sec. VI-C and VI-D: the door-opening teleoperation without and with delay, the whole 120 s of
/// the deployment, reported as Table III. The operators yield to the door's resistance
/// (`device-shims/src/sim/operator.rs`); the bounds are the measured figures (release build,
/// no delay / 50–70 ms: execution 63.0 / 63.2 s, EE max 31.6 / 31.8 mm, force RMS 3.00 /
/// 3.05 N) with a margin: execution ±10 %, EE max and force RMS +25 %.
#[test]
fn door_scenarios_open_the_door_and_report_table_iii() {
    let _busy = crate::busy();
    for name in ["door-opening", "door-opening-delay"] {
        let (up, rep) = run_and_report(name, 120);
        let t = &rep["sections"]["seed000"]["table"];
        let door = t["door_angle_deg"].as_f64().unwrap();
        assert!(door > 30.0, "{name}: door {door}° ({t:#})");
        assert_eq!(t["collisions"], 0, "{name}: {t:#}");
        let plant = summary::<tandem_plant::summary::Summary>(&up, "tandem-plant")
            .extra
            .kind
            .plant;
        assert!(plant.grasps >= 1, "{name}: {plant:?}");
        for task in ["primary", "secondary"] {
            let row = &t[task];
            let (max, rms) = (
                row["position_error_max_mm"].as_f64().unwrap(),
                row["position_error_rms_mm"].as_f64().unwrap(),
            );
            assert!(rms > 0.0 && rms <= max, "{name} {task}: {row}");
        }
        // with delay the relay holds T1 / T2 within a cycle of the configured values
        for d in rep["delays"].as_array().unwrap() {
            if let Some(c) = d["configured_ms"].as_f64() {
                let m = d["measured_p50_ms"].as_f64().unwrap();
                assert!((m - c).abs() <= 1.5, "{name}: {d}");
            }
        }
        let p = &t["primary"];
        let s = &t["secondary"];
        let exec = t["execution_time_s"].as_f64().unwrap_or(f64::NAN);
        // from the first operator's first move (operator 2's sidestep, 11.7 s) to 95 % of the
        // door's angle: measured 63.4 s (63.6 with delay), ±10 %. The paper's three runs took
        // 74.4–83.7 s (mean 78.7); the operators' timeline follows its Figs. 8–10, which open the
        // door sooner than that mean: 20 % faster, in the note
        assert!(
            (57.0..=70.0).contains(&exec),
            "{name}: execution {exec} s: {t:#}"
        );
        let ee_max = p["position_error_max_mm"].as_f64().unwrap();
        assert!(ee_max < 40.0, "{name}: EE max {ee_max} mm: {t:#}");
        let f_rms = p["force_error_rms_n"].as_f64().unwrap_or(f64::NAN);
        assert!(f_rms < 3.8, "{name}: force RMS {f_rms} N: {t:#}");
        note(format!(
            "{name}: primary pos max {:.1} / RMS {:.1} mm, force max {:.1} / RMS {:.1} N, χ_p {:.3} s, χ_f {:.2}; secondary pos max {:.1} / RMS {:.1} mm; execution {} s; mean H {:.4}; collisions {}; door {door:.1}°",
            p["position_error_max_mm"].as_f64().unwrap(),
            p["position_error_rms_mm"].as_f64().unwrap(),
            p["force_error_max_n"].as_f64().unwrap_or(f64::NAN),
            p["force_error_rms_n"].as_f64().unwrap_or(f64::NAN),
            p["chi_p_s"].as_f64().unwrap_or(f64::NAN),
            p["chi_f_ns_per_m"].as_f64().unwrap_or(f64::NAN),
            s["position_error_max_mm"].as_f64().unwrap(),
            s["position_error_rms_mm"].as_f64().unwrap(),
            t["execution_time_s"],
            t["mean_h"].as_f64().unwrap(),
            t["collisions"],
        ));
    }
}
