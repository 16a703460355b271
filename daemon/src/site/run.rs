//! One site: serves the devices, plants and links its role declares, runs the role's controller,
//! and conditions and gates every output. The same code serves every scheme's every role.
//!
//! Watchdog policy:
//! - A device or plant whose state is stale (older than `watchdog.device_timeout_ms` /
//!   `watchdog.plant_timeout_ms`) or whose descriptor has not arrived is INACTIVE: its command
//!   is zero flagged `SAFE_STATE`, so the shim or plant holds its own safe state.
//! - The law runs only while every endpoint the site serves is announced and fresh, no e-stop
//!   is latched, and the process did not stall (a cycle gap longer than the shortest endpoint
//!   timeout deactivates the law for that cycle, so it re-activates bumplessly).
//! - A link packet is stale when older than the link's configured delay +
//!   `watchdog.teleop_margin_ms`; the controller then sees `fresh = false` and must hold.
//! - A descriptor that disagrees with the role (joint count, task dimension) is a fatal
//!   configuration error naming both sides: the endpoint stays in safe state and the process
//!   exits with the error at the next housekeeping.

use super::io::{JointOut, SiteIn, SiteOut};
use super::startup::{Silent, StartupReport};
use super::{condition, Component, EstopLatch, InputTrack, OutputCounters, Ramp};
use crate::scheme::{RoleController, RoleSpec};
use crate::summary::SiteWatchdog;
use tandem_ipc::names::LinkEnd;
use tandem_ipc::{
    command_mode, flags, read_name, source, ControlRequest, DeviceDescriptor, Header, JointCommand,
    JointState, Limits, TaskPacket, Validate, MAX_JOINTS,
};
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports, Pub, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::topology::MAX_SITE_LINKS;
use tandem_runtime::{Cycle, CycleTask, DeploymentConfig, LoopControl, LoopMetrics};

/// Largest torque limit a device may announce, N·m (N for prismatic joints).
pub const DESCRIPTOR_TORQUE_MAX: f64 = 1e3;

/// A descriptor the site can command by: flagged valid, 1..=`MAX_JOINTS` joints, and every
/// joint's torque and velocity limit finite in `[0, DESCRIPTOR_TORQUE_MAX]` (outputs are
/// clamped to them, so a NaN or infinite limit would let anything through).
pub fn descriptor_ok(d: &DeviceDescriptor) -> bool {
    let n = d.dof as usize;
    let ok = |v: &[f64]| {
        v.iter()
            .all(|t| t.is_finite() && (0.0..=DESCRIPTOR_TORQUE_MAX).contains(t))
    };
    d.header.is_valid() && (1..=MAX_JOINTS).contains(&n) && ok(&d.torque_max[..n])
}

/// What kind of endpoint a joint link serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndpointKind {
    Device,
    Plant,
}

/// One device's or plant's link: state in, descriptor in, command out.
pub struct JointLink {
    pub name: String,
    pub kind: EndpointKind,
    /// Role slot it fills (index into the role's devices or plants).
    pub slot: usize,
    /// What the role expects: joint count and (devices) task dimension.
    expect_dof: u32,
    expect_task_dim: Option<u32>,
    state_sub: Sub<JointState>,
    cmd_pub: Pub<JointCommand>,
    desc_sub: Sub<DeviceDescriptor>,
    pub descriptor: Option<DeviceDescriptor>,
    pub track: InputTrack<JointState>,
    pub component: Component,
    cmd: JointCommand,
    seq: u64,
    /// Descriptors refused by [`descriptor_ok`] or for disagreeing with the role.
    pub bad_descriptors: u64,
}

/// Service names of one endpoint: state, command, descriptor.
type EndpointNames = (
    iceoryx2::prelude::ServiceName,
    iceoryx2::prelude::ServiceName,
    iceoryx2::prelude::ServiceName,
);

