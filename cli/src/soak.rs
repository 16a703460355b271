//! `tandem soak [CONFIG] --duration 1h [--delay-profile NAME|FILE]`: runs a deployment for a
//! long time with injected delay, jitter and loss, the operator scripts looping, every channel
//! recorded, and reports what a long run must not show: crashes, memory growth, lost records.
//!
//! The deployment is the given one (or the embedded default) with three changes: the operator
//! scripts run in a loop (`loop = true`: played forward, then backward along the same path, and
//! again), the relay takes the delay profile, and the recorder runs (`tandem up --record`).
//! A progress bar on stderr shows the ETA, cycles, overruns and watchdog trips (from the status
//! service); every `--checkpoint` seconds a line goes to the log with the same figures and the
//! RSS of every process (from `/proc`).
//!
//! Fails (ok = false) on: a process that crashed or exited early (the `up` run failed), an RSS
//! growth between the first checkpoint after warm-up and the end beyond
//! [`RSS_GROWTH_BOUND_KIB`] plus [`RSS_GROWTH_BOUND_FRAC`] × start of any process, a recorder
//! queue drop, or a recorded channel below [`MIN_RECORDED_RATIO`] of what its publishers sent.
//!
//! With `--chaos` (see [`crate::chaos`]) faults are injected at seeded random times and the
//! report gets a fault table; the soak then also fails on a fault not detected or not
//! recovered, and on a non-finite output (a site's `outputs.non_finite`, or a non-finite state or
//! command sample seen by the soak); a resume torque ratio above
//! [`crate::chaos::RESUME_TORQUE_BOUND`] (per fault, or the shims' and the plant's summaries) is
//! a warning. RSS is judged
//! per process incarnation (a restart is a new pid): from its first sample [`WARMUP_S`] after it
//! appeared to its last, with the same bound; `rss.png` plots every process's RSS over time.
//! A channel whose publisher was restarted restarts its sequence numbers, so its recorded /
//! sent ratio means nothing: only its queue drops are judged.

use crate::chaos::{self, ChaosOptions, ChaosReport, Topology};
use crate::summary::Summary;
use crate::up::{self, DirectionReport, UpOptions, UpReport};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Allowed RSS growth of a process over a soak: this much…
pub const RSS_GROWTH_BOUND_KIB: u64 = 8 * 1024;
/// …plus this fraction of its RSS at the first checkpoint.
pub const RSS_GROWTH_BOUND_FRAC: f64 = 0.10;
/// Recorded / sent below this fails the soak.
pub const MIN_RECORDED_RATIO: f64 = 0.99;
/// Seconds after start before the RSS baseline is taken (allocation warm-up, shm mapping).
pub const WARMUP_S: f64 = 5.0;

/// The named delay profiles (`--delay-profile`); a name not listed is read as a TOML file
/// holding a `[relay]` table.
pub const DELAY_PROFILES: [&str; 3] = ["jitter-loss", "bursty", "sine"];

/// The `[relay]` table of a named profile.
fn relay_profile(name: &str) -> Result<toml::Table, String> {
    let text = match name {
        // the door-opening delays with ±5 ms normal jitter and 1 % Bernoulli loss
        "jitter-loss" => {
            r#"
            seed = 7
            [t1]
            delay_ms = 50.0
            jitter = { ms = 5.0, distribution = "normal" }
            loss = { model = "bernoulli", p = 0.01 }
            [t2]
            delay_ms = 70.0
            jitter = { ms = 5.0, distribution = "normal" }
            loss = { model = "bernoulli", p = 0.01 }
            "#
        }
        // bursty (Gilbert–Elliott) loss, about 2 % on average in bursts of ~10 samples
        "bursty" => {
            r#"
            seed = 7
            [t1]
            delay_ms = 50.0
            jitter = { ms = 2.0 }
            loss = { model = "gilbert-elliott", p_good_to_bad = 0.002, p_bad_to_good = 0.1 }
            [t2]
            delay_ms = 70.0
            jitter = { ms = 2.0 }
            loss = { model = "gilbert-elliott", p_good_to_bad = 0.002, p_bad_to_good = 0.1 }
            "#
        }
        // a slowly varying delay, 30–90 ms, with jitter and loss
        "sine" => {
            r#"
            seed = 7
            [t1]
            profile = { kind = "sine", mean_ms = 60.0, amplitude_ms = 30.0, period_s = 20.0 }
            jitter = { ms = 2.0 }
            loss = { model = "bernoulli", p = 0.005 }
            [t2]
            profile = { kind = "sine", mean_ms = 60.0, amplitude_ms = 30.0, period_s = 20.0 }
            jitter = { ms = 2.0 }
            loss = { model = "bernoulli", p = 0.005 }
            "#
        }
        path => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                format!(
                    "--delay-profile = {path:?}: one of {DELAY_PROFILES:?} or a TOML file with a [relay] table ({e})"
                )
            })?;
            let t: toml::Table = text
                .parse()
                .map_err(|e: toml::de::Error| format!("--delay-profile {path}: {}", e.message()))?;
            return match t.get("relay") {
                Some(toml::Value::Table(r)) => Ok(r.clone()),
                _ => Err(format!("--delay-profile {path}: no [relay] table")),
            };
        }
    };
    text.parse()
        .map_err(|e: toml::de::Error| format!("delay profile {name}: {}", e.message()))
}

