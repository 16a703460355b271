//! The joint-PD stand-in: the two teleoperation roles of seed 000 with a plain joint-space
//! coupling instead of the paper's laws, kept for comparison and as the simplest scheme.

use super::teleop_roles::{OperatorRole, RobotRole, OPERATOR, ROBOT};
use super::{ReportSpec, RoleController, RoleSpec, Scheme, SiteContext};
use crate::controller::joint_pd::{JointPdOperator, JointPdRobot};

/// The joint-PD scheme.
pub struct JointPd;

const ROLES: [RoleSpec; 2] = [OPERATOR, ROBOT];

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
    fn controller(&self, ctx: &SiteContext) -> Result<Box<dyn RoleController>, String> {
        Ok(match ctx.role.name {
            "operator" => Box::new(OperatorRole::new(JointPdOperator::default())),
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
