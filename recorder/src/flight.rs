//! The flight recorder (`tandem-record --flight-dir DIR`): the last `--flight-s` seconds
//! (default 30) of every channel in preallocated rings, written to an MCAP file — the same
//! schemas and channels as a recording, through the same [`McapSink`] — when something goes
//! wrong. For the robot that misbehaves in hour three.
//!
//! **Where it runs.** On the recorder's writer thread, never in its loop: the loop drains the
//! taps into the lock-free queue as it always does, the writer thread moves each entry into its
//! channel's ring (a copy into a slot allocated and touched at start: the resident memory is
//! the whole ring from the first second, so it does not grow over a run). A dump is written on
//! the writer thread too, **in slices** ([`FlightConfig::dump_slice`] entries between two
//! drains of the queue): the live recording and the rings go on while it is written, so a dump
//! never stops the writer long enough to fill the queue. It walks every ring oldest first, all
//! channels together by receive time, so it stays ahead of the overwriting as long as it is
//! faster than real time; an entry overwritten before it was written is counted (`lost` in the
//! file's metadata), never silently replaced by a newer one.
//!
//! **Triggers**, each written into the file's `tandem.flight` metadata with its time:
//! - `estop`: an e-stop request on the control channel;
//! - `dump`: `tandem dump` (control request `DUMP`);
//! - `watchdog-trip`: a process's status shows its watchdog trip count risen;
//! - `process-died`: a node of the deployment is dead (its process ended without removing its
//!   node: killed, crashed), found by listing the deployment's iceoryx2 nodes every 250 ms;
//! - `process-silent`: a process published status and then none for `silent_after` (stalled,
//!   or died).
//!
//! After a `STOPPING` request (`tandem up` at its end) trips, deaths and silences are the stop,
//! not faults: only `estop` and `dump` still trigger. A trigger is written `post_s` (default 2 s)
//! after it fired, so the file shows the reaction too (the safe states); triggers within that
//! time go into the same file. A trigger pending when the recorder stops is written then.

use crate::channels::{ChannelSpec, Entry, Payload, PayloadKind};
use crate::writer::{McapSink, SinkError};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tandem_ipc::{
    control_command, read_name, ControlRequest, GroundTruth, JointCommand, JointState, PlantTruth,
    Status, TaskPacket,
};

/// MCAP metadata record of a flight-recorder dump (`json`: [`DumpInfo`]).
pub const META_FLIGHT: &str = "tandem.flight";

/// Flight-recorder settings.
#[derive(Debug, Clone)]
pub struct FlightConfig {
    /// Where dumps go.
    pub dir: PathBuf,
    /// Seconds of every channel kept.
    pub window_s: f64,
    /// Seconds recorded after a trigger before the dump is written.
    pub post_s: f64,
    /// A process without status for this long is silent.
    pub silent_after_s: f64,
    /// Status records per second a process publishes (~10 Hz) and the most processes: sizes the
    /// status ring.
    pub status_hz: f64,
    pub max_processes: usize,
    /// Entries a dump writes between two drains of the queue.
    pub dump_slice: usize,
}

impl FlightConfig {
    pub fn new(dir: PathBuf, window_s: f64) -> Self {
        Self {
            dir,
            window_s,
            post_s: 2.0,
            silent_after_s: 1.0,
            status_hz: 12.0,
            max_processes: 16,
            dump_slice: 2048,
        }
    }
}

/// What fired a dump.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Trigger {
    /// `estop`, `dump`, `watchdog-trip`, `process-died`, `process-silent`.
    pub kind: &'static str,
    /// The process, or the request's reason.
    pub detail: String,
    /// Recorder clock, ns (the time base of the recording's stamps).
    pub at_ns: u64,
}

