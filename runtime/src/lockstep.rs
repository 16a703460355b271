//! Lockstep: the stepped clock of a whole multi-process deployment.
//!
//! A [`Coordinator`] (in `tandem up --clock stepped`) publishes tick k; every participant process
//! waits for it at its cycle boundary (this replaces the pacer's sleep), runs its cycle at
//! `now_ns = k·period` from its [`SteppedClock`], and acknowledges k. Tick k+1 starts only after
//! every participant acknowledged k, so the deployment advances by simulated time as fast as the
//! CPU allows.
//!
//! Within a tick the participants run in [`Phase`]s, one after the other; the processes of one
//! phase run in parallel and must not read each other's outputs. [`Phase::Io`] (plant, device
//! shims, relay) samples and actuates: it reads what the controllers published in tick k−1 and
//! publishes the states of tick k; [`Phase::Control`] (both `tandemd` sites) then reads those and
//! publishes the commands and packets of tick k; [`Phase::Record`] (the recorder, when there is
//! one) last reads everything tick k published, so a stepped recording has every sample. Every sample is therefore read in a tick fixed by
//! the protocol, never by scheduling: two runs give identical numbers.
//!
//! Services (`tandem/<deployment>/clock/…`):
//!
//! | service | pattern | writers → readers | carries |
//! |---|---|---|---|
//! | `clock/io`, `clock/control`, `clock/record` | pub/sub + event | coordinator → the phase's participants | [`ClockTick`] (run tick k, or stop) |
//! | `clock/ack` | pub/sub + event | participants → coordinator | [`ClockAck`] (hello, tick k done, leaving) |
//!
//! Failure handling: the coordinator gives every phase `ack_timeout` of wall time and checks, on
//! every idle [`SLICE`], the supervisor callback (process exits, Ctrl-C) and iceoryx2's node list
//! (a participant whose node is dead or gone); either ends the run with an error naming the
//! process. A participant checks the coordinator's node the same way and ends its loop with an
//! error when the coordinator is gone. Wall time here only bounds waits; control code still gets
//! time only from the clock.

use crate::clock::Clock;
use crate::ports::{Ports, Svc};
use crate::signals::Signals;
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use tandem_ipc::{write_name, ServiceNames, NAME_LEN};

/// Node (process) name of the coordinator.
pub const COORDINATOR: &str = "lockstep";
/// Longest idle wait before a liveness check, on both sides.
pub const SLICE: Duration = Duration::from_millis(100);
/// How long a participant waits for a tick before giving up, even with the coordinator alive.
pub const PARTICIPANT_PATIENCE: Duration = Duration::from_secs(120);
/// Participants per deployment, at most.
pub const MAX_PARTICIPANTS: usize = 32;

/// When a participant runs within a tick (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Phase {
    /// Plant, device shims, relay: read tick k−1's commands, publish tick k's states.
    Io = 0,
    /// Controllers: read tick k's states, publish tick k's commands and packets.
    Control = 1,
    /// The recorder: reads everything published in tick k (it publishes only its status).
    Record = 2,
}

impl Phase {
    /// Every phase, in tick order.
    pub const ALL: [Phase; 3] = [Phase::Io, Phase::Control, Phase::Record];

    /// The phase's offset within each period on the wall clock, ns: the stepped tick's order
    /// laid on one CLOCK_MONOTONIC grid per host ([`crate::pacer::Pacer::on_grid`]).
    ///
    /// | phase | offset at 1 kHz | budget | what runs |
    /// |---|---|---|---|
    /// | `Io` | 0 | 0–120 µs | shims and plant apply the last commands and publish states; the relay forwards |
    /// | `Control` | 120 µs (12 %) | 120–500 µs | controllers read those states, publish commands and packets |
    /// | `Record` | 500 µs (50 %) | 500–1000 µs | the recorder drains everything of the period |
    ///
    /// So a command is applied at the next period's `Io`: a local loop's sensor-to-actuator
    /// latency is one period, and the state a controller reads is about 120 µs old. A step
    /// that overruns its slot is not stopped: the next phase reads the previous period's
    /// sample (it is one period older, and the input's age says so), and a step late past its
    /// own next deadline skips it (an overrun, counted).
    pub fn wall_offset_ns(self, period_ns: u64) -> u64 {
        match self {
            Phase::Io => 0,
            Phase::Control => period_ns * 12 / 100,
            Phase::Record => period_ns / 2,
        }
    }

