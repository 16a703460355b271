//! Seed 003 (Ren et al. 2017): adaptive hybrid position/force control of two planar arms
//! holding an unknown object (AHPF), and the conventional scheme (CHPF). One site, role
//! `robot`, one `dual-arm` plant; no device, no link.
//!
//! Configuration (besides the `[[plant]]`'s own parameters, whose `surface` and `initial_q` the
//! controller reads too: the environment geometry is known, Assumption 3):
//! ```toml
//! [scenario]
//! controller = "ahpf"       # or "chpf"
//! trajectory = "flat"       # free (72) | flat (73) | curved (75); default: the plant's surface
//! offset_m = [0.0, 0.0, 0.0] # added to the desired tip pose (x, y, θ)
//! grasp = "vision"          # or "model": grasp points from the law's own kinematics θ̂_k
//! force_integrals = true    # false: no (23)–(24), force errors act proportionally only
//! theta_reflect_s = 20.0    # optional, not the paper's: θ_td turns back every 20 s (runs > 20 s)
//! ```
//!
//! # AHPF against CHPF: why the paper's "CHPF loses internal-force control" needs its CHPF
//! The paper's CHPF is "a conventional visual servoing controller without adaptation" and is
//! not written down. Read as *this* law with every adaptation and the COM estimator off
//! (`force_integrals = true`, `grasp = "vision"`), it does **not** lose the internal force:
//! its internal-force error came out 0.02 N against AHPF's 0.03–0.33 N. Two reasons:
//! * λ_I = 𝓕F_e (13) depends only on the direction of the grasp line, `p₂ − p₁`. A wrong COM
//!   (r̂ᵢ = rᵢ + δ) or wrong lever lengths (r̂ = 0.8 r) leave it unchanged, and even with the
//!   grasp points taken from the CHPF's wrong kinematics (`grasp = "model"`, lengths 0.8 ×
//!   true) the direction error δ enters as 1/cos δ − 1, second order.
//! * The integral γΔλ_FI of (44) (with κ𝓝𝓕ᵀΔλ_FI in (26)) removes any constant error of the
//!   torque map `Ĵ_Dᵀ𝓕ᵀ` that the wrong Ĵ_D makes, so the measured and the true λ_I meet 20 N.
//!
//! A conventional hybrid position/force scheme feeds the force errors back proportionally: the
//! integrals (23)–(24) (and with them (25)'s β term, (26)'s κ term and (44)'s γ terms) are
//! what the paper introduces. Without them (`force_integrals = false`) the figure reproduces.
//! Measured in process (`daemon/tests/all/seed003_closed_loop.rs`, profile `stable`, 20 s,
//! RMS over the last 5 s; internal-force / contact-force error, N):
//!
//! | scheme | free | flat | curved |
//! |---|---|---|---|
//! | AHPF | 0.33 / – | 0.027 / 0.022 | 0.18 / 0.18 |
//! | CHPF, integrals on, vision grasp | 0.021 / – | 0.016 / 0.044 | 0.020 / 0.081 |
//! | CHPF, integrals on, model grasp | 0.021 / – | 0.017 / 0.042 | 0.018 / 0.084 |
//! | CHPF, γ = 0 (integrals still in (25)–(26)) | 2.54 / – | 1.27 / 0.16 | 2.71 / 0.83 |
//! | CHPF, no integrals, vision grasp | 3.96 / – | 5.02 / 7.39 | 3.86 / 6.56 |
//! | CHPF, no integrals, model grasp (the configs) | 3.93 / – | 4.95 / 7.49 | 3.84 / 6.50 |
//!
//! so CHPF/AHPF of the internal-force error is 12× / 180× / 21× with the configs' CHPF
//! (`config/dual-arm-*-chpf.toml`: `force_integrals = false`, `grasp = "model"`, the paper's
//! model uncertainty: nominal lengths 0.8 × true, no COM estimate), and below 1 with the
//! integrals. The contact-force error of that CHPF (6.5–7.5 N) is the paper's "non-negligible"
//! one (Sec. 5.2, remark 2).
//! Gains: profile `paper` (Sec. 5, [`AhpfGains::PAPER`]) and `stable` ([`STABLE`]).

