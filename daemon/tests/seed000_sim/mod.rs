//! Shared in-process plants for the seed-000 controller tests (no transport).
#![allow(dead_code)]

use nalgebra::{SVector, Vector2, Vector3, Vector4};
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
            operator: tandem_ipc::OperatorPacket::zeroed(),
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
/// the hand rigidly attached to the handle, so the device sees f_h from the hand.
pub struct Hand<const N: usize> {
    pub m: f64,
    pub d: f64,
    pub k: f64,
    pub target: SVector<f64, N>,
}

impl<const N: usize> Hand<N> {
    /// The force the operator applies to the handle, given handle x, ẋ and last ẍ.
    pub fn force(
        &self,
        x: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        (self.target - x) * self.k - xd * self.d - xdd * self.m
    }
}

pub struct PhantomPlant {
    pub dev: Phantom,
    pub q: Vector3<f64>,
    pub qd: Vector3<f64>,
    pub xdd: Vector3<f64>,
}

impl PhantomPlant {
    pub fn new(q: Vector3<f64>) -> Self {
        Self {
            dev: Phantom::default(),
            q,
            qd: Vector3::zeros(),
            xdd: Vector3::zeros(),
        }
    }
    pub fn x(&self) -> Vector3<f64> {
        self.dev.position(&self.q)
    }
    pub fn xd(&self) -> Vector3<f64> {
        self.dev.jacobian(&self.q) * self.qd
    }
    /// One step with torque `tau` and operator force `f_h` (held over dt).
    pub fn step(&mut self, tau: &Vector3<f64>, f_h: &Vector3<f64>, dt: f64) {
        let xd0 = self.xd();
        let qdd = self
            .dev
            .forward_dynamics(&self.q, &self.qd, tau, f_h)
            .expect("phantom FD");
        self.qd += qdd * dt;
        self.q += self.qd * dt;
        self.xdd = (self.xd() - xd0) / dt;
    }
}

pub struct PantoPlant {
    pub dev: Pantograph,
    pub q: Vector2<f64>,
    pub qd: Vector2<f64>,
    pub xdd: Vector2<f64>,
}

impl PantoPlant {
    pub fn new(q: Vector2<f64>) -> Self {
        Self {
            dev: Pantograph::default(),
            q,
            qd: Vector2::zeros(),
            xdd: Vector2::zeros(),
        }
    }
    pub fn x(&self) -> Vector2<f64> {
        self.dev.position(&self.q).expect("pantograph FK")
    }
    pub fn xd(&self) -> Vector2<f64> {
        self.dev.jacobian(&self.q).expect("pantograph J") * self.qd
    }
    pub fn step(&mut self, tau: &Vector2<f64>, f_h: &Vector2<f64>, dt: f64) {
        let xd0 = self.xd();
        let qdd = self
            .dev
            .forward_dynamics(&self.q, &self.qd, tau, f_h)
            .expect("pantograph FD");
        self.qd += qdd * dt;
        self.q += self.qd * dt;
        self.xdd = (self.xd() - xd0) / dt;
    }
}
