//! The network side of `tandem-link`: one zenoh session per host, a network thread that sends,
//! and zenoh's own threads that receive. Nothing here runs in the 1 kHz cycle: the cycle and the
//! network meet in lock-free queues ([`Shared`]) and atomics.
//!
//! - **Data.** Each outgoing link is one zenoh publisher on `tandem/link/<name>` (best effort:
//!   congestion control `Drop`, priority `RealTime`, `express`, so no batching). On a `udp/`
//!   locator nothing is retransmitted and nothing waits behind a lost datagram; on `tcp/` a loss
//!   holds the stream for a retransmission (head-of-line), which is why `udp/` is the default.
//!   Both queues between the cycle and the network keep the newest samples.
//! - **Clock.** Every `1/ping_hz` the thread pings each peer (`tandem/clock/<peer>/ping`); the
//!   peer answers on `tandem/clock/<pinger>/pong`; [`OffsetEstimator`] turns the four stamps into
//!   the offset, its bound and both one-way delays.
//! - **Stamps.** An arriving sample's header stamp (the sender's clock) is put on this host's
//!   clock (`stamp − offset`) before it is published here: the relay, the site and the recorder
//!   then measure delays and ages as they do on one host. Its sequence number, source and flags
//!   are untouched. Samples that arrive before the offset is known are dropped and counted.
//! - **Security.** zenoh's user/password authentication: a host presents its name and the
//!   shared key, and admits only its configured peers' names with that key. Scouting (multicast
//!   and gossip) is off, and zenoh listens only on the file's `listen` locator. A frame of another
//!   deployment, wire version or payload type is refused ([`crate::frame::Refusal`]), counted and
//!   logged (the first of each kind, then every 1000th).

use crate::clock::{system_clock, Estimate, Exchange, OffsetEstimator};
use crate::frame::{Body, Codec, LinkName, Ping, Pong, Refusal, MAX_FRAME, REFUSAL_KINDS};
use crate::plan::LinkPlan;
use crossbeam::queue::ArrayQueue;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::thread::{JoinHandle, Thread};
use tandem_ipc::TaskPacket;
use tandem_runtime::clock::monotonic_ns;
use zenoh::Wait;

/// How long one session handshake may take before it is tried again, ms.
pub const OPEN_TIMEOUT_MS: u64 = 500;
/// Most peers one host's link talks to.
pub const MAX_PEERS: usize = tandem_runtime::topology::MAX_HOSTS - 1;
/// Sane exchanges before a peer's offset is trusted.
pub const SYNC_EXCHANGES: u64 = 3;
/// Exchanges the clock filter keeps per peer.
pub const FILTER_WINDOW: usize = 32;
/// Bound on the two hosts' crystals' combined frequency error, ppm (two ±50 ppm oscillators).
pub const DRIFT_PPM: f64 = 100.0;

/// A sample for the network: index into [`LinkPlan::outgoing`], the packet.
#[derive(Debug, Clone, Copy)]
pub struct Outbound {
    pub link: usize,
    pub packet: TaskPacket,
}

/// A sample from the network: index into [`LinkPlan::incoming`], the packet with its stamp on
/// this host's clock, and its network time (arrival − the sender's send time, on this clock).
#[derive(Debug, Clone, Copy)]
pub struct Inbound {
    pub link: usize,
    pub packet: TaskPacket,
    pub net_ns: u64,
}

/// A peer's link state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum State {
    /// Nothing heard from the peer yet.
    Connecting,
    /// Heard, fewer than [`SYNC_EXCHANGES`] exchanges.
    Syncing,
    /// Offset known, heard within the lost-after time.
    Up,
    /// Was up; silent for longer than the lost-after time.
    Lost,
}

impl State {
    /// The code in the status record's `extra[0]`.
    pub const fn code(self) -> f64 {
        match self {
            State::Connecting => 0.0,
            State::Syncing => 1.0,
            State::Up => 2.0,
            State::Lost => 3.0,
        }
    }
    pub fn of_code(c: f64) -> Option<Self> {
        [State::Connecting, State::Syncing, State::Up, State::Lost]
            .into_iter()
            .find(|s| s.code() == c)
    }
    pub const fn name(self) -> &'static str {
        match self {
            State::Connecting => "connecting",
            State::Syncing => "syncing",
            State::Up => "up",
            State::Lost => "lost",
        }
    }
}

