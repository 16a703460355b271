//! `tandem-record`: records every channel of a deployment to MCAP until SIGTERM/SIGINT.

use clap::Parser;
use crossbeam::queue::ArrayQueue;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use tandem_ipc::source;
use tandem_recorder::tap::{open_all, Backpressure, Tap, TapCounters};
use tandem_recorder::writer::{self, McapSink};
use tandem_recorder::{deployment_channels, Entry, DEFAULT_QUEUE};
use tandem_runtime::config::ClockMode;
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::{alloc, rt, signals::Signals};
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, LoopControl, LoopMetrics};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Parser)]
#[command(
    name = "tandem-record",
    about = "Record every channel of a tandem deployment to MCAP"
)]
struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// MCAP file to write.
    #[arg(long)]
    out: PathBuf,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
    /// Queue capacity between the loop and the writer thread, samples.
    #[arg(long, default_value_t = DEFAULT_QUEUE)]
    queue: usize,
    /// Start a new file every this many seconds (`run.mcap`, `run-001.mcap`, …; default: one
    /// file).
    #[arg(long)]
    split_s: Option<f64>,
}

fn main() -> ExitCode {
    main_with("tandem-record", || run(Args::parse()))
}

struct Recorder {
    taps: Vec<Box<dyn Tap>>,
    queue: Arc<ArrayQueue<Entry>>,
    counters: TapCounters,
    high_water: usize,
    status: StatusReporter,
    backpressure: Backpressure,
}

impl Recorder {
    fn drain(&mut self, now_ns: u64) -> u64 {
        let mut n = 0;
        for t in self.taps.iter_mut() {
            n += t.drain_into(now_ns, &self.queue, self.backpressure, &mut self.counters);
        }
        self.high_water = self.high_water.max(self.queue.len());
        n
    }
}

impl CycleTask for Recorder {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        m.samples_received += self.drain(c.now_ns);
        LoopControl::Continue
    }
    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let e = &mut self.status.record.extra;
        e[0] = self.queue.len() as f64;
        e[1] = self.counters.queue_drops.iter().sum::<u64>() as f64;
        e[2] = self.high_water as f64;
        self.status.publish(c.now_ns, m, overruns);
        LoopControl::Continue
    }
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    if args.queue == 0 {
        return Err(format!("--queue = {}: at least 1", args.queue));
    }
    let specs = deployment_channels(&dep)?;
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let ports = Ports::open(&dep.name, "tandem-record").map_err(|e| e.to_string())?;
    let taps = open_all(&ports, &specs)?;

    let text = std::fs::read_to_string(&args.config)
        .map_err(|e| format!("{}: {e}", args.config.display()))?;
    let dir = args
        .config
        .parent()
        .and_then(|d| std::fs::canonicalize(d).ok())
        .unwrap_or_default();
    let meta = BTreeMap::from([
        ("toml".to_owned(), text),
        ("dir".to_owned(), dir.display().to_string()),
        ("name".to_owned(), dep.name.clone()),
        ("rate_hz".to_owned(), dep.rate_hz.to_string()),
    ]);
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    if let Some(s) = args.split_s.filter(|s| !(s.is_finite() && *s >= 1.0)) {
        return Err(format!("--split-s = {s}: at least 1 s"));
    }
    let sink =
        McapSink::create(&args.out, &specs, &meta, args.split_s).map_err(|e| e.to_string())?;
    let queue = Arc::new(ArrayQueue::new(args.queue));
    let done = Arc::new(AtomicBool::new(false));
    let writer =
        writer::spawn(sink, Arc::clone(&queue), Arc::clone(&done)).map_err(|e| e.to_string())?;

    let stepped = dep.clock_mode().map_err(|e| e.to_string())? == ClockMode::Stepped;
    let n = specs.len();
    let mut rec = Recorder {
        taps,
        queue,
        counters: TapCounters {
            received: vec![0; n],
            queue_drops: vec![0; n],
        },
        high_water: 0,
        status: StatusReporter::open(&ports, "tandem-record", source::RECORDER)
            .map_err(|e| e.to_string())?,
        backpressure: if stepped {
            Backpressure::Wait
        } else {
            Backpressure::Drop
        },
    };
    rec.status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
    // below the controllers, and no memory locking: the queue is large and the writer grows
    let mut rt_cfg = dep.rt.clone();
    rt_cfg.priority = rt_cfg.priority.saturating_sub(10).max(1);
    rt_cfg.lock_memory = false;
    let rt_report = rt::setup(&rt_cfg).map_err(|e| e.to_string())?;
    tracing::info!(out = %args.out.display(), channels = n, ?rt_report, "recording");

    // on the stepped clock the recorder runs last in each tick (`Phase::Record`), so it reads
    // every sample of the tick; a lockstep failure still closes the file
    let run = run_on_clock(
        "tandem-record",
        &dep,
        &ports,
        Phase::Record,
        args.duration,
        &signals,
        &mut rec,
    );
    let mut summary = match run {
        Ok(s) => s,
        Err(e) => {
            done.store(true, Ordering::Release);
            if let Ok(sink) = writer.join() {
                let _ = sink.finish(&rec.counters.received, &rec.counters.queue_drops);
            }
            return Err(e);
        }
    };
    // what arrived between the last cycle and the stop (stepped: nothing runs after the last tick)
    if !stepped {
        let now = tandem_runtime::clock::monotonic_ns();
        summary.samples_received += rec.drain(now);
    }
    done.store(true, Ordering::Release);
    let sink = writer
        .join()
        .map_err(|_| "the writer thread panicked".to_string())?;
    let files: Vec<String> = sink
        .files()
        .iter()
        .map(|f| f.display().to_string())
        .collect();
    let stats = sink
        .finish(&rec.counters.received, &rec.counters.queue_drops)
        .map_err(|e| e.to_string())?;
    let drops: u64 = stats.iter().map(|s| s.queue_drops).sum();
    let bytes: u64 = files
        .iter()
        .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
        .sum();
    summary
        .extra
        .insert("file".into(), args.out.display().to_string().into());
    summary.extra.insert("bytes".into(), bytes.into());
    summary.extra.insert("files".into(), files.into());
    summary
        .extra
        .insert("queue_capacity".into(), args.queue.into());
    summary
        .extra
        .insert("queue_high_water".into(), rec.high_water.into());
    summary.extra.insert("queue_drops".into(), drops.into());
    summary.extra.insert(
        "channels".into(),
        serde_json::to_value(&stats).map_err(|e| e.to_string())?,
    );
    if drops > 0 {
        tracing::warn!(drops, "queue overflow: samples were not recorded");
    }
    summary.print();
    Ok(())
}
