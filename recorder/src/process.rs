//! `tandem-record`'s hooks of the process skeleton ([`tandem_runtime::process`]): records every
//! channel of a deployment to MCAP until SIGTERM/SIGINT. No service thread; on the stepped
//! clock it runs last in each tick ([`Phase::Record`]), so it reads every sample of the tick.

use crate::flight::{Flight, FlightConfig};
use crate::tap::{open_all, Backpressure, Tap, TapCounters};
use crate::writer::{self, McapSink, Outputs};
use crate::{deployment_channels, ChannelSpec, Entry, DEFAULT_QUEUE};
use clap::Parser;
use crossbeam::queue::ArrayQueue;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use tandem_ipc::source;
use tandem_runtime::config::{ClockMode, RtConfig};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{Process, Setup};
use tandem_runtime::rt::RtReport;
use tandem_runtime::service::Hooks;
use tandem_runtime::status::StatusReporter;
use tandem_runtime::ProcessSummary;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, Error, LoopControl, LoopMetrics};

#[derive(Parser)]
#[command(
    name = "tandem-record",
    about = "Record every channel of a tandem deployment to MCAP"
)]
pub struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// MCAP file to write (the whole run).
    #[arg(long, required_unless_present = "flight_dir")]
    out: Option<PathBuf>,
    /// Run the flight recorder: keep the last `--flight-s` seconds of every channel and write
    /// them to a file in this directory on an e-stop, a watchdog trip, a process death or
    /// stall, or `tandem dump`.
    #[arg(long)]
    flight_dir: Option<PathBuf>,
    /// Seconds the flight recorder keeps.
    #[arg(long, default_value_t = 30.0)]
    flight_s: f64,
    /// Seconds the flight recorder records after a trigger before it writes the file.
    #[arg(long, default_value_t = 2.0)]
    flight_post_s: f64,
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

/// The recorder's cycle task: drains every tap into the writer's queue.
pub struct Recorder {
    taps: Vec<Box<dyn Tap>>,
    queue: Arc<ArrayQueue<Entry>>,
    counters: TapCounters,
    high_water: usize,
    status: StatusReporter,
    backpressure: Backpressure,
    /// Flight-recorder dumps written (by the writer thread).
    dumps: Arc<AtomicU64>,
    flight_armed: bool,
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
        e[3] = self.dumps.load(Ordering::Relaxed) as f64;
        e[4] = f64::from(u8::from(self.flight_armed));
        self.status.publish(c.now_ns, m, overruns);
        LoopControl::Continue
    }
}

/// A loaded `tandem-record`: the channels to record and, once open, the writer thread.
pub struct RecorderMain {
    setup: Setup,
    args: Args,
    specs: Vec<ChannelSpec>,
    stepped: bool,
    writer: Option<JoinHandle<Outputs>>,
    done: Arc<AtomicBool>,
}

impl Process for RecorderMain {
    type Args = Args;
    type Task = Recorder;
    type Reload = ();
    const BINARY: &'static str = "tandem-record";

    fn load(args: Args) -> Result<Self, Error> {
        let dep = DeploymentConfig::load(&args.config)?;
        if args.queue == 0 {
            return Err(format!("--queue = {}: at least 1", args.queue).into());
        }
        let specs = deployment_channels(&dep)?;
        let stepped = dep.clock_mode()? == ClockMode::Stepped;
        Ok(Self {
            setup: Setup {
                name: "tandem-record".into(),
                dep,
                config: args.config.clone(),
                duration_s: args.duration,
                phase: Phase::Record,
            },
            args,
            specs,
            stepped,
            writer: None,
            done: Arc::new(AtomicBool::new(false)),
        })
    }

    fn setup(&self) -> &Setup {
        &self.setup
    }

    /// No service thread: nothing to notify, nothing to reload.
    fn hooks(&self) -> Option<Hooks<Recorder, ()>> {
        None
    }

