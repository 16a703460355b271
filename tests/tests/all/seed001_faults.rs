//! Seed 001 (tele-rehabilitation) with an operator site missing or killed, through the whole
//! system: real processes (the VE plant, three Phantom shims, the relay, four `tandemd`) over
//! real iceoryx2 shared memory, on the wall clock, started process by process as a lab's
//! systemd units would be.
//!
//! 1. **Half-configured start**: three operator sites in the file, only two shims running. The
//!    trainee's site names the missing device by its field (`device[2] "trainee-phantom"`) in
//!    its log and stays inactive; the VE never starts the exercise (the ball stays at the
//!    origin while the other two operators move their handles). Once the third shim runs, the
//!    exercise starts on its own.
//! 2. **The trainee's `tandemd` killed (SIGKILL) mid-run**, then **its shim killed**: its device
//!    goes to its safe state (the shim's command watchdog, or the site's SAFE_STATE commands);
//!    the VE holds — the ball and the trainee's mirror stay where they were while the two other
//!    operators keep moving — and the other sites stay active (their devices are not put in a
//!    safe state: the exercise pauses, it does not drop them). After the restart the exercise
//!    resumes on its own, without a torque jump at the trainee's device.
//!
//! Why all stop (hold) rather than the rest continue: see `daemon/src/controller/seed001/mod.rs`.
//! Asserts positions and counts; no timing is gated (the waits are guards against a hang).

use crate::deploy::{Deployment, Observer};
use std::time::{Duration, Instant};
use tandem_tests::typed;

const LIMIT: Duration = Duration::from_secs(30);
const VE: &str = "tandemd-ve";
const TRAINEE: &str = "tandemd-trainee";
const TRAINEE_SHIM: &str = "tandem-shim-trainee-phantom";
const DEVICES: [&str; 3] = ["therapist-phantom", "patient-phantom", "trainee-phantom"];
const SITES: [&str; 4] = [VE, "tandemd-therapist", "tandemd-patient", TRAINEE];

/// Every operator carries the ball to mid-point 1 and back, over and over (4 s each way), so
/// whenever a fault hits, the others are moving their handles.
fn scenario() -> String {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/scenarios/telerehab.toml"
    ))
    .expect("scenario");
    let mut t: toml::Table = base.parse().expect("scenario TOML");
    let sc = t
        .get_mut("scenario")
        .and_then(|v| v.as_table_mut())
        .expect("[scenario]");
    for d in DEVICES {
        let s = sc
            .get_mut(d)
            .and_then(|v| v.as_table_mut())
            .expect("a device script");
        let phase: toml::Table = toml::toml! {
            name = "to_m1"
            start_s = 0.3
            duration_s = 4.0
            to = [0.05, 0.0, 0.0]
        };
        s.insert(
            "phase".into(),
            toml::Value::Array(vec![toml::Value::Table(phase)]),
        );
        s.insert("loop".into(), toml::Value::Boolean(true));
    }
    toml::to_string(&t).expect("TOML")
}

