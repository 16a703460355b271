//! Seed 001 (Sharifi et al.): multi-operator tele-rehabilitation with a virtual object. Three
//! operator sites (therapist, patient, trainee), each a Phantom; one VE site whose plant
//! (`virtual-env`) holds the ball, the three mirror manipulators and the VF. The VE site runs the
//! sliding-mode law (22), the split (34)–(35) and the internal-force law (36)–(41); only the
//! handle motion (operator → VE) and the rendered force (VE → operator) cross the links.
//!
//! Scheme parameters, `[scenario.telerehab]` of the deployment: `squeeze_n` (desired internal
//! force per mirror, N) and `[scenario.telerehab.zeta]`, the load distribution ζ_i of (9) keyed
//! by operator site name (every operator site needs one, each ≥ 0).

use super::{
    DeviceSlot, LinkSlot, PlantSlot, ReportSpec, RoleController, RoleSpec, Scheme, SiteContext,
};
use crate::controller::seed001::{RehabOperator, VeController, VeGains};
use tandem_model::telerehab::layout;
use tandem_runtime::config::ConfigError;
use tandem_runtime::DeploymentConfig;

/// The seed-001 scheme.
pub struct Seed001;

const CHANNELS: [u32; 1] = [3];

/// An operator site: one Phantom, one link each way to the VE.
pub const OPERATOR: RoleSpec = RoleSpec {
    name: "operator",
    about: "one operator (therapist, patient or trainee) at a Phantom",
    devices: &[DeviceSlot {
        task: "primary",
        dof: 3,
        task_dim: 3,
        required: true,
    }],
    plants: &[],
    links_in: &[LinkSlot {
        peer_role: "ve",
        channel_dims: &CHANNELS,
        about: "channel 0 = (ball − origin, ball velocity, force to render), VE frame",
    }],
    links_out: &[LinkSlot {
        peer_role: "ve",
        channel_dims: &CHANNELS,
        about: "channel 0 = (handle displacement, handle velocity, hand force), VE frame",
    }],
};

/// The VE site: the virtual-environment plant, a link each way per operator.
pub const VE: RoleSpec = RoleSpec {
    name: "ve",
    about: "the virtual environment: ball, mirror manipulators, VF; the cooperative controller",
    devices: &[],
    plants: &[PlantSlot {
        model: "virtual-env",
        dof: layout::STATE_COUNT as u32,
    }],
    links_in: &[LinkSlot {
        peer_role: "operator",
        channel_dims: &CHANNELS,
        about: "channel 0 = (handle displacement, handle velocity, hand force), VE frame",
    }],
    links_out: &[LinkSlot {
        peer_role: "operator",
        channel_dims: &CHANNELS,
        about: "channel 0 = (ball − origin, ball velocity, force to render), VE frame",
    }],
};

const ROLES: [RoleSpec; 2] = [OPERATOR, VE];

/// The operator sites of the file in order (mirror i ↔ the i-th operator site).
pub fn operator_sites(dep: &DeploymentConfig) -> Vec<&str> {
    dep.sites
        .iter()
        .filter(|s| s.role == OPERATOR.name && dep.site_scheme(s) == Some("seed001"))
        .map(|s| s.name.as_str())
        .collect()
}

