//! Probe: which iceoryx2 port operation allocates per call (publish / receive, with and
//! without a peer). Prints the counts; asserts nothing about iceoryx2 itself.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use tandem_ipc::JointState;
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports};

struct Counting;
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
fn note() {
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
    }
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
fn counted(f: impl FnOnce()) -> usize {
    let b = ALLOCS.with(Cell::get);
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    ALLOCS.with(Cell::get) - b
}

#[test]
fn probe_port_allocations() {
    let dep = format!("probe-{}", std::process::id());
    let ports = Ports::open(&dep, "probe").unwrap();
    let name = ports.names.plant_state().unwrap();
    let p = ports
        .publisher::<JointState>(&name, ChannelKind::State)
        .unwrap();
    let s0 = JointState::zeroed();
    for _ in 0..10 {
        publish(&p, &s0);
    }
    let a = counted(|| {
        for _ in 0..100 {
            publish(&p, &s0);
        }
    });
    let cmd = ports.names.plant_command().unwrap();
    let sub = ports
        .subscriber::<tandem_ipc::JointCommand>(&cmd, ChannelKind::Command)
        .unwrap();
    let b = counted(|| {
        for _ in 0..100 {
            drain(&sub, |_| {});
        }
    });
    let sub2 = ports
        .subscriber::<JointState>(&name, ChannelKind::State)
        .unwrap();
    let c = counted(|| {
        for _ in 0..100 {
            publish(&p, &s0);
            drain(&sub2, |_| {});
        }
    });
    let d = counted(|| {
        for _ in 0..100 {
            let l = p.loan_uninit().unwrap();
            drop(l);
        }
    });
    let e = counted(|| {
        for _ in 0..100 {
            let l = p.loan_uninit().unwrap().write_payload(s0);
            let _ = l.send();
        }
    });
    let f = counted(|| {
        for _ in 0..100 {
            let _ = p.send_copy(s0);
        }
    });
    eprintln!("PROBE send_copy {f}");
    eprintln!("PROBE loan-only {d}, loan+send {e}");
    eprintln!("PROBE publish-no-sub {a}, receive-no-pub {b}, publish+receive {c} (per 100 calls)");
}
