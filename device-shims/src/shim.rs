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
use tandem_runtime::status::StatusReporter;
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ShimCounters {
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub torques_clamped: u64,
    pub safe_entries: u64,
    pub driver_errors: u64,
    pub cycles_in_safe: u64,
}

/// The shim's command input, apart from the ports so it can be tested alone: content check
/// (count = DOF, `TORQUE` mode, finite, plausible), the [`CommandWatchdog`], and clamping to the
/// device's torque limits. What it hands the driver is always finite and within the limits.
#[derive(Debug, Clone)]
pub struct CommandInput {
    limits: Limits,
    torque_max: [f64; MAX_JOINTS],
    pub watchdog: CommandWatchdog,
    /// The torque the driver gets while the device is not in its safe state.
    pub torque: [f64; MAX_JOINTS],
    pub counters: ShimCounters,
    /// Largest |τᵢ|/τᵢ,max on the first cycle after each exit from the safe state (bumpless
    /// re-activation keeps it small).
    pub resume_torque_ratio_max: f64,
}

impl CommandInput {
    /// `torque_max` is the device descriptor's; every entry of `..dof` must be finite and ≥ 0.
    pub fn new(dof: u32, torque_max: &[f64; MAX_JOINTS], timeout_ns: u64) -> Result<Self, String> {
        if dof as usize > MAX_JOINTS {
            return Err(format!(
                "descriptor dof = {dof}: at most {MAX_JOINTS} joints"
            ));
        }
        for (i, t) in torque_max[..dof as usize].iter().enumerate() {
            if !(t.is_finite() && *t >= 0.0) {
                return Err(format!(
                    "descriptor torque_max[{i}] = {t}: a finite limit >= 0"
                ));
            }
        }
        Ok(Self {
            limits: Limits::physical(dof),
            torque_max: *torque_max,
            watchdog: CommandWatchdog::new(timeout_ns),
            torque: [0.0; MAX_JOINTS],
            counters: ShimCounters::default(),
            resume_torque_ratio_max: 0.0,
        })
    }

    /// Takes one received command.
    pub fn accept(&mut self, c: &JointCommand, now_ns: u64, m: &mut LoopMetrics) {
        let content_ok =
            c.validate(&self.limits).is_ok() && c.mode == tandem_ipc::command_mode::TORQUE;
        match self.watchdog.admit(&c.header, content_ok, now_ns) {
            Admit::Reject => self.counters.commands_rejected += 1,
            Admit::SafeRequested => {}
            Admit::Apply => {
                m.record_command_applied(now_ns, c);
                for i in 0..self.limits.dof as usize {
                    let lim = self.torque_max[i];
                    let t = c.torque[i].clamp(-lim, lim);
                    if t != c.torque[i] {
                        self.counters.torques_clamped += 1;
                    }
                    self.torque[i] = t;
                }
            }
        }
    }

    /// Watchdog update after the cycle's commands are in; true while in the safe state.
    pub fn update(&mut self, now_ns: u64, m: &mut LoopMetrics) -> bool {
        let (in_safe, entered) = self.watchdog.update(now_ns);
        if entered {
            self.counters.safe_entries += 1;
            // a trip is a timeout; the controller's own safe state (its stop) is none
            m.watchdog_trips += u64::from(!self.watchdog.entered_on_request());
        }
        if self.watchdog.just_resumed() {
            for i in 0..self.limits.dof as usize {
                if self.torque_max[i] > 0.0 {
                    let r = self.torque[i].abs() / self.torque_max[i];
                    self.resume_torque_ratio_max = self.resume_torque_ratio_max.max(r);
                }
            }
        }
        if in_safe {
            self.counters.cycles_in_safe += 1;
        } else {
            self.counters.commands_applied += 1;
        }
        in_safe
    }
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
    pub input: CommandInput,
    seq: u64,
    pub counters: ShimCounters,
    /// The ~10 Hz health record (`tandem status`), published in housekeeping.
    pub status: StatusReporter,
}

impl<D: Driver> Shim<D> {
    /// Opens the driver and the ports, and announces the descriptor (latched).
    pub fn open(mut driver: D, cfg: ShimConfig, ports: &Ports) -> Result<Self, String> {
        driver.open().map_err(|e| format!("driver open: {e}"))?;
        let n = &ports.names;
        let e = |e: PortError| e.to_string();
        let s = |e: tandem_ipc::NameError| e.to_string();
        let desc = driver.descriptor();
        let input = CommandInput::new(desc.dof, &desc.torque_max, cfg.command_timeout_ns)?;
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
        let mut status =
            StatusReporter::open(ports, &format!("tandem-shim-{}", cfg.device), cfg.source_id)
                .map_err(e)?;
        status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
        Ok(Self {
            status,
            driver,
            cfg,
            descriptor_pub: desc_pub,
            descriptor: d,
            state_pub,
            command_sub,
            state: JointState::zeroed(),
            input,
            seq: 0,
            counters: ShimCounters::default(),
        })
    }

    /// True while the device is held in its safe state.
    pub fn in_safe_state(&self) -> bool {
        self.input.watchdog.in_safe()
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
        if self.input.watchdog.in_safe() {
            self.state.header.flags |= flags::SAFE_STATE;
        }
        publish(&self.state_pub, &self.state);

        // 2. commands, watchdog, safe state
        let input = &mut self.input;
        let received = drain(&self.command_sub, |cmd| input.accept(cmd, c.now_ns, m));
        m.samples_received += received;
        m.samples_rejected = self.input.counters.commands_rejected;
        let in_safe = self.input.update(c.now_ns, m);
        let wrote: Result<(), DriverError> = if in_safe {
            self.driver.safe()
        } else {
            self.driver.write(&self.input.torque)
        };
        let driver_errors = self.counters.driver_errors;
        self.counters = self.input.counters;
        self.counters.driver_errors = driver_errors;
        if wrote.is_err() {
            self.counters.driver_errors += 1;
        }
        LoopControl::Continue
    }

    /// Publishes the status record and re-announces the descriptor at 10 Hz: a controller that
    /// starts (or restarts) after the shim learns the device's limits within 100 ms.
    ///
    /// Status `extra[]`: `[0]` safe-state entries, `[1]` commands rejected, `[2]` commands
    /// clamped to the torque limits, `[3]` the largest resume torque ratio |τ|/τ_max.
    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let r = &mut self.status.record;
        r.state_flags = if self.input.watchdog.in_safe() {
            flags::SAFE_STATE
        } else {
            0
        };
        r.extra[0] = self.counters.safe_entries as f64;
        r.extra[1] = self.counters.commands_rejected as f64;
        r.extra[2] = self.counters.torques_clamped as f64;
        r.extra[3] = self.input.resume_torque_ratio_max;
        self.status.publish(c.now_ns, m, overruns);
        self.descriptor.header.seq += 1;
        self.descriptor.header.stamp_ns = c.now_ns;
        publish(&self.descriptor_pub, &self.descriptor);
        LoopControl::Continue
    }
}
