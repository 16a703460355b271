//! The operator site ("local"): serves the two haptic devices' links, runs the operator-site
//! controller, and exchanges teleoperation packets with the robot site through the relay.
//!
//! Watchdog policy: a device whose state is stale (older than `watchdog.device_timeout_ms`) or
//! whose descriptor has not arrived is INACTIVE: its command is zero torque flagged
//! `SAFE_STATE`, so the shim holds its own safe state. The robot packet is stale when older than
//! T2 + `watchdog.teleop_margin_ms`; the controller then gets `robot_fresh = false` and must hold
//! gently. An e-stop latches every device into safe state until a reset.

use super::{condition, Component, EstopLatch, InputTrack, OutputCounters};
use crate::controller::{OperatorController, OperatorIn, OperatorOut};
use tandem_ipc::names::{Direction, LinkEnd};
use tandem_ipc::{
    command_mode, flags, source, ControlRequest, DeviceDescriptor, Header, JointCommand,
    JointState, Limits, OperatorPacket, RobotPacket, MAX_JOINTS,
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
        })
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
                if desc.header.is_valid() && (desc.dof as usize) <= MAX_JOINTS {
                    d.descriptor = Some(*desc);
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

        // law
        let run = all_fresh && !self.estop.latched;
        if self.law.update(run) {
            self.controller.activate(&self.input);
        }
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
                        self.out.torque[k][i],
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
            self.packet_seq += 1;
            let mut p = self.out.packet;
            p.header = Header::valid(self.packet_seq, now, source::DAEMON_LOCAL);
            publish(&self.packet_pub, &p);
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
