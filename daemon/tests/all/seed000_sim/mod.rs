//! Shared in-process plants for the seed-000 controller tests (no transport).
#![allow(dead_code)]

use nalgebra::{SMatrix, SVector, Vector2, Vector3, Vector4};
use tandem_daemon::controller::{RobotIn, RobotOut};
use tandem_model::{q_re0, Pantograph, Phantom, Wmm};

/// The WMM with velocity-driven wheels (they reach the commanded speed within one step) and a
/// torque-driven arm: (11) with prescribed wheel accelerations, semi-implicit Euler.
pub struct WmmPlant {
    pub wmm: Wmm,
    pub q: SVector<f64, 10>,
    pub v: SVector<f64, 11>,
    pub substeps: usize,
}

impl WmmPlant {
    pub fn new() -> Self {
        Self {
            wmm: Wmm::default(),
            q: q_re0(),
            v: SVector::zeros(),
            substeps: 1,
        }
    }

    pub fn input(&self, t_s: f64, dt_s: f64) -> RobotIn {
        let mut i = RobotIn {
            t_s,
            dt_s,
            q_re: [0.0; 10],
            v_re: [0.0; 11],
            f_ee: [0.0; 3],
            plant_fresh: true,
            plant_safe: false,
            plant_seq: 0,
            operator: tandem_ipc::TaskPacket::zeroed(),
            operator_fresh: false,
        };
        i.q_re.copy_from_slice(self.q.as_slice());
        i.v_re.copy_from_slice(self.v.as_slice());
        i
    }

    /// Advances by `dt` under the controller's outputs; the site's wheel-speed clamp (20 rad/s)
    /// and the Gen3 torque limits are not applied (the test checks the law, not the site).
    pub fn step(&mut self, out: &RobotOut, dt: f64) {
        let h = dt / self.substeps as f64;
        let tau = SVector::<f64, 7>::from_column_slice(&out.arm_torque);
        let vcmd = Vector4::from_column_slice(&out.wheel_velocity);
        for k in 0..self.substeps {
            let vw = Vector4::new(self.v[0], self.v[1], self.v[2], self.v[3]);
            let acc = if k == 0 {
                (vcmd - vw) / h
            } else {
                Vector4::zeros()
            };
            let (vd, _) = self
                .wmm
                .forward_dynamics_prescribed_wheels(&self.q, &self.v, &acc, &tau, &Vector3::zeros())
                .expect("plant forward dynamics");
            self.v += vd * h;
            self.q += self.wmm.q_dot(&self.q, &self.v) * h;
        }
    }
}

/// A haptic device held by an operator: eq. (1) hand M_h ẍ + D_h ẋ + K_h (x − x*) = −f_h,
/// the hand rigidly attached to the handle. As in the shim's simulation (eq. (6)), the hand mass
/// is folded into the device's mass matrix (implicit): an explicit −M_h ẍ of the last step with
/// M_h above the device's apparent mass at the handle would itself diverge at the sampling rate.
pub struct Hand<const N: usize> {
    pub m: f64,
    pub d: f64,
    pub k: f64,
    pub target: SVector<f64, N>,
}

impl<const N: usize> Hand<N> {
    /// The hand's spring-damper force on the handle (without its inertial reaction).
    pub fn passive(&self, x: &SVector<f64, N>, xd: &SVector<f64, N>) -> SVector<f64, N> {
        (self.target - x) * self.k - xd * self.d
    }
}

/// Combined device + hand step (eq. (6)): (M + M_h JᵀJ) q̈ = τ + Jᵀ(f_pass − M_h J̇q̇) − bias;
/// returns the handle force the hand applies, f_h = f_pass − M_h (J q̈ + J̇ q̇) (the F/T reading).
#[allow(clippy::too_many_arguments)]
fn hand_step<const N: usize>(
    q: &mut SVector<f64, N>,
    qd: &mut SVector<f64, N>,
    j: &SMatrix<f64, N, N>,
    jdqd: &SVector<f64, N>,
    m: &SMatrix<f64, N, N>,
    bias: &SVector<f64, N>,
    tau: &SVector<f64, N>,
    hand: &Hand<N>,
    x: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let xd = j * *qd;
    let pass = hand.passive(x, &xd);
    let mm = m + j.transpose() * j * hand.m;
    let rhs = tau + j.transpose() * (pass - jdqd * hand.m) - bias;
    let qdd = mm
        .cholesky()
        .expect("device + hand mass matrix")
        .solve(&rhs);
    *qd += qdd * dt;
    *q += *qd * dt;
    pass - (j * qdd + jdqd) * hand.m
}

pub struct PhantomPlant {
    pub dev: Phantom,
    pub q: Vector3<f64>,
    pub qd: Vector3<f64>,
    /// Last handle force of the hand (the sensor reading).
    pub f_h: Vector3<f64>,
}

impl PhantomPlant {
    pub fn new(q: Vector3<f64>) -> Self {
        Self {
            dev: Phantom::as_built(),
            q,
            qd: Vector3::zeros(),
            f_h: Vector3::zeros(),
        }
    }
    pub fn x(&self) -> Vector3<f64> {
        self.dev.position(&self.q)
    }
    pub fn xd(&self) -> Vector3<f64> {
        self.dev.jacobian(&self.q) * self.qd
    }
    /// One step with torque `tau`, the hand attached.
    pub fn step(&mut self, tau: &Vector3<f64>, hand: &Hand<3>, dt: f64) {
        let (q, qd) = (self.q, self.qd);
        let j = self.dev.jacobian(&q);
        let jdqd = self.dev.jacobian_dot(&q, &qd) * qd;
        let m = self.dev.mass_matrix(&q);
        let bias = self.dev.coriolis_matrix(&q, &qd) * qd
            + self.dev.gravity_torque(&q)
            + self.dev.friction_torque(&qd, &qd);
        let x = self.x();
        self.f_h = hand_step(
            &mut self.q,
            &mut self.qd,
            &j,
            &jdqd,
            &m,
            &bias,
            tau,
            hand,
            &x,
            dt,
        );
    }
}

pub struct PantoPlant {
    pub dev: Pantograph,
    pub q: Vector2<f64>,
    pub qd: Vector2<f64>,
    /// Last handle force of the hand (the sensor reading).
    pub f_h: Vector2<f64>,
}

impl PantoPlant {
    pub fn new(q: Vector2<f64>) -> Self {
        Self {
            dev: Pantograph::default(),
            q,
            qd: Vector2::zeros(),
            f_h: Vector2::zeros(),
        }
    }
    pub fn x(&self) -> Vector2<f64> {
        self.dev.position(&self.q).expect("pantograph FK")
    }
    pub fn xd(&self) -> Vector2<f64> {
        self.dev.jacobian(&self.q).expect("pantograph J") * self.qd
    }
    /// One step with torque `tau`, the hand attached.
    pub fn step(&mut self, tau: &Vector2<f64>, hand: &Hand<2>, dt: f64) {
        let (q, qd) = (self.q, self.qd);
        let d = &self.dev;
        let j = d.jacobian(&q).expect("pantograph J");
        let jdqd = d.jacobian_dot(&q, &qd).expect("pantograph J̇") * qd;
        let m = d.mass_matrix(&q).expect("pantograph M");
        let bias = d.coriolis_matrix(&q, &qd).expect("pantograph C") * qd
            + d.gravity_torque(&q)
            + d.friction_torque(&qd, &qd);
        let x = self.x();
        self.f_h = hand_step(
            &mut self.q,
            &mut self.qd,
            &j,
            &jdqd,
            &m,
            &bias,
            tau,
            hand,
            &x,
            dt,
        );
    }
}
