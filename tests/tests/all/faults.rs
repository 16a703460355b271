//! Fault injection on a running deployment of real processes over real iceoryx2 shared memory:
//! each process kind is killed with SIGKILL in turn (both shims, the plant, the relay, both
//! `tandemd`s), and two senders are stalled with SIGSTOP/SIGCONT. For every fault the others
//! must detect it, put their devices in the safe state, keep running, and recover on their own
//! when the process is restarted (no manual shared-memory clean-up: restarted nodes remove the
//! dead nodes' resources), without a torque jump. Observed through the status service, the
//! devices' and plant's state streams (SAFE_STATE flag, every cycle) and the exit summaries.
//! Asserts counts and bounds in cycles; the kill-to-safe latency is printed, not gated.

use crate::deploy::{Deployment, Observer};
use std::io::Write;
use std::time::Duration;
use tandem_tests::typed;

/// Guard against a hang (never a timing assertion).
const LIMIT: Duration = Duration::from_secs(30);
const PERIOD_NS: u64 = 1_000_000;
const LOCAL: &str = "tandemd-local";
const REMOTE: &str = "tandemd-remote";

#[derive(Clone, Copy)]
enum Kind {
    Kill,
    Stall,
}

struct Fault {
    victim: &'static str,
    kind: Kind,
    /// What the survivors must show: detected and in their safe states.
    detected: fn(&Observer) -> bool,
    /// Which state stream's first SAFE_STATE sample marks detection (kill-to-safe latency).
    safe_stream: Option<&'static str>,
    /// Streams that must stay active (not SAFE_STATE) while the victim is down.
    stay_active: &'static [&'static str],
}

fn up(o: &Observer) -> bool {
    o.site_active(LOCAL)
        && o.site_active(REMOTE)
        && o.teleop_up(LOCAL) == Some(true)
        && o.teleop_up(REMOTE) == Some(true)
        && ["phantom", "quanser", "plant"].iter().all(|s| {
            let v = o.stream(s);
            v.first_active_ns.is_some() && !v.safe
        })
}

fn shim_lost(o: &Observer, other: &str) -> bool {
    // the operator site deactivates its law: both devices are commanded into their safe states
    o.site_safe(LOCAL) && o.stream(other).first_safe_ns.is_some()
}

fn local_lost(o: &Observer) -> bool {
    o.stream("phantom").first_safe_ns.is_some()
        && o.stream("quanser").first_safe_ns.is_some()
        && o.teleop_up(REMOTE) == Some(false)
}

fn remote_lost(o: &Observer) -> bool {
    o.stream("plant").first_safe_ns.is_some() && o.teleop_up(LOCAL) == Some(false)
}

const FAULTS: [Fault; 8] = [
    Fault {
        victim: "tandem-shim-phantom",
        kind: Kind::Kill,
        detected: |o| shim_lost(o, "quanser"),
        safe_stream: Some("quanser"),
        stay_active: &["plant"],
    },
    Fault {
        victim: "tandem-shim-quanser",
        kind: Kind::Kill,
        detected: |o| shim_lost(o, "phantom"),
        safe_stream: Some("phantom"),
        stay_active: &["plant"],
    },
    Fault {
        victim: "tandem-plant",
        kind: Kind::Kill,
        detected: |o| o.site_safe(REMOTE) && o.teleop_up(LOCAL) == Some(false),
        safe_stream: None,
        stay_active: &["phantom", "quanser"],
    },
    Fault {
        victim: "tandem-relay",
        kind: Kind::Kill,
        detected: |o| o.teleop_up(LOCAL) == Some(false) && o.teleop_up(REMOTE) == Some(false),
        safe_stream: None,
        stay_active: &["phantom", "quanser", "plant"],
    },
    Fault {
        victim: REMOTE,
        kind: Kind::Kill,
        detected: remote_lost,
        safe_stream: Some("plant"),
        stay_active: &["phantom", "quanser"],
    },
    Fault {
        victim: LOCAL,
        kind: Kind::Kill,
        detected: local_lost,
        safe_stream: Some("phantom"),
        stay_active: &["plant"],
    },
    Fault {
        victim: LOCAL,
        kind: Kind::Stall,
        detected: local_lost,
        safe_stream: Some("phantom"),
        stay_active: &["plant"],
    },
    Fault {
        victim: REMOTE,
        kind: Kind::Stall,
        detected: remote_lost,
        safe_stream: Some("plant"),
        stay_active: &["phantom", "quanser"],
    },
];

