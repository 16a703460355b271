//! tandem's publish → receive against raw iceoryx2, same payloads, same QoS, same run (issue 18).
//!
//! For each payload and the channel kind the system uses for it (`JointState`: State,
//! `JointCommand`: Command, `TaskPacket`: Stream), one iteration publishes one sample and drains
//! the subscriber in the same thread, two ways:
//!
//! * `tandem`: [`Ports`], `ports.publisher/subscriber`, [`ports::publish`] and [`ports::drain`]
//!   (digest record + transport allocation flag + loan/write/send; receive loop);
//! * `raw`: its own iceoryx2 node and service with the identical QoS numbers (read back from
//!   tandem's service, so they cannot drift),
//!   `loan_uninit()?.write_payload(v).send()` and a `receive()` loop.
//!
//! First a percentile pass (interleaved blocks of both ways, per-iteration `CLOCK_MONOTONIC`
//! into an hdrhistogram) prints p50/p99 and their ratios, also with the digest on (stepped runs);
//! then criterion (`transport/<payload>`, functions `tandem` and `raw`). Both ways run inside a
//! "cycle" (`alloc::set_in_cycle(true)`) with the counting allocator, as a process's loop does.
//!
//!   cargo bench -p tandem-runtime --bench transport
//!   TANDEM_BENCH_ITERS=1000000 cargo bench -p tandem-runtime --bench transport   (longer pass)

use criterion::{black_box, Criterion};
use hdrhistogram::Histogram;
use iceoryx2::node::Node;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe as ps;
use std::fmt::Debug;
use tandem_ipc::names::LinkEnd;
use tandem_ipc::{DeploymentName, JointCommand, JointState, ServiceNames, TaskPacket};
use tandem_runtime::clock::monotonic_ns;
use tandem_runtime::ports::{self, ChannelKind, Ports, Pub, Sub, Svc};
use tandem_runtime::{alloc, cleanup, digest};

#[global_allocator]
static A: tandem_runtime::alloc::CountingAlloc = tandem_runtime::alloc::CountingAlloc;

/// Iterations between switches from one way to the other in the percentile pass.
const BLOCK: usize = 1000;

/// A publisher and a subscriber on one service.
type Pair<T> = (Pub<T>, Sub<T>);

/// Raw iceoryx2: a node of its own deployment (own resource prefix), no tandem code on the path.
struct Raw {
    node: Node<Svc>,
    names: ServiceNames,
}

impl Raw {
    fn open(deployment: &str) -> Self {
        let names = ServiceNames::new(DeploymentName::new(deployment).expect("deployment name"));
        let config = names.iceoryx_config().expect("config");
        let node = NodeBuilder::new()
            .name(&names.node_name("raw").expect("node name"))
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .expect("raw node");
        Self { node, names }
    }

    /// A publisher and a subscriber on a raw service built with exactly the QoS numbers of
    /// tandem's service `tandem` (read back from its static config) and the buffer size of
    /// tandem's subscriber `buffer`, so the two ways cannot drift apart.
    fn ports<T: Debug + Copy + ZeroCopySend + 'static>(
        &self,
        name: &ServiceName,
        tandem: &ps::PortFactory<Svc, T, ()>,
        buffer: usize,
    ) -> Pair<T> {
        let q = tandem.static_config();
        let service = self
            .node
            .service_builder(name)
            .publish_subscribe::<T>()
            .max_publishers(q.max_publishers())
            .max_subscribers(q.max_subscribers())
            .history_size(q.history_size())
            .subscriber_max_buffer_size(q.subscriber_max_buffer_size())
            .subscriber_max_borrowed_samples(q.subscriber_max_borrowed_samples())
            .enable_safe_overflow(q.has_safe_overflow())
            .max_nodes(q.max_nodes())
            .create()
            .expect("raw service");
        let p = service.publisher_builder().create().expect("raw publisher");
        let s = service
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .expect("raw subscriber");
        assert_eq!(s.buffer_size(), buffer);
        (p, s)
    }
}

/// tandem's publisher and subscriber on `name` and a raw pair with the same QoS.
fn pairs<T: Debug + Copy + ZeroCopySend + 'static>(
    tandem: &Ports,
    raw: &Raw,
    tandem_name: &ServiceName,
    raw_name: &ServiceName,
    kind: ChannelKind,
) -> (Pair<T>, Pair<T>) {
    let service = tandem
        .service::<T>(tandem_name, kind)
        .expect("tandem service");
    let p = tandem
        .publisher(tandem_name, kind)
        .expect("tandem publisher");
    let s = tandem
        .subscriber(tandem_name, kind)
        .expect("tandem subscriber");
    let raw_pair = raw.ports(raw_name, &service, s.buffer_size());
    ((p, s), raw_pair)
}

/// One payload's two port pairs and the value they carry.
struct Case<T: Debug + Copy + ZeroCopySend + 'static> {
    name: &'static str,
    kind: ChannelKind,
    tandem: Pair<T>,
    raw: Pair<T>,
    value: T,
}

