//! The VE site of seed 001: the cooperative controller of the three mirrors holding the ball.

#![allow(clippy::needless_range_loop)] // parallel fixed-size arrays (mirrors, axes) indexed together

use super::handover::{blend, Handover};
use crate::laws::telerehab::{
    control_signal, internal_forces, joint_torque, optimal_split, p_o_point_mass, p_t_arm,
    reference_joint_motion, sliding_surface, InternalForceGains, InternalForceLaw, SmcGains,
    MAX_ARMS,
};
use crate::scheme::RoleController;
use crate::site::io::{SiteIn, SiteOut};
use nalgebra::Vector3;
use tandem_ipc::{command_mode, TaskSignal};
use tandem_model::telerehab::{layout, Mirrors, VeParams};
use tandem_runtime::topology::MAX_SITE_LINKS;

const R: usize = layout::MIRRORS;

/// The VE controller's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VeGains {
    pub smc: SmcGains,
    pub internal: InternalForceGains,
    /// Desired squeeze of each mirror towards the ball's centre, N.
    pub squeeze_n: f64,
    /// ζ_i of each mirror (operator), (9).
    pub zeta: [f64; R],
}

impl Default for VeGains {
    /// Squeeze 2 N: enough to hold a 0.25 kg ball by friction with μ ≈ 0.5 (the weight 2.45 N is
    /// carried by the motion law, the squeeze is what a human grasp adds), within every
    /// mirror's torque limit.
    fn default() -> Self {
        Self {
            smc: SmcGains::default(),
            internal: InternalForceGains::default(),
            squeeze_n: 2.0,
            zeta: [1.0; R],
        }
    }
}

/// Figures of the run (for tests and the site's status).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VeFigures {
    /// Cycles held because an operator link was stale (or never fresh).
    pub hold_cycles: u64,
    /// Entries into the hold.
    pub holds: u64,
    /// Whether every operator's link has been fresh at once.
    pub engaged: bool,
}

/// The VE-site controller.
#[derive(Debug, Clone)]
pub struct VeController {
    pub gains: VeGains,
    sigma: [f64; MAX_ARMS],
    params: VeParams,
    mirrors: Mirrors,
    /// Operator (mirror) index of each incoming and outgoing link, in the site's link order.
    link_in: [usize; MAX_SITE_LINKS],
    link_out: [usize; MAX_SITE_LINKS],
    n_in: usize,
    n_out: usize,
    laws: [InternalForceLaw; R],
    /// Each operator's handle displacement at the last (re-)coupling, and the ball there.
    op_origin: [Vector3<f64>; R],
    ball_origin: Vector3<f64>,
    holding: bool,
    /// Joint damping D of the plant's safe hold (`Mirrors::hold_torque`, what the mirrors get
    /// before the law is ACTIVE), N·m·s/rad: the hand-over starts from that hold.
    hold_damping: f64,
    handover: Handover,
    /// The last desired object position.
    pub x_d: Vector3<f64>,
    /// This cycle's motion efforts, internal forces and their desired values.
    pub u_m: [Vector3<f64>; MAX_ARMS],
    pub f_int: [Vector3<f64>; MAX_ARMS],
    pub f_int_d: [Vector3<f64>; MAX_ARMS],
    pub figures: VeFigures,
}

