//! `tandem soak --chaos`: faults injected at seeded random times into a running soak, and the
//! judgement of each: detected, safe state reached, recovered.
//!
//! **Schedule.** The first fault comes [`FIRST_FAULT_S`] after the start (once the whole
//! deployment is active), the next ones after exponentially distributed gaps of mean
//! `--chaos-interval` (at least [`MIN_GAP_S`]), counted from the previous fault's recovery; none
//! starts later than [`END_QUIET_S`] before the end, so every fault has recovered before `up`
//! stops the processes. Kinds come in rounds of three, shuffled (a short soak sees every kind):
//!
//! - **kill**: SIGKILL of a process, restarted with its same command line after a down time
//!   drawn from [`KILL_DOWN_S`] (as systemd's `Restart=` would);
//! - **stall**: SIGSTOP, SIGCONT after a stall drawn from [`STALL_S`], which is longer than every
//!   watchdog timeout of the deployment, so the stall is a detected fault;
//! - **relay-profile**: a relay profile switch over the relay's control channel (`tandem relay
//!   set`) on every link, held for [`RELAY_HOLD_S`], then back to the file's profile by a SIGHUP of
//!   the relay (it re-reads its `[relay]` table): `slow` (each link's delay + [`SLOW_EXTRA_MS`],
//!   within the sites' teleop timeout: the link must stay up and the receiving sites see the
//!   packet age rise) or `outage` (loss 1: the sites must detect the teleop loss and decouple).
//!
//! Targets are every process but the recorder (killing it loses the recording: the soak judges
//! the recording, so the recorder is never a target). Everything is drawn from `--seed`.
//!
//! **Judgement**, from what the processes publish, seen by an iceoryx2 node of the soak ([`Watch`]):
//! the sites' status records (law lifecycle and SAFE_STATE, teleop up, newest packet age), and
//! the devices' and plants' state streams (SAFE_STATE flag, every sample, stamped). Per victim:
//!
//! | victim | detected by | safe state |
//! |---|---|---|
//! | shim of a device at site S | `tandemd-S` (law safe) | S's other devices and plants SAFE_STATE (else S's law safe) |
//! | plant at S | `tandemd-S` (law safe), the sites linked to S (teleop down) | S's devices and other plants SAFE_STATE (else S's law safe) |
//! | relay | every site with an incoming link (teleop down) | the same |
//! | `tandemd-S` | S's devices and plants (their command watchdogs: SAFE_STATE), the linked sites (teleop down) | S's devices and plants SAFE_STATE |
//! | relay `slow` | the receiving sites (packet age above base + [`SLOW_EXTRA_MS`]/2) | none required |
//! | relay `outage` | the receiving sites (teleop down) | the same |
//!
//! Recovered: after the restore (restart, SIGCONT, profile back), every site's law active and
//! not safe, every linked site's teleop up (a `slow` switch: packet age back below the
//! threshold), every device's and plant's newest sample not SAFE_STATE. A fault not detected
//! by every detector while it lasts, or not recovered within [`RECOVER_BOUND_S`], fails the
//! soak. Times are from stamps (`CLOCK_MONOTONIC`): a state sample's stamp is the cycle's; a
//! status record comes at ~10 Hz, so a detection seen there is up to 100 ms late.
//!
//! **Resume torque ratio** per fault: for each device whose command stream went safe (a
//! `SAFE_STATE` command, or a silence > [`GAP_NS`]) and resumed, max |τᵢ|/τ_max,i over the first
//! [`RESUME_COMMANDS`] commands after it (the shims' safe hold is zero torque: the shims' own
//! `resume_torque_ratio_max`, seen from outside). The plant's hold is not published, so a WMM
//! plant publishes the ratio of its latest resume in its status
//! ([`tandem_plant::process::STATUS_RESUME_RATIO`]) with its resume count; a change of the count
//! after the mark attributes that ratio to the fault. Above [`RESUME_TORQUE_BOUND`] a ratio
//! is a warning of the report, not a failure: a plant restarted in its initial pose while the
//! robot site's law kept its references resumes with saturated arm torques (seen: 1.35 of the
//! joint limit against the hold), which `tests/tests/all/faults.rs` does not see because it
//! kills the plant near its initial pose.

use crate::up::{Action, Injector};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tandem_ipc::{flags, lifecycle, read_name, DeviceDescriptor, JointCommand, JointState, Status};
use tandem_runtime::clock::monotonic_ns;
use tandem_runtime::ports::{drain, ChannelKind, Ports, Sub};
use tandem_runtime::DeploymentConfig;

