//! The two teleoperation roles seed 000 and the joint-PD stand-in share: an `operator` site with
//! two haptic devices and a `robot` site commanding the WMM, one link each way. These adapters
//! map the site's generic inputs and outputs ([`SiteIn`] / [`SiteOut`]) onto the controllers'
//! own types ([`OperatorIn`] / [`RobotIn`]) and back; the controllers stay plain structs.

use super::{DeviceSlot, LinkSlot, PlantSlot, RoleController, RoleSpec};
use crate::controller::{
    DeviceIn, OperatorController, OperatorIn, OperatorOut, RobotController, RobotIn, RobotOut,
};
use crate::gains::Gains;
use crate::site::io::{SiteIn, SiteOut};
use tandem_ipc::command_mode;
use tandem_runtime::Error;

/// Where the WMM's state and command keep their parts (the plant's `JointState`).
mod layout {
    use core::ops::Range;
    /// Wheels, then the 7 arm joints: the plant's inputs.
    pub const WHEELS: usize = 4;
    pub const INPUTS: usize = 11;
    /// The arm joints in the plant's `q`, `qd` and command.
    pub const STATE_ARM: Range<usize> = 4..11;
    /// q_re = [x, y, φ, q1..q7] (eq. (8)): the base pose, then the arm.
    pub const Q_BASE: Range<usize> = 0..3;
    pub const Q_ARM: Range<usize> = 3..10;
}

/// Channel dimensions of both links: channel 0 the EE task (3), channel 1 the MP task (2).
pub const TELEOP_CHANNEL_DIMS: [u32; 2] = [3, 2];

/// The operator role: device `primary` (a Phantom, EE task), device `secondary` (a Quanser
/// pantograph, MP task), one link to and one from the robot role.
pub const OPERATOR: RoleSpec = RoleSpec {
    name: "operator",
    about: "the operators' site: two haptic devices, their local adaptive controllers",
    devices: &[
        DeviceSlot {
            task: "primary",
            dof: 3,
            task_dim: 3,
            required: false,
        },
        DeviceSlot {
            task: "secondary",
            dof: 2,
            task_dim: 2,
            required: false,
        },
    ],
    plants: &[],
    links_in: &[LinkSlot {
        peer_role: "robot",
        channel_dims: &TELEOP_CHANNEL_DIMS,
        about: "channel 0 = EE (x̃_ee, x̃̇_ee, f̃_ee), channel 1 = MP (x̃_mp, x̃̇_mp, 0)",
    }],
    links_out: &[LinkSlot {
        peer_role: "robot",
        channel_dims: &TELEOP_CHANNEL_DIMS,
        about: "channel 0 = device 1 (x̃_1lo, x̃̇_1lo, f̃_1h), channel 1 = device 2",
    }],
};

/// The robot role: the WMM plant, one link from and one to the operator role.
pub const ROBOT: RoleSpec = RoleSpec {
    name: "robot",
    about: "the robot's site: the WMM's task-priority controller",
    devices: &[],
    plants: &[PlantSlot {
        model: "wmm",
        dof: layout::INPUTS as u32,
    }],
    links_in: &[LinkSlot {
        peer_role: "operator",
        channel_dims: &TELEOP_CHANNEL_DIMS,
        about: "channel 0 = device 1 (x̃_1lo, x̃̇_1lo, f̃_1h), channel 1 = device 2",
    }],
    links_out: &[LinkSlot {
        peer_role: "operator",
        channel_dims: &TELEOP_CHANNEL_DIMS,
        about: "channel 0 = EE (x̃_ee, x̃̇_ee, f̃_ee), channel 1 = MP (x̃_mp, x̃̇_mp, 0)",
    }],
};

/// An [`OperatorController`] serving the [`OPERATOR`] role.
pub struct OperatorRole<C> {
    pub controller: C,
    input: OperatorIn,
    out: OperatorOut,
}

