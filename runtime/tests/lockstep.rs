//! The lockstep protocol over real iceoryx2 shared memory, participants on threads: ticks in
//! phase order, the stepped clock's time and cycle count, and every failure named (a stalled
//! participant, a dead one, one that leaves, a stranger, a missing coordinator, a vanished one).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tandem_runtime::lockstep::{
    Coordinator, LockstepError, Next, Participant, Phase, SteppedClock, Supervision,
};
use tandem_runtime::pacer::Pacer;
use tandem_runtime::ports::Ports;
use tandem_runtime::signals::Signals;
use tandem_runtime::{run_loop, Cycle, CycleTask, LoopControl, LoopMetrics};

const PERIOD_NS: u64 = 1_000_000;

fn dep(tag: &str) -> String {
    format!("ut-ls-{tag}-{}", std::process::id())
}

fn names(ps: &[&str]) -> Vec<String> {
    ps.iter().map(|s| s.to_string()).collect()
}

fn keep_going() -> Supervision {
    Supervision::Continue
}

/// A task that writes the tick it ran into `mine` and checks what the other phase wrote: the
/// control phase must see this tick's I/O value, the I/O phase the previous tick's control value.
struct Probe {
    phase: Phase,
    mine: Arc<AtomicU64>,
    other: Arc<AtomicU64>,
    violations: u64,
    times: Vec<(u64, u64, f64)>,
}

impl CycleTask for Probe {
    fn step(&mut self, c: &Cycle, _m: &mut LoopMetrics) -> LoopControl {
        let k = c.now_ns / PERIOD_NS;
        let seen = self.other.load(Ordering::SeqCst);
        let expected = match self.phase {
            Phase::Io => k - 1,
            // Control sees Io's tick k; Record (watching Control) sees Control's tick k
            Phase::Control | Phase::Record => k,
        };
        self.violations += u64::from(seen != expected);
        self.mine.store(k, Ordering::SeqCst);
        self.times.push((c.index, c.now_ns, c.dt_s));
        LoopControl::Continue
    }
}

/// What a probe thread returns.
type ProbeResult = (Probe, (u64, u64), Result<(), LockstepError>);

fn spawn_probe(
    dep: &str,
    process: &'static str,
    phase: Phase,
    mine: Arc<AtomicU64>,
    other: Arc<AtomicU64>,
) -> JoinHandle<ProbeResult> {
    let dep = dep.to_owned();
    std::thread::spawn(move || {
        let ports = Ports::open(&dep, process).unwrap();
        let signals = Signals::detached();
        let mut clock = SteppedClock::join(&ports, process, phase, signals.clone()).unwrap();
        let mut probe = Probe {
            phase,
            mine,
            other,
            violations: 0,
            times: Vec::new(),
        };
        let mut pacer = Pacer::new(PERIOD_NS, 0);
        let mut m = LoopMetrics::new();
        let o = run_loop(&mut clock, &mut pacer, &mut m, &signals, None, &mut probe);
        (probe, (o.cycles, o.overruns), clock.finish())
    })
}

#[test]
fn every_participant_runs_every_tick_in_phase_order_at_simulated_time() {
    let d = dep("order");
    let mut c = Coordinator::open(
        &d,
        &names(&["io", "ctl", "rec"]),
        PERIOD_NS,
        Duration::from_secs(10),
    )
    .unwrap();
    let io_val = Arc::new(AtomicU64::new(0));
    let ctl_val = Arc::new(AtomicU64::new(0));
    let io = spawn_probe(&d, "io", Phase::Io, io_val.clone(), ctl_val.clone());
    let ctl = spawn_probe(&d, "ctl", Phase::Control, ctl_val.clone(), io_val);
    let rec = spawn_probe(
        &d,
        "rec",
        Phase::Record,
        Arc::new(AtomicU64::new(0)),
        ctl_val,
    );
    assert!(c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap());
    let end = c.run(Some(500), &mut keep_going).unwrap();
    assert_eq!((end.ticks, end.stopped_early), (500, false));
    for h in [io, ctl, rec] {
        let (probe, cycles, finished) = h.join().unwrap();
        assert_eq!(finished, Ok(()));
        // exactly the ticks run, no overrun, no extra cycle after the stop
        assert_eq!(cycles, (500, 0));
        assert_eq!(
            probe.violations, 0,
            "{:?} saw the other phase out of order",
            probe.phase
        );
        for (i, (index, now, dt)) in probe.times.iter().enumerate() {
            assert_eq!(*index, i as u64);
            assert_eq!(*now, (i as u64 + 1) * PERIOD_NS);
            assert_eq!(*dt, 1e-3);
        }
    }
}