/// Default `--seed`.
pub const DEFAULT_SEED: u64 = 1;
/// Default `--chaos-interval`: mean gap between faults, s.
pub const DEFAULT_INTERVAL_S: f64 = 20.0;
/// The first fault, s after the start.
pub const FIRST_FAULT_S: f64 = 10.0;
/// Shortest gap between a recovery and the next fault, s.
pub const MIN_GAP_S: f64 = 2.0;
/// No fault starts later than this before the end, s.
pub const END_QUIET_S: f64 = 12.0;
/// The soak's node of the deployment closes this long before the end, s (`up` then checks that
/// nothing of the deployment is left).
pub const CLOSE_BEFORE_END_S: f64 = 2.0;
/// Down time of a killed process before its restart, s (uniform).
pub const KILL_DOWN_S: (f64, f64) = (0.5, 2.0);
/// Stall length, s (uniform; the lower end is raised to 3× the largest watchdog timeout).
pub const STALL_S: (f64, f64) = (0.3, 1.5);
/// How long a switched relay profile holds, s (uniform).
pub const RELAY_HOLD_S: (f64, f64) = (1.0, 3.0);
/// `slow`: added to every link's delay, ms (well inside the sites' `teleop_margin_ms` of 50).
pub const SLOW_EXTRA_MS: f64 = 20.0;
/// A fault must have recovered this long after its restore, s.
pub const RECOVER_BOUND_S: f64 = 30.0;
/// Largest resume torque ratio |τ|/τ_max (as `tests/tests/all/faults.rs`).
pub const RESUME_TORQUE_BOUND: f64 = 0.25;
/// Commands after a resume whose torque is judged.
pub const RESUME_COMMANDS: u32 = 3;
/// How long the judge keeps watching after a recovery for the resume torques, s: longer than
/// a status period (100 ms), so the plant's record of its resume arrives.
pub const RESUME_WAIT_S: f64 = 0.15;
/// A command stream silent this long went safe (its shim's command timeout is 5 ms), ns.
pub const GAP_NS: u64 = 20_000_000;

/// What `--chaos` was given.
#[derive(Debug, Clone, Copy)]
pub struct ChaosOptions {
    pub seed: u64,
    /// Mean gap between faults, s.
    pub interval_s: f64,
}

impl ChaosOptions {
    /// Checks the values (the flags' names in the errors).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.interval_s.is_finite() && self.interval_s > 0.0) {
            return Err(format!(
                "--chaos-interval = {}: a positive number of seconds",
                self.interval_s
            ));
        }
        Ok(())
    }
}

/// The kinds of injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    Kill,
    Stall,
    RelayProfile,
}

impl FaultKind {
    pub fn label(self) -> &'static str {
        match self {
            Self::Kill => "kill",
            Self::Stall => "stall",
            Self::RelayProfile => "relay-profile",
        }
    }
}

/// One observer's first sight of a fault.
#[derive(Debug, Clone, Serialize)]
pub struct Detection {
    /// The process that showed it.
    pub by: String,
    /// What it showed (`law safe`, `teleop down`, `SAFE_STATE`, `packet age 71 ms`).
    pub what: String,
    /// After the injection, ms.
    pub after_ms: f64,
}

/// One row of the fault table.
#[derive(Debug, Clone, Serialize)]
pub struct FaultRow {
    pub index: usize,
    /// Injection time, s after the soak's start.
    pub t_s: f64,
    pub kind: FaultKind,
    pub target: String,
    /// Profile, pids, lengths.
    pub detail: String,
    /// How long the fault lasted before its restore, s.
    pub length_s: f64,
    /// Every expected detector saw it while it lasted.
    pub detected: bool,
    /// First detection after the injection, ms.
    pub detected_ms: Option<f64>,
    pub detections: Vec<Detection>,
    /// Detectors that did not see it.
    pub missed: Vec<String>,
    /// Whether a safe state is expected (not for a `slow` relay profile).
    pub safe_expected: bool,
    /// Every expected safe state reached, ms after the injection.
    pub safe_ms: Option<f64>,
    pub recovered: bool,
    /// After the restore, ms.
    pub recovered_ms: Option<f64>,
    /// Largest resume torque ratio over the devices that resumed (see the module doc).
    pub resume_torque_ratio: Option<f64>,
    /// Why this fault fails the soak.
    pub failure: Option<String>,
}

/// What the chaos part of a soak reports.
#[derive(Debug, Clone, Serialize)]
pub struct ChaosReport {
    pub seed: u64,
    pub interval_s: f64,
    pub faults: Vec<FaultRow>,
    pub injected: usize,
    pub detected: usize,
    pub recovered: usize,
    /// Per kind: injected.
    pub kills: usize,
    pub stalls: usize,
    pub relay_switches: usize,
    /// State samples and commands with a non-finite value, seen over the soak (every
    /// incarnation).
    pub non_finite_samples: u64,
    pub resume_torque_ratio_max: f64,
    pub failures: Vec<String>,
    /// Resume torque ratios above [`RESUME_TORQUE_BOUND`] (reported, not failures).
    pub warnings: Vec<String>,
}

/// SplitMix64: small, seeded, reproducible.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, (lo, hi): (f64, f64)) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// A planned fault.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub kind: FaultKind,
    /// Process name (`relay-profile`: `slow` or `outage`).
    pub target: String,
    /// Down time, stall or hold, s.
    pub length_s: f64,
    /// Gap before it, s.
    pub gap_s: f64,
}

/// The processes and topology faults are drawn over and judged on.
#[derive(Debug, Clone)]
pub struct Topology {
    /// Every process `up` starts but the recorder.
    pub targets: Vec<String>,
    /// Sites started: (name, has incoming links).
    pub sites: Vec<(String, bool)>,
    /// Devices: (name, site).
    pub devices: Vec<(String, String)>,
    /// Plants: (name, process name, site).
    pub plants: Vec<(String, String, String)>,
    /// Links: (name, from, to, configured delay ms).
    pub links: Vec<(String, String, String, f64)>,
    pub relay: bool,
    /// Largest watchdog timeout of the deployment, s.
    pub max_timeout_s: f64,
}

