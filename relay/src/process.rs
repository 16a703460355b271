//! `tandem-relay`'s hooks of the process skeleton ([`tandem_runtime::process`]): one delay-injection hop per `[[link]]` of the deployment (in a two-site file,
//! `t1` operator→robot and `t2` robot→operator).
//!
//! - Runtime control (`RelaySet`, `tandem relay set`) names the hop by its link name.
//! - SIGHUP re-reads the file and takes every hop's new impairments, all or nothing; the set of
//!   link names cannot change at runtime.
//! - Status record `extra[]` (the earlier two-direction layout, for the first two links in file
//!   order): `extra[0]`, `extra[1]` = measured delay p50 (ms) of link 0 and link 1, `extra[2]`,
//!   `extra[3]` = their queue lengths (samples); 0 where there is no such link. Further links are
//!   in the exit summary only.
//! - Exit summary: one entry per link keyed by the link name (`t1`, `t2` for a two-site file)
//!   with the configured (start-up) delay, measured delay and lateness, counters and the
//!   `final_delay_ms` after runtime changes; `runtime_changes` counts accepted changes and
//!   reloads. A link whose name is one of the process-level keys (`runtime_changes`, `service`,
//!   `lockstep`) is keyed `link/<name>` instead.

use crate::impair::RelayConfig;
use crate::run::Hop;
use clap::Parser;
use std::path::PathBuf;
use tandem_ipc::{source, RelaySet, RelaySetReply};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::Ports;
use tandem_runtime::process::{Process, Setup};
use tandem_runtime::rt::RtReport;
use tandem_runtime::service::{Hooks, Loader};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::ProcessSummary;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, Error, LoopControl, LoopMetrics};

#[derive(Parser)]
#[command(
    name = "tandem-relay",
    about = "Delay-injection relay between the tandem sites"
)]
pub struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
    /// Run only the hops arriving at this host's sites (a file with `[[host]]` entries).
    #[arg(long)]
    host: Option<String>,
}

type ControlServer =
    iceoryx2::port::server::Server<tandem_runtime::ports::Svc, RelaySet, (), RelaySetReply, ()>;

/// The relay's cycle task: every hop, the status record and the runtime-control server.
pub struct Relay {
    /// One hop per link, in the order of `cfg.links`.
    hops: Vec<Hop>,
    status: StatusReporter,
    /// What every hop runs now (its `links` in the order of `hops`).
    cfg: RelayConfig,
    control: ControlServer,
    changes: u64,
}

