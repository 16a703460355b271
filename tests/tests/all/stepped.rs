//! The default deployment on the stepped clock, started by `tandem up --clock stepped` as real
//! processes over real iceoryx2 shared memory: every process advances in lockstep by simulated
//! time, and the run gives the same numbers as the same deployment hosted in one process
//! (`tandem up --single-process`): the digest of everything each process published, the
//! plant's final ground truth, every counter. So do the seed-001 and seed-003 deployments and a
//! recording. Asserts counts, equalities and one speed ratio, never wall-clock thresholds.

use std::process::{Command, Stdio};
use tandem_tests::{bin_dir, json, process, summary, tandem, typed, unique_name};

const PROCESSES: [&str; 6] = [
    "tandem-plant",
    "tandem-shim-phantom",
    "tandem-shim-quanser",
    "tandem-relay",
    "tandemd-remote",
    "tandemd-local",
];

/// Simulated seconds of each run: the default deployment's whole door task.
const SIM_S: u64 = 90;

/// `tandem up` of the default deployment for [`SIM_S`], stepped; `how` is `--clock stepped`
/// (the processes) or `--single-process` (one host process).
fn stepped_run(tag: &str, how: &[&str]) -> serde_json::Value {
    let name = unique_name(tag);
    let d = SIM_S.to_string();
    let mut args = vec!["up"];
    args.extend(how);
    args.extend(["--duration", &d, "--json", "--name", &name]);
    let out = tandem(&args);
    let r = json(&out);
    assert!(out.status.success(), "tandem up failed: {r:#}");
    r
}

/// The figures of a run that must not depend on the run (name and wall-clock figures left out).
fn recorded(r: &serde_json::Value) -> Vec<(String, serde_json::Value)> {
    let mut v = Vec::new();
    for name in PROCESSES {
        let s = &process(r, name)["summary"];
        for key in [
            "cycles",
            "overruns",
            "samples_received",
            "samples_rejected",
            "watchdog_trips",
            "input_age_ns",
            "duration_s",
        ] {
            v.push((format!("{name}.{key}"), s[key].clone()));
        }
        // everything in extra but the service's notification counts: the sd_notify thread
        // reports on the wall clock (STATUS= at ~1 Hz), not on simulated time
        let mut extra = s["extra"].clone();
        if let Some(e) = extra.as_object_mut() {
            e.remove("service");
        }
        v.push((format!("{name}.extra"), extra));
    }
    for key in ["relay_t1", "relay_t2"] {
        v.push((key.to_owned(), r[key].clone()));
    }
    v
}