use super::{PlantSlot, ReportSpec, RoleController, RoleSpec, Scheme, SiteContext};
use crate::controller::seed003::Seed003Robot;
use crate::laws::ahpf::control::{Ahpf, AhpfGains, GraspSource, Variant};
use crate::laws::ahpf::trajectory::Trajectory;
use nalgebra::{Vector2, Vector3};
use tandem_model::dual_arm::PAPER_Q0;
use tandem_model::{DualArm, Surface};

/// The seed-003 scheme.
pub struct Seed003;

/// The one role: the dual-arm robot site.
pub const ROBOT: RoleSpec = RoleSpec {
    name: "robot",
    about: "two planar 3R arms holding one object (dual-arm plant), AHPF or CHPF",
    devices: &[],
    plants: &[PlantSlot {
        model: "dual-arm",
        dof: 6,
    }],
    links_in: &[],
    links_out: &[],
};

const ROLES: [RoleSpec; 1] = [ROBOT];

/// Gain profiles of the scheme.
pub const PROFILES: &[&str] = &["paper", "stable"];

/// Profile `stable`: [`AhpfGains::STABLE`] (the Sec. 5 gains except `L_k` and `K`; why, with
/// figures, beside it).
pub const STABLE: AhpfGains = AhpfGains::STABLE;

/// Smallest singular value of an arm's Jacobian the desired trajectory may pass through. The
/// paper's 20-s trajectories keep σ_min ≥ 0.09 (free), 0.145 (flat), 0.14 (curved); run longer,
/// their monotone θ_td takes arm 2 below 0.05 at 31.6 s, 23.9 s and 21.4 s (and the law loses
/// the chain there: the free-space run diverges at 32 s).
pub const SINGULAR_PATH_SIGMA: f64 = 0.05;

/// How often the reachability check samples the trajectory, s.
const REACH_STEP_S: f64 = 0.01;

/// What a seed-003 site runs, read from the deployment.
#[derive(Debug, Clone)]
pub struct Seed003Setup {
    pub variant: Variant,
    pub gains: AhpfGains,
    pub trajectory: Trajectory,
    pub offset: Vector3<f64>,
    pub surface: Surface,
    pub chain: DualArm,
    pub duration_s: f64,
    pub grasp: GraspSource,
    pub force_integrals: bool,
    pub theta_reflect_s: Option<f64>,
    /// The start q_D(0) (its elbow signs are the branch the reachability check follows).
    pub q0: [f64; 6],
}

fn err(field: &str, value: impl std::fmt::Display, allowed: &str) -> String {
    format!("{field} = {value}: allowed {allowed}")
}

fn str_key<'a>(t: &'a toml::Table, key: &str, field: &str) -> Result<Option<&'a str>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(v) => Err(err(field, v, "a string")),
    }
}

fn bool_key(t: &toml::Table, key: &str, field: &str) -> Result<Option<bool>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
        Some(v) => Err(err(field, v, "true or false")),
    }
}

fn floats<const N: usize>(
    t: &toml::Table,
    key: &str,
    field: &str,
) -> Result<Option<[f64; N]>, String> {
    let Some(v) = t.get(key) else { return Ok(None) };
    let bad = || err(field, v, &format!("an array of {N} finite numbers"));
    let a = v.as_array().ok_or_else(bad)?;
    if a.len() != N {
        return Err(bad());
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_float()
            .or_else(|| x.as_integer().map(|i| i as f64))
            .ok_or_else(bad)?;
        if !o.is_finite() {
            return Err(bad());
        }
    }
    Ok(Some(out))
}

