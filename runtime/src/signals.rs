//! Process signals as flags the loop polls at cycle boundaries: SIGTERM/SIGINT request a safe
//! stop, SIGHUP a reload. Handlers only set atomics (async-signal-safe).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Flags set by signal handlers.
#[derive(Clone)]
pub struct Signals {
    stop: Arc<AtomicBool>,
    reload: Arc<AtomicBool>,
}

impl Signals {
    /// Registers SIGTERM, SIGINT (stop) and SIGHUP (reload).
    pub fn install() -> std::io::Result<Self> {
        let s = Self {
            stop: Arc::new(AtomicBool::new(false)),
            reload: Arc::new(AtomicBool::new(false)),
        };
        signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&s.stop))?;
        signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&s.stop))?;
        signal_hook::flag::register(signal_hook::consts::SIGHUP, Arc::clone(&s.reload))?;
        Ok(s)
    }
    /// Flags not connected to any signal (tests, embedded use).
    pub fn detached() -> Self {
        Self {
            stop: Arc::new(AtomicBool::new(false)),
            reload: Arc::new(AtomicBool::new(false)),
        }
    }
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed)
    }
    /// True once per SIGHUP.
    pub fn take_reload(&self) -> bool {
        self.reload.swap(false, Ordering::Relaxed)
    }
}
