//! The shim loop: read the device, publish its state, take the controller's command, check it,
//! condition it, and apply it — or the device's safe state when commands stop, turn invalid, or
//! the shim is stopping.
//!
//! Command watchdog: [`CommandWatchdog`] (shared with the plant): no fresh valid command for
//! `command_timeout` ⇒ safe state; resume only after `RESUME_AFTER` consecutive fresh, valid,
//! active commands.

use crate::driver::{Driver, DriverError};
use tandem_ipc::{flags, JointCommand, JointState, Limits, Validate, MAX_JOINTS};
use tandem_runtime::ports::{drain, publish, ChannelKind, PortError, Ports, Pub, Sub};
use tandem_runtime::watchdog::{Admit, CommandWatchdog};
use tandem_runtime::{Cycle, CycleTask, LoopControl, LoopMetrics};

/// Shim settings from the deployment.
#[derive(Debug, Clone)]
pub struct ShimConfig {
    pub device: String,
    pub source_id: u32,
    pub command_timeout_ns: u64,
}

/// Counters the shim reports at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ShimCounters {
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub torques_clamped: u64,
    pub safe_entries: u64,
    pub driver_errors: u64,
    pub cycles_in_safe: u64,
}

/// One shim: a driver and its ports.
pub struct Shim<D: Driver> {
    pub driver: D,
    cfg: ShimConfig,
    descriptor_pub: Pub<tandem_ipc::DeviceDescriptor>,
    descriptor: tandem_ipc::DeviceDescriptor,
    state_pub: Pub<JointState>,
    command_sub: Sub<JointCommand>,
    state: JointState,
    limits: Limits,
    torque_max: [f64; MAX_JOINTS],
    watchdog: CommandWatchdog,
    torque: [f64; MAX_JOINTS],
    seq: u64,
    pub counters: ShimCounters,
}

impl<D: Driver> Shim<D> {
    /// Opens the driver and the ports, and announces the descriptor (latched).
    pub fn open(mut driver: D, cfg: ShimConfig, ports: &Ports) -> Result<Self, String> {
        driver.open().map_err(|e| format!("driver open: {e}"))?;
        let n = &ports.names;
        let e = |e: PortError| e.to_string();
        let s = |e: tandem_ipc::NameError| e.to_string();
        let desc = driver.descriptor();
        let desc_pub = ports
            .publisher::<tandem_ipc::DeviceDescriptor>(
                &n.device_descriptor(&cfg.device).map_err(s)?,
                ChannelKind::Latched,
            )
            .map_err(e)?;
        let mut d = desc;
        d.header =
            tandem_ipc::Header::valid(1, tandem_runtime::clock::monotonic_ns(), cfg.source_id);
        publish(&desc_pub, &d);
        let state_pub = ports
            .publisher(&n.device_state(&cfg.device).map_err(s)?, ChannelKind::State)
            .map_err(e)?;
        let command_sub = ports
            .subscriber(
                &n.device_command(&cfg.device).map_err(s)?,
                ChannelKind::Command,
            )
            .map_err(e)?;
        let dof = desc.dof.min(MAX_JOINTS as u32);
        let mut limits = Limits::physical(dof);
        limits.effort_abs_max = 1e4;
        let timeout_ns = cfg.command_timeout_ns;
        Ok(Self {
            driver,
            cfg,
            descriptor_pub: desc_pub,
            descriptor: d,
            state_pub,
            command_sub,
            state: JointState::zeroed(),
            limits,
            torque_max: desc.torque_max,
            watchdog: CommandWatchdog::new(timeout_ns),
            torque: [0.0; MAX_JOINTS],
            seq: 0,
            counters: ShimCounters::default(),
        })
    }

    /// True while the device is held in its safe state.
    pub fn in_safe_state(&self) -> bool {
        self.watchdog.in_safe()
    }

    fn take_commands(&mut self, now_ns: u64, m: &mut LoopMetrics) {
        let (watchdog, limits, torque, counters) = (
            &mut self.watchdog,
            &self.limits,
            &mut self.torque,
            &mut self.counters,
        );
        let max = &self.torque_max;
        let received = drain(&self.command_sub, |c| {
            let content_ok =
                c.validate(limits).is_ok() && c.mode == tandem_ipc::command_mode::TORQUE;
            match watchdog.admit(&c.header, content_ok, now_ns) {
                Admit::Reject => counters.commands_rejected += 1,
                Admit::SafeRequested => {}
                Admit::Apply => {
                    m.record_input_age(now_ns.saturating_sub(c.header.stamp_ns));
                    for i in 0..limits.dof as usize {
                        let lim = max[i].abs();
                        let t = c.torque[i].clamp(-lim, lim);
                        if t != c.torque[i] {
                            counters.torques_clamped += 1;
                        }
                        torque[i] = t;
                    }
                }
            }
        });
        m.samples_received += received;
        m.samples_rejected = self.counters.commands_rejected;
    }
}

impl<D: Driver> CycleTask for Shim<D> {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        // 1. read the device and publish its state
        let read = self.driver.read(c.now_ns, c.dt_s, &mut self.state);
        if read.is_err() {
            self.counters.driver_errors += 1;
        }
        self.seq += 1;
        self.state.header = tandem_ipc::Header::valid(self.seq, c.now_ns, self.cfg.source_id);
        if read.is_err() {
            self.state.header.flags &= !flags::VALID;
        }
        if self.watchdog.in_safe() {
            self.state.header.flags |= flags::SAFE_STATE;
        }
        publish(&self.state_pub, &self.state);

        // 2. commands, watchdog, safe state
        self.take_commands(c.now_ns, m);
        let (in_safe, entered) = self.watchdog.update(c.now_ns);
        if entered {
            self.counters.safe_entries += 1;
            m.watchdog_trips += 1;
        }
        let wrote: Result<(), DriverError> = if in_safe {
            self.driver.safe()
        } else {
            self.driver.write(&self.torque)
        };
        if in_safe {
            self.counters.cycles_in_safe += 1;
        } else {
            self.counters.commands_applied += 1;
        }
        if wrote.is_err() {
            self.counters.driver_errors += 1;
        }
        LoopControl::Continue
    }

    /// Re-announces the descriptor at 10 Hz: a controller that starts (or restarts) after the
    /// shim learns the device's limits within 100 ms.
    fn housekeeping(&mut self, c: &Cycle, _m: &mut LoopMetrics, _overruns: u64) -> LoopControl {
        self.descriptor.header.seq += 1;
        self.descriptor.header.stamp_ns = c.now_ns;
        publish(&self.descriptor_pub, &self.descriptor);
        LoopControl::Continue
    }
}