impl Topology {
    pub fn of(dep: &DeploymentConfig) -> Self {
        let plan = crate::lockstep::plan(dep);
        let started: Vec<String> = plan.iter().map(|p| p.name.clone()).collect();
        let sites = dep
            .sites
            .iter()
            .filter(|s| started.contains(&format!("tandemd-{}", s.name)))
            .map(|s| (s.name.clone(), dep.links_into(&s.name).next().is_some()))
            .collect();
        let links: Vec<(String, String, String, f64)> = dep
            .links
            .iter()
            .map(|l| {
                (
                    l.name.clone(),
                    l.from.clone(),
                    l.to.clone(),
                    dep.link_delay_ms(&l.name),
                )
            })
            .collect();
        let w = &dep.watchdog;
        let link_max = links.iter().map(|l| l.3).fold(0.0, f64::max) + w.teleop_margin_ms;
        let max_timeout_ms = [
            link_max,
            w.command_timeout_ms,
            w.device_timeout_ms,
            w.plant_timeout_ms,
        ]
        .into_iter()
        .fold(0.0, f64::max);
        Self {
            targets: started,
            sites,
            devices: dep
                .devices
                .iter()
                .map(|d| (d.name.clone(), d.site.clone()))
                .collect(),
            plants: dep
                .plants
                .iter()
                .map(|p| {
                    (
                        p.name.clone(),
                        dep.plant_process_name(&p.name),
                        p.site.clone(),
                    )
                })
                .collect(),
            relay: !dep.links.is_empty(),
            links,
            max_timeout_s: max_timeout_ms * 1e-3,
        }
    }
}

/// The fault sequence of a seed: kinds in shuffled rounds of three, targets uniform.
pub fn schedule(opts: &ChaosOptions, topo: &Topology, n: usize) -> Vec<Planned> {
    let mut rng = Rng::new(opts.seed);
    let mut kinds: Vec<FaultKind> = Vec::new();
    let mut out = Vec::new();
    let stall = (STALL_S.0.max(3.0 * topo.max_timeout_s), STALL_S.1);
    let stall = (stall.0, stall.1.max(stall.0));
    for i in 0..n {
        if kinds.is_empty() {
            kinds = vec![FaultKind::Kill, FaultKind::Stall];
            if topo.relay {
                kinds.push(FaultKind::RelayProfile);
            }
            // Fisher–Yates
            for k in (1..kinds.len()).rev() {
                kinds.swap(k, rng.below(k + 1));
            }
        }
        let kind = kinds.remove(0);
        let gap_s = if i == 0 {
            FIRST_FAULT_S
        } else {
            (-opts.interval_s * (1.0 - rng.unit()).ln()).max(MIN_GAP_S)
        };
        let (target, length_s) = match kind {
            FaultKind::Kill => (
                topo.targets[rng.below(topo.targets.len())].clone(),
                rng.range(KILL_DOWN_S),
            ),
            FaultKind::Stall => (
                topo.targets[rng.below(topo.targets.len())].clone(),
                rng.range(stall),
            ),
            FaultKind::RelayProfile => (
                ["slow", "outage"][rng.below(2)].to_string(),
                rng.range(RELAY_HOLD_S),
            ),
        };
        out.push(Planned {
            kind,
            target,
            length_s,
            gap_s,
        });
    }
    out
}

/// One watched state stream and its command stream.
struct Stream {
    name: String,
    /// The process whose state this is (shim or plant).
    process: String,
    state: Sub<JointState>,
    command: Option<Sub<JointCommand>>,
    descriptor: Option<Sub<DeviceDescriptor>>,
    torque_max: [f64; tandem_ipc::MAX_JOINTS],
    safe: bool,
    /// Newest sample's stamp at or after the mark, not SAFE_STATE.
    seen_active_since_mark: bool,
    first_safe_ns: Option<u64>,
    cmd_last_ns: u64,
    cmd_went_safe: bool,
    cmd_resume_left: u32,
    resume_ratio: Option<f64>,
    /// A plant's: the resume count and the sequence number of its latest status record (any
    /// time; a restarted plant counts from 0 again, so a change is a resume, not only a rise).
    status_resumes: Option<(f64, u64)>,
}

/// A site's status records since the mark: (stamp, law active and not safe, safe, teleop up,
/// newest packet age ms).
type SiteRecord = (u64, bool, bool, bool, f64);

/// The soak's view of the deployment: status records and state streams.
pub struct Watch {
    _ports: Ports,
    status: Sub<Status>,
    streams: Vec<Stream>,
    sites: Vec<(String, Vec<SiteRecord>)>,
    mark_ns: u64,
    pub non_finite: u64,
}

