//! The joint-PD stand-in: the two teleoperation roles of seed 000 with a plain joint-space
//! coupling instead of the paper's laws, kept for comparison and as the simplest scheme.

use super::teleop_roles::{OperatorRole, RobotRole, OPERATOR, ROBOT};
use super::{DeviceSlot, ReportSpec, RoleController, RoleSpec, Scheme, SiteContext};
use crate::controller::joint_pd::{JointPdOperator, JointPdRobot};
use crate::site::io::{SiteIn, SiteOut};
use tandem_runtime::topology::MAX_SITE_DEVICES;
use tandem_runtime::Error;

/// The joint-PD scheme.
pub struct JointPd;

/// Both teleoperation roles at one site: the two devices and the WMM served by one `tandemd`,
/// the coupling closed locally without a link (a lab bench, or a second robot beside a
/// seed-000 deployment).
pub const DIRECT: RoleSpec = RoleSpec {
    name: "direct",
    about: "operator and robot at one site: devices and plant, no link",
    devices: OPERATOR.devices,
    plants: ROBOT.plants,
    links_in: &[],
    links_out: &[],
};

/// Device slots of the [`HOLD`] role, `hold-1` … `hold-16`.
const HOLD_SLOTS: [DeviceSlot; MAX_SITE_DEVICES] = {
    const TASKS: [&str; MAX_SITE_DEVICES] = [
        "hold-1", "hold-2", "hold-3", "hold-4", "hold-5", "hold-6", "hold-7", "hold-8", "hold-9",
        "hold-10", "hold-11", "hold-12", "hold-13", "hold-14", "hold-15", "hold-16",
    ];
    let mut slots = [DeviceSlot {
        task: "",
        dof: 3,
        task_dim: 3,
        required: false,
    }; MAX_SITE_DEVICES];
    let mut i = 0;
    while i < MAX_SITE_DEVICES {
        slots[i].task = TASKS[i];
        i += 1;
    }
    slots
};

/// A bench of up to [`MAX_SITE_DEVICES`] Phantoms at one site, each held at its posture at
/// activation by the stand-in's weak joint PD ([`HoldRole`]): no plant, no link. The scale
/// test runs one site with 1, 4 and 16 of them.
pub const HOLD: RoleSpec = RoleSpec {
    name: "hold",
    about: "a bench of up to 16 Phantoms (tasks hold-1 … hold-16), each held where it starts",
    devices: &HOLD_SLOTS,
    plants: &[],
    links_in: &[],
    links_out: &[],
};

const ROLES: [RoleSpec; 4] = [OPERATOR, ROBOT, DIRECT, HOLD];

/// The [`HOLD`] role: τ = −k_p (q − q₀) − k_d q̇ on every joint of every present device, q₀
/// its posture at activation (so the start is bumpless), the gains the stand-in's device gains
/// ([`crate::controller::joint_pd::JointPdGains`]).
#[derive(Debug)]
pub struct HoldRole {
    kp: f64,
    kd: f64,
    home: [[f64; tandem_ipc::MAX_JOINTS]; MAX_SITE_DEVICES],
}

impl Default for HoldRole {
    fn default() -> Self {
        let g = crate::controller::joint_pd::JointPdGains::default();
        Self {
            kp: g.device_kp,
            kd: g.device_kd,
            home: [[0.0; tandem_ipc::MAX_JOINTS]; MAX_SITE_DEVICES],
        }
    }
}

impl RoleController for HoldRole {
    fn activate(&mut self, input: &SiteIn) {
        for (home, d) in self.home.iter_mut().zip(&input.devices) {
            home.copy_from_slice(&d.state.q);
        }
    }
    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        for ((d, home), o) in input.devices.iter().zip(&self.home).zip(&mut out.devices) {
            if !d.present {
                continue;
            }
            let n = (d.state.count as usize).min(tandem_ipc::MAX_JOINTS);
            o.mode = tandem_ipc::command_mode::TORQUE;
            let s = &d.state;
            for (((t, q), qd), h) in o.torque.iter_mut().zip(&s.q).zip(&s.qd).zip(home).take(n) {
                *t = -self.kp * (q - h) - self.kd * qd;
            }
        }
    }
}

/// The [`DIRECT`] role: the operator-side and robot-side controllers of one site, each fed the
/// other's packet of the previous cycle (one cycle of transport, as over a link with no delay).
pub struct DirectRole {
    operator: OperatorRole<JointPdOperator>,
    robot: RobotRole<JointPdRobot>,
    op_in: SiteIn,
    rob_in: SiteIn,
    op_out: SiteOut,
    rob_out: SiteOut,
}

