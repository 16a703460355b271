//! `tandem-link`'s hooks of the process skeleton ([`tandem_runtime::process`]): this host's end
//! of every link that crosses to another host.
//!
//! - The cycle drains each outgoing link's `teleop/<link>/tx` (published by this host's site)
//!   into the queue to the network thread, and publishes each arriving sample on
//!   `teleop/<link>/tx` here, where this host's relay delays it as configured and hands it to the
//!   receiving site on `teleop/<link>/rx`. No allocation, no lock, no I/O in the cycle: the
//!   network side ([`crate::net`]) runs on its own threads.
//! - Status record `extra[]` (the first peer): `extra[0]` = state (0 connecting, 1 syncing,
//!   2 up, 3 lost), `extra[1]` = clock offset (peer − here, ms), `extra[2]` = its uncertainty
//!   (µs), `extra[3]`, `extra[4]` = one-way delay here → peer and back (µs), `extra[5]` =
//!   samples sent, `extra[6]` = samples received, `extra[7]` = frames refused. `SAFE_STATE` is
//!   set while any peer is not up.
//! - Wall clock only: the hosts share no stepped clock.

use crate::net::{Net, Outbound, State};
use crate::plan::LinkPlan;
use crate::summary::{CarriedSummary, Latency, LinkSummary, PeerSummary};
use clap::Parser;
use std::path::PathBuf;
use std::sync::atomic::Ordering::Relaxed;
use std::thread::Thread;
use tandem_ipc::names::LinkEnd;
use tandem_ipc::{source, TaskPacket};
use tandem_runtime::config::{ClockMode, RtConfig};
use tandem_runtime::lockstep::Phase;
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports, Pub, Sub};
use tandem_runtime::process::{Process, Setup};
use tandem_runtime::rt::RtReport;
use tandem_runtime::service::Hooks;
use tandem_runtime::status::StatusReporter;
use tandem_runtime::ProcessSummary;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, Error, LoopControl, LoopMetrics};

#[derive(Parser)]
#[command(
    name = "tandem-link",
    about = "This host's end of the links to other hosts (over zenoh)"
)]
pub struct Args {
    /// Deployment file.
    #[arg(long)]
    config: PathBuf,
    /// This host (a `[[host]]` of the file).
    #[arg(long)]
    host: String,
    /// Stop after this many seconds (default: run until SIGTERM/SIGINT).
    #[arg(long)]
    duration: Option<f64>,
}

/// The link's cycle task.
pub struct Link {
    outs: Vec<Sub<TaskPacket>>,
    ins: Vec<Pub<TaskPacket>>,
    net: Option<Net>,
    wake: Option<Thread>,
    status: StatusReporter,
    /// Per outgoing link: samples queued, overwritten in the queue.
    queued: Vec<u64>,
    overwritten: Vec<u64>,
    /// Per incoming link: samples published, publish failures, network time (ns).
    published: Vec<u64>,
    publish_failures: Vec<u64>,
    network: Vec<hdrhistogram::Histogram<u64>>,
}