    fn open(&mut self, ports: &Ports) -> Result<Recorder, Error> {
        let (args, dep) = (&self.args, &self.setup.dep);
        let taps = open_all(ports, &self.specs)?;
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
        if let Some(s) = args.split_s.filter(|s| !(s.is_finite() && *s >= 1.0)) {
            return Err(format!("--split-s = {s}: at least 1 s").into());
        }
        // a scene that cannot be made costs the derived channels, never the recording
        let scene = crate::viz::Scene::of(dep, &self.specs).unwrap_or_else(|e| {
            tracing::warn!("no /tf, /joint_states, /robot_description: {e}");
            crate::viz::Scene::default()
        });
        let recording = match &args.out {
            Some(out) => {
                if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)
                        .map_err(|e| format!("{}: {e}", parent.display()))?;
                }
                Some(McapSink::create(
                    out,
                    &self.specs,
                    &meta,
                    args.split_s,
                    scene.clone(),
                )?)
            }
            None => None,
        };
        let flight = match &args.flight_dir {
            Some(dir) => {
                if !(args.flight_post_s.is_finite() && args.flight_post_s >= 0.0) {
                    return Err(
                        format!("--flight-post-s = {}: 0 s or more", args.flight_post_s).into(),
                    );
                }
                let mut cfg = FlightConfig::new(dir.clone(), args.flight_s);
                cfg.post_s = args.flight_post_s;
                let f = Flight::new(cfg, &self.specs, &meta, &dep.name, scene)?;
                tracing::info!(
                    dir = %dir.display(),
                    seconds = args.flight_s,
                    ring_mib = f.ring_bytes() as f64 / 1048576.0,
                    "flight recorder armed"
                );
                Some(f)
            }
            None => None,
        };
        let dumps = Arc::new(AtomicU64::new(0));
        let queue = Arc::new(ArrayQueue::new(args.queue));
        self.writer = Some(writer::spawn(
            Outputs::new(recording, flight, Arc::clone(&dumps)),
            Arc::clone(&queue),
            Arc::clone(&self.done),
            // real-time deployments: above ordinary work, below every loop
            (self.setup.dep.rt.mode != tandem_runtime::config::RtMode::Off)
                .then_some(writer::WRITER_FIFO_PRIORITY),
        )?);
        let n = self.specs.len();
        let mut rec = Recorder {
            taps,
            queue,
            counters: TapCounters {
                received: vec![0; n],
                queue_drops: vec![0; n],
            },
            high_water: 0,
            status: StatusReporter::open(ports, "tandem-record", source::RECORDER)?,
            backpressure: if self.stepped {
                Backpressure::Wait
            } else {
                Backpressure::Drop
            },
            dumps,
            flight_armed: args.flight_dir.is_some(),
        };
        rec.status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
        Ok(rec)
    }

    /// Below the controllers, and no memory locking: the queue is large and the writer grows.
    fn rt_config(&self) -> RtConfig {
        let mut rt_cfg = self.setup.dep.rt.clone();
        rt_cfg.priority = rt_cfg.priority.saturating_sub(10).max(1);
        rt_cfg.lock_memory = false;
        rt_cfg
    }

    fn running(&self, _: &Recorder, rt_report: &RtReport) {
        let channels = self.specs.len();
        let out = self.args.out.as_ref().map(|p| p.display().to_string());
        tracing::info!(?out, flight = ?self.args.flight_dir, channels, ?rt_report, "recording");
    }

    /// A lockstep failure still closes the file.
    fn finish(
        mut self,
        mut rec: Recorder,
        ran: Result<ProcessSummary, Error>,
    ) -> Result<(), Error> {
        let writer = self
            .writer
            .take()
            .ok_or("the writer runs once the recorder is open")?;
        let mut summary = match ran {
            Ok(s) => s,
            Err(e) => {
                self.done.store(true, Ordering::Release);
                if let Ok(Outputs {
                    recording: Some(sink),
                    ..
                }) = writer.join()
                {
                    let _ = sink.finish(&rec.counters.received, &rec.counters.queue_drops);
                }
                return Err(e);
            }
        };
        // what arrived between the last cycle and the stop (stepped: nothing runs after the last
        // tick)
        if !self.stepped {
            let now = tandem_runtime::clock::monotonic_ns();
            summary.samples_received += rec.drain(now);
        }
        self.done.store(true, Ordering::Release);
        let outputs = writer.join().map_err(|_| "the writer thread panicked")?;
        let (files, stats) = match outputs.recording {
            Some(sink) => {
                let files = sink.files().to_vec();
                (
                    files,
                    sink.finish(&rec.counters.received, &rec.counters.queue_drops)?,
                )
            }
            // flight recorder only: the loop's counts
            None => (
                Vec::new(),
                self.specs
                    .iter()
                    .enumerate()
                    .map(|(i, s)| writer::ChannelStats {
                        topic: s.topic.clone(),
                        received: rec.counters.received[i],
                        queue_drops: rec.counters.queue_drops[i],
                        rate_hz: s.rate_hz.unwrap_or(0.0),
                        ..Default::default()
                    })
                    .collect(),
            ),
        };
        let mut figures = crate::summary::RecorderSummary::of(
            self.args.out.as_deref().unwrap_or(std::path::Path::new("")),
            &files,
            self.args.queue,
            rec.high_water,
            stats,
        );
        figures.writer_cpu_s = outputs.cpu_s;
        figures.writer_fifo_priority = outputs.fifo_priority;
        figures.writer_longest_entry_ms = outputs.longest_entry_ns as f64 * 1e-6;
        figures.writer_longest_late_wake_ms = outputs.longest_late_wake_ns as f64 * 1e-6;
        figures.writer_load = if outputs.wall_s > 0.0 {
            outputs.cpu_s / outputs.wall_s
        } else {
            0.0
        };
        if let (Some(f), Some(dir)) = (&outputs.flight, &self.args.flight_dir) {
            figures.flight = Some(crate::summary::FlightSummary::of(
                f,
                dir,
                self.args.flight_s,
            ));
        }
        let drops = figures.queue_drops;
        if drops > 0 {
            tracing::warn!(drops, "queue overflow: samples were not recorded");
        }
        summary.with_kind(figures).print();
        Ok(())
    }
}