/// Options of one soak.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    pub config: Option<PathBuf>,
    pub duration_s: f64,
    /// Named profile or file (default `jitter-loss`).
    pub delay_profile: Option<String>,
    pub name: Option<String>,
    pub bin_dir: Option<PathBuf>,
    /// Where the recording goes.
    pub out_dir: PathBuf,
    /// Seconds between checkpoints in the log.
    pub checkpoint_s: f64,
    /// Seconds of recording per MCAP file.
    pub split_s: f64,
    /// Show the progress bar.
    pub progress: bool,
    /// Inject faults (`--chaos`).
    pub chaos: Option<ChaosOptions>,
}

/// One process over the soak.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessSoak {
    pub name: String,
    pub exit_code: Option<i32>,
    pub cycles: u64,
    pub overruns: u64,
    /// Watchdog trips after an endpoint was live (faults).
    pub watchdog_trips: u64,
    /// Endpoints waited for at start, before their first valid input (not faults).
    pub startup_waits: u64,
    /// Safe states a controller asked for (its inputs went stale, an e-stop, its stop).
    pub safe_requests: u64,
    /// Endpoints that came back after a fault.
    pub recoveries: u64,
    pub rss_start_kib: Option<u64>,
    pub rss_end_kib: Option<u64>,
    pub rss_bound_kib: Option<u64>,
    /// Restarts after injected kills.
    pub restarts: u32,
    /// RSS of every incarnation (pid) seen.
    pub incarnations: Vec<Incarnation>,
    /// RSS growth of the longest incarnation, KiB per hour (least-squares slope after its
    /// warm-up; `None` with fewer than 60 s of samples).
    pub rss_growth_kib_per_h: Option<f64>,
}

/// One process incarnation's RSS.
#[derive(Debug, Clone, Serialize)]
pub struct Incarnation {
    pub pid: i32,
    /// First and last sample, s after the soak's start.
    pub first_s: f64,
    pub last_s: f64,
    /// At its first sample after [`WARMUP_S`] (`None`: it lived shorter).
    pub rss_start_kib: Option<u64>,
    pub rss_end_kib: u64,
    pub rss_growth_kib_per_h: Option<f64>,
}

/// RSS samples of one process: (t s, pid, KiB).
type RssSeries = Vec<(f64, i32, u64)>;

/// Recorded vs sent on one channel.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelSoak {
    pub topic: String,
    pub recorded: u64,
    pub expected: u64,
    pub ratio: f64,
    pub queue_drops: u64,
}

/// A checkpoint line.
#[derive(Debug, Clone, Serialize)]
pub struct Checkpoint {
    pub t_s: f64,
    pub cycles: u64,
    pub overruns: u64,
    pub watchdog_trips: u64,
    pub rss_kib: BTreeMap<String, u64>,
}

/// Relay accuracy of one direction: measured median vs configured delay.
#[derive(Debug, Clone, Serialize)]
pub struct RelayAccuracy {
    pub direction: String,
    pub configured_ms: f64,
    pub measured_p50_ms: f64,
    pub measured_p99_ms: f64,
    pub error_ms: f64,
    pub delivered: u64,
}