impl CycleTask for Link {
    fn step(&mut self, _: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let Some(net) = self.net.as_ref() else {
            return LoopControl::Continue;
        };
        let sh = &net.shared;
        let mut queued = false;
        for (i, s) in self.outs.iter().enumerate() {
            let (q, o) = (&mut self.queued[i], &mut self.overwritten[i]);
            m.samples_received += drain(s, |p| {
                *q += 1;
                queued = true;
                if sh
                    .to_net
                    .force_push(Outbound {
                        link: i,
                        packet: *p,
                    })
                    .is_some()
                {
                    *o += 1;
                }
            });
        }
        if queued {
            // no lock: `Thread::unpark` is an atomic swap, and a futex wake only when the
            // network thread is parked
            if let Some(t) = &self.wake {
                t.unpark();
            }
        }
        while let Some(x) = sh.from_net.pop() {
            let Some(p) = self.ins.get(x.link) else {
                continue;
            };
            if publish(p, &x.packet) {
                self.published[x.link] += 1;
            } else {
                self.publish_failures[x.link] += 1;
            }
            self.network[x.link].saturating_record(x.net_ns.max(1));
        }
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let Some(net) = self.net.as_ref() else {
            return LoopControl::Continue;
        };
        let sh = &net.shared;
        let all_up = (0..sh.peers.len()).all(|i| sh.state(i, c.now_ns) == State::Up);
        let first = sh.peers.first();
        let e = &mut self.status.record.extra;
        e[0] = sh.state(0, c.now_ns).code();
        e[1] = first.map_or(0.0, |p| p.offset_ns.load(Relaxed) as f64 * 1e-6);
        e[2] = first.map_or(0.0, |p| p.uncertainty_ns.load(Relaxed) as f64 * 1e-3);
        e[3] = first.map_or(0.0, |p| p.delay_out_ns.load(Relaxed) as f64 * 1e-3);
        e[4] = first.map_or(0.0, |p| p.delay_back_ns.load(Relaxed) as f64 * 1e-3);
        e[5] = self.queued.iter().sum::<u64>() as f64;
        e[6] = self.published.iter().sum::<u64>() as f64;
        e[7] = (sh.refused.iter().map(|r| r.load(Relaxed)).sum::<u64>()
            + sh.unknown_peer.load(Relaxed)) as f64;
        if all_up {
            self.status.record.state_flags &= !tandem_ipc::flags::SAFE_STATE;
        } else {
            self.status.record.state_flags |= tandem_ipc::flags::SAFE_STATE;
        }
        self.status.publish(c.now_ns, m, overruns);
        LoopControl::Continue
    }
}

/// A loaded `tandem-link`: this host's plan.
pub struct LinkMain {
    setup: Setup,
    plan: LinkPlan,
}

impl Process for LinkMain {
    type Args = Args;
    type Task = Link;
    type Reload = ();
    const BINARY: &'static str = "tandem-link";

