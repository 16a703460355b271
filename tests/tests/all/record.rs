//! Recording a run of the default deployment (`tandem up --record`), then `tandem report` and
//! `tandem export` on the file: real processes over real iceoryx2 shared memory. Asserts counts
//! and ratios only.

use std::path::PathBuf;
use tandem_tests::{json, summary, tandem, unique_name};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tandem-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Channels published every cycle by one publisher whose every sample the recorder must have
/// (the relay's rx ends lose on purpose when loss is configured: not here, but judged apart).
fn cycle_channel(topic: &str) -> bool {
    ["/state", "/command", "/truth", "/tx", "/rx"]
        .iter()
        .any(|t| topic.ends_with(t))
}

#[test]
fn recorded_run_reports_and_exports_every_cycle() {
    let _wall = crate::wall();
    let dir = temp_dir("record");
    let file = dir.join("run.mcap");
    let name = unique_name("record");
    let f = file.display().to_string();
    let out = tandem(&[
        "up",
        "--duration",
        "8",
        "--json",
        "--name",
        &name,
        "--record",
        &f,
    ]);
    let r = json(&out);
    assert!(out.status.success(), "tandem up --record failed: {r:#}");
    assert_eq!(r["recording"], f.as_str());
    assert!(file.exists());

    // the recorder's own counts: every cycle channel ≥ 99 % of what its publisher sent, drops 0
    let rec = summary::<tandem_recorder::summary::Summary>(&r, "tandem-record")
        .extra
        .kind;
    assert_eq!(rec.queue_drops, 0, "{rec:#?}");
    assert_eq!(rec.channels.len(), 16, "{rec:#?}"); // 2 devices × 3, plant 4, teleop 4, status, control
    let mut cycle_channels = 0;
    for c in &rec.channels {
        assert_eq!(c.queue_drops, 0, "{c:?}");
        assert_eq!(c.write_errors, 0, "{c:?}");
        if cycle_channel(&c.topic) {
            cycle_channels += 1;
            let (recorded, expected) = (c.recorded as f64, c.expected as f64);
            // 8 s at 1 kHz, less the start-up of the publisher
            assert!(recorded > 4000.0, "{c:?}");
            assert!(
                recorded / expected >= 0.99,
                "{}: {recorded} of {expected}",
                c.topic
            );
        }
    }
    assert_eq!(cycle_channels, 11);

    // report: PNGs and the table
    let report_dir = dir.join("report");
    let rd = report_dir.display().to_string();
    let out = tandem(&["report", &f, "--out", &rd, "--json"]);
    let rep = json(&out);
    assert!(out.status.success(), "tandem report failed: {rep:#}");
    let plots = rep["plots"].as_array().unwrap();
    for fig in [
        "fig8_primary_tracking.png",
        "fig9_secondary_tracking.png",
        "fig10_forces.png",
        "fig3_trajectories.png",
        "fig4_manipulability.png",
        "fig11_delay_tracking.png",
    ] {
        let p = report_dir.join(fig);
        assert!(
            plots
                .iter()
                .any(|x| x.as_str() == Some(p.to_str().unwrap())),
            "{fig} missing: {rep:#}"
        );
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{fig} is not a PNG");
        assert!(bytes.len() > 10_000, "{fig}: {} bytes", bytes.len());
    }
    // the seed-000 section, found through the recorded sites' scheme
    let t = &rep["sections"]["seed000"]["table"];
    for task in ["primary", "secondary"] {
        let row = &t[task];
        assert!(row["samples"].as_u64().unwrap() > 4000, "{task}: {row}");
        let (max, rms) = (
            row["position_error_max_mm"].as_f64().unwrap(),
            row["position_error_rms_mm"].as_f64().unwrap(),
        );
        assert!(max.is_finite() && rms >= 0.0 && rms <= max, "{task}: {row}");
    }
    assert!(t["primary"]["force_error_rms_n"].as_f64().is_some(), "{t}");
    // the outcome lines `tandem up` printed measured the same errors live, over iceoryx2, as
    // the report measures them from the recording (same pairing: the operator packet held)
    let live = &r["seed000_errors"];
    for (task, stat, col, scale) in [
        ("primary", "primary", "position_error", 1e3),
        ("secondary", "secondary", "position_error", 1e3),
        ("primary", "force", "force_error", 1.0),
    ] {
        let unit = if scale == 1.0 { "n" } else { "mm" };
        for (fig, of) in [("max", "max"), ("rms", "rms")] {
            let report = t[task][format!("{col}_{fig}_{unit}")].as_f64().unwrap();
            let l = &live[stat];
            let observed = match of {
                "max" => l["max"].as_f64().unwrap(),
                _ => l["rms"].as_f64().unwrap(),
            } * scale;
            assert!(
                (observed - report).abs() <= 0.05 * report.abs() + 1e-3,
                "{stat} {fig}: live {observed} vs report {report}: {live:#}"
            );
        }
    }
    let outcome = r["outcome"].as_array().expect("outcome lines");
    let tasks: Vec<&str> = outcome.iter().filter_map(|l| l["task"].as_str()).collect();
    assert_eq!(
        tasks,
        ["door", "primary (EE)", "secondary (MP)"],
        "{outcome:#?}"
    );
    assert!(t["mean_h"].as_f64().unwrap() > 0.0, "{t}");
    assert_eq!(t["collisions"], 0, "{t}");
    assert!(t["door_angle_deg"].as_f64().is_some(), "{t}");
    // the same report as one self-contained HTML page: every figure inline, nothing external
    let out = tandem(&["report", &f, "--out", &rd, "--format", "html"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = std::fs::read_to_string(report_dir.join("report.html")).unwrap();
    assert_eq!(
        page.matches("src=\"data:image/png;base64,").count(),
        plots.len(),
        "every figure embedded"
    );
    assert!(!page.contains("http://") && !page.contains("https://") && !page.contains("<script"));
    // measured delays (recorder receive − sender stamp) within two cycles of the configured
    // 50 / 70 ms: the relay releases on a cycle, the recorder drains on one
    for d in rep["delays"].as_array().unwrap() {
        let (c, m) = (
            d["configured_ms"].as_f64().unwrap(),
            d["measured_p50_ms"].as_f64().unwrap(),
        );
        assert!((m - c).abs() <= 2.0, "{d}");
    }
    // recorded vs expected in the report agrees with the recorder
    for c in rep["channels"].as_array().unwrap() {
        if cycle_channel(c["topic"].as_str().unwrap()) {
            assert!(c["ratio"].as_f64().unwrap() >= 0.99, "{c}");
            assert_eq!(c["queue_drops"], 0, "{c}");
        }
    }

    // export: --list counts, and the CSV has one row per recorded message
    let out = tandem(&["export", &f, "--list", "--json"]);
    let list = json(&out);
    let state = list
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"].as_str().unwrap().ends_with("plant/wmm/state"))
        .unwrap();
    let n = state["messages"].as_u64().unwrap();
    let csv = dir.join("state.csv");
    let out = tandem(&[
        "export",
        &f,
        "--channel",
        "plant/wmm/state",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(
        header.contains(&"header.seq") && header.contains(&"q.10"),
        "{header:?}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, n);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    let recorded = rec
        .channels
        .iter()
        .find(|c| c.topic.ends_with("plant/wmm/state"))
        .unwrap()
        .recorded;
    assert_eq!(n, recorded);
    // an unknown channel names the allowed ones
    let out = tandem(&["export", &f, "--channel", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("plant/wmm/state"));
    let _ = std::fs::remove_dir_all(&dir);
}
