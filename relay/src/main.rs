//! `tandem-relay`: models T1 (operator→robot) and T2 (robot→operator) between the sites.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use tandem_ipc::{source, OperatorPacket, RelaySet, RelaySetReply, RobotPacket};
use tandem_relay::impair::{Direction, RelayConfig};
use tandem_relay::run::Hop;
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{main_with, run_on_clock};
use tandem_runtime::service::{Hooks, Service};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::{alloc, config, rt, signals::Signals};
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, LoopControl, LoopMetrics};

#[global_allocator]
static ALLOC: alloc::CountingAlloc = alloc::CountingAlloc;

#[derive(Parser)]
#[command(
    name = "tandem-relay",
    about = "Delay-injection relay between the tandem sites"
)]
struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    main_with("tandem-relay", || run(Args::parse()))
}

type ControlServer =
    iceoryx2::port::server::Server<tandem_runtime::ports::Svc, RelaySet, (), RelaySetReply, ()>;

struct Relay {
    t1: Hop<OperatorPacket>,
    t2: Hop<RobotPacket>,
    status: StatusReporter,
    cfg: RelayConfig,
    control: ControlServer,
    changes: u64,
}

impl Relay {
    /// Applies a runtime change to one direction (from the next sample on).
    fn apply(&mut self, r: &RelaySet) -> Result<String, String> {
        let (dir, name) = match r.direction {
            1 => (Direction::T1, "t1"),
            2 => (Direction::T2, "t2"),
            d => return Err(format!("direction = {d}: 1 (t1) or 2 (t2)")),
        };
        let mut c = self.cfg.direction(dir).clone();
        if r.delay_ms.is_finite() {
            c.delay_ms = r.delay_ms;
        }
        if r.jitter_ms.is_finite() {
            c.jitter = if r.jitter_ms > 0.0 {
                Some(tandem_relay::JitterConfig {
                    ms: r.jitter_ms,
                    ..c.jitter.unwrap_or(tandem_relay::JitterConfig {
                        ms: 0.0,
                        distribution: Default::default(),
                        correlation: 0.0,
                    })
                })
            } else {
                None
            };
        }
        if r.loss.is_finite() {
            c.loss = if r.loss > 0.0 {
                Some(tandem_relay::LossConfig::Bernoulli { p: r.loss })
            } else {
                None
            };
        }
        c.validate()
            .map_err(|e| e.with_scope(dir.scope()).to_string())?;
        match dir {
            Direction::T1 => self.t1.link.reconfigure(&c),
            Direction::T2 => self.t2.link.reconfigure(&c),
        }
        .map_err(|e| e.with_scope(dir.scope()).to_string())?;
        let msg = format!(
            "{name}: delay {} ms, jitter {:?} ms, loss {:?}",
            c.delay_ms,
            c.jitter.map(|j| j.ms),
            c.loss
        );
        match dir {
            Direction::T1 => self.cfg.t1 = c,
            Direction::T2 => self.cfg.t2 = c,
        }
        self.changes += 1;
        Ok(msg)
    }

    /// SIGHUP: takes both directions of a re-read `[relay]` (validated, from the next sample on).
    fn reload(&mut self, cfg: RelayConfig) -> Result<String, String> {
        self.t1
            .link
            .reconfigure(&cfg.t1)
            .map_err(|e| e.with_scope(Direction::T1.scope()).to_string())?;
        if let Err(e) = self.t2.link.reconfigure(&cfg.t2) {
            // all or nothing: t1 goes back to the configuration it ran before (accepted then)
            let _ = self.t1.link.reconfigure(&self.cfg.t1);
            return Err(e.with_scope(Direction::T2.scope()).to_string());
        }
        let msg = format!("t1 {} ms, t2 {} ms", cfg.t1.delay_ms, cfg.t2.delay_ms);
        self.cfg = cfg;
        self.changes += 1;
        Ok(msg)
    }

    fn serve_control(&mut self, now_ns: u64) {
        while let Ok(Some(req)) = self.control.receive() {
            let r = *req.payload();
            let result = self.apply(&r);
            let mut reply = RelaySetReply::zeroed();
            reply.header = tandem_ipc::Header::valid(r.header.seq, now_ns, source::RELAY);
            let text = match &result {
                Ok(m) => {
                    tracing::info!("relay set: {m}");
                    reply.applied = 1;
                    m.clone()
                }
                Err(e) => {
                    tracing::warn!("relay set refused: {e}");
                    e.clone()
                }
            };
            let n = text.len().min(reply.message.len() - 1);
            reply.message[..n].copy_from_slice(&text.as_bytes()[..n]);
            let _ = req.send_copy(reply);
        }
    }
}

