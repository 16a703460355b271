//! The robot site ("remote"): serves the WMM plant link, runs the robot-site controller and
//! exchanges teleoperation packets with the operator site through the relay.
//!
//! Watchdog policy: a stale plant state (older than `watchdog.plant_timeout_ms`) makes the law
//! INACTIVE and the command is flagged `SAFE_STATE` with zero wheel speeds and zero torques, so
//! the plant holds its own safe state (arm damped, wheels stopped). The operator packet is
//! stale when older than T1 + `watchdog.teleop_margin_ms`; the controller then gets
//! `operator_fresh = false` and must hold the EE and MP. A cycle gap longer than the plant
//! timeout (this process stalled) deactivates the law for that cycle, so it re-activates
//! bumplessly.

use super::local::configured_delay_ms;
use super::{condition, Component, EstopLatch, InputTrack, OutputCounters, Ramp};
use crate::controller::{RobotController, RobotIn, RobotOut};
use tandem_ipc::names::{Direction, LinkEnd};
use tandem_ipc::{
    command_mode, flags, source, ControlRequest, Header, JointCommand, JointState, Limits,
    OperatorPacket, RobotPacket, Validate,
};
use tandem_runtime::ports::{publish, ChannelKind, Ports, Pub, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, LoopControl, LoopMetrics};

/// Gen3 effort limits (kortex_description URDF), N·m.
pub const ARM_TORQUE_LIMIT: [f64; 7] = [39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0];
/// Wheel speed limit, rad/s.
pub const WHEEL_SPEED_LIMIT: f64 = 20.0;

/// The robot site.
pub struct RemoteSite<C: RobotController> {
    pub controller: C,
    plant_sub: Sub<JointState>,
    pub plant: InputTrack<JointState>,
    cmd_pub: Pub<JointCommand>,
    operator_sub: Sub<OperatorPacket>,
    pub operator: InputTrack<OperatorPacket>,
    packet_pub: Pub<RobotPacket>,
    control_sub: Sub<ControlRequest>,
    pub estop: EstopLatch,
    pub status: StatusReporter,
    pub law: Component,
    pub teleop: Component,
    input: RobotIn,
    out: RobotOut,
    cmd: JointCommand,
    seq: u64,
    packet_seq: u64,
    start_ns: Option<u64>,
    pub outputs: OutputCounters,
    /// A cycle gap longer than this (the plant timeout) is a stall of this process, ns.
    stall_ns: u64,
    /// Cycles that followed a stall of this process (the law re-activates after each).
    pub stalls: u64,
    ramp: Ramp,
}

fn err<E: core::fmt::Display>(e: E) -> String {
    e.to_string()
}

impl<C: RobotController> RemoteSite<C> {
    pub fn open(dep: &DeploymentConfig, ports: &Ports, controller: C) -> Result<Self, String> {
        let n = &ports.names;
        let teleop_timeout =
            ((configured_delay_ms(dep, "t1") + dep.watchdog.teleop_margin_ms) * 1e6) as u64;
        Ok(Self {
            controller,
            plant_sub: ports
                .subscriber(&n.plant_state().map_err(err)?, ChannelKind::State)
                .map_err(err)?,
            plant: InputTrack::new(
                JointState::zeroed(),
                Limits::physical(11),
                (dep.watchdog.plant_timeout_ms * 1e6) as u64,
            ),
            cmd_pub: ports
                .publisher(&n.plant_command().map_err(err)?, ChannelKind::Command)
                .map_err(err)?,
            operator_sub: ports
                .subscriber(
                    &n.teleop(Direction::OperatorToRobot, LinkEnd::Rx)
                        .map_err(err)?,
                    ChannelKind::Stream,
                )
                .map_err(err)?,
            operator: InputTrack::new(
                OperatorPacket::zeroed(),
                Limits::physical(2),
                teleop_timeout,
            ),
            packet_pub: ports
                .publisher(
                    &n.teleop(Direction::RobotToOperator, LinkEnd::Tx)
                        .map_err(err)?,
                    ChannelKind::Stream,
                )
                .map_err(err)?,
            control_sub: ports
                .subscriber(&n.control().map_err(err)?, ChannelKind::Shared)
                .map_err(err)?,
            estop: EstopLatch::default(),
            status: StatusReporter::open(ports, "tandemd-remote", source::DAEMON_REMOTE)
                .map_err(err)?,
            law: Component::default(),
            teleop: Component::default(),
            input: RobotIn {
                t_s: 0.0,
                dt_s: 0.0,
                q_re: [0.0; 10],
                v_re: [0.0; 11],
                f_ee: [0.0; 3],
                plant_fresh: false,
                operator: OperatorPacket::zeroed(),
                operator_fresh: false,
            },
            out: RobotOut::default(),
            cmd: JointCommand::zeroed(),
            seq: 0,
            packet_seq: 0,
            start_ns: None,
            outputs: OutputCounters::default(),
            stall_ns: (dep.watchdog.plant_timeout_ms * 1e6) as u64,
            stalls: 0,
            ramp: Ramp::new(dep.rate_hz),
        })
    }
}

