//! The `virtual-env` plant model: seed 001's virtual environment (ball, three mirror
//! manipulators, VF, path), simulated by [`tandem_model::telerehab::VirtualEnv`], behind the same
//! command gate, watchdog and publication contract as the WMM plant.
//!
//! Command contract: `count = 12` (`layout::STATE_COUNT`), `mode = TORQUE`; entries 0..9 are the
//! mirrors' joint torques, 9..12 (the ball) must be 0. State: see `telerehab::layout`.
//! Safe state (no fresh command for `command_timeout`, or a `SAFE_STATE` command): the VE
//! freezes — every mirror holds with its gravity compensation, an equal share of the ball's
//! weight and joint damping ([`safe_torques`]), so the ball stays in the grasp where it is.

use serde::Deserialize;
use tandem_ipc::{
    command_mode, device_kind, flags, source, units, write_name, DeviceDescriptor, Header,
    JointCommand, JointState, Limits, Validate,
};
use tandem_model::telerehab::{layout, VeParams, VirtualEnv, MAX_POINTS, WORKSPACE_HALF_M};
use tandem_runtime::config::{section, ConfigError};
use tandem_runtime::ports::{drain, publish, ChannelKind, PortError, Ports, Pub, Sub};
use tandem_runtime::status::StatusReporter;
use tandem_runtime::watchdog::{Admit, CommandWatchdog};
use tandem_runtime::{Cycle, CycleTask, LoopControl, LoopMetrics};

use nalgebra::Vector3;

/// The model name of `[[plant]] model`.
pub const MODEL: &str = "virtual-env";

/// Torque limit of a mirror joint, N·m: the Phantom Premium 1.5's peak joint torque (motor
/// torque constant 23.4 mN·m/A × ≈ 3 A peak × capstan 13.3) rounded up; the mirrors are virtual
/// but keep their device's order of magnitude.
pub const MIRROR_TORQUE_MAX_NM: f64 = 1.0;

/// The `[[plant]]` parameters of a `virtual-env` plant.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VeConfig {
    /// Integration substeps per cycle.
    pub substeps: u32,
    /// The path's origin (ball start), world, m.
    pub origin: [f64; 3],
    /// Mid-points in order, world, m; the path closes back to the origin.
    pub midpoints: Vec<[f64; 3]>,
    /// Resistive until this time, then assistive, s.
    pub assist_after_s: f64,
    pub ball_mass_kg: f64,
    pub ball_radius_m: f64,
    pub ball_drag: f64,
    pub grasp_stiffness: f64,
    pub grasp_damping: f64,
    pub vf_stiffness: f64,
    pub vf_damping: f64,
    pub vf_k1: f64,
    pub vf_k2: f64,
    /// Gravity on.
    pub gravity: bool,
    /// Safe hold joint damping, N·m·s/rad.
    pub safe_damping: f64,
}

impl Default for VeConfig {
    fn default() -> Self {
        let p = VeParams::default();
        Self {
            substeps: 10,
            origin: p.points[0],
            midpoints: p.points[1..p.point_count].to_vec(),
            assist_after_s: p.assist_after_s,
            ball_mass_kg: p.ball_mass_kg,
            ball_radius_m: p.ball_radius_m,
            ball_drag: p.ball_drag,
            grasp_stiffness: p.grasp_stiffness,
            grasp_damping: p.grasp_damping,
            vf_stiffness: p.vf_stiffness,
            vf_damping: p.vf_damping,
            vf_k1: p.vf_k1,
            vf_k2: p.vf_k2,
            gravity: true,
            safe_damping: 0.02,
        }
    }
}

fn finite_in(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            v.to_string(),
            format!("a finite value in [{lo}, {hi}]"),
        ))
    }
}

impl VeConfig {
    /// Parses a `[[plant]]`'s parameters (`name` for the error paths) and validates them.
    pub fn from_table(t: &toml::Table, name: &str) -> Result<Self, ConfigError> {
        let c: Self = section(t, &format!("plant {name:?}"))?;
        c.validate(name)?;
        Ok(c)
    }

