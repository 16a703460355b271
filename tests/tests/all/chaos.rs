//! `tandem soak --chaos` for 60 s with a fixed seed: processes killed and restarted, stalled and
//! continued, relay profiles switched, while the deployment runs with delay, jitter and loss and
//! the recorder on. Every fault must be detected by the processes that should notice it, reach
//! the safe state and recover; no non-finite output, no recorder drop, RSS within its bound per
//! process incarnation. Counts, bounds and ratios only: the fault table's times are printed.

use std::io::Write;
use tandem_tests::{tandem, unique_name};

/// A seed whose first three faults are one kill, one stall and one relay switch (every seed's
/// are: kinds come in shuffled rounds of three).
const SEED: &str = "20";

#[test]
fn sixty_second_chaos_soak_detects_and_recovers_every_fault() {
    let _wall = crate::wall();
    let dir = std::env::temp_dir().join(format!("tandem-chaos-it-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let name = unique_name("chaos");
    let d = dir.display().to_string();
    let out = tandem(&[
        "soak",
        "--chaos",
        "--seed",
        SEED,
        "--chaos-interval",
        "4",
        "--duration",
        "60",
        "--name",
        &name,
        "--out",
        &d,
        "--checkpoint",
        "10",
        "--quiet",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "soak printed no report ({e}), exit {:?}\n--- stdout ---\n{text}\n--- stderr (tail) ---\n{}",
            out.status.code(),
            tail(&stderr, 80)
        )
    });
    // on any failure: the whole report, and the last stderr lines of every process it names
    let context = || {
        let mut names: Vec<String> = r["processes"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|p| p["name"].as_str().map(str::to_owned))
            .filter(|n| r["failures"].to_string().contains(n.as_str()))
            .collect();
        for f in r["chaos"]["faults"].as_array().into_iter().flatten() {
            if !f["failure"].is_null() {
                if let Some(t) = f["target"].as_str() {
                    names.push(t.to_owned());
                }
            }
        }
        names.dedup();
        let mut s = format!("--- report ---\n{r:#}\n");
        for n in &names {
            let lines: Vec<&str> = stderr.lines().filter(|l| l.contains(n.as_str())).collect();
            s.push_str(&format!(
                "--- stderr of {n} (last 20 lines naming it) ---\n{}\n",
                lines[lines.len().saturating_sub(20)..].join("\n")
            ));
        }
        s.push_str(&format!("--- stderr (tail) ---\n{}\n", tail(&stderr, 60)));
        s
    };
    assert!(
        out.status.success() && r["ok"] == true,
        "chaos soak failed: {:#}\n{}",
        r["failures"],
        context()
    );
    assert_eq!(
        r["failures"].as_array().map(Vec::len),
        Some(0),
        "{}",
        context()
    );
    let c = &r["chaos"];
    let n = |k: &str| c[k].as_u64().unwrap_or(0);
    // every kind at least once
    assert!(n("kills") >= 1, "no kill: {}", context());
    assert!(n("stalls") >= 1, "no stall: {}", context());
    assert!(n("relay_switches") >= 1, "no relay switch: {}", context());
    // every fault detected by every process that should notice it, safe, recovered
    assert_eq!(n("detected"), n("injected"), "{}", context());
    assert_eq!(n("recovered"), n("injected"), "{}", context());
    for f in c["faults"].as_array().unwrap() {
        assert_eq!(f["detected"], true, "{f:#}\n{}", context());
        assert_eq!(f["recovered"], true, "{f:#}\n{}", context());
        if f["safe_expected"] == true {
            assert!(f["safe_ms"].is_number(), "{f:#}\n{}", context());
        }
        // the plant resumes after its own fault and after its site's: its status says how
        if ["tandem-plant", "tandemd-remote"].contains(&f["target"].as_str().unwrap_or("")) {
            assert!(f["resume_torque_ratio"].is_number(), "{f:#}\n{}", context());
        }
    }
    assert_eq!(r["non_finite_outputs"], 0, "{}", context());
    assert_eq!(r["queue_drops"], 0, "{}", context());
    // every kill restarted its process once; RSS within its bound in every incarnation
    let procs = r["processes"].as_array().unwrap();
    let restarts: u64 = procs.iter().map(|p| p["restarts"].as_u64().unwrap()).sum();
    assert_eq!(restarts, n("kills"), "{}", context());
    for p in procs {
        assert_eq!(p["exit_code"], 0, "{p}\n{}", context());
        for i in p["incarnations"].as_array().unwrap() {
            if let Some(a) = i["rss_start_kib"].as_u64() {
                let b = i["rss_end_kib"].as_u64().unwrap();
                assert!(
                    b.saturating_sub(a) <= 8 * 1024 + a / 10,
                    "{}: {i}",
                    p["name"]
                );
            }
        }
    }
    let plot = r["rss_plot"].as_str().expect("an RSS plot");
    assert!(std::path::Path::new(plot).exists(), "{plot}");
    // the fault table, for the CI log (libtest captures print!)
    let mut table = String::from("\n== chaos soak: fault table ==\n");
    for f in c["faults"].as_array().unwrap() {
        table.push_str(&format!(
            "{:>2} t {:>5.1} s {:<13} {:<20} detected {:>7.1} ms by {:<16} safe {:>7} ms recovered {:>7.1} ms τ ratio {}\n",
            f["index"],
            f["t_s"].as_f64().unwrap_or(f64::NAN),
            f["kind"].as_str().unwrap_or("?"),
            f["target"].as_str().unwrap_or("?"),
            f["detected_ms"].as_f64().unwrap_or(f64::NAN),
            f["detections"][0]["by"].as_str().unwrap_or("-"),
            f["safe_ms"].as_f64().map_or("n/a".into(), |v| format!("{v:.1}")),
            f["recovered_ms"].as_f64().unwrap_or(f64::NAN),
            f["resume_torque_ratio"].as_f64().map_or("-".into(), |v| format!("{v:.3}")),
        ));
    }
    let _ = std::io::stderr().write_all(table.as_bytes());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The last `n` lines of `s`.
fn tail(s: &str, n: usize) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}