/// What the network thread publishes about one peer (atomics: the cycle reads them).
#[derive(Debug, Default)]
pub struct PeerShared {
    pub offset_ns: AtomicI64,
    pub uncertainty_ns: AtomicU64,
    pub delay_out_ns: AtomicU64,
    pub delay_back_ns: AtomicU64,
    pub synced: AtomicBool,
    /// Local time anything was last heard from the peer (0: never).
    pub last_heard_ns: AtomicU64,
}

/// The cycle's and the network's common state.
pub struct Shared {
    pub to_net: ArrayQueue<Outbound>,
    pub from_net: ArrayQueue<Inbound>,
    pings: ArrayQueue<(usize, u64, Ping, u64)>,
    pongs: ArrayQueue<(usize, Pong, u64)>,
    pub peers: Vec<PeerShared>,
    /// Refused frames by [`Refusal::index`].
    pub refused: [AtomicU64; REFUSAL_KINDS],
    /// Frames from a host that is not a configured peer, or a link from the wrong peer.
    pub unknown_peer: AtomicU64,
    /// Data frames dropped because the peer's offset was not known yet.
    pub unsynced: AtomicU64,
    /// Arrived samples overwritten before the cycle took them.
    pub from_net_overwritten: AtomicU64,
    /// Frames handed to zenoh, and those it refused.
    pub sent: AtomicU64,
    pub send_errors: AtomicU64,
    stop: AtomicBool,
    thread: Mutex<Option<Thread>>,
    /// Lost-after time, ns.
    pub lost_after_ns: u64,
}

impl Shared {
    /// The network thread's handle, for waking it (taken once at open).
    pub fn thread(&self) -> Option<Thread> {
        self.thread.lock().ok().and_then(|g| g.clone())
    }

    /// The state of peer `i` at local time `now`.
    pub fn state(&self, i: usize, now: u64) -> State {
        let Some(p) = self.peers.get(i) else {
            return State::Connecting;
        };
        let heard = p.last_heard_ns.load(Relaxed);
        if heard == 0 {
            return State::Connecting;
        }
        if !p.synced.load(Relaxed) {
            return State::Syncing;
        }
        if now.saturating_sub(heard) > self.lost_after_ns {
            State::Lost
        } else {
            State::Up
        }
    }

    fn refuse(&self, r: &Refusal) {
        let n = self.refused[r.index()].fetch_add(1, Relaxed);
        if n.is_multiple_of(1000) {
            tracing::warn!(kind = r.name(), count = n + 1, "refused a frame: {r}");
        }
    }

    fn unknown(&self, what: std::fmt::Arguments) {
        let n = self.unknown_peer.fetch_add(1, Relaxed);
        if n.is_multiple_of(1000) {
            tracing::warn!(count = n + 1, "refused a frame: {what}");
        }
    }
}

/// The network thread's figures at the end, per peer.
#[derive(Debug, Clone)]
pub struct PeerFigures {
    pub estimate: Option<Estimate>,
    pub accepted: u64,
    pub rejected: u64,
    pub steps: u64,
    /// Round trip and both one-way delays of every exchange (on the final offset), ns.
    pub round_trip: hdrhistogram::Histogram<u64>,
    pub one_way_out: hdrhistogram::Histogram<u64>,
    pub one_way_back: hdrhistogram::Histogram<u64>,
}

/// A histogram of 1 ns … 100 s at 3 significant digits (allocated once; recording does not
/// allocate).
pub fn histogram() -> hdrhistogram::Histogram<u64> {
    hdrhistogram::Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("valid bounds")
}

/// The open network side: the session, its subscribers, the thread.
pub struct Net {
    pub shared: Arc<Shared>,
    thread: Option<JoinHandle<Vec<PeerFigures>>>,
    // declared subscribers live as long as the session
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
    session: zenoh::Session,
}

fn list(v: &[String]) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "[]".into())
}

