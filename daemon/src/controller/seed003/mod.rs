//! Seed 003's site controller: the AHPF (or CHPF) law of [`crate::laws::ahpf`] on one
//! `dual-arm` plant, with the safety supervision the law itself does not have.
//!
//! Inputs from the plant's state (see `tandem_plant::dual_arm_process`): joints `q[0..6]`,
//! `qd[0..6]`; wrist F/T `wrench[0..6]` (`wrench_count` 6, 0 when the sensors gave no sample);
//! vision: the flange poses in `q[6..12]` and the tip pose in `base_pose`.
//!
//! Safe state (latched until the next activation): `τ = −D q̇` (D = [`SAFE_DAMPING`]) when
//! * the grasp is torn: the distance between the two flanges, which the rigid grasp keeps
//!   constant, differs from its value at activation by more than [`TEAR_TOLERANCE_M`];
//! * the F/T sensors are stale: no sample for more than [`FT_STALE_CYCLES`] cycles;
//! * the law produced a non-finite torque.
//!
//! Each is counted ([`Seed003Counters`]).

pub mod telemetry;

use crate::laws::ahpf::control::{Ahpf, AhpfIn, AhpfOut};
use crate::scheme::RoleController;
use crate::site::io::{SiteIn, SiteOut};
use nalgebra::{SVector, Vector3};
use tandem_ipc::command_mode;

/// Joint damping of the safe state, N·m·s/rad.
pub const SAFE_DAMPING: f64 = 2.0;
/// Change of the flange distance that means a torn grasp, m.
pub const TEAR_TOLERANCE_M: f64 = 0.005;
/// Consecutive cycles without an F/T sample after which the sensors count as stale.
pub const FT_STALE_CYCLES: u32 = 5;
/// First `q` entry of the vision-measured flange poses.
pub const VISION_START: usize = 6;

/// Fault counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Seed003Counters {
    pub grasp_torn: u64,
    pub ft_stale: u64,
    pub non_finite: u64,
    pub safe_cycles: u64,
    pub law_cycles: u64,
}

/// Why the controller holds the arms in the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    GraspTorn,
    FtStale,
    NonFinite,
}

/// Hook for what a cycle computed (the scheme publishes it as telemetry).
pub trait Telemetry {
    fn publish(
        &mut self,
        t_site: f64,
        t_law: f64,
        law: &Ahpf,
        out: &AhpfOut,
        c: &Seed003Counters,
        fault: Option<Fault>,
    );
}

/// No telemetry (tests).
pub struct NoTelemetry;
impl Telemetry for NoTelemetry {
    fn publish(
        &mut self,
        _: f64,
        _: f64,
        _: &Ahpf,
        _: &AhpfOut,
        _: &Seed003Counters,
        _: Option<Fault>,
    ) {
    }
}

/// The seed-003 role controller.
pub struct Seed003Robot<T: Telemetry> {
    pub law: Ahpf,
    pub counters: Seed003Counters,
    pub fault: Option<Fault>,
    telemetry: T,
    flange_distance0: f64,
    ft_missing: u32,
    /// Activation time on the site clock.
    t0: f64,
    last_fe: SVector<f64, 6>,
    out: AhpfOut,
}

/// The law's inputs from the plant's state.
pub fn law_input(s: &SiteIn, t0: f64, last_fe: &SVector<f64, 6>) -> AhpfIn {
    let st = &s.plants[0].state;
    let v = |k: usize| Vector3::new(st.q[k], st.q[k + 1], st.q[k + 2]);
    let f_e = if st.wrench_count >= 6 {
        SVector::<f64, 6>::from_column_slice(&st.wrench)
    } else {
        *last_fe
    };
    AhpfIn {
        t: s.t_s - t0,
        dt: s.dt_s,
        q: SVector::<f64, 6>::from_column_slice(&st.q[..6]),
        qd: SVector::<f64, 6>::from_column_slice(&st.qd[..6]),
        f_e,
        x_e: [v(VISION_START), v(VISION_START + 3)],
        x_t: Vector3::new(st.base_pose[0], st.base_pose[1], st.base_pose[2]),
    }
}

fn flange_distance(i: &AhpfIn) -> f64 {
    (i.x_e[0].fixed_rows::<2>(0) - i.x_e[1].fixed_rows::<2>(0)).norm()
}

impl<T: Telemetry> Seed003Robot<T> {
    pub fn new(law: Ahpf, telemetry: T) -> Self {
        Self {
            law,
            counters: Seed003Counters::default(),
            fault: None,
            telemetry,
            flange_distance0: 0.0,
            ft_missing: 0,
            t0: 0.0,
            last_fe: SVector::zeros(),
            out: AhpfOut::default(),
        }
    }

    fn trip(&mut self, f: Fault) {
        if self.fault.is_none() {
            match f {
                Fault::GraspTorn => self.counters.grasp_torn += 1,
                Fault::FtStale => self.counters.ft_stale += 1,
                Fault::NonFinite => self.counters.non_finite += 1,
            }
            self.fault = Some(f);
        }
    }
}

impl<T: Telemetry> RoleController for Seed003Robot<T> {
    fn activate(&mut self, input: &SiteIn) {
        self.t0 = input.t_s;
        self.fault = None;
        self.ft_missing = 0;
        let i = law_input(input, self.t0, &self.last_fe);
        self.last_fe = i.f_e;
        self.flange_distance0 = flange_distance(&i);
        self.law.activate(&i);
    }

    fn step(&mut self, input: &SiteIn, out: &mut SiteOut) {
        let st = &input.plants[0].state;
        if st.wrench_count >= 6 {
            self.ft_missing = 0;
        } else {
            self.ft_missing = self.ft_missing.saturating_add(1);
        }
        let i = law_input(input, self.t0, &self.last_fe);
        self.last_fe = i.f_e;
        if (flange_distance(&i) - self.flange_distance0).abs() > TEAR_TOLERANCE_M {
            self.trip(Fault::GraspTorn);
        }
        if self.ft_missing > FT_STALE_CYCLES {
            self.trip(Fault::FtStale);
        }
        let p = &mut out.plants[0];
        p.mode = command_mode::TORQUE;
        p.mixed_split = 0;
        if self.fault.is_none() {
            let o = self.law.step(&i);
            if o.tau.iter().all(|x| x.is_finite()) {
                self.out = o;
                p.torque[..6].copy_from_slice(o.tau.as_slice());
                self.counters.law_cycles += 1;
            } else {
                self.trip(Fault::NonFinite);
            }
        }
        if self.fault.is_some() {
            self.counters.safe_cycles += 1;
            for k in 0..6 {
                let t = -SAFE_DAMPING * i.qd[k];
                p.torque[k] = if t.is_finite() { t } else { 0.0 };
            }
        }
        self.telemetry.publish(
            input.t_s,
            i.t,
            &self.law,
            &self.out,
            &self.counters,
            self.fault,
        );
    }

    /// The law starts from the measured state (its integrals at zero, the COM estimate from
    /// the measurement); scaling its torques in would only perturb the force loops.
    fn ramp_in(&self) -> bool {
        false
    }
}