struct Row {
    fault: String,
    kill_to_safe_cycles: Option<f64>,
}

#[test]
fn every_process_kind_killed_or_stalled_is_detected_made_safe_and_recovers() {
    let mut d = Deployment::new("faults", |t| t);
    d.start_all();
    let mut obs = Observer::open(&d.name, &["phantom", "quanser"]);
    obs.mark();
    obs.wait("the deployment to come up", LIMIT, up);
    let mut rows = Vec::new();
    for fault in &FAULTS {
        let label = match fault.kind {
            Kind::Kill => format!("kill -9 {}", fault.victim),
            Kind::Stall => format!("SIGSTOP {}", fault.victim),
        };
        let t_fault = obs.mark();
        match fault.kind {
            Kind::Kill => d.kill9(fault.victim),
            Kind::Stall => d.signal(fault.victim, libc::SIGSTOP),
        }
        obs.wait(
            &format!("{label}: detection and safe state"),
            LIMIT,
            fault.detected,
        );
        // the survivors keep running and keep serving what the fault does not concern: over
        // 200 ms, every stream that should stay active is seen active in most polls (a
        // transient SAFE_STATE cycle, e.g. a cycle gap on a loaded 2-core machine tripping a
        // site's stall rule, is allowed; a stream that stays safe is not)
        let mut active_polls = vec![0u32; fault.stay_active.len()];
        const POLLS: u32 = 20;
        for _ in 0..POLLS {
            std::thread::sleep(Duration::from_millis(10));
            obs.poll();
            for (n, s) in active_polls.iter_mut().zip(fault.stay_active) {
                *n += u32::from(!obs.stream(s).safe);
            }
        }
        let exited: Vec<String> = d
            .exited()
            .into_iter()
            .filter(|n| n != fault.victim)
            .collect();
        assert!(exited.is_empty(), "{label}: {exited:?} exited");
        for (s, n) in fault.stay_active.iter().zip(&active_polls) {
            let v = obs.stream(s);
            assert!(
                2 * n > POLLS && v.last_stamp_ns > t_fault,
                "{label}: {s} left its active state (active in {n} of {POLLS} polls): {v:?}"
            );
        }
        let kill_to_safe_cycles = fault.safe_stream.map(|s| {
            let t = obs.stream(s).first_safe_ns.expect("safe stamp");
            t.saturating_sub(t_fault) as f64 / PERIOD_NS as f64
        });
        // restart (or continue) the victim: everything comes back on its own
        match fault.kind {
            Kind::Kill => d.start(fault.victim),
            Kind::Stall => d.signal(fault.victim, libc::SIGCONT),
        }
        obs.mark();
        obs.wait(&format!("{label}: recovery"), LIMIT, up);
        rows.push(Row {
            fault: label,
            kill_to_safe_cycles,
        });
    }
    drop(obs);
    let exits = d.stop_all();
    let leftovers = d.leftovers();

    // every process (last incarnation) ran clean and stopped clean
    let timeout = 5 * PERIOD_NS; // watchdog.command_timeout_ms = 5
    for e in &exits {
        assert_eq!(e.code, Some(0), "{} exit: {}", e.name, d.log(&e.name));
        let s = e
            .summary
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no summary", e.name));
        let figures: tandem_runtime::ProcessSummary = typed(s);
        assert_eq!(figures.cycle_allocations, 0, "{}: {s:#}", e.name);
    }
    let summary = |n: &str| -> serde_json::Value {
        exits
            .iter()
            .find(|e| e.name == n)
            .and_then(|e| e.summary.clone())
            .unwrap()
    };
    let shim = |n: &str| {
        typed::<tandem_shim::summary::Summary>(&summary(n))
            .extra
            .kind
    };
    let site = |n: &str| {
        typed::<tandem_daemon::summary::Summary>(&summary(n))
            .extra
            .kind
    };
    // devices: detection within the command timeout (+ the cycle that notices and one cycle of
    // scheduling slack), re-activation without a torque jump. Phantom lived through the quanser
    // kill (the local site asked for the safe state: no fault of its command stream), the local
    // kill and the local stall (silence: faults); quanser through the last two. Every fault
    // recovered; the safe state of the final stop is a request, not a fault.
    for (name, trips, faults) in [("tandem-shim-phantom", 3, 2), ("tandem-shim-quanser", 2, 2)] {
        let w = shim(name).watchdog;
        let l = w.liveness;
        assert!(w.trips >= trips, "{name}: {w:#?}");
        assert!(w.resumes > trips, "{name}: {w:#?}");
        assert!(l.faults >= faults, "{name}: {w:#?}");
        assert_eq!(l.recoveries, l.faults, "{name}: {w:#?}");
        assert_eq!(l.faults + l.safe_requests, w.trips, "{name}: {w:#?}");
        assert_eq!(l.startup_waits, 1, "{name}: {w:#?}");
        assert!(
            w.detect_age_max_ns <= timeout + 2 * PERIOD_NS,
            "{name}: {w:#?}"
        );
        assert!(w.resume_torque_ratio_max <= 0.25, "{name}: {w:#?}");
    }
    // the plant lived through the remote site's kill and stall
    let p: tandem_plant::summary::Summary = typed(&summary("tandem-plant"));
    let w = p.extra.kind.plant.watchdog;
    assert!(w.trips >= 2, "plant: {w:#?}");
    assert!(w.resumes >= 3, "plant: {w:#?}");
    assert!(w.liveness.faults >= 2, "plant: {w:#?}");
    assert_eq!(w.liveness.recoveries, w.liveness.faults, "plant: {w:#?}");
    assert!(
        w.detect_age_max_ns <= timeout + 2 * PERIOD_NS,
        "plant: {w:#?}"
    );
    // no torque jump on resume: the first command after each safe period stays within a quarter
    // of each joint's limit of the plant's gravity-compensated hold (the hold's damping is capped
    // for the sampled loop, so the light wrist joints do not chatter at their limit meanwhile)
    let plant_resume = w.resume_torque_ratio_max;
    assert!(plant_resume <= 0.25, "plant: {w:#?}");
    // the sites: teleop link lost within its budget (delay + margin) and re-activated; each
    // noticed its own stall and re-activated its law
    let l = site(LOCAL);
    let rp = l.link("t2").copied().unwrap();
    assert!(rp.liveness.faults >= 1, "local: {rp:#?}");
    assert!(rp.liveness.recoveries >= 1, "local: {rp:#?}");
    assert!(
        rp.detect_age_max_ns <= rp.timeout_ns + 2 * PERIOD_NS,
        "local: {rp:#?}"
    );
    assert!(l.watchdog.stalls >= 1, "local: {l:#?}");
    assert!(l.law_activations >= 2, "local: {l:#?}");
    let r = site(REMOTE);
    let op = r.link("t1").copied().unwrap();
    assert!(op.liveness.faults >= 2, "remote: {op:#?}");
    assert!(
        op.detect_age_max_ns <= op.timeout_ns + 2 * PERIOD_NS,
        "remote: {op:#?}"
    );
    assert!(r.watchdog.stalls >= 1, "remote: {r:#?}");
    // restarted processes cleaned up after their dead predecessors: nothing is left
    assert!(leftovers.is_empty(), "left over: {leftovers:?}");
    d.clean();

    let mut out = String::new();
    out.push_str("\n== faults: injected / detected / survived / recovered ==\n");
    out.push_str(&format!(
        "{:<30} {:>9} {:>9} {:>10} {:>22}\n",
        "fault", "detected", "survived", "recovered", "fault→safe (cycles)"
    ));
    for r in &rows {
        let lat = r
            .kill_to_safe_cycles
            .map_or("-".to_string(), |c| format!("{c:.1}"));
        out.push_str(&format!(
            "{:<30} {:>9} {:>9} {:>10} {:>22}\n",
            r.fault, "yes", "yes", "yes", lat
        ));
    }
    out.push_str(&format!(
        "faults injected: {n}, survived: {n}; process starts: {}\n",
        d.starts,
        n = rows.len()
    ));
    out.push_str(&format!(
        "largest resume jump |τ − τ_hold|/τ_max: plant {plant_resume:.3}, phantom {:.3}, quanser {:.3} (bound 0.25)\n",
        shim("tandem-shim-phantom").watchdog.resume_torque_ratio_max,
        shim("tandem-shim-quanser").watchdog.resume_torque_ratio_max,
    ));
    // libtest captures print!; write to the process's stderr directly so CI shows the table
    let _ = std::io::stderr().write_all(out.as_bytes());
}