/// The zenoh configuration of a plan: peer mode, scouting off, listening only where the file
/// says, connecting to the peers it names, authenticated by the shared key.
pub fn zenoh_config(
    plan: &LinkPlan,
    dictionary: &std::path::Path,
) -> Result<zenoh::Config, String> {
    let mut c = zenoh::Config::default();
    let listen: Vec<String> = plan.listen.iter().cloned().collect();
    let connect: Vec<String> = plan
        .peers
        .iter()
        .filter_map(|p| p.connect.clone())
        .collect();
    let lease = plan.network.lease_ms;
    let q = |s: &str| serde_json::to_string(s).unwrap_or_default();
    for (k, v) in [
        ("mode", q("peer")),
        ("listen/endpoints", list(&listen)),
        ("connect/endpoints", list(&connect)),
        // keep trying in the background: the peer may start later or the network come back
        ("connect/timeout_ms", "-1".into()),
        ("connect/exit_on_failure", "false".into()),
        (
            "connect/retry",
            "{ period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2 }".into(),
        ),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        (
            "transport/link/protocols",
            list(&["udp".into(), "tcp".into()]),
        ),
        ("transport/link/tx/lease", lease.to_string()),
        ("transport/link/tx/keep_alive", "4".into()),
        // a handshake lost to a cut network is retried after this, not after zenoh's 10 s
        (
            "transport/unicast/open_timeout",
            OPEN_TIMEOUT_MS.to_string(),
        ),
        (
            "transport/unicast/accept_timeout",
            OPEN_TIMEOUT_MS.to_string(),
        ),
        ("transport/auth/usrpwd/user", q(&plan.host)),
        ("transport/auth/usrpwd/password", q(&plan.key)),
        (
            "transport/auth/usrpwd/dictionary_file",
            q(&dictionary.display().to_string()),
        ),
        ("adminspace/enabled", "false".into()),
    ] {
        c.insert_json5(k, &v)
            .map_err(|e| format!("zenoh config {k} = {v}: {e}"))?;
    }
    Ok(c)
}

/// Writes the user/password dictionary (one `<peer>:<key>` line per configured peer) to a file
/// only this user can read; zenoh reads it while the session opens.
fn write_dictionary(plan: &LinkPlan) -> Result<std::path::PathBuf, String> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let path = std::env::temp_dir().join(format!(
        ".tandem-link-{}-{}-{}.dict",
        plan.deployment,
        plan.host,
        std::process::id()
    ));
    let _ = std::fs::remove_file(&path);
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    for p in &plan.peers {
        writeln!(f, "{}:{}", p.name, plan.key)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(path)
}

