//! The deployment's shape as data: `config/topologies/three-sites.toml` (three sites, four
//! devices, two plants, two links; seed 000 beside a joint-PD bench site) started by `tandem up`
//! as real processes over real iceoryx2 shared memory, on the stepped and on the wall clock; a
//! file whose scheme and device disagree on a dimension fails `tandem check` naming the field,
//! and `tandem up` starts nothing.

use std::path::PathBuf;
use tandem_tests::{json, process, summary, tandem, unique_name};

fn three_sites() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/topologies/three-sites.toml")
}

/// Every process the file names, as `up` labels them.
const PROCESSES: [&str; 10] = [
    "tandem-plant-wmm",
    "tandem-plant-bench-wmm",
    "tandem-shim-phantom",
    "tandem-shim-quanser",
    "tandem-shim-bench-phantom",
    "tandem-shim-bench-quanser",
    "tandem-relay",
    "tandemd-remote",
    "tandemd-bench",
    "tandemd-local",
];

fn up(clock: &str, seconds: &str, tag: &str) -> serde_json::Value {
    let name = unique_name(tag);
    let cfg = three_sites();
    let out = tandem(&[
        "up",
        cfg.to_str().unwrap(),
        "--clock",
        clock,
        "--duration",
        seconds,
        "--json",
        "--name",
        &name,
    ]);
    let r = json(&out);
    assert!(
        out.status.success(),
        "tandem up failed: {r:#}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    r
}

/// What both clocks must show: every process ran and exited cleanly with a summary, every site
/// ran its scheme's role and commanded its endpoints, nothing was left in shared memory.
fn check_run(r: &serde_json::Value) {
    assert_eq!(r["ok"], true, "{r:#}");
    assert_eq!(
        r["processes"].as_array().unwrap().len(),
        PROCESSES.len(),
        "{r:#}"
    );
    for p in PROCESSES {
        let s = &process(r, p)["summary"];
        assert!(s["cycles"].as_u64().unwrap() > 0, "{p}: {s:#}");
        assert_eq!(s["cycle_allocations"], 0, "{p} allocated in a cycle");
    }
    for (site, scheme, role) in [
        ("tandemd-local", "seed000", "operator"),
        ("tandemd-remote", "seed000", "robot"),
        ("tandemd-bench", "joint-pd", "direct"),
    ] {
        let e = summary::<tandem_daemon::summary::Summary>(r, site)
            .extra
            .kind;
        assert_eq!(e.scheme, scheme, "{site}");
        assert_eq!(e.role, role, "{site}");
        assert!(e.law_activations >= 1, "{site}: {e:#?}");
        let o = e.outputs;
        assert!(o.sent > o.sent_safe, "{site} never commanded: {o:#?}");
        assert_eq!(o.non_finite, 0, "{site}");
    }
    // the bench site has no link: its teleop component never came up; the seed-000 sites did
    let site = |name| {
        summary::<tandem_daemon::summary::Summary>(r, name)
            .extra
            .kind
    };
    assert_eq!(site("tandemd-bench").teleop_activations, 0);
    for name in ["tandemd-local", "tandemd-remote"] {
        assert!(site(name).teleop_activations >= 1, "{name}");
    }
    let links: Vec<_> = r["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(links, ["t1", "t2"]);
    assert!(r["leftover_resources"].as_array().unwrap().is_empty());
}

#[test]
fn three_sites_four_devices_two_plants_run_on_the_stepped_clock() {
    let r = up("stepped", "4", "topo-stepped");
    check_run(&r);
    // lockstep: every participant ran exactly duration × rate cycles
    for p in PROCESSES {
        assert_eq!(process(&r, p)["summary"]["cycles"], 4000, "{p}");
    }
    // both links measured their configured delay (stepped: exact to the cycle)
    let l = &r["links"][0]["delay"];
    assert_eq!(l["configured_ms"], 50.0);
    assert_eq!(l["measured_p50_ms"], 50.0, "{r:#}");
    assert_eq!(r["links"][1]["delay"]["measured_p50_ms"], 70.0, "{r:#}");
}

#[test]
fn three_sites_four_devices_two_plants_run_on_the_wall_clock() {
    let r = up("wall", "3", "topo-wall");
    check_run(&r);
}

fn write_variant(tag: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(three_sites()).unwrap();
    // next to the original, so the relative scenario path still resolves
    let p = three_sites().with_file_name(format!(".{tag}-{}.toml", std::process::id()));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

#[test]
fn a_dimension_mismatch_fails_check_naming_the_field_and_up_starts_nothing() {
    // the bench's secondary input takes a 2-DOF device: a Phantom (3 joints) does not fit
    let p = write_variant("dims", |t| {
        t.replace(
            "name = \"bench-quanser\"\nmodel = \"quanser\"",
            "name = \"bench-quanser\"\nmodel = \"phantom\"",
        )
    });
    let cfg = p.to_str().unwrap().to_owned();
    let out = tandem(&["check", &cfg]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "check accepted: {err}");
    assert!(err.contains("device[3].model"), "{err}");
    assert!(
        err.contains("3 joints") && err.contains("takes 2 joints"),
        "both sides named: {err}"
    );
    let name = unique_name("topo-dims");
    let out = tandem(&["up", &cfg, "--duration", "1", "--name", &name]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success());
    assert!(err.contains("device[3].model"), "{err}");
    assert!(
        !err.contains("tandemd") && !err.contains("running"),
        "nothing may start: {err}"
    );
    // link channel dimensions are part of the contract too: a role pairing that exchanges no
    // packets is refused naming the link
    let q = write_variant("link", |t| {
        t.replace(
            "name = \"t2\"\nfrom = \"remote\"\nto = \"local\"",
            "name = \"t2\"\nfrom = \"remote\"\nto = \"bench\"",
        )
    });
    let out = tandem(&["check", q.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success());
    assert!(err.contains("link[1]"), "{err}");
    // the earlier two-site layout inside a file with sites: a migration error naming the field
    let m = write_variant("migrate", |t| format!("{t}\n[relay.t1]\ndelay_ms = 10.0\n"));
    let out = tandem(&["check", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success());
    assert!(
        err.contains("relay.t1") && err.contains("[[link]]"),
        "{err}"
    );
    for f in [p, q, m] {
        let _ = std::fs::remove_file(f);
    }
}