/// The `tandem.flight` metadata of a dump.
#[derive(Debug, Clone, Serialize)]
pub struct DumpInfo {
    pub triggers: Vec<Trigger>,
    pub window_s: f64,
    pub post_s: f64,
    /// Messages written, and the time span they cover (recorder clock, ns).
    pub messages: u64,
    pub first_ns: u64,
    pub last_ns: u64,
    /// Entries overwritten in their ring before the dump reached them (the dump was slower
    /// than real time).
    pub lost: u64,
    /// Wall-clock time from the dump's start to its end, s, and the slices it was written in
    /// (the live recording went on between them).
    pub write_s: f64,
    pub slices: u64,
}

/// One channel's slots, typed by its payload (a ring of `Entry` would size every slot by the
/// largest payload, the descriptor: about twice the memory).
enum Slots {
    State(Vec<JointState>),
    Command(Vec<JointCommand>),
    Truth(Vec<GroundTruth>),
    TruthVector(Vec<PlantTruth>),
    Task(Vec<TaskPacket>),
    Status(Vec<Status>),
    Control(Vec<ControlRequest>),
    /// Latched descriptors: only the newest is kept.
    Latched,
}

/// One channel's ring: `recv_ns[i]` and slot `i` belong together. Entries are numbered from 0
/// in the order they came; entry `a` lives in slot `a % capacity` until it is overwritten.
struct Ring {
    slots: Slots,
    recv_ns: Vec<u64>,
    /// Entries pushed so far (the next entry's number).
    total: u64,
    len: usize,
    latched: Option<Entry>,
    /// Entries of the wrong payload type (never seen: the channel list gives each its type).
    mismatched: u64,
}

impl Ring {
    fn new(kind: PayloadKind, cap: usize) -> Self {
        let slots = match kind {
            PayloadKind::State => Slots::State(vec![JointState::zeroed(); cap]),
            PayloadKind::Command => Slots::Command(vec![JointCommand::zeroed(); cap]),
            PayloadKind::Truth => Slots::Truth(vec![GroundTruth::zeroed(); cap]),
            PayloadKind::TruthVector => Slots::TruthVector(vec![PlantTruth::zeroed(); cap]),
            PayloadKind::Task => Slots::Task(vec![TaskPacket::zeroed(); cap]),
            PayloadKind::Status => Slots::Status(vec![Status::zeroed(); cap]),
            PayloadKind::Control => Slots::Control(vec![ControlRequest::zeroed(); cap]),
            PayloadKind::Descriptor => Slots::Latched,
        };
        let cap = if matches!(slots, Slots::Latched) {
            0
        } else {
            cap
        };
        Self {
            slots,
            recv_ns: vec![0; cap],
            total: 0,
            len: 0,
            latched: None,
            mismatched: 0,
        }
    }

    fn capacity(&self) -> usize {
        self.recv_ns.len()
    }

    fn bytes(&self) -> usize {
        let each = match &self.slots {
            Slots::State(_) => size_of::<JointState>(),
            Slots::Command(_) => size_of::<JointCommand>(),
            Slots::Truth(_) => size_of::<GroundTruth>(),
            Slots::TruthVector(_) => size_of::<PlantTruth>(),
            Slots::Task(_) => size_of::<TaskPacket>(),
            Slots::Status(_) => size_of::<Status>(),
            Slots::Control(_) => size_of::<ControlRequest>(),
            Slots::Latched => 0,
        };
        self.capacity() * (each + size_of::<u64>())
    }

    /// Copies `e` into the next slot (the oldest goes). No allocation.
    fn push(&mut self, e: &Entry) {
        let i = self.slot(self.total);
        match (&mut self.slots, &e.payload) {
            (Slots::Latched, _) => {
                self.latched = Some(*e);
                return;
            }
            (Slots::State(v), Payload::State(p)) => v[i] = *p,
            (Slots::Command(v), Payload::Command(p)) => v[i] = *p,
            (Slots::Truth(v), Payload::Truth(p)) => v[i] = *p,
            (Slots::TruthVector(v), Payload::TruthVector(p)) => v[i] = *p,
            (Slots::Task(v), Payload::Task(p)) => v[i] = *p,
            (Slots::Status(v), Payload::Status(p)) => v[i] = *p,
            (Slots::Control(v), Payload::Control(p)) => v[i] = *p,
            _ => {
                self.mismatched += 1;
                return;
            }
        }
        self.recv_ns[i] = e.recv_ns;
        self.total += 1;
        self.len = (self.len + 1).min(self.capacity());
    }