impl Net {
    /// Opens the session, declares every subscriber and publisher, starts the network thread.
    pub fn open(plan: &LinkPlan) -> Result<Self, String> {
        let codec = Codec::new(&plan.deployment, &plan.host)?;
        let links_out = plan
            .outgoing
            .iter()
            .map(|c| LinkName::new(&c.name))
            .collect::<Result<Vec<_>, _>>()?;
        let q = plan.network.queue;
        let shared = Arc::new(Shared {
            to_net: ArrayQueue::new(q),
            from_net: ArrayQueue::new(q),
            pings: ArrayQueue::new(16),
            pongs: ArrayQueue::new(16),
            peers: plan.peers.iter().map(|_| PeerShared::default()).collect(),
            refused: Default::default(),
            unknown_peer: AtomicU64::new(0),
            unsynced: AtomicU64::new(0),
            from_net_overwritten: AtomicU64::new(0),
            sent: AtomicU64::new(0),
            send_errors: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            thread: Mutex::new(None),
            lost_after_ns: ((3.0 / plan.network.ping_hz * 1e9) as u64).max(250_000_000),
        });
        let dict = write_dictionary(plan)?;
        let opened = zenoh_config(plan, &dict).and_then(|c| {
            zenoh::open(c)
                .wait()
                .map_err(|e| format!("zenoh session: {e}"))
        });
        let _ = std::fs::remove_file(&dict);
        let session = opened?;
        let mut subs = Vec::new();
        // data of every incoming link
        for (i, c) in plan.incoming.iter().enumerate() {
            let (sh, codec) = (Arc::clone(&shared), codec);
            let (peer, link) = (c.peer, c.name.clone());
            let peer_name = plan.peers[peer].name.clone();
            subs.push(
                session
                    .declare_subscriber(format!("tandem/link/{}", c.name))
                    .callback(move |s| {
                        let now = monotonic_ns();
                        let bytes = s.payload().to_bytes();
                        match codec.decode(&bytes) {
                            Err(r) => sh.refuse(&r),
                            Ok(f) => {
                                if f.prefix.host.as_str() != peer_name {
                                    return sh.unknown(format_args!(
                                        "link {link:?} from host {:?} (it comes from {peer_name:?})",
                                        f.prefix.host.as_str()
                                    ));
                                }
                                let Body::Data { mut packet, .. } = f.body else {
                                    return;
                                };
                                let p = &sh.peers[peer];
                                p.last_heard_ns.store(now, Relaxed);
                                if !p.synced.load(Relaxed) {
                                    sh.unsynced.fetch_add(1, Relaxed);
                                    return;
                                }
                                let est = offset_only(p.offset_ns.load(Relaxed));
                                packet.header.stamp_ns = est.to_local(packet.header.stamp_ns);
                                let net_ns = now.saturating_sub(est.to_local(f.prefix.sent_ns));
                                if sh
                                    .from_net
                                    .force_push(Inbound {
                                        link: i,
                                        packet,
                                        net_ns,
                                    })
                                    .is_some()
                                {
                                    sh.from_net_overwritten.fetch_add(1, Relaxed);
                                }
                            }
                        }
                    })
                    .wait()
                    .map_err(|e| format!("zenoh subscriber tandem/link/{}: {e}", c.name))?,
            );
        }
        // pings for this host, pongs to this host's pings
        for what in ["ping", "pong"] {
            let (sh, codec) = (Arc::clone(&shared), codec);
            let peers: Vec<String> = plan.peers.iter().map(|p| p.name.clone()).collect();
            let key = format!("tandem/clock/{}/{what}", plan.host);
            subs.push(
                session
                    .declare_subscriber(key.clone())
                    .callback(move |s| {
                        let now = monotonic_ns();
                        let bytes = s.payload().to_bytes();
                        let f = match codec.decode(&bytes) {
                            Ok(f) => f,
                            Err(r) => return sh.refuse(&r),
                        };
                        let host = f.prefix.host.as_str();
                        let Some(i) = peers.iter().position(|p| p == host) else {
                            return sh.unknown(format_args!("host {host:?} is not a peer"));
                        };
                        sh.peers[i].last_heard_ns.store(now, Relaxed);
                        match f.body {
                            Body::Ping(p) => {
                                let _ = sh.pings.force_push((i, f.prefix.seq, p, now));
                            }
                            Body::Pong(p) => {
                                let _ = sh.pongs.force_push((i, p, now));
                            }
                            Body::Data { .. } => return,
                        }
                        if let Some(t) = sh.thread() {
                            t.unpark();
                        }
                    })
                    .wait()
                    .map_err(|e| format!("zenoh subscriber {key}: {e}"))?,
            );
        }
        let data_pubs = plan
            .outgoing
            .iter()
            .map(|c| publisher(&session, format!("tandem/link/{}", c.name)))
            .collect::<Result<Vec<_>, _>>()?;
        let ping_pubs = plan
            .peers
            .iter()
            .map(|p| publisher(&session, format!("tandem/clock/{}/ping", p.name)))
            .collect::<Result<Vec<_>, _>>()?;
        let pong_pubs = plan
            .peers
            .iter()
            .map(|p| publisher(&session, format!("tandem/clock/{}/pong", p.name)))
            .collect::<Result<Vec<_>, _>>()?;
        let sender = Sender {
            shared: Arc::clone(&shared),
            codec,
            links_out,
            data_pubs,
            ping_pubs,
            pong_pubs,
            ping_period_ns: (1e9 / plan.network.ping_hz) as u64,
            peers: plan
                .peers
                .iter()
                .map(|_| PeerClock {
                    filter: OffsetEstimator::new(FILTER_WINDOW, DRIFT_PPM),
                    exchanges: Vec::with_capacity(4096),
                })
                .collect(),
            data_seq: 0,
            ping_seq: 0,
            pong_seq: 0,
            buf: Box::new([0u8; MAX_FRAME]),
        };
        let thread = std::thread::Builder::new()
            .name("link-net".into())
            .spawn(move || sender.run())
            .map_err(|e| format!("network thread: {e}"))?;
        if let Ok(mut g) = shared.thread.lock() {
            *g = Some(thread.thread().clone());
        }
        Ok(Self {
            shared,
            thread: Some(thread),
            _subs: subs,
            session,
        })
    }