/// One publish then a drain through tandem's hot-path functions.
#[inline(never)]
fn tandem_once<T: Debug + Copy + ZeroCopySend + 'static>(p: &Pub<T>, s: &Sub<T>, v: &T) -> u64 {
    ports::publish(p, v);
    ports::drain(s, |x| {
        black_box(x);
    })
}

/// The same with iceoryx2's calls only.
#[inline(never)]
fn raw_once<T: Debug + Copy + ZeroCopySend + 'static>(p: &Pub<T>, s: &Sub<T>, v: &T) -> u64 {
    if let Ok(sample) = p.loan_uninit() {
        let _ = sample.write_payload(*v).send();
    }
    let mut n = 0;
    while let Ok(Some(sample)) = s.receive() {
        black_box(&*sample);
        n += 1;
    }
    n
}

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 1_000_000_000, 3).expect("histogram bounds")
}

/// Times `iters` iterations of `f`, one by one, into `h`.
#[inline(always)]
fn timed(h: &mut Histogram<u64>, iters: usize, mut f: impl FnMut() -> u64) {
    for _ in 0..iters {
        let t0 = monotonic_ns();
        let n = f();
        let t1 = monotonic_ns();
        debug_assert_eq!(n, 1);
        black_box(n);
        h.saturating_record((t1 - t0).max(1));
    }
}

struct Row {
    label: String,
    bytes: usize,
    tandem: Histogram<u64>,
    raw: Histogram<u64>,
    transport_allocs_per_iter: f64,
}

/// Interleaved percentile pass of one case: blocks of `BLOCK` iterations, tandem then raw.
fn percentiles<T: Debug + Copy + ZeroCopySend + 'static>(
    case: &Case<T>,
    iters: usize,
    digest_on: bool,
) -> Row {
    let (tp, ts) = &case.tandem;
    let (rp, rs) = &case.raw;
    let v = &case.value;
    // warm-up: connections made, pools touched, caches and branch predictors trained
    for _ in 0..10_000 {
        tandem_once(tp, ts, v);
        raw_once(rp, rs, v);
    }
    let (mut th, mut rh) = (histogram(), histogram());
    if digest_on {
        digest::start();
    }
    let allocs_before = alloc::transport_allocations();
    let mut done = 0;
    while done < iters {
        let n = BLOCK.min(iters - done);
        timed(&mut th, n, || tandem_once(tp, ts, v));
        timed(&mut rh, n, || raw_once(rp, rs, v));
        done += n;
    }
    let allocs = alloc::transport_allocations() - allocs_before;
    if digest_on {
        let (_, samples) = digest::value();
        digest::stop();
        assert_eq!(
            samples, iters as u64,
            "every tandem publish went into the digest"
        );
    }
    Row {
        label: format!(
            "{} {:?}{}",
            case.name,
            case.kind,
            if digest_on { " (digest on)" } else { "" }
        ),
        bytes: core::mem::size_of::<T>(),
        tandem: th,
        raw: rh,
        transport_allocs_per_iter: allocs as f64 / iters as f64,
    }
}

/// What the digest alone costs on a payload: `digest::record` (recording on), p50 ns.
fn digest_alone<T: Copy>(v: &T, iters: usize) -> u64 {
    let mut h = histogram();
    digest::start();
    timed(&mut h, iters, || {
        digest::record(black_box(v));
        1
    });
    digest::stop();
    h.value_at_quantile(0.5)
}

/// The clock's own cost: an empty timed region.
fn clock_overhead(iters: usize) -> Histogram<u64> {
    let mut h = histogram();
    timed(&mut h, iters, || 1);
    h
}

fn print_table(rows: &[Row], iters: usize, clock: &Histogram<u64>) {
    println!();
    println!(
        "transport percentile pass: {iters} iterations per way and row, interleaved in blocks of \
         {BLOCK}, one publish + drain per iteration, ns (CLOCK_MONOTONIC, empty region p50 {} / \
         p99 {} ns included)",
        clock.value_at_quantile(0.5),
        clock.value_at_quantile(0.99)
    );
    println!(
        "{:<32} {:>6} {:>11} {:>11} {:>8} {:>8} {:>9} {:>9} {:>8}",
        "payload QoS",
        "bytes",
        "tandem p50",
        "tandem p99",
        "raw p50",
        "raw p99",
        "ratio p50",
        "ratio p99",
        "t.alloc"
    );
    for r in rows {
        let (t50, t99) = (
            r.tandem.value_at_quantile(0.5),
            r.tandem.value_at_quantile(0.99),
        );
        let (r50, r99) = (r.raw.value_at_quantile(0.5), r.raw.value_at_quantile(0.99));
        println!(
            "{:<32} {:>6} {:>11} {:>11} {:>8} {:>8} {:>9.2} {:>9.2} {:>8.2}",
            r.label,
            r.bytes,
            t50,
            t99,
            r50,
            r99,
            t50 as f64 / r50 as f64,
            t99 as f64 / r99 as f64,
            r.transport_allocs_per_iter
        );
    }
    println!("(t.alloc: transport allocations counted per tandem iteration)");
}

