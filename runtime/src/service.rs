//! Running a process as a systemd service: readiness, keep-alive, status line, stop and reload.
//!
//! The loop thread only stores a few atomics (cycles, missed deadlines, readiness, safe state);
//! a separate, ordinary-priority **service thread** does everything else: it talks to systemd
//! ([`Notifier`]), and on SIGHUP re-reads the config file, validates it and hands the prepared
//! values to the loop, which applies them in housekeeping (a cycle boundary) or refuses them.
//!
//! - `READY=1` once the task's `ready` hook is true (the loop runs with valid inputs).
//! - `WATCHDOG=1` every half `WATCHDOG_USEC`, only while the loop is healthy: cycles advanced
//!   since the last check and at most [`OVERRUN_BOUND`] of the deadlines in that window missed.
//! - `STATUS=` a one-line health summary with every keep-alive (every second without watchdog).
//! - `STOPPING=1` as soon as SIGTERM/SIGINT is seen; `RELOADING=1` … `READY=1` around a reload.
//!
//! Start the service with [`Service::start`] *before* [`crate::rt::setup`], so its thread does
//! not inherit the loop's SCHED_FIFO priority and CPU affinity.

use crate::cycle::{Cycle, CycleTask, LoopControl};
use crate::metrics::LoopMetrics;
use crate::notify::Notifier;
use crate::signals::Signals;
use crate::summary::{NotifySummary, ProcessSummary, ServiceSummary, StopSummary};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Largest share of missed deadlines in a keep-alive window that still counts as healthy.
pub const OVERRUN_BOUND: f64 = 0.1;

/// How long the service thread waits for the loop to take a reload.
const RELOAD_TIMEOUT: Duration = Duration::from_secs(2);
/// Service thread poll period.
const POLL: Duration = Duration::from_millis(10);
/// STATUS= period when no watchdog is configured.
const STATUS_PERIOD: Duration = Duration::from_secs(1);

/// What the loop shares with the service thread.
#[derive(Debug, Default)]
struct Health {
    cycles: AtomicU64,
    skipped: AtomicU64,
    period_err_p999_ns: AtomicU64,
    ready: AtomicBool,
    safe: AtomicBool,
    reloads: AtomicU64,
    refusals: AtomicU64,
}

/// Process-specific answers the service needs from its task (plain functions: cheap, no
/// allocation, called from the loop).
pub struct Hooks<T, R> {
    /// The loop runs with valid inputs (READY=1 the first time this is true).
    pub ready: fn(&T) -> bool,
    /// The task's outputs this cycle are its safe outputs.
    pub safe: fn(&T) -> bool,
    /// Applies prepared reload values at a cycle boundary; `Err` keeps the old values.
    pub apply: fn(&mut T, R) -> Result<String, String>,
}

/// Re-reads and validates the config file on SIGHUP (runs on the service thread).
pub type Loader<R> = Box<dyn Fn(&Path) -> Result<R, String> + Send>;

/// What the service thread sent.
#[derive(Debug, Default, Clone, Copy)]
struct Sent {
    ready: bool,
    watchdogs: u64,
    statuses: u64,
    stopping: bool,
    unhealthy_checks: u64,
}

/// A running service thread and its channels to the loop.
pub struct Service<R> {
    health: Arc<Health>,
    enabled: bool,
    reload_rx: Option<Receiver<R>>,
    ack_tx: SyncSender<Result<String, String>>,
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<Sent>>,
}

/// The loop side: wraps the task, publishes its health, applies reloads in housekeeping.
pub struct Supervised<'a, T, R> {
    pub task: &'a mut T,
    hooks: Hooks<T, R>,
    health: Arc<Health>,
    reloads: Option<Receiver<R>>,
    acks: SyncSender<Result<String, String>>,
    skipped: u64,
    ready: bool,
    stop_cycles: u64,
    safe_stop_cycles: u64,
}