    /// Stops the network thread and closes the session; the clock figures per peer.
    pub fn close(mut self) -> Vec<PeerFigures> {
        self.shared.stop.store(true, Relaxed);
        let figures = match self.thread.take() {
            Some(t) => {
                t.thread().unpark();
                t.join().unwrap_or_default()
            }
            None => Vec::new(),
        };
        let _ = self.session.close().wait();
        figures
    }
}

/// An estimate that carries only an offset (for mapping stamps).
fn offset_only(offset_ns: i64) -> Estimate {
    Estimate {
        offset_ns,
        uncertainty_ns: 0,
        source: crate::clock::Source::Exchange,
        delay_out_ns: 0,
        delay_back_ns: 0,
        round_trip_ns: 0,
        at_local_ns: 0,
    }
}

fn publisher(
    session: &zenoh::Session,
    key: String,
) -> Result<zenoh::pubsub::Publisher<'static>, String> {
    session
        .declare_publisher(key.clone())
        .congestion_control(zenoh::qos::CongestionControl::Drop)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| format!("zenoh publisher {key}: {e}"))
}

struct PeerClock {
    filter: OffsetEstimator,
    /// Every sane exchange of the run (figures at the end are taken on the final offset).
    exchanges: Vec<Exchange>,
}

/// The network thread: sends what the cycle queued, answers pings, pings, keeps the clocks.
struct Sender {
    shared: Arc<Shared>,
    codec: Codec,
    links_out: Vec<LinkName>,
    data_pubs: Vec<zenoh::pubsub::Publisher<'static>>,
    ping_pubs: Vec<zenoh::pubsub::Publisher<'static>>,
    pong_pubs: Vec<zenoh::pubsub::Publisher<'static>>,
    ping_period_ns: u64,
    peers: Vec<PeerClock>,
    data_seq: u64,
    ping_seq: u64,
    pong_seq: u64,
    buf: Box<[u8; MAX_FRAME]>,
}

impl Sender {
    fn put(&mut self, p: usize, which: u8, n: usize) {
        let publisher = match which {
            0 => self.data_pubs.get(p),
            1 => self.ping_pubs.get(p),
            _ => self.pong_pubs.get(p),
        };
        let Some(publisher) = publisher else { return };
        match publisher.put(self.buf[..n].to_vec()).wait() {
            Ok(()) => self.shared.sent.fetch_add(1, Relaxed),
            Err(_) => self.shared.send_errors.fetch_add(1, Relaxed),
        };
    }

    fn run(mut self) -> Vec<PeerFigures> {
        let mut next_ping = monotonic_ns();
        let mut states = vec![State::Connecting; self.peers.len()];
        while !self.shared.stop.load(Relaxed) {
            for (i, was) in states.iter_mut().enumerate() {
                let now = self.shared.state(i, monotonic_ns());
                if now != *was {
                    if now == State::Lost {
                        tracing::warn!(peer = i, "link to the peer lost (silent)");
                    } else {
                        tracing::info!(peer = i, from = was.name(), to = now.name(), "link state");
                    }
                    *was = now;
                }
            }
            while let Some(o) = self.shared.to_net.pop() {
                self.data_seq += 1;
                let Some(link) = self.links_out.get(o.link) else {
                    continue;
                };
                let n = self.codec.encode_data(
                    self.data_seq,
                    monotonic_ns(),
                    link,
                    &o.packet,
                    &mut self.buf,
                );
                self.put(o.link, 0, n);
            }
            while let Some((peer, seq, ping, t2)) = self.shared.pings.pop() {
                self.pong_seq += 1;
                let pong = Pong {
                    t1_ns: ping.t1_ns,
                    t2_ns: t2,
                    t3_ns: monotonic_ns(),
                    ping_seq: seq,
                    sys: system_clock(),
                };
                let n = self.codec.encode_pong(self.pong_seq, &pong, &mut self.buf);
                self.put(peer, 2, n);
            }
            while let Some((peer, pong, t4)) = self.shared.pongs.pop() {
                self.clock(peer, pong, t4);
            }
            let now = monotonic_ns();
            if now >= next_ping {
                for peer in 0..self.peers.len() {
                    self.ping_seq += 1;
                    let ping = Ping {
                        t1_ns: monotonic_ns(),
                        sys: system_clock(),
                    };
                    let n = self.codec.encode_ping(self.ping_seq, &ping, &mut self.buf);
                    self.put(peer, 1, n);
                }
                next_ping = now + self.ping_period_ns;
            }
            let wait = next_ping.saturating_sub(monotonic_ns());
            std::thread::park_timeout(std::time::Duration::from_nanos(wait));
        }
        self.figures()
    }