    /// Range checks naming the field; every mid-point inside the workspace around the origin.
    pub fn validate(&self, name: &str) -> Result<(), ConfigError> {
        let f = |k: &str| format!("plant {name:?} {k}");
        if !(1..=64).contains(&self.substeps) {
            return Err(ConfigError::new(
                f("substeps"),
                self.substeps.to_string(),
                "1–64",
            ));
        }
        for k in 0..3 {
            finite_in(&f(&format!("origin[{k}]")), self.origin[k], -1.0, 1.0)?;
        }
        if self.midpoints.is_empty() || self.midpoints.len() >= MAX_POINTS {
            return Err(ConfigError::new(
                f("midpoints"),
                format!("{} points", self.midpoints.len()),
                format!("1–{} points", MAX_POINTS - 1),
            ));
        }
        for (i, m) in self.midpoints.iter().enumerate() {
            let inside = (0..3)
                .all(|k| m[k].is_finite() && (m[k] - self.origin[k]).abs() <= WORKSPACE_HALF_M[k]);
            if !inside {
                return Err(ConfigError::new(
                    f(&format!("midpoints[{i}]")),
                    format!("{m:?}"),
                    format!(
                        "a point within ±{:?} m of the origin {:?} (the mirrors' workspace)",
                        WORKSPACE_HALF_M, self.origin
                    ),
                ));
            }
        }
        finite_in(&f("assist_after_s"), self.assist_after_s, 0.0, 1e6)?;
        finite_in(&f("ball_mass_kg"), self.ball_mass_kg, 0.01, 10.0)?;
        finite_in(&f("ball_radius_m"), self.ball_radius_m, 0.005, 0.2)?;
        finite_in(&f("ball_drag"), self.ball_drag, 0.0, 100.0)?;
        finite_in(&f("grasp_stiffness"), self.grasp_stiffness, 10.0, 1e4)?;
        finite_in(&f("grasp_damping"), self.grasp_damping, 0.0, 500.0)?;
        finite_in(&f("vf_stiffness"), self.vf_stiffness, 0.0, 1e3)?;
        finite_in(&f("vf_damping"), self.vf_damping, 0.0, 100.0)?;
        finite_in(&f("vf_k1"), self.vf_k1, 0.0, 1e3)?;
        finite_in(&f("vf_k2"), self.vf_k2, 0.0, 1e4)?;
        finite_in(&f("safe_damping"), self.safe_damping, 0.0, 1.0)
    }

    /// The model parameters.
    pub fn params(&self) -> VeParams {
        let mut p = VeParams {
            ball_mass_kg: self.ball_mass_kg,
            ball_radius_m: self.ball_radius_m,
            ball_drag: self.ball_drag,
            grasp_stiffness: self.grasp_stiffness,
            grasp_damping: self.grasp_damping,
            vf_stiffness: self.vf_stiffness,
            vf_damping: self.vf_damping,
            vf_k1: self.vf_k1,
            vf_k2: self.vf_k2,
            assist_after_s: self.assist_after_s,
            gravity: if self.gravity { 9.81 } else { 0.0 },
            ..VeParams::default()
        };
        p.points = [[0.0; 3]; MAX_POINTS];
        p.points[0] = self.origin;
        for (o, m) in p.points[1..].iter_mut().zip(&self.midpoints) {
            *o = *m;
        }
        p.point_count = 1 + self.midpoints.len();
        p
    }
}

/// Counters reported at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VeCounters {
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub commands_clamped: u64,
    pub safe_entries: u64,
    pub cycles_in_safe: u64,
    pub publish_failures: u64,
}

/// The VE process: simulation + ports.
pub struct VeProcess {
    pub ve: VirtualEnv,
    pub cfg: VeConfig,
    pub watchdog: CommandWatchdog,
    pub counters: VeCounters,
    limits: Limits,
    tau: [Vector3<f64>; 3],
    descriptor_pub: Pub<DeviceDescriptor>,
    descriptor: DeviceDescriptor,
    state_pub: Pub<JointState>,
    truth_pub: Pub<tandem_ipc::PlantTruth>,
    command_sub: Sub<JointCommand>,
    pub status: StatusReporter,
    state: JointState,
    truth: tandem_ipc::PlantTruth,
    seq: u64,
    source_id: u32,
    max_dt_s: f64,
    /// Closest approach of the ball to each path point, m.
    pub closest_m: [f64; MAX_POINTS],
}