impl JointLink {
    /// Opens an endpoint's ports; `expect` is (role slot, joints, task dimension, state timeout).
    fn open(
        ports: &Ports,
        name: &str,
        kind: EndpointKind,
        expect: (usize, u32, Option<u32>, u64),
        (state, command, descriptor): EndpointNames,
    ) -> Result<Self, String> {
        let (slot, dof, task_dim, timeout_ns) = expect;
        Ok(Self {
            name: name.to_owned(),
            kind,
            slot,
            expect_dof: dof,
            expect_task_dim: task_dim,
            state_sub: ports.subscriber(&state, ChannelKind::State).map_err(err)?,
            cmd_pub: ports
                .publisher(&command, ChannelKind::Command)
                .map_err(err)?,
            desc_sub: ports
                .subscriber(&descriptor, ChannelKind::Latched)
                .map_err(err)?,
            descriptor: None,
            track: InputTrack::new(JointState::zeroed(), Limits::physical(dof), timeout_ns),
            component: Component::default(),
            cmd: JointCommand::zeroed(),
            seq: 0,
            bad_descriptors: 0,
        })
    }
}

/// A descriptor that disagrees with the role: both sides, for the error message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mismatch {
    /// Index into [`Site::joints`].
    pub link: usize,
    pub announced_dof: u32,
    pub announced_task_dim: u32,
}

/// One incoming link.
pub struct LinkRx {
    pub name: String,
    sub: Sub<TaskPacket>,
    pub track: InputTrack<TaskPacket>,
}

/// One outgoing link.
pub struct LinkTx {
    pub name: String,
    publ: Pub<TaskPacket>,
    /// What the receiving role accepts (channel count and dimensions).
    limits: Limits,
    seq: u64,
}

/// A running site.
pub struct Site {
    pub name: String,
    pub role: &'static RoleSpec,
    source_id: u32,
    pub controller: Box<dyn RoleController>,
    /// Devices, then plants.
    pub joints: Vec<JointLink>,
    pub links_in: Vec<LinkRx>,
    pub links_out: Vec<LinkTx>,
    control_sub: Sub<ControlRequest>,
    pub estop: EstopLatch,
    pub status: StatusReporter,
    pub law: Component,
    /// Active while every incoming link is fresh.
    pub teleop: Component,
    input: SiteIn,
    out: SiteOut,
    start_ns: Option<u64>,
    pub outputs: OutputCounters,
    /// A cycle gap longer than this (the shortest endpoint timeout) is a stall of this process.
    stall_ns: u64,
    /// Cycles that followed a stall of this process (the law re-activates after each).
    pub stalls: u64,
    ramp: Ramp,
    pub mismatch: Option<Mismatch>,
    /// The deployment-file field of each joint endpoint and incoming link, and what feeds it
    /// (for the start-up report).
    joint_fields: Vec<(String, String)>,
    link_fields: Vec<(String, String, bool)>,
    startup: StartupReport,
}

fn err<E: core::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn ms_to_ns(ms: f64) -> u64 {
    (ms * 1e6) as u64
}