#[test]
fn stepped_default_deployment_is_lockstep_and_reproducible() {
    let _busy = crate::busy();
    // the same scenario under two names: as processes (the reference), then hosted in one
    // process (`--single-process`), which must give the same numbers
    let a = stepped_run("stepped-a", &["--clock", "stepped"]);
    let b = stepped_run("stepped-b", &["--single-process"]);
    let ticks = SIM_S * 1000;
    for r in [&a, &b] {
        assert_eq!(r["ok"], true, "deployment not ok: {r:#}");
        assert_eq!(r["lockstep"]["ticks"], ticks, "{r:#}");
        assert_eq!(r["lockstep"]["error"], serde_json::Value::Null);
        assert_eq!(r["leftover_resources"].as_array().map(Vec::len), Some(0));
        for name in PROCESSES {
            let p = process(r, name);
            assert_eq!(p["exit_code"], 0, "{name}: {p:#}");
            let s = &p["summary"];
            // exactly the simulated duration × rate, nothing skipped
            assert_eq!(s["cycles"], ticks, "{name}: {s:#}");
            assert_eq!(s["overruns"], 0, "{name}: {s:#}");
            // wake-up == deadline in every cycle (the histogram's lowest bucket reads 1 ns)
            assert!(
                s["period_error_ns"]["max_ns"].as_u64() <= Some(1),
                "{name}: {s:#}"
            );
            assert_eq!(s["cycle_allocations"], 0, "{name}: {s:#}");
            let figures: tandem_runtime::ProcessSummary = typed(s);
            let l = figures
                .extra
                .lockstep
                .expect("a stepped run's lockstep figures");
            assert_eq!(l.ticks, ticks, "{name}: {l:?}");
            assert!(l.published >= ticks, "{name}: {l:?}");
        }
        // the relay holds each packet exactly its delay in simulated time
        assert_eq!(r["relay_t1"]["measured_p50_ms"], 50.0, "{r:#}");
        assert_eq!(r["relay_t2"]["measured_p50_ms"], 70.0, "{r:#}");
        assert!(r["relay_t1"]["delivered"].as_u64().unwrap() > 10_000);
        let plant = summary::<tandem_plant::summary::Summary>(r, "tandem-plant")
            .extra
            .kind
            .plant;
        assert_eq!(plant.sim_time_s.round(), SIM_S as f64);
        // the door task succeeded (the same way in both runs, checked below)
        let door = plant.door_angle_max_rad.to_degrees();
        assert!(door > 30.0, "door {door}°: {plant:?}");
        assert_eq!(plant.collisions, 0, "{plant:?}");
        // how fast, for the log only (never asserted: a loaded machine is slower)
        let l = &r["lockstep"];
        eprintln!(
            "stepped {SIM_S} s door task: {:.1} s wall ({:.1}x real time), door {door:.1}°",
            l["wall_s"].as_f64().unwrap(),
            l["speedup"].as_f64().unwrap()
        );
    }
    // the two runs recorded the same numbers, digest by digest
    for ((key, va), (_, vb)) in recorded(&a).into_iter().zip(recorded(&b)) {
        assert_eq!(va, vb, "{key} differs between the processes and the host");
    }
    assert_eq!(a["outcome"], b["outcome"]);
    assert_eq!(a["seed000_errors"], b["seed000_errors"]);
    assert_eq!(
        b["seed000_errors"]["missed"], 0,
        "{:#}",
        b["seed000_errors"]
    );
    // the host's own figures: a tick costs at least its steps, the floor at most their sum
    let h = &b["lockstep"]["host"];
    let f = |k: &str| h[k].as_f64().unwrap_or(f64::NAN);
    assert_eq!(
        h["tasks"].as_array().map(Vec::len),
        Some(PROCESSES.len()),
        "{h:#}"
    );
    assert!(f("tick_ns") >= f("serial_ns"), "{h:#}");
    assert!(
        f("serial_ns") >= f("floor_ns") && f("floor_ns") > 0.0,
        "{h:#}"
    );
    // without the hand-shakes the host is faster (measured 2.0x in a debug build, 3.6x in a
    // release build on the 2-core VM; asserted as a ratio with a margin for a loaded machine)
    let speed = |r: &serde_json::Value| r["lockstep"]["speedup"].as_f64().unwrap_or(0.0);
    assert!(
        speed(&b) >= 1.2 * speed(&a),
        "host {:.1}x vs processes {:.1}x real time",
        speed(&b),
        speed(&a)
    );
    let digests: Vec<_> = PROCESSES
        .iter()
        .map(|n| {
            let s: tandem_runtime::ProcessSummary = summary(&a, n);
            s.extra.lockstep.map(|l| l.digest).unwrap_or_default()
        })
        .collect();
    for (i, d) in digests.iter().enumerate() {
        assert!(!digests[..i].contains(d), "two processes share digest {d}");
    }
}

/// Pids of the live children of `pid` (from /proc).
/// Each process's digest and sample count in a stepped run (the recorder's left out: its status
/// carries its writer thread's wall-clock figures).
fn digests(r: &serde_json::Value) -> Vec<(String, String, u64)> {
    r["processes"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|p| p["name"] != "tandem-record")
        .map(|p| {
            let s: tandem_runtime::ProcessSummary = typed(&p["summary"]);
            let l = s.extra.lockstep.unwrap_or_default();
            (
                p["name"].as_str().unwrap_or("").to_owned(),
                l.digest,
                l.published,
            )
        })
        .collect()
}

