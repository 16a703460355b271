//! What one host's `tandem-link` carries, read from the deployment file: the links leaving its
//! sites for other hosts, the links arriving from them, the peers it talks to (and which of them
//! it connects to), and the `[network]` table it owns.
//!
//! ```toml
//! [network]                 # owned by tandem-link
//! key_file = "link.key"     # the hosts' shared secret (zenoh user/password authentication)
//! ping_hz = 20.0            # clock-offset exchanges per second and peer
//! lease_ms = 2000           # zenoh lease: a silent peer's session closes after this
//! queue = 64                # samples held each way between the loop and the network thread
//! ```

use serde::Deserialize;
use std::path::{Path, PathBuf};
use tandem_runtime::error::FieldError;
use tandem_runtime::DeploymentConfig;

/// Shortest key accepted, bytes.
pub const MIN_KEY_LEN: usize = 16;

/// `[network]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkConfig {
    /// File holding the hosts' shared secret (relative to the deployment file).
    pub key_file: Option<PathBuf>,
    /// Clock-offset exchanges per second and peer.
    pub ping_hz: f64,
    /// zenoh lease, ms.
    pub lease_ms: u64,
    /// Samples held each way between the loop and the network thread (keep-newest).
    pub queue: usize,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            key_file: None,
            ping_hz: 20.0,
            lease_ms: 2000,
            queue: 64,
        }
    }
}

/// A host this one shares a link with.
#[derive(Debug, Clone, PartialEq)]
pub struct Peer {
    pub name: String,
    /// Its `listen` locator, when this host connects to it (see [`LinkPlan::of`]).
    pub connect: Option<String>,
}

/// One link this host carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Carried {
    /// The link's name (`teleop/<name>/tx`).
    pub name: String,
    /// Index into [`LinkPlan::peers`] of the host at the other end.
    pub peer: usize,
}

/// One host's share of the inter-host links.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPlan {
    pub deployment: String,
    pub host: String,
    pub listen: Option<String>,
    pub peers: Vec<Peer>,
    /// Links leaving this host's sites for another host: subscribed here, sent to the peer.
    pub outgoing: Vec<Carried>,
    /// Links arriving at this host's sites from another host: received from the peer and
    /// published here on `teleop/<name>/tx`, for this host's relay.
    pub incoming: Vec<Carried>,
    pub network: NetworkConfig,
    /// The shared secret.
    pub key: String,
}

impl LinkPlan {
    /// Host `host`'s share of `dep`. A host connects to every peer that listens, unless both
    /// listen and the peer's name sorts first (that peer connects instead): one session per
    /// pair.
    pub fn of(dep: &DeploymentConfig, host: &str, dir: &Path) -> Result<Self, FieldError> {
        let Some(me) = dep.host(host) else {
            return Err(FieldError::new(
                "--host",
                format!("{host:?}"),
                if dep.hosts.is_empty() {
                    "a host of a file with [[host]] entries (this file has none)".to_owned()
                } else {
                    format!(
                        "one of {:?}",
                        dep.hosts
                            .iter()
                            .map(|h| h.name.as_str())
                            .collect::<Vec<_>>()
                    )
                },
            ));
        };
        let network: NetworkConfig =
            toml::Value::Table(dep.network.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    FieldError::without_value("network", e.message().trim())
                })?;
        if !(network.ping_hz.is_finite() && (0.5..=200.0).contains(&network.ping_hz)) {
            return Err(FieldError::new(
                "network.ping_hz",
                network.ping_hz.to_string(),
                "0.5–200 exchanges per second",
            ));
        }
        if !(200..=60_000).contains(&network.lease_ms) {
            return Err(FieldError::new(
                "network.lease_ms",
                network.lease_ms.to_string(),
                "200–60000 ms",
            ));
        }
        if !(4..=4096).contains(&network.queue) {
            return Err(FieldError::new(
                "network.queue",
                network.queue.to_string(),
                "4–4096 samples",
            ));
        }
        let mut peers: Vec<Peer> = Vec::new();
        let mut outgoing = Vec::new();
        let mut incoming = Vec::new();
        for l in dep.links.iter().filter(|l| dep.crosses_hosts(l)) {
            let (from, to) = (dep.host_of(&l.from), dep.host_of(&l.to));
            let (Some(from), Some(to)) = (from, to) else {
                continue;
            };
            let (other, list) = if from.name == me.name {
                (to, &mut outgoing)
            } else if to.name == me.name {
                (from, &mut incoming)
            } else {
                continue;
            };
            let peer = match peers.iter().position(|p| p.name == other.name) {
                Some(i) => i,
                None => {
                    let connect = match (&me.listen, &other.listen) {
                        (_, None) => None,
                        (None, Some(l)) => Some(l.clone()),
                        (Some(_), Some(l)) => (me.name < other.name).then(|| l.clone()),
                    };
                    peers.push(Peer {
                        name: other.name.clone(),
                        connect,
                    });
                    peers.len() - 1
                }
            };
            list.push(Carried {
                name: l.name.clone(),
                peer,
            });
        }
        let key = if peers.is_empty() {
            String::new()
        } else {
            read_key(&network, dir)?
        };
        Ok(Self {
            deployment: dep.name.clone(),
            host: me.name.clone(),
            listen: me.listen.clone(),
            peers,
            outgoing,
            incoming,
            network,
            key,
        })
    }
}

