//! The `dual-arm` plant's cycle: take the torque command (validate, sequence-check, clamp,
//! count), watchdog, step the closed chain, publish state and ground truth.
//!
//! Command contract: `count = 6`, `mode = TORQUE` (arm 1's three joints, then arm 2's).
//! Watchdog: no fresh valid command for `command_timeout` ⇒ safe state `τ = −D q̇`.
//!
//! Published state (`JointState`): `q`, `qd` the six joints (`count = 6`); `wrench` the two
//! wrist F/T sensors as planar wrenches `[f_x, f_y, m_z]` of each flange on the object, world
//! frame (`wrench_count = 6`; 0 while the sensors deliver no sample); `base_pose` the tip pose
//! `x_t` and `q[6..12]` the two flange poses `x_e1`, `x_e2` as the vision system sees them
//! (Assumption 2 of the paper; `JointState` has no task-space field, so the entries past
//! `count` carry them).

use crate::dual_arm::DualArmPlant;
use nalgebra::SVector;
use tandem_ipc::{
    command_mode, device_kind, flags, source, units, write_name, DeviceDescriptor, Header,
    JointCommand, JointState, Limits, PlantTruth, Validate,
};
use tandem_runtime::ports::{drain, publish, ChannelKind, PortError, Ports, Pub, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::watchdog::{Admit, CommandWatchdog};
use tandem_runtime::{Cycle, CycleTask, LoopControl, LoopMetrics};

/// Joint count.
pub const DUAL_ARM_DOF: u32 = 6;
/// First `q` entry past `count` holding the vision-measured flange poses.
pub const VISION_START: usize = 6;

/// Joint names in the descriptor.
pub const JOINT_NAMES: [&str; 6] = [
    "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3",
];

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DualArmCounters {
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub commands_clamped: u64,
    pub safe_entries: u64,
    pub cycles_in_safe: u64,
    pub publish_failures: u64,
    pub non_finite_states: u64,
}

/// Command conditioning and the watchdog.
#[derive(Debug, Clone)]
pub struct Gate {
    pub watchdog: CommandWatchdog,
    pub counters: DualArmCounters,
    limits: Limits,
    torque_max: f64,
    pub tau: SVector<f64, 6>,
}

impl Gate {
    pub fn new(torque_max: f64, timeout_ns: u64) -> Self {
        Self {
            watchdog: CommandWatchdog::new(timeout_ns),
            counters: DualArmCounters::default(),
            limits: Limits::physical(DUAL_ARM_DOF),
            torque_max,
            tau: SVector::zeros(),
        }
    }

    /// Takes one received command.
    pub fn accept(&mut self, c: &JointCommand, now_ns: u64, m: &mut LoopMetrics) {
        let ok = c.mode == command_mode::TORQUE
            && c.count == DUAL_ARM_DOF
            && c.validate(&self.limits).is_ok();
        match self.watchdog.admit(&c.header, ok, now_ns) {
            Admit::Reject => {
                self.counters.commands_rejected += 1;
                return;
            }
            Admit::SafeRequested => return,
            Admit::Apply => {}
        }
        m.record_command_applied(now_ns, c);
        let lim = self.torque_max;
        let mut clamped = false;
        for i in 0..6 {
            let t = c.torque[i].clamp(-lim, lim);
            clamped |= t != c.torque[i];
            self.tau[i] = t;
        }
        if clamped {
            self.counters.commands_clamped += 1;
        }
    }
}

/// The dual-arm plant process.
pub struct DualArmProcess {
    pub plant: DualArmPlant,
    pub gate: Gate,
    descriptor_pub: Pub<DeviceDescriptor>,
    descriptor: DeviceDescriptor,
    state_pub: Pub<JointState>,
    truth_pub: Pub<PlantTruth>,
    truth: PlantTruth,
    command_sub: Sub<JointCommand>,
    pub status: StatusReporter,
    state: JointState,
    seq: u64,
    source_id: u32,
    max_dt_s: f64,
}

impl DualArmProcess {
    pub fn open(
        plant: DualArmPlant,
        ports: &Ports,
        id: crate::process::PlantId,
        rate_hz: f64,
        command_timeout_ns: u64,
    ) -> Result<Self, String> {
        let source_id = source::plant(id.index);
        let n = &ports.names;
        let e = |e: PortError| e.to_string();
        let s = |e: tandem_ipc::NameError| e.to_string();
        let descriptor_pub = ports
            .publisher::<DeviceDescriptor>(
                &n.plant_descriptor(id.name).map_err(s)?,
                ChannelKind::Latched,
            )
            .map_err(e)?;
        let now = tandem_runtime::clock::monotonic_ns();
        let mut d = DeviceDescriptor::zeroed();
        d.header = Header::valid(1, now, source_id);
        write_name(&mut d.name, "dual-planar-3r");
        d.kind = device_kind::ARM;
        d.dof = DUAL_ARM_DOF;
        d.task_dim = 3;
        d.units = units::SI;
        d.rate_hz = rate_hz;
        for (i, nm) in JOINT_NAMES.iter().enumerate() {
            write_name(&mut d.joint_names[i], nm);
            d.q_min[i] = -1e3;
            d.q_max[i] = 1e3;
            d.qd_max[i] = 1e3;
            d.torque_max[i] = plant.cfg.torque_max_nm;
        }
        publish(&descriptor_pub, &d);
        let torque_max = plant.cfg.torque_max_nm;
        let state_pub = ports
            .publisher(&n.plant_state(id.name).map_err(s)?, ChannelKind::State)
            .map_err(e)?;
        let truth_pub = ports
            .publisher(&n.plant_truth(id.name).map_err(s)?, ChannelKind::Stream)
            .map_err(e)?;
        let command_sub = ports
            .subscriber(&n.plant_command(id.name).map_err(s)?, ChannelKind::Command)
            .map_err(e)?;
        let mut status = StatusReporter::open(ports, id.process, source_id).map_err(e)?;
        status.record.lifecycle = tandem_ipc::lifecycle::ACTIVE;
        Ok(Self {
            plant,
            gate: Gate::new(torque_max, command_timeout_ns),
            descriptor_pub,
            descriptor: d,
            state_pub,
            truth_pub,
            truth: PlantTruth::zeroed(),
            command_sub,
            status,
            state: JointState::zeroed(),
            seq: 0,
            source_id,
            max_dt_s: 5.0 / rate_hz,
        })
    }

    /// Fills the published state.
    fn fill_state(&mut self) {
        let p = &self.plant;
        let s = &mut self.state;
        s.count = DUAL_ARM_DOF;
        s.q[..6].copy_from_slice(p.q.as_slice());
        s.qd[..6].copy_from_slice(p.qd.as_slice());
        let xe = p.model.flange_poses(p.q.as_slice());
        s.q[VISION_START..VISION_START + 3].copy_from_slice(xe[0].as_slice());
        s.q[VISION_START + 3..VISION_START + 6].copy_from_slice(xe[1].as_slice());
        let tip = p.tip();
        s.base_pose = [tip.x, tip.y, tip.z];
        if p.ft_fresh() {
            s.wrench_count = 6;
            s.wrench.copy_from_slice(p.f_e.as_slice());
        } else {
            s.wrench_count = 0;
        }
    }
}

impl CycleTask for DualArmProcess {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        if self.seq == 0 {
            self.descriptor.header.seq += 1;
            self.descriptor.header.stamp_ns = c.now_ns;
            publish(&self.descriptor_pub, &self.descriptor);
        }
        let gate = &mut self.gate;
        let received = drain(&self.command_sub, |cmd| gate.accept(cmd, c.now_ns, m));
        m.samples_received += received;
        m.samples_rejected = self.gate.counters.commands_rejected;
        let (in_safe, entered) = self.gate.watchdog.update(c.now_ns);
        let k = &mut self.gate.counters;
        if entered {
            k.safe_entries += 1;
            m.watchdog_trips += 1;
        }
        let tau = if in_safe {
            k.cycles_in_safe += 1;
            -self.plant.qd * self.plant.cfg.safe_damping
        } else {
            k.commands_applied += 1;
            self.gate.tau
        };
        let dt = c.dt_s.clamp(0.0, self.max_dt_s);
        if dt > 0.0 {
            self.plant.step(&tau, dt);
        }
        self.fill_state();
        self.seq += 1;
        let mut h = Header::valid(self.seq, c.now_ns, self.source_id);
        if !self.plant.is_finite() {
            h.flags &= !flags::VALID;
            self.gate.counters.non_finite_states += 1;
        }
        if in_safe {
            h.flags |= flags::SAFE_STATE;
        }
        self.state.header = h;
        if !publish(&self.state_pub, &self.state) {
            self.gate.counters.publish_failures += 1;
        }
        self.publish_truth(h);
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let r = &mut self.status.record;
        r.state_flags = if self.gate.watchdog.in_safe() {
            flags::SAFE_STATE
        } else {
            0
        };
        let (li, lt) = self.plant.lambdas();
        r.extra[0] = li;
        r.extra[1] = lt;
        r.extra[2] = self.plant.torn as u8 as f64;
        self.status.publish(c.now_ns, m, overruns);
        self.descriptor.header.seq += 1;
        self.descriptor.header.stamp_ns = c.now_ns;
        publish(&self.descriptor_pub, &self.descriptor);
        LoopControl::Continue
    }
}

