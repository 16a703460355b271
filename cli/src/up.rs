//! `tandem up`: start a whole deployment from one file (both `tandemd` sites, the relay, the
//! plant and one shim per device), supervise it, stop it cleanly on Ctrl-C/SIGTERM or after
//! `--duration`, and summarise what every process reported.
//!
//! Start order: plant, shims, relay, robot site, operator site (only with devices: the
//! trajectory-tracking scenarios have none). Stop order: operator site, robot
//! site (devices and plant then see their command streams end and enter their safe states),
//! relay, shims, plant; each gets SIGTERM and `STOP_GRACE` to exit before SIGKILL. A process that
//! exits on its own during the run fails the run and stops the others.
//!
//! Injected faults (`tandem soak --chaos`, [`Injector`]): the supervisor kills, stops, continues,
//! reloads or restarts a named process on request, between two polls of its loop. A process killed
//! on request is not an early exit; it stays down until restarted with its same command line (as
//! systemd's `Restart=` would). A process still down at the stop fails the run.

use crate::lockstep::{LockstepReport, Stepped};
use crate::summary::Summary;
use serde::Serialize;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use tandem_runtime::DeploymentConfig;

/// Time a process gets between SIGTERM and SIGKILL.
pub const STOP_GRACE: Duration = Duration::from_secs(5);

/// Options of one `up` run.
#[derive(Debug, Clone, Default)]
pub struct UpOptions {
    /// Deployment file; `None` uses the embedded default.
    pub config: Option<PathBuf>,
    /// Run for this long, then stop; `None` runs until SIGINT/SIGTERM.
    pub duration_s: Option<f64>,
    /// Override the deployment name (isolates parallel runs).
    pub name: Option<String>,
    /// Where the process binaries live; default: next to the running executable.
    pub bin_dir: Option<PathBuf>,
    /// Override the deployment's `clock` (`wall` or `stepped`).
    pub clock: Option<String>,
    /// Record every channel to this MCAP file (`tandem-record`, started first, stopped last).
    pub record: Option<PathBuf>,
    /// With `record`: start a new file every this many seconds (`tandem-record --split-s`).
    pub record_split_s: Option<f64>,
    /// Run the flight recorder (`tandem-record --flight-dir`): dumps go to this directory.
    pub flight: Option<PathBuf>,
    /// Faults to inject while the deployment runs (wall clock only).
    pub injections: Option<Injections>,
    /// Run every process as a task of this one ([`crate::hosted`]; stepped clock only).
    pub single_process: bool,
    /// Start only this host's share of a `[[host]]` file ([`crate::lockstep::plan_on`]).
    pub host: Option<String>,
}

/// What an [`Injector`] asks the supervisor to do to one process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    /// SIGKILL and reap it; it stays down until [`Action::Restart`].
    Kill,
    /// Start it again with its same command line (after [`Action::Kill`]).
    Restart,
    /// SIGSTOP.
    Stop,
    /// SIGCONT.
    Cont,
    /// SIGHUP: it re-reads its file (the relay: its `[relay]` table).
    Reload,
}

/// What the supervisor did: the pid acted on (the new one after a restart) and when
/// (`CLOCK_MONOTONIC`, ns, the clock of every sample stamp).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Injected {
    pub pid: i32,
    pub at_ns: u64,
}

struct Request {
    process: String,
    action: Action,
    reply: mpsc::Sender<Result<Injected, String>>,
}

/// The supervisor's end of an injection channel (in [`UpOptions::injections`]).
#[derive(Clone)]
pub struct Injections(Arc<Mutex<mpsc::Receiver<Request>>>);

impl std::fmt::Debug for Injections {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Injections")
    }
}

/// The injecting end: asks the supervisor of a running `up` to act on a process.
#[derive(Clone)]
pub struct Injector(mpsc::Sender<Request>);

/// A connected pair: the [`Injector`] for the chaos thread, [`Injections`] for [`UpOptions`].
pub fn injection_channel() -> (Injector, Injections) {
    let (tx, rx) = mpsc::channel();
    (Injector(tx), Injections(Arc::new(Mutex::new(rx))))
}

/// How long an [`Injector`] waits for the supervisor's answer.
const INJECT_ANSWER: Duration = Duration::from_secs(10);

