//! A **joint-space PD position–position coupling**, the honest stand-in used until the paper's
//! laws run in the daemon. Not the seed-000 scheme.
//!
//! Operator site: each device is held near its posture at activation by a weak joint PD, plus a
//! force-feedback term pulling it towards the robot's (delayed) joint posture. Robot site: arm
//! joints 1–3 track `q_re0 + scale · q_dev1` (delayed), the platform drives with wheel speeds
//! proportional to device 2's displacement, the other arm joints hold `q_re0`; gravity is not
//! compensated (the stand-in plant has none).

use super::*;
use tandem_ipc::{Header, TaskSignal};

/// PD gains of the stand-in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPdGains {
    pub device_kp: f64,
    pub device_kd: f64,
    pub feedback_kp: f64,
    pub arm_kp: f64,
    pub arm_kd: f64,
    pub arm_scale: f64,
    /// Wheel speed per rad of device-2 displacement, rad/s.
    pub wheel_gain: f64,
}

impl Default for JointPdGains {
    fn default() -> Self {
        Self {
            device_kp: 0.05,
            device_kd: 0.01,
            feedback_kp: 0.05,
            arm_kp: 60.0,
            arm_kd: 8.0,
            arm_scale: 1.0,
            wheel_gain: 0.5,
        }
    }
}

fn signal(dim: usize, x: &[f64], xd: &[f64], f: &[f64]) -> TaskSignal {
    let mut s = TaskSignal {
        dim: dim as u32,
        ..Default::default()
    };
    s.x[..dim].copy_from_slice(&x[..dim]);
    s.xd[..dim].copy_from_slice(&xd[..dim]);
    s.f[..dim].copy_from_slice(&f[..dim]);
    s
}

/// Operator-site stand-in.
#[derive(Debug, Default)]
pub struct JointPdOperator {
    pub gains: JointPdGains,
    /// Device postures at activation.
    home: [[f64; MAX_JOINTS]; 2],
    /// Displacements from `home` this cycle.
    displacement: [[f64; MAX_JOINTS]; 2],
    seq: u64,
}

impl OperatorController for JointPdOperator {
    /// Takes the devices' postures at activation as their homes (a clutch): the coupling works
    /// on displacements from there, so activation never produces a jump.
    fn activate(&mut self, input: &OperatorIn) {
        for (home, d) in self.home.iter_mut().zip(&input.devices) {
            *home = d.q;
        }
    }
    fn step(&mut self, input: &OperatorIn, out: &mut OperatorOut) {
        let g = &self.gains;
        for (k, d) in input.devices.iter().enumerate() {
            for i in 0..d.dof {
                let dq = d.q[i] - self.home[k][i];
                self.displacement[k][i] = dq;
                let mut t = -g.device_kp * dq - g.device_kd * d.qd[i];
                if input.robot_fresh && k == 0 && i < 3 {
                    // robot's arm joint offset, reflected back
                    let robot = input.robot.channels[0].x[i];
                    t += g.feedback_kp * (robot / g.arm_scale - dq);
                }
                out.torque[k][i] = t;
            }
        }
        self.seq += 1;
        out.packet.header = Header::valid(self.seq, 0, 0);
        out.packet.channel_count = 2;
        for (k, d) in input.devices.iter().enumerate() {
            let n = d.dof.min(6);
            out.packet.channels[k] = signal(n, &self.displacement[k], &d.qd, &d.f_h);
        }
    }
}

/// Robot-site stand-in.
#[derive(Debug, Default)]
pub struct JointPdRobot {
    pub gains: JointPdGains,
    /// q_re0 arm posture.
    pub home: [f64; 7],
    seq: u64,
}

impl JointPdRobot {
    pub fn new(home: [f64; 7]) -> Self {
        Self {
            gains: JointPdGains::default(),
            home,
            seq: 0,
        }
    }
}

impl RobotController for JointPdRobot {
    fn activate(&mut self, _input: &RobotIn) {}
    fn step(&mut self, input: &RobotIn, out: &mut RobotOut) {
        let g = &self.gains;
        let op = &input.operator;
        for i in 0..7 {
            let mut target = self.home[i];
            if input.operator_fresh && i < 3 && op.channels[0].dim as usize > i {
                target += g.arm_scale * op.channels[0].x[i];
            }
            out.arm_torque[i] =
                g.arm_kp * (target - input.q_re[3 + i]) - g.arm_kd * input.v_re[4 + i];
        }
        // platform: device 2 joint displacements → body velocity (vx, vy) → mecanum wheel speeds
        let (vx, vy) = if input.operator_fresh && op.channels[1].dim >= 2 {
            (
                g.wheel_gain * op.channels[1].x[0],
                g.wheel_gain * op.channels[1].x[1],
            )
        } else {
            (0.0, 0.0)
        };
        out.wheel_velocity = [vx - vy, vx + vy, vx + vy, vx - vy];
        self.seq += 1;
        out.packet.header = Header::valid(self.seq, 0, 0);
        out.packet.channel_count = 2;
        let arm_x: [f64; 3] = [
            input.q_re[3] - self.home[0],
            input.q_re[4] - self.home[1],
            input.q_re[5] - self.home[2],
        ];
        let arm_xd = [input.v_re[4], input.v_re[5], input.v_re[6]];
        out.packet.channels[0] = signal(3, &arm_x, &arm_xd, &input.f_ee);
        out.packet.channels[1] = signal(2, &input.q_re[..2], &[0.0, 0.0], &[0.0, 0.0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(q0: f64) -> OperatorIn {
        let mut i = OperatorIn::default();
        for (k, d) in i.devices.iter_mut().enumerate() {
            d.dof = 3 - k;
            d.fresh = true;
            d.q[..d.dof].fill(q0);
        }
        i
    }

    #[test]
    fn operator_couples_displacements_from_activation() {
        let mut c = JointPdOperator::default();
        let mut out = OperatorOut::default();
        c.activate(&input(1.2));
        c.step(&input(1.2), &mut out);
        assert!(out.torque.iter().flatten().all(|t| *t == 0.0));
        assert!(out.packet.channels[1].x[..2].iter().all(|x| *x == 0.0));
        c.step(&input(1.3), &mut out);
        assert!(
            out.torque[0][0] < 0.0,
            "restoring torque towards the activation posture"
        );
        assert!((out.packet.channels[1].x[0] - 0.1).abs() < 1e-12);
    }
}