impl DirectRole {
    pub fn new(home: [f64; 7]) -> Self {
        Self {
            operator: OperatorRole::new(JointPdOperator::default()),
            robot: RobotRole::new(JointPdRobot::new(home)),
            op_in: SiteIn::default(),
            rob_in: SiteIn::default(),
            op_out: SiteOut::default(),
            rob_out: SiteOut::default(),
        }
    }

    /// Splits the site's inputs into the two controllers' views.
    fn split(&mut self, s: &SiteIn) {
        self.op_in = *s;
        self.rob_in = *s;
        self.op_in.links[0].present = true;
        self.op_in.links[0].fresh = self.rob_out.links[0].header.is_valid();
        self.op_in.links[0].packet = self.rob_out.links[0];
        self.rob_in.links[0].present = true;
        self.rob_in.links[0].fresh = self.op_out.links[0].header.is_valid();
        self.rob_in.links[0].packet = self.op_out.links[0];
    }
}

impl RoleController for DirectRole {
    fn activate(&mut self, input: &SiteIn) {
        self.split(input);
        self.operator.activate(&self.op_in);
        self.robot.activate(&self.rob_in);
    }
    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        self.split(input);
        self.operator.step(&self.op_in, &mut self.op_out);
        self.robot.step(&self.rob_in, &mut self.rob_out);
        out.devices = self.op_out.devices;
        out.plants = self.rob_out.plants;
    }
}

/// The arm's home posture the robot role couples displacements around, rad.
pub const HOME: [f64; 7] = [
    0.0,
    std::f64::consts::FRAC_PI_6,
    0.0,
    std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_6,
    0.0,
];

impl Scheme for JointPd {
    fn name(&self) -> &'static str {
        "joint-pd"
    }
    fn about(&self) -> &'static str {
        "joint-space PD coupling stand-in (no gains profile)"
    }
    fn roles(&self) -> &'static [RoleSpec] {
        &ROLES
    }
    fn profiles(&self) -> &'static [&'static str] {
        &[]
    }
    fn controller(&self, ctx: &SiteContext) -> Result<Box<dyn RoleController>, Error> {
        Ok(match ctx.role.name {
            "operator" => Box::new(OperatorRole::new(JointPdOperator::default())),
            "direct" => Box::new(DirectRole::new(HOME)),
            "hold" => Box::new(HoldRole::default()),
            _ => Box::new(RobotRole::new(JointPdRobot::new(HOME))),
        })
    }
    fn report(&self) -> ReportSpec {
        ReportSpec {
            figures: &[],
            table: "process counters only",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bench(n: usize, q: f64, qd: f64) -> SiteIn {
        let mut s = SiteIn::default();
        for d in s.devices.iter_mut().take(n) {
            d.present = true;
            d.fresh = true;
            d.state.count = 3;
            d.state.q[..3].fill(q);
            d.state.qd[..3].fill(qd);
        }
        s
    }

    #[test]
    fn hold_is_bumpless_then_springs_back_on_every_present_device() {
        let mut law = HoldRole::default();
        let g = crate::controller::joint_pd::JointPdGains::default();
        law.activate(&bench(16, 0.3, 0.0));
        let mut out = SiteOut::default();
        // at the activation pose and at rest: no torque
        law.step(&bench(16, 0.3, 0.0), &mut out);
        assert!(out
            .devices
            .iter()
            .all(|d| d.torque.iter().all(|t| *t == 0.0)));
        // displaced by 0.1 rad and moving at 1 rad/s: -k_p·0.1 - k_d·1 on the 3 joints of each
        law.step(&bench(16, 0.4, 1.0), &mut out);
        let want = -g.device_kp * 0.1 - g.device_kd * 1.0;
        for d in &out.devices {
            assert_eq!(d.mode, tandem_ipc::command_mode::TORQUE);
            for t in &d.torque[..3] {
                assert!((t - want).abs() < 1e-12, "{t} vs {want}");
            }
            assert!(d.torque[3..].iter().all(|t| *t == 0.0));
        }
        // a slot the file does not serve is left alone
        let mut out = SiteOut::default();
        law.step(&bench(4, 0.4, 1.0), &mut out);
        assert!(out.devices[4..]
            .iter()
            .all(|d| d.torque.iter().all(|t| *t == 0.0)));
    }

    #[test]
    fn the_hold_role_names_sixteen_distinct_tasks() {
        let tasks: Vec<_> = HOLD.devices.iter().map(|s| s.task).collect();
        assert_eq!(tasks.len(), MAX_SITE_DEVICES);
        for (i, t) in tasks.iter().enumerate() {
            assert_eq!(*t, format!("hold-{}", i + 1));
        }
    }
}