impl Injector {
    /// Asks for `action` on `process` (its `up` name, e.g. `tandemd-local`) and waits until done.
    pub fn act(&self, process: &str, action: Action) -> Result<Injected, String> {
        let (reply, rx) = mpsc::channel();
        self.0
            .send(Request {
                process: process.to_owned(),
                action,
                reply,
            })
            .map_err(|_| "the deployment is not running".to_string())?;
        rx.recv_timeout(INJECT_ANSWER)
            .map_err(|_| format!("{action:?} {process}: no answer from the supervisor"))?
    }
}

/// One supervised process in the report.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessReport {
    pub name: String,
    pub exit_code: Option<i32>,
    /// Ended by SIGKILL after not stopping within the grace time.
    pub killed: bool,
    /// Exited before it was asked to stop.
    pub exited_early: bool,
    /// Restarts after an injected kill (the summary is the last incarnation's).
    pub restarts: u32,
    pub summary: Option<Summary>,
}

/// Configured and measured delay of one relay direction.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct DirectionReport {
    pub configured_ms: f64,
    pub measured_p50_ms: f64,
    pub measured_p99_ms: f64,
    pub delivered: u64,
}

/// One link's delay figures.
#[derive(Debug, Clone, Serialize)]
pub struct LinkReport {
    pub name: String,
    pub from: String,
    pub to: String,
    pub delay: Option<DirectionReport>,
}

/// What `tandem up` prints.
#[derive(Debug, Clone, Serialize)]
pub struct UpReport {
    pub deployment: String,
    pub duration_s: f64,
    pub processes: Vec<ProcessReport>,
    /// Every link's configured and measured delay, in file order.
    pub links: Vec<LinkReport>,
    /// Links `t1` / `t2` (the two-site layout), for the soak's accuracy figures.
    pub relay_t1: Option<DirectionReport>,
    pub relay_t2: Option<DirectionReport>,
    /// iceoryx2 files of this deployment still present after every process exited.
    pub leftover_resources: Vec<String>,
    /// The MCAP file written with `--record`.
    pub recording: Option<String>,
    /// The stepped run (`clock = "stepped"`): ticks, simulated and wall time, failure.
    pub lockstep: Option<crate::lockstep::LockstepReport>,
    /// What the task came to, one line per task, by each site's scheme.
    pub outcome: Vec<crate::outcome::OutcomeLine>,
    /// The seed-000 task errors measured live (a seed-000 deployment with an operator site).
    pub seed000_errors: Option<crate::outcome::Seed000Errors>,
    /// Every process exited 0 with a summary, none early, none killed.
    pub ok: bool,
}

struct Proc {
    name: String,
    bin: PathBuf,
    args: Vec<String>,
    child: Child,
    /// Killed on request and not restarted yet.
    down: bool,
    /// Stopped (SIGSTOP) on request and not continued yet.
    stopped: bool,
    restarts: u32,
    summary: Arc<Mutex<Option<Summary>>>,
    reader: Option<std::thread::JoinHandle<()>>,
    exit_code: Option<i32>,
    exited: bool,
    killed: bool,
    exited_early: bool,
}

fn bin_dir(opts: &UpOptions) -> Result<PathBuf, String> {
    if let Some(d) = &opts.bin_dir {
        return Ok(d.clone());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate tandem: {e}"))?;
    let dir = exe
        .parent()
        .ok_or("cannot locate the binaries' directory")?;
    // test binaries live in target/<profile>/deps
    let dir = match dir.parent() {
        Some(p) if dir.ends_with("deps") => p.to_path_buf(),
        _ => dir.to_path_buf(),
    };
    // `cargo run --bin tandem -- up` builds only `tandem`: build the process binaries next to it
    let missing = PROCESS_BINARIES.iter().any(|b| !dir.join(b).exists());
    if missing {
        if let Ok(cargo) = std::env::var("CARGO") {
            let mut cmd = Command::new(cargo);
            cmd.args(["build", "--workspace", "--bins"])
                .current_dir(env!("CARGO_MANIFEST_DIR"));
            if dir.ends_with("release") {
                cmd.arg("--release");
            }
            let ok = cmd.status().map(|s| s.success()).unwrap_or(false);
            if !ok {
                return Err("building the process binaries failed".into());
            }
        } else {
            return Err(format!(
                "process binaries missing in {}: run `cargo build --workspace --bins` first",
                dir.display()
            ));
        }
    }
    Ok(dir)
}

/// The binaries `up` starts.
pub const PROCESS_BINARIES: [&str; 5] = [
    "tandem-plant",
    "tandem-shim",
    "tandem-relay",
    "tandemd",
    "tandem-record",
];

fn spawn(bin: &Path, name: &str, args: &[&str]) -> Result<Proc, String> {
    let owned: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    let mut child = Command::new(bin)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("cannot start {} ({}): {e}", name, bin.display()))?;
    let summary = Arc::new(Mutex::new(None));
    let out = child.stdout.take();
    let slot = Arc::clone(&summary);
    let kind = bin
        .file_name()
        .map(|b| b.to_string_lossy().into_owned())
        .unwrap_or_default();
    let reader = out.map(|o| {
        std::thread::spawn(move || {
            for line in BufReader::new(o).lines().map_while(Result::ok) {
                if let Some(s) = Summary::parse_line(&kind, &line) {
                    if let Ok(mut g) = slot.lock() {
                        *g = Some(s);
                    }
                }
            }
        })
    });
    Ok(Proc {
        name: name.to_owned(),
        bin: bin.to_path_buf(),
        args: owned,
        child,
        down: false,
        stopped: false,
        restarts: 0,
        summary,
        reader,
        exit_code: None,
        exited: false,
        killed: false,
        exited_early: false,
    })
}