/// `t1 50 ms, t2 70 ms` (or `no links`).
fn delays(cfg: &RelayConfig) -> String {
    if cfg.links.is_empty() {
        return "no links".into();
    }
    cfg.links
        .iter()
        .map(|l| format!("{} {} ms", l.name, l.cfg.delay_ms))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Relay {
    /// Applies a runtime change to one hop, named by its link (from the next sample on).
    fn apply(&mut self, r: &RelaySet) -> Result<String, String> {
        let name = tandem_ipc::read_name(&r.link);
        let Some(i) = self.cfg.position(&name) else {
            return Err(if self.cfg.links.is_empty() {
                format!("link {name:?}: this relay runs no links")
            } else {
                format!("link {name:?}: one of {:?}", self.cfg.names())
            });
        };
        let mut c = self.cfg.links[i].cfg.clone();
        if r.delay_ms.is_finite() {
            c.delay_ms = r.delay_ms;
        }
        if r.jitter_ms.is_finite() {
            c.jitter = if r.jitter_ms > 0.0 {
                Some(crate::JitterConfig {
                    ms: r.jitter_ms,
                    ..c.jitter.unwrap_or(crate::JitterConfig {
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
                Some(crate::LossConfig::Bernoulli { p: r.loss })
            } else {
                None
            };
        }
        let scoped = |e: crate::ConfigError| e.in_link(i, &name).to_string();
        c.validate().map_err(scoped)?;
        self.hops[i].link.reconfigure(&c).map_err(scoped)?;
        self.hops[i].set_delay(c.delay_ms);
        let msg = format!(
            "{name}: delay {} ms, jitter {:?} ms, loss {:?}",
            c.delay_ms,
            c.jitter.map(|j| j.ms),
            c.loss
        );
        self.cfg.links[i].cfg = c;
        self.changes += 1;
        Ok(msg)
    }

    /// SIGHUP: takes every hop's impairments of a re-read file (validated, from the next sample
    /// on), all or nothing. The links are matched by name; the set of names cannot change.
    fn reload(&mut self, new: RelayConfig) -> Result<String, String> {
        let mut old_names = self.cfg.names();
        let mut new_names = new.names();
        old_names.sort_unstable();
        new_names.sort_unstable();
        if old_names != new_names {
            return Err(format!(
                "links {:?} -> {:?}: the set of links cannot change at runtime (restart)",
                self.cfg.names(),
                new.names()
            ));
        }
        // The new configuration in the order of the hops.
        let mut next = RelayConfig {
            seed: new.seed,
            links: Vec::with_capacity(self.hops.len()),
        };
        for k in 0..self.hops.len() {
            let i = new.position(&self.hops[k].name).expect("same set of names");
            let l = &new.links[i];
            if let Err(e) = self.hops[k].link.reconfigure(&l.cfg) {
                // all or nothing: the hops already changed go back to the configuration they ran
                // before (accepted then)
                for (h, old) in self.hops[..k].iter_mut().zip(&self.cfg.links) {
                    let _ = h.link.reconfigure(&old.cfg);
                    h.set_delay(old.cfg.delay_ms);
                }
                return Err(e.in_link(i, &l.name).to_string());
            }
            self.hops[k].set_delay(l.cfg.delay_ms);
            next.links.push(l.clone());
        }
        if next.seed != self.cfg.seed {
            tracing::warn!(
                "relay.seed: a new seed takes effect at restart (the random streams are kept)"
            );
        }
        let msg = delays(&next);
        self.cfg = next;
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
        for h in &mut self.hops {
            let (received, _) = h.step(c.now_ns);
            m.samples_received += received;
        }
        LoopControl::Continue
    }
    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        // extra[0..2]: measured p50 of links 0 and 1; extra[2..4]: their queue lengths.
        let e = &mut self.status.record.extra;
        for (k, h) in self.hops.iter().take(2).enumerate() {
            e[k] = h.measured.summary().p50_ms;
            e[2 + k] = h.link.len() as f64;
        }
        self.status.publish(c.now_ns, m, overruns);
        self.serve_control(c.now_ns);
        LoopControl::Continue
    }
}

/// The relay's configuration of a deployment file, relative trace paths resolved against the
/// file's directory; with `host`, only the hops arriving at that host's sites.
fn relay_config(
    dep: &DeploymentConfig,
    path: &std::path::Path,
    host: Option<&str>,
) -> Result<RelayConfig, Error> {
    let mut cfg = RelayConfig::from_deployment(dep)?;
    if let Some(h) = host {
        if dep.host(h).is_none() {
            return Err(format!(
                "--host {h:?}: one of {:?}",
                dep.hosts
                    .iter()
                    .map(|h| h.name.as_str())
                    .collect::<Vec<_>>()
            )
            .into());
        }
        cfg.links
            .retain(|l| dep.link(&l.name).is_some_and(|x| dep.on_host(&x.to, host)));
    }
    if let Some(dir) = path.parent() {
        cfg.resolve_paths(dir);
    }
    Ok(cfg)
}

/// A loaded `tandem-relay`: every hop's start-up configuration.
pub struct RelayMain {
    setup: Setup,
    cfg: RelayConfig,
    /// `--host`: the host whose arriving hops this relay runs.
    host: Option<String>,
}

impl Process for RelayMain {
    type Args = Args;
    type Task = Relay;
    type Reload = RelayConfig;
    const BINARY: &'static str = "tandem-relay";

    fn load(args: Args) -> Result<Self, Error> {
        let dep = DeploymentConfig::load(&args.config)?;
        let cfg = relay_config(&dep, &args.config, args.host.as_deref())?;
        Ok(Self {
            setup: Setup {
                name: "tandem-relay".into(),
                dep,
                config: args.config,
                duration_s: args.duration,
                phase: Phase::Io,
            },
            cfg,
            host: args.host,
        })
    }

    fn setup(&self) -> &Setup {
        &self.setup
    }

    fn hooks(&self) -> Option<Hooks<Relay, RelayConfig>> {
        Some(Hooks {
            ready: |_: &Relay| true,
            safe: |_: &Relay| true,
            apply: Relay::reload,
        })
    }

    fn loader(&mut self) -> Option<Loader<RelayConfig>> {
        let initial = self.setup.dep.clone();
        let host = self.host.clone();
        Some(Box::new(move |p: &std::path::Path| {
            reload_config(&initial, p, host.as_deref()).map_err(String::from)
        }))
    }

    fn open(&mut self, ports: &Ports) -> Result<Relay, Error> {
        let (dep, cfg) = (&self.setup.dep, &self.cfg);
        let hops = (0..cfg.links.len())
            .map(|i| {
                let hop = Hop::open(ports, cfg, i, dep.rate_hz)?;
                let crosses = dep.link(&hop.name).is_some_and(|l| dep.crosses_hosts(l));
                Ok::<_, Error>(if crosses {
                    hop.across_hosts(cfg.links[i].cfg.delay_ms)
                } else {
                    hop
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut relay = Relay {
            hops,
            status: StatusReporter::open(ports, "tandem-relay", source::RELAY)?,
            control: ports
                .relay_control()?
                .server_builder()
                .create()
                .map_err(|e| format!("relay control server: {e:?}"))?,
            cfg: cfg.clone(),
            changes: 0,
        };
        relay.status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
        Ok(relay)
    }

    fn running(&self, _: &Relay, rt_report: &RtReport) {
        if self.cfg.links.is_empty() {
            tracing::info!(
                ?rt_report,
                "relay running idle: the deployment has no links (no [[link]] entries)"
            );
        } else {
            tracing::info!(links = %delays(&self.cfg), ?rt_report, "relay running");
        }
    }

    fn finish(self, relay: Relay, ran: Result<ProcessSummary, Error>) -> Result<(), Error> {
        ran?.with_kind(crate::summary::RelaySummary::of(
            &relay.hops,
            &self.cfg,
            &relay.cfg,
            relay.changes,
        ))
        .print();
        Ok(())
    }
}

/// Loads and validates the relay's part of a re-read deployment file (name and rate must not
/// change; the set of links is checked by [`Relay::reload`]).
fn reload_config(
    initial: &DeploymentConfig,
    path: &std::path::Path,
    host: Option<&str>,
) -> Result<RelayConfig, Error> {
    let dep = DeploymentConfig::load(path)?;
    if dep.name != initial.name || dep.rate_hz != initial.rate_hz {
        return Err("name, rate_hz: cannot change at runtime (restart)".into());
    }
    relay_config(&dep, path, host)
}