/// What `tandem soak` reports.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    pub deployment: String,
    pub delay_profile: String,
    pub duration_s: f64,
    pub cycles: u64,
    pub overruns: u64,
    /// Watchdog trips after an endpoint was live (faults), over every process.
    pub watchdog_trips: u64,
    /// Start-up waits (endpoints waited for before their first valid input), not faults.
    pub startup_waits: u64,
    /// Safe states the controllers asked for (the orderly stop included).
    pub safe_requests: u64,
    /// Faults recovered.
    pub recoveries: u64,
    pub processes: Vec<ProcessSoak>,
    pub relay: Vec<RelayAccuracy>,
    pub channels: Vec<ChannelSoak>,
    pub min_recorded_ratio: f64,
    pub queue_drops: u64,
    /// The recorder's writer thread: CPU time over wall time (1 = a whole core).
    #[serde(default)]
    pub writer_load: f64,
    pub recording: Option<String>,
    /// Every file of the recording, in order (`--split` seconds each).
    pub recording_files: Vec<String>,
    pub checkpoints: Vec<Checkpoint>,
    /// cyclictest run alongside (as scripts/rt-baseline.sh runs it), when rt-tests is installed.
    pub cyclictest: Option<serde_json::Value>,
    /// `--chaos`: the fault table and its figures.
    pub chaos: Option<ChaosReport>,
    /// Non-finite values: the sites' outputs (last incarnations) + samples seen by the soak.
    pub non_finite_outputs: u64,
    /// The RSS-over-time figure.
    pub rss_plot: Option<String>,
    /// Figures outside their bounds that do not fail the soak (`--chaos`: resume torque ratios).
    pub warnings: Vec<String>,
    pub failures: Vec<String>,
    pub ok: bool,
}

/// The deployment a soak runs: scripts inlined and looping, the relay replaced.
fn soak_deployment(opts: &SoakOptions, dir: &Path) -> Result<toml::Table, String> {
    let text = match &opts.config {
        Some(p) => std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => crate::DEFAULT_DEPLOYMENT.to_owned(),
    };
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| format!("config: {}", e.message()))?;
    if let Some(n) = &opts.name {
        t.insert("name".into(), n.clone().into());
    }
    t.insert("duration_s".into(), opts.duration_s.into());
    let mut scenario = match t.get("scenario") {
        Some(toml::Value::Table(s)) => s.clone(),
        _ => toml::Table::new(),
    };
    if let Some(toml::Value::String(f)) = scenario.get("file") {
        let file_text = match &opts.config {
            Some(_) => std::fs::read_to_string(dir.join(f))
                .map_err(|e| format!("scenario.file {}: {e}", dir.join(f).display()))?,
            None => crate::DEFAULT_SCENARIO.to_owned(),
        };
        let inner: toml::Table = file_text
            .parse()
            .map_err(|e: toml::de::Error| format!("scenario.file: {}", e.message()))?;
        scenario = match inner.get("scenario") {
            Some(toml::Value::Table(s)) => s.clone(),
            _ => return Err(format!("scenario.file {f}: no [scenario] table")),
        };
    }
    for task in ["primary", "secondary"] {
        if let Some(toml::Value::Table(s)) = scenario.get_mut(task) {
            s.insert("loop".into(), true.into());
        }
    }
    t.insert("scenario".into(), scenario.into());
    let profile = opts.delay_profile.as_deref().unwrap_or(DELAY_PROFILES[0]);
    t.insert("relay".into(), relay_profile(profile)?.into());
    Ok(t)
}

/// The tandem children of this process: label (`tandem-shim-phantom`, `tandemd-local`) → pid.
fn children() -> BTreeMap<String, i32> {
    let me = std::process::id() as i32;
    let mut out = BTreeMap::new();
    let Ok(rd) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in rd.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid …: comm may hold spaces, so split after the last ')'
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<i32>().ok());
        if ppid != Some(me) {
            continue;
        }
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmd
            .split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        let base = args
            .first()
            .and_then(|a| Path::new(a).file_name())
            .map(|a| a.to_string_lossy().into_owned())
            .unwrap_or_default();
        let arg = |k: &str| {
            args.iter()
                .position(|a| a == k)
                .and_then(|i| args.get(i + 1))
                .cloned()
        };
        let label = match (base.as_str(), arg("--device"), arg("--site")) {
            ("tandem-shim", Some(d), _) => format!("tandem-shim-{d}"),
            ("tandemd", _, Some(s)) => format!("tandemd-{s}"),
            _ => base,
        };
        out.insert(label, pid);
    }
    out
}