    fn slot(&self, a: u64) -> usize {
        (a % self.capacity().max(1) as u64) as usize
    }

    /// The number of the oldest entry held.
    fn oldest(&self) -> u64 {
        self.total - self.len as u64
    }

    /// The receive time of entry `a` (held: `oldest() <= a < total`).
    fn recv_of(&self, a: u64) -> u64 {
        self.recv_ns[self.slot(a)]
    }

    /// Entry `a` (held: `oldest() <= a < total`).
    fn get(&self, channel: u16, a: u64) -> Entry {
        let i = self.slot(a);
        let payload = match &self.slots {
            Slots::State(v) => Payload::State(v[i]),
            Slots::Command(v) => Payload::Command(v[i]),
            Slots::Truth(v) => Payload::Truth(v[i]),
            Slots::TruthVector(v) => Payload::TruthVector(v[i]),
            Slots::Task(v) => Payload::Task(v[i]),
            Slots::Status(v) => Payload::Status(v[i]),
            Slots::Control(v) => Payload::Control(v[i]),
            Slots::Latched => unreachable!("a latched channel has no slots"),
        };
        Entry {
            channel,
            recv_ns: self.recv_ns[i],
            payload,
        }
    }
}

/// What the flight recorder knows of one process (from its status).
struct Seen {
    name: String,
    trips: u64,
    last_ns: u64,
    silent: bool,
}

/// The flight recorder of one deployment.
pub struct Flight {
    cfg: FlightConfig,
    specs: Vec<ChannelSpec>,
    meta: BTreeMap<String, String>,
    /// The robots a dump's derived channels (`/tf`, …) draw, as a recording's.
    scene: crate::viz::Scene,
    deployment: String,
    rings: Vec<Ring>,
    seen: Vec<Seen>,
    /// Dead nodes already reported (name, pid).
    dead: Vec<(String, Option<i32>)>,
    stopping: bool,
    pending: Vec<Trigger>,
    /// Newest receive time seen, ns: the flight recorder's "now".
    now_ns: u64,
    next_node_check: Instant,
    /// The dump being written, slice by slice.
    job: Option<DumpJob>,
    /// Files written.
    pub dumps: Vec<PathBuf>,
    /// Dumps that could not be written (the reason is logged).
    pub dump_errors: u64,
}

/// Triggers kept for one dump.
const MAX_PENDING: usize = 64;

/// How often the deployment's nodes are listed for dead ones.
const NODE_CHECK: Duration = Duration::from_millis(250);

impl Flight {
    /// Allocates and touches every ring: `window_s + post_s` seconds at each channel's rate.
    pub fn new(
        cfg: FlightConfig,
        specs: &[ChannelSpec],
        meta: &BTreeMap<String, String>,
        deployment: &str,
        scene: crate::viz::Scene,
    ) -> Result<Self, SinkError> {
        if !(cfg.window_s.is_finite() && cfg.window_s >= 1.0) {
            return Err(SinkError(format!(
                "--flight-s = {}: at least 1 s",
                cfg.window_s
            )));
        }
        std::fs::create_dir_all(&cfg.dir)
            .map_err(|e| SinkError(format!("--flight-dir {}: {e}", cfg.dir.display())))?;
        let armed = armed_path(&cfg.dir, deployment);
        std::fs::write(&armed, std::process::id().to_string())
            .map_err(|e| SinkError(format!("--flight-dir: {}: {e}", armed.display())))?;
        let span = cfg.window_s + cfg.post_s;
        let rings = specs
            .iter()
            .map(|s| {
                let hz = match (s.payload, s.rate_hz) {
                    (PayloadKind::Status, _) => cfg.status_hz * cfg.max_processes as f64,
                    (_, Some(hz)) => hz,
                    // control requests: sporadic, a few per second at most
                    (_, None) => 8.0,
                };
                // 10 % for timer jitter and catch-up
                Ring::new(s.payload, (hz * span * 1.1).ceil() as usize + 16)
            })
            .collect();
        Ok(Self {
            cfg,
            specs: specs.to_vec(),
            meta: meta.clone(),
            scene,
            deployment: deployment.to_owned(),
            rings,
            seen: Vec::with_capacity(64),
            dead: Vec::new(),
            stopping: false,
            pending: Vec::with_capacity(MAX_PENDING),
            now_ns: 0,
            next_node_check: Instant::now() + NODE_CHECK,
            job: None,
            dumps: Vec::new(),
            dump_errors: 0,
        })
    }

