//! Publishing and draining over real iceoryx2 shared memory: tandem's wrappers allocate nothing in
//! steady state; iceoryx2 0.10's loan allocates exactly one block per sample.

use tandem_ipc::{Header, JointState};
use tandem_runtime::alloc::{
    in_cycle_allocations, set_in_cycle, transport_allocations, CountingAlloc,
};
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn publish_and_drain_do_not_allocate() {
    let ports = Ports::open(&format!("alloc-test-{}", std::process::id()), "alloc-test").unwrap();
    let name = ports.names.plant_state("wmm").unwrap();
    let p = ports
        .publisher::<JointState>(&name, ChannelKind::State)
        .unwrap();
    let s = ports
        .subscriber::<JointState>(&name, ChannelKind::State)
        .unwrap();
    let mut js = JointState::zeroed();
    for i in 1..200u64 {
        js.header = Header::valid(i, i, 0);
        publish(&p, &js);
        drain(&s, |_| {});
    }
    let mut counts = [0u64; 2];
    let mut receive_transport = 0;
    for i in 200..1200u64 {
        js.header = Header::valid(i, i, 0);
        let a = in_cycle_allocations();
        set_in_cycle(true);
        publish(&p, &js);
        set_in_cycle(false);
        let b = in_cycle_allocations();
        let tb = transport_allocations();
        set_in_cycle(true);
        let n = drain(&s, |_| {});
        set_in_cycle(false);
        receive_transport += transport_allocations() - tb;
        assert_eq!(n, 1);
        counts[0] += b - a;
        counts[1] += in_cycle_allocations() - b;
    }
    assert_eq!(
        counts,
        [0, 0],
        "tandem's allocations in [publish, drain] over 1000 cycles"
    );
    assert_eq!(
        receive_transport, 0,
        "iceoryx2 receive allocated in steady state"
    );
    // iceoryx2's own: exactly one block per loaned sample (documented in alloc::transport)
    let t0 = transport_allocations();
    for i in 1200..2200u64 {
        js.header = Header::valid(i, i, 0);
        set_in_cycle(true);
        publish(&p, &js);
        set_in_cycle(false);
        drain(&s, |_| {});
    }
    assert_eq!(
        transport_allocations() - t0,
        1000,
        "iceoryx2 allocations per publish changed"
    );
}
