//! Cross-process integration tests in one binary, one module per topic: real processes over real
//! iceoryx2 shared memory. Tests run two at a time (the default of 2 test threads on this 2-core
//! machine); every deployment gets a unique name, so tests never share a resource.

mod already_running;
mod bad_input;
#[path = "../../../fuzz/src/bodies.rs"]
mod bodies;
mod budget;
mod chaos;
mod crosshost;
mod deploy;
mod door;
mod faults;
mod flight;
mod pipeline;
mod record;
mod relay;
mod scale;
mod scenarios;
mod security;
mod seed001;
mod seed001_faults;
mod seed001_wall;
mod seed003;
mod service;
mod soak;
mod status;
mod stepped;
mod table2;
mod topology;
mod viz;

/// Wall-clock runs whose assertions need the cores' time (the recorder keeps up, deadlines are
/// met, faults are detected in time) take this: no CPU-bound run beside them (a stepped run
/// beside a soak starved the soak's recorder, CI of 2026-12-23: 50 % of its samples dropped).
/// Two of them may run at once: each is a handful of 1 kHz processes, the load a light test's
/// deployment (the 85-s door run, say) has always put beside them.
pub fn wall() -> Load {
    Load::enter(Class::Wall)
}

/// CPU-bound runs (stepped, hosted, report rendering) take this: two may run at once, one per
/// core, since their results do not depend on timing; never beside a [`wall`] or [`alone`] test.
pub fn busy() -> Load {
    Load::enter(Class::Busy)
}

/// A run that compares its own timing across sub-runs (the scale table's jitter at 1, 4 and 16
/// devices) takes this: no other heavy test beside it, wall or busy.
pub fn alone() -> Load {
    Load::enter(Class::Alone)
}

/// Which heavy tests may share the machine: those of one class, except [`Class::Alone`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    Wall,
    Busy,
    Alone,
}

/// Held while a heavy test runs. Tests enter in the order they asked (a queue), so neither
/// class starves the other; the head of the queue enters when the machine is free or holds
/// its own class.
pub struct Load {
    class: Class,
    asked: std::time::Instant,
    entered: std::time::Instant,
}

struct LoadState {
    class: Option<Class>,
    holders: usize,
    /// Tickets of the tests waiting to enter, oldest first.
    queue: std::collections::VecDeque<u64>,
    next_ticket: u64,
}

static STATE: std::sync::Mutex<LoadState> = std::sync::Mutex::new(LoadState {
    class: None,
    holders: 0,
    queue: std::collections::VecDeque::new(),
    next_ticket: 0,
});
static CHANGED: std::sync::Condvar = std::sync::Condvar::new();

fn state() -> std::sync::MutexGuard<'static, LoadState> {
    STATE.lock().unwrap_or_else(|e| e.into_inner())
}

impl Load {
    fn enter(class: Class) -> Self {
        let asked = std::time::Instant::now();
        let mut s = state();
        let ticket = s.next_ticket;
        s.next_ticket += 1;
        s.queue.push_back(ticket);
        loop {
            let compatible = s.holders == 0 || (s.class == Some(class) && class != Class::Alone);
            if s.queue.front() == Some(&ticket) && compatible {
                s.queue.pop_front();
                s.class = Some(class);
                s.holders += 1;
                // the next in the queue may be able to join
                CHANGED.notify_all();
                return Load {
                    class,
                    asked,
                    entered: std::time::Instant::now(),
                };
            }
            s = CHANGED.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        // shown with a failing test's output (or with --nocapture): how long it queued and ran
        eprintln!(
            "load: {} {:?}: waited {:.1} s, held {:.1} s",
            std::thread::current().name().unwrap_or("?"),
            self.class,
            (self.entered - self.asked).as_secs_f64(),
            self.entered.elapsed().as_secs_f64()
        );
        let mut s = state();
        debug_assert_eq!(s.class, Some(self.class));
        s.holders -= 1;
        if s.holders == 0 {
            s.class = None;
        }
        CHANGED.notify_all();
    }
}