    /// Bytes the rings hold.
    pub fn ring_bytes(&self) -> usize {
        self.rings.iter().map(Ring::bytes).sum()
    }

    fn fire(&mut self, kind: &'static str, detail: String) {
        // a storm of triggers (every process tripping at once) goes into one file
        if self.pending.len() < MAX_PENDING {
            tracing::warn!(kind, %detail, "flight recorder triggered");
            self.pending.push(Trigger {
                kind,
                detail,
                at_ns: self.now_ns,
            });
        }
    }

    /// One entry from the queue: into its channel's ring, and the triggers it carries.
    pub fn push(&mut self, e: &Entry) {
        let Some(ring) = self.rings.get_mut(e.channel as usize) else {
            return;
        };
        ring.push(e);
        self.now_ns = self.now_ns.max(e.recv_ns);
        match &e.payload {
            Payload::Control(c) if c.header.is_valid() => match c.command {
                control_command::ESTOP => self.fire("estop", read_name(&c.reason)),
                control_command::DUMP => self.fire("dump", read_name(&c.reason)),
                control_command::STOPPING => self.stopping = true,
                _ => {}
            },
            Payload::Status(s) if s.header.is_valid() => self.status(s, e.recv_ns),
            _ => {}
        }
    }

    fn status(&mut self, s: &Status, recv_ns: u64) {
        let name = read_name(&s.process);
        let i = match self.seen.iter().position(|p| p.name == name) {
            Some(i) => i,
            None => {
                self.seen.push(Seen {
                    name,
                    trips: s.watchdog_trips,
                    last_ns: recv_ns,
                    silent: false,
                });
                return;
            }
        };
        let p = &mut self.seen[i];
        p.last_ns = recv_ns;
        p.silent = false;
        // a restarted process counts from 0 again
        let rose = s.watchdog_trips > p.trips;
        p.trips = s.watchdog_trips;
        if rose && !self.stopping {
            let detail = format!("{} (trips {})", p.name, s.watchdog_trips);
            self.fire("watchdog-trip", detail);
        }
    }

    /// Between queue drains: dead nodes, silent processes, and a dump that is due.
    pub fn tick(&mut self) {
        if !self.stopping {
            let silent_ns = (self.cfg.silent_after_s * 1e9) as u64;
            let now = self.now_ns;
            let mut fired = Vec::new();
            for p in self.seen.iter_mut() {
                if !p.silent && now.saturating_sub(p.last_ns) > silent_ns {
                    p.silent = true;
                    fired.push(format!(
                        "{}: no status for {:.1} s",
                        p.name,
                        now.saturating_sub(p.last_ns) as f64 * 1e-9
                    ));
                }
            }
            for d in fired {
                self.fire("process-silent", d);
            }
            if Instant::now() >= self.next_node_check {
                self.next_node_check = Instant::now() + NODE_CHECK;
                for n in tandem_runtime::cleanup::dead_nodes(&self.deployment) {
                    let key = (n.name.clone(), n.pid);
                    if !self.dead.contains(&key) {
                        let pid = n.pid.map_or("?".into(), |p| p.to_string());
                        self.fire("process-died", format!("{} (pid {pid})", n.name));
                        self.dead.push(key);
                    }
                }
            }
        }
        if self.job.is_some() {
            self.step();
            return;
        }
        let due = self
            .pending
            .first()
            .is_some_and(|t| self.now_ns >= t.at_ns.saturating_add((self.cfg.post_s * 1e9) as u64));
        if due {
            self.start_dump();
            self.step();
        }
    }

