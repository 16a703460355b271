//! The scheme interface: what a control scheme tells the runtime about itself.
//!
//! A scheme names its site roles, and for each role the inputs and outputs of its controller
//! (device inputs by name with their dimensions, plants by model, links by the peer role with
//! their channel dimensions), its gain profiles, its stability analysis where it has one, and its
//! report figures and table. The site runtime ([`crate::site`]) serves whatever a role declares,
//! so adding a scheme is a module here (laws in [`crate::laws`]), a plant model in `sim-plant`
//! when it needs one, configs and a report section; nothing in `runtime/`, [`crate::site`] or
//! the relay changes.
//!
//! | scheme | roles | devices | plants | links |
//! |---|---|---|---|---|
//! | [`seed000`] | `operator`, `robot` | `primary` (Phantom, 3), `secondary` (Quanser, 2) | `wmm` at `robot` | `operator`→`robot` [3, 2], `robot`→`operator` [3, 2] |
//! | [`seed001`] | `operator` ×3, `ve` | `primary` (Phantom, 3) at each `operator` | `virtual-env` at `ve` | `operator`→`ve` \[3\], `ve`→`operator` \[3\], one pair per operator |
//! | [`joint_pd`] | `operator`, `robot`, `direct`, `hold` | `primary`, `secondary` (`hold`: `hold-1` … `hold-16`, Phantoms) | `wmm` at `robot` and `direct` | as seed 000 (`direct`, `hold`: none) |
//! | [`seed003`] | `robot` | — | `dual-arm` at `robot` | — |

pub mod joint_pd;
pub mod seed000;
pub mod seed001;
pub mod seed003;
pub mod teleop_roles;

use crate::config::ControllerConfig;
use crate::gains::Gains;
use crate::site::io::{SiteIn, SiteOut};
use std::path::Path;
use tandem_runtime::config::ConfigError;
use tandem_runtime::{DeploymentConfig, Error, SiteConfig};

/// One device input of a role.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceSlot {
    /// The `task` a `[[device]]` names to fill this slot.
    pub task: &'static str,
    /// Joints of the device.
    pub dof: u32,
    /// Cartesian dimension of the handle the device controls.
    pub task_dim: u32,
    /// The role cannot run without it.
    pub required: bool,
}

/// One plant a role commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantSlot {
    /// The `[[plant]] model` this slot takes.
    pub model: &'static str,
    /// Joint (input) count of the plant's state and command.
    pub dof: u32,
}

/// One link slot of a role: packets from (or to) a site of `peer_role`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkSlot {
    pub peer_role: &'static str,
    /// Dimension of each task channel, in channel order.
    pub channel_dims: &'static [u32],
    /// Whether the peer's channels mean (it is what the doc of the role says).
    pub about: &'static str,
}

/// A site role: what its controller takes and gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoleSpec {
    pub name: &'static str,
    pub about: &'static str,
    pub devices: &'static [DeviceSlot],
    pub plants: &'static [PlantSlot],
    pub links_in: &'static [LinkSlot],
    pub links_out: &'static [LinkSlot],
}

/// What a scheme's report shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportSpec {
    /// Figures `tandem report` draws (file stems).
    pub figures: &'static [&'static str],
    /// The table it prints.
    pub table: &'static str,
}

/// Why a controller refuses [`RoleController::reload`] by default.
pub const NO_RELOAD: &str = "this law takes no gains profile, so it has nothing to reload";

/// The controller one site runs: inputs → outputs, once per cycle. No allocation, no I/O, no
/// logging in [`RoleController::step`].
pub trait RoleController {
    /// Called when the site's inputs become valid (bumpless start from the measurement).
    fn activate(&mut self, input: &SiteIn);
    /// One cycle.
    fn step(&mut self, input: &SiteIn, out: &mut SiteOut);
    /// Takes new gains between two cycles (SIGHUP) without a torque jump: everything is validated
    /// before anything changes; `Err` keeps the old gains.
    fn reload(&mut self, _gains: &Gains) -> Result<(), Error> {
        Err(Error::msg(NO_RELOAD))
    }
    /// Whether the site ramps this controller's commands in after an activation. A law whose
    /// activation is bumpless by itself says no (scaling an arm's torques from 0 also removes
    /// their gravity compensation).
    fn ramp_in(&self) -> bool {
        true
    }
}

/// What a scheme needs to build a site's controller.
pub struct SiteContext<'a> {
    pub dep: &'a DeploymentConfig,
    pub site: &'a SiteConfig,
    pub role: &'static RoleSpec,
    pub controller: &'a ControllerConfig,
    pub gains: &'a Gains,
    /// The deployment file's directory (relative paths).
    pub dir: &'a Path,
}