fn signal(p: &Proc, sig: i32) {
    if let Ok(pid) = i32::try_from(p.child.id()) {
        // SAFETY: sending a signal to our own child's pid.
        unsafe { libc::kill(pid, sig) };
    }
}

fn poll_exit(p: &mut Proc) -> bool {
    if p.exited {
        return true;
    }
    if let Ok(Some(status)) = p.child.try_wait() {
        p.exited = true;
        p.exit_code = status.code();
    }
    p.exited
}

fn stop_process(p: &mut Proc) {
    if poll_exit(p) {
        return;
    }
    if p.stopped {
        signal(p, libc::SIGCONT);
        p.stopped = false;
    }
    signal(p, libc::SIGTERM);
    let t = Instant::now();
    while t.elapsed() < STOP_GRACE {
        if poll_exit(p) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    signal(p, libc::SIGKILL);
    p.killed = true;
    if let Ok(status) = p.child.wait() {
        p.exited = true;
        p.exit_code = status.code();
    }
}

use tandem_runtime::cleanup::{leftover_resources, live_nodes, remove_global_segment};

/// Refuses to start a deployment whose processes already run (a second `up`, its services):
/// names them with their pids and suggests `--name`. State left behind by processes that died
/// is said, cleaned where it can be, and what is left is named with how to remove it.
fn not_running(deployment: &str) -> Result<(), String> {
    let live = live_nodes(deployment);
    if !live.is_empty() {
        let mut pids: Vec<i32> = live.iter().filter_map(|n| n.pid).collect();
        pids.dedup();
        let names: Vec<&str> = live.iter().map(|n| n.name.as_str()).collect();
        return Err(format!(
            "deployment {deployment} is already running: {} (pids {pids:?}); stop it first \
             (`systemctl stop 'tandem*'`, or Ctrl-C / `kill {}` for a `tandem up`), or start \
             this one under another name with `--name {deployment}-2`",
            names.join(", "),
            pids.iter()
                .map(i32::to_string)
                .collect::<Vec<_>>()
                .join(" ")
        ));
    }
    // nothing alive: the global segment iceoryx2 keeps goes; dead nodes' files are removed by
    // the first process that opens its ports
    remove_global_segment(deployment);
    let left = leftover_resources(deployment);
    if !left.is_empty() {
        eprintln!(
            "note: deployment {deployment}: {} file(s) left behind by processes that died \
             (removed as the new processes start; by hand: rm {})",
            left.len(),
            left.join(" ")
        );
    }
    Ok(())
}

fn direction(s: Option<&tandem_relay::summary::Summary>, link: &str) -> Option<DirectionReport> {
    let h = s?.extra.kind.link(link)?;
    Some(DirectionReport {
        configured_ms: h.configured_delay_ms,
        measured_p50_ms: h.measured_delay_ms.p50,
        measured_p99_ms: h.measured_delay_ms.p99,
        delivered: h.delivered,
    })
}

/// A private directory holding the files the embedded default deployment refers to by relative
/// path (its operator scripts, `scenarios/door-opening.toml`), so `tandem up` works from any
/// directory of a fresh machine. The caller removes it when done.
pub fn embedded_default_dir() -> Result<PathBuf, String> {
    let dir = std::env::temp_dir().join(format!("tandem-default-{}", std::process::id()));
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(&scenarios)
        .map_err(|e| format!("cannot create {}: {e}", scenarios.display()))?;
    let file = scenarios.join("door-opening.toml");
    std::fs::write(&file, crate::DEFAULT_SCENARIO)
        .map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    Ok(dir)
}

/// Loads the deployment (file or embedded default), applying the name and clock overrides.
pub fn load_deployment(
    opts: &UpOptions,
) -> Result<(String, DeploymentConfig), tandem_runtime::Error> {
    let text = match &opts.config {
        Some(p) => std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => crate::DEFAULT_DEPLOYMENT.to_owned(),
    };
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| format!("config: {}", e.message()))?;
    if let Some(n) = &opts.name {
        table.insert("name".into(), toml::Value::String(n.clone()));
    }
    if let Some(c) = &opts.clock {
        table.insert("clock".into(), toml::Value::String(c.clone()));
    }
    let text = toml::to_string(&table)?;
    let dep = DeploymentConfig::from_toml(&text).map_err(|e| format!("config: {e}"))?;
    Ok((text, dep))
}

