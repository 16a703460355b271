//! `tandem status` of the running default deployment (issue 20): every one of its six
//! processes is listed (the two shims were missing: they published no status), in the table and
//! in `--json`; `tandem status --watch` draws a live table in a terminal — run under tmux and
//! read back with `tmux capture-pane` — with each process's measured rate, its overruns and
//! faults, a killed process marked SILENT, and the relay's link delays.
//!
//! Asserts names, states and a rate within a factor 2 of the configured one; no timing is gated.

use crate::deploy::Deployment;
use std::process::Command;
use std::time::{Duration, Instant};
use tandem_tests::{bin_dir, json, tandem};

const LIMIT: Duration = Duration::from_secs(60);

fn tmux(args: &[&str]) -> std::process::Output {
    Command::new("tmux")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("tmux {args:?}: {e} (is tmux installed? .ci/run installs it)"))
}

/// The screen of tmux session `s`, polled until `cond` holds.
fn screen_until(s: &str, what: &str, cond: impl Fn(&str) -> bool) -> String {
    let t = Instant::now();
    loop {
        let out = tmux(&["capture-pane", "-p", "-t", s]);
        let screen = String::from_utf8_lossy(&out.stdout).into_owned();
        if cond(&screen) {
            return screen;
        }
        assert!(
            t.elapsed() < LIMIT,
            "{what}: the screen never showed it:\n{screen}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The row of `process` on a `--watch` screen, split in columns.
fn row<'a>(screen: &'a str, process: &str) -> Option<Vec<&'a str>> {
    screen
        .lines()
        .find(|l| l.split_whitespace().next() == Some(process))
        .map(|l| l.split_whitespace().collect())
}

#[test]
fn status_lists_every_process_and_watch_shows_a_live_table_in_a_terminal() {
    let mut d = Deployment::new("status", |t| t);
    d.start_all();
    let processes: Vec<String> = d.order.clone();
    assert_eq!(processes.len(), 6, "{processes:?}");

    // one snapshot, as JSON: all six, the shims included
    let t = Instant::now();
    let listed = loop {
        let out = tandem(&["status", "--deployment", &d.name, "--json"]);
        let v = json(&out);
        let names: Vec<String> = v
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|p| p["process"].as_str().map(str::to_owned))
                    .collect()
            })
            .unwrap_or_default();
        if processes.iter().all(|p| names.contains(p)) {
            break v;
        }
        assert!(
            t.elapsed() < LIMIT,
            "status lists only {names:?} of {processes:?}"
        );
        std::thread::sleep(Duration::from_millis(300));
    };
    for p in listed.as_array().unwrap() {
        assert!(p["cycles"].as_u64().unwrap() > 0, "{p:#}");
    }
    // …and as the table
    let out = tandem(&["status", "--deployment", &d.name]);
    let table = String::from_utf8_lossy(&out.stdout);
    for p in &processes {
        assert!(table.contains(p.as_str()), "{p} missing:\n{table}");
    }

    // the live table in a terminal
    let session = d.name.clone();
    let cmd = format!(
        "{} status --watch --deployment {}",
        bin_dir().join("tandem").display(),
        d.name
    );
    let started = tmux(&[
        "new-session",
        "-d",
        "-s",
        &session,
        "-x",
        "160",
        "-y",
        "40",
        &cmd,
    ]);
    assert!(started.status.success(), "tmux: {started:?}");
    let screen = screen_until(&session, "every process with a rate", |s| {
        processes.iter().all(|p| {
            row(s, p).is_some_and(|r| r.get(2).and_then(|x| x.parse::<f64>().ok()).is_some())
        })
    });
    assert!(
        screen.contains(&format!("deployment {}", d.name)),
        "{screen}"
    );
    for p in &processes {
        let r = row(&screen, p).unwrap();
        let rate: f64 = r[2].parse().unwrap();
        // 1 kHz deployment: a stalled VM makes one window short or long, not by 2×
        assert!(
            (500.0..2000.0).contains(&rate),
            "{p}: rate {rate} Hz:\n{screen}"
        );
        for col in [3, 4, 5] {
            assert!(
                r[col].parse::<u64>().is_ok(),
                "{p}: column {col}:\n{screen}"
            );
        }
    }
    assert!(screen.contains("links (relay"), "{screen}");
    assert!(
        screen.contains("link[0]") && screen.contains("link[1]"),
        "{screen}"
    );

    // a killed process goes SILENT on the screen; the others stay listed
    d.kill9("tandem-shim-quanser");
    let screen = screen_until(&session, "the killed shim marked SILENT", |s| {
        row(s, "tandem-shim-quanser").is_some_and(|r| r[1] == "SILENT")
    });
    assert!(screen.contains("no status for"), "{screen}");
    assert!(
        row(&screen, "tandem-plant").is_some_and(|r| r[1] != "SILENT"),
        "{screen}"
    );

    let _ = tmux(&["kill-session", "-t", &session]);
    drop(d.stop_all());
    d.clean();
}