impl Site {
    /// Opens every port the site's role declares, as the deployment file fills them.
    pub fn open(
        dep: &DeploymentConfig,
        ports: &Ports,
        site: &str,
        role: &'static RoleSpec,
        controller: Box<dyn RoleController>,
    ) -> Result<Self, String> {
        let n = &ports.names;
        let index = dep
            .site_index(site)
            .ok_or_else(|| format!("--site {site:?}: not a site of the deployment file"))?;
        let device_timeout = ms_to_ns(dep.watchdog.device_timeout_ms);
        let plant_timeout = ms_to_ns(dep.watchdog.plant_timeout_ms);
        let mut joints = Vec::new();
        let mut stall_ns = u64::MAX;
        for (slot, s) in role.devices.iter().enumerate() {
            let Some(d) = dep.devices_at(site).find(|d| d.task == s.task) else {
                continue;
            };
            let names = (
                n.device_state(&d.name).map_err(err)?,
                n.device_command(&d.name).map_err(err)?,
                n.device_descriptor(&d.name).map_err(err)?,
            );
            let (kind, dim) = (EndpointKind::Device, Some(s.task_dim));
            let expect = (slot, s.dof, dim, device_timeout);
            joints.push(JointLink::open(ports, &d.name, kind, expect, names)?);
            stall_ns = stall_ns.min(device_timeout);
        }
        for (slot, (p, s)) in dep.plants_at(site).zip(role.plants).enumerate() {
            let names = (
                n.plant_state(&p.name).map_err(err)?,
                n.plant_command(&p.name).map_err(err)?,
                n.plant_descriptor(&p.name).map_err(err)?,
            );
            let expect = (slot, s.dof, None, plant_timeout);
            joints.push(JointLink::open(
                ports,
                &p.name,
                EndpointKind::Plant,
                expect,
                names,
            )?);
            stall_ns = stall_ns.min(plant_timeout);
        }
        let role_of = |site: &str| dep.site(site).map(|s| s.role.as_str()).unwrap_or("");
        let mut links_in = Vec::new();
        for slot in role.links_in {
            for l in dep
                .links_into(site)
                .filter(|l| role_of(&l.from) == slot.peer_role)
            {
                let timeout = ms_to_ns(dep.link_delay_ms(&l.name) + dep.watchdog.teleop_margin_ms);
                links_in.push(LinkRx {
                    name: l.name.clone(),
                    sub: ports
                        .subscriber(
                            &n.link(&l.name, LinkEnd::Rx).map_err(err)?,
                            ChannelKind::Stream,
                        )
                        .map_err(err)?,
                    track: InputTrack::new(
                        TaskPacket::zeroed(),
                        Limits::physical(0).with_channel_dims(slot.channel_dims),
                        timeout,
                    )
                    .without_age(),
                });
            }
        }
        let mut links_out = Vec::new();
        for slot in role.links_out {
            for l in dep
                .links_from(site)
                .filter(|l| role_of(&l.to) == slot.peer_role)
            {
                links_out.push(LinkTx {
                    name: l.name.clone(),
                    publ: ports
                        .publisher(
                            &n.link(&l.name, LinkEnd::Tx).map_err(err)?,
                            ChannelKind::Stream,
                        )
                        .map_err(err)?,
                    limits: Limits::physical(0).with_channel_dims(slot.channel_dims),
                    seq: 0,
                });
            }
        }
        if links_in.len() > MAX_SITE_LINKS || links_out.len() > MAX_SITE_LINKS {
            return Err(format!("site {site}: more than {MAX_SITE_LINKS} links"));
        }
        let joint_fields = joints
            .iter()
            .map(|j| match j.kind {
                EndpointKind::Device => (
                    format!(
                        "device[{}] {:?}",
                        dep.devices
                            .iter()
                            .position(|d| d.name == j.name)
                            .unwrap_or(0),
                        j.name
                    ),
                    format!("tandem-shim --device {}", j.name),
                ),
                EndpointKind::Plant => (
                    format!(
                        "plant[{}] {:?}",
                        dep.plants
                            .iter()
                            .position(|p| p.name == j.name)
                            .unwrap_or(0),
                        j.name
                    ),
                    format!("tandem-plant --plant {}", j.name),
                ),
            })
            .collect();
        let link_fields = links_in
            .iter()
            .map(|l| {
                let i = dep.links.iter().position(|x| x.name == l.name).unwrap_or(0);
                let from = dep.links.get(i).map(|x| x.from.clone()).unwrap_or_default();
                // a peer the file never starts (it serves nothing) is silent by design
                let started = dep.site(&from).is_some_and(|s| !dep.serves_nothing(s));
                (format!("link[{i}] {:?}", l.name), from, started)
            })
            .collect();
        let source_id = source::site(index);
        Ok(Self {
            name: site.to_owned(),
            role,
            source_id,
            controller,
            joints,
            links_in,
            links_out,
            control_sub: ports
                .subscriber(&n.control().map_err(err)?, ChannelKind::Shared)
                .map_err(err)?,
            estop: EstopLatch::default(),
            status: StatusReporter::open(ports, &format!("tandemd-{site}"), source_id)
                .map_err(err)?,
            law: Component::default(),
            teleop: Component::default(),
            input: SiteIn::default(),
            out: SiteOut::default(),
            start_ns: None,
            outputs: OutputCounters::default(),
            stall_ns: if stall_ns == u64::MAX {
                device_timeout
            } else {
                stall_ns
            },
            stalls: 0,
            ramp: Ramp::new(dep.rate_hz),
            mismatch: None,
            joint_fields,
            link_fields,
            startup: StartupReport::default(),
        })
    }