    fn service_tail(self) -> &'static str {
        match self {
            Phase::Io => "clock/io",
            Phase::Control => "clock/control",
            Phase::Record => "clock/record",
        }
    }
    fn from_wire(v: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|p| *p as u32 == v)
    }
}

/// [`ClockTick::command`] values.
pub mod command {
    /// Run tick `tick` at `now_ns`.
    pub const RUN: u32 = 1;
    /// The run is over: leave the loop.
    pub const STOP: u32 = 2;
}

/// [`ClockAck::kind`] values.
pub mod ack {
    /// The participant's ports are open; it waits for tick 1.
    pub const HELLO: u32 = 1;
    /// Tick `tick` is done (everything it publishes in that tick is sent).
    pub const DONE: u32 = 2;
    /// The participant's loop ended on its own after tick `tick`.
    pub const LEAVE: u32 = 3;
}

/// Coordinator → the participants of one phase.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("tandem.ClockTick.v1")]
pub struct ClockTick {
    /// Tick number from 1.
    pub tick: u64,
    /// Simulated time of the tick, `tick · period`, ns.
    pub now_ns: u64,
    /// One of [`command`].
    pub command: u32,
    /// The [`Phase`] this tick is for.
    pub phase: u32,
}

/// Participant → coordinator.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("tandem.ClockAck.v1")]
pub struct ClockAck {
    pub tick: u64,
    /// One of [`ack`].
    pub kind: u32,
    /// The participant's [`Phase`].
    pub phase: u32,
    /// NUL-padded process name (its node name within the deployment).
    pub process: [u8; NAME_LEN],
}

/// What went wrong in a stepped run. Each variant names the process concerned.
#[derive(Debug, Clone, PartialEq)]
pub enum LockstepError {
    /// Opening a clock service or port failed.
    Port(String),
    /// A send, receive or wait on a clock service failed.
    Transport(String),
    /// Participants that did not say hello within the join timeout.
    NeverJoined { missing: Vec<String>, waited_s: f64 },
    /// A hello from a process the coordinator does not expect (or a second one).
    Unexpected { process: String },
    /// Participants that did not finish `tick` within the ack timeout (alive but stalled).
    Stalled {
        waiting: Vec<String>,
        tick: u64,
        waited_s: f64,
    },
    /// A participant whose iceoryx2 node died or disappeared before finishing `tick`.
    Died { process: String, tick: u64 },
    /// A participant whose loop ended on its own after `tick`.
    Left { process: String, tick: u64 },
    /// The supervisor ended the run (e.g. a process exited).
    Aborted(String),
    /// Participant: no coordinator node is alive in this deployment.
    NoCoordinator { deployment: String },
    /// Participant: the coordinator disappeared after `tick`.
    CoordinatorGone { tick: u64 },
    /// Participant: no tick for `waited_s` although the coordinator is alive.
    NoTick { tick: u64, waited_s: f64 },
    /// Participant: the tick's time is not the deadline of its next cycle (rate mismatch).
    OutOfStep { expected_ns: u64, got_ns: u64 },
}

impl core::fmt::Display for LockstepError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use LockstepError::*;
        match self {
            Port(e) => write!(f, "lockstep: cannot open the clock services: {e}"),
            Transport(e) => write!(f, "lockstep: clock transport failed: {e}"),
            NeverJoined { missing, waited_s } => write!(
                f,
                "lockstep: {} did not join the stepped run within {waited_s:.1} s",
                missing.join(", ")
            ),
            Unexpected { process } => write!(
                f,
                "lockstep: {process} joined but is not (or no longer) a participant of this run"
            ),
            Stalled {
                waiting,
                tick,
                waited_s,
            } => write!(
                f,
                "lockstep: {} did not finish tick {tick} within {waited_s:.1} s (stalled)",
                waiting.join(", ")
            ),
            Died { process, tick } => write!(
                f,
                "lockstep: {process} died during tick {tick} (its iceoryx2 node is gone)"
            ),
            Left { process, tick } => {
                write!(
                    f,
                    "lockstep: {process} left the stepped run after tick {tick}"
                )
            }
            Aborted(why) => write!(f, "lockstep: run aborted: {why}"),
            NoCoordinator { deployment } => write!(
                f,
                "stepped clock: no lockstep coordinator is running for deployment {deployment:?} \
                 (start it with `tandem up --clock stepped`)"
            ),
            CoordinatorGone { tick } => write!(
                f,
                "stepped clock: the lockstep coordinator disappeared after tick {tick}"
            ),
            NoTick { tick, waited_s } => write!(
                f,
                "stepped clock: no tick after tick {tick} for {waited_s:.1} s although the \
                 coordinator is alive"
            ),
            OutOfStep {
                expected_ns,
                got_ns,
            } => write!(
                f,
                "stepped clock: tick at {got_ns} ns, but the next cycle is due at {expected_ns} ns \
                 (do all processes run the same rate_hz?)"
            ),
        }
    }
}
impl std::error::Error for LockstepError {}