impl DualArmProcess {
    /// Publishes the ground truth ([`tandem_model::dual_arm::layout`]).
    fn publish_truth(&mut self, h: Header) {
        let t = &mut self.truth;
        t.header = h;
        t.count = tandem_model::dual_arm::layout::COUNT as u32;
        t.sim_time_s = self.plant.time_s;
        self.plant.truth(&mut t.values);
        if !publish(&self.truth_pub, &self.truth) {
            self.gate.counters.publish_failures += 1;
        }
    }
}

/// `tandem-plant`'s hooks of the process skeleton for a `dual-arm` plant: no SIGHUP reload (its
/// parameters are fixed for a run).
pub struct DualArmMain {
    setup: tandem_runtime::process::Setup,
    plant: String,
    index: usize,
    cfg: crate::dual_arm::DualArmConfig,
}

impl tandem_runtime::process::Process for DualArmMain {
    type Args = crate::process::Args;
    type Task = DualArmProcess;
    type Reload = ();
    const BINARY: &'static str = "tandem-plant";

    fn load(args: Self::Args) -> Result<Self, tandem_runtime::Error> {
        let dep = tandem_runtime::DeploymentConfig::load(&args.config)?;
        let (index, plant) = dep.plant_for_process(args.plant.as_deref())?;
        let cfg =
            crate::dual_arm::DualArmConfig::from_table(&plant.params, &format!("plant[{index}]"))?;
        Ok(Self {
            setup: tandem_runtime::process::Setup {
                name: dep.plant_process_name(&plant.name),
                dep: dep.clone(),
                config: args.config,
                duration_s: args.duration,
                phase: tandem_runtime::lockstep::Phase::Io,
            },
            plant: plant.name.clone(),
            index,
            cfg,
        })
    }

