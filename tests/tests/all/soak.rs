//! A 60 s soak of the default deployment with delay + jitter + loss, operator scripts looping,
//! every channel recorded (`tandem soak`): fails on a crash, on RSS growth beyond the documented
//! bound (cli/src/soak.rs: 8 MiB + 10 % per process), or on lost records.

use tandem_tests::{json, tandem, unique_name};

#[test]
fn sixty_second_soak_with_delay_jitter_loss() {
    let _wall = crate::wall();
    let dir = std::env::temp_dir().join(format!("tandem-soak-it-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let name = unique_name("soak");
    let d = dir.display().to_string();
    let out = tandem(&[
        "soak",
        "--duration",
        "60",
        "--delay-profile",
        "jitter-loss",
        "--name",
        &name,
        "--out",
        &d,
        "--checkpoint",
        "10",
        "--split",
        "25",
        "--quiet",
        "--json",
    ]);
    let r = json(&out);
    assert!(
        out.status.success(),
        "soak failed: {:#}\n--- stderr (tail) ---\n{}\n--- report ---\n{r:#}",
        r["failures"],
        tail(&String::from_utf8_lossy(&out.stderr), 60)
    );
    assert_eq!(r["ok"], true, "{r:#}");
    assert_eq!(r["failures"].as_array().map(Vec::len), Some(0), "{r:#}");
    let procs = r["processes"].as_array().unwrap();
    assert_eq!(procs.len(), 7, "{r:#}");
    for p in procs {
        assert_eq!(p["exit_code"], 0, "{p}");
        // 60 s at 1 kHz: every process ran most of it
        assert!(p["cycles"].as_u64().unwrap() > 50_000, "{p}");
        let a = p["rss_start_kib"].as_u64().unwrap();
        let b = p["rss_end_kib"].as_u64().unwrap();
        let bound = p["rss_bound_kib"].as_u64().unwrap();
        assert!(b.saturating_sub(a) <= bound, "{p}");
        // every watchdog fault came back (start-up waits and requested safe states are counted
        // apart and are not faults: issue 20's "trips 3, recoveries 0" was those)
        assert_eq!(p["recoveries"], p["watchdog_trips"], "{p}");
    }
    assert_eq!(r["recoveries"], r["watchdog_trips"], "{r:#}");
    assert!(r["checkpoints"].as_array().unwrap().len() >= 4, "{r:#}");
    assert_eq!(r["queue_drops"], 0);
    assert!(r["min_recorded_ratio"].as_f64().unwrap() >= 0.99, "{r:#}");
    // the loss acted: the robot site got fewer T1 packets than the operator site sent
    let recorded = |tail: &str| {
        r["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"].as_str().unwrap().ends_with(tail))
            .unwrap()["recorded"]
            .as_f64()
            .unwrap()
    };
    let (tx, rx) = (recorded("teleop/t1/tx"), recorded("teleop/t1/rx"));
    assert!(rx < tx && rx > 0.95 * tx, "t1: {rx} of {tx}");
    // the relay keeps order, so ±5 ms jitter delays the median by up to about two spreads
    for a in r["relay"].as_array().unwrap() {
        let e = a["error_ms"].as_f64().unwrap();
        assert!((-1.0..=10.0).contains(&e), "{a}");
    }
    // the recording is split every 25 s: three complete files whose messages add up to what
    // the recorder counted
    let files: Vec<&str> = r["recording_files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 3, "{files:?}");
    let mut state_messages = 0;
    for f in &files {
        let out = tandem(&["export", f, "--list", "--json"]);
        assert!(
            out.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let list = json(&out);
        state_messages += list
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"].as_str().unwrap().ends_with("plant/wmm/state"))
            .unwrap()["messages"]
            .as_u64()
            .unwrap();
    }
    assert_eq!(
        state_messages as f64,
        recorded("plant/wmm/state"),
        "{files:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The last `n` lines of `s`.
fn tail(s: &str, n: usize) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}