fn criterion_case<T: Debug + Copy + ZeroCopySend + 'static>(c: &mut Criterion, case: &Case<T>) {
    let mut g = c.benchmark_group(format!("transport/{}", case.name));
    let (tp, ts) = &case.tandem;
    let (rp, rs) = &case.raw;
    let v = &case.value;
    g.bench_function("tandem", |b| b.iter(|| tandem_once(tp, ts, black_box(v))));
    g.bench_function("raw", |b| b.iter(|| raw_once(rp, rs, black_box(v))));
    g.finish();
}

fn joint_state() -> JointState {
    let mut v = JointState::zeroed();
    v.header = tandem_ipc::Header::valid(1, 1_000_000, tandem_ipc::source::PLANT);
    v.count = 11;
    v.q[..11]
        .iter_mut()
        .enumerate()
        .for_each(|(i, q)| *q = i as f64 * 0.1);
    v
}

fn joint_command() -> JointCommand {
    let mut v = JointCommand::zeroed();
    v.header = tandem_ipc::Header::valid(1, 1_000_000, tandem_ipc::source::site(0));
    v.count = 11;
    v.torque[..11].iter_mut().for_each(|t| *t = 0.5);
    v
}

fn task_packet() -> TaskPacket {
    let mut v = TaskPacket::zeroed();
    v.header = tandem_ipc::Header::valid(1, 1_000_000, tandem_ipc::source::site(0));
    v.channel_count = 2;
    for ch in &mut v.channels[..2] {
        ch.dim = 3;
        ch.x[..3].copy_from_slice(&[0.1, 0.2, 0.3]);
    }
    v
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--test" || a == "--list");
    let iters = std::env::var("TANDEM_BENCH_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 2_000 } else { 200_000 });

    let pid = std::process::id();
    let (tandem_dep, raw_dep) = (format!("bench-tandem-{pid}"), format!("bench-raw-{pid}"));
    {
        let tandem = Ports::open(&tandem_dep, "bench").expect("tandem ports");
        let raw = Raw::open(&raw_dep);
        let tn = &tandem.names;
        let rn = &raw.names;

        let state_t = tn.device_state("bench").expect("name");
        let state_r = rn.device_state("bench").expect("name");
        let (js_t, js_r) = pairs(&tandem, &raw, &state_t, &state_r, ChannelKind::State);
        let js = Case {
            name: "JointState",
            kind: ChannelKind::State,
            tandem: js_t,
            raw: js_r,
            value: joint_state(),
        };
        let cmd_t = tn.device_command("bench").expect("name");
        let cmd_r = rn.device_command("bench").expect("name");
        let (jc_t, jc_r) = pairs(&tandem, &raw, &cmd_t, &cmd_r, ChannelKind::Command);
        let jc = Case {
            name: "JointCommand",
            kind: ChannelKind::Command,
            tandem: jc_t,
            raw: jc_r,
            value: joint_command(),
        };
        let link_t = tn.link("bench", LinkEnd::Tx).expect("name");
        let link_r = rn.link("bench", LinkEnd::Tx).expect("name");
        let (tp_t, tp_r) = pairs(&tandem, &raw, &link_t, &link_r, ChannelKind::Stream);
        let tp = Case {
            name: "TaskPacket",
            kind: ChannelKind::Stream,
            tandem: tp_t,
            raw: tp_r,
            value: task_packet(),
        };

        // as in a process's cycle: allocations are counted (transport ones apart)
        alloc::set_in_cycle(true);
        let clock = clock_overhead(iters);
        let rows = vec![
            percentiles(&js, iters, false),
            percentiles(&jc, iters, false),
            percentiles(&tp, iters, false),
            percentiles(&js, iters, true),
            percentiles(&jc, iters, true),
            percentiles(&tp, iters, true),
        ];
        print_table(&rows, iters, &clock);
        println!(
            "digest::record alone, p50 ns (empty region p50 {} ns included): JointState {}, \
             JointCommand {}, TaskPacket {}",
            clock.value_at_quantile(0.5),
            digest_alone(&js.value, iters),
            digest_alone(&jc.value, iters),
            digest_alone(&tp.value, iters)
        );
        println!();

        let mut c = Criterion::default().configure_from_args();
        criterion_case(&mut c, &js);
        criterion_case(&mut c, &jc);
        criterion_case(&mut c, &tp);
        alloc::set_in_cycle(false);
        c.final_summary();
        // ports, services and both nodes dropped here
    }
    cleanup::remove_global_segment_now(&tandem_dep);
    cleanup::remove_global_segment_now(&raw_dep);
}