impl<C: RobotController> RemoteSite<C> {
    /// The watchdog figures of the exit summary: the plant link and the operator packets.
    pub fn watchdog_json(&self) -> serde_json::Value {
        serde_json::json!({
            "plant": self.plant.json(), "operator_packets": self.operator.json(),
            "stalls": self.stalls,
        })
    }
}

impl<C: RobotController> CycleTask for RemoteSite<C> {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let now = c.now_ns;
        let t0 = *self.start_ns.get_or_insert(now);
        self.estop.poll(&self.control_sub);
        let i = &mut self.input;
        i.t_s = (now - t0) as f64 * 1e-9;
        i.dt_s = c.dt_s;
        i.plant_fresh = self.plant.poll(&self.plant_sub, now, m);
        let s = &self.plant.latest;
        i.q_re[..3].copy_from_slice(&s.base_pose);
        i.q_re[3..].copy_from_slice(&s.q[4..11]);
        i.v_re.copy_from_slice(&s.qd[..11]);
        i.f_ee.copy_from_slice(&s.wrench[..3]);
        i.operator_fresh = self.operator.poll(&self.operator_sub, now, m);
        i.operator = self.operator.latest;
        self.teleop.update(i.operator_fresh);

        // after a stall of this process the law re-activates (bumpless re-coupling)
        let stalled = c.dt_s * 1e9 > self.stall_ns as f64;
        self.stalls += u64::from(stalled);
        let run = i.plant_fresh && !self.estop.latched && !stalled;
        // stopping (SIGTERM/SIGINT): the law goes inactive, every output is the safe one
        let run = run && !c.stopping;
        if self.law.update(run) {
            self.controller.activate(&self.input);
            if self.controller.ramp_in() {
                self.ramp.restart();
            }
        }
        let scale = if self.law.active() {
            self.ramp.next_scale()
        } else {
            0.0
        };
        if run {
            self.controller.step(&self.input, &mut self.out);
        }

        self.seq += 1;
        let cmd = &mut self.cmd;
        cmd.header = Header::valid(self.seq, now, source::DAEMON_REMOTE);
        cmd.count = 11;
        cmd.mode = command_mode::MIXED;
        cmd.mixed_split = 4;
        let active = self.law.active();
        let o = &mut self.outputs;
        for k in 0..4 {
            cmd.velocity[k] = if active {
                condition(
                    self.out.wheel_velocity[k] * scale,
                    WHEEL_SPEED_LIMIT,
                    &mut o.non_finite,
                    &mut o.clamped,
                )
            } else {
                0.0
            };
            cmd.torque[k] = 0.0;
        }
        for (k, lim) in ARM_TORQUE_LIMIT.iter().enumerate() {
            cmd.torque[4 + k] = if active {
                condition(
                    self.out.arm_torque[k] * scale,
                    *lim,
                    &mut o.non_finite,
                    &mut o.clamped,
                )
            } else {
                0.0
            };
            cmd.velocity[4 + k] = 0.0;
        }
        if !active {
            cmd.header.flags |= flags::SAFE_STATE;
            o.sent_safe += 1;
        }
        if self.estop.latched {
            cmd.header.flags |= flags::ESTOP;
        }
        publish(&self.cmd_pub, cmd);
        o.sent += 1;
        if active {
            // the packet leaves only if the operator site would accept it (finite, in range)
            let mut p = self.out.packet;
            p.header = Header::valid(self.packet_seq + 1, now, source::DAEMON_REMOTE);
            if p.validate(&self.operator.limits).is_ok() {
                self.packet_seq += 1;
                publish(&self.packet_pub, &p);
            } else {
                o.packets_refused += 1;
            }
        }
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let age_ms = c.now_ns.saturating_sub(self.operator.stamp_ns) as f64 * 1e-6;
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