    fn setup(&self) -> &tandem_runtime::process::Setup {
        &self.setup
    }

    /// Ready once it has published (after its first cycle); safe while its watchdog holds.
    fn hooks(&self) -> Option<tandem_runtime::service::Hooks<DualArmProcess, ()>> {
        Some(tandem_runtime::service::Hooks {
            ready: |_: &DualArmProcess| true,
            safe: |p: &DualArmProcess| p.gate.watchdog.in_safe(),
            apply: |_: &mut DualArmProcess, _: ()| {
                Err("the dual-arm plant takes no reload".to_string())
            },
        })
    }

    fn open(&mut self, ports: &Ports) -> Result<DualArmProcess, tandem_runtime::Error> {
        let dep = &self.setup.dep;
        let timeout_ns = (dep.watchdog.command_timeout_ms * 1e6) as u64;
        let id = crate::process::PlantId {
            name: &self.plant,
            process: &self.setup.name,
            index: self.index,
        };
        Ok(DualArmProcess::open(
            DualArmPlant::new(self.cfg.clone()),
            ports,
            id,
            dep.rate_hz,
            timeout_ns,
        )?)
    }

    fn running(&self, p: &DualArmProcess, rt_report: &tandem_runtime::rt::RtReport) {
        tracing::info!(
            surface = p.plant.cfg.surface.name(),
            ?rt_report,
            "dual-arm plant running"
        );
    }

    fn finish(
        self,
        p: DualArmProcess,
        ran: Result<tandem_runtime::ProcessSummary, tandem_runtime::Error>,
    ) -> Result<(), tandem_runtime::Error> {
        ran?.with_kind(crate::summary::PlantSummary::of_dual_arm(&p))
            .print();
        Ok(())
    }
}