    /// Folds one exchange into the peer's filter and publishes the estimate.
    fn clock(&mut self, peer: usize, pong: Pong, t4: u64) {
        let Some(pc) = self.peers.get_mut(peer) else {
            return;
        };
        let e = Exchange {
            t1: pong.t1_ns,
            t2: pong.t2_ns,
            t3: pong.t3_ns,
            t4,
        };
        if !pc.filter.add(e, system_clock(), pong.sys) {
            return;
        }
        if pc.exchanges.len() < pc.exchanges.capacity() {
            pc.exchanges.push(e);
        } else {
            // a long run keeps the most recent half
            let half = pc.exchanges.len() / 2;
            pc.exchanges.drain(..half);
            pc.exchanges.push(e);
        }
        let Some(est) = pc.filter.estimate(t4) else {
            return;
        };
        let p = &self.shared.peers[peer];
        p.offset_ns.store(est.offset_ns, Relaxed);
        p.uncertainty_ns.store(est.uncertainty_ns, Relaxed);
        p.delay_out_ns.store(est.delay_out_ns, Relaxed);
        p.delay_back_ns.store(est.delay_back_ns, Relaxed);
        if pc.filter.accepted() >= SYNC_EXCHANGES && !p.synced.load(Relaxed) {
            tracing::info!(
                peer,
                offset_ns = est.offset_ns,
                uncertainty_ns = est.uncertainty_ns,
                source = %est.source,
                "clock offset to the peer known: its samples are forwarded from now on"
            );
            p.synced.store(true, Relaxed);
        }
    }

