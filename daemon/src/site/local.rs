//! The operator site ("local"): serves the two haptic devices' links, runs the operator-site
//! controller, and exchanges teleoperation packets with the robot site through the relay.
//!
//! Watchdog policy: a device whose state is stale (older than `watchdog.device_timeout_ms`) or
//! whose descriptor has not arrived is INACTIVE: its command is zero torque flagged
//! `SAFE_STATE`, so the shim holds its own safe state. The robot packet is stale when older than
//! T2 + `watchdog.teleop_margin_ms`; the controller then gets `robot_fresh = false` and must hold
//! gently. An e-stop latches every device into safe state until a reset. A cycle gap longer than
//! the device timeout (this process stalled) deactivates the law for that cycle, so it
//! re-activates bumplessly. A device descriptor is used only if [`descriptor_ok`].

use super::{condition, Component, EstopLatch, InputTrack, OutputCounters, Ramp};
use crate::controller::{OperatorController, OperatorIn, OperatorOut};
use tandem_ipc::names::{Direction, LinkEnd};
use tandem_ipc::{
    command_mode, flags, source, ControlRequest, DeviceDescriptor, Header, JointCommand,
    JointState, Limits, OperatorPacket, RobotPacket, Validate, MAX_JOINTS,
};
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports, Pub, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, LoopControl, LoopMetrics};

/// One local device's link.
pub struct DeviceLink {
    pub name: String,
    state_sub: Sub<JointState>,
    cmd_pub: Pub<JointCommand>,
    desc_sub: Sub<DeviceDescriptor>,
    pub descriptor: Option<DeviceDescriptor>,
    pub track: InputTrack<JointState>,
    pub component: Component,
    cmd: JointCommand,
    seq: u64,
    /// Descriptors refused by [`descriptor_ok`].
    pub bad_descriptors: u64,
}

/// Largest torque limit a device may announce, N·m (N for prismatic joints).
pub const DESCRIPTOR_TORQUE_MAX: f64 = 1e3;

/// A descriptor the site can command by: flagged valid, 1..=`MAX_JOINTS` joints, and every
/// joint's torque limit finite in `[0, DESCRIPTOR_TORQUE_MAX]` (outputs are clamped to it, so a
/// NaN or infinite limit would let anything through).
pub fn descriptor_ok(d: &DeviceDescriptor) -> bool {
    let n = d.dof as usize;
    d.header.is_valid()
        && (1..=MAX_JOINTS).contains(&n)
        && d.torque_max[..n]
            .iter()
            .all(|t| t.is_finite() && (0.0..=DESCRIPTOR_TORQUE_MAX).contains(t))
}

/// The operator site.
pub struct LocalSite<C: OperatorController> {
    pub controller: C,
    pub devices: [Option<DeviceLink>; 2],
    robot_sub: Sub<RobotPacket>,
    pub robot: InputTrack<RobotPacket>,
    packet_pub: Pub<OperatorPacket>,
    control_sub: Sub<ControlRequest>,
    pub estop: EstopLatch,
    pub status: StatusReporter,
    pub law: Component,
    pub teleop: Component,
    input: OperatorIn,
    out: OperatorOut,
    packet_seq: u64,
    start_ns: Option<u64>,
    pub outputs: OutputCounters,
    /// A cycle gap longer than this (the device timeout) is a stall of this process, ns.
    stall_ns: u64,
    /// Cycles that followed a stall of this process (the law re-activates after each).
    pub stalls: u64,
    ramp: Ramp,
}

fn err<E: core::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Configured one-way delay of a relay direction, ms (0 if not configured).
pub fn configured_delay_ms(dep: &DeploymentConfig, dir: &str) -> f64 {
    dep.relay
        .get(dir)
        .and_then(|t| t.get("delay_ms"))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or(0.0)
}

impl<C: OperatorController> LocalSite<C> {
    pub fn open(dep: &DeploymentConfig, ports: &Ports, controller: C) -> Result<Self, String> {
        let n = &ports.names;
        let device_timeout = (dep.watchdog.device_timeout_ms * 1e6) as u64;
        let mut devices: [Option<DeviceLink>; 2] = [None, None];
        for (slot, task) in ["primary", "secondary"].iter().enumerate() {
            let Some(d) = dep.device_for_task(task) else {
                continue;
            };
            devices[slot] = Some(DeviceLink {
                name: d.name.clone(),
                state_sub: ports
                    .subscriber(&n.device_state(&d.name).map_err(err)?, ChannelKind::State)
                    .map_err(err)?,
                cmd_pub: ports
                    .publisher(
                        &n.device_command(&d.name).map_err(err)?,
                        ChannelKind::Command,
                    )
                    .map_err(err)?,
                desc_sub: ports
                    .subscriber(
                        &n.device_descriptor(&d.name).map_err(err)?,
                        ChannelKind::Latched,
                    )
                    .map_err(err)?,
                descriptor: None,
                track: InputTrack::new(JointState::zeroed(), Limits::physical(0), device_timeout),
                component: Component::default(),
                cmd: JointCommand::zeroed(),
                seq: 0,
                bad_descriptors: 0,
            });
        }
        let teleop_timeout =
            ((configured_delay_ms(dep, "t2") + dep.watchdog.teleop_margin_ms) * 1e6) as u64;
        Ok(Self {
            controller,
            devices,
            robot_sub: ports
                .subscriber(
                    &n.teleop(Direction::RobotToOperator, LinkEnd::Rx)
                        .map_err(err)?,
                    ChannelKind::Stream,
                )
                .map_err(err)?,
            robot: InputTrack::new(RobotPacket::zeroed(), Limits::physical(2), teleop_timeout),
            packet_pub: ports
                .publisher(
                    &n.teleop(Direction::OperatorToRobot, LinkEnd::Tx)
                        .map_err(err)?,
                    ChannelKind::Stream,
                )
                .map_err(err)?,
            control_sub: ports
                .subscriber(&n.control().map_err(err)?, ChannelKind::Shared)
                .map_err(err)?,
            estop: EstopLatch::default(),
            status: StatusReporter::open(ports, "tandemd-local", source::DAEMON_LOCAL)
                .map_err(err)?,
            law: Component::default(),
            teleop: Component::default(),
            input: OperatorIn::default(),
            out: OperatorOut::default(),
            packet_seq: 0,
            start_ns: None,
            outputs: OutputCounters::default(),
            stall_ns: device_timeout,
            stalls: 0,
            ramp: Ramp::new(dep.rate_hz),
        })
    }
}