#[test]
fn seed001_seed003_and_a_recording_run_the_same_hosted_as_in_processes() {
    let _busy = crate::busy();
    let dir = std::env::temp_dir().join(unique_name("hosted-rec"));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = |n: &str| {
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../config/{n}.toml"))
            .display()
            .to_string()
    };
    let runs: [(String, Vec<String>); 3] = [
        (cfg("telerehab"), vec![]),
        (cfg("dual-arm-free-ahpf"), vec![]),
        (cfg("door-opening-delay"), vec!["--record".into()]),
    ];
    for (file, extra) in runs {
        let mut reports = Vec::new();
        for (i, how) in [["--clock", "stepped"], ["--single-process", ""]]
            .iter()
            .enumerate()
        {
            let name = unique_name("hosted");
            let mut args = vec!["up", file.as_str()];
            args.extend(how.iter().filter(|a| !a.is_empty()));
            args.extend(["--duration", "4", "--json", "--name", &name]);
            let rec = dir.join(format!("{i}.mcap")).display().to_string();
            if !extra.is_empty() {
                args.extend(["--record", &rec]);
            }
            let out = tandem(&args);
            let r = json(&out);
            assert!(
                out.status.success() && r["ok"] == true,
                "{file} {how:?}: {r:#}"
            );
            reports.push((r, rec));
        }
        let (a, b) = (&reports[0].0, &reports[1].0);
        let (da, db) = (digests(a), digests(b));
        assert!(da.len() >= 2, "{file}: {da:?}");
        assert!(
            da.iter().all(|(_, d, n)| !d.is_empty() && *n >= 4000),
            "{da:?}"
        );
        assert_eq!(da, db, "{file}: the processes and the host differ");
        assert_eq!(a["outcome"], b["outcome"], "{file}");
        if !extra.is_empty() {
            // the recordings hold the same samples: the plant's state, exported, byte for byte
            let csv = |mcap: &str| {
                let out = tandem(&["export", mcap, "--channel", "plant/wmm/state"]);
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                out.stdout
            };
            let (ca, cb) = (csv(&reports[0].1), csv(&reports[1].1));
            assert!(ca.len() > 100_000, "{} bytes", ca.len());
            assert!(ca == cb, "the two recordings differ");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return out;
    };
    for t in tasks.flatten() {
        if let Ok(s) = std::fs::read_to_string(t.path().join("children")) {
            out.extend(s.split_whitespace().filter_map(|c| c.parse::<u32>().ok()));
        }
    }
    out
}

fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

#[test]
fn a_participant_killed_mid_run_fails_the_stepped_run_by_name() {
    let _busy = crate::busy();
    let name = unique_name("stepped-kill");
    let child = Command::new(bin_dir().join("tandem"))
        .args(["up", "--clock", "stepped", "--json", "--name", &name])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("run tandem up");
    // once every process runs (tandemd-local starts last), kill the relay
    let up_pid = child.id();
    let relay = loop {
        let kids = children(up_pid);
        let local = kids.iter().any(|&k| cmdline(k).contains("--site local"));
        if let Some(&r) = kids.iter().find(|&&k| cmdline(k).contains("tandem-relay")) {
            if local {
                break r;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    std::thread::sleep(std::time::Duration::from_millis(500));
    // SAFETY: signalling a process this test started (a child of its `tandem up`)
    unsafe { libc_kill(relay as i32, 9) };
    let out = child.wait_with_output().expect("wait for tandem up");
    let r = json(&out);
    assert!(!out.status.success(), "{r:#}");
    assert_eq!(r["ok"], false);
    let err = r["lockstep"]["error"].as_str().unwrap_or_default();
    assert!(
        err.contains("tandem-relay"),
        "error does not name the relay: {r:#}"
    );
    // every other process was stopped by the clock and exited cleanly with its summary
    for n in PROCESSES.iter().filter(|n| **n != "tandem-relay") {
        let p = process(&r, n);
        assert_eq!(p["exit_code"], 0, "{n}: {p:#}");
        assert_eq!(p["killed"], false, "{n}: {p:#}");
    }
}

extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}