/// Runs a deployment to completion; `stop` ends it early (wired to SIGINT/SIGTERM by the binary).
pub fn up(opts: &UpOptions, stop: &AtomicBool) -> Result<UpReport, String> {
    let (text, dep) = load_deployment(opts)?;
    // children read the deployment from a file; relative paths resolve from the original's dir
    let dir = match &opts.config {
        Some(p) => p
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from(".")),
        None => embedded_default_dir()?,
    };
    crate::check::validate_sections(&dep, &dir)?;
    not_running(&dep.name)?;
    if opts.single_process
        && dep
            .clock_mode()
            .is_ok_and(|m| m != tandem_runtime::config::ClockMode::Stepped)
    {
        return Err(
            "--single-process runs the stepped clock only (--clock stepped, or \
             clock = \"stepped\" in the file)"
                .into(),
        );
    }
    if let Some(h) = &opts.host {
        check_host(&dep, h, opts.single_process)?;
        tandem_link::plan::LinkPlan::of(&dep, h, &dir)?;
    }
    let bins = if opts.single_process {
        PathBuf::new()
    } else {
        bin_dir(opts)?
    };
    let file = dir.join(format!(".tandem-{}-{}.toml", dep.name, std::process::id()));
    std::fs::write(&file, &text).map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    let cfg = file.display().to_string();
    let duration = opts.duration_s.or(dep.duration_s);
    let record = opts.record.as_deref().map(|p| record_path(p, &dep.name));
    let split = opts.record_split_s;
    if opts.injections.is_some()
        && dep
            .clock_mode()
            .is_ok_and(|m| m != tandem_runtime::config::ClockMode::Wall)
    {
        return Err(
            "--chaos: faults are injected on the wall clock only (clock = \"wall\")".into(),
        );
    }
    let rec = RecorderPlan {
        out: record.as_deref(),
        split_s: split,
        flight: opts.flight.as_deref(),
    };
    let result;
    let observer = if opts.single_process {
        if let Some(out) = rec.out {
            let _ = std::fs::remove_file(out);
        }
        let mut observer = crate::outcome::Observer::inline(&dep, &dir);
        let recorder = rec.runs().then(|| rec.args(&cfg));
        result = crate::hosted::run(&dep, &cfg, duration, stop, recorder, &mut || {
            observer.poll()
        })
        .map(|h| (h.processes, h.elapsed_s, Some(h.lockstep)));
        observer
    } else {
        let observer = crate::outcome::Observer::start(&dep, &dir);
        result = run_processes(
            &dep,
            &bins,
            &cfg,
            duration,
            stop,
            &rec,
            opts.injections.as_ref(),
            opts.host.as_deref(),
        )
        .map(|(procs, elapsed, lockstep)| (reports(procs), elapsed, lockstep));
        observer
    };
    let seed000 = observer.finish();
    let _ = std::fs::remove_file(&file);
    let cleanup = || {
        if opts.config.is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    };
    let (summaries, elapsed, lockstep) = result.inspect_err(|_| cleanup())?;
    let all: Vec<Option<&Summary>> = summaries.iter().map(|p| p.summary.as_ref()).collect();
    let outcome = crate::outcome::lines(&dep, &dir, &all, seed000.as_ref());
    cleanup();
    let relay = summaries
        .iter()
        .find(|p| p.name == "tandem-relay")
        .and_then(|p| p.summary.as_ref()?.relay());
    remove_global_segment(&dep.name);
    let leftover = leftover_resources(&dep.name);
    let ok = summaries
        .iter()
        .all(|p| p.exit_code == Some(0) && !p.killed && !p.exited_early && p.summary.is_some())
        && leftover.is_empty()
        && lockstep.as_ref().is_none_or(|l| l.error.is_none());
    Ok(UpReport {
        deployment: dep.name.clone(),
        duration_s: elapsed,
        links: dep
            .links
            .iter()
            .map(|l| LinkReport {
                name: l.name.clone(),
                from: l.from.clone(),
                to: l.to.clone(),
                delay: direction(relay, &l.name),
            })
            .collect(),
        relay_t1: direction(relay, "t1"),
        relay_t2: direction(relay, "t2"),
        processes: summaries,
        leftover_resources: leftover,
        lockstep,
        recording: record.map(|p| p.display().to_string()),
        outcome,
        seed000_errors: seed000,
        ok,
    })
}