    fn figures(&self) -> Vec<PeerFigures> {
        let now = monotonic_ns();
        self.peers
            .iter()
            .map(|pc| {
                let estimate = pc.filter.estimate(now);
                let (mut rt, mut out, mut back) = (histogram(), histogram(), histogram());
                let off = estimate.map_or(0, |e| e.offset_ns) as i128;
                for e in &pc.exchanges {
                    rt.saturating_record(e.delay_ns().max(1));
                    let o = (e.t2 as i128 - e.t1 as i128 - off).max(1) as u64;
                    let b = (e.t4 as i128 - e.t3 as i128 + off).max(1) as u64;
                    out.saturating_record(o);
                    back.saturating_record(b);
                }
                PeerFigures {
                    estimate,
                    accepted: pc.filter.accepted(),
                    rejected: pc.filter.rejected(),
                    steps: pc.filter.steps(),
                    round_trip: rt,
                    one_way_out: out,
                    one_way_back: back,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    //! Real zenoh sessions on loopback, in this process: the data path, the clock, and what the
    //! link refuses (a wrong key, another deployment, another payload type, a stranger host).
    use super::*;
    use crate::frame::{Refusal, PAYLOAD_TYPE};
    use crate::plan::{Carried, NetworkConfig, Peer};
    use std::time::{Duration, Instant};

    const KEY: &str = "0123456789abcdef-loopback";

    fn free_udp_port() -> u16 {
        std::net::UdpSocket::bind("127.0.0.1:0")
            .and_then(|s| s.local_addr())
            .map(|a| a.port())
            .expect("a free port")
    }

    fn plan(dep: &str, host: &str, listen: Option<String>, peer: Peer, key: &str) -> LinkPlan {
        let (out, inn) = if host == "a" {
            ("t1", "t2")
        } else {
            ("t2", "t1")
        };
        LinkPlan {
            deployment: dep.into(),
            host: host.into(),
            listen,
            peers: vec![peer],
            outgoing: vec![Carried {
                name: out.into(),
                peer: 0,
            }],
            incoming: vec![Carried {
                name: inn.into(),
                peer: 0,
            }],
            network: NetworkConfig::default(),
            key: key.into(),
        }
    }

    fn wait_for(what: &str, mut ok: impl FnMut() -> bool) {
        let t = Instant::now();
        while !ok() {
            assert!(t.elapsed() < Duration::from_secs(10), "timed out: {what}");
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sockets of this process that accept from anyone: TCP in LISTEN, UDP not connected; as
    /// (local address hex, port).
    fn open_sockets() -> Vec<(String, u16)> {
        let inodes: Vec<String> = std::fs::read_dir("/proc/self/fd")
            .map(|rd| {
                rd.flatten()
                    .filter_map(|e| std::fs::read_link(e.path()).ok())
                    .filter_map(|l| {
                        let s = l.display().to_string();
                        s.strip_prefix("socket:[")
                            .and_then(|r| r.strip_suffix(']'))
                            .map(str::to_owned)
                    })
                    .collect()
            })
            .unwrap_or_default();
        let mut v = Vec::new();
        for f in ["tcp", "tcp6", "udp", "udp6"] {
            let text = std::fs::read_to_string(format!("/proc/self/net/{f}")).unwrap_or_default();
            for line in text.lines().skip(1) {
                let c: Vec<&str> = line.split_whitespace().collect();
                if c.len() < 10 || !inodes.iter().any(|i| i == c[9]) {
                    continue;
                }
                let (local, remote, state) = (c[1], c[2], c[3]);
                let accepts = if f.starts_with("tcp") {
                    state == "0A"
                } else {
                    remote.rsplit(':').next() == Some("0000")
                };
                if accepts {
                    let (addr, port) = local.rsplit_once(':').unwrap_or((local, "0"));
                    v.push((addr.to_owned(), u16::from_str_radix(port, 16).unwrap_or(0)));
                }
            }
        }
        v
    }

    fn loopback(hex: &str) -> bool {
        // 127.0.0.1 little-endian, or ::1 / ::ffff:127.0.0.1
        hex == "0100007F"
            || hex == "00000000000000000000000001000000"
            || hex == "0000000000000000FFFF00000100007F"
    }

    #[test]
    fn carries_samples_keeps_the_clock_and_refuses_strangers() {
        let port = free_udp_port();
        let at = format!("udp/127.0.0.1:{port}");
        let a = Net::open(&plan(
            "dep",
            "a",
            Some(at.clone()),
            Peer {
                name: "b".into(),
                connect: None,
            },
            KEY,
        ))
        .expect("a opens");
        // nothing accepts connections on a non-loopback address (zenoh's default listener
        // would be tcp/[::]:0): only the configured loopback locator
        let open = open_sockets();
        assert!(open.iter().all(|(h, _)| loopback(h)), "{open:?}");
        assert!(open.iter().any(|(_, p)| *p == port), "{open:?}");
        let to_a = || Peer {
            name: "a".into(),
            connect: Some(at.clone()),
        };
        let b = Net::open(&plan("dep", "b", None, to_a(), KEY)).expect("b opens");
        wait_for("b up", || b.shared.state(0, monotonic_ns()) == State::Up);
        wait_for("a up", || a.shared.state(0, monotonic_ns()) == State::Up);
        // one host's clock: the offset is ~0 within its bound
        let p = &b.shared.peers[0];
        let (off, unc) = (
            p.offset_ns.load(Relaxed),
            p.uncertainty_ns.load(Relaxed) as i64,
        );
        assert!(
            off.abs() <= unc && unc < 5_000_000,
            "offset {off} ± {unc} ns"
        );

        // a sample from a to b: same sequence number, stamp on b's clock
        let mut packet = tandem_ipc::TaskPacket::zeroed();
        packet.header = tandem_ipc::Header::valid(42, monotonic_ns(), 7);
        packet.channels[0].x[0] = f64::NAN;
        let sent_stamp = packet.header.stamp_ns;
        let _ = a.shared.to_net.force_push(Outbound { link: 0, packet });
        if let Some(t) = a.shared.thread() {
            t.unpark();
        }
        let mut got = None;
        wait_for("the sample at b", || {
            got = b.shared.from_net.pop();
            got.is_some()
        });
        let got = got.expect("arrived");
        assert_eq!(got.link, 0);
        assert_eq!(got.packet.header.seq, 42);
        assert_eq!(got.packet.header.source_id, 7);
        assert!(got.packet.channels[0].x[0].is_nan());
        let mapped = got.packet.header.stamp_ns as i64;
        assert!(
            (mapped - sent_stamp as i64).abs() <= unc + 1,
            "{mapped} vs {sent_stamp}"
        );
        assert!(
            got.net_ns > 0 && got.net_ns < 1_000_000_000,
            "{}",
            got.net_ns
        );

        // a wrong key, as host b or as a stranger: no session, nothing heard
        let c = Net::open(&plan("dep", "b", None, to_a(), "not-the-key-at-all-0000")).unwrap();
        let d = Net::open(&plan("dep", "c", None, to_a(), KEY)).unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        assert_eq!(c.shared.state(0, monotonic_ns()), State::Connecting);
        assert_eq!(d.shared.state(0, monotonic_ns()), State::Connecting);

        // the right key but another deployment: a session, and every frame refused, counted
        let e = Net::open(&plan("other", "b", None, to_a(), KEY)).unwrap();
        let deployment = Refusal::Deployment {
            got: crate::frame::Text::EMPTY,
            ours: crate::frame::Text::EMPTY,
        }
        .index();
        wait_for("another deployment refused", || {
            a.shared.refused[deployment].load(Relaxed) >= 3
        });
        assert_eq!(e.shared.state(0, monotonic_ns()), State::Connecting);

        // the right deployment, another payload type, and a data frame from a stranger host
        let raw_plan = plan("dep", "b", None, to_a(), KEY);
        let dict = write_dictionary(&raw_plan).unwrap();
        let raw = zenoh::open(zenoh_config(&raw_plan, &dict).unwrap())
            .wait()
            .unwrap();
        let _ = std::fs::remove_file(&dict);
        let put = publisher(&raw, "tandem/link/t2".into()).unwrap();
        let mut buf = [0u8; MAX_FRAME];
        let link = LinkName::new("t2").unwrap();
        let n = Codec::new("dep", "b").unwrap().encode_data(
            1,
            monotonic_ns(),
            &link,
            &packet,
            &mut buf,
        );
        let at_type = 4 + 2 + 1 + 1 + 48 + 32;
        assert_eq!(
            &buf[at_type..at_type + PAYLOAD_TYPE.len()],
            PAYLOAD_TYPE.as_bytes()
        );
        let mut old = buf;
        old[at_type..at_type + PAYLOAD_TYPE.len()].copy_from_slice(b"tandem.TaskPacket.v1");
        let stranger = Codec::new("dep", "x").unwrap().encode_data(
            1,
            monotonic_ns(),
            &link,
            &packet,
            &mut [0u8; MAX_FRAME],
        );
        let mut from_x = [0u8; MAX_FRAME];
        Codec::new("dep", "x")
            .unwrap()
            .encode_data(1, monotonic_ns(), &link, &packet, &mut from_x);
        let payload_type = Refusal::PayloadType {
            got: crate::frame::Text::EMPTY,
        }
        .index();
        wait_for("another payload type refused, a stranger counted", || {
            put.put(old[..n].to_vec()).wait().unwrap();
            put.put(from_x[..stranger].to_vec()).wait().unwrap();
            std::thread::sleep(Duration::from_millis(20));
            a.shared.refused[payload_type].load(Relaxed) >= 1
                && a.shared.unknown_peer.load(Relaxed) >= 1
        });
        drop(put);
        let _ = raw.close().wait();
        for n in [e, d, c, b] {
            n.close();
        }
        let figures = a.close();
        assert!(figures[0].accepted >= 3, "{:?}", figures[0].estimate);
    }
}
