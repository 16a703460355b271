//! `tandem up` of a deployment that already runs: refused before anything starts, naming the
//! running processes and their pids and suggesting `--name`; the running deployment is left
//! alone (issue 20: it used to print `ExceedsMaxSupportedPublishers` six times and kill both).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tandem_runtime::cleanup::live_nodes;
use tandem_tests::{bin_dir, json, tandem, unique_name};

#[test]
fn a_second_up_of_a_running_deployment_is_refused_by_name() {
    let name = unique_name("twice");
    let first = Command::new(bin_dir().join("tandem"))
        .args(["up", "--duration", "8", "--name", &name, "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the first tandem up");
    // wait until every process of the first run has its node (the default deployment's six)
    let t0 = Instant::now();
    while live_nodes(&name).len() < 6 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the first run never came up: {:?}",
            live_nodes(&name)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let second = tandem(&["up", "--duration", "2", "--name", &name, "--json"]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "the second run started: {err}");
    assert!(
        err.contains(&format!("deployment {name} is already running"))
            && err.contains("tandemd-local")
            && err.contains("pids")
            && err.contains("--name"),
        "{err}"
    );
    assert!(!err.contains("ExceedsMaxSupportedPublishers"), "{err}");
    // the first run was not disturbed
    let out = first.wait_with_output().expect("first tandem up");
    let r = json(&out);
    assert!(out.status.success(), "{r:#}");
    assert_eq!(r["ok"], true, "{r:#}");
}