impl<C: OperatorController> OperatorRole<C> {
    pub fn new(controller: C) -> Self {
        Self {
            controller,
            input: OperatorIn::default(),
            out: OperatorOut::default(),
        }
    }

    fn take(&mut self, s: &SiteIn) {
        self.input.t_s = s.t_s;
        self.input.dt_s = s.dt_s;
        for (d, j) in self.input.devices.iter_mut().zip(&s.devices) {
            *d = DeviceIn {
                dof: j.state.count as usize,
                q: j.state.q,
                qd: j.state.qd,
                f_h: j.state.wrench,
                fresh: j.present && j.fresh,
            };
        }
        self.input.robot = s.links[0].packet;
        self.input.robot_fresh = s.links[0].fresh;
    }
}

impl<C: OperatorController> RoleController for OperatorRole<C> {
    fn activate(&mut self, input: &SiteIn) {
        self.take(input);
        self.controller.activate(&self.input);
    }
    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        self.take(input);
        self.controller.step(&self.input, &mut self.out);
        for (o, t) in out.devices.iter_mut().zip(&self.out.torque) {
            o.mode = command_mode::TORQUE;
            o.torque = *t;
        }
        out.links[0] = self.out.packet;
    }
    fn reload(&mut self, gains: &Gains) -> Result<(), Error> {
        self.controller.reload(gains)
    }
}

/// A [`RobotController`] serving the [`ROBOT`] role.
pub struct RobotRole<C> {
    pub controller: C,
    input: RobotIn,
    out: RobotOut,
}

impl<C: RobotController> RobotRole<C> {
    pub fn new(controller: C) -> Self {
        Self {
            controller,
            input: RobotIn {
                t_s: 0.0,
                dt_s: 0.0,
                q_re: [0.0; 10],
                v_re: [0.0; 11],
                f_ee: [0.0; 3],
                plant_fresh: false,
                plant_safe: false,
                plant_seq: 0,
                operator: tandem_ipc::TaskPacket::zeroed(),
                operator_fresh: false,
            },
            out: RobotOut::default(),
        }
    }

    /// The WMM's state as the paper writes it: q_re = [x, y, φ, q1..q7] (eq. (8)) from the
    /// odometry pose and the arm joints, v_re = [4 wheel speeds; 7 arm rates].
    fn take(&mut self, s: &SiteIn) {
        let i = &mut self.input;
        let p = &s.plants[0];
        i.t_s = s.t_s;
        i.dt_s = s.dt_s;
        i.plant_fresh = p.fresh;
        i.plant_safe = p.state.header.flags & tandem_ipc::flags::SAFE_STATE != 0;
        i.plant_seq = p.state.header.seq;
        i.q_re[layout::Q_BASE].copy_from_slice(&p.state.base_pose);
        i.q_re[layout::Q_ARM].copy_from_slice(&p.state.q[layout::STATE_ARM]);
        i.v_re.copy_from_slice(&p.state.qd[..layout::INPUTS]);
        i.f_ee.copy_from_slice(&p.state.wrench[..3]);
        i.operator = s.links[0].packet;
        i.operator_fresh = s.links[0].fresh;
    }
}

impl<C: RobotController> RoleController for RobotRole<C> {
    fn activate(&mut self, input: &SiteIn) {
        self.take(input);
        self.controller.activate(&self.input);
    }
    /// The MP is velocity-driven, the arm torque-driven: one `MIXED` command.
    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        self.take(input);
        self.controller.step(&self.input, &mut self.out);
        let o = &mut out.plants[0];
        o.mode = command_mode::MIXED;
        o.mixed_split = layout::WHEELS as u32;
        o.velocity[..layout::WHEELS].copy_from_slice(&self.out.wheel_velocity);
        o.torque[layout::STATE_ARM].copy_from_slice(&self.out.arm_torque);
        out.links[0] = self.out.packet;
    }
    fn reload(&mut self, gains: &Gains) -> Result<(), Error> {
        self.controller.reload(gains)
    }
    fn ramp_in(&self) -> bool {
        self.controller.ramp_in()
    }
}