impl<R: Send + 'static> Service<R> {
    /// Starts the service thread for `process`; `loader` (None: nothing to reload) re-reads
    /// `config` on SIGHUP.
    pub fn start(
        process: &str,
        config: &Path,
        signals: &Signals,
        loader: Option<Loader<R>>,
    ) -> Result<Self, String> {
        let health = Arc::new(Health::default());
        let (reload_tx, reload_rx) = sync_channel::<R>(1);
        let (ack_tx, ack_rx) = sync_channel::<Result<String, String>>(1);
        let quit = Arc::new(AtomicBool::new(false));
        let notifier = Notifier::from_env();
        let enabled = notifier.enabled();
        let ctx = ThreadCtx {
            process: process.to_owned(),
            config: config.to_path_buf(),
            notifier,
            signals: signals.clone(),
            health: Arc::clone(&health),
            loader,
            reload_tx,
            ack_rx,
            quit: Arc::clone(&quit),
        };
        let thread = std::thread::Builder::new()
            .name("tandem-service".into())
            .spawn(move || ctx.run())
            .map_err(|e| format!("cannot start the service thread: {e}"))?;
        Ok(Self {
            health,
            enabled,
            reload_rx: Some(reload_rx),
            ack_tx,
            quit,
            thread: Some(thread),
        })
    }

    /// Wraps `task` for the loop.
    pub fn supervise<'a, T>(
        &mut self,
        task: &'a mut T,
        hooks: Hooks<T, R>,
    ) -> Supervised<'a, T, R> {
        Supervised {
            task,
            hooks,
            health: Arc::clone(&self.health),
            reloads: self.reload_rx.take(),
            acks: self.ack_tx.clone(),
            skipped: 0,
            ready: false,
            stop_cycles: 0,
            safe_stop_cycles: 0,
        }
    }

    /// Sends STOPPING=1 (if not yet), stops the thread and sets `summary.extra.service`.
    pub fn finish<T, E>(mut self, run: Supervised<'_, T, R>, summary: &mut ProcessSummary<E>) {
        self.quit.store(true, Relaxed);
        let sent = self
            .thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        let h = &self.health;
        summary.extra.service = Some(ServiceSummary {
            ready: h.ready.load(Relaxed),
            reloads: h.reloads.load(Relaxed),
            reload_refusals: h.refusals.load(Relaxed),
            stop: StopSummary {
                cycles: run.stop_cycles,
                safe_cycles: run.safe_stop_cycles,
            },
            notify: NotifySummary {
                enabled: self.enabled,
                ready_sent: sent.ready,
                watchdogs: sent.watchdogs,
                statuses: sent.statuses,
                stopping_sent: sent.stopping,
                unhealthy_checks: sent.unhealthy_checks,
            },
        });
    }
}

impl<T: CycleTask, R> CycleTask for Supervised<'_, T, R> {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let ctl = self.task.step(c, m);
        self.skipped += c.skipped;
        let h = &*self.health;
        h.cycles.store(c.index + 1, Relaxed);
        h.skipped.store(self.skipped, Relaxed);
        if !self.ready && (self.hooks.ready)(self.task) {
            self.ready = true;
            h.ready.store(true, Relaxed);
        }
        if c.stopping {
            self.stop_cycles += 1;
            self.safe_stop_cycles += u64::from((self.hooks.safe)(self.task));
        }
        ctl
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let ctl = self.task.housekeeping(c, m, overruns);
        let h = &*self.health;
        h.period_err_p999_ns
            .store(m.period_error().p999_ns, Relaxed);
        h.safe.store((self.hooks.safe)(self.task), Relaxed);
        if c.stopping {
            return ctl;
        }
        if let Some(r) = self.reloads.as_ref().and_then(|rx| rx.try_recv().ok()) {
            let result = (self.hooks.apply)(self.task, r);
            match &result {
                Ok(_) => h.reloads.fetch_add(1, Relaxed),
                Err(_) => h.refusals.fetch_add(1, Relaxed),
            };
            let _ = self.acks.try_send(result);
        }
        ctl
    }

    fn housekeeping_every(&self) -> u64 {
        self.task.housekeeping_every()
    }
}

/// Everything the service thread owns.
struct ThreadCtx<R> {
    process: String,
    config: PathBuf,
    notifier: Notifier,
    signals: Signals,
    health: Arc<Health>,
    loader: Option<Loader<R>>,
    reload_tx: SyncSender<R>,
    ack_rx: Receiver<Result<String, String>>,
    quit: Arc<AtomicBool>,
}

/// Keep-alive bookkeeping: the counters at the last check.
#[derive(Debug, Default, Clone, Copy)]
struct Window {
    cycles: u64,
    skipped: u64,
}

/// Whether the loop was healthy since `last`: cycles advanced, missed deadlines ≤ bound.
fn healthy(last: Window, now: Window) -> Result<(), String> {
    let cycles = now.cycles.saturating_sub(last.cycles);
    let missed = now.skipped.saturating_sub(last.skipped);
    if cycles == 0 {
        return Err("loop stalled: no cycle since the last check".into());
    }
    let ratio = missed as f64 / (cycles + missed) as f64;
    if ratio > OVERRUN_BOUND {
        return Err(format!(
            "{missed} of {} deadlines missed since the last check (bound {:.0} %)",
            cycles + missed,
            OVERRUN_BOUND * 100.0
        ));
    }
    Ok(())
}

impl<R> ThreadCtx<R> {
    fn window(&self) -> Window {
        Window {
            cycles: self.health.cycles.load(Relaxed),
            skipped: self.health.skipped.load(Relaxed),
        }
    }