/// A participant that runs ticks until `until`, then holds still (alive, no ack) for `hold`,
/// or drops its node when `die` is set; returns what its next wait gave after that.
fn scripted(
    dep: &str,
    process: &'static str,
    until: u64,
    hold: Duration,
    die: bool,
) -> JoinHandle<Result<Next, LockstepError>> {
    let dep = dep.to_owned();
    std::thread::spawn(move || {
        let ports = Ports::open(&dep, process).unwrap();
        let mut p = Participant::join(&ports, process, Phase::Io)?;
        loop {
            match p.next(&|| false)? {
                Next::Tick { tick, .. } if tick < until => p.done(tick)?,
                Next::Tick { .. } => break,
                other => return Ok(other),
            }
        }
        if die {
            drop(p);
            drop(ports);
            return Ok(Next::Interrupted);
        }
        std::thread::sleep(hold);
        p.next(&|| false)
    })
}

#[test]
fn a_missing_ack_fails_the_run_naming_the_stalled_participant() {
    let d = dep("stall");
    let mut c = Coordinator::open(
        &d,
        &names(&["ok", "slow"]),
        PERIOD_NS,
        Duration::from_millis(300),
    )
    .unwrap();
    let ok = scripted(&d, "ok", u64::MAX, Duration::ZERO, false);
    let slow = scripted(&d, "slow", 3, Duration::from_millis(800), false);
    assert!(c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap());
    let e = c.run(Some(100), &mut keep_going).unwrap_err();
    match &e {
        LockstepError::Stalled { waiting, tick, .. } => {
            assert_eq!((waiting.as_slice(), *tick), (&names(&["slow"])[..], 3));
        }
        other => panic!("expected a stall, got {other}"),
    }
    assert!(e.to_string().contains("slow") && e.to_string().contains("tick 3"));
    // after the failure every participant is told to stop, so none hangs
    assert_eq!(ok.join().unwrap(), Ok(Next::Stop));
    assert_eq!(slow.join().unwrap(), Ok(Next::Stop));
}

#[test]
fn a_dead_participant_is_named_before_the_ack_timeout() {
    let d = dep("dead");
    let mut c = Coordinator::open(
        &d,
        &names(&["ok", "doomed"]),
        PERIOD_NS,
        Duration::from_secs(60),
    )
    .unwrap();
    let ok = scripted(&d, "ok", u64::MAX, Duration::ZERO, false);
    let doomed = scripted(&d, "doomed", 5, Duration::ZERO, true);
    assert!(c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap());
    let t = std::time::Instant::now();
    let e = c.run(None, &mut keep_going).unwrap_err();
    assert_eq!(
        e,
        LockstepError::Died {
            process: "doomed".into(),
            tick: 5
        }
    );
    // found by iceoryx2's node list, not by the 60 s timeout
    assert!(t.elapsed() < Duration::from_secs(30));
    let _ = doomed.join();
    assert_eq!(ok.join().unwrap(), Ok(Next::Stop));
}