/// A control scheme.
pub trait Scheme: Sync {
    fn name(&self) -> &'static str;
    fn about(&self) -> &'static str;
    fn roles(&self) -> &'static [RoleSpec];
    /// The gain profiles embedded in `tandemd` (a profile may also be a path to a TOML file).
    fn profiles(&self) -> &'static [&'static str];
    /// Builds the controller of one site.
    fn controller(&self, ctx: &SiteContext) -> Result<Box<dyn RoleController>, Error>;
    /// Scheme-specific checks of a site's configuration `tandem check` runs before anything
    /// starts (the same the controller's construction does, without opening anything).
    fn check(&self, _ctx: &SiteContext) -> Result<(), Error> {
        Ok(())
    }
    /// Whether the scheme has a stability analysis `tandem check` runs on its gains.
    fn has_analysis(&self) -> bool {
        false
    }
    fn report(&self) -> ReportSpec;
    /// Checks the scheme's own parameters in the deployment (`tandem check`, before `up` starts
    /// anything); relative paths from `dir`.
    fn check_deployment(&self, _dep: &DeploymentConfig, _dir: &Path) -> Result<(), ConfigError> {
        Ok(())
    }
    /// The role named `name`.
    fn role(&self, name: &str) -> Option<&'static RoleSpec> {
        self.roles().iter().find(|r| r.name == name)
    }
}

/// Every scheme `tandemd` hosts.
pub const SCHEMES: [&dyn Scheme; 4] = [
    &seed000::Seed000,
    &joint_pd::JointPd,
    &seed001::Seed001,
    &seed003::Seed003,
];

/// The scheme named `name`.
pub fn find(name: &str) -> Option<&'static dyn Scheme> {
    SCHEMES.iter().copied().find(|s| s.name() == name)
}

/// Names of every scheme.
pub fn names() -> Vec<&'static str> {
    SCHEMES.iter().map(|s| s.name()).collect()
}

/// Joint count and Cartesian dimension of a device model (the shims' simulated devices and the
/// drivers that stand in for them).
pub fn device_model_dims(model: &str) -> Option<(u32, u32)> {
    match model {
        "phantom" => Some((3, 3)),
        "quanser" => Some((2, 2)),
        _ => None,
    }
}

/// Joint count of a plant model's state and command.
pub fn plant_model_dof(model: &str) -> Option<u32> {
    match model {
        "wmm" => Some(11),
        "dual-arm" => Some(6),
        "virtual-env" => Some(tandem_model::telerehab::layout::STATE_COUNT as u32),
        _ => None,
    }
}

/// The scheme and role of a site, checked.
pub fn site_role(
    dep: &DeploymentConfig,
    site: &SiteConfig,
) -> Result<(&'static dyn Scheme, &'static RoleSpec), ConfigError> {
    let i = dep.site_index(&site.name).unwrap_or(0);
    let name = dep.site_scheme(site).unwrap_or("joint-pd");
    let field = if site.scheme.is_some() {
        format!("site[{i}].scheme")
    } else {
        "controller.law".into()
    };
    let scheme = find(name).ok_or_else(|| {
        ConfigError::new(field, format!("{name:?}"), format!("one of {:?}", names()))
    })?;
    let role = scheme.role(&site.role).ok_or_else(|| {
        let roles: Vec<_> = scheme.roles().iter().map(|r| r.name).collect();
        ConfigError::new(
            format!("site[{i}].role"),
            format!("{:?}", site.role),
            format!("a role of scheme {}: one of {roles:?}", scheme.name()),
        )
    })?;
    Ok((scheme, role))
}

