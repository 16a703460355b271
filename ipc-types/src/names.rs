//! Service and node names, built in one place from a deployment name.
//!
//! Every service of a deployment lives under `tandem/<deployment>/…`, and every iceoryx2
//! resource of the deployment carries the file prefix `tandem_<deployment>_` (iceoryx2
//! `global.prefix`), so two deployments — or two tests — on one machine never see each other,
//! and a test can check that nothing of its deployment is left in `/dev/shm`.

use iceoryx2::config::Config;
use iceoryx2::prelude::*;

/// Longest deployment name accepted.
pub const MAX_DEPLOYMENT_LEN: usize = 48;

/// Why a name was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NameError {
    /// Empty, too long, or containing a character outside `[a-z0-9_-]`.
    BadDeployment(String),
    /// A component name (device, process) outside `[a-z0-9_-]` or too long.
    BadComponent(String),
    /// iceoryx2 rejected the built name.
    Iceoryx(String),
}

impl core::fmt::Display for NameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            NameError::BadDeployment(n) => write!(
                f,
                "deployment name {n:?} is invalid: use 1–{MAX_DEPLOYMENT_LEN} characters of [a-z0-9_-]"
            ),
            NameError::BadComponent(n) => {
                write!(f, "component name {n:?} is invalid: use 1–31 characters of [a-z0-9_-]")
            }
            NameError::Iceoryx(e) => write!(f, "iceoryx2 refused the name: {e}"),
        }
    }
}
impl std::error::Error for NameError {}

fn is_name(s: &str, max: usize) -> bool {
    !s.is_empty()
        && s.len() <= max
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_')
}

/// True if `s` is a valid component (device, process) name: 1–31 characters of `[a-z0-9_-]`.
pub fn is_component_name(s: &str) -> bool {
    is_name(s, 31)
}

/// A validated deployment name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeploymentName(String);

impl DeploymentName {
    pub fn new(name: &str) -> Result<Self, NameError> {
        if is_name(name, MAX_DEPLOYMENT_LEN) {
            Ok(Self(name.to_owned()))
        } else {
            Err(NameError::BadDeployment(name.to_owned()))
        }
    }
    pub fn as_str(&self) -> &str {
        &self.0
    }
    /// File prefix of every iceoryx2 resource of the deployment.
    pub fn resource_prefix(&self) -> String {
        format!("tandem_{}_", self.0.replace('-', "_"))
    }
}

/// Which end of a relayed link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkEnd {
    /// What the sending site publishes (the relay subscribes).
    Tx,
    /// What the relay releases (the receiving site subscribes).
    Rx,
}

/// Builds every service name and the iceoryx2 config of one deployment.
#[derive(Debug, Clone)]
pub struct ServiceNames {
    deployment: DeploymentName,
}

impl ServiceNames {
    pub fn new(deployment: DeploymentName) -> Self {
        Self { deployment }
    }
    pub fn deployment(&self) -> &DeploymentName {
        &self.deployment
    }

    /// iceoryx2 config isolating this deployment's resources by file prefix.
    pub fn iceoryx_config(&self) -> Result<Config, NameError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.deployment.resource_prefix().as_bytes())
            .map_err(|e| NameError::Iceoryx(format!("{e:?}")))?;
        Ok(config)
    }

    fn name(&self, tail: &str) -> Result<ServiceName, NameError> {
        let full = format!("tandem/{}/{}", self.deployment.as_str(), tail);
        ServiceName::new(&full).map_err(|e| NameError::Iceoryx(format!("{full}: {e:?}")))
    }

    fn component(c: &str) -> Result<&str, NameError> {
        if is_name(c, 31) {
            Ok(c)
        } else {
            Err(NameError::BadComponent(c.to_owned()))
        }
    }

    /// Joint state of a local device (shim → operator-site tandemd).
    pub fn device_state(&self, device: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("device/{}/state", Self::component(device)?))
    }
    /// Joint command to a local device (operator-site tandemd → shim; one publisher).
    pub fn device_command(&self, device: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("device/{}/command", Self::component(device)?))
    }
    /// Descriptor a shim announces (latest value, history 1).
    pub fn device_descriptor(&self, device: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("device/{}/descriptor", Self::component(device)?))
    }
    /// Joint state of a plant (`tandem-plant --plant NAME` → its site's tandemd).
    pub fn plant_state(&self, plant: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("plant/{}/state", Self::component(plant)?))
    }
    /// Joint command to a plant (its site's tandemd → plant; one publisher).
    pub fn plant_command(&self, plant: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("plant/{}/command", Self::component(plant)?))
    }
    /// Descriptor a plant announces (latest value, history 1).
    pub fn plant_descriptor(&self, plant: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("plant/{}/descriptor", Self::component(plant)?))
    }
    /// Ground truth of a simulated plant (tests, reports).
    pub fn plant_truth(&self, plant: &str) -> Result<ServiceName, NameError> {
        self.name(&format!("plant/{}/truth", Self::component(plant)?))
    }
    /// One end of an inter-site link (`[[link]] name`): `teleop/<link>/tx` is what the sending
    /// site publishes, `teleop/<link>/rx` what the relay delivers to the receiving site.
    pub fn link(&self, link: &str, end: LinkEnd) -> Result<ServiceName, NameError> {
        let end = match end {
            LinkEnd::Tx => "tx",
            LinkEnd::Rx => "rx",
        };
        self.name(&format!("teleop/{}/{end}", Self::component(link)?))
    }
    /// Health records of every process (many publishers).
    pub fn status(&self) -> Result<ServiceName, NameError> {
        self.name("status")
    }
    /// E-stop / reset requests (many publishers).
    pub fn control(&self) -> Result<ServiceName, NameError> {
        self.name("control")
    }
    /// Relay runtime control (request-response).
    pub fn relay_control(&self) -> Result<ServiceName, NameError> {
        self.name("relay/control")
    }
    /// Node name of a process of this deployment.
    pub fn node_name(&self, process: &str) -> Result<NodeName, NameError> {
        NodeName::new(&format!("{}/{}", self.deployment.as_str(), process))
            .map_err(|e| NameError::Iceoryx(format!("{e:?}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deployment_names_are_checked() {
        assert!(DeploymentName::new("door-opening").is_ok());
        for bad in ["", "Door", "a/b", "a b", &"x".repeat(49)] {
            assert!(DeploymentName::new(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn services_are_namespaced_by_deployment() {
        let a = ServiceNames::new(DeploymentName::new("a").unwrap());
        let b = ServiceNames::new(DeploymentName::new("b").unwrap());
        assert_ne!(a.plant_state("wmm").unwrap(), b.plant_state("wmm").unwrap());
        assert_eq!(
            a.device_state("phantom").unwrap().as_str(),
            "tandem/a/device/phantom/state"
        );
        assert_eq!(
            a.link("t1", LinkEnd::Rx).unwrap().as_str(),
            "tandem/a/teleop/t1/rx"
        );
        assert!(a.device_state("Bad/Name").is_err());
        assert_ne!(
            a.deployment().resource_prefix(),
            b.deployment().resource_prefix()
        );
    }
}