fn port_err(e: impl core::fmt::Debug) -> LockstepError {
    LockstepError::Port(format!("{e:?}"))
}
fn transport_err(e: impl core::fmt::Debug) -> LockstepError {
    LockstepError::Transport(format!("{e:?}"))
}

fn service_name(ports: &Ports, tail: &str) -> Result<ServiceName, LockstepError> {
    let full = format!("tandem/{}/{tail}", ports.names.deployment().as_str());
    ServiceName::new(&full).map_err(|e| LockstepError::Port(format!("{full}: {e:?}")))
}

/// The pub/sub half of a clock service, with the QoS both ends share.
fn pubsub<T: core::fmt::Debug + Copy + ZeroCopySend + 'static>(
    ports: &Ports,
    name: &ServiceName,
    publishers: usize,
    subscribers: usize,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>,
    LockstepError,
> {
    ports
        .node
        .service_builder(name)
        .publish_subscribe::<T>()
        .max_publishers(publishers)
        .max_subscribers(subscribers)
        .history_size(0)
        .subscriber_max_buffer_size(16)
        .enable_safe_overflow(true)
        .max_nodes(2 * MAX_PARTICIPANTS)
        .open_or_create()
        .map_err(|e| LockstepError::Port(format!("{}: {e:?}", name.as_str())))
}

/// The event half of a clock service (wake-ups), with the QoS both ends share.
fn event(
    ports: &Ports,
    name: &ServiceName,
    notifiers: usize,
    listeners: usize,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, LockstepError> {
    ports
        .node
        .service_builder(name)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(listeners)
        .max_nodes(2 * MAX_PARTICIPANTS)
        .open_or_create()
        .map_err(|e| LockstepError::Port(format!("{}: {e:?}", name.as_str())))
}

/// Names of the deployment's nodes that are alive (`<deployment>/<process>`), or `None` when
/// the node list cannot be read.
fn alive_nodes(names: &ServiceNames) -> Option<Vec<String>> {
    let config = names.iceoryx_config().ok()?;
    let mut alive = Vec::new();
    Node::<Svc>::list(&config, |n| {
        if let NodeState::Alive(v) = &n {
            if let Some(d) = v.details() {
                alive.push(d.name().as_str().to_owned());
            }
        }
        CallbackProgression::Continue
    })
    .ok()?;
    Some(alive)
}

fn node_of(names: &ServiceNames, process: &str) -> String {
    format!("{}/{process}", names.deployment().as_str())
}

/// Waits on `listener` for at most [`SLICE`]; true if something was notified. A signal
/// interrupting the wait counts as a wake-up (the caller re-checks its flags).
fn wait_slice(listener: &Listener<Svc>, slice: Duration) -> Result<bool, LockstepError> {
    match listener.timed_wait(|_| {}, slice) {
        Ok(n) => Ok(n > 0),
        Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(true),
        Err(e) => Err(transport_err(e)),
    }
}

/// What a participant's wait for the next tick gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// Run this tick.
    Tick { tick: u64, now_ns: u64 },
    /// The coordinator ended the run.
    Stop,
    /// The caller's interrupt flag was raised while waiting.
    Interrupted,
}

/// A process's end of the protocol: waits for ticks of its phase, acknowledges them.
pub struct Participant {
    tick_sub: Subscriber<Svc, ClockTick, ()>,
    tick_listener: Listener<Svc>,
    ack_pub: Publisher<Svc, ClockAck, ()>,
    ack_notifier: Notifier<Svc>,
    ack: ClockAck,
    coordinator_node: String,
    names: ServiceNames,
    /// Last tick received (0 before the first).
    pub tick: u64,
}