impl Watch {
    pub fn open(deployment: &str, topo: &Topology) -> Result<Self, tandem_runtime::Error> {
        let ports = Ports::open(deployment, &format!("tandem-chaos-{}", std::process::id()))?;
        let n = &ports.names;
        let status = ports.subscriber(&n.status()?, ChannelKind::Shared)?;
        let mut streams = Vec::new();
        for (d, _) in &topo.devices {
            streams.push(Stream::new(
                d.clone(),
                format!("tandem-shim-{d}"),
                ports.recorder_subscriber(&n.device_state(d)?, ChannelKind::State)?,
                Some(ports.recorder_subscriber(&n.device_command(d)?, ChannelKind::Command)?),
                Some(ports.subscriber(&n.device_descriptor(d)?, ChannelKind::Latched)?),
            ));
        }
        for (p, process, _) in &topo.plants {
            streams.push(Stream::new(
                p.clone(),
                process.clone(),
                ports.recorder_subscriber(&n.plant_state(p)?, ChannelKind::State)?,
                None,
                None,
            ));
        }
        Ok(Self {
            _ports: ports,
            status,
            streams,
            sites: topo
                .sites
                .iter()
                .map(|(s, _)| (s.clone(), Vec::new()))
                .collect(),
            mark_ns: 0,
            non_finite: 0,
        })
    }

    /// Forgets what was seen: observations count from now.
    pub fn mark(&mut self) -> u64 {
        self.poll();
        self.mark_ns = monotonic_ns();
        for (_, r) in &mut self.sites {
            r.clear();
        }
        for s in &mut self.streams {
            s.first_safe_ns = None;
            s.seen_active_since_mark = false;
            s.resume_ratio = None;
            s.cmd_went_safe = false;
            s.cmd_resume_left = 0;
        }
        self.mark_ns
    }

    pub fn poll(&mut self) {
        let mark = self.mark_ns;
        let mut bad = 0u64;
        for s in &mut self.streams {
            if let Some(d) = &s.descriptor {
                let tm = &mut s.torque_max;
                drain(d, |d| tm.copy_from_slice(&d.torque_max));
            }
            let (safe, first, active) = (
                &mut s.safe,
                &mut s.first_safe_ns,
                &mut s.seen_active_since_mark,
            );
            drain(&s.state, |x| {
                let n = (x.count as usize).min(tandem_ipc::MAX_JOINTS);
                if x.q[..n].iter().chain(&x.qd[..n]).any(|v| !v.is_finite()) {
                    bad += 1;
                }
                *safe = x.header.flags & flags::SAFE_STATE != 0;
                if x.header.stamp_ns >= mark {
                    if *safe {
                        first.get_or_insert(x.header.stamp_ns);
                        *active = false;
                    } else {
                        *active = true;
                    }
                }
            });
            if let Some(c) = &s.command {
                let tm = s.torque_max;
                let (last, went, left, ratio) = (
                    &mut s.cmd_last_ns,
                    &mut s.cmd_went_safe,
                    &mut s.cmd_resume_left,
                    &mut s.resume_ratio,
                );
                drain(c, |c| {
                    let n = (c.count as usize).min(tandem_ipc::MAX_JOINTS);
                    if c.torque[..n].iter().any(|v| !v.is_finite()) {
                        bad += 1;
                    }
                    let t = c.header.stamp_ns;
                    let gap = *last > 0 && t.saturating_sub(*last) > GAP_NS;
                    *last = t;
                    if t < mark {
                        return;
                    }
                    if c.header.flags & flags::SAFE_STATE != 0 {
                        *went = true;
                        *left = 0;
                        return;
                    }
                    if *went || gap {
                        *went = false;
                        *left = RESUME_COMMANDS;
                    }
                    if *left > 0 {
                        *left -= 1;
                        let r = (0..n)
                            .filter(|&i| tm[i] > 0.0)
                            .map(|i| c.torque[i].abs() / tm[i])
                            .fold(0.0, f64::max);
                        *ratio = Some(ratio.unwrap_or(0.0).max(r));
                    }
                });
            }
        }
        self.non_finite += bad;
        let (sites, streams) = (&mut self.sites, &mut self.streams);
        drain(&self.status, |s| {
            if !s.header.is_valid() {
                return;
            }
            let name = read_name(&s.process);
            // a WMM plant's resumes: the latest one's ratio, attributed to the fault under way
            if let Some(p) = streams
                .iter_mut()
                .find(|x| x.command.is_none() && x.process == name)
            {
                let n = s.extra[tandem_plant::process::STATUS_RESUMES];
                // a new incarnation (its status sequence starts again) counts from 0: its
                // first record with a resume is one, whatever the count
                let changed = p
                    .status_resumes
                    .is_some_and(|(prev, seq)| prev != n || s.header.seq < seq)
                    && n > 0.0;
                p.status_resumes = Some((n, s.header.seq));
                if changed && s.header.stamp_ns >= mark {
                    let r = s.extra[tandem_plant::process::STATUS_RESUME_RATIO];
                    p.resume_ratio = Some(p.resume_ratio.unwrap_or(0.0).max(r));
                }
                return;
            }
            if s.header.stamp_ns < mark {
                return;
            }
            let Some(site) = name.strip_prefix("tandemd-") else {
                return;
            };
            if let Some((_, r)) = sites.iter_mut().find(|(n, _)| n == site) {
                let safe = s.state_flags & flags::SAFE_STATE != 0;
                let active = s.lifecycle == lifecycle::ACTIVE && !safe;
                r.push((
                    s.header.stamp_ns,
                    active,
                    safe,
                    s.extra[0] == 1.0,
                    s.extra[1],
                ));
            }
        });
    }

    fn records(&self, site: &str) -> &[SiteRecord] {
        self.sites
            .iter()
            .find(|(n, _)| n == site)
            .map_or(&[], |(_, r)| r.as_slice())
    }

