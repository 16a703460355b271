//! The literal Table II gains (`profile = "table2"`) on the delayed door task, hosted in one
//! process on the stepped clock. `tandem check` calls them unstable (negative common-mode
//! damping, (76) fails) and the run diverges within two simulated seconds: the EE leaves the
//! operator's command by most of a metre and both sites drive their actuators into the limits.
//! What must hold is the safety layer's part: the run ends normally, no non-finite value is sent,
//! every command is clamped to the actuator's limits at the site, and so nothing outside the
//! limits reaches a shim or the plant. docs/analyzer-vs-simulation.md has the 90-s figures.

use std::path::PathBuf;
use tandem_tests::{json, process, summary, tandem, unique_name};

/// Simulated seconds: the divergence is in full swing after 2 s.
const SIM_S: u64 = 3;

/// `config/door-opening-delay.toml` with `profile = "table2"`, written to a temporary directory.
fn table2_deployment(dir: &std::path::Path) -> String {
    let config = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config");
    let text = std::fs::read_to_string(config.join("door-opening-delay.toml")).unwrap();
    let mut dep: toml::Table = toml::from_str(&text).unwrap();
    let scenario = dep["scenario"]["file"].as_str().unwrap();
    let scenario = config.join(scenario).display().to_string();
    dep["scenario"]["file"] = toml::Value::String(scenario);
    dep["controller"]["profile"] = toml::Value::String("table2".into());
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("door-table2.toml");
    std::fs::write(&path, toml::to_string(&dep).unwrap()).unwrap();
    path.display().to_string()
}

#[test]
fn literal_table2_diverges_and_every_output_stays_finite_and_limited() {
    let _busy = crate::busy();
    let dir = std::env::temp_dir().join(unique_name("table2"));
    let cfg = table2_deployment(&dir);

    // the analyzer's verdict on the same file
    let out = tandem(&["check", &cfg, "--json"]);
    let chk = json(&out);
    assert!(out.status.success(), "{chk:#}");
    let st = &chk["stability"];
    assert_eq!(st["profile"], "table2", "{st:#}");
    assert_eq!(st["ok"], false, "{st:#}");
    for s in st["subsystems"].as_array().unwrap() {
        for a in s["axes"].as_array().unwrap() {
            let d = a["common_mode"]["damping_n_s_m"].as_f64().unwrap();
            assert!(d < 0.0, "{}: common-mode damping {d}", s["name"]);
        }
    }

    let name = unique_name("table2");
    let d = SIM_S.to_string();
    let out = tandem(&[
        "up",
        &cfg,
        "--single-process",
        "--duration",
        &d,
        "--json",
        "--name",
        &name,
    ]);
    let r = json(&out);
    assert!(out.status.success() && r["ok"] == true, "{r:#}");
    assert_eq!(r["lockstep"]["ticks"], SIM_S * 1000, "{r:#}");
    assert_eq!(r["lockstep"]["error"], serde_json::Value::Null, "{r:#}");

    // it diverged: the EE far from k_p1 x_1lo (the stable profile stays within 40 mm over the
    // whole 120-s task)
    let e = &r["seed000_errors"];
    let ee = e["primary"]["max"].as_f64().unwrap();
    let mp = e["secondary"]["max"].as_f64().unwrap();
    assert!(ee > 0.3, "EE error max {ee} m: {e:#}");

    // each site: nothing non-finite sent, and a large share of its values clamped to the limits
    for (site, values, share_min) in [("tandemd-local", 5, 0.2), ("tandemd-remote", 11, 0.1)] {
        let s: tandem_daemon::summary::Summary = summary(&r, site);
        let o = s.extra.kind.outputs;
        let share = o.clamped as f64 / (s.cycles * values) as f64;
        eprintln!("{site}: {o:?}, {:.1} % of values clamped", share * 100.0);
        assert_eq!(o.non_finite, 0, "{site}: {o:?}");
        assert_eq!(o.packets_refused, 0, "{site}: {o:?}");
        assert!(share > share_min, "{site}: {share} clamped: {o:?}");
        assert_eq!(s.cycles, SIM_S * 1000, "{site}");
    }

    // so every command that reached an actuator was valid and inside its limits
    for dev in ["phantom", "quanser"] {
        let n = format!("tandem-shim-{dev}");
        let s: tandem_shim::summary::Summary = summary(&r, &n);
        let c = s.extra.kind.shim.counters;
        eprintln!("{n}: {c:?}");
        assert_eq!(c.commands_rejected, 0, "{n}: {c:?}");
        assert_eq!(c.torques_clamped, 0, "{n}: {c:?}");
        assert!(c.commands_applied > (SIM_S - 1) * 1000, "{n}: {c:?}");
    }
    let plant = summary::<tandem_plant::summary::Summary>(&r, "tandem-plant")
        .extra
        .kind
        .plant;
    eprintln!(
        "plant: {} applied, {} rejected, {} clamped, {} safe entries, {} arm limit stops, {} \
         collisions; EE error max {:.0} mm, MP {:.0} mm",
        plant.commands_applied,
        plant.commands_rejected,
        plant.commands_clamped,
        plant.safe_entries,
        plant.limit_hits,
        plant.collisions,
        ee * 1e3,
        mp * 1e3
    );
    assert_eq!(plant.commands_rejected, 0, "{plant:#?}");
    assert_eq!(plant.commands_clamped, 0, "{plant:#?}");
    assert_eq!(plant.model_errors, 0, "{plant:#?}");
    for p in r["processes"].as_array().unwrap() {
        let n = p["name"].as_str().unwrap();
        assert_eq!(process(&r, n)["exit_code"], 0, "{n}: {p:#}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