impl Seed003Setup {
    /// Reads and checks the set-up of `site`: profile, `[scenario]`, the plant's surface and
    /// start, and that the whole desired trajectory is reachable by both arms.
    pub fn from_context(ctx: &SiteContext) -> Result<Self, String> {
        let dep = ctx.dep;
        let si = dep.site_index(&ctx.site.name).unwrap_or(0);
        let profile = ctx
            .site
            .profile
            .clone()
            .unwrap_or_else(|| ctx.controller.profile.clone());
        let gains = match profile.as_str() {
            "paper" => AhpfGains::PAPER,
            "stable" => STABLE,
            p => {
                return Err(err(
                    &format!("site[{si}].profile"),
                    format!("{p:?}"),
                    &format!("one of {PROFILES:?}"),
                ))
            }
        };
        gains
            .validate()
            .map_err(|(f, v)| err(&format!("profile {profile}.{f}"), v, "a finite value > 0"))?;
        let sc = &dep.scenario;
        let variant = match str_key(sc, "controller", "scenario.controller")?.unwrap_or("ahpf") {
            "ahpf" => Variant::Ahpf,
            "chpf" => Variant::Chpf,
            v => {
                return Err(err(
                    "scenario.controller",
                    format!("{v:?}"),
                    "\"ahpf\" or \"chpf\"",
                ))
            }
        };
        let (pi, plant) = dep
            .plants
            .iter()
            .enumerate()
            .find(|(_, p)| p.site == ctx.site.name)
            .ok_or_else(|| format!("site {:?} has no dual-arm plant", ctx.site.name))?;
        let pfield = format!("plant[{pi}]");
        let surface_name =
            str_key(&plant.params, "surface", &format!("{pfield}.surface"))?.unwrap_or("free");
        let surface = match surface_name {
            "free" => Surface::Free,
            "flat" => Surface::paper_flat(),
            "curved" => Surface::paper_cylinder(),
            v => {
                return Err(err(
                    &format!("{pfield}.surface"),
                    format!("{v:?}"),
                    "\"free\", \"flat\" or \"curved\"",
                ))
            }
        };
        let tr_name = str_key(sc, "trajectory", "scenario.trajectory")?.unwrap_or(surface_name);
        let trajectory = Trajectory::parse(tr_name).ok_or_else(|| {
            err(
                "scenario.trajectory",
                format!("{tr_name:?}"),
                "\"free\", \"flat\" or \"curved\"",
            )
        })?;
        let offset = floats::<3>(sc, "offset_m", "scenario.offset_m")?.unwrap_or([0.0; 3]);
        let grasp = match str_key(sc, "grasp", "scenario.grasp")?.unwrap_or("vision") {
            "vision" => GraspSource::Vision,
            "model" => GraspSource::Model,
            v => {
                return Err(err(
                    "scenario.grasp",
                    format!("{v:?}"),
                    "\"vision\" or \"model\"",
                ))
            }
        };
        let force_integrals =
            bool_key(sc, "force_integrals", "scenario.force_integrals")?.unwrap_or(true);
        let theta_reflect_s = match sc.get("theta_reflect_s") {
            None => None,
            Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
                Some(x) if x.is_finite() && x > 0.0 => Some(x),
                _ => {
                    return Err(err(
                        "scenario.theta_reflect_s",
                        v,
                        "a finite number of seconds > 0",
                    ))
                }
            },
        };
        let q0 = floats::<6>(&plant.params, "initial_q", &format!("{pfield}.initial_q"))?
            .unwrap_or(PAPER_Q0);
        let p = DualArm::paper();
        let tip0 = p.tip_pose(&p.object_from_flange1(&p.flange_poses(&PAPER_Q0)[0]));
        let chain = DualArm::closed_at(p.arms, p.r, &q0, &tip0, p.object_mass, p.object_inertia);
        let duration_s = dep.duration_s.unwrap_or(60.0).clamp(0.0, 3600.0);
        let s = Self {
            variant,
            gains,
            trajectory,
            offset: Vector3::from_column_slice(&offset),
            surface,
            chain,
            duration_s,
            grasp,
            force_integrals,
            theta_reflect_s,
            q0,
        };
        s.check_reachable()?;
        Ok(s)
    }

    /// Every sample of the desired tip pose over the run must put both grasps within reach of
    /// their arm (the inverse kinematics of each flange pose exists, on the start's elbow
    /// branch) and keep both arms away from singular (σ_min(J_i) ≥ [`SINGULAR_PATH_SIGMA`]).
    /// The error names `scenario.offset_m` when the path leaves the workspace and `duration_s`
    /// when it reaches a singularity (the paper's monotone θ_td, past ≈ 20 s; see
    /// `scenario.theta_reflect_s`).
    pub fn check_reachable(&self) -> Result<(), String> {
        let n = (self.duration_s / REACH_STEP_S).ceil() as usize;
        // first the workspace over the whole run, then the singularities
        for singular in [false, true] {
            for k in 0..=n {
                let t = k as f64 * REACH_STEP_S;
                let x_t = self
                    .trajectory
                    .at_with(t, &self.offset, self.theta_reflect_s)
                    .x;
                let x_o = self.chain.object_from_tip(&x_t);
                for i in 0..2 {
                    let g = self.chain.grasp_pose(&x_o, i);
                    let arm = &self.chain.arms[i];
                    let elbow = if self.q0[3 * i + 1] < 0.0 { -1.0 } else { 1.0 };
                    match arm.ik(&g, elbow) {
                        None if !singular => {
                            let b = &arm.base;
                            let w = Vector2::new(g.x, g.y) - Vector2::new(b[0], b[1]);
                            let why = format!(
                                "trajectory unreachable at t = {t:.2} s: arm {}'s grasp {:.3} m from its base",
                                i + 1,
                                w.norm()
                            );
                            // the paper's trajectory itself leaves the workspace only when run
                            // too long; otherwise the offset moved it out
                            let (field, value) = if self.offset == Vector3::zeros() {
                                ("duration_s", format!("{} ({why})", self.duration_s))
                            } else {
                                (
                                    "scenario.offset_m",
                                    format!("{:?} ({why})", self.offset.as_slice()),
                                )
                            };
                            return Err(err(
                                field,
                                value,
                                "a desired tip trajectory both arms can reach for the whole run",
                            ));
                        }
                        Some(q) if singular => {
                            let sigma = arm.jacobian(&q).singular_values().min();
                            if sigma < SINGULAR_PATH_SIGMA {
                                return Err(err(
                                    "duration_s",
                                    format!(
                                        "{} (the desired trajectory takes arm {} to σ_min(J) = {sigma:.3} at t = {t:.2} s)",
                                        self.duration_s,
                                        i + 1
                                    ),
                                    &format!(
                                        "a run whose trajectory keeps both arms at σ_min(J) ≥ {SINGULAR_PATH_SIGMA} (shorter, or scenario.theta_reflect_s)"
                                    ),
                                ));
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    pub fn law(&self) -> Ahpf {
        let mut law = Ahpf::new(
            self.variant,
            self.gains,
            self.trajectory,
            self.offset,
            self.surface,
            &self.chain,
        );
        law.grasp = self.grasp;
        law.force_integrals = self.force_integrals;
        law.theta_reflect_s = self.theta_reflect_s;
        law
    }
}

impl Scheme for Seed003 {
    fn name(&self) -> &'static str {
        "seed003"
    }
    fn about(&self) -> &'static str {
        "dual-arm adaptive hybrid position/force control of an unknown object (Ren et al.)"
    }
    fn roles(&self) -> &'static [RoleSpec] {
        &ROLES
    }
    fn profiles(&self) -> &'static [&'static str] {
        PROFILES
    }
    fn check(&self, ctx: &SiteContext) -> Result<(), tandem_runtime::Error> {
        Seed003Setup::from_context(ctx)?;
        Ok(())
    }
    fn controller(
        &self,
        ctx: &SiteContext,
    ) -> Result<Box<dyn RoleController>, tandem_runtime::Error> {
        let s = Seed003Setup::from_context(ctx)?;
        let tele = crate::controller::seed003::telemetry::open(ctx)?;
        Ok(Box::new(Seed003Robot::new(s.law(), tele)))
    }
    fn report(&self) -> ReportSpec {
        ReportSpec {
            figures: &[
                "seed003-tip",
                "seed003-forces",
                "seed003-com",
                "seed003-params",
                "seed003-top",
            ],
            table: "AHPF against CHPF: tip, internal-force and contact-force errors (last 5 s)",
        }
    }
}