/// Resident set size of `pid`, KiB.
fn rss_kib(pid: i32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn accuracy(name: &str, d: &Option<DirectionReport>) -> Option<RelayAccuracy> {
    let d = d.as_ref()?;
    Some(RelayAccuracy {
        direction: name.into(),
        configured_ms: d.configured_ms,
        measured_p50_ms: d.measured_p50_ms,
        measured_p99_ms: d.measured_p99_ms,
        error_ms: d.measured_p50_ms - d.configured_ms,
        delivered: d.delivered,
    })
}

/// Starts cyclictest alongside the soak when rt-tests is installed, with the invocation of
/// `scripts/rt-baseline.sh` (one thread, 1 ms interval, memory locked, SCHED_FIFO at the
/// deployment's priority unless `[rt] mode = "off"`).
fn start_cyclictest(secs: f64, rt: Option<&toml::Value>) -> Option<std::process::Child> {
    let found = std::process::Command::new("sh")
        .args(["-c", "command -v cyclictest"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        return None;
    }
    let prio = rt
        .and_then(|r| r.get("priority")?.as_integer())
        .unwrap_or(80);
    let off = rt.and_then(|r| r.get("mode")?.as_str()) == Some("off");
    let mut cmd = std::process::Command::new("cyclictest");
    cmd.args(["-m", "-t", "1", "-i", "1000", "-q", "-h", "20000"]);
    if off {
        cmd.arg("--policy=other");
    } else {
        cmd.args(["--policy=fifo", "-p", &prio.to_string()]);
    }
    cmd.args(["-D", &format!("{}", secs.round() as u64)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .ok()
}

/// cyclictest's `# Min/Avg/Max Latencies:` lines as {min_us, avg_us, max_us}.
fn cyclictest_summary(out: &str) -> serde_json::Value {
    let get = |key: &str| {
        out.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
    };
    serde_json::json!({
        "min_us": get("# Min Latencies:"),
        "avg_us": get("# Avg Latencies:"),
        "max_us": get("# Max Latencies:"),
    })
}

/// Runs the soak; `stop` ends it early.
pub fn soak(
    opts: &SoakOptions,
    stop: Arc<AtomicBool>,
) -> Result<SoakReport, tandem_runtime::Error> {
    if !(opts.duration_s.is_finite() && opts.duration_s > 0.0) {
        return Err(format!("--duration = {}: a positive duration", opts.duration_s).into());
    }
    let (dir, temp_dir) = match &opts.config {
        Some(p) => (
            p.parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from(".")),
            None,
        ),
        None => {
            let d = std::env::temp_dir().join(format!("tandem-soak-{}", std::process::id()));
            std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
            (d.clone(), Some(d))
        }
    };
    let table = soak_deployment(opts, &dir)?;
    let name = table
        .get("name")
        .and_then(|n| n.as_str())
        .unwrap_or("soak")
        .to_owned();
    let file = dir.join(format!(".tandem-soak-{name}-{}.toml", std::process::id()));
    let text = toml::to_string(&table)?;
    std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))?;
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let record = opts.out_dir.join(format!("{name}-soak.mcap"));
    let topo = match &opts.chaos {
        Some(c) => {
            c.validate()?;
            let dep = tandem_runtime::DeploymentConfig::from_toml(&toml::to_string(&table)?)
                .map_err(|e| format!("config: {e}"))?;
            Some(Topology::of(&dep))
        }
        None => None,
    };
    let (injector, injections) = match &topo {
        Some(_) => {
            let (i, r) = up::injection_channel();
            (Some(i), Some(r))
        }
        None => (None, None),
    };
    let up_opts = UpOptions {
        config: Some(file.clone()),
        duration_s: Some(opts.duration_s),
        name: None,
        bin_dir: opts.bin_dir.clone(),
        record: Some(record),
        record_split_s: Some(opts.split_s),
        clock: None,
        flight: None,
        injections,
        single_process: false,
        host: None,
    };
    let stop_up = Arc::clone(&stop);
    let t0 = Instant::now();
    let runner = std::thread::spawn(move || up::up(&up_opts, &stop_up));
    let chaos_thread = match (opts.chaos, topo, injector) {
        (Some(c), Some(topo), Some(inj)) => {
            let stop_c = Arc::clone(&stop);
            let dep_name = name.clone();
            let duration = opts.duration_s;
            Some(std::thread::spawn(move || {
                chaos::run(&c, &dep_name, &topo, &inj, t0, duration, &stop_c)
            }))
        }
        _ => None,
    };
    let mut cyclictest = start_cyclictest(opts.duration_s, table.get("rt"));

    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(opts.duration_s.ceil() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} s, ETA {eta} | {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut series: BTreeMap<String, RssSeries> = BTreeMap::new();
    let mut checkpoints = Vec::new();
    let mut next_checkpoint = opts.checkpoint_s.max(1.0);
    while !runner.is_finished() {
        std::thread::sleep(Duration::from_millis(500));
        let t = t0.elapsed().as_secs_f64();
        let kids = children();
        let rss: BTreeMap<String, u64> = kids
            .iter()
            .filter_map(|(n, p)| Some((n.clone(), rss_kib(*p)?)))
            .collect();
        // samples while the processes are still inside the run
        if t < opts.duration_s {
            for (n, r) in &rss {
                if let Some(pid) = kids.get(n) {
                    series.entry(n.clone()).or_default().push((t, *pid, *r));
                }
            }
        }
        // the status snapshot opens an iceoryx2 node of this process for 200 ms: only while the
        // run is well inside its duration, never while `up` stops the processes and checks that
        // nothing of the deployment is left (a snapshot alive then was itself a "leftover" and
        // failed the soak at random: the unexplained CI failure of the 60 s soak)
        let snap = if t + 1.0 < opts.duration_s {
            crate::status::snapshot(&name, Duration::from_millis(200)).unwrap_or_default()
        } else {
            Vec::new()
        };
        let cycles: u64 = snap.iter().map(|p| p.cycles).sum();
        let overruns: u64 = snap.iter().map(|p| p.overruns).sum();
        let trips: u64 = snap.iter().map(|p| p.watchdog_trips).sum();
        bar.set_position(t.min(opts.duration_s) as u64);
        bar.set_message(format!(
            "cycles {cycles}, overruns {overruns}, watchdog trips {trips}"
        ));
        if t >= next_checkpoint && t < opts.duration_s {
            next_checkpoint += opts.checkpoint_s.max(1.0);
            let total: u64 = rss.values().sum();
            tracing::info!(
                t_s = format!("{t:.0}"),
                cycles,
                overruns,
                watchdog_trips = trips,
                rss_total_kib = total,
                "soak checkpoint"
            );
            checkpoints.push(Checkpoint {
                t_s: t,
                cycles,
                overruns,
                watchdog_trips: trips,
                rss_kib: rss,
            });
        }
    }
    bar.finish_and_clear();
    let result = runner
        .join()
        .map_err(|_| "the deployment thread panicked".to_string())?;
    let chaos = match chaos_thread {
        Some(c) => Some(
            c.join()
                .map_err(|_| "the chaos thread panicked".to_string())?,
        ),
        None => None,
    };
    let _ = std::fs::remove_file(&file);
    if let Some(d) = temp_dir {
        let _ = std::fs::remove_dir_all(d);
    }
    let report = result?;
    let cyclictest = cyclictest.take().and_then(|c| {
        let out = c.wait_with_output().ok()?;
        Some(cyclictest_summary(&String::from_utf8_lossy(&out.stdout)))
    });
    let plot = opts.out_dir.join(format!("{name}-soak-rss.png"));
    let rss_plot = match rss_figure(&plot, &name, &series, opts.duration_s) {
        Ok(()) => Some(plot.display().to_string()),
        Err(e) => {
            tracing::warn!("{}: {e}", plot.display());
            None
        }
    };
    let mut r = summarise(opts, &report, &series, checkpoints, cyclictest, chaos);
    r.rss_plot = rss_plot;
    Ok(r)
}

/// Splits a series into incarnations (by pid, in order of appearance).
fn incarnations(s: &RssSeries, duration_s: f64) -> Vec<Incarnation> {
    let warmup = WARMUP_S.min(duration_s * 0.5);
    let mut out: Vec<(i32, Vec<(f64, u64)>)> = Vec::new();
    for &(t, pid, kib) in s {
        match out.last_mut() {
            Some((p, v)) if *p == pid => v.push((t, kib)),
            _ => out.push((pid, vec![(t, kib)])),
        }
    }
    out.into_iter()
        .filter_map(|(pid, v)| {
            let first = v.first()?.0;
            let last = v.last()?;
            let after: Vec<(f64, u64)> = v
                .iter()
                .copied()
                .filter(|(t, _)| *t >= first + warmup)
                .collect();
            Some(Incarnation {
                pid,
                first_s: first,
                last_s: last.0,
                rss_start_kib: after.first().map(|x| x.1),
                rss_end_kib: last.1,
                rss_growth_kib_per_h: slope_per_h(&after),
            })
        })
        .collect()
}

/// Least-squares slope of (t s, KiB), KiB per hour; `None` over less than 60 s.
fn slope_per_h(v: &[(f64, u64)]) -> Option<f64> {
    let span = v.last()?.0 - v.first()?.0;
    if span < 60.0 {
        return None;
    }
    let n = v.len() as f64;
    let mt = v.iter().map(|x| x.0).sum::<f64>() / n;
    let my = v.iter().map(|x| x.1 as f64).sum::<f64>() / n;
    let sxy: f64 = v.iter().map(|x| (x.0 - mt) * (x.1 as f64 - my)).sum();
    let sxx: f64 = v.iter().map(|x| (x.0 - mt).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx * 3600.0)
}

/// RSS over time of every process, and its growth since each incarnation's warm-up baseline.
fn rss_figure(
    path: &Path,
    name: &str,
    series: &BTreeMap<String, RssSeries>,
    duration_s: f64,
) -> Result<(), String> {
    use crate::report::plot::{figure, Line, Panel, COLORS};
    let warmup = WARMUP_S.min(duration_s * 0.5);
    let mut abs = Vec::new();
    let mut growth = Vec::new();
    for (i, (n, s)) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let dashed = i >= COLORS.len();
        abs.push(Line {
            label: n.clone(),
            t: s.iter().map(|x| x.0).collect(),
            y: s.iter().map(|x| x.2 as f64 / 1024.0).collect(),
            color,
            dashed,
        });
        let mut t = Vec::new();
        let mut y = Vec::new();
        for inc in incarnations(s, duration_s) {
            let Some(base) = inc.rss_start_kib else {
                continue;
            };
            for x in s
                .iter()
                .filter(|x| x.1 == inc.pid && x.0 >= inc.first_s + warmup)
            {
                t.push(x.0);
                y.push((x.2 as f64 - base as f64) / 1024.0);
            }
        }
        growth.push(Line {
            label: n.clone(),
            t,
            y,
            color,
            dashed,
        });
    }
    figure(
        path,
        &format!("soak of {name}: RSS of every process"),
        &[
            Panel {
                title: "RSS (a restart is a new process: its RSS starts again)".into(),
                y_label: "MiB".into(),
                lines: abs,
            },
            Panel {
                title: format!("growth since each incarnation's first sample after {warmup:.0} s"),
                y_label: "MiB".into(),
                lines: growth,
            },
        ],
    )
}

fn summarise(
    opts: &SoakOptions,
    r: &UpReport,
    series: &BTreeMap<String, RssSeries>,
    checkpoints: Vec<Checkpoint>,
    cyclictest: Option<serde_json::Value>,
    chaos: Option<ChaosReport>,
) -> SoakReport {
    let mut failures = Vec::new();
    let mut warnings = Vec::new();
    if let Some(c) = &chaos {
        failures.extend(c.failures.iter().cloned());
        warnings.extend(c.warnings.iter().cloned());
    }
    if !r.ok {
        failures.push(format!(
            "the deployment failed (a process crashed, exited early, was killed or left resources){}{}",
            if r.leftover_resources.is_empty() {
                String::new()
            } else {
                format!("; left over: {:?}", r.leftover_resources)
            },
            r.lockstep
                .as_ref()
                .and_then(|l| l.error.as_ref())
                .map_or(String::new(), |e| format!("; lockstep: {e}"))
        ));
    }
    let processes: Vec<ProcessSoak> = r
        .processes
        .iter()
        .map(|p| {
            let s = p.summary.as_ref();
            let bound_of =
                |s: u64| RSS_GROWTH_BOUND_KIB + (s as f64 * RSS_GROWTH_BOUND_FRAC) as u64;
            let incs = series
                .get(&p.name)
                .map_or_else(Vec::new, |s| incarnations(s, opts.duration_s));
            for i in &incs {
                if let Some(a) = i.rss_start_kib {
                    let (b, max) = (i.rss_end_kib, bound_of(a));
                    if b.saturating_sub(a) > max {
                        failures.push(format!(
                            "{} (pid {}): RSS grew from {a} KiB to {b} KiB (bound {max} KiB)",
                            p.name, i.pid
                        ));
                    }
                }
            }
            // the last incarnation's figures (the only one without restarts)
            let last = incs.last();
            let start = last.and_then(|i| i.rss_start_kib);
            let end = last.map(|i| i.rss_end_kib);
            let bound = start.map(bound_of);
            let longest = incs
                .iter()
                .max_by(|a, b| (a.last_s - a.first_s).total_cmp(&(b.last_s - b.first_s)));
            if chaos.is_some() {
                let ratio = match s {
                    Some(Summary::Shim(x)) => Some(x.extra.kind.watchdog.resume_torque_ratio_max),
                    Some(Summary::Plant(x)) => {
                        Some(x.extra.kind.plant.watchdog.resume_torque_ratio_max)
                    }
                    _ => None,
                };
                if let Some(q) = ratio.filter(|q| *q > chaos::RESUME_TORQUE_BOUND) {
                    warnings.push(format!(
                        "{}: resume torque ratio {q:.3} > {}",
                        p.name,
                        chaos::RESUME_TORQUE_BOUND
                    ));
                }
            }
            if p.exited_early || p.killed || p.exit_code != Some(0) || p.summary.is_none() {
                failures.push(format!(
                    "{}: exit code {:?}{}{}{}",
                    p.name,
                    p.exit_code,
                    if p.exited_early { ", exited early" } else { "" },
                    if p.killed { ", killed" } else { "" },
                    if p.summary.is_none() {
                        ", no summary"
                    } else {
                        ""
                    }
                ));
            }
            let figures = s.map(Summary::loop_figures).unwrap_or_default();
            let live = s.map(Summary::liveness).unwrap_or_default();
            ProcessSoak {
                name: p.name.clone(),
                exit_code: p.exit_code,
                cycles: figures.cycles,
                overruns: figures.overruns,
                watchdog_trips: figures.watchdog_trips,
                startup_waits: live.startup_waits,
                safe_requests: live.safe_requests,
                recoveries: live.recoveries,
                rss_start_kib: start,
                rss_end_kib: end,
                rss_bound_kib: bound,
                restarts: p.restarts,
                rss_growth_kib_per_h: longest.and_then(|i| i.rss_growth_kib_per_h),
                incarnations: incs,
            }
        })
        .collect();
    let non_finite_outputs = r
        .processes
        .iter()
        .filter_map(|p| match &p.summary {
            Some(Summary::Site(s)) => Some(s.extra.kind.outputs.non_finite),
            _ => None,
        })
        .sum::<u64>()
        + chaos.as_ref().map_or(0, |c| c.non_finite_samples);
    if non_finite_outputs > 0 {
        failures.push(format!("{non_finite_outputs} non-finite outputs"));
    }
    // channels whose publisher restarted began their sequence numbers again
    let restarted: Vec<&str> = processes
        .iter()
        .filter(|p| p.restarts > 0)
        .map(|p| p.name.as_str())
        .collect();
    let republished = |topic: &str| -> bool {
        restarted.iter().any(|p| {
            topic.ends_with("/status")
                || match p.strip_prefix("tandem-shim-") {
                    Some(d) => topic.contains(&format!("/device/{d}/")),
                    None => match p.strip_prefix("tandemd-") {
                        // a site publishes its devices' and plants' commands and its packets
                        Some(_) => topic.ends_with("/command") || topic.ends_with("/tx"),
                        None if *p == "tandem-relay" => topic.ends_with("/rx"),
                        None => p.starts_with("tandem-plant") && topic.contains("/plant/"),
                    },
                }
        })
    };
    let recorder = r
        .processes
        .iter()
        .find(|p| p.name == "tandem-record")
        .and_then(|p| p.summary.as_ref()?.recorder())
        .map(|s| &s.extra.kind);
    let stats: &[tandem_recorder::ChannelStats] = recorder.map_or(&[], |r| &r.channels);
    if recorder.is_none() {
        failures.push("no recorder summary".into());
    }
    let channels: Vec<ChannelSoak> = stats
        .iter()
        .map(|s| ChannelSoak {
            topic: s.topic.clone(),
            recorded: s.recorded,
            expected: s.expected,
            ratio: s.ratio(),
            queue_drops: s.queue_drops,
        })
        .collect();
    // teleop rx channels lose samples on purpose (relay loss): their gaps are not the recorder's
    let judged = channels
        .iter()
        .filter(|c| !c.topic.ends_with("/rx") && c.expected > 0 && !republished(&c.topic));
    let min_ratio = judged.clone().map(|c| c.ratio).fold(1.0, f64::min);
    for c in judged.filter(|c| c.ratio < MIN_RECORDED_RATIO) {
        failures.push(format!(
            "{}: recorded {} of {} ({:.4})",
            c.topic, c.recorded, c.expected, c.ratio
        ));
    }
    // on teleop rx, what the relay delivered is what the recorder must have
    for (tail, d) in [("teleop/t1/rx", &r.relay_t1), ("teleop/t2/rx", &r.relay_t2)] {
        let (Some(c), Some(d)) = (channels.iter().find(|c| c.topic.ends_with(tail)), d) else {
            continue;
        };
        if republished(&c.topic) {
            continue;
        }
        if (c.recorded as f64) < MIN_RECORDED_RATIO * d.delivered as f64 {
            failures.push(format!(
                "{}: recorded {} of {} delivered by the relay",
                c.topic, c.recorded, d.delivered
            ));
        }
    }
    let queue_drops: u64 = channels.iter().map(|c| c.queue_drops).sum();
    let writer_load = recorder.map_or(0.0, |r| r.writer_load);
    if let (Some(rec), true) = (recorder, queue_drops > 0) {
        // the writer's own figures say which: too slow for the deployment (load near 1),
        // blocked in a file write (a long entry), or starved by the scheduler (a late wake)
        failures.push(format!(
            "recorder queue dropped {queue_drops} samples (writer thread: load {writer_load:.2} \
             of a core, longest entry {:.1} ms, latest wake {:.1} ms late, SCHED_FIFO {:?})",
            rec.writer_longest_entry_ms, rec.writer_longest_late_wake_ms, rec.writer_fifo_priority
        ));
    }
    let relay = [accuracy("t1", &r.relay_t1), accuracy("t2", &r.relay_t2)]
        .into_iter()
        .flatten()
        .collect();
    SoakReport {
        deployment: r.deployment.clone(),
        delay_profile: opts
            .delay_profile
            .clone()
            .unwrap_or_else(|| DELAY_PROFILES[0].into()),
        duration_s: r.duration_s,
        cycles: processes.iter().map(|p| p.cycles).sum(),
        overruns: processes.iter().map(|p| p.overruns).sum(),
        watchdog_trips: processes.iter().map(|p| p.watchdog_trips).sum(),
        startup_waits: processes.iter().map(|p| p.startup_waits).sum(),
        safe_requests: processes.iter().map(|p| p.safe_requests).sum(),
        recoveries: processes.iter().map(|p| p.recoveries).sum(),
        processes,
        relay,
        channels,
        min_recorded_ratio: min_ratio,
        queue_drops,
        writer_load,
        recording: r.recording.clone(),
        recording_files: recorder.map_or_else(Vec::new, |r| r.files.clone()),
        checkpoints,
        cyclictest,
        chaos,
        non_finite_outputs,
        rss_plot: None,
        warnings,
        ok: failures.is_empty(),
        failures,
    }
}

fn kib(v: Option<u64>) -> String {
    v.map_or("-".into(), |k| format!("{k}"))
}

/// Human-readable soak report.
pub fn render(r: &SoakReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "soak of {} ({} delay profile) ran {:.1} s — {}",
        r.deployment,
        r.delay_profile,
        r.duration_s,
        if r.ok { "OK" } else { "FAILED" }
    );
    let _ = writeln!(
        s,
        "cycles {}, overruns {}, watchdog faults {} (recovered {}); not faults: start-up waits {}, requested safe states {}",
        r.cycles, r.overruns, r.watchdog_trips, r.recoveries, r.startup_waits, r.safe_requests
    );
    let _ = writeln!(
        s,
        "{:<22} {:>4} {:>9} {:>8} {:>6} {:>6} {:>6} {:>6} {:>10} {:>10} {:>10} {:>4} {:>12}",
        "process",
        "exit",
        "cycles",
        "overruns",
        "waits",
        "faults",
        "recov",
        "safe",
        "RSS0 KiB",
        "RSS1 KiB",
        "bound",
        "rest",
        "KiB/h"
    );
    for p in &r.processes {
        let _ = writeln!(
            s,
            "{:<22} {:>4} {:>9} {:>8} {:>6} {:>6} {:>6} {:>6} {:>10} {:>10} {:>10} {:>4} {:>12}",
            p.name,
            p.exit_code.map_or("-".into(), |c| c.to_string()),
            p.cycles,
            p.overruns,
            p.startup_waits,
            p.watchdog_trips,
            p.recoveries,
            p.safe_requests,
            kib(p.rss_start_kib),
            kib(p.rss_end_kib),
            kib(p.rss_bound_kib.zip(p.rss_start_kib).map(|(b, a)| a + b)),
            p.restarts,
            p.rss_growth_kib_per_h
                .map_or("-".into(), |g| format!("{g:+.0}")),
        );
    }
    if let Some(c) = &r.chaos {
        s.push_str(&chaos::render(c));
    }
    let _ = writeln!(s, "non-finite outputs: {}", r.non_finite_outputs);
    if let Some(p) = &r.rss_plot {
        let _ = writeln!(s, "RSS plot: {p}");
    }
    for a in &r.relay {
        let _ = writeln!(
            s,
            "relay {}: configured {:.1} ms, measured p50 {:.1} ms (error {:+.2} ms), p99 {:.1} ms, {} delivered",
            a.direction, a.configured_ms, a.measured_p50_ms, a.error_ms, a.measured_p99_ms, a.delivered
        );
    }
    let _ = writeln!(
        s,
        "recorded vs sent: min ratio {:.4} (teleop rx excluded: relay loss), queue drops {}, writer load {:.3} of a core",
        r.min_recorded_ratio, r.queue_drops, r.writer_load
    );
    if r.recording_files.len() > 1 {
        let _ = writeln!(s, "recording: {} files", r.recording_files.len());
        for f in &r.recording_files {
            let _ = writeln!(s, "  {f}");
        }
    } else if let Some(f) = &r.recording {
        let _ = writeln!(s, "recording: {f}");
    }
    if r.cyclictest.is_some() {
        let _ = writeln!(
            s,
            "cyclictest baseline: {}",
            r.cyclictest
                .as_ref()
                .map_or(String::new(), |v| v.to_string())
        );
    }
    for w in &r.warnings {
        let _ = writeln!(s, "WARNING: {w}");
    }
    for f in &r.failures {
        let _ = writeln!(s, "FAIL: {f}");
    }
    s
}
