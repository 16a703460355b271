//! `tandem check CONFIG`: validate a deployment without running it, and report the
//! delay-stability analysis of its controller gains.

use serde::Serialize;
use std::path::Path;
use tandem_daemon::analysis::{analyze, render_text, StabilityReport};
use tandem_daemon::config::ControllerConfig;
use tandem_relay::RelayConfig;
use tandem_runtime::DeploymentConfig;
use tandem_shim::sim::scenario::{script_for_device, SimDeviceParams};
use tandem_shim::sim::Script;

/// What `tandem check` prints.
#[derive(Debug, Serialize)]
pub struct CheckReport {
    pub deployment: String,
    pub valid: bool,
    pub law: String,
    pub profile: String,
    /// Each site: name, role, scheme.
    pub sites: Vec<String>,
    pub devices: Vec<String>,
    pub plants: Vec<String>,
    /// Each link: name, ends, configured delay.
    pub links: Vec<String>,
    pub t1_ms: f64,
    pub t2_ms: f64,
    pub stability: Option<StabilityReport>,
}

/// Validates the sections other processes own (relay, controller, plant, device parameters and
/// operator scripts), with relative paths resolved from `dir`. Returns the first error, naming
/// the field.
pub fn validate_sections(
    dep: &DeploymentConfig,
    dir: &Path,
) -> Result<(RelayConfig, ControllerConfig, tandem_daemon::gains::Gains), tandem_runtime::Error> {
    let relay = RelayConfig::from_deployment(dep)?;
    relay.validate()?;
    let (ctl, gains) = ControllerConfig::from_deployment(dep, Some(dir))?;
    tandem_daemon::scheme::check_topology(dep)?;
    for (i, p) in dep.plants.iter().enumerate() {
        tandem_plant::check_plant(p, i)?;
    }
    for site in &dep.sites {
        let (c, g) = ControllerConfig::for_site(dep, site, Some(dir))?;
        tandem_daemon::scheme::check_site(dep, site, &c, &g, dir)?;
    }
    tandem_daemon::scheme::check_schemes(dep, dir)?;
    for (i, d) in dep.devices.iter().enumerate() {
        if d.driver != "sim" {
            continue;
        }
        SimDeviceParams::from_table(&d.params, &format!("device[{i}].params"))?;
        if let Some((c, path)) = script_for_device(dep, d, dir)? {
            match d.model.as_str() {
                "phantom" => Script::<3>::from_config(&c, &path).map(|_| ()),
                _ => Script::<2>::from_config(&c, &path).map(|_| ()),
            }?;
        }
    }
    Ok((relay, ctl, gains))
}

/// Loads and checks a deployment file (or the embedded default).
pub fn check(path: Option<&Path>) -> Result<CheckReport, tandem_runtime::Error> {
    let text = match path {
        Some(p) => std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => crate::DEFAULT_DEPLOYMENT.to_owned(),
    };
    let dep = DeploymentConfig::from_toml(&text)?;
    let dir = match path {
        Some(p) => p.parent().map(Path::to_path_buf).unwrap_or_default(),
        None => crate::up::embedded_default_dir()?,
    };
    let checked = validate_sections(&dep, &dir).and_then(|x| {
        // every host's link: its [network] table and key (a one-machine run needs neither)
        for h in &dep.hosts {
            tandem_link::plan::LinkPlan::of(&dep, &h.name, &dir)?;
        }
        Ok(x)
    });
    if path.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let (_relay, ctl, gains) = checked?;
    let analysed = dep.sites.iter().any(|s| {
        dep.site_scheme(s)
            .and_then(tandem_daemon::scheme::find)
            .is_some_and(|x| x.has_analysis())
    });
    let stability = if analysed && (gains.primary.is_some() || gains.secondary.is_some()) {
        Some(analyze(&gains, &ctl.analysis)?)
    } else {
        None
    };
    Ok(CheckReport {
        deployment: dep.name.clone(),
        valid: true,
        law: ctl.law,
        profile: ctl.profile,
        sites: dep
            .sites
            .iter()
            .map(|s| {
                let scheme = dep.site_scheme(s).unwrap_or("joint-pd");
                format!("{} ({scheme} {})", s.name, s.role)
            })
            .collect(),
        devices: dep
            .devices
            .iter()
            .map(|d| format!("{} ({}, {} at {})", d.name, d.model, d.task, d.site))
            .collect(),
        plants: dep
            .plants
            .iter()
            .map(|p| format!("{} ({} at {})", p.name, p.model, p.site))
            .collect(),
        links: dep
            .links
            .iter()
            .map(|l| {
                format!(
                    "{} ({} → {}, {} ms)",
                    l.name,
                    l.from,
                    l.to,
                    dep.link_delay_ms(&l.name)
                )
            })
            .collect(),
        t1_ms: dep.link_delay_ms("t1"),
        t2_ms: dep.link_delay_ms("t2"),
        stability,
    })
}

/// Human-readable report.
pub fn render(r: &CheckReport) -> String {
    let mut s = format!(
        "deployment {}: valid\n  law {} with profile {}\n  sites: {}\n  devices: {}\n  plants: {}\n  links: {}\n",
        r.deployment,
        r.law,
        r.profile,
        r.sites.join(", "),
        r.devices.join(", "),
        r.plants.join(", "),
        r.links.join(", ")
    );
    if let Some(st) = &r.stability {
        s.push('\n');
        s.push_str(&render_text(st));
    }
    s
}
