//! The flight recorder (issue 20) on the default deployment, through the whole system: real
//! processes over real iceoryx2 shared memory, started one by one as systemd would, with
//! `tandem-record --flight-dir` beside them.
//!
//! 1. **A process killed** (SIGKILL of the Quanser shim): one dump, its triggers naming the dead
//!    shim (`process-died`, from its dead iceoryx2 node) and the robot site's watchdog trip;
//!    the file holds the seconds before the kill and the reaction after it.
//! 2. **`tandem dump`** after the shim was restarted: a second dump, trigger `dump` with the
//!    reason given.
//! 3. **The orderly stop** adds no trigger; the recorder's summary lists the files and its
//!    rings' memory; no allocation in its cycles.
//!
//! On a loaded machine a site's own stall rule may trip on its own: a real watchdog trip, and
//! the flight recorder dumps it too, so the test looks for the dumps it caused, not for a count.
//!
//! A dump is written in slices while the recording goes on: none of its entries is lost to the
//! rings' overwriting (`lost` 0 in its metadata).
//!
//! Every file is read back with the recorder's own reader (the MCAP crate); counts, names and
//! time spans are asserted, no timing is gated.

use crate::deploy::Deployment;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tandem_recorder::flight::{armed_path, dumps_in};
use tandem_tests::tandem;

const LIMIT: Duration = Duration::from_secs(60);

fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t = Instant::now();
    while !cond() {
        assert!(t.elapsed() < LIMIT, "{what}: not within {LIMIT:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The dump's `tandem.flight` metadata and its messages per topic tail.
fn read_dump(
    p: &Path,
) -> (
    serde_json::Value,
    std::collections::BTreeMap<String, u64>,
    f64,
) {
    let bytes = std::fs::read(p).expect("dump");
    let c = tandem_recorder::read::scan(&bytes, |_| false, |_, _| {}).expect("an MCAP file");
    assert!(c.truncated.is_none(), "{}: {:?}", p.display(), c.truncated);
    let meta: serde_json::Value =
        serde_json::from_str(c.flight.as_deref().expect("tandem.flight metadata")).unwrap();
    assert!(!c.deployment.is_empty(), "the deployment metadata");
    let span = c.span_s();
    (meta, c.counts, span)
}

fn count(counts: &std::collections::BTreeMap<String, u64>, tail: &str) -> u64 {
    counts
        .iter()
        .filter(|(t, _)| t.ends_with(tail))
        .map(|(_, n)| *n)
        .sum()
}

#[test]
fn flight_recorder_dumps_on_a_death_and_on_request_but_not_at_the_stop() {
    let _wall = crate::wall();
    let mut d = Deployment::new("flight", |t| t);
    let dir: PathBuf = d.dir.join("flight");
    d.start("tandem-record");
    wait_for("the flight recorder armed", || {
        armed_path(&dir, &d.name).exists()
    });
    d.start_all();
    // let the rings fill with a few seconds of the running task
    // every process active, none safe: seven (the recorder too)
    wait_for("the deployment running", || {
        let v = tandem_tests::json(&tandem(&["status", "--deployment", &d.name, "--json"]));
        v.as_array().is_some_and(|a| {
            a.iter()
                .filter(|p| {
                    p["lifecycle"] == tandem_ipc::lifecycle::ACTIVE && p["safe_state"] == false
                })
                .count()
                >= 7
        })
    });
    std::thread::sleep(Duration::from_secs(6));
    // on a loaded machine a site's own stall rule can trip before anything is injected: a real
    // watchdog trip, dumped as one (so no "no dump yet" here)
    let before = dumps_in(&dir).len();

    // 1. a process killed
    d.kill9("tandem-shim-quanser");
    let died = |p: &PathBuf| {
        read_dump(p).0["triggers"].as_array().is_some_and(|t| {
            t.iter().any(|t| {
                t["kind"] == "process-died"
                    && t["detail"]
                        .as_str()
                        .unwrap_or("")
                        .contains("tandem-shim-quanser")
            })
        })
    };
    wait_for("a dump naming the killed shim", || {
        dumps_in(&dir).iter().skip(before).any(died)
    });
    let first = dumps_in(&dir).into_iter().skip(before).find(died).unwrap();
    let (meta, counts, span) = read_dump(&first);
    let triggers = meta["triggers"].as_array().unwrap();
    let kinds: Vec<&str> = triggers.iter().filter_map(|t| t["kind"].as_str()).collect();
    assert!(
        triggers.iter().any(|t| t["kind"] == "process-died"
            && t["detail"]
                .as_str()
                .unwrap()
                .contains("tandem-shim-quanser")),
        "{meta:#}"
    );
    assert!(kinds.contains(&"watchdog-trip"), "{meta:#}");
    // written in slices between the queue's drains, always ahead of the rings' overwriting
    assert_eq!(meta["lost"], 0, "{meta:#}");
    assert!(meta["slices"].as_u64().unwrap() > 1, "{meta:#}");
    // the ring: the seconds before (≥ 5 s of the 6 s run), and the 2 s after the trigger
    assert!(span > 5.0, "the dump spans {span} s: {meta:#}");
    let states = count(&counts, "/device/phantom/state");
    assert!(
        states as f64 > 0.5 * 1000.0 * span.min(32.0),
        "{states} states in {span} s"
    );
    for tail in [
        "/plant/wmm/truth",
        "/teleop/t1/tx",
        "/status",
        "/device/quanser/descriptor",
    ] {
        assert!(count(&counts, tail) > 0, "{tail}: {counts:#?}");
    }

    // 2. on request, after the shim is back
    d.start("tandem-shim-quanser");
    std::thread::sleep(Duration::from_secs(3));
    let out = tandem(&[
        "dump",
        "--deployment",
        &d.name,
        "--reason",
        "operator saw a wobble",
    ]);
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the count the command waited for may be another trigger's dump: wait for this one
    wait_for("the requested dump", || {
        dumps_in(&dir).iter().any(|p| {
            read_dump(p).0["triggers"].as_array().is_some_and(|t| {
                t.iter()
                    .any(|t| t["kind"] == "dump" && t["detail"] == "operator saw a wobble")
            })
        })
    });

    // 3. the orderly stop: STOPPING first (as `tandem up` sends it), then every process
    tandem_cli::control::send(&d.name, tandem_ipc::control_command::STOPPING, "test stops")
        .expect("send STOPPING");
    // the recorder's clock (CLOCK_MONOTONIC) once STOPPING is out: no trigger after it
    let stopping_ns = tandem_runtime::clock::monotonic_ns();
    let exits = d.stop_all();
    let rec = exits
        .iter()
        .find(|e| e.name == "tandem-record")
        .and_then(|e| e.summary.clone())
        .expect("the recorder's summary");
    let r: tandem_recorder::summary::Summary = tandem_tests::typed(&rec);
    assert_eq!(r.cycle_allocations, 0, "{rec:#}");
    let f = r.extra.kind.flight.expect("flight figures");
    assert_eq!(f.dump_errors, 0, "{f:#?}");
    assert!(f.ring_bytes > 100 << 20, "30 s of every channel: {f:#?}");
    assert_eq!(f.dumps.len(), dumps_in(&dir).len(), "{f:#?}");
    for p in dumps_in(&dir) {
        let (meta, _, _) = read_dump(&p);
        for t in meta["triggers"].as_array().unwrap() {
            assert!(
                t["at_ns"].as_u64().unwrap() < stopping_ns,
                "a trigger of the orderly stop: {meta:#}"
            );
        }
    }
    assert!(!armed_path(&dir, &d.name).exists(), "disarmed at exit");
    d.clean();
}