fn v3(a: &[f64]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl VeController {
    /// `link_in` / `link_out`: the mirror index of each link in the site's order. Errors on a
    /// ζ that is negative or not finite (named by the caller).
    pub fn new(
        gains: VeGains,
        params: VeParams,
        link_in: &[usize],
        link_out: &[usize],
    ) -> Result<Self, String> {
        let sigma = crate::laws::telerehab::load_shares(&gains.zeta)
            .ok_or_else(|| format!("ζ {:?}: each a finite value ≥ 0, not all 0", gains.zeta))?;
        if link_in.len() > MAX_SITE_LINKS || link_out.len() > MAX_SITE_LINKS {
            return Err("more links than the site serves".into());
        }
        if link_in.iter().chain(link_out).any(|i| *i >= R) {
            return Err(format!("a link to an operator beyond the VE's {R} mirrors"));
        }
        let mut li = [0; MAX_SITE_LINKS];
        let mut lo = [0; MAX_SITE_LINKS];
        li[..link_in.len()].copy_from_slice(link_in);
        lo[..link_out.len()].copy_from_slice(link_out);
        let o = Vector3::from(params.points[0]);
        Ok(Self {
            gains,
            sigma,
            params,
            mirrors: Mirrors::new(&params),
            link_in: li,
            link_out: lo,
            n_in: link_in.len(),
            n_out: link_out.len(),
            laws: [InternalForceLaw::new(gains.internal); R],
            op_origin: [Vector3::zeros(); R],
            ball_origin: o,
            holding: true,
            hold_damping: 0.0,
            handover: Handover::default(),
            x_d: o,
            u_m: [Vector3::zeros(); MAX_ARMS],
            f_int: [Vector3::zeros(); MAX_ARMS],
            f_int_d: [Vector3::zeros(); MAX_ARMS],
            figures: VeFigures::default(),
        })
    }

    /// The plant's safe-hold joint damping (`[[plant]] safe_damping`), for the hand-over.
    pub fn with_hold_damping(mut self, d: f64) -> Self {
        self.hold_damping = if d.is_finite() { d } else { 0.0 };
        self
    }

    /// Whether the hand-over from the plant's hold to the law is over (see [`super::handover`]).
    pub fn handed_over(&self) -> bool {
        self.handover.done()
    }

    /// σ_i (36).
    pub fn sigma(&self) -> &[f64; MAX_ARMS] {
        &self.sigma
    }

    /// Desired position and velocity from the operators, or the hold.
    fn desired(&mut self, input: &SiteIn, ball: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut x = [Vector3::zeros(); R];
        let mut xd = [Vector3::zeros(); R];
        let mut seen = [false; R];
        let mut all = self.n_in == R;
        for k in 0..self.n_in {
            let l = &input.links[k];
            let i = self.link_in[k];
            all &= l.fresh;
            seen[i] |= l.fresh;
            x[i] = v3(&l.packet.channels[0].x);
            xd[i] = v3(&l.packet.channels[0].xd);
        }
        all &= seen.iter().all(|s| *s);
        if !all {
            if !self.holding {
                self.holding = true;
                self.figures.holds += 1;
                self.x_d = *ball;
            }
            self.figures.hold_cycles += 1;
            return (self.x_d, Vector3::zeros());
        }
        if self.holding {
            // (re-)couple: the operators' displacements count from here, the ball from where it is
            self.holding = false;
            self.figures.engaged = true;
            self.op_origin = x;
            self.ball_origin = if self.figures.holds == 0 {
                Vector3::from(self.params.points[0])
            } else {
                *ball
            };
        }
        let mut x_d = self.ball_origin;
        let mut v_d = Vector3::zeros();
        for i in 0..R {
            x_d += (x[i] - self.op_origin[i]) * self.sigma[i];
            v_d += xd[i] * self.sigma[i];
        }
        self.x_d = x_d;
        (x_d, v_d)
    }
}

impl RoleController for VeController {
    fn activate(&mut self, input: &SiteIn) {
        for l in &mut self.laws {
            l.reset();
        }
        // bumpless start: from the plant's safe hold to the law over HANDOVER_S
        self.handover.restart();
        let s = &input.plants[0].state;
        let ball = v3(&s.q[layout::Q_BALL]);
        if !self.holding {
            self.holding = true;
            self.figures.holds += 1;
        }
        self.x_d = ball;
    }

    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        let s = &input.plants[0].state;
        let g = self.gains.smc;
        let ball = v3(&s.q[layout::Q_BALL]);
        let ball_v = v3(&s.qd[layout::Q_BALL]);
        let mut f_h = [Vector3::zeros(); MAX_ARMS];
        f_h[0] = v3(&s.wrench[layout::WRENCH_F_H[0].clone()]);
        f_h[1] = v3(&s.wrench[layout::WRENCH_F_H[1].clone()]);
        f_h[2] = v3(&s.q[layout::Q_F_H2]);
        let (x_d, v_d) = self.desired(input, &ball);
        // (15), s_p, and the reference motion ẋ_r = Ẋ_d − λe, ẍ_r = Ẍ_d − λė (Ẍ_d = 0)
        let e = ball - x_d;
        let e_dot = ball_v - v_d;
        let s_p = sliding_surface(&e, &e_dot, g.lambda);
        let xr_dot = v_d - e * g.lambda;
        let xr_ddot = -e_dot * g.lambda;
        // p(t) (23) in its (25)–(26) form, and the static gravity part G of it
        let p_o = &self.params;
        let g_o = Vector3::new(0.0, 0.0, p_o.ball_mass_kg * p_o.gravity);
        let mut p = p_o_point_mass(p_o.ball_mass_kg, &xr_ddot, &g_o);
        let mut g_static = g_o;
        let mut j = [nalgebra::Matrix3::zeros(); R];
        let ph = self.mirrors.phantom;
        for (i, ji) in j.iter_mut().enumerate() {
            let q = v3(&s.q[3 * i..3 * i + 3]);
            let qd = v3(&s.qd[3 * i..3 * i + 3]);
            *ji = self.mirrors.jacobian(i, &q);
            let Some(j_inv) = ji.try_inverse() else {
                continue;
            };
            let j_dot = self.mirrors.jacobian_dot(i, &q, &qd);
            let (qd_t, qdd_t) = reference_joint_motion(&j_inv, &j_dot, &xr_dot, &xr_ddot);
            let (m, c, gq) = (
                ph.mass_matrix(&q),
                ph.coriolis_matrix(&q, &qd),
                ph.gravity_torque(&q),
            );
            p += p_t_arm(&j_inv, &m, &c, &gq, &qd_t, &qdd_t);
            g_static += j_inv.transpose() * gq;
        }
        // (22) in free motion: S = I (no environment contact in the exercise), so v_f = 0
        let z = Vector3::zeros();
        let v = control_signal(&g, &Vector3::repeat(1.0), &p, &z, &s_p, &z, &z, &z, &z);
        optimal_split(&v, &self.sigma, R, &mut self.u_m);
        // (38) measured and desired internal forces (the desired squeeze projected by (38), so
        // that J_Iᵀ F_I^d = 0 holds exactly), (40)–(41)
        self.f_int = internal_forces(&f_h, &self.sigma, R);
        let mut squeeze = [Vector3::zeros(); MAX_ARMS];
        for (i, sq) in squeeze.iter_mut().enumerate().take(R) {
            *sq = -self.params.grasp_normal(i) * self.gains.squeeze_n;
        }
        self.f_int_d = internal_forces(&squeeze, &self.sigma, R);
        let o = &mut out.plants[0];
        o.mode = command_mode::TORQUE;
        o.torque = [0.0; tandem_ipc::MAX_JOINTS];
        let dt = input.dt_s;
        // the hand-over (handover.rs): τ = τ_hold + w (τ_law − τ_hold); the squeeze demand comes
        // in with the same w and the integrators of (41) hold until w = 1
        let w = self.handover.next(dt);
        let dt_int = if w < 1.0 { 0.0 } else { dt };
        #[allow(clippy::needless_range_loop)] // i indexes the mirrors' parallel arrays
        for i in 0..R {
            let u_f = self.laws[i].step(&self.f_int[i], &(self.f_int_d[i] * w), dt_int);
            let tau = joint_torque(&j[i], &self.u_m[i], &u_f);
            let q = v3(&s.q[3 * i..3 * i + 3]);
            let qd = v3(&s.qd[3 * i..3 * i + 3]);
            let hold = self
                .mirrors
                .hold_torque(&self.params, i, &q, &qd, self.hold_damping);
            for k in 0..3 {
                o.torque[3 * i + k] = blend(hold[k], tau[k], w);
            }
        }
        // to each operator: the ball, and the reaction of its mirror's motion effort
        for k in 0..self.n_out {
            let i = self.link_out[k];
            let fb = -(self.u_m[i] - g_static * self.sigma[i]);
            let pk = &mut out.links[k];
            pk.channel_count = 1;
            pk.channels[0] = TaskSignal {
                dim: 3,
                ..Default::default()
            };
            let rel = ball - Vector3::from(self.params.points[0]);
            pk.channels[0].x[..3].copy_from_slice(rel.as_slice());
            pk.channels[0].xd[..3].copy_from_slice(ball_v.as_slice());
            pk.channels[0].f[..3].copy_from_slice(fb.as_slice());
        }
    }

    /// No: the site's ramp scales from zero torque, but the plant's safe hold applies gravity
    /// compensation; the controller's own hand-over starts from that hold instead (handover.rs).
    fn ramp_in(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_model::telerehab::VirtualEnv;

    /// The law against the VE model in closed loop (no transport): the ball follows a step of
    /// the operators' common displacement and the internal forces settle on the squeeze.
    #[test]
    fn closed_loop_tracks_and_squeezes() {
        let params = VeParams::default();
        let gains = VeGains {
            zeta: [0.45, 0.2, 0.35],
            ..Default::default()
        };
        let mut c = VeController::new(gains, params, &[0, 1, 2], &[0, 1, 2]).unwrap();
        let mut ve = VirtualEnv::new(params);
        let mut input = SiteIn::default();
        let mut out = SiteOut::default();
        input.dt_s = 1e-3;
        let target = Vector3::new(0.03, 0.02, 0.0);
        let mut err_rms = 0.0;
        let mut n = 0.0;
        for cycle in 0..6000 {
            let mut st = tandem_ipc::JointState::zeroed();
            fill(&ve, &mut st);
            input.plants[0].state = st;
            input.plants[0].fresh = true;
            for k in 0..3 {
                input.links[k].fresh = true;
                let x = if cycle > 100 {
                    target
                } else {
                    Vector3::zeros()
                };
                input.links[k].packet.channels[0].x[..3].copy_from_slice(x.as_slice());
            }
            if cycle == 0 {
                c.activate(&input);
            }
            c.step(&input, &mut out);
            let tau: [Vector3<f64>; 3] =
                core::array::from_fn(|i| v3(&out.plants[0].torque[3 * i..3 * i + 3]));
            for _ in 0..10 {
                ve.step(&tau, 1e-4);
            }
            if cycle > 4000 {
                for i in 0..3 {
                    err_rms += (c.f_int[i] - c.f_int_d[i]).norm_squared();
                    n += 1.0;
                }
            }
        }
        let err_rms = (err_rms / n).sqrt();
        assert!((ve.ball - target).norm() < 2e-3, "ball {:?}", ve.ball);
        assert!(err_rms < 0.2, "internal-force error RMS {err_rms}");
    }

    fn fill(ve: &VirtualEnv, s: &mut tandem_ipc::JointState) {
        s.count = layout::STATE_COUNT as u32;
        for i in 0..3 {
            for k in 0..3 {
                s.q[3 * i + k] = ve.q[i][k];
                s.qd[3 * i + k] = ve.qd[i][k];
            }
        }
        for k in 0..3 {
            s.q[9 + k] = ve.ball[k];
            s.qd[9 + k] = ve.ball_v[k];
            s.wrench[k] = ve.f_h[0][k];
            s.wrench[3 + k] = ve.f_h[1][k];
            s.q[12 + k] = ve.f_h[2][k];
        }
    }

    /// The start from the plant's safe hold: without the hand-over the law's first torque steps
    /// far beyond the 5 % bound from the hold; with it, no cycle's step of the applied torque
    /// exceeds 1 % of the limit, and the ball stays put.
    #[test]
    fn activation_hands_over_from_the_plants_hold_without_a_step() {
        let params = VeParams::default();
        let gains = VeGains {
            zeta: [0.45, 0.2, 0.35],
            ..Default::default()
        };
        let lim = 1.0; // tandem_plant::ve::MIRROR_TORQUE_MAX_NM
        let damping = 0.02;
        let hold = |ve: &VirtualEnv| -> [f64; 9] {
            core::array::from_fn(|j| {
                let i = j / 3;
                ve.mirrors
                    .hold_torque(&ve.params, i, &ve.q[i], &ve.qd[i], damping)[j % 3]
            })
        };
        let fresh_input = |ve: &VirtualEnv| {
            let mut input = SiteIn {
                dt_s: 1e-3,
                ..Default::default()
            };
            let mut st = tandem_ipc::JointState::zeroed();
            fill(ve, &mut st);
            input.plants[0].state = st;
            input.plants[0].fresh = true;
            input
        };
        // the raw law (no activation: the hand-over counts as finished) against the hold
        let ve = VirtualEnv::new(params);
        let mut raw = VeController::new(gains, params, &[0, 1, 2], &[0, 1, 2]).unwrap();
        let mut out = SiteOut::default();
        raw.step(&fresh_input(&ve), &mut out);
        let h = hold(&ve);
        let raw_step = (0..9)
            .map(|j| (out.plants[0].torque[j] - h[j]).abs() / lim)
            .fold(0.0, f64::max);
        let g_only: [f64; 9] =
            core::array::from_fn(|j| ve.mirrors.phantom.gravity_torque(&ve.q[j / 3])[j % 3]);
        let raw_vs_g = (0..9)
            .map(|j| (out.plants[0].torque[j] - g_only[j]).abs() / lim)
            .fold(0.0, f64::max);
        eprintln!(
            "law's first torque − hold: {raw_step:.3} of the limit (− gravity compensation only: {raw_vs_g:.3})"
        );
        assert!(raw_step > 0.05, "the case the hand-over is for");
        // with the hand-over: three cycles of hold, then the law
        let mut ve = VirtualEnv::new(params);
        let mut c = VeController::new(gains, params, &[0, 1, 2], &[0, 1, 2])
            .unwrap()
            .with_hold_damping(damping);
        let mut last = hold(&ve);
        let mut worst: f64 = 0.0;
        for cycle in 0..3000 {
            let applied = if cycle < 3 {
                hold(&ve)
            } else {
                let input = fresh_input(&ve);
                if cycle == 3 {
                    c.activate(&input);
                }
                c.step(&input, &mut out);
                core::array::from_fn(|j| out.plants[0].torque[j].clamp(-lim, lim))
            };
            for j in 0..9 {
                worst = worst.max((applied[j] - last[j]).abs() / lim);
            }
            last = applied;
            let tau: [Vector3<f64>; 3] = core::array::from_fn(|i| {
                Vector3::new(applied[3 * i], applied[3 * i + 1], applied[3 * i + 2])
            });
            for _ in 0..10 {
                ve.step(&tau, 1e-4);
            }
        }
        eprintln!("largest step with the hand-over: {worst:.4} of the limit");
        assert!(c.handed_over());
        assert!(worst <= 0.02, "step {worst}");
        assert!(
            (ve.ball - params.point(0)).norm() < 1e-3,
            "ball {:?}",
            ve.ball
        );
    }

    #[test]
    fn negative_zeta_is_refused() {
        let g = VeGains {
            zeta: [0.5, -0.1, 0.6],
            ..Default::default()
        };
        assert!(VeController::new(g, VeParams::default(), &[0, 1, 2], &[0, 1, 2]).is_err());
    }
}