    /// A dump is being written (the writer thread then drains without pausing).
    pub fn dumping(&self) -> bool {
        self.job.is_some()
    }

    /// Completes the dump being written and writes a pending trigger at once (the recorder is
    /// stopping), then disarms.
    pub fn finish(&mut self) {
        let _ = std::fs::remove_file(armed_path(&self.cfg.dir, &self.deployment));
        while self.job.is_some() {
            self.step();
        }
        if !self.pending.is_empty() {
            self.start_dump();
            while self.job.is_some() {
                self.step();
            }
        }
    }

    /// Opens the next dump's file for the pending triggers; the rings' present contents are
    /// what it will hold.
    fn start_dump(&mut self) {
        let triggers: Vec<Trigger> = self.pending.drain(..).collect();
        let path = self.next_path(triggers.first().map_or("dump", |t| t.kind));
        // written under a temporary name and renamed when complete: whoever watches the
        // directory never opens half a file
        let partial = path.with_extension("mcap.partial");
        let mut sink =
            match McapSink::create(&partial, &self.specs, &self.meta, None, self.scene.clone()) {
                Ok(s) => s,
                Err(e) => {
                    self.dump_errors += 1;
                    tracing::error!("flight recorder dump failed: {e}");
                    return;
                }
            };
        let mut messages = 0;
        for r in &self.rings {
            if let Some(e) = &r.latched {
                sink.write(e);
                messages += 1;
            }
        }
        self.job = Some(DumpJob {
            next: self.rings.iter().map(Ring::oldest).collect(),
            end: self.rings.iter().map(|r| r.total).collect(),
            triggers,
            path,
            partial,
            sink,
            messages,
            first_ns: u64::MAX,
            last_ns: 0,
            lost: 0,
            slices: 0,
            t0: Instant::now(),
        });
    }

    /// Writes the next slice of the dump, oldest entries first over all channels; closes the
    /// file when every ring is written.
    fn step(&mut self) {
        let Some(job) = &mut self.job else {
            return;
        };
        job.slices += 1;
        let mut budget = self.cfg.dump_slice.max(1);
        while budget > 0 {
            // the channel whose next entry is oldest (a few channels: a scan is cheapest)
            let mut pick: Option<(usize, u64)> = None;
            for (c, r) in self.rings.iter().enumerate() {
                // entries overwritten since the dump started are lost, not replaced
                if job.next[c] < r.oldest() {
                    job.lost += r.oldest().min(job.end[c]) - job.next[c];
                    job.next[c] = r.oldest().min(job.end[c]);
                }
                if job.next[c] < job.end[c] {
                    let t = r.recv_of(job.next[c]);
                    if pick.is_none_or(|(_, best)| t < best) {
                        pick = Some((c, t));
                    }
                }
            }
            let Some((c, t)) = pick else {
                break;
            };
            let e = self.rings[c].get(c as u16, job.next[c]);
            job.sink.write(&e);
            job.next[c] += 1;
            job.messages += 1;
            job.first_ns = job.first_ns.min(t);
            job.last_ns = job.last_ns.max(t);
            budget -= 1;
        }
        if budget == 0 {
            return;
        }
        let Some(job) = self.job.take() else {
            return;
        };
        let kind = job.triggers.first().map_or("dump", |t| t.kind);
        match job.close(&self.cfg) {
            Ok((path, info)) => {
                tracing::warn!(
                    file = %path.display(),
                    messages = info.messages,
                    lost = info.lost,
                    write_s = info.write_s,
                    slices = info.slices,
                    trigger = kind,
                    "flight recorder dump written"
                );
                self.dumps.push(path);
            }
            Err(e) => {
                self.dump_errors += 1;
                tracing::error!("flight recorder dump failed: {e}");
            }
        }
    }