fn ball(o: &Observer) -> [f64; 3] {
    let q = o.stream("plant").q;
    [q[9], q[10], q[11]]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The trainee's mirror joints (mirror 2: entries 6..9).
fn trainee_mirror(o: &Observer) -> [f64; 3] {
    let q = o.stream("plant").q;
    [q[6], q[7], q[8]]
}

/// The VE sees every operator (its links all fresh: status `extra[0]`).
fn engaged(o: &Observer) -> bool {
    o.site_active(VE) && o.teleop_up(VE) == Some(true)
}

/// Polls for `d`, tracking the largest displacement of the ball from `from` and of the given
/// device's joints from their first value here.
fn watch(
    obs: &mut Observer,
    d: Duration,
    from: [f64; 3],
    device: &str,
) -> (f64, f64, [f64; 3], bool) {
    let t = Instant::now();
    obs.poll();
    let q0 = obs.stream(device).q;
    let m0 = trainee_mirror(obs);
    let (mut ball_max, mut dev_max, mut mirror_max) = (0.0f64, 0.0f64, [0.0f64; 3]);
    // a transient SAFE_STATE status of a survivor (a stall on a loaded 2-core machine) is
    // allowed; a survivor that stays inactive is not
    let (mut polls, mut active_polls) = (0u32, 0u32);
    while t.elapsed() < d {
        std::thread::sleep(Duration::from_millis(10));
        obs.poll();
        ball_max = ball_max.max(dist(ball(obs), from));

        let q = obs.stream(device).q;
        dev_max = dev_max.max(dist([q[0], q[1], q[2]], [q0[0], q0[1], q0[2]]));
        let m = trainee_mirror(obs);
        for ((mx, a), b) in mirror_max.iter_mut().zip(m).zip(m0) {
            *mx = mx.max((a - b).abs());
        }
        polls += 1;
        active_polls += u32::from(
            ["tandemd-therapist", "tandemd-patient"]
                .iter()
                .all(|s| obs.site_active(s)),
        );
    }
    (ball_max, dev_max, mirror_max, 2 * active_polls > polls)
}

/// After an operator site is lost: the VE holds the ball and the trainee's mirror while the
/// therapist keeps moving; the other sites stay active.
fn holds(obs: &mut Observer, label: &str) -> f64 {
    // the ball was moving when the link went stale: let the hold stop it (λ = 8/s: ~0.4 s)
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(400) {
        std::thread::sleep(Duration::from_millis(10));
        obs.poll();
    }
    // bound: 3 mm, against the others' 5 cm moves. Not tighter: on a loaded 2-core machine a
    // cycle gap of the VE process longer than the plant timeout (its stall rule) re-activates
    // its law, whose hand-over from the plant's hold lets the fixture pull the ball by ~2 mm
    // before the law has it again (seen in this test)
    // window 3 s: the script is a 4 s minimum-jerk move there and back with a 0.6 s dwell at
    // the origin; a 1.5 s window centred on a turnaround sees the handle move ~2 mm at most
    // (0.0098 rad in a CI failure of 2026-12-23), a 3 s window at least ~8 mm wherever it falls
    let at = ball(obs);
    let (ball_moved, therapist_moved, mirror_moved, survivors) =
        watch(obs, Duration::from_millis(3000), at, "therapist-phantom");
    assert!(
        therapist_moved > 0.01,
        "{label}: the therapist's handle should keep moving (joints moved {therapist_moved} rad)"
    );
    assert!(
        mirror_moved.iter().all(|m| *m < 0.02),
        "{label}: the trainee's mirror holds: joints moved {mirror_moved:?} rad"
    );
    assert!(survivors, "{label}: the other operator sites stay active");
    assert!(obs.site_active(VE), "{label}: the VE site keeps its law");
    ball_moved
}

/// After every operator is back: the exercise resumes (the ball moves again).
fn resumes(obs: &mut Observer, label: &str) {
    obs.mark();
    obs.wait(&format!("{label}: the VE re-engages"), LIMIT, engaged);
    let at = ball(obs);
    let t = Instant::now();
    let mut moved = 0.0f64;
    while moved < 3e-3 {
        assert!(
            t.elapsed() < LIMIT,
            "{label}: the ball never moved again ({moved} m)"
        );
        std::thread::sleep(Duration::from_millis(10));
        obs.poll();
        moved = moved.max(dist(ball(obs), at));
    }
}

#[test]
fn seed001_operator_missing_or_killed_holds_the_exercise_and_resumes() {
    let mut d = Deployment::of_file("s1f", "config/telerehab-delay.toml", &scenario());
    let order = d.order.clone();
    // 1. everything but the trainee's shim
    for p in order.iter().filter(|p| *p != TRAINEE_SHIM) {
        d.start(p);
    }
    let mut obs = Observer::open_with_plant(&d.name, &DEVICES, "ve");
    obs.mark();
    obs.wait("the VE site and two operator sites active", LIMIT, |o| {
        o.site_active(VE)
            && o.site_active("tandemd-therapist")
            && o.site_active("tandemd-patient")
            && o.status(TRAINEE).is_some()
    });
    let origin = [0.0, 0.0, 0.0];
    let (ball_moved, therapist_moved, _, _) = watch(
        &mut obs,
        Duration::from_millis(2500),
        origin,
        "therapist-phantom",
    );
    assert!(
        therapist_moved > 0.01,
        "the therapist moves ({therapist_moved} rad)"
    );
    assert!(
        ball_moved < 3e-3,
        "half-configured: the exercise must not start (ball {:.2} mm from the origin)",
        ball_moved * 1e3
    );
    assert!(obs.site_safe(TRAINEE), "the trainee's site stays inactive");
    assert_eq!(
        obs.teleop_up(VE),
        Some(false),
        "the VE waits for the trainee"
    );
    let log = d.log(TRAINEE);
    assert!(
        log.contains("device[2] \"trainee-phantom\"") && log.contains("not announced"),
        "the trainee's site names the missing device by its field: {log}"
    );
    let log = d.log(VE);
    assert!(
        log.contains("\"trainee-up\"") && log.contains("--site trainee"),
        "the VE names the silent link: {log}"
    );
    d.start(TRAINEE_SHIM);
    resumes(&mut obs, "third shim started");

    // 2. the trainee's tandemd killed mid-run
    std::thread::sleep(Duration::from_millis(500));
    obs.mark();
    d.kill9(TRAINEE);
    obs.wait("kill -9 tandemd-trainee: detected", LIMIT, |o| {
        o.stream("trainee-phantom").first_safe_ns.is_some() && o.teleop_up(VE) == Some(false)
    });
    let held_site = holds(&mut obs, "kill -9 tandemd-trainee");
    d.start(TRAINEE);
    resumes(&mut obs, "tandemd-trainee restarted");

    // 3. the trainee's shim killed mid-run
    std::thread::sleep(Duration::from_millis(500));
    obs.mark();
    d.kill9(TRAINEE_SHIM);
    obs.wait("kill -9 the trainee's shim: detected", LIMIT, |o| {
        o.site_safe(TRAINEE) && o.teleop_up(VE) == Some(false)
    });
    let held_shim = holds(&mut obs, "kill -9 tandem-shim-trainee-phantom");
    d.start(TRAINEE_SHIM);
    resumes(&mut obs, "the trainee's shim restarted");

    let exited: Vec<String> = d.exited();
    assert!(exited.is_empty(), "{exited:?} exited");
    drop(obs);
    let exits = d.stop_all();
    for e in &exits {
        assert_eq!(e.code, Some(0), "{} exit: {}", e.name, d.log(&e.name));
        let s = e
            .summary
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no summary", e.name));
        let figures: tandem_runtime::ProcessSummary = typed(s);
        assert_eq!(figures.cycle_allocations, 0, "{}: {s:#}", e.name);
    }
    let summary = |n: &str| {
        exits
            .iter()
            .find(|e| e.name == n)
            .and_then(|e| e.summary.clone())
            .unwrap()
    };
    // the VE kept commanding its plant: whatever the plant's watchdog saw (on a loaded machine a
    // stall of the VE process asks for, or lets the plant fall into, its hold) recovered
    let p: tandem_plant::summary::Summary = typed(&summary("tandem-plant"));
    let w = p.extra.kind.plant.watchdog;
    assert_eq!(w.liveness.recoveries, w.liveness.faults, "plant: {w:#?}");
    // the VE saw the trainee's link go and come back twice
    let ve: tandem_daemon::summary::Summary = typed(&summary(VE));
    let up = ve.extra.kind.link("trainee-up").copied().unwrap();
    assert!(up.liveness.faults >= 2, "{up:#?}");
    assert!(up.liveness.recoveries >= 2, "{up:#?}");
    for s in ["therapist-up", "patient-up"] {
        let l = ve.extra.kind.link(s).copied().unwrap();
        // a survivor's link may blink on a loaded machine (its site stalled); it always recovers
        assert_eq!(l.liveness.recoveries, l.liveness.faults, "{s}: {l:#?}");
    }
    let k = &ve.extra.kind;
    eprintln!(
        "seed001 faults: ball moved {:.2} / {:.2} mm while held (site / shim killed); \
         VE stalls {}, law activations {}",
        held_site * 1e3,
        held_shim * 1e3,
        k.watchdog.stalls,
        k.law_activations
    );
    for (label, moved) in [("site", held_site), ("shim", held_shim)] {
        assert!(
            moved < 3e-3,
            "trainee's {label} killed: the VE holds the ball: it moved {:.2} mm (VE stalls {}, \
             law activations {})",
            moved * 1e3,
            k.watchdog.stalls,
            k.law_activations
        );
    }
    // no torque jump at the trainee's device on resume (the operator site ramps in from the
    // shim's zero-torque safe state)
    let shim: tandem_shim::summary::Summary = typed(&summary(TRAINEE_SHIM));
    let w = shim.extra.kind.watchdog;
    assert!(w.resume_torque_ratio_max <= 0.25, "{w:#?}");
    for s in SITES {
        assert!(exits.iter().any(|e| e.name == s), "{s} stopped");
    }
    let leftovers = d.leftovers();
    assert!(leftovers.is_empty(), "left over: {leftovers:?}");
    d.clean();
}