    fn load(args: Args) -> Result<Self, Error> {
        let dep = DeploymentConfig::load(&args.config)?;
        if dep.clock_mode().map_err(|e| e.to_string())? != ClockMode::Wall {
            return Err(
                "clock: tandem-link runs on the wall clock (\"wall\"): hosts share \
                        no stepped clock"
                    .into(),
            );
        }
        let dir = args
            .config
            .parent()
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("."));
        let plan = LinkPlan::of(&dep, &args.host, &dir)?;
        if plan.peers.len() > crate::net::MAX_PEERS {
            return Err(format!(
                "host {:?}: {} peers, at most {}",
                plan.host,
                plan.peers.len(),
                crate::net::MAX_PEERS
            )
            .into());
        }
        Ok(Self {
            setup: Setup {
                name: "tandem-link".into(),
                dep,
                config: args.config,
                duration_s: args.duration,
                phase: Phase::Io,
            },
            plan,
        })
    }

    fn setup(&self) -> &Setup {
        &self.setup
    }

    fn hooks(&self) -> Option<Hooks<Link, ()>> {
        Some(Hooks {
            ready: |_: &Link| true,
            safe: |_: &Link| true,
            apply: |_: &mut Link, _: ()| Ok("nothing to reload".into()),
        })
    }

    fn open(&mut self, ports: &Ports) -> Result<Link, Error> {
        let n = &ports.names;
        let outs = self
            .plan
            .outgoing
            .iter()
            .map(|c| {
                let name = n.link(&c.name, LinkEnd::Tx)?;
                Ok::<_, Error>(ports.subscriber::<TaskPacket>(&name, ChannelKind::Stream)?)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let ins = self
            .plan
            .incoming
            .iter()
            .map(|c| {
                let name = n.link(&c.name, LinkEnd::Tx)?;
                Ok::<_, Error>(ports.publisher::<TaskPacket>(&name, ChannelKind::Stream)?)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let net = Net::open(&self.plan)?;
        let wake = net.shared.thread();
        let (no, ni) = (self.plan.outgoing.len(), self.plan.incoming.len());
        let mut status = StatusReporter::open(ports, "tandem-link", source::LINK)?;
        status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
        status.record.state_flags |= tandem_ipc::flags::SAFE_STATE;
        Ok(Link {
            outs,
            ins,
            net: Some(net),
            wake,
            status,
            queued: vec![0; no],
            overwritten: vec![0; no],
            published: vec![0; ni],
            publish_failures: vec![0; ni],
            network: (0..ni).map(|_| crate::net::histogram()).collect(),
        })
    }

    /// Below the controllers, and no memory locking: zenoh's runtime allocates as it goes.
    fn rt_config(&self) -> RtConfig {
        let mut rt = self.setup.dep.rt.clone();
        rt.priority = rt.priority.saturating_sub(5).max(1);
        rt.lock_memory = false;
        rt
    }

    fn running(&self, _: &Link, rt_report: &RtReport) {
        let p = &self.plan;
        tracing::info!(
            host = %p.host,
            listen = ?p.listen,
            peers = ?p.peers.iter().map(|x| (&x.name, &x.connect)).collect::<Vec<_>>(),
            out = ?p.outgoing.iter().map(|c| &c.name).collect::<Vec<_>>(),
            r#in = ?p.incoming.iter().map(|c| &c.name).collect::<Vec<_>>(),
            ?rt_report,
            "link running"
        );
    }

    fn finish(self, mut link: Link, ran: Result<ProcessSummary, Error>) -> Result<(), Error> {
        let now = tandem_runtime::clock::monotonic_ns();
        let Some(net) = link.net.take() else {
            return Err("the link's network side closed before the end of the run".into());
        };
        let states: Vec<State> = (0..self.plan.peers.len())
            .map(|i| net.shared.state(i, now))
            .collect();
        let sh = std::sync::Arc::clone(&net.shared);
        let figures = net.close();
        let mut s = LinkSummary {
            host: self.plan.host.clone(),
            unsynced: sh.unsynced.load(Relaxed),
            inbound_overwritten: sh.from_net_overwritten.load(Relaxed),
            frames_sent: sh.sent.load(Relaxed),
            send_errors: sh.send_errors.load(Relaxed),
            ..Default::default()
        };
        for (i, p) in self.plan.peers.iter().enumerate() {
            let f = figures.get(i);
            let est = f.and_then(|f| f.estimate);
            s.peers.insert(
                p.name.clone(),
                PeerSummary {
                    state: states[i].name().into(),
                    offset_ms: est.map_or(0.0, |e| e.offset_ns as f64 * 1e-6),
                    uncertainty_us: est.map_or(0.0, |e| e.uncertainty_ns as f64 * 1e-3),
                    source: est.map_or(String::new(), |e| e.source.name().into()),
                    exchanges: f.map_or(0, |f| f.accepted),
                    exchanges_rejected: f.map_or(0, |f| f.rejected),
                    clock_steps: f.map_or(0, |f| f.steps),
                    round_trip: f.map_or_else(Latency::default, |f| Latency::of(&f.round_trip)),
                    one_way_out: f.map_or_else(Latency::default, |f| Latency::of(&f.one_way_out)),
                    one_way_back: f.map_or_else(Latency::default, |f| Latency::of(&f.one_way_back)),
                },
            );
        }
        for (i, c) in self.plan.outgoing.iter().enumerate() {
            s.links.insert(
                c.name.clone(),
                CarriedSummary {
                    direction: "out".into(),
                    peer: self.plan.peers[c.peer].name.clone(),
                    samples: link.queued[i],
                    dropped_queue: link.overwritten[i],
                    ..Default::default()
                },
            );
        }
        for (i, c) in self.plan.incoming.iter().enumerate() {
            s.links.insert(
                c.name.clone(),
                CarriedSummary {
                    direction: "in".into(),
                    peer: self.plan.peers[c.peer].name.clone(),
                    samples: link.published[i],
                    publish_failures: link.publish_failures[i],
                    network: Latency::of(&link.network[i]),
                    ..Default::default()
                },
            );
        }
        for (k, r) in sh.refused.iter().enumerate() {
            s.refused
                .insert(crate::frame::Refusal::name_of(k).into(), r.load(Relaxed));
        }
        s.refused
            .insert("unknown_peer".into(), sh.unknown_peer.load(Relaxed));
        if s.refused_total() > 0 {
            tracing::warn!(refused = ?s.refused, "frames were refused");
        }
        ran?.with_kind(s).print();
        Ok(())
    }
}