impl CycleTask for Relay {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let (r1, _) = self.t1.step(c.now_ns);
        let (r2, _) = self.t2.step(c.now_ns);
        m.samples_received += r1 + r2;
        LoopControl::Continue
    }
    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let e = &mut self.status.record.extra;
        e[0] = self.t1.measured.summary().p50_ms;
        e[1] = self.t2.measured.summary().p50_ms;
        e[2] = self.t1.link.len() as f64;
        e[3] = self.t2.link.len() as f64;
        self.status.publish(c.now_ns, m, overruns);
        self.serve_control(c.now_ns);
        LoopControl::Continue
    }
}

fn hop_json<
    T: Copy + tandem_relay::Corruptible + core::fmt::Debug + iceoryx2::prelude::ZeroCopySend,
>(
    h: &Hop<T>,
    configured_ms: f64,
) -> serde_json::Value {
    let st = h.link.stats();
    let m = h.measured.summary();
    let l = h.lateness.summary();
    serde_json::json!({
        "configured_delay_ms": configured_ms,
        "measured_delay_ms": { "p50": m.p50_ms, "p99": m.p99_ms, "min": m.min_ms, "max": m.max_ms, "count": m.count },
        "relay_lateness_ms": { "p50": l.p50_ms, "p99": l.p99_ms, "max": l.max_ms },
        "received": st.received, "delivered": st.delivered,
        "dropped_loss": st.dropped_loss, "dropped_rate": st.dropped_rate, "dropped_overflow": st.dropped_overflow,
        "duplicated": st.duplicated, "corrupted": st.corrupted, "reordered": st.reordered,
        "max_queue_depth": st.max_queue_depth, "publish_failures": h.publish_failures,
    })
}

fn run(args: Args) -> Result<(), String> {
    let dep = DeploymentConfig::load(&args.config).map_err(|e| e.to_string())?;
    let mut cfg: RelayConfig = config::section(&dep.relay, "relay").map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| e.to_string())?;
    if let Some(dir) = args.config.parent() {
        cfg.resolve_paths(dir);
    }
    let signals = Signals::install().map_err(|e| e.to_string())?;
    let initial = dep.clone();
    let load = move |p: &std::path::Path| reload_config(&initial, p);
    let mut service = Service::start("tandem-relay", &args.config, &signals, Some(Box::new(load)))?;
    let ports = Ports::open(&dep.name, "tandem-relay").map_err(|e| e.to_string())?;
    let mut relay = Relay {
        t1: Hop::open(&ports, &cfg, Direction::T1, dep.rate_hz)?,
        t2: Hop::open(&ports, &cfg, Direction::T2, dep.rate_hz)?,
        status: StatusReporter::open(&ports, "tandem-relay", source::RELAY)
            .map_err(|e| e.to_string())?,
        control: ports
            .relay_control()
            .map_err(|e| e.to_string())?
            .server_builder()
            .create()
            .map_err(|e| format!("relay control server: {e:?}"))?,
        cfg: cfg.clone(),
        changes: 0,
    };
    relay.status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
    let rt_report = rt::setup(&dep.rt).map_err(|e| e.to_string())?;
    tracing::info!(
        t1_ms = cfg.t1.delay_ms,
        t2_ms = cfg.t2.delay_ms,
        ?rt_report,
        "relay running"
    );

    let hooks = Hooks {
        ready: |_: &Relay| true,
        safe: |_: &Relay| true,
        apply: Relay::reload,
    };
    let mut run = service.supervise(&mut relay, hooks);
    let mut s = run_on_clock(
        "tandem-relay",
        &dep,
        &ports,
        Phase::Io,
        args.duration,
        &signals,
        &mut run,
    )?;
    service.finish(run, &mut s);
    s.extra
        .insert("t1".into(), hop_json(&relay.t1, cfg.t1.delay_ms));
    s.extra
        .insert("t2".into(), hop_json(&relay.t2, cfg.t2.delay_ms));
    s.extra
        .insert("runtime_changes".into(), relay.changes.into());
    s.extra
        .insert("t1_final_delay_ms".into(), relay.cfg.t1.delay_ms.into());
    s.extra
        .insert("t2_final_delay_ms".into(), relay.cfg.t2.delay_ms.into());
    s.print();
    Ok(())
}

/// Loads and validates the `[relay]` of a re-read deployment file (name and rate must not change).
fn reload_config(
    initial: &DeploymentConfig,
    path: &std::path::Path,
) -> Result<RelayConfig, String> {
    let dep = DeploymentConfig::load(path).map_err(|e| e.to_string())?;
    if dep.name != initial.name || dep.rate_hz != initial.rate_hz {
        return Err("name, rate_hz: cannot change at runtime (restart)".into());
    }
    let mut cfg: RelayConfig = config::section(&dep.relay, "relay").map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| e.to_string())?;
    if let Some(dir) = path.parent() {
        cfg.resolve_paths(dir);
    }
    Ok(cfg)
}