    /// The path of the next dump: `<dir>/<deployment>-flight-<unix seconds>-<n>-<kind>.mcap`.
    fn next_path(&self, kind: &str) -> PathBuf {
        let unix = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        self.cfg.dir.join(format!(
            "{}-flight-{unix}-{:03}-{kind}.mcap",
            self.deployment,
            self.dumps.len() + self.dump_errors as usize + 1
        ))
    }
}

/// A dump being written: its file, and per ring the next entry to write and the end (the
/// ring's count when the dump started: what came later is not part of it).
struct DumpJob {
    triggers: Vec<Trigger>,
    path: PathBuf,
    partial: PathBuf,
    sink: McapSink,
    next: Vec<u64>,
    end: Vec<u64>,
    messages: u64,
    first_ns: u64,
    last_ns: u64,
    lost: u64,
    slices: u64,
    t0: Instant,
}

impl DumpJob {
    /// Writes the `tandem.flight` metadata, closes the file and gives it its final name.
    fn close(mut self, cfg: &FlightConfig) -> Result<(PathBuf, DumpInfo), SinkError> {
        let info = DumpInfo {
            triggers: self.triggers,
            window_s: cfg.window_s,
            post_s: cfg.post_s,
            messages: self.messages,
            first_ns: if self.last_ns == 0 { 0 } else { self.first_ns },
            last_ns: self.last_ns,
            lost: self.lost,
            write_s: self.t0.elapsed().as_secs_f64(),
            slices: self.slices,
        };
        let json = serde_json::to_string(&info).map_err(|e| SinkError(e.to_string()))?;
        self.sink
            .metadata(META_FLIGHT, BTreeMap::from([("json".to_owned(), json)]))?;
        self.sink.finish(&[], &[])?;
        std::fs::rename(&self.partial, &self.path)
            .map_err(|e| SinkError(format!("{}: {e}", self.path.display())))?;
        Ok((self.path, info))
    }
}

/// The file a flight recorder keeps in its directory while it is armed (it has subscribed to
/// every channel): `tandem up` waits for it before starting the others.
pub fn armed_path(dir: &Path, deployment: &str) -> PathBuf {
    dir.join(format!(".{deployment}.armed"))
}

