//! The relay's hops over real iceoryx2 shared memory: one hop per `[[link]]`, each on its own
//! `teleop/<link>/tx|rx` services with its own delay; a cycle over every hop allocates nothing
//! (apart from iceoryx2's own, counted as transport).

use tandem_ipc::names::LinkEnd;
use tandem_ipc::{Header, TaskPacket};
use tandem_relay::run::Hop;
use tandem_relay::RelayConfig;
use tandem_runtime::alloc::counted;
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports, Pub, Sub};

const MS: u64 = 1_000_000;

const THREE: &str = r#"
name = "x"
[relay]
seed = 11
[[site]]
name = "a"
role = "operator"
[[site]]
name = "b"
role = "robot"
[[site]]
name = "c"
role = "robot"
[[link]]
name = "ab"
from = "a"
to = "b"
delay_ms = 3.0
[[link]]
name = "bc"
from = "b"
to = "c"
delay_ms = 5.0
[[link]]
name = "ca"
from = "c"
to = "a"
delay_ms = 8.0
"#;

struct Ends {
    tx: Pub<TaskPacket>,
    rx: Sub<TaskPacket>,
}

fn setup(tag: &str) -> (Ports, RelayConfig, Vec<Hop>, Vec<Ends>) {
    let cfg = RelayConfig::from_toml_str(THREE).unwrap();
    let ports = Ports::open(&format!("relay-{tag}-{}", std::process::id()), "relay-test").unwrap();
    let hops: Vec<Hop> = (0..cfg.links.len())
        .map(|i| Hop::open(&ports, &cfg, i, 1000.0).unwrap())
        .collect();
    let ends = cfg
        .links
        .iter()
        .map(|l| Ends {
            tx: ports
                .publisher(
                    &ports.names.link(&l.name, LinkEnd::Tx).unwrap(),
                    ChannelKind::Stream,
                )
                .unwrap(),
            rx: ports
                .subscriber(
                    &ports.names.link(&l.name, LinkEnd::Rx).unwrap(),
                    ChannelKind::Stream,
                )
                .unwrap(),
        })
        .collect();
    (ports, cfg, hops, ends)
}

fn packet(seq: u64, stamp_ns: u64) -> TaskPacket {
    let mut p = TaskPacket::zeroed();
    p.header = Header::valid(seq, stamp_ns, 1);
    p
}

#[test]
fn three_links_three_hops_each_with_its_own_delay() {
    let (_ports, cfg, mut hops, ends) = setup("hops");
    assert_eq!(
        hops.iter().map(|h| h.name.as_str()).collect::<Vec<_>>(),
        ["ab", "bc", "ca"]
    );
    let t0 = 1_000 * MS;
    // one sample into each link, every link sent at t0
    for (k, e) in ends.iter().enumerate() {
        assert!(publish(&e.tx, &packet(k as u64 + 1, t0)));
    }
    let mut arrived = [None; 3];
    for step in 0..=10u64 {
        let now = t0 + step * MS;
        for h in &mut hops {
            h.step(now);
        }
        for (k, e) in ends.iter().enumerate() {
            drain(&e.rx, |p| {
                assert_eq!(
                    p.header.seq,
                    k as u64 + 1,
                    "link {k} got another link's sample"
                );
                assert!(arrived[k].replace(step).is_none(), "link {k}: twice");
            });
        }
    }
    // each link released its sample after its own delay (3, 5, 8 ms), on its own rx service
    assert_eq!(arrived, [Some(3), Some(5), Some(8)]);
    for (h, l) in hops.iter().zip(&cfg.links) {
        let m = h.measured.summary();
        assert_eq!(m.count, 1, "{}", h.name);
        assert!((m.p50_ms - l.cfg.delay_ms).abs() < 0.5, "{}: {m:?}", h.name);
        assert_eq!(h.link.stats().delivered, 1);
    }
}

#[test]
fn a_cycle_over_every_hop_does_not_allocate() {
    let (_ports, _cfg, mut hops, ends) = setup("alloc");
    let t0 = 1_000 * MS;
    // every link's tx has a sample waiting; returns the allocations of the relay's step
    let cycle = |hops: &mut [Hop], k: u64| {
        let now = t0 + k * MS;
        for e in &ends {
            publish(&e.tx, &packet(k + 1, now));
        }
        let (_, n) = counted(|| {
            for h in hops.iter_mut() {
                h.step(now);
            }
        });
        for e in &ends {
            drain(&e.rx, |_| {});
        }
        n
    };
    for k in 0..200 {
        cycle(&mut hops, k);
    }
    let n: u64 = (200..1200).map(|k| cycle(&mut hops, k)).sum();
    assert_eq!(n, 0, "allocations in Hop::step over three hops");
    assert!(hops.iter().all(|h| h.link.stats().delivered > 900));
}