impl Participant {
    /// Opens the clock ports of `process` (its node name) in `phase` and says hello. Call it
    /// after every other port of the process is open, so tick 1 finds every connection in place.
    pub fn join(ports: &Ports, process: &str, phase: Phase) -> Result<Self, LockstepError> {
        let tick_name = service_name(ports, phase.service_tail())?;
        let ack_name = service_name(ports, "clock/ack")?;
        let tick_sub = pubsub::<ClockTick>(ports, &tick_name, 1, MAX_PARTICIPANTS)?
            .subscriber_builder()
            .create()
            .map_err(port_err)?;
        let tick_listener = event(ports, &tick_name, 1, MAX_PARTICIPANTS)?
            .listener_builder()
            .create()
            .map_err(port_err)?;
        let ack_pub = pubsub::<ClockAck>(ports, &ack_name, MAX_PARTICIPANTS, 1)?
            .publisher_builder()
            .create()
            .map_err(port_err)?;
        let ack_notifier = event(ports, &ack_name, MAX_PARTICIPANTS, 1)?
            .notifier_builder()
            .create()
            .map_err(port_err)?;
        let mut ack = ClockAck {
            tick: 0,
            kind: ack::HELLO,
            phase: phase as u32,
            process: [0; NAME_LEN],
        };
        write_name(&mut ack.process, process);
        let mut p = Self {
            tick_sub,
            tick_listener,
            ack_pub,
            ack_notifier,
            ack,
            coordinator_node: node_of(&ports.names, COORDINATOR),
            names: ports.names.clone(),
            tick: 0,
        };
        p.send(ack::HELLO, 0)?;
        Ok(p)
    }

    fn send(&mut self, kind: u32, tick: u64) -> Result<(), LockstepError> {
        self.ack.kind = kind;
        self.ack.tick = tick;
        self.ack_pub.send_copy(self.ack).map_err(transport_err)?;
        self.ack_notifier.notify().map_err(transport_err)?;
        Ok(())
    }

    /// Acknowledges `tick`: everything this process publishes in it is sent.
    pub fn done(&mut self, tick: u64) -> Result<(), LockstepError> {
        self.send(ack::DONE, tick)
    }

    /// Tells the coordinator this process's loop ended on its own after `tick`.
    pub fn leave(&mut self, tick: u64) -> Result<(), LockstepError> {
        self.send(ack::LEAVE, tick)
    }

    /// Blocks until the coordinator's next command, checking `interrupted` and the coordinator's
    /// liveness on every idle [`SLICE`].
    pub fn next(&mut self, interrupted: &dyn Fn() -> bool) -> Result<Next, LockstepError> {
        let since = Instant::now();
        loop {
            let mut got = None;
            loop {
                match self.tick_sub.receive() {
                    Ok(Some(s)) => got = Some(*s.payload()),
                    Ok(None) => break,
                    Err(e) => return Err(transport_err(e)),
                }
            }
            if let Some(t) = got {
                if t.command == command::STOP {
                    return Ok(Next::Stop);
                }
                self.tick = t.tick;
                return Ok(Next::Tick {
                    tick: t.tick,
                    now_ns: t.now_ns,
                });
            }
            if interrupted() {
                return Ok(Next::Interrupted);
            }
            if wait_slice(&self.tick_listener, SLICE)? {
                continue;
            }
            // idle for a whole slice: is anyone still driving the clock?
            let node = &self.coordinator_node;
            let alive = alive_nodes(&self.names).map(|a| a.iter().any(|n| n == node));
            if alive == Some(false) {
                return Err(if self.tick == 0 {
                    LockstepError::NoCoordinator {
                        deployment: self.names.deployment().as_str().to_owned(),
                    }
                } else {
                    LockstepError::CoordinatorGone { tick: self.tick }
                });
            }
            if since.elapsed() > PARTICIPANT_PATIENCE {
                return Err(LockstepError::NoTick {
                    tick: self.tick,
                    waited_s: since.elapsed().as_secs_f64(),
                });
            }
        }
    }
}

/// A [`Clock`] driven by the lockstep coordinator: [`Clock::sleep_until`] acknowledges the cycle
/// just run and blocks until the next tick; [`Clock::now_ns`] is `tick · period`. The clock
/// [ends](Clock::ended) when the coordinator stops the run, a stop signal arrives while waiting,
/// or the protocol fails ([`SteppedClock::finish`] returns the error).
pub struct SteppedClock {
    participant: Participant,
    signals: Signals,
    now_ns: u64,
    /// A tick was run and not yet acknowledged.
    in_tick: bool,
    stopped_by_coordinator: bool,
    ended: bool,
    error: Option<LockstepError>,
}

