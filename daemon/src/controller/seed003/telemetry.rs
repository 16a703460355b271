//! What the seed-003 law computed each cycle, published for the recorder and the report on
//! `plant/<plant>-law/truth` as a [`PlantTruth`] (the generic values record), indexed by
//! [`layout`]. The scheme interface has no output for a controller's internal estimates (the
//! COM estimate, the parameter estimates), so the controller opens this one publisher itself,
//! with the runtime's ordinary ports, when it is built (not in a cycle).

use super::{Fault, Seed003Counters, Telemetry};
use crate::laws::ahpf::control::{Ahpf, AhpfOut};
use crate::scheme::SiteContext;
use tandem_ipc::{Header, PlantTruth, MAX_TRUTH_VALUES};
use tandem_runtime::ports::{publish, ChannelKind, Ports, Pub};

/// Index layout of the telemetry values.
pub mod layout {
    /// Desired tip pose x_td (3).
    pub const X_TD: usize = 0;
    /// Tip error x̃_t (3).
    pub const TIP_ERR: usize = 3;
    /// Measured internal force λ_I, estimated contact force λ_t.
    pub const LAMBDA_I: usize = 6;
    pub const LAMBDA_T: usize = 7;
    /// COM estimate x̂_o (2).
    pub const COM: usize = 8;
    /// θ̂_k (6).
    pub const THETA_K: usize = 10;
    /// θ̂_Jod (m_o, I_o).
    pub const THETA_JOD: usize = 16;
    pub const THETA_FT: usize = 18;
    pub const THETA_FI: usize = 19;
    /// Counters: torn grasps, stale F/T, non-finite torques, safe cycles, law cycles.
    pub const GRASP_TORN: usize = 20;
    pub const FT_STALE: usize = 21;
    pub const NON_FINITE: usize = 22;
    pub const SAFE_CYCLES: usize = 23;
    pub const LAW_CYCLES: usize = 24;
    /// 1 while in the safe state.
    pub const IN_SAFE: usize = 25;
    /// θ̂_mdr (12).
    pub const THETA_MDR: usize = 26;
    /// r̂ (6).
    pub const R_HAT: usize = 38;
    /// Torques (6).
    pub const TAU: usize = 44;
    /// Time since the law's activation, s (the desired trajectory's clock).
    pub const LAW_T: usize = 50;
    pub const COUNT: usize = 51;
}

/// The telemetry channel's plant-like name: `<plant>-law`.
pub fn channel_plant_name(plant: &str) -> String {
    format!("{plant}-law")
}

/// The publisher.
pub struct LawTelemetry {
    _ports: Ports,
    publ: Pub<PlantTruth>,
    rec: PlantTruth,
    seq: u64,
}

/// Opens the telemetry publisher of the site's plant.
pub fn open(ctx: &SiteContext) -> Result<LawTelemetry, String> {
    let plant = ctx
        .dep
        .plants_at(&ctx.site.name)
        .next()
        .ok_or("seed003: no plant at the site")?;
    let process = format!("tandemd-{}-law", ctx.site.name);
    let ports = Ports::open(&ctx.dep.name, &process).map_err(|e| e.to_string())?;
    let name = ports
        .names
        .plant_truth(&channel_plant_name(&plant.name))
        .map_err(|e| e.to_string())?;
    let publ = ports
        .publisher(&name, ChannelKind::Stream)
        .map_err(|e| e.to_string())?;
    Ok(LawTelemetry {
        _ports: ports,
        publ,
        rec: PlantTruth::zeroed(),
        seq: 0,
    })
}

impl Telemetry for LawTelemetry {
    fn publish(
        &mut self,
        t_site: f64,
        t_law: f64,
        law: &Ahpf,
        out: &AhpfOut,
        c: &Seed003Counters,
        fault: Option<Fault>,
    ) {
        use layout::*;
        let v = &mut self.rec.values;
        v[X_TD..X_TD + 3].copy_from_slice(out.x_td.as_slice());
        v[TIP_ERR..TIP_ERR + 3].copy_from_slice(out.tip_error.as_slice());
        v[LAMBDA_I] = out.lambda_i;
        v[LAMBDA_T] = out.lambda_t;
        v[COM..COM + 2].copy_from_slice(out.com.as_slice());
        v[THETA_K..THETA_K + 6].copy_from_slice(law.theta_k.as_slice());
        v[THETA_JOD..THETA_JOD + 2].copy_from_slice(law.theta_jod.as_slice());
        v[THETA_FT] = law.theta_ft;
        v[THETA_FI] = law.theta_fi;
        v[GRASP_TORN] = c.grasp_torn as f64;
        v[FT_STALE] = c.ft_stale as f64;
        v[NON_FINITE] = c.non_finite as f64;
        v[SAFE_CYCLES] = c.safe_cycles as f64;
        v[LAW_CYCLES] = c.law_cycles as f64;
        v[IN_SAFE] = fault.is_some() as u8 as f64;
        v[THETA_MDR..THETA_MDR + 12].copy_from_slice(law.theta_mdr.as_slice());
        v[R_HAT..R_HAT + 6].copy_from_slice(law.com.r.as_slice());
        v[TAU..TAU + 6].copy_from_slice(out.tau.as_slice());
        v[LAW_T] = t_law;
        for x in v.iter_mut() {
            if !x.is_finite() {
                *x = 0.0;
            }
        }
        self.seq += 1;
        // stamped with the site's clock (stepped or wall), not read here
        self.rec.header = Header::valid(self.seq, (t_site.max(0.0) * 1e9) as u64, 0);
        self.rec.count = COUNT as u32;
        self.rec.sim_time_s = t_site;
        publish(&self.publ, &self.rec);
    }
}

const _: () = assert!(layout::COUNT <= MAX_TRUTH_VALUES);
