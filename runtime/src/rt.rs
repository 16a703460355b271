//! Real-time set-up of a loop thread from `[rt]`: SCHED_FIFO priority, CPU affinity and memory
//! locking, with an explicit policy (`off`, `best-effort`: warn once and run, `enforce`: fail with
//! a clear message).
//!
//! Memory locking: `mlockall(MCL_CURRENT | MCL_FUTURE)` under a small `RLIMIT_MEMLOCK` (8 MiB
//! here) makes later thread stacks and iceoryx2 shared-memory maps fail. So when the limit is
//! finite, only `MCL_CURRENT` is used, *after* all ports are open and the loop's memory is
//! allocated (call [`setup`] right before the loop), and the stack is pre-faulted; `MCL_FUTURE`
//! is added only when the limit is unlimited.

use crate::config::{RtConfig, RtMode};

/// What the RT set-up achieved (for the summary and `tandem status`).
#[derive(Debug, Clone, Default, serde::Serialize, PartialEq, Eq)]
pub struct RtReport {
    pub fifo_priority: Option<u8>,
    pub affinity: Vec<usize>,
    pub memory_locked: bool,
    /// Steps that were not permitted (best-effort mode).
    pub warnings: Vec<String>,
}

/// An RT set-up step that failed under `enforce`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtError(pub String);

impl core::fmt::Display for RtError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "rt.mode = \"enforce\": {}", self.0)
    }
}
impl std::error::Error for RtError {}

/// Puts the calling thread under SCHED_FIFO at `priority` (a worker beside a loop, e.g. the
/// recorder's writer at 1: above every ordinary process, below every loop). Unprivileged:
/// EPERM, and the error says what to grant.
pub fn set_thread_fifo(priority: u8) -> Result<(), String> {
    set_fifo(priority)
}

fn set_fifo(priority: u8) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: valid sched_param; 0 = calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "SCHED_FIFO priority {priority} not permitted ({}); run as root or grant CAP_SYS_NICE / LimitRTPRIO",
            std::io::Error::last_os_error()
        ))
    }
}

fn set_affinity(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; CPU_* macros operate on it in place.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        for &c in cpus {
            if c >= libc::CPU_SETSIZE as usize {
                return Err(format!("CPU {c} out of range"));
            }
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
            Ok(())
        } else {
            Err(format!(
                "CPU affinity {cpus:?} refused ({})",
                std::io::Error::last_os_error()
            ))
        }
    }
}

fn memlock_limit() -> Option<u64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: valid pointer.
    if unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut r) } != 0 {
        return Some(0);
    }
    if r.rlim_cur == libc::RLIM_INFINITY {
        None
    } else {
        Some(r.rlim_cur)
    }
}

#[inline(never)]
fn prefault_stack() {
    let buf = [0u8; 256 * 1024];
    std::hint::black_box(&buf);
}

fn lock_memory() -> Result<(), String> {
    prefault_stack();
    let flags = match memlock_limit() {
        None => libc::MCL_CURRENT | libc::MCL_FUTURE,
        Some(_) => libc::MCL_CURRENT,
    };
    // SAFETY: plain syscall.
    if unsafe { libc::mlockall(flags) } == 0 {
        Ok(())
    } else {
        Err(format!(
            "mlockall refused ({}); RLIMIT_MEMLOCK = {:?} bytes; raise LimitMEMLOCK",
            std::io::Error::last_os_error(),
            memlock_limit()
        ))
    }
}

/// Applies `[rt]` to the calling thread. Call once, right before the loop.
pub fn setup(cfg: &RtConfig) -> Result<RtReport, RtError> {
    let mut report = RtReport::default();
    if cfg.mode == RtMode::Off {
        return Ok(report);
    }
    let step = |r: Result<(), String>, report: &mut RtReport| -> Result<bool, RtError> {
        match r {
            Ok(()) => Ok(true),
            Err(e) if cfg.mode == RtMode::Enforce => Err(RtError(e)),
            Err(e) => {
                report.warnings.push(e);
                Ok(false)
            }
        }
    };
    if !cfg.cpus.is_empty() && step(set_affinity(&cfg.cpus), &mut report)? {
        report.affinity = cfg.cpus.clone();
    }
    if cfg.lock_memory && step(lock_memory(), &mut report)? {
        report.memory_locked = true;
    }
    if step(set_fifo(cfg.priority), &mut report)? {
        report.fifo_priority = Some(cfg.priority);
    }
    if !report.warnings.is_empty() {
        // best-effort: one warning for the whole set-up
        tracing::warn!(
            "rt = \"best-effort\": running without {}",
            report.warnings.join("; ")
        );
    }
    Ok(report)
}