/// What the output conditioning and the safe states did, per process: a site's non-finite and
/// clamped values and safe commands; a shim's and the plant's rejected and clamped commands and
/// safe-state entries (the plant: also its arm's joint-limit stops). A diverging gain set shows
/// here as clamps by the hundred thousand with no non-finite value.
fn safety_line(r: &UpReport) -> String {
    let mut parts = Vec::new();
    for p in &r.processes {
        let part = match p.summary.as_ref() {
            Some(Summary::Site(x)) => {
                let o = x.extra.kind.outputs;
                format!(
                    "{} {} non-finite, {} clamped, {} safe",
                    p.name, o.non_finite, o.clamped, o.sent_safe
                )
            }
            Some(Summary::Shim(x)) => {
                let c = x.extra.kind.shim.counters;
                format!(
                    "{} {} rejected, {} clamped, {} safe entries",
                    p.name, c.commands_rejected, c.torques_clamped, c.safe_entries
                )
            }
            Some(Summary::Plant(x)) => {
                let c = &x.extra.kind.plant;
                format!(
                    "{} {} rejected, {} clamped, {} safe entries, {} arm limit stops",
                    p.name, c.commands_rejected, c.commands_clamped, c.safe_entries, c.limit_hits
                )
            }
            _ => continue,
        };
        parts.push(part);
    }
    parts.join("; ")
}

/// `--host NAME`: a host of the file, on the wall clock, as separate processes.
fn check_host(dep: &DeploymentConfig, host: &str, single_process: bool) -> Result<(), String> {
    if dep.host(host).is_none() {
        return Err(if dep.hosts.is_empty() {
            format!("--host {host:?}: the file has no [[host]] entries (every site runs here)")
        } else {
            format!(
                "--host {host:?}: one of {:?}",
                dep.hosts
                    .iter()
                    .map(|h| h.name.as_str())
                    .collect::<Vec<_>>()
            )
        });
    }
    if single_process
        || dep
            .clock_mode()
            .is_ok_and(|m| m != tandem_runtime::config::ClockMode::Wall)
    {
        return Err(format!(
            "--host {host:?}: a host's share runs on the wall clock, as separate processes \
             (the hosts keep no common stepped clock)"
        ));
    }
    Ok(())
}