    /// First stamp since the mark at which `cond` held in `site`'s status.
    fn site_first(&self, site: &str, cond: impl Fn(&SiteRecord) -> bool) -> Option<u64> {
        self.records(site).iter().find(|r| cond(r)).map(|r| r.0)
    }

    fn site_latest(&self, site: &str) -> Option<&SiteRecord> {
        self.records(site).last()
    }

    fn stream(&self, name: &str) -> Option<&Stream> {
        self.streams.iter().find(|s| s.name == name)
    }

    /// The largest resume torque ratio seen since the mark.
    fn resume_ratio(&self) -> Option<f64> {
        self.streams
            .iter()
            .filter_map(|s| s.resume_ratio)
            .fold(None, |a, r| Some(a.unwrap_or(0.0_f64).max(r)))
    }
}

impl Stream {
    fn new(
        name: String,
        process: String,
        state: Sub<JointState>,
        command: Option<Sub<JointCommand>>,
        descriptor: Option<Sub<DeviceDescriptor>>,
    ) -> Self {
        Self {
            name,
            process,
            state,
            command,
            descriptor,
            torque_max: [0.0; tandem_ipc::MAX_JOINTS],
            safe: false,
            seen_active_since_mark: false,
            first_safe_ns: None,
            cmd_last_ns: 0,
            cmd_went_safe: false,
            cmd_resume_left: 0,
            resume_ratio: None,
            status_resumes: None,
        }
    }
}

/// One observation a fault must produce.
#[derive(Debug, Clone)]
enum Sign {
    /// `tandemd-<site>`'s law went safe.
    LawSafe(String),
    /// `tandemd-<site>`'s teleop link went down.
    TeleopDown(String),
    /// `tandemd-<site>`'s newest packet is older than this, ms.
    AgeAbove(String, f64),
    /// A device's or plant's state stream shows SAFE_STATE.
    StreamSafe(String),
}

impl Sign {
    fn who(&self, w: &Watch) -> String {
        match self {
            Self::LawSafe(s) | Self::TeleopDown(s) | Self::AgeAbove(s, _) => format!("tandemd-{s}"),
            Self::StreamSafe(n) => w.stream(n).map_or(n.clone(), |s| s.process.clone()),
        }
    }
    fn what(&self) -> String {
        match self {
            Self::LawSafe(_) => "law safe".into(),
            Self::TeleopDown(_) => "teleop down".into(),
            Self::AgeAbove(_, ms) => format!("packet age > {ms:.0} ms"),
            Self::StreamSafe(_) => "SAFE_STATE".into(),
        }
    }
    fn seen(&self, w: &Watch) -> Option<u64> {
        match self {
            Self::LawSafe(s) => w.site_first(s, |r| r.2),
            Self::TeleopDown(s) => w.site_first(s, |r| !r.3),
            Self::AgeAbove(s, ms) => w.site_first(s, |r| r.4 > *ms),
            Self::StreamSafe(n) => w.stream(n).and_then(|s| s.first_safe_ns),
        }
    }
}

/// What a fault must show: its detectors and its safe states.
#[derive(Debug, Clone, Default)]
struct Expect {
    detect: Vec<Sign>,
    safe: Vec<Sign>,
    /// Sites whose packet age must come back below a threshold to recover (`slow`).
    age_back: Vec<(String, f64)>,
}

fn site_of_process(p: &str) -> Option<&str> {
    p.strip_prefix("tandemd-")
}

/// The sites linked to `site` (receiving from it).
fn receivers<'a>(topo: &'a Topology, site: &'a str) -> impl Iterator<Item = &'a str> + 'a {
    topo.links
        .iter()
        .filter(move |l| l.1 == site)
        .map(|l| l.2.as_str())
}

/// Devices and plants served by `site`, but `except`.
fn outputs_of(topo: &Topology, site: &str, except: &str) -> Vec<String> {
    topo.devices
        .iter()
        .filter(|d| d.1 == site && d.0 != except)
        .map(|d| d.0.clone())
        .chain(
            topo.plants
                .iter()
                .filter(|p| p.2 == site && p.0 != except)
                .map(|p| p.0.clone()),
        )
        .collect()
}

fn expect(topo: &Topology, kind: FaultKind, target: &str) -> Expect {
    let mut e = Expect::default();
    if kind == FaultKind::RelayProfile {
        for (_, _, to, delay) in &topo.links {
            if !topo.sites.iter().any(|s| &s.0 == to) {
                continue;
            }
            if target == "slow" {
                let th = delay + SLOW_EXTRA_MS / 2.0;
                e.detect.push(Sign::AgeAbove(to.clone(), th));
                e.age_back.push((to.clone(), th));
            } else {
                e.detect.push(Sign::TeleopDown(to.clone()));
                e.safe.push(Sign::TeleopDown(to.clone()));
            }
        }
        return e;
    }
    if target == "tandem-relay" {
        for (s, linked) in &topo.sites {
            if *linked {
                e.detect.push(Sign::TeleopDown(s.clone()));
                e.safe.push(Sign::TeleopDown(s.clone()));
            }
        }
        return e;
    }
    if let Some(site) = site_of_process(target) {
        let outs = outputs_of(topo, site, "");
        for o in &outs {
            e.detect.push(Sign::StreamSafe(o.clone()));
            e.safe.push(Sign::StreamSafe(o.clone()));
        }
        for r in receivers(topo, site) {
            if topo.sites.iter().any(|s| s.0 == r) {
                e.detect.push(Sign::TeleopDown(r.to_string()));
            }
        }
        return e;
    }
    // a shim or a plant: its site's law goes safe and commands its other outputs safe
    let (own, site, plant) = match topo
        .devices
        .iter()
        .find(|d| format!("tandem-shim-{}", d.0) == target)
    {
        Some(d) => (d.0.clone(), d.1.clone(), false),
        None => match topo.plants.iter().find(|p| p.1 == target) {
            Some(p) => (p.0.clone(), p.2.clone(), true),
            None => return e,
        },
    };
    e.detect.push(Sign::LawSafe(site.clone()));
    if plant {
        for r in receivers(topo, &site) {
            if topo.sites.iter().any(|s| s.0 == r) {
                e.detect.push(Sign::TeleopDown(r.to_string()));
            }
        }
    }
    let outs = outputs_of(topo, &site, &own);
    if outs.is_empty() {
        e.safe.push(Sign::LawSafe(site));
    } else {
        e.safe.extend(outs.into_iter().map(Sign::StreamSafe));
    }
    e
}