impl SteppedClock {
    /// Joins the deployment's lockstep run as `process` in `phase` (see [`Participant::join`]).
    pub fn join(
        ports: &Ports,
        process: &str,
        phase: Phase,
        signals: Signals,
    ) -> Result<Self, LockstepError> {
        Ok(Self {
            participant: Participant::join(ports, process, phase)?,
            signals,
            now_ns: 0,
            in_tick: false,
            stopped_by_coordinator: false,
            ended: false,
            error: None,
        })
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.participant.tick
    }

    fn fail(&mut self, e: LockstepError) {
        self.error = Some(e);
        self.ended = true;
    }

    /// Call when the loop is over: tells the coordinator if the loop ended on its own, and
    /// returns the protocol error that ended it, if any.
    pub fn finish(&mut self) -> Result<(), LockstepError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if !self.stopped_by_coordinator {
            self.participant.leave(self.participant.tick)?;
        }
        Ok(())
    }
}

impl Clock for SteppedClock {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }

    fn sleep_until(&mut self, deadline_ns: u64) {
        if self.ended {
            return;
        }
        if self.in_tick {
            self.in_tick = false;
            if let Err(e) = self.participant.done(self.participant.tick) {
                return self.fail(e);
            }
        }
        let signals = &self.signals;
        match self.participant.next(&|| signals.stop_requested()) {
            Ok(Next::Tick { now_ns, .. }) if now_ns != deadline_ns => {
                self.fail(LockstepError::OutOfStep {
                    expected_ns: deadline_ns,
                    got_ns: now_ns,
                })
            }
            Ok(Next::Tick { now_ns, .. }) => {
                self.now_ns = now_ns;
                self.in_tick = true;
            }
            Ok(Next::Stop) => {
                self.stopped_by_coordinator = true;
                self.ended = true;
            }
            Ok(Next::Interrupted) => self.ended = true,
            Err(e) => self.fail(e),
        }
    }

    fn ended(&self) -> bool {
        self.ended
    }
}

/// What the supervisor callback of the coordinator decides.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Supervision {
    Continue,
    /// End the run now (not an error: e.g. Ctrl-C).
    Stop,
    /// End the run with this error (e.g. a process exited).
    Fail(String),
}

/// How a coordinated run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunEnd {
    /// Ticks every participant finished.
    pub ticks: u64,
    /// The supervisor stopped the run before its tick count.
    pub stopped_early: bool,
}

/// Cycles between supervisor calls while the run goes smoothly.
pub const SUPERVISE_EVERY: u64 = 100;

struct Member {
    process: String,
    wire: [u8; NAME_LEN],
    /// The phase it declared in its hello (`None` until then).
    phase: Option<Phase>,
    last_done: u64,
}

struct PhasePorts {
    publisher: Publisher<Svc, ClockTick, ()>,
    notifier: Notifier<Svc>,
}

/// The lockstep coordinator: drives every participant of a deployment through the ticks.
pub struct Coordinator {
    ports: Ports,
    phases: Vec<(Phase, PhasePorts)>,
    ack_sub: Subscriber<Svc, ClockAck, ()>,
    ack_listener: Listener<Svc>,
    members: Vec<Member>,
    period_ns: u64,
    ack_timeout: Duration,
    /// Ticks finished by every participant.
    pub tick: u64,
}