#[test]
fn a_participant_whose_loop_ends_early_leaves_and_is_named() {
    let d = dep("leave");
    let mut c =
        Coordinator::open(&d, &names(&["short"]), PERIOD_NS, Duration::from_secs(10)).unwrap();
    let h = {
        let d = d.clone();
        std::thread::spawn(move || {
            let ports = Ports::open(&d, "short").unwrap();
            let signals = Signals::detached();
            let mut clock =
                SteppedClock::join(&ports, "short", Phase::Io, signals.clone()).unwrap();
            let mut probe = Probe {
                phase: Phase::Io,
                mine: Arc::new(AtomicU64::new(0)),
                other: Arc::new(AtomicU64::new(0)),
                violations: 0,
                times: Vec::new(),
            };
            let mut pacer = Pacer::new(PERIOD_NS, 0);
            let mut m = LoopMetrics::new();
            // its own cycle limit: 7 cycles
            let o = run_loop(
                &mut clock,
                &mut pacer,
                &mut m,
                &signals,
                Some(7),
                &mut probe,
            );
            (o.cycles, clock.finish())
        })
    };
    assert!(c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap());
    let e = c.run(Some(100), &mut keep_going).unwrap_err();
    assert_eq!(
        e,
        LockstepError::Left {
            process: "short".into(),
            tick: 7
        }
    );
    assert_eq!(h.join().unwrap(), (7, Ok(())));
}

#[test]
fn a_stranger_and_a_no_show_are_named() {
    let d = dep("stranger");
    let mut c =
        Coordinator::open(&d, &names(&["a", "b"]), PERIOD_NS, Duration::from_secs(10)).unwrap();
    let ports = Ports::open(&d, "z").unwrap();
    let _z = Participant::join(&ports, "z", Phase::Io).unwrap();
    let e = c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap_err();
    assert_eq!(
        e,
        LockstepError::Unexpected {
            process: "z".into()
        }
    );

    let d = dep("noshow");
    let mut c =
        Coordinator::open(&d, &names(&["a", "b"]), PERIOD_NS, Duration::from_secs(10)).unwrap();
    let ports = Ports::open(&d, "a").unwrap();
    let _a = Participant::join(&ports, "a", Phase::Io).unwrap();
    match c.wait_for_participants(Duration::from_millis(300), &mut keep_going) {
        Err(LockstepError::NeverJoined { missing, .. }) => assert_eq!(missing, names(&["b"])),
        other => panic!("expected b to be missing, got {other:?}"),
    }
    // the supervisor can end the wait (a process exited, Ctrl-C)
    let mut fail = || Supervision::Fail("tandem-plant exited with code 1".into());
    let e = c
        .wait_for_participants(Duration::from_secs(10), &mut fail)
        .unwrap_err();
    assert!(e.to_string().contains("tandem-plant exited"), "{e}");
}

#[test]
fn a_participant_without_coordinator_ends_with_a_clear_error() {
    let d = dep("nocoord");
    let ports = Ports::open(&d, "lonely").unwrap();
    let mut clock =
        SteppedClock::join(&ports, "lonely", Phase::Control, Signals::detached()).unwrap();
    tandem_runtime::Clock::sleep_until(&mut clock, PERIOD_NS);
    assert!(tandem_runtime::Clock::ended(&clock));
    let e = clock.finish().unwrap_err();
    assert!(matches!(e, LockstepError::NoCoordinator { .. }), "{e}");
    assert!(e.to_string().contains("tandem up --clock stepped"), "{e}");
}

#[test]
fn a_participant_notices_its_coordinator_vanish() {
    let d = dep("vanish");
    let mut c = Coordinator::open(&d, &names(&["p"]), PERIOD_NS, Duration::from_secs(10)).unwrap();
    let p = scripted(&d, "p", u64::MAX, Duration::ZERO, false);
    assert!(c
        .wait_for_participants(Duration::from_secs(10), &mut keep_going)
        .unwrap());
    for _ in 0..3 {
        assert!(c.step(&mut keep_going).unwrap());
    }
    drop(c); // gone without a stop, as if killed
    assert_eq!(
        p.join().unwrap(),
        Err(LockstepError::CoordinatorGone { tick: 3 })
    );
}