/// The plant's descriptor: 12 entries, mirror joints named `m<i>_j<k>`, the ball unactuated.
pub fn descriptor(source_id: u32, rate_hz: f64, now_ns: u64) -> DeviceDescriptor {
    let mut d = DeviceDescriptor::zeroed();
    d.header = Header::valid(1, now_ns, source_id);
    write_name(&mut d.name, "virtual-env-3-mirrors");
    d.kind = device_kind::MOBILE_MANIPULATOR;
    d.dof = layout::STATE_COUNT as u32;
    d.task_dim = 3;
    d.units = units::SI;
    d.rate_hz = rate_hz;
    const NAMES: [&str; layout::STATE_COUNT] = [
        "m0_j1", "m0_j2", "m0_j3", "m1_j1", "m1_j2", "m1_j3", "m2_j1", "m2_j2", "m2_j3", "ball_x",
        "ball_y", "ball_z",
    ];
    for (i, n) in NAMES.iter().enumerate() {
        write_name(&mut d.joint_names[i], n);
        d.q_min[i] = -std::f64::consts::PI;
        d.q_max[i] = std::f64::consts::PI;
        d.qd_max[i] = 20.0;
        d.torque_max[i] = if i < layout::ACTUATED {
            MIRROR_TORQUE_MAX_NM
        } else {
            0.0
        };
    }
    d
}

/// The mirrors' safe hold ([`tandem_model::telerehab::Mirrors::hold_torque`]: gravity
/// compensation, an equal share of the ball's weight, − damping · q̇), limited.
pub fn safe_torques(ve: &VirtualEnv, damping: f64) -> [Vector3<f64>; 3] {
    core::array::from_fn(|i| {
        ve.mirrors
            .hold_torque(&ve.params, i, &ve.q[i], &ve.qd[i], damping)
            .map(|t| t.clamp(-MIRROR_TORQUE_MAX_NM, MIRROR_TORQUE_MAX_NM))
    })
}

/// Fills the state per `telerehab::layout`.
pub fn fill_state(ve: &VirtualEnv, s: &mut JointState) {
    s.count = layout::STATE_COUNT as u32;
    s.wrench_count = 6;
    for i in 0..3 {
        for k in 0..3 {
            s.q[3 * i + k] = ve.q[i][k];
            s.qd[3 * i + k] = ve.qd[i][k];
        }
    }
    for k in 0..3 {
        s.q[layout::Q_BALL.start + k] = ve.ball[k];
        s.qd[layout::Q_BALL.start + k] = ve.ball_v[k];
        s.wrench[layout::WRENCH_F_H[0].start + k] = ve.f_h[0][k];
        s.wrench[layout::WRENCH_F_H[1].start + k] = ve.f_h[1][k];
        s.q[layout::Q_F_H2.start + k] = ve.f_h[2][k];
    }
}

/// Fills the ground truth per `telerehab::layout`.
pub fn fill_truth(ve: &VirtualEnv, v: &mut [f64]) {
    let put =
        |v: &mut [f64], at: usize, x: &Vector3<f64>| v[at..at + 3].copy_from_slice(x.as_slice());
    put(v, layout::T_BALL.start, &ve.ball);
    put(v, layout::T_BALL_V.start, &ve.ball_v);
    put(v, layout::T_VF.start, &ve.vf);
    put(v, layout::T_VF_TARGET.start, &ve.vf_target());
    for i in 0..3 {
        put(v, layout::T_F_H.start + 3 * i, &ve.f_h[i]);
        put(
            v,
            layout::T_EE.start + 3 * i,
            &ve.mirrors.position(i, &ve.q[i]),
        );
    }
    put(v, layout::T_F_VF.start, &ve.f_vf);
    v[layout::T_MODE] = ve.assistive() as u32 as f64;
    v[layout::T_SEGMENT] = ve.segment as f64;
    v[layout::T_LAMBDA_C] = ve.lambda_c;
}

