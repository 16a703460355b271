//! The relay in a real deployment: order preserved by default, and a runtime change of T1 over
//! the request-response service takes effect without restart.

use std::time::Duration;
use tandem_tests::{json, summary, tandem, unique_name};

#[test]
fn runtime_change_of_t1_takes_effect_and_order_is_preserved() {
    let name = unique_name("relayset");
    tandem_tests::bin_dir(); // build once before timing anything
    let n = name.clone();
    let run =
        std::thread::spawn(move || tandem(&["up", "--duration", "6", "--json", "--name", &n]));
    // let the deployment come up, then move T1 from 50 ms to 80 ms
    std::thread::sleep(Duration::from_millis(2500));
    let mut set = tandem(&[
        "relay",
        "set",
        "--deployment",
        &name,
        "--direction",
        "t1",
        "--delay",
        "80ms",
    ]);
    for _ in 0..2 {
        if set.status.success() {
            break;
        }
        // the relay may not be serving yet on a loaded machine: ask again
        std::thread::sleep(Duration::from_millis(500));
        set = tandem(&[
            "relay",
            "set",
            "--deployment",
            &name,
            "--direction",
            "t1",
            "--delay",
            "80ms",
        ]);
    }
    let said = String::from_utf8_lossy(&set.stdout).into_owned();
    assert!(
        set.status.success(),
        "relay set failed: {said} {}",
        String::from_utf8_lossy(&set.stderr)
    );
    assert!(said.contains("delay 80"), "{said}");
    let bad = tandem(&[
        "relay",
        "set",
        "--deployment",
        &name,
        "--direction",
        "t3",
        "--delay",
        "10ms",
    ]);
    assert!(!bad.status.success(), "t3 accepted");
    let out = run.join().unwrap();
    let r = json(&out);
    assert!(out.status.success(), "{r:#}");
    let relay = summary::<tandem_relay::summary::Summary>(&r, "tandem-relay")
        .extra
        .kind;
    assert_eq!(relay.runtime_changes, 1, "{relay:#?}");
    let (t1, t2) = (relay.link("t1").unwrap(), relay.link("t2").unwrap());
    assert_eq!(t1.final_delay_ms, 80.0);
    // measured T1 covers both regimes: min near 50 ms, max near 80 ms; T2 untouched
    let m1 = t1.measured_delay_ms;
    assert!(m1.min < 52.0 && m1.max >= 79.0, "{m1:?}");
    // T2 untouched: its median stays within one cycle of 70 ms (the max is the machine's noise)
    let m2 = t2.measured_delay_ms;
    assert!((m2.p50 - 70.0).abs() <= 1.0, "{m2:?}");
    // order-preserving default: nothing reordered, nothing dropped
    for (d, h) in [("t1", t1), ("t2", t2)] {
        assert_eq!(h.reordered, 0, "{d}");
        assert_eq!(h.dropped_overflow, 0, "{d}");
        assert_eq!(h.dropped_loss, 0, "{d}");
    }
}