/// Each process's report, once its output is read to the end.
fn reports(mut procs: Vec<Proc>) -> Vec<ProcessReport> {
    procs
        .iter_mut()
        .map(|p| {
            if let Some(r) = p.reader.take() {
                let _ = r.join();
            }
            let summary = p.summary.lock().ok().and_then(|g| g.clone());
            ProcessReport {
                name: p.name.clone(),
                exit_code: p.exit_code,
                killed: p.killed,
                exited_early: p.exited_early,
                restarts: p.restarts,
                summary,
            }
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn run_processes(
    dep: &DeploymentConfig,
    bins: &Path,
    cfg: &str,
    duration_s: Option<f64>,
    stop: &AtomicBool,
    rec: &RecorderPlan,
    injections: Option<&Injections>,
    host: Option<&str>,
) -> Result<(Vec<Proc>, f64, Option<LockstepReport>), String> {
    let mut stepped = Stepped::open(dep, rec.runs())?;
    let mut procs: Vec<Proc> = Vec::new();
    let start_all = |procs: &mut Vec<Proc>, stepped: &mut Option<Stepped>| -> Result<(), String> {
        if rec.runs() {
            start_recorder(procs, bins, cfg, rec, &dep.name)?;
            joined(procs, stepped)?;
        }
        for x in crate::lockstep::plan_on(dep, host) {
            let mut args = vec!["--config", cfg];
            args.extend(x.args.iter().map(String::as_str));
            procs.push(spawn(&bins.join(x.bin), &x.name, &args)?);
            joined(procs, stepped)?;
        }
        Ok(())
    };
    let started = start_all(&mut procs, &mut stepped);
    let t0 = Instant::now();
    if let Err(e) = started {
        for p in procs.iter_mut().rev() {
            stop_process(p);
        }
        return Err(e);
    }
    // stepped: `up` drives the clock until the run's simulated duration is over
    let lockstep = stepped
        .as_mut()
        .map(|s| s.run(duration_s, stop, &mut || first_exit(&mut procs)));
    loop {
        if lockstep.is_some() || stop.load(Ordering::Relaxed) {
            break;
        }
        if duration_s.is_some_and(|d| t0.elapsed().as_secs_f64() >= d) {
            break;
        }
        if let Some(inj) = injections {
            serve_injections(&mut procs, inj);
        }
        let mut early = false;
        for p in procs.iter_mut() {
            if !p.down && poll_exit(p) && !p.exited_early {
                p.exited_early = true;
                early = true;
                tracing::error!(process = %p.name, code = ?p.exit_code, "exited during the run; stopping the deployment");
            }
        }
        if early {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let elapsed = t0.elapsed().as_secs_f64();
    if let Some(s) = &stepped {
        // the clock stopped them: the participants exit on their own
        let t = Instant::now();
        while t.elapsed() < STOP_GRACE
            && !procs
                .iter_mut()
                .filter(|p| s.is_participant(&p.name))
                .all(poll_exit)
        {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    if rec.flight.is_some() && stepped.is_none() {
        // the trips and silences of the stop that follows are no faults for the flight recorder
        if let Err(e) = crate::control::send(
            &dep.name,
            tandem_ipc::control_command::STOPPING,
            "tandem up stops",
        ) {
            tracing::warn!("cannot tell the flight recorder the stop: {e}");
        }
    }
    for p in procs.iter_mut().rev() {
        stop_process(p);
    }
    Ok((procs, elapsed, lockstep))
}

/// Carries out the pending injection requests.
fn serve_injections(procs: &mut [Proc], inj: &Injections) {
    let Ok(rx) = inj.0.lock() else { return };
    while let Ok(req) = rx.try_recv() {
        let result = inject(procs, &req.process, req.action);
        let _ = req.reply.send(result);
    }
}

fn inject(procs: &mut [Proc], name: &str, action: Action) -> Result<Injected, String> {
    let Some(p) = procs.iter_mut().find(|p| p.name == name) else {
        return Err(format!(
            "no process {name:?}; one of {:?}",
            procs.iter().map(|p| p.name.as_str()).collect::<Vec<_>>()
        ));
    };
    fn running(p: &mut Proc) -> bool {
        !p.down && !poll_exit(p)
    }
    // the fault starts with the signal (a kill's reaping and a restart's spawn come after)
    let at_ns = tandem_runtime::clock::monotonic_ns();
    match action {
        Action::Kill => {
            if !running(p) {
                return Err(format!("{name}: not running"));
            }
            signal(p, libc::SIGKILL);
            let _ = p.child.wait();
            p.exited = true;
            p.down = true;
            p.stopped = false;
            if let Some(r) = p.reader.take() {
                let _ = r.join();
            }
        }
        Action::Restart => {
            if !p.down {
                return Err(format!("{name}: not killed, nothing to restart"));
            }
            let args: Vec<&str> = p.args.iter().map(String::as_str).collect();
            let mut fresh = spawn(&p.bin, &p.name, &args)?;
            fresh.restarts = p.restarts + 1;
            *p = fresh;
        }
        Action::Stop | Action::Cont | Action::Reload => {
            if !running(p) {
                return Err(format!("{name}: not running"));
            }
            let sig = match action {
                Action::Stop => libc::SIGSTOP,
                Action::Cont => libc::SIGCONT,
                _ => libc::SIGHUP,
            };
            signal(p, sig);
            match action {
                Action::Stop => p.stopped = true,
                Action::Cont => p.stopped = false,
                _ => {}
            }
        }
    }
    Ok(Injected {
        pid: i32::try_from(p.child.id()).unwrap_or(-1),
        at_ns,
    })
}

/// Stepped runs: waits until the process just started joined the clock.
fn joined(procs: &mut [Proc], stepped: &mut Option<Stepped>) -> Result<(), String> {
    let Some(s) = stepped else { return Ok(()) };
    let name = procs.last().map(|p| p.name.clone()).unwrap_or_default();
    Ok(s.joined(&name, &mut || first_exit(procs))?)
}

/// Names the first process that exited unasked (and marks it so).
fn first_exit(procs: &mut [Proc]) -> Option<String> {
    for p in procs.iter_mut() {
        if poll_exit(p) && !p.exited_early {
            p.exited_early = true;
            return Some(format!(
                "{} exited during the run (code {:?})",
                p.name, p.exit_code
            ));
        }
    }
    None
}

/// The recording's path: `p`, or `<deployment>-<unix time>.mcap` in the working directory when
/// `--record` was given without a path (empty).
pub fn record_path(p: &Path, deployment: &str) -> PathBuf {
    if p.as_os_str().is_empty() {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        PathBuf::from(format!("{deployment}-{secs}.mcap"))
    } else {
        p.to_path_buf()
    }
}

/// How long `up` waits for the recorder to subscribe before starting the others.
const RECORDER_READY: Duration = Duration::from_secs(10);

/// Starts `tandem-record` and waits until it has subscribed to every channel (it creates the
/// file after), so the recording starts with the first sample of every process.
/// What `tandem-record` does in a run: record to `out`, run the flight recorder, or both.
struct RecorderPlan<'a> {
    out: Option<&'a Path>,
    split_s: Option<f64>,
    flight: Option<&'a Path>,
}

impl RecorderPlan<'_> {
    fn runs(&self) -> bool {
        self.out.is_some() || self.flight.is_some()
    }

    /// `tandem-record`'s arguments.
    fn args(&self, cfg: &str) -> Vec<String> {
        let mut args: Vec<String> = vec!["--config".into(), cfg.into()];
        if let Some(out) = self.out {
            args.extend(["--out".into(), out.display().to_string()]);
        }
        if let Some(s) = self.split_s {
            args.extend(["--split-s".into(), s.to_string()]);
        }
        if let Some(dir) = self.flight {
            args.extend(["--flight-dir".into(), dir.display().to_string()]);
        }
        args
    }
}

fn start_recorder(
    procs: &mut Vec<Proc>,
    bins: &Path,
    cfg: &str,
    rec: &RecorderPlan,
    deployment: &str,
) -> Result<(), String> {
    // what the recorder writes once it has subscribed to every channel
    let ready = match (rec.out, rec.flight) {
        (Some(out), _) => {
            let _ = std::fs::remove_file(out);
            out.to_path_buf()
        }
        (None, Some(dir)) => tandem_recorder::flight::armed_path(dir, deployment),
        (None, None) => return Ok(()),
    };
    if rec.flight.is_some() {
        let _ = std::fs::remove_file(&ready);
    }
    let args = rec.args(cfg);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    procs.push(spawn(&bins.join("tandem-record"), "tandem-record", &args)?);
    let t = Instant::now();
    while !ready.exists() {
        if procs.last_mut().is_some_and(poll_exit) || t.elapsed() > RECORDER_READY {
            return Err(format!(
                "tandem-record did not start ({} never appeared)",
                ready.display()
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

/// Human-readable summary table.
pub fn render(r: &UpReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "deployment {} ran {:.1} s — {}",
        r.deployment,
        r.duration_s,
        if r.ok { "OK" } else { "FAILED" }
    );
    if let Some(l) = &r.lockstep {
        let _ = writeln!(
            s,
            "stepped clock: {} ticks = {:.1} s simulated in {:.1} s wall ({:.1}x real time){}",
            l.ticks,
            l.simulated_s,
            l.wall_s,
            l.speedup,
            if l.stopped_early {
                ", stopped early"
            } else {
                ""
            }
        );
        if let Some(e) = &l.error {
            let _ = writeln!(s, "  {e}");
        }
        if let Some(h) = &l.host {
            let _ = writeln!(
                s,
                "  one process: tick {:.1} us = {:.2}x the steps' sum ({:.1} us), {:.2}x the 2-core floor ({:.1} us); per task:",
                h.tick_ns * 1e-3,
                h.tick_over_serial,
                h.serial_ns * 1e-3,
                h.tick_over_floor,
                h.floor_ns * 1e-3
            );
            for t in &h.tasks {
                let _ = writeln!(
                    s,
                    "    {:<22} {:<8} mean {:>6.1} us  p99 {:>6.1} us",
                    t.name,
                    t.phase,
                    t.mean_ns * 1e-3,
                    t.p99_ns as f64 * 1e-3
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "{:<22} {:>4} {:>9} {:>8} {:>10} {:>9} {:>7} {:>9} {:>10} {:>10} {:>10}",
        "process",
        "exit",
        "cycles",
        "overruns",
        "received",
        "rejected",
        "allocs",
        "p99 ms",
        "p99.9 ms",
        "loop p99",
        "age p99"
    );
    for p in &r.processes {
        let code = p.exit_code.map_or("-".to_string(), |c| c.to_string());
        match p.summary.as_ref().map(Summary::loop_figures) {
            Some(x) => {
                // loop: a shim's or plant's sensor-to-actuator latency; age: the inputs' age at
                // use (a site: its states'; a shim or plant: its commands'), ms
                let ms = |q: &tandem_runtime::summary::PercentilesDe| {
                    if q.count == 0 {
                        "-".to_string()
                    } else {
                        format!("{:.3}", q.p99_ns as f64 * 1e-6)
                    }
                };
                let _ = writeln!(
                    s,
                    "{:<22} {:>4} {:>9} {:>8} {:>10} {:>9} {:>7} {:>9.3} {:>10.3} {:>10} {:>10}",
                    p.name,
                    code,
                    x.cycles,
                    x.overruns,
                    x.samples_received,
                    x.samples_rejected,
                    x.cycle_allocations,
                    x.period_error_ns.p99_ns as f64 * 1e-6,
                    x.period_error_ns.p999_ns as f64 * 1e-6,
                    ms(&x.loop_latency_ns),
                    ms(&x.input_age_ns)
                );
            }
            None => {
                let _ = writeln!(s, "{:<22} {:>4} (no summary)", p.name, code);
            }
        }
    }
    for l in &r.links {
        if let Some(d) = &l.delay {
            let _ = writeln!(
                s,
                "link {} ({} → {}): configured {:.1} ms, measured p50 {:.1} ms, p99 {:.1} ms, {} delivered",
                l.name, l.from, l.to, d.configured_ms, d.measured_p50_ms, d.measured_p99_ms, d.delivered
            );
        }
    }
    let safety = safety_line(r);
    if !safety.is_empty() {
        let _ = writeln!(s, "safety: {safety}");
    }
    for k in r
        .processes
        .iter()
        .filter_map(|p| Some(&p.summary.as_ref()?.link()?.extra.kind))
    {
        for (name, p) in &k.peers {
            let _ = writeln!(
                s,
                "host {} ↔ {name}: {}, peer clock {:+.3} ms ± {:.0} µs ({}); network round trip \
                 p50 {:.0} µs, one-way p50 {:.0} µs out / {:.0} µs back",
                k.host,
                p.state,
                p.offset_ms,
                p.uncertainty_us,
                p.source,
                p.round_trip.p50_us,
                p.one_way_out.p50_us,
                p.one_way_back.p50_us
            );
        }
        for (name, c) in k.links.iter().filter(|(_, c)| c.direction == "in") {
            let _ = writeln!(
                s,
                "link {name} from {}: {} samples, network p50 {:.0} µs, p99 {:.0} µs",
                c.peer, c.samples, c.network.p50_us, c.network.p99_us
            );
        }
        if k.refused_total() > 0 || k.unsynced > 0 {
            let _ = writeln!(
                s,
                "link refused {} frames, dropped {} before the clock was known",
                k.refused_total(),
                k.unsynced
            );
        }
    }
    if let Some(f) = &r.recording {
        let _ = writeln!(s, "recording: {f}");
    }
    if !r.leftover_resources.is_empty() {
        let _ = writeln!(
            s,
            "left-over shared-memory resources: {:?}",
            r.leftover_resources
        );
    }
    if !r.outcome.is_empty() {
        let _ = writeln!(s, "outcome:");
        for l in &r.outcome {
            let _ = writeln!(s, "  {:<16} {}", l.task, l.text);
        }
    }
    s
}