impl VeProcess {
    pub fn open(
        cfg: VeConfig,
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
        let desc = descriptor(source_id, rate_hz, tandem_runtime::clock::monotonic_ns());
        publish(&descriptor_pub, &desc);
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
        let mut limits = Limits::physical(layout::STATE_COUNT as u32);
        limits.effort_abs_max = 1e3;
        Ok(Self {
            ve: VirtualEnv::new(cfg.params()),
            cfg,
            watchdog: CommandWatchdog::new(command_timeout_ns),
            counters: VeCounters::default(),
            limits,
            tau: [Vector3::zeros(); 3],
            descriptor_pub,
            descriptor: desc,
            state_pub,
            truth_pub,
            command_sub,
            status,
            state: JointState::zeroed(),
            truth: tandem_ipc::PlantTruth::zeroed(),
            seq: 0,
            source_id,
            max_dt_s: 5.0 / rate_hz,
            closest_m: [f64::INFINITY; MAX_POINTS],
        })
    }

    fn accept(&mut self, c: &JointCommand, now_ns: u64, m: &mut LoopMetrics) {
        let ok = c.mode == command_mode::TORQUE
            && c.validate(&self.limits).is_ok()
            && c.torque[layout::ACTUATED..layout::STATE_COUNT]
                .iter()
                .all(|t| *t == 0.0);
        match self.watchdog.admit(&c.header, ok, now_ns) {
            Admit::Reject => {
                self.counters.commands_rejected += 1;
                return;
            }
            Admit::SafeRequested => return,
            Admit::Apply => {}
        }
        m.record_command_applied(now_ns, c);
        let mut clamped = false;
        for i in 0..3 {
            for k in 0..3 {
                let t = c.torque[3 * i + k];
                let y = t.clamp(-MIRROR_TORQUE_MAX_NM, MIRROR_TORQUE_MAX_NM);
                clamped |= y != t;
                self.tau[i][k] = y;
            }
        }
        self.counters.commands_clamped += clamped as u64;
    }
}

impl CycleTask for VeProcess {
    fn step(&mut self, c: &Cycle, m: &mut LoopMetrics) -> LoopControl {
        if self.seq == 0 {
            self.descriptor.header.seq += 1;
            self.descriptor.header.stamp_ns = c.now_ns;
            publish(&self.descriptor_pub, &self.descriptor);
        }
        let mut cmds = [JointCommand::zeroed(); 4];
        let mut n = 0usize;
        let received = drain(&self.command_sub, |cmd| {
            if n < cmds.len() {
                cmds[n] = *cmd;
            }
            n += 1;
        });
        for cmd in &cmds[..n.min(cmds.len())] {
            self.accept(cmd, c.now_ns, m);
        }
        m.samples_received += received;
        m.samples_rejected = self.counters.commands_rejected;
        let (in_safe, entered) = self.watchdog.update(c.now_ns);
        if entered {
            self.counters.safe_entries += 1;
            m.watchdog_trips += 1;
        }
        if in_safe {
            self.counters.cycles_in_safe += 1;
        } else {
            self.counters.commands_applied += 1;
        }
        let dt = c.dt_s.clamp(0.0, self.max_dt_s);
        if dt > 0.0 {
            let h = dt / self.cfg.substeps as f64;
            for _ in 0..self.cfg.substeps {
                let tau = if in_safe {
                    safe_torques(&self.ve, self.cfg.safe_damping)
                } else {
                    self.tau
                };
                self.ve.step(&tau, h);
            }
        }
        for k in 0..self.ve.params.point_count {
            let d = (self.ve.ball - self.ve.params.point(k)).norm();
            self.closest_m[k] = self.closest_m[k].min(d);
        }
        fill_state(&self.ve, &mut self.state);
        self.seq += 1;
        let mut h = Header::valid(self.seq, c.now_ns, self.source_id);
        if !self.ve.is_finite() {
            h.flags &= !flags::VALID;
        }
        if in_safe {
            h.flags |= flags::SAFE_STATE;
        }
        self.state.header = h;
        self.truth.header = h;
        self.truth.count = layout::T_LEN as u32;
        self.truth.sim_time_s = self.ve.time_s;
        fill_truth(&self.ve, &mut self.truth.values);
        if !publish(&self.state_pub, &self.state) {
            self.counters.publish_failures += 1;
        }
        if !publish(&self.truth_pub, &self.truth) {
            self.counters.publish_failures += 1;
        }
        LoopControl::Continue
    }

