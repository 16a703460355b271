//! The joint-PD stand-in: the two teleoperation roles of seed 000 with a plain joint-space
//! coupling instead of the paper's laws, kept for comparison and as the simplest scheme.

use super::teleop_roles::{OperatorRole, RobotRole, OPERATOR, ROBOT};
use super::{ReportSpec, RoleController, RoleSpec, Scheme, SiteContext};
use crate::controller::joint_pd::{JointPdOperator, JointPdRobot};
use crate::site::io::{SiteIn, SiteOut};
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

const ROLES: [RoleSpec; 3] = [OPERATOR, ROBOT, DIRECT];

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