/// `[scenario.telerehab]`, checked: ζ for every operator site, each finite and ≥ 0.
pub fn scheme_params(
    dep: &DeploymentConfig,
    dir: &std::path::Path,
) -> Result<VeGains, ConfigError> {
    let (table, prefix) = dep.resolved_scenario(dir)?;
    let path = format!("{prefix}.telerehab");
    let t = match table.get("telerehab") {
        Some(toml::Value::Table(t)) => t.clone(),
        Some(v) => return Err(ConfigError::new(path, v.to_string(), "a table")),
        None => {
            return Err(ConfigError::new(
                path,
                "missing",
                "a table with zeta (one ζ per operator site)",
            ))
        }
    };
    let mut g = VeGains::default();
    for (k, v) in &t {
        match (k.as_str(), v) {
            ("squeeze_n", v) => {
                let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                match x {
                    Some(x) if x.is_finite() && (0.0..=5.0).contains(&x) => g.squeeze_n = x,
                    _ => {
                        return Err(ConfigError::new(
                            format!("{path}.squeeze_n"),
                            v.to_string(),
                            "a value in [0, 5] N",
                        ))
                    }
                }
            }
            ("zeta", toml::Value::Table(_)) => {}
            _ => {
                return Err(ConfigError::new(
                    format!("{path}.{k}"),
                    v.to_string(),
                    "one of squeeze_n, zeta",
                ));
            }
        }
    }
    let zeta = match t.get("zeta") {
        Some(toml::Value::Table(z)) => z,
        _ => {
            return Err(ConfigError::new(
                format!("{path}.zeta"),
                "missing",
                "a table: operator site name = ζ",
            ))
        }
    };
    let ops = operator_sites(dep);
    if ops.len() != layout::MIRRORS {
        return Err(ConfigError::new(
            "site",
            format!("{} operator sites {ops:?}", ops.len()),
            format!(
                "scheme seed001: exactly {} (the virtual-env plant has {} mirrors)",
                layout::MIRRORS,
                layout::MIRRORS
            ),
        ));
    }
    for k in zeta.keys() {
        if !ops.contains(&k.as_str()) {
            return Err(ConfigError::new(
                format!("{path}.zeta.{k}"),
                "",
                format!("an operator site: one of {ops:?}"),
            ));
        }
    }
    for (i, name) in ops.iter().enumerate() {
        let field = format!("{path}.zeta.{name}");
        let v = zeta
            .get(*name)
            .ok_or_else(|| ConfigError::new(field.clone(), "missing", "a finite value ≥ 0"))?;
        let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        match x {
            Some(x) if x.is_finite() && x >= 0.0 => g.zeta[i] = x,
            _ => {
                return Err(ConfigError::new(
                    field,
                    v.to_string(),
                    "a finite value ≥ 0 (ζ_i, the load share of (9))",
                ))
            }
        }
    }
    if g.zeta.iter().sum::<f64>() <= 0.0 {
        return Err(ConfigError::new(
            format!("{path}.zeta"),
            format!("{:?}", g.zeta),
            "at least one ζ > 0",
        ));
    }
    Ok(g)
}

/// The VE plant's `[[plant]]` parameters (its geometry and its safe hold).
fn ve_config(dep: &DeploymentConfig, site: &str) -> Result<tandem_plant::ve::VeConfig, String> {
    let p = dep
        .plants_at(site)
        .next()
        .ok_or_else(|| format!("site {site}: no virtual-env plant"))?;
    tandem_plant::ve::VeConfig::from_table(&p.params, &p.name).map_err(|e| e.to_string())
}

impl Scheme for Seed001 {
    fn name(&self) -> &'static str {
        "seed001"
    }
    fn about(&self) -> &'static str {
        "multi-operator tele-rehabilitation with a virtual object (Sharifi et al.)"
    }
    fn roles(&self) -> &'static [RoleSpec] {
        &ROLES
    }
    fn profiles(&self) -> &'static [&'static str] {
        &[]
    }
    fn controller(
        &self,
        ctx: &SiteContext,
    ) -> Result<Box<dyn RoleController>, tandem_runtime::Error> {
        if ctx.role.name == OPERATOR.name {
            return Ok(Box::new(RehabOperator::default()));
        }
        let gains = scheme_params(ctx.dep, ctx.dir).map_err(|e| e.to_string())?;
        let plant = ve_config(ctx.dep, &ctx.site.name)?;
        let params = plant.params();
        let ops = operator_sites(ctx.dep);
        let index = |s: &str| ops.iter().position(|o| *o == s).unwrap_or(usize::MAX);
        let is_op = |s: &str| ctx.dep.site(s).is_some_and(|x| x.role == OPERATOR.name);
        // the site runner's link order: the file's order, filtered by the peer's role
        let link_in: Vec<usize> = ctx
            .dep
            .links_into(&ctx.site.name)
            .filter(|l| is_op(&l.from))
            .map(|l| index(&l.from))
            .collect();
        let link_out: Vec<usize> = ctx
            .dep
            .links_from(&ctx.site.name)
            .filter(|l| is_op(&l.to))
            .map(|l| index(&l.to))
            .collect();
        Ok(Box::new(
            VeController::new(gains, params, &link_in, &link_out)?
                .with_hold_damping(plant.safe_damping),
        ))
    }
    fn check_deployment(
        &self,
        dep: &DeploymentConfig,
        dir: &std::path::Path,
    ) -> Result<(), ConfigError> {
        scheme_params(dep, dir).map(|_| ())
    }
    fn report(&self) -> ReportSpec {
        ReportSpec {
            figures: &["fig5", "fig6", "internal-forces"],
            table: "mid-point approach, mean operator force per mode, internal-force error, link delays",
        }
    }
}