    /// The error a descriptor mismatch stopped the site with, naming both sides.
    pub fn mismatch_message(&self) -> Option<String> {
        let m = self.mismatch?;
        let j = &self.joints[m.link];
        let what = match j.kind {
            EndpointKind::Device => "device",
            EndpointKind::Plant => "plant",
        };
        let announced = j.descriptor.map(|d| read_name(&d.name)).unwrap_or_default();
        let expect = match j.expect_task_dim {
            Some(d) => format!("{} joints, task dimension {d}", j.expect_dof),
            None => format!("{} joints", j.expect_dof),
        };
        Some(format!(
            "{what} {} announces {announced:?} with {} joints, task dimension {}; site {} \
             (role {}) expects {expect}",
            j.name, m.announced_dof, m.announced_task_dim, self.name, self.role.name
        ))
    }

    /// The watchdog figures of the exit summary: every endpoint and incoming link (`link_<name>`).
    pub fn watchdog_summary(&self) -> SiteWatchdog {
        let mut endpoints = std::collections::BTreeMap::new();
        for d in &self.joints {
            let mut w = d.track.summary();
            w.bad_descriptors = Some(d.bad_descriptors);
            w.activations = Some(d.component.activations);
            endpoints.insert(d.name.clone(), w);
        }
        for l in &self.links_in {
            endpoints.insert(format!("link_{}", l.name), l.track.summary());
        }
        SiteWatchdog {
            endpoints,
            stalls: self.stalls,
        }
    }

    fn poll_joints(&mut self, now: u64, m: &mut LoopMetrics) -> bool {
        let mut all_fresh = true;
        for (k, j) in self.joints.iter_mut().enumerate() {
            let slot = match j.kind {
                EndpointKind::Device => &mut self.input.devices[j.slot],
                EndpointKind::Plant => &mut self.input.plants[j.slot],
            };
            slot.present = true;
            drain(&j.desc_sub, |d| {
                if !descriptor_ok(d) {
                    j.bad_descriptors += 1;
                } else if d.dof != j.expect_dof
                    || j.expect_task_dim.is_some_and(|t| t != d.task_dim)
                {
                    j.bad_descriptors += 1;
                    self.mismatch.get_or_insert(Mismatch {
                        link: k,
                        announced_dof: d.dof,
                        announced_task_dim: d.task_dim,
                    });
                    j.descriptor = Some(*d);
                } else {
                    j.descriptor = Some(*d);
                }
            });
            // until the endpoint is announced (and agrees), its states cannot be checked
            let announced = j.descriptor.is_some() && self.mismatch.is_none_or(|x| x.link != k);
            if !announced {
                slot.fresh = false;
                all_fresh = false;
                j.component.update(false);
                continue;
            }
            let fresh = j.track.poll(&j.state_sub, now, m);
            slot.state = j.track.latest;
            slot.fresh = fresh;
            j.component.update(fresh && !self.estop.latched);
            all_fresh &= fresh;
        }
        all_fresh
    }

    /// The start-up report ([`super::startup`]): names every input never live so far.
    fn report_silent(&self) {
        let never = |l: &tandem_runtime::watchdog::LivenessCounts| {
            l.startup_waits > 0 && l.startup_wait_ns.is_none()
        };
        for (j, (field, feeder)) in self.joints.iter().zip(&self.joint_fields) {
            if j.descriptor.is_none() || never(&j.track.liveness.counts) {
                let s = Silent::Endpoint {
                    field: field.clone(),
                    announced: j.descriptor.is_some(),
                    feeder: feeder.clone(),
                };
                tracing::error!(site = %self.name, "{}", s.message(&self.name));
            }
        }
        for (l, (field, from, started)) in self.links_in.iter().zip(&self.link_fields) {
            if *started && never(&l.track.liveness.counts) {
                let s = Silent::Link {
                    field: field.clone(),
                    from: from.clone(),
                };
                tracing::error!(site = %self.name, "{}", s.message(&self.name));
            }
        }
    }

    fn poll_links(&mut self, now: u64, m: &mut LoopMetrics) -> bool {
        let mut all = true;
        for (l, slot) in self.links_in.iter_mut().zip(self.input.links.iter_mut()) {
            let fresh = l.track.poll(&l.sub, now, m);
            slot.present = true;
            slot.fresh = fresh;
            slot.packet = l.track.latest;
            all &= fresh;
        }
        all
    }