/// Reads `[network] key_file`: one line of at least [`MIN_KEY_LEN`] printable ASCII characters,
/// in a file only its owner may read.
fn read_key(n: &NetworkConfig, dir: &Path) -> Result<String, FieldError> {
    let Some(rel) = &n.key_file else {
        return Err(FieldError::new(
            "network.key_file",
            "",
            "missing: a file holding the hosts' shared secret (a link crosses hosts), e.g. \
             made with `head -c 24 /dev/urandom | base64 > link.key; chmod 600 link.key`",
        ));
    };
    let path = dir.join(rel);
    let shown = path.display().to_string();
    let meta = std::fs::metadata(&path)
        .map_err(|e| FieldError::new("network.key_file", &shown, format!("cannot read: {e}")))?;
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = meta.permissions().mode();
        if mode & 0o077 != 0 {
            return Err(FieldError::new(
                "network.key_file",
                &shown,
                format!(
                    "readable by its owner only (mode {:o}; chmod 600)",
                    mode & 0o777
                ),
            ));
        }
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| FieldError::new("network.key_file", &shown, format!("cannot read: {e}")))?;
    let key = text.trim();
    if key.len() < MIN_KEY_LEN || !key.bytes().all(|b| b.is_ascii_graphic()) || key.contains(':') {
        return Err(FieldError::new(
            "network.key_file",
            &shown,
            format!(
                "one line of at least {MIN_KEY_LEN} printable ASCII characters without ':' \
                 (this one has {})",
                key.len()
            ),
        ));
    }
    Ok(key.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
name = "x"
[[site]]
name = "a"
role = "operator"
[[site]]
name = "b"
role = "robot"
[[site]]
name = "c"
role = "direct"
[[link]]
name = "t1"
from = "a"
to = "b"
[[link]]
name = "t2"
from = "b"
to = "a"
[[link]]
name = "ac"
from = "a"
to = "c"
[[host]]
name = "ops"
sites = ["a", "c"]
listen = "udp/10.0.0.1:7447"
[[host]]
name = "lab"
sites = ["b"]
[network]
key_file = "k"
"#;

    fn dir_with_key(key: &str, mode: u32) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let d = std::env::temp_dir().join(format!(
            "tandem-link-plan-{}-{}",
            std::process::id(),
            key.len() * 1000 + mode as usize
        ));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("k");
        std::fs::write(&f, format!("{key}\n")).unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(mode)).unwrap();
        d
    }

    #[test]
    fn each_host_carries_its_crossing_links() {
        let dep = DeploymentConfig::from_toml(FILE).unwrap();
        let dir = dir_with_key("0123456789abcdefXYZ", 0o600);
        let ops = LinkPlan::of(&dep, "ops", &dir).unwrap();
        let names = |v: &[Carried]| v.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        // `ac` stays on host ops: not carried
        assert_eq!(names(&ops.outgoing), ["t1"]);
        assert_eq!(names(&ops.incoming), ["t2"]);
        assert_eq!(ops.peers.len(), 1);
        // ops listens, lab does not: lab connects to ops, ops connects to nobody
        assert_eq!(ops.peers[0].connect, None);
        let lab = LinkPlan::of(&dep, "lab", &dir).unwrap();
        assert_eq!(names(&lab.outgoing), ["t2"]);
        assert_eq!(names(&lab.incoming), ["t1"]);
        assert_eq!(lab.peers[0].connect.as_deref(), Some("udp/10.0.0.1:7447"));
        assert_eq!(lab.key, "0123456789abcdefXYZ");
        // both listen: only the one whose name sorts first connects
        let both = FILE.replace(
            "sites = [\"b\"]",
            "sites = [\"b\"]\nlisten = \"udp/10.0.0.2:7447\"",
        );
        let dep = DeploymentConfig::from_toml(&both).unwrap();
        let lab = LinkPlan::of(&dep, "lab", &dir).unwrap();
        let ops = LinkPlan::of(&dep, "ops", &dir).unwrap();
        assert_eq!(lab.peers[0].connect.as_deref(), Some("udp/10.0.0.1:7447"));
        assert_eq!(ops.peers[0].connect, None);
    }

    #[test]
    fn errors_name_the_field() {
        let dep = DeploymentConfig::from_toml(FILE).unwrap();
        let good = dir_with_key("0123456789abcdefXYZ", 0o600);
        let e = LinkPlan::of(&dep, "moon", &good).unwrap_err();
        assert_eq!(e.path, "--host", "{e}");
        assert!(e.to_string().contains("\"ops\""), "{e}");
        for (dir, says) in [
            (dir_with_key("0123456789abcdefXYZ", 0o644), "chmod 600"),
            (dir_with_key("short", 0o600), "at least 16"),
            (dir_with_key("0123456789abcdef:XYZ", 0o600), "without ':'"),
            (
                std::env::temp_dir().join("tandem-link-plan-none"),
                "cannot read",
            ),
        ] {
            let e = LinkPlan::of(&dep, "ops", &dir).unwrap_err();
            assert_eq!(e.path, "network.key_file", "{e}");
            assert!(e.to_string().contains(says), "{e}");
        }
        let no_key = DeploymentConfig::from_toml(&FILE.replace("key_file = \"k\"", "")).unwrap();
        let e = LinkPlan::of(&no_key, "ops", &good).unwrap_err();
        assert_eq!(e.path, "network.key_file", "{e}");
        for (k, v) in [("ping_hz", "0.0"), ("lease_ms", "5"), ("queue", "1")] {
            let dep = DeploymentConfig::from_toml(&format!("{FILE}{k} = {v}\n")).unwrap();
            let e = LinkPlan::of(&dep, "ops", &good).unwrap_err();
            assert_eq!(e.path, format!("network.{k}"), "{e}");
        }
        let dep = DeploymentConfig::from_toml(&format!("{FILE}colour = 1\n")).unwrap();
        let e = LinkPlan::of(&dep, "ops", &good).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
    }
}