    /// The one-line health summary for STATUS=.
    fn status(&self, state: &str) -> String {
        let h = &self.health;
        let safe = if h.safe.load(Relaxed) {
            ", outputs in safe state"
        } else {
            ""
        };
        format!(
            "{state}: {} cycles, {} deadlines missed, period error p99.9 {} us{safe}; reloads {} applied, {} refused",
            h.cycles.load(Relaxed),
            h.skipped.load(Relaxed),
            h.period_err_p999_ns.load(Relaxed) / 1000,
            h.reloads.load(Relaxed),
            h.refusals.load(Relaxed),
        )
    }

    fn run(self) -> Sent {
        let mut sent = Sent::default();
        let interval = self.notifier.watchdog_interval();
        let period = interval.unwrap_or(STATUS_PERIOD);
        let mut next = Instant::now() + period;
        let mut last = self.window();
        let mut unhealthy = false;
        loop {
            let quitting = self.quit.load(Relaxed);
            if !sent.stopping && (quitting || self.signals.stop_requested()) {
                sent.stopping = self
                    .notifier
                    .send(&format!("STOPPING=1\nSTATUS={}", self.status("stopping")));
                sent.stopping |= !self.notifier.enabled();
            }
            if quitting {
                break;
            }
            if !sent.ready && self.health.ready.load(Relaxed) {
                self.notifier
                    .send(&format!("READY=1\nSTATUS={}", self.status("running")));
                sent.ready = true;
                last = self.window();
                next = Instant::now() + period;
                tracing::info!(process = %self.process, "ready: the loop runs with valid inputs");
            }
            if Instant::now() >= next {
                next += period;
                let now = self.window();
                let health = healthy(last, now);
                last = now;
                if sent.ready && !sent.stopping {
                    match &health {
                        Ok(()) => {
                            let msg = if interval.is_some() {
                                sent.watchdogs += 1;
                                format!("WATCHDOG=1\nSTATUS={}", self.status("running"))
                            } else {
                                format!("STATUS={}", self.status("running"))
                            };
                            self.notifier.send(&msg);
                            sent.statuses += 1;
                            if unhealthy {
                                tracing::info!("loop healthy again");
                            }
                            unhealthy = false;
                        }
                        Err(why) => {
                            sent.unhealthy_checks += 1;
                            self.notifier.send(&format!(
                                "STATUS={}",
                                self.status(&format!("unhealthy ({why})"))
                            ));
                            sent.statuses += 1;
                            if !unhealthy {
                                tracing::warn!("loop unhealthy, withholding WATCHDOG=1: {why}");
                            }
                            unhealthy = true;
                        }
                    }
                }
            }
            if self.signals.take_reload() {
                self.reload();
            }
            std::thread::sleep(POLL);
        }
        sent
    }

    /// SIGHUP: load + validate on this thread, apply in the loop, log the outcome.
    fn reload(&self) {
        let t = crate::clock::monotonic_ns() / 1000;
        self.notifier
            .send(&format!("RELOADING=1\nMONOTONIC_USEC={t}"));
        let refuse = |why: &str| {
            self.health.refusals.fetch_add(1, Relaxed);
            tracing::warn!(
                "reload of {} refused, keeping the old values: {why}",
                self.config.display()
            );
        };
        match &self.loader {
            None => refuse(&format!("{} has nothing to reload", self.process)),
            Some(load) => match load(&self.config) {
                Err(e) => refuse(&e),
                Ok(r) => {
                    while self.ack_rx.try_recv().is_ok() {}
                    if self.reload_tx.try_send(r).is_err() {
                        refuse("a previous reload is still pending");
                    } else {
                        match self.ack_rx.recv_timeout(RELOAD_TIMEOUT) {
                            Ok(Ok(msg)) => {
                                tracing::info!("reloaded {}: {msg}", self.config.display())
                            }
                            // the loop counted the refusal
                            Ok(Err(e)) => tracing::warn!(
                                "reload of {} refused, keeping the old values: {e}",
                                self.config.display()
                            ),
                            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                                tracing::warn!("reload not taken by the loop (stopping?)")
                            }
                        }
                    }
                }
            },
        }
        self.notifier
            .send(&format!("READY=1\nSTATUS={}", self.status("running")));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn health_needs_progress_and_few_missed_deadlines() {
        let w = |cycles, skipped| Window { cycles, skipped };
        assert!(healthy(w(0, 0), w(500, 0)).is_ok());
        assert!(healthy(w(0, 0), w(500, 50)).is_ok());
        assert!(healthy(w(500, 0), w(500, 0)).is_err());
        let e = healthy(w(0, 0), w(100, 100)).unwrap_err();
        assert!(e.contains("100 of 200"), "{e}");
    }
}