    fn publish_joints(&mut self, now: u64, scale: f64) {
        let law_active = self.law.active();
        for j in &mut self.joints {
            // nothing to command before the endpoint is announced
            let Some(desc) = j.descriptor else { continue };
            let dof = (desc.dof as usize).min(MAX_JOINTS);
            let want: &JointOut = match j.kind {
                EndpointKind::Device => &self.out.devices[j.slot],
                EndpointKind::Plant => &self.out.plants[j.slot],
            };
            j.seq += 1;
            let cmd = &mut j.cmd;
            cmd.header = Header::valid(j.seq, now, self.source_id);
            cmd.count = dof as u32;
            cmd.mode = want.mode;
            cmd.mixed_split = want.mixed_split.min(dof as u32);
            // how old the endpoint's state is that this command was computed from (0: none yet)
            cmd.state_age_ns = if j.track.stamp_ns == 0 {
                0
            } else {
                now.saturating_sub(j.track.stamp_ns)
                    .clamp(1, u64::from(u32::MAX)) as u32
            };
            let active = j.component.active() && law_active;
            let o = &mut self.outputs;
            for i in 0..MAX_JOINTS {
                let by_velocity = match want.mode {
                    command_mode::VELOCITY => true,
                    command_mode::MIXED => i < cmd.mixed_split as usize,
                    _ => false,
                };
                let (t, v) = if !active || i >= dof {
                    (0.0, 0.0)
                } else if by_velocity {
                    let v = condition(
                        want.velocity[i] * scale,
                        desc.qd_max[i],
                        &mut o.non_finite,
                        &mut o.clamped,
                    );
                    (0.0, v)
                } else {
                    let t = condition(
                        want.torque[i] * scale,
                        desc.torque_max[i],
                        &mut o.non_finite,
                        &mut o.clamped,
                    );
                    (t, 0.0)
                };
                cmd.torque[i] = t;
                cmd.velocity[i] = v;
            }
            if !active {
                cmd.header.flags |= flags::SAFE_STATE;
                o.sent_safe += 1;
            }
            if self.estop.latched {
                cmd.header.flags |= flags::ESTOP;
            }
            publish(&j.cmd_pub, cmd);
            o.sent += 1;
        }
    }

    fn publish_links(&mut self, now: u64) {
        for (l, p) in self.links_out.iter_mut().zip(self.out.links.iter()) {
            // the packet leaves only if the receiving site would accept it (finite, in range,
            // the channel dimensions it expects)
            let mut p = *p;
            p.header = Header::valid(l.seq + 1, now, self.source_id);
            if p.validate(&l.limits).is_ok() {
                l.seq += 1;
                publish(&l.publ, &p);
            } else {
                self.outputs.packets_refused += 1;
            }
        }
    }
}

impl CycleTask for Site {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        let now = c.now_ns;
        let t0 = *self.start_ns.get_or_insert(now);
        self.estop.poll(&self.control_sub);
        self.input.t_s = (now - t0) as f64 * 1e-9;
        self.input.dt_s = c.dt_s;

        let endpoints_fresh = self.poll_joints(now, m);
        let links_fresh = self.poll_links(now, m);
        self.teleop.update(links_fresh && !self.links_in.is_empty());

        // law: after a stall of this process (SIGSTOP, a long preemption) the law re-activates,
        // re-coupling bumplessly from the current measurement instead of acting on state that
        // moved while it was not looking; stopping (SIGTERM/SIGINT): every output is safe
        let stalled = c.dt_s * 1e9 > self.stall_ns as f64;
        self.stalls += u64::from(stalled);
        let run = endpoints_fresh && !self.estop.latched && !stalled && !c.stopping;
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

        self.publish_joints(now, scale);
        if self.law.active() {
            self.publish_links(now);
        }
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        if self.mismatch.is_some() {
            return LoopControl::Stop;
        }
        let since_start_s =
            c.now_ns.saturating_sub(self.start_ns.unwrap_or(c.now_ns)) as f64 * 1e-9;
        if self.startup.due(since_start_s) {
            self.report_silent();
        }
        let age_ms = self
            .links_in
            .iter()
            .map(|l| c.now_ns.saturating_sub(l.track.stamp_ns) as f64 * 1e-6)
            .fold(0.0, f64::max);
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