impl Coordinator {
    /// Opens the coordinator's node ([`COORDINATOR`]) and clock services of `deployment`;
    /// `participants` are the process names expected to join. Open it before starting them.
    pub fn open(
        deployment: &str,
        participants: &[String],
        period_ns: u64,
        ack_timeout: Duration,
    ) -> Result<Self, LockstepError> {
        if participants.is_empty() || participants.len() > MAX_PARTICIPANTS {
            return Err(LockstepError::Port(format!(
                "{} participants: 1–{MAX_PARTICIPANTS} allowed",
                participants.len()
            )));
        }
        let ports = Ports::open(deployment, COORDINATOR).map_err(port_err)?;
        let mut phases = Vec::new();
        for phase in Phase::ALL {
            let name = service_name(&ports, phase.service_tail())?;
            let publisher = pubsub::<ClockTick>(&ports, &name, 1, MAX_PARTICIPANTS)?
                .publisher_builder()
                .create()
                .map_err(port_err)?;
            let notifier = event(&ports, &name, 1, MAX_PARTICIPANTS)?
                .notifier_builder()
                .create()
                .map_err(port_err)?;
            phases.push((
                phase,
                PhasePorts {
                    publisher,
                    notifier,
                },
            ));
        }
        let ack_name = service_name(&ports, "clock/ack")?;
        let ack_sub = pubsub::<ClockAck>(&ports, &ack_name, MAX_PARTICIPANTS, 1)?
            .subscriber_builder()
            .create()
            .map_err(port_err)?;
        let ack_listener = event(&ports, &ack_name, MAX_PARTICIPANTS, 1)?
            .listener_builder()
            .create()
            .map_err(port_err)?;
        let members = participants
            .iter()
            .map(|p| {
                let mut wire = [0; NAME_LEN];
                write_name(&mut wire, p);
                Member {
                    process: p.clone(),
                    wire,
                    phase: None,
                    last_done: 0,
                }
            })
            .collect();
        Ok(Self {
            ports,
            phases,
            ack_sub,
            ack_listener,
            members,
            period_ns: period_ns.max(1),
            ack_timeout,
            tick: 0,
        })
    }

    /// Takes every pending ack. Errors on a hello from an unknown or already joined process, a
    /// participant leaving, or an ack of the wrong tick.
    fn take_acks(&mut self) -> Result<(), LockstepError> {
        loop {
            let a = match self.ack_sub.receive() {
                Ok(Some(s)) => *s.payload(),
                Ok(None) => return Ok(()),
                Err(e) => return Err(transport_err(e)),
            };
            let name = tandem_ipc::read_name(&a.process).to_owned();
            let Some(m) = self.members.iter_mut().find(|m| m.wire == a.process) else {
                return Err(LockstepError::Unexpected { process: name });
            };
            match a.kind {
                ack::HELLO if m.phase.is_none() => {
                    m.phase = Some(Phase::from_wire(a.phase).ok_or_else(|| {
                        LockstepError::Transport(format!("{name}: phase {} unknown", a.phase))
                    })?);
                }
                ack::DONE if a.tick == self.tick + 1 && m.last_done == self.tick => {
                    m.last_done = a.tick;
                }
                ack::LEAVE => {
                    return Err(LockstepError::Left {
                        process: name,
                        tick: a.tick,
                    })
                }
                _ => return Err(LockstepError::Unexpected { process: name }),
            }
        }
    }

    /// Participants whose nodes are not alive any more, among `names`.
    fn dead_among(&self, names: &[String]) -> Option<String> {
        let alive = alive_nodes(&self.ports.names)?;
        names
            .iter()
            .find(|p| !alive.contains(&node_of(&self.ports.names, p)))
            .cloned()
    }

    /// Waits until `pending()` is empty, supervising on every idle slice. `Ok(false)`: the
    /// supervisor stopped the run.
    fn wait_for(
        &mut self,
        limit: Duration,
        mut pending: impl FnMut(&[Member]) -> Vec<String>,
        supervise: &mut dyn FnMut() -> Supervision,
        on_timeout: impl Fn(Vec<String>, f64) -> LockstepError,
        check_nodes: bool,
    ) -> Result<bool, LockstepError> {
        let since = Instant::now();
        loop {
            self.take_acks()?;
            let waiting = pending(&self.members);
            if waiting.is_empty() {
                return Ok(true);
            }
            if wait_slice(&self.ack_listener, SLICE)? {
                continue;
            }
            match supervise() {
                Supervision::Continue => {}
                Supervision::Stop => return Ok(false),
                Supervision::Fail(why) => return Err(LockstepError::Aborted(why)),
            }
            if check_nodes {
                if let Some(process) = self.dead_among(&waiting) {
                    return Err(LockstepError::Died {
                        process,
                        tick: self.tick + 1,
                    });
                }
            }
            if since.elapsed() > limit {
                return Err(on_timeout(waiting, since.elapsed().as_secs_f64()));
            }
        }
    }