impl<C: OperatorController> LocalSite<C> {
    /// The watchdog figures of the exit summary: each device link and the robot packets.
    pub fn watchdog_json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        for d in self.devices.iter().flatten() {
            let mut j = d.track.json();
            j["bad_descriptors"] = d.bad_descriptors.into();
            j["activations"] = d.component.activations.into();
            m.insert(d.name.clone(), j);
        }
        m.insert("robot_packets".into(), self.robot.json());
        m.insert("stalls".into(), self.stalls.into());
        m.into()
    }
}

impl<C: OperatorController> CycleTask for LocalSite<C> {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let now = c.now_ns;
        let t0 = *self.start_ns.get_or_insert(now);
        self.estop.poll(&self.control_sub);
        self.input.t_s = (now - t0) as f64 * 1e-9;
        self.input.dt_s = c.dt_s;

        // inputs
        let mut all_fresh = true;
        for (k, slot) in self.devices.iter_mut().enumerate() {
            let din = &mut self.input.devices[k];
            let Some(d) = slot else {
                din.fresh = false;
                continue;
            };
            drain(&d.desc_sub, |desc| {
                if descriptor_ok(desc) {
                    d.descriptor = Some(*desc);
                } else {
                    d.bad_descriptors += 1;
                }
            });
            // until the shim has announced the device, its states cannot be checked: leave them
            let Some(desc) = &d.descriptor else {
                din.fresh = false;
                all_fresh = false;
                continue;
            };
            d.track.limits = Limits::physical(desc.dof);
            let fresh = d.track.poll(&d.state_sub, now, m);
            let s = &d.track.latest;
            din.dof = s.count as usize;
            din.q = s.q;
            din.qd = s.qd;
            din.f_h = s.wrench;
            din.fresh = fresh;
            d.component.update(fresh && !self.estop.latched);
            all_fresh &= fresh;
        }
        self.input.robot_fresh = self.robot.poll(&self.robot_sub, now, m);
        self.input.robot = self.robot.latest;
        self.teleop.update(self.input.robot_fresh);

        // law: after a stall of this process (SIGSTOP, a long preemption) the law re-activates,
        // re-coupling bumplessly from the current measurement instead of acting on state that
        // moved while it was not looking
        let stalled = c.dt_s * 1e9 > self.stall_ns as f64;
        self.stalls += u64::from(stalled);
        let run = all_fresh && !self.estop.latched && !stalled;
        // stopping (SIGTERM/SIGINT): the law goes inactive, every output is the safe one
        let run = run && !c.stopping;
        if self.law.update(run) {
            self.controller.activate(&self.input);
            self.ramp.restart();
        }
        let scale = if self.law.active() {
            self.ramp.next_scale()
        } else {
            0.0
        };
        if run {
            self.controller.step(&self.input, &mut self.out);
        }

        // outputs: conditioned, gated by each device's lifecycle
        for (k, slot) in self.devices.iter_mut().enumerate() {
            let Some(d) = slot else { continue };
            // nothing to command before the device is announced
            let Some(desc) = d.descriptor else { continue };
            let dof = desc.dof as usize;
            let limit = desc.torque_max;
            d.seq += 1;
            d.cmd.header = Header::valid(d.seq, now, source::DAEMON_LOCAL);
            d.cmd.count = dof as u32;
            d.cmd.mode = command_mode::TORQUE;
            let active = d.component.active() && self.law.active();
            for (i, (t, lim)) in d.cmd.torque.iter_mut().zip(limit.iter()).enumerate() {
                *t = if active && i < dof {
                    condition(
                        self.out.torque[k][i] * scale,
                        *lim,
                        &mut self.outputs.non_finite,
                        &mut self.outputs.clamped,
                    )
                } else {
                    0.0
                };
            }
            if !active {
                d.cmd.header.flags |= flags::SAFE_STATE;
                self.outputs.sent_safe += 1;
            }
            if self.estop.latched {
                d.cmd.header.flags |= flags::ESTOP;
            }
            publish(&d.cmd_pub, &d.cmd);
            self.outputs.sent += 1;
        }
        if self.law.active() {
            // the packet leaves only if the robot site would accept it (finite, in range)
            let mut p = self.out.packet;
            p.header = Header::valid(self.packet_seq + 1, now, source::DAEMON_LOCAL);
            if p.validate(&self.robot.limits).is_ok() {
                self.packet_seq += 1;
                publish(&self.packet_pub, &p);
            } else {
                self.outputs.packets_refused += 1;
            }
        }
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let age_ms = c.now_ns.saturating_sub(self.robot.stamp_ns) as f64 * 1e-6;
        super::publish_status(
            &mut self.status,
            &self.law,
            &self.teleop,
            &self.estop,
            age_ms,
            c.now_ns,
            m,
            overruns,
        );
        LoopControl::Continue
    }
}