    fn housekeeping(&mut self, c: &Cycle, m: &mut LoopMetrics, overruns: u64) -> LoopControl {
        let r = &mut self.status.record;
        r.state_flags = if self.watchdog.in_safe() {
            flags::SAFE_STATE
        } else {
            0
        };
        r.extra[0] = self.ve.ball.x;
        r.extra[1] = self.ve.ball.y;
        r.extra[2] = self.ve.segment as f64;
        self.status.publish(c.now_ns, m, overruns);
        self.descriptor.header.seq += 1;
        self.descriptor.header.stamp_ns = c.now_ns;
        publish(&self.descriptor_pub, &self.descriptor);
        LoopControl::Continue
    }
}

/// `tandem-plant`'s hooks of the process skeleton for a `virtual-env` plant: no SIGHUP reload.
pub struct VeMain {
    setup: tandem_runtime::process::Setup,
    plant: String,
    index: usize,
    cfg: VeConfig,
}

impl tandem_runtime::process::Process for VeMain {
    type Args = crate::process::Args;
    type Task = VeProcess;
    type Reload = ();
    const BINARY: &'static str = "tandem-plant";

    fn load(args: Self::Args) -> Result<Self, tandem_runtime::Error> {
        let dep = tandem_runtime::DeploymentConfig::load(&args.config)?;
        let (index, plant) = dep.plant_for_process(args.plant.as_deref())?;
        let cfg = VeConfig::from_table(&plant.params, &plant.name)?;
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
    fn hooks(&self) -> Option<tandem_runtime::service::Hooks<VeProcess, ()>> {
        Some(tandem_runtime::service::Hooks {
            ready: |_: &VeProcess| true,
            safe: |p: &VeProcess| p.watchdog.in_safe(),
            apply: |_: &mut VeProcess, _: ()| {
                Err("a virtual-env plant has nothing to reload".to_string())
            },
        })
    }

    fn open(&mut self, ports: &Ports) -> Result<VeProcess, tandem_runtime::Error> {
        let dep = &self.setup.dep;
        let timeout_ns = (dep.watchdog.command_timeout_ms * 1e6) as u64;
        let id = crate::process::PlantId {
            name: &self.plant,
            process: &self.setup.name,
            index: self.index,
        };
        Ok(VeProcess::open(
            self.cfg.clone(),
            ports,
            id,
            dep.rate_hz,
            timeout_ns,
        )?)
    }

    fn running(&self, _: &VeProcess, rt_report: &tandem_runtime::rt::RtReport) {
        tracing::info!(?rt_report, "virtual environment running");
    }

    fn finish(
        self,
        p: VeProcess,
        ran: Result<tandem_runtime::ProcessSummary, tandem_runtime::Error>,
    ) -> Result<(), tandem_runtime::Error> {
        ran?.with_kind(crate::summary::PlantSummary::of_ve(&p))
            .print();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_midpoint_outside_the_workspace_is_refused_by_name() {
        let mut t = toml::Table::new();
        t.insert(
            "midpoints".into(),
            toml::Value::try_from(vec![[0.05, 0.0, 0.0], [0.3, 0.0, 0.0]]).unwrap(),
        );
        let e = VeConfig::from_table(&t, "ve").unwrap_err().to_string();
        assert!(e.contains("midpoints[1]"), "{e}");
        assert!(VeConfig::from_table(&toml::Table::new(), "ve").is_ok());
    }

    #[test]
    fn state_layout_round_trips() {
        let mut ve = VirtualEnv::new(VeConfig::default().params());
        ve.f_h = [
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(4.0, 5.0, 6.0),
            Vector3::new(7.0, 8.0, 9.0),
        ];
        let mut s = JointState::zeroed();
        fill_state(&ve, &mut s);
        assert_eq!(&s.wrench, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(&s.q[layout::Q_F_H2], &[7.0, 8.0, 9.0]);
    }
}
