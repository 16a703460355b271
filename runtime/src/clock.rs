//! Time for control code. Laws and loops never call `Instant::now()`: they get time from a
//! [`Clock`]. [`WallClock`] reads `CLOCK_MONOTONIC` and sleeps to absolute deadlines with
//! `clock_nanosleep(TIMER_ABSTIME)`; [`ManualClock`] is advanced by its owner (deterministic
//! tests); [`SteppedClock`](crate::lockstep::SteppedClock) is advanced by the deployment's
//! lockstep coordinator (stepped runs of the whole deployment).

/// A monotonic time source that can wait for an absolute deadline.
pub trait Clock {
    /// Monotonic time, ns.
    fn now_ns(&self) -> u64;
    /// Blocks until `deadline_ns` (absolute, same time base as [`Clock::now_ns`]).
    fn sleep_until(&mut self, deadline_ns: u64);
    /// True once whoever drives the clock ended the run (a stepped clock's coordinator stopped
    /// it, or vanished); the loop then stops at this cycle boundary without running the cycle.
    /// Wall and manual clocks never end.
    fn ended(&self) -> bool {
        false
    }
}

/// `CLOCK_MONOTONIC`, shared by every process on the host, so sender stamps are comparable.
#[derive(Debug, Default, Clone, Copy)]
pub struct WallClock;

/// Reads `CLOCK_MONOTONIC` in ns.
pub fn monotonic_ns() -> u64 {
    read_clock_ns(libc::CLOCK_MONOTONIC)
}

/// Reads one of the kernel's clocks, ns.
fn read_clock_ns(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec; the clocks read here always exist on Linux.
    unsafe { libc::clock_gettime(id, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// CPU time the calling thread has used, ns (`CLOCK_THREAD_CPUTIME_ID`): what a worker thread
/// (the recorder's writer) reports as its load, never a cycle's time base.
pub fn thread_cpu_ns() -> u64 {
    read_clock_ns(libc::CLOCK_THREAD_CPUTIME_ID)
}

impl Clock for WallClock {
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }
    fn sleep_until(&mut self, deadline_ns: u64) {
        let ts = libc::timespec {
            tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
            tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
        };
        loop {
            // SAFETY: valid timespec; a null remainder is allowed with TIMER_ABSTIME.
            let rc = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            if rc != libc::EINTR {
                break;
            }
        }
    }
}

/// A clock its owner advances explicitly; `sleep_until` jumps to the deadline.
#[derive(Debug, Default, Clone, Copy)]
pub struct ManualClock {
    pub now_ns: u64,
}

impl Clock for ManualClock {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }
    fn sleep_until(&mut self, deadline_ns: u64) {
        self.now_ns = self.now_ns.max(deadline_ns);
    }
}