    /// Waits until every participant said hello (at most `timeout`). `Ok(false)`: stopped.
    pub fn wait_for_participants(
        &mut self,
        timeout: Duration,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<bool, LockstepError> {
        self.wait_joined(None, timeout, supervise)
    }

    /// Waits until `process` said hello (at most `timeout`): a launcher that starts the
    /// participants one by one in a fixed order makes even what they publish while opening
    /// reach the others deterministically. `Ok(false)`: stopped.
    pub fn wait_for_participant(
        &mut self,
        process: &str,
        timeout: Duration,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<bool, LockstepError> {
        if !self.is_participant(process) {
            return Err(LockstepError::Unexpected {
                process: process.to_owned(),
            });
        }
        self.wait_joined(Some(process), timeout, supervise)
    }

    /// True if `process` is one of the expected participants.
    pub fn is_participant(&self, process: &str) -> bool {
        self.members.iter().any(|m| m.process == process)
    }

    fn wait_joined(
        &mut self,
        only: Option<&str>,
        timeout: Duration,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<bool, LockstepError> {
        self.wait_for(
            timeout,
            |ms| {
                ms.iter()
                    .filter(|m| m.phase.is_none() && only.is_none_or(|o| o == m.process))
                    .map(|m| m.process.clone())
                    .collect()
            },
            supervise,
            |missing, waited_s| LockstepError::NeverJoined { missing, waited_s },
            false,
        )
    }

    fn broadcast(&mut self, phase: Phase, tick: ClockTick) -> Result<(), LockstepError> {
        if let Some((_, p)) = self.phases.iter().find(|(ph, _)| *ph == phase) {
            p.publisher.send_copy(tick).map_err(transport_err)?;
            p.notifier.notify().map_err(transport_err)?;
        }
        Ok(())
    }

    /// Runs the next tick through every phase. `Ok(false)`: the supervisor stopped the run.
    pub fn step(
        &mut self,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<bool, LockstepError> {
        let k = self.tick + 1;
        for phase in Phase::ALL {
            if !self.members.iter().any(|m| m.phase == Some(phase)) {
                continue;
            }
            let t = ClockTick {
                tick: k,
                now_ns: k * self.period_ns,
                command: command::RUN,
                phase: phase as u32,
            };
            self.broadcast(phase, t)?;
            let going = self.wait_for(
                self.ack_timeout,
                |ms| {
                    ms.iter()
                        .filter(|m| m.phase == Some(phase) && m.last_done < k)
                        .map(|m| m.process.clone())
                        .collect()
                },
                supervise,
                |waiting, waited_s| LockstepError::Stalled {
                    waiting,
                    tick: k,
                    waited_s,
                },
                true,
            )?;
            if !going {
                return Ok(false);
            }
        }
        self.tick = k;
        Ok(true)
    }

    /// Runs `ticks` ticks (`None`: until the supervisor stops it), then stops every
    /// participant. On an error the participants are stopped too, before it is returned.
    pub fn run(
        &mut self,
        ticks: Option<u64>,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<RunEnd, LockstepError> {
        let r = match self.run_ticks(ticks, supervise) {
            // a participant leaving because the whole run is being stopped (Ctrl-C reaches
            // every process of the terminal) is no failure
            Err(_) if supervise() == Supervision::Stop => Ok(RunEnd {
                ticks: self.tick,
                stopped_early: true,
            }),
            r => r,
        };
        let stopped = self.stop();
        let end = r?;
        stopped?;
        Ok(end)
    }

    fn run_ticks(
        &mut self,
        ticks: Option<u64>,
        supervise: &mut dyn FnMut() -> Supervision,
    ) -> Result<RunEnd, LockstepError> {
        let stopped = |ticks| RunEnd {
            ticks,
            stopped_early: true,
        };
        while ticks.is_none_or(|n| self.tick < n) {
            if self.tick.is_multiple_of(SUPERVISE_EVERY) {
                match supervise() {
                    Supervision::Continue => {}
                    Supervision::Stop => return Ok(stopped(self.tick)),
                    Supervision::Fail(why) => return Err(LockstepError::Aborted(why)),
                }
            }
            if !self.step(supervise)? {
                return Ok(stopped(self.tick));
            }
        }
        Ok(RunEnd {
            ticks: self.tick,
            stopped_early: false,
        })
    }

    /// Tells every participant the run is over.
    pub fn stop(&mut self) -> Result<(), LockstepError> {
        let k = self.tick + 1;
        for phase in Phase::ALL {
            let t = ClockTick {
                tick: k,
                now_ns: k * self.period_ns,
                command: command::STOP,
                phase: phase as u32,
            };
            self.broadcast(phase, t)?;
        }
        Ok(())
    }
}