/// The whole deployment is up: every site's law active, teleop up where linked, every device
/// and plant active since the mark; `age_back`: those sites' newest packet age below the bound.
fn all_up(w: &Watch, topo: &Topology, age_back: &[(String, f64)]) -> bool {
    topo.sites
        .iter()
        .all(|(s, linked)| w.site_latest(s).is_some_and(|r| r.1 && (!linked || r.3)))
        && w.streams
            .iter()
            .all(|s| s.seen_active_since_mark && !s.safe)
        && age_back
            .iter()
            .all(|(s, th)| w.site_latest(s).is_some_and(|r| r.4 < *th))
}

fn ms(from_ns: u64, to_ns: u64) -> f64 {
    to_ns.saturating_sub(from_ns) as f64 * 1e-6
}

/// Polls `w` for `secs` (or until `until` holds; then true), every 5 ms.
fn poll_for(w: &mut Watch, secs: f64, mut until: impl FnMut(&Watch) -> bool) -> bool {
    let t = Instant::now();
    loop {
        w.poll();
        if until(w) {
            return true;
        }
        if t.elapsed().as_secs_f64() >= secs {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Runs the chaos schedule on a running soak of `duration_s` started at `t0`; returns when the
/// last fault recovered, before the end. `stop` ends it early.
pub fn run(
    opts: &ChaosOptions,
    deployment: &str,
    topo: &Topology,
    injector: &Injector,
    t0: Instant,
    duration_s: f64,
    stop: &AtomicBool,
) -> ChaosReport {
    let mut rows: Vec<FaultRow> = Vec::new();
    let mut failures = Vec::new();
    let close_at = duration_s - CLOSE_BEFORE_END_S;
    let last_start = duration_s - END_QUIET_S;
    let elapsed = || t0.elapsed().as_secs_f64();
    let sleep_until = |t: f64| {
        while elapsed() < t && !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    // the processes open their services first
    sleep_until((FIRST_FAULT_S * 0.5).min(last_start));
    let plan = schedule(opts, topo, 100_000);
    let mut watch = if topo.targets.is_empty() || last_start <= FIRST_FAULT_S {
        None
    } else {
        match Watch::open(deployment, topo) {
            Ok(w) => Some(w),
            Err(e) => {
                failures.push(format!("chaos: cannot watch the deployment: {e}"));
                None
            }
        }
    };
    let mut next_t = 0.0;
    if let Some(w) = watch.as_mut() {
        for p in &plan {
            next_t += p.gap_s;
            sleep_until(next_t.min(last_start + 1.0));
            if stop.load(Ordering::Relaxed) || elapsed() > last_start {
                break;
            }
            // the deployment is up before each fault (bounded: a deployment that does not come
            // up is judged by the fault that follows)
            w.mark();
            let up = poll_for(w, RECOVER_BOUND_S.min(close_at - elapsed()), |w| {
                all_up(w, topo, &[])
            });
            if !up {
                failures.push(format!(
                    "chaos: the deployment was not fully up at {:.1} s, before fault {}",
                    elapsed(),
                    rows.len() + 1
                ));
                break;
            }
            let row = inject(
                w,
                topo,
                injector,
                deployment,
                p,
                rows.len() + 1,
                t0,
                close_at,
            );
            if let Some(f) = &row.failure {
                failures.push(format!(
                    "fault {} ({} {} at {:.1} s): {f}",
                    row.index,
                    row.kind.label(),
                    row.target,
                    row.t_s
                ));
            }
            next_t = elapsed();
            rows.push(row);
        }
    }
    let non_finite = watch.as_ref().map_or(0, |w| w.non_finite);
    drop(watch);
    let ratio_max = rows
        .iter()
        .filter_map(|r| r.resume_torque_ratio)
        .fold(0.0, f64::max);
    let warnings = rows
        .iter()
        .filter_map(|r| {
            let q = r.resume_torque_ratio.filter(|q| *q > RESUME_TORQUE_BOUND)?;
            Some(format!(
                "fault {} ({} {}): resume torque ratio {q:.3} > {RESUME_TORQUE_BOUND}",
                r.index,
                r.kind.label(),
                r.target
            ))
        })
        .collect();
    let count = |k: FaultKind| rows.iter().filter(|r| r.kind == k).count();
    ChaosReport {
        seed: opts.seed,
        interval_s: opts.interval_s,
        injected: rows.len(),
        detected: rows.iter().filter(|r| r.detected).count(),
        recovered: rows.iter().filter(|r| r.recovered).count(),
        kills: count(FaultKind::Kill),
        stalls: count(FaultKind::Stall),
        relay_switches: count(FaultKind::RelayProfile),
        faults: rows,
        non_finite_samples: non_finite,
        resume_torque_ratio_max: ratio_max,
        failures,
        warnings,
    }
}

/// Injects one fault, holds it, restores, and judges it.
#[allow(clippy::too_many_arguments)]
fn inject(
    w: &mut Watch,
    topo: &Topology,
    injector: &Injector,
    deployment: &str,
    p: &Planned,
    index: usize,
    t0: Instant,
    close_at: f64,
) -> FaultRow {
    let e = expect(topo, p.kind, &p.target);
    let mut row = FaultRow {
        index,
        t_s: t0.elapsed().as_secs_f64(),
        kind: p.kind,
        target: p.target.clone(),
        detail: String::new(),
        length_s: p.length_s,
        detected: false,
        detected_ms: None,
        detections: Vec::new(),
        missed: Vec::new(),
        safe_expected: !e.safe.is_empty(),
        safe_ms: None,
        recovered: false,
        recovered_ms: None,
        resume_torque_ratio: None,
        failure: None,
    };
    w.mark();
    // 1. inject
    let before_ns = monotonic_ns();
    let injected = match p.kind {
        FaultKind::Kill => injector.act(&p.target, Action::Kill),
        FaultKind::Stall => injector.act(&p.target, Action::Stop),
        FaultKind::RelayProfile => switch_relay(deployment, topo, &p.target).map(|d| {
            row.detail = d;
            // from the first link's change on
            crate::up::Injected {
                pid: 0,
                at_ns: before_ns,
            }
        }),
    };
    let at = match injected {
        Ok(i) => {
            if p.kind != FaultKind::RelayProfile {
                row.detail = format!("pid {}", i.pid);
            }
            i.at_ns
        }
        Err(err) => {
            row.failure = Some(format!("not injected: {err}"));
            return row;
        }
    };
    // 2. hold it, watching for the detections
    poll_for(w, p.length_s, |_| false);
    for s in &e.detect {
        match s.seen(w) {
            Some(t) => row.detections.push(Detection {
                by: s.who(w),
                what: s.what(),
                after_ms: ms(at, t),
            }),
            None => row.missed.push(format!("{} ({})", s.who(w), s.what())),
        }
    }
    row.detections
        .sort_by(|a, b| a.after_ms.total_cmp(&b.after_ms));
    row.detected = row.missed.is_empty() && !e.detect.is_empty();
    row.detected_ms = row.detections.first().map(|d| d.after_ms);
    let safe: Option<Vec<u64>> = e.safe.iter().map(|s| s.seen(w)).collect();
    row.safe_ms = safe
        .filter(|v| !v.is_empty())
        .and_then(|v| v.into_iter().max())
        .map(|t| ms(at, t));
    // 3. restore
    let restored = match p.kind {
        FaultKind::Kill => injector.act(&p.target, Action::Restart).map(|i| {
            row.detail = format!(
                "{}, down {:.2} s, restarted as pid {}",
                row.detail, p.length_s, i.pid
            );
        }),
        FaultKind::Stall => injector.act(&p.target, Action::Cont).map(|_| {
            row.detail = format!("{}, stopped {:.2} s", row.detail, p.length_s);
        }),
        FaultKind::RelayProfile => injector.act("tandem-relay", Action::Reload).map(|_| {
            row.detail = format!(
                "{} for {:.2} s, then the file's (SIGHUP)",
                row.detail, p.length_s
            );
        }),
    };
    if let Err(err) = restored {
        row.failure = Some(format!("not restored: {err}"));
        return row;
    }
    let restored_ns = w.mark();
    // 4. recovery
    let bound = RECOVER_BOUND_S
        .min(close_at - t0.elapsed().as_secs_f64())
        .max(0.0);
    let mut recovered_ns = None;
    poll_for(w, bound, |w| {
        if recovered_ns.is_none() && all_up(w, topo, &e.age_back) {
            recovered_ns = Some(monotonic_ns());
        }
        recovered_ns.is_some()
    });
    // the resume torques: the first commands after each resume (the ramp starts then), and the
    // plant's status record of its resume (published at 10 Hz)
    if recovered_ns.is_some() {
        poll_for(w, RESUME_WAIT_S, |_| false);
    }
    row.recovered = recovered_ns.is_some();
    row.recovered_ms = recovered_ns.map(|t| ms(restored_ns, t));
    row.resume_torque_ratio = w.resume_ratio();
    row.failure = if !row.detected {
        Some(if e.detect.is_empty() {
            "nothing expected to detect it".into()
        } else {
            format!("not detected by {}", row.missed.join(", "))
        })
    } else if row.safe_expected && row.safe_ms.is_none() {
        Some("the safe state was not reached".into())
    } else if !row.recovered {
        Some(format!("not recovered within {bound:.1} s of the restore"))
    } else {
        None
    };
    row
}

/// Switches every link of the relay to profile `slow` or `outage` over its control channel.
fn switch_relay(deployment: &str, topo: &Topology, profile: &str) -> Result<String, String> {
    let mut parts = Vec::new();
    for (name, _, _, delay) in &topo.links {
        let (d, loss) = match profile {
            "slow" => (Some(delay + SLOW_EXTRA_MS), None),
            _ => (None, Some(1.0)),
        };
        crate::control::relay_set(deployment, name, d, None, loss).map_err(|e| e.to_string())?;
        parts.push(match d {
            Some(d) => format!("{name} {d:.0} ms"),
            None => format!("{name} loss 1"),
        });
    }
    Ok(format!("{profile} ({})", parts.join(", ")))
}

/// The fault table as text.
pub fn render(r: &ChaosReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "chaos (seed {}, mean interval {:.0} s): {} faults injected ({} kills, {} stalls, {} relay switches), {} detected, {} recovered; non-finite samples {}; largest resume torque ratio {:.3} (bound {RESUME_TORQUE_BOUND})",
        r.seed,
        r.interval_s,
        r.injected,
        r.kills,
        r.stalls,
        r.relay_switches,
        r.detected,
        r.recovered,
        r.non_finite_samples,
        r.resume_torque_ratio_max
    );
    let _ = writeln!(
        s,
        "{:>3} {:>7} {:<13} {:<20} {:<34} {:>8} {:>9} {:>10} {:>7}  detail",
        "#",
        "t s",
        "kind",
        "target",
        "detected by (first)",
        "det ms",
        "safe ms",
        "recov ms",
        "τ ratio"
    );
    for f in &r.faults {
        let first = f.detections.first().map_or("-".to_string(), |d| {
            let more = f.detections.len() - 1;
            let mut t = format!("{} {}", d.by, d.what);
            if more > 0 {
                t.push_str(&format!(" +{more}"));
            }
            t
        });
        let opt = |v: Option<f64>, none: &str| v.map_or(none.to_string(), |v| format!("{v:.1}"));
        let _ = writeln!(
            s,
            "{:>3} {:>7.1} {:<13} {:<20} {:<34} {:>8} {:>9} {:>10} {:>7}  {}{}",
            f.index,
            f.t_s,
            f.kind.label(),
            f.target,
            first,
            opt(f.detected_ms, "NO"),
            if f.safe_expected {
                opt(f.safe_ms, "NO")
            } else {
                "n/a".into()
            },
            opt(f.recovered_ms, "NO"),
            f.resume_torque_ratio
                .map_or("-".into(), |r| format!("{r:.3}")),
            f.detail,
            f.failure
                .as_ref()
                .map_or(String::new(), |e| format!(" — FAIL: {e}"))
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topo() -> Topology {
        let dep = DeploymentConfig::from_toml(crate::DEFAULT_DEPLOYMENT).unwrap();
        Topology::of(&dep)
    }

    #[test]
    fn a_seed_gives_one_schedule_and_every_round_has_every_kind() {
        let t = topo();
        let o = ChaosOptions {
            seed: 7,
            interval_s: 5.0,
        };
        let a = schedule(&o, &t, 9);
        assert_eq!(a, schedule(&o, &t, 9));
        assert_ne!(a, schedule(&ChaosOptions { seed: 8, ..o }, &t, 9));
        for round in a.chunks(3) {
            for k in [FaultKind::Kill, FaultKind::Stall, FaultKind::RelayProfile] {
                assert!(round.iter().any(|p| p.kind == k), "{round:?}");
            }
        }
        assert_eq!(a[0].gap_s, FIRST_FAULT_S);
        assert!(a.iter().all(|p| p.gap_s >= MIN_GAP_S));
        assert!(!t.targets.contains(&"tandem-record".to_string()));
        // stalls outlast every watchdog timeout (the teleop one: 70 + 50 ms)
        assert!(a
            .iter()
            .filter(|p| p.kind == FaultKind::Stall)
            .all(|p| p.length_s >= 3.0 * 0.120 - 1e-9));
    }

    #[test]
    fn every_process_kind_has_detectors_and_a_safe_state() {
        let t = topo();
        for target in &t.targets {
            for k in [FaultKind::Kill, FaultKind::Stall] {
                let e = expect(&t, k, target);
                assert!(!e.detect.is_empty(), "{target}");
                assert!(!e.safe.is_empty(), "{target}");
            }
        }
        let s = expect(&t, FaultKind::RelayProfile, "slow");
        assert_eq!(s.detect.len(), 2);
        assert!(s.safe.is_empty());
        let o = expect(&t, FaultKind::RelayProfile, "outage");
        assert_eq!(o.safe.len(), 2);
        // a shim lost: its site's law, and the other device goes safe
        let e = expect(&t, FaultKind::Kill, "tandem-shim-phantom");
        assert!(matches!(&e.detect[0], Sign::LawSafe(s) if s == "local"));
        assert!(matches!(&e.safe[0], Sign::StreamSafe(s) if s == "quanser"));
    }

    #[test]
    fn a_bad_interval_names_the_flag() {
        let e = ChaosOptions {
            seed: 1,
            interval_s: 0.0,
        }
        .validate()
        .unwrap_err();
        assert!(e.contains("--chaos-interval"), "{e}");
    }
}
