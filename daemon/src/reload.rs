//! SIGHUP reload of a running `tandemd` site: what it takes from the re-read deployment file
//! (the `[watchdog]` timeouts, the relay delays they depend on, and the controller's gain
//! profile) and what needs a restart (name, rate, `[rt]`, devices, scenario, `[controller]` law,
//! mode, scenario and tertiary). [`Reloader::load`] runs on the service thread and validates
//! everything; [`apply_local`] / [`apply_remote`] run at a cycle boundary and either apply all of
//! it or nothing.
//!
//! The output-conditioning limits are not in the deployment file: they come from the robot
//! description (Gen3 effort limits, each device's announced descriptor), so there is nothing to
//! reload there.

use crate::config::ControllerConfig;
use crate::controller::{OperatorController, RobotController};
use crate::gains::Gains;
use crate::site::local::{configured_delay_ms, LocalSite};
use crate::site::remote::RemoteSite;
use std::path::Path;
use tandem_runtime::DeploymentConfig;

/// The validated values a site takes on reload.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteReload {
    pub device_timeout_ns: u64,
    pub plant_timeout_ns: u64,
    /// Operator site: T2 + margin.
    pub robot_packet_timeout_ns: u64,
    /// Robot site: T1 + margin.
    pub operator_packet_timeout_ns: u64,
    /// New gains for the controller (`None`: the law takes no profile and it did not change).
    pub gains: Option<Gains>,
}

/// Re-reads the deployment file and checks it against what the site started with.
#[derive(Debug, Clone)]
pub struct Reloader {
    initial: DeploymentConfig,
    controller: ControllerConfig,
    gains: Gains,
}

fn ms_to_ns(ms: f64) -> u64 {
    (ms * 1e6) as u64
}

impl Reloader {
    pub fn new(initial: DeploymentConfig, controller: ControllerConfig, gains: Gains) -> Self {
        Self {
            initial,
            controller,
            gains,
        }
    }

    /// Loads and validates `path`; refuses changes a running site cannot take.
    pub fn load(&self, path: &Path) -> Result<SiteReload, String> {
        let dep = DeploymentConfig::load(path).map_err(|e| e.to_string())?;
        let (ctl, gains) =
            ControllerConfig::from_deployment(&dep, path.parent()).map_err(|e| e.to_string())?;
        let (i, c) = (&self.initial, &self.controller);
        for (field, same) in [
            ("name", dep.name == i.name),
            ("rate_hz", dep.rate_hz == i.rate_hz),
            ("rt", dep.rt == i.rt),
            ("device", dep.devices == i.devices),
            ("scenario", dep.scenario == i.scenario),
            ("controller.law", ctl.law == c.law),
            ("controller.mode", ctl.mode == c.mode),
            ("controller.scenario", ctl.scenario == c.scenario),
            ("controller.tertiary", ctl.tertiary == c.tertiary),
        ] {
            if !same {
                return Err(format!(
                    "{field}: cannot change at runtime (restart the site); allowed: [watchdog], [relay] delays, controller.profile"
                ));
            }
        }
        let w = &dep.watchdog;
        let takes_profile = ctl.law == "seed000";
        Ok(SiteReload {
            device_timeout_ns: ms_to_ns(w.device_timeout_ms),
            plant_timeout_ns: ms_to_ns(w.plant_timeout_ms),
            robot_packet_timeout_ns: ms_to_ns(configured_delay_ms(&dep, "t2") + w.teleop_margin_ms),
            operator_packet_timeout_ns: ms_to_ns(
                configured_delay_ms(&dep, "t1") + w.teleop_margin_ms,
            ),
            gains: (takes_profile || gains != self.gains).then_some(gains),
        })
    }
}

fn profile(r: &SiteReload) -> String {
    r.gains
        .as_ref()
        .map_or(String::new(), |g| format!("; gains profile {:?}", g.name))
}

/// Applies a reload to the operator site (controller first: if it refuses, nothing changes).
pub fn apply_local<C: OperatorController>(
    s: &mut LocalSite<C>,
    r: SiteReload,
) -> Result<String, String> {
    if let Some(g) = &r.gains {
        s.controller.reload(g)?;
    }
    for d in s.devices.iter_mut().flatten() {
        d.track.timeout_ns = r.device_timeout_ns;
    }
    s.robot.timeout_ns = r.robot_packet_timeout_ns;
    Ok(format!(
        "device timeout {} ms, robot packet timeout {} ms{}",
        r.device_timeout_ns as f64 * 1e-6,
        r.robot_packet_timeout_ns as f64 * 1e-6,
        profile(&r)
    ))
}

/// Applies a reload to the robot site (controller first: if it refuses, nothing changes).
pub fn apply_remote<C: RobotController>(
    s: &mut RemoteSite<C>,
    r: SiteReload,
) -> Result<String, String> {
    if let Some(g) = &r.gains {
        s.controller.reload(g)?;
    }
    s.plant.timeout_ns = r.plant_timeout_ns;
    s.operator.timeout_ns = r.operator_packet_timeout_ns;
    Ok(format!(
        "plant timeout {} ms, operator packet timeout {} ms{}",
        r.plant_timeout_ns as f64 * 1e-6,
        r.operator_packet_timeout_ns as f64 * 1e-6,
        profile(&r)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEP: &str = r#"
name = "reload"
[[device]]
name = "phantom"
model = "phantom"
task = "primary"
[controller]
profile = "stable"
[relay.t1]
delay_ms = 50.0
[relay.t2]
delay_ms = 70.0
"#;

    fn reloader() -> Reloader {
        let dep = DeploymentConfig::from_toml(DEP).unwrap();
        let (c, g) = ControllerConfig::from_deployment(&dep, None).unwrap();
        Reloader::new(dep, c, g)
    }

    fn write(tag: &str, text: &str) -> std::path::PathBuf {
        let p =
            std::env::temp_dir().join(format!("tandemd-reload-{tag}-{}.toml", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn takes_timeouts_and_delays_refuses_structure() {
        let r = reloader();
        let p = write(
            "ok",
            &format!("{DEP}\n[watchdog]\ndevice_timeout_ms = 4.0\n"),
        );
        let v = r.load(&p).unwrap();
        assert_eq!(v.device_timeout_ns, 4_000_000);
        assert_eq!(v.robot_packet_timeout_ns, 120_000_000);
        assert_eq!(v.gains, None, "joint-pd with an unchanged profile");
        let p = write(
            "bad",
            &format!("{DEP}\n[watchdog]\ndevice_timeout_ms = -1.0\n"),
        );
        let e = r.load(&p).unwrap_err();
        assert!(e.contains("watchdog.device_timeout_ms"), "{e}");
        let p = write("rate", &format!("rate_hz = 500.0\n{DEP}"));
        assert!(r.load(&p).unwrap_err().contains("rate_hz"));
        let p = write("profile", &DEP.replace("\"stable\"", "\"table2\""));
        assert_eq!(r.load(&p).unwrap().gains.unwrap().name, "table2");
        for tag in ["ok", "bad", "rate", "profile"] {
            let _ = std::fs::remove_file(
                std::env::temp_dir()
                    .join(format!("tandemd-reload-{tag}-{}.toml", std::process::id())),
            );
        }
    }
}