/// The flight-recorder dumps in `dir`, oldest first.
pub fn dumps_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.extension().is_some_and(|x| x == "mcap")
                        && p.file_name()
                            .is_some_and(|n| n.to_string_lossy().contains("-flight-"))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_ipc::Header;
    use tandem_runtime::ports::ChannelKind;

    fn spec(topic: &str, payload: PayloadKind, rate_hz: Option<f64>) -> ChannelSpec {
        ChannelSpec {
            topic: topic.into(),
            payload,
            qos: ChannelKind::Stream,
            rate_hz,
        }
    }

    fn state(seq: u64, recv_ns: u64) -> Entry {
        let mut s = JointState::zeroed();
        s.header = Header::valid(seq, recv_ns, 1);
        s.q[0] = seq as f64;
        Entry {
            channel: 0,
            recv_ns,
            payload: Payload::State(s),
        }
    }

    #[test]
    fn a_ring_keeps_the_newest_entries_oldest_first() {
        let mut r = Ring::new(PayloadKind::State, 4);
        for i in 1..=6 {
            r.push(&state(i, i * 10));
        }
        assert_eq!(r.len, 4);
        assert_eq!((r.oldest(), r.total), (2, 6));
        let got: Vec<u64> = (2..6).map(|a| r.get(0, a).recv_ns).collect();
        assert_eq!(got, [30, 40, 50, 60]);
        // a payload of the wrong type is refused and counted
        let mut c = JointCommand::zeroed();
        c.header = Header::valid(1, 70, 1);
        r.push(&Entry {
            channel: 0,
            recv_ns: 70,
            payload: Payload::Command(c),
        });
        assert_eq!((r.mismatched, r.len), (1, 4));
    }

    fn status_entry(name: &str, trips: u64, recv_ns: u64) -> Entry {
        let mut s = Status::zeroed();
        s.header = Header::valid(1, recv_ns, 2);
        tandem_ipc::write_name(&mut s.process, name);
        s.watchdog_trips = trips;
        Entry {
            channel: 1,
            recv_ns,
            payload: Payload::Status(s),
        }
    }

    #[test]
    fn triggers_fire_on_trips_silence_and_requests_but_not_after_stopping() {
        let dir = std::env::temp_dir().join(format!("flight-unit-{}", std::process::id()));
        let specs = [
            spec("s", PayloadKind::State, Some(1000.0)),
            spec("status", PayloadKind::Status, None),
            spec("control", PayloadKind::Control, None),
        ];
        let mut cfg = FlightConfig::new(dir.clone(), 1.0);
        cfg.post_s = 0.5;
        let mut f = Flight::new(
            cfg,
            &specs,
            &BTreeMap::new(),
            "flight-unit",
            crate::viz::Scene::default(),
        )
        .unwrap();
        assert!(f.ring_bytes() > 1000 * size_of::<JointState>());
        let ms = 1_000_000u64;
        for i in 1..=2000u64 {
            f.push(&state(i, i * ms));
            if i % 100 == 0 {
                // a's trips rise at 1.5 s; b stops publishing at 1.0 s
                f.push(&status_entry("a", u64::from(i >= 1500), i * ms));
                if i <= 1000 {
                    f.push(&status_entry("b", 0, i * ms));
                }
            }
            f.tick();
        }
        // b silent at 2.0 s > 1 s after 1.0 s? not yet (exactly 1.0 s): one more tick later
        let kinds: Vec<&str> = f.pending.iter().map(|t| t.kind).collect();
        assert_eq!(f.dumps.len(), 1, "the trip at 1.5 s was dumped at 2.0 s");
        assert!(kinds.is_empty(), "{kinds:?}");
        f.push(&state(2001, 2001 * ms + 1));
        f.push(&state(2100, 2100 * ms));
        f.tick();
        assert_eq!(f.pending.len(), 1);
        assert_eq!(f.pending[0].kind, "process-silent");
        assert!(f.pending[0].detail.starts_with("b:"), "{:?}", f.pending);
        // after STOPPING, a trip does not fire; a dump request still does
        let mut c = ControlRequest::zeroed();
        c.header = Header::valid(1, 2100 * ms, 3);
        c.command = control_command::STOPPING;
        f.push(&Entry {
            channel: 2,
            recv_ns: 2100 * ms,
            payload: Payload::Control(c),
        });
        f.push(&status_entry("a", 2, 2100 * ms));
        assert_eq!(f.pending.len(), 1);
        c.command = control_command::DUMP;
        tandem_ipc::write_name(&mut c.reason, "by hand");
        f.push(&Entry {
            channel: 2,
            recv_ns: 2100 * ms,
            payload: Payload::Control(c),
        });
        assert_eq!(f.pending.last().map(|t| t.kind), Some("dump"));
        f.finish();
        assert_eq!(f.dumps.len(), 2);
        // the first dump: the last ~1.5 s of the state channel (1 s window + 0.5 s post)
        let bytes = std::fs::read(&f.dumps[0]).unwrap();
        let mut states = 0u64;
        let rec = crate::read::scan(&bytes, |t| t == "s", |_, _| states += 1).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        // 1000 Hz × (1 s + 0.5 s) × 1.1 + 16 slots, all filled by then
        assert_eq!(states, (1000.0f64 * 1.5 * 1.1).ceil() as u64 + 16);
        let meta = rec.flight.expect("tandem.flight metadata");
        assert!(meta.contains("watchdog-trip"), "{meta}");
        assert!(meta.contains("a (trips 1)"), "{meta}");
    }

    /// Pushes 1000 Hz states and ticks, a dump request at 1.6 s, until the dump is written;
    /// `per_tick` states per tick. Returns the dump's states (seq numbers) and its metadata.
    fn dump_while_recording(slice: usize, per_tick: u64, tag: &str) -> (Vec<u64>, String, u64) {
        let dir = std::env::temp_dir().join(format!("flight-{tag}-{}", std::process::id()));
        let specs = [
            spec("s", PayloadKind::State, Some(1000.0)),
            spec("control", PayloadKind::Control, None),
        ];
        let mut cfg = FlightConfig::new(dir.clone(), 1.0);
        cfg.post_s = 0.0;
        cfg.dump_slice = slice;
        let mut f = Flight::new(cfg, &specs, &BTreeMap::new(), tag, Default::default()).unwrap();
        let ms = 1_000_000u64;
        let cap = f.rings[0].capacity() as u64;
        let mut started_at = None;
        let mut i = 0u64;
        while f.dumps.is_empty() && i < 100_000 {
            for _ in 0..per_tick {
                i += 1;
                f.push(&state(i, i * ms));
            }
            if i == 1600 {
                let mut c = ControlRequest::zeroed();
                c.header = Header::valid(1, i * ms, 3);
                c.command = control_command::DUMP;
                f.push(&Entry {
                    channel: 1,
                    recv_ns: i * ms,
                    payload: Payload::Control(c),
                });
            }
            f.tick();
            if f.dumping() && started_at.is_none() {
                started_at = Some(i);
            }
        }
        let started_at = started_at.expect("the dump started");
        assert!(started_at - 1600 < per_tick + 1, "due at once (post 0 s)");
        let bytes = std::fs::read(&f.dumps[0]).unwrap();
        let mut seqs = Vec::new();
        let rec = crate::read::scan(
            &bytes,
            |t| t == "s",
            |_, m| seqs.push(m.value["header"]["seq"].as_u64().unwrap()),
        )
        .unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(f.dump_errors == 0);
        // what the ring held when the dump started: the last `cap` states up to then
        assert!(started_at > cap);
        (
            seqs,
            rec.flight.expect("tandem.flight metadata"),
            started_at - cap + 1,
        )
    }

    #[test]
    fn a_dump_written_in_slices_holds_the_window_at_its_start_while_recording_goes_on() {
        // 64 entries a slice, 10 new ones a tick: faster than real time, nothing lost
        let (seqs, meta, first) = dump_while_recording(64, 10, "slices");
        let cap = seqs.len() as u64;
        assert_eq!(cap, (1000.0f64 * 1.0 * 1.1).ceil() as u64 + 16, "{meta}");
        let want: Vec<u64> = (first..first + cap).collect();
        assert_eq!(
            seqs, want,
            "oldest first, none missing, none newer than the start"
        );
        assert!(meta.contains("\"lost\":0"), "{meta}");
        assert!(
            !meta.contains("\"slices\":1,"),
            "written in several slices: {meta}"
        );
    }

    #[test]
    fn a_dump_slower_than_real_time_counts_what_was_overwritten() {
        // 4 entries a slice, 10 new ones a tick: the overwriting overtakes the dump
        let (seqs, meta, first) = dump_while_recording(4, 10, "slow");
        let v: serde_json::Value = serde_json::from_str(&meta).unwrap();
        let lost = v["lost"].as_u64().unwrap();
        assert!(lost > 0, "{meta}");
        let cap = (1000.0f64 * 1.0 * 1.1).ceil() as u64 + 16;
        assert_eq!(seqs.len() as u64 + lost, cap, "{meta}");
        // what was written is in order and from the window at the start
        assert!(seqs.windows(2).all(|w| w[0] < w[1]));
        assert!(seqs[0] >= first && *seqs.last().unwrap() < first + cap);
    }
}