/// Checks that every site's devices, plants and links fit its role: each device fills a slot of
/// its site's role with the slot's dimensions, every required slot is filled, each plant's model
/// and joint count match, and both ends of every link agree on the channel dimensions. Errors
/// name the field and both sides.
pub fn check_topology(dep: &DeploymentConfig) -> Result<(), ConfigError> {
    for (si, site) in dep.sites.iter().enumerate() {
        let (scheme, role) = site_role(dep, site)?;
        let sn = scheme.name();
        for (i, d) in dep.devices.iter().enumerate() {
            if d.site != site.name {
                continue;
            }
            let Some(slot) = role.devices.iter().find(|s| s.task == d.task) else {
                let tasks: Vec<_> = role.devices.iter().map(|s| s.task).collect();
                return Err(ConfigError::new(
                    format!("device[{i}].task"),
                    format!("{:?}", d.task),
                    format!(
                        "an input of scheme {sn} role {}: one of {tasks:?}",
                        role.name
                    ),
                ));
            };
            if let Some((dof, dim)) = device_model_dims(&d.model) {
                if dof != slot.dof || dim != slot.task_dim {
                    return Err(ConfigError::new(
                        format!("device[{i}].model"),
                        format!("{:?} ({dof} joints, task dimension {dim})", d.model),
                        format!(
                            "scheme {sn} role {} input {:?} takes {} joints, task dimension {}",
                            role.name, slot.task, slot.dof, slot.task_dim
                        ),
                    ));
                }
            }
        }
        for slot in role.devices.iter().filter(|s| s.required) {
            if !dep.devices_at(&site.name).any(|d| d.task == slot.task) {
                return Err(ConfigError::new(
                    "device",
                    format!(
                        "no device with site = {:?}, task = {:?}",
                        site.name, slot.task
                    ),
                    format!("scheme {sn} role {} needs one", role.name),
                ));
            }
        }
        let plants: Vec<_> = dep.plants_at(&site.name).collect();
        for (k, p) in plants.iter().enumerate() {
            let i = dep
                .plants
                .iter()
                .position(|q| q.name == p.name)
                .unwrap_or(0);
            let Some(slot) = role.plants.get(k) else {
                return Err(ConfigError::new(
                    format!("plant[{i}].site"),
                    format!("{:?}", p.site),
                    format!(
                        "a site whose role takes a plant (scheme {sn} role {} takes {})",
                        role.name,
                        role.plants.len()
                    ),
                ));
            };
            if p.model != slot.model {
                return Err(ConfigError::new(
                    format!("plant[{i}].model"),
                    format!("{:?}", p.model),
                    format!(
                        "scheme {sn} role {} commands a {:?} plant",
                        role.name, slot.model
                    ),
                ));
            }
            if let Some(dof) = plant_model_dof(&p.model) {
                if dof != slot.dof {
                    return Err(ConfigError::new(
                        format!("plant[{i}].model"),
                        format!("{:?} ({dof} joints)", p.model),
                        format!("scheme {sn} role {} takes {} joints", role.name, slot.dof),
                    ));
                }
            }
        }
        if plants.len() < role.plants.len() {
            return Err(ConfigError::new(
                "plant",
                format!(
                    "no {:?} plant at site {:?}",
                    role.plants[plants.len()].model,
                    site.name
                ),
                format!("scheme {sn} role {} commands one", role.name),
            ));
        }
        let _ = si;
    }
    for (i, l) in dep.links.iter().enumerate() {
        let (Some(from), Some(to)) = (dep.site(&l.from), dep.site(&l.to)) else {
            continue;
        };
        let (fs, fr) = site_role(dep, from)?;
        let (ts, tr) = site_role(dep, to)?;
        let out = fr.links_out.iter().find(|s| s.peer_role == tr.name);
        let inp = tr.links_in.iter().find(|s| s.peer_role == fr.name);
        let (Some(out), Some(inp)) = (out, inp) else {
            return Err(ConfigError::new(
                format!("link[{i}]"),
                format!(
                    "{} ({} {}) → {} ({} {})",
                    l.from,
                    fs.name(),
                    fr.name,
                    l.to,
                    ts.name(),
                    tr.name
                ),
                "a link between roles that exchange packets (see the schemes' roles)",
            ));
        };
        if out.channel_dims != inp.channel_dims {
            return Err(ConfigError::new(
                format!("link[{i}]"),
                format!(
                    "{} sends channels of dimensions {:?}",
                    l.from, out.channel_dims
                ),
                format!("{} expects {:?}", l.to, inp.channel_dims),
            ));
        }
    }
    Ok(())
}

/// Runs [`Scheme::check`] of every scheme the deployment's sites use.
pub fn check_schemes(dep: &DeploymentConfig, dir: &Path) -> Result<(), ConfigError> {
    for s in SCHEMES {
        if dep
            .sites
            .iter()
            .any(|x| dep.site_scheme(x) == Some(s.name()))
        {
            s.check_deployment(dep, dir)?;
        }
    }
    Ok(())
}

/// A site's scheme, role and controller.
pub type Built = (
    &'static dyn Scheme,
    &'static RoleSpec,
    Box<dyn RoleController>,
);

/// Runs the scheme's own checks of `site` ([`Scheme::check`]).
pub fn check_site(
    dep: &DeploymentConfig,
    site: &SiteConfig,
    ctl: &ControllerConfig,
    gains: &Gains,
    dir: &Path,
) -> Result<(), Error> {
    let (scheme, role) = site_role(dep, site)?;
    let ctx = SiteContext {
        dep,
        site,
        role,
        controller: ctl,
        gains,
        dir,
    };
    scheme.check(&ctx)
}

/// Builds the controller of `site` from the deployment.
pub fn build_controller(
    dep: &DeploymentConfig,
    site: &SiteConfig,
    ctl: &ControllerConfig,
    gains: &Gains,
    dir: &Path,
) -> Result<Built, Error> {
    let (scheme, role) = site_role(dep, site)?;
    let ctx = SiteContext {
        dep,
        site,
        role,
        controller: ctl,
        gains,
        dir,
    };
    Ok((scheme, role, scheme.controller(&ctx)?))
}
