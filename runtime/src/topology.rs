//! The shape of a deployment as data: its sites, the devices and plants each site serves, and the
//! links between sites. Each site is one `tandemd --site NAME`, each device one `tandem-shim
//! --device NAME`, each plant one `tandem-plant --plant NAME`, each link one relay hop with its
//! own impairments. Which controller a site runs is its scheme's business (`tandemd`); this
//! module only checks that the names fit together.
//!
//! ```toml
//! [[site]]
//! name = "local"            # tandemd --site local
//! role = "operator"         # a role of the site's scheme
//! scheme = "seed000"        # default: [controller] law
//! profile = "stable"        # default: [controller] profile
//!
//! [[device]]
//! name = "phantom"
//! model = "phantom"
//! site = "local"
//! task = "primary"          # which input of the role it is
//!
//! [[plant]]
//! name = "wmm"
//! model = "wmm"
//! site = "remote"
//! # every other key is the plant's own parameters
//!
//! [[link]]
//! name = "t1"
//! from = "local"
//! to = "remote"
//! delay_ms = 50.0           # every other key is the hop's impairments (see tandem-relay)
//!
//! [[host]]                  # optional: the machines the sites run on (`tandem up --host NAME`)
//! name = "robot-lab"
//! sites = ["remote"]        # every site on exactly one host; its devices and plants go with it
//! listen = "udp/192.168.1.20:7447"   # where its tandem-link listens (absent: it only connects)
//! ```
//!
//! With `[[host]]` entries, a link whose two sites are on different hosts is carried by each
//! host's `tandem-link` (over zenoh) and delayed by the relay of the host it arrives at.
//!
//! **Earlier files** (no `[[site]]`) describe seed 000's two sites implicitly and keep working:
//! [`migrate`] turns them into site `local` (role `operator`) and site `remote` (role `robot`), every device at `local`, the `[plant]` table into plant `wmm`
//! (model `wmm`) at `remote`, and `[relay.t1]` / `[relay.t2]` into links `t1` (local → remote)
//! and `t2` (remote → local). Mixing the two layouts is a migration error naming the field.

use crate::config::{ConfigError, DeploymentConfig, RawDeployment};
use serde::Deserialize;
use tandem_ipc::names::is_component_name;

/// Most devices one site serves (the scale test runs 16 at one site).
pub const MAX_SITE_DEVICES: usize = 16;
/// Most plants one site serves.
pub const MAX_SITE_PLANTS: usize = 2;
/// Most links into (or out of) one site.
pub const MAX_SITE_LINKS: usize = 8;

/// One `[[site]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteConfig {
    /// `tandemd --site NAME`, `[a-z0-9_-]`.
    pub name: String,
    /// The role of the site's scheme this site plays (e.g. seed 000's `operator` or `robot`).
    pub role: String,
    /// The control scheme (default: `[controller] law`).
    #[serde(default)]
    pub scheme: Option<String>,
    /// The scheme's gain profile (default: `[controller] profile`).
    #[serde(default)]
    pub profile: Option<String>,
}

/// One `[[plant]]` (or the earlier `[plant]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// `tandem-plant --plant NAME`, `[a-z0-9_-]`.
    pub name: String,
    /// Which simulation model the plant runs (validated by `tandem-plant`).
    pub model: String,
    /// The site whose `tandemd` commands it.
    pub site: String,
    /// The model's own parameters (every other key of the entry).
    pub params: toml::Table,
}

impl PlantConfig {
    /// Whether the plant publishes the WMM's `GroundTruth` on `plant/<p>/truth` (model `wmm`);
    /// every other model publishes a `PlantTruth` vector there, laid out by its model.
    pub fn publishes_wmm_truth(&self) -> bool {
        self.model == "wmm"
    }
}

/// One `[[link]]`: a relay hop from one site to another.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkConfig {
    /// Service name component (`teleop/<name>/tx|rx`) and the relay's name for the hop.
    pub name: String,
    pub from: String,
    pub to: String,
    /// The hop's impairments (every other key of the entry; validated by `tandem-relay`).
    pub params: toml::Table,
}

/// One `[[host]]`: a machine running some of the sites (with their devices and plants), its
/// relay for the links arriving there, and its `tandem-link` for the links to other hosts.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostConfig {
    /// `tandem up --host NAME`, `[a-z0-9_-]`.
    pub name: String,
    /// The sites this host runs.
    pub sites: Vec<String>,
    /// The zenoh locator its `tandem-link` listens on, `udp/<ip>:<port>` or `tcp/<ip>:<port>`;
    /// absent: it listens nowhere and connects to its peers' `listen`. Nothing listens on an
    /// address the file does not name.
    #[serde(default)]
    pub listen: Option<String>,
}

/// Transports a host's `listen` may name.
pub const LINK_PROTOCOLS: [&str; 2] = ["udp", "tcp"];

/// Most hosts one deployment spans.
pub const MAX_HOSTS: usize = 8;

/// Checks a `listen` locator: `udp/<ip>:<port>` or `tcp/<ip>:<port>` with a literal address.
pub fn parse_locator(field: &str, v: &str) -> Result<std::net::SocketAddr, ConfigError> {
    let bad = |why: &str| {
        ConfigError::new(
            field,
            format!("{v:?}"),
            format!("{why}: `udp/<ip>:<port>` or `tcp/<ip>:<port>` (e.g. \"udp/10.0.0.2:7447\")"),
        )
    };
    let Some((proto, addr)) = v.split_once('/') else {
        return Err(bad("no protocol"));
    };
    if !LINK_PROTOCOLS.contains(&proto) {
        return Err(bad("protocol not one of udp, tcp"));
    }
    let a: std::net::SocketAddr = addr.parse().map_err(|_| bad("not an ip:port"))?;
    if a.port() == 0 {
        return Err(bad("port 0"));
    }
    Ok(a)
}

/// The role names the earlier two-site layout migrates to.
pub const LEGACY_OPERATOR_ROLE: &str = "operator";
pub const LEGACY_ROBOT_ROLE: &str = "robot";

fn take_string(
    t: &mut toml::Table,
    key: &str,
    path: &str,
    default: Option<&str>,
) -> Result<String, ConfigError> {
    match t.remove(key) {
        Some(toml::Value::String(s)) => Ok(s),
        Some(v) => Err(ConfigError::new(
            format!("{path}.{key}"),
            v.to_string(),
            "a string",
        )),
        None => default.map(str::to_owned).ok_or_else(|| {
            ConfigError::new(format!("{path}.{key}"), "", "missing: a name is required")
        }),
    }
}

/// Turns the file as written into a [`DeploymentConfig`], migrating the earlier two-site layout.
pub fn migrate(raw: RawDeployment) -> Result<DeploymentConfig, ConfigError> {
    let legacy = raw.sites.is_empty();
    let mut relay = raw.relay;
    let mut devices = raw.devices;
    let mut sites = raw.sites;
    let mut plants = Vec::new();
    let mut links = Vec::new();
    if legacy {
        if !raw.links.is_empty() {
            return Err(ConfigError::new(
                "link",
                "",
                "[[link]] entries need [[site]] entries naming their ends",
            ));
        }
        sites.push(SiteConfig {
            name: "local".into(),
            role: LEGACY_OPERATOR_ROLE.into(),
            scheme: None,
            profile: None,
        });
        sites.push(SiteConfig {
            name: "remote".into(),
            role: LEGACY_ROBOT_ROLE.into(),
            scheme: None,
            profile: None,
        });
        for (i, d) in devices.iter_mut().enumerate() {
            if d.site.is_empty() {
                d.site = "local".into();
            } else if d.site != "local" {
                return Err(ConfigError::new(
                    format!("device[{i}].site"),
                    format!("{:?}", d.site),
                    "\"local\" (a file without [[site]] entries has sites local and remote)",
                ));
            }
        }
        match raw.plant {
            None => plants.push(PlantConfig {
                name: "wmm".into(),
                model: "wmm".into(),
                site: "remote".into(),
                params: toml::Table::new(),
            }),
            Some(toml::Value::Table(params)) => plants.push(PlantConfig {
                name: "wmm".into(),
                model: "wmm".into(),
                site: "remote".into(),
                params,
            }),
            Some(v) => plants = plant_entries(v)?,
        }
        for (name, from, to) in [("t1", "local", "remote"), ("t2", "remote", "local")] {
            let params = match relay.remove(name) {
                Some(toml::Value::Table(t)) => t,
                Some(v) => {
                    return Err(ConfigError::new(
                        format!("relay.{name}"),
                        v.to_string(),
                        "a table of the hop's impairments",
                    ))
                }
                None => toml::Table::new(),
            };
            links.push(LinkConfig {
                name: name.into(),
                from: from.into(),
                to: to.into(),
                params,
            });
        }
    } else {
        match raw.plant {
            None => {}
            Some(toml::Value::Table(_)) => {
                return Err(ConfigError::new(
                    "plant",
                    "a [plant] table",
                    "[[plant]] entries with name, model and site (a file with [[site]] entries \
                     names every plant's site)",
                ))
            }
            Some(v) => plants = plant_entries(v)?,
        }
        for key in ["t1", "t2"] {
            if relay.contains_key(key) {
                return Err(ConfigError::new(
                    format!("relay.{key}"),
                    "",
                    format!(
                        "moved: a file with [[site]] entries gives each hop as a [[link]] \
                         (name = \"{key}\", from, to, and the impairments)"
                    ),
                ));
            }
        }
        for (i, mut t) in raw.links.into_iter().enumerate() {
            let path = format!("link[{i}]");
            links.push(LinkConfig {
                name: take_string(&mut t, "name", &path, None)?,
                from: take_string(&mut t, "from", &path, None)?,
                to: take_string(&mut t, "to", &path, None)?,
                params: t,
            });
        }
        for (i, d) in devices.iter().enumerate() {
            if d.site.is_empty() {
                return Err(ConfigError::new(
                    format!("device[{i}].site"),
                    "",
                    format!("missing: one of {:?}", site_names(&sites)),
                ));
            }
        }
    }
    Ok(DeploymentConfig {
        name: raw.name,
        description: raw.description,
        rate_hz: raw.rate_hz,
        duration_s: raw.duration_s,
        clock: raw.clock,
        rt: raw.rt,
        watchdog: raw.watchdog,
        devices,
        controller: raw.controller,
        sites,
        plants,
        links,
        relay,
        hosts: raw.hosts,
        network: raw.network,
        scenario: raw.scenario,
    })
}

fn plant_entries(v: toml::Value) -> Result<Vec<PlantConfig>, ConfigError> {
    let toml::Value::Array(a) = v else {
        return Err(ConfigError::new(
            "plant",
            v.to_string(),
            "[[plant]] entries",
        ));
    };
    let mut out = Vec::new();
    for (i, e) in a.into_iter().enumerate() {
        let path = format!("plant[{i}]");
        let toml::Value::Table(mut t) = e else {
            return Err(ConfigError::new(path, e.to_string(), "a table"));
        };
        out.push(PlantConfig {
            name: take_string(&mut t, "name", &path, None)?,
            model: take_string(&mut t, "model", &path, None)?,
            site: take_string(&mut t, "site", &path, None)?,
            params: t,
        });
    }
    Ok(out)
}

fn site_names(sites: &[SiteConfig]) -> Vec<&str> {
    sites.iter().map(|s| s.name.as_str()).collect()
}

fn check_name(field: String, v: &str) -> Result<(), ConfigError> {
    if is_component_name(v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("{v:?}"),
            "1–31 characters of [a-z0-9_-]",
        ))
    }
}

/// Checks that the topology's names fit together: unique names, every device, plant and link
/// end at a site of the file, and per-site capacities.
pub fn validate(d: &DeploymentConfig) -> Result<(), ConfigError> {
    let names = site_names(&d.sites);
    let site_ok = |field: String, v: &str| -> Result<(), ConfigError> {
        if names.contains(&v) {
            Ok(())
        } else {
            Err(ConfigError::new(
                field,
                format!("{v:?}"),
                format!("one of the sites {names:?}"),
            ))
        }
    };
    for (i, s) in d.sites.iter().enumerate() {
        check_name(format!("site[{i}].name"), &s.name)?;
        check_name(format!("site[{i}].role"), &s.role)?;
        if names[..i].contains(&s.name.as_str()) {
            return Err(ConfigError::new(
                format!("site[{i}].name"),
                format!("{:?}", s.name),
                "a name not used by another site",
            ));
        }
    }
    for (i, dev) in d.devices.iter().enumerate() {
        site_ok(format!("device[{i}].site"), &dev.site)?;
    }
    for (i, p) in d.plants.iter().enumerate() {
        check_name(format!("plant[{i}].name"), &p.name)?;
        check_name(format!("plant[{i}].model"), &p.model)?;
        site_ok(format!("plant[{i}].site"), &p.site)?;
        if d.plants[..i].iter().any(|o| o.name == p.name) {
            return Err(ConfigError::new(
                format!("plant[{i}].name"),
                format!("{:?}", p.name),
                "a name not used by another plant",
            ));
        }
    }
    for (i, l) in d.links.iter().enumerate() {
        check_name(format!("link[{i}].name"), &l.name)?;
        site_ok(format!("link[{i}].from"), &l.from)?;
        site_ok(format!("link[{i}].to"), &l.to)?;
        if l.from == l.to {
            return Err(ConfigError::new(
                format!("link[{i}].to"),
                format!("{:?}", l.to),
                "a site other than `from`",
            ));
        }
        if d.links[..i].iter().any(|o| o.name == l.name) {
            return Err(ConfigError::new(
                format!("link[{i}].name"),
                format!("{:?}", l.name),
                "a name not used by another link",
            ));
        }
    }
    validate_hosts(d)?;
    for (i, s) in d.sites.iter().enumerate() {
        for (what, n, max) in [
            ("devices", d.devices_at(&s.name).count(), MAX_SITE_DEVICES),
            ("plants", d.plants_at(&s.name).count(), MAX_SITE_PLANTS),
            ("links in", d.links_into(&s.name).count(), MAX_SITE_LINKS),
            ("links out", d.links_from(&s.name).count(), MAX_SITE_LINKS),
        ] {
            if n > max {
                return Err(ConfigError::new(
                    format!("site[{i}]"),
                    format!("{n} {what}"),
                    format!("at most {max} {what} per site"),
                ));
            }
        }
    }
    Ok(())
}

/// `[[host]]`: unique names, every site on exactly one host, listen locators well formed, and
/// for every pair of hosts a link joins, one of them listening.
fn validate_hosts(d: &DeploymentConfig) -> Result<(), ConfigError> {
    if d.hosts.is_empty() {
        return Ok(());
    }
    if d.hosts.len() > MAX_HOSTS {
        return Err(ConfigError::new(
            "host",
            format!("{} hosts", d.hosts.len()),
            format!("at most {MAX_HOSTS}"),
        ));
    }
    let names = site_names(&d.sites);
    for (i, h) in d.hosts.iter().enumerate() {
        check_name(format!("host[{i}].name"), &h.name)?;
        if d.hosts[..i].iter().any(|o| o.name == h.name) {
            return Err(ConfigError::new(
                format!("host[{i}].name"),
                format!("{:?}", h.name),
                "a name not used by another host",
            ));
        }
        for (k, s) in h.sites.iter().enumerate() {
            if !names.contains(&s.as_str()) {
                return Err(ConfigError::new(
                    format!("host[{i}].sites[{k}]"),
                    format!("{s:?}"),
                    format!("one of the sites {names:?}"),
                ));
            }
            if let Some(o) = d.hosts[..i].iter().find(|o| o.sites.contains(s)) {
                return Err(ConfigError::new(
                    format!("host[{i}].sites[{k}]"),
                    format!("{s:?}"),
                    format!("a site of no other host (host {:?} runs it)", o.name),
                ));
            }
        }
        if let Some(l) = &h.listen {
            parse_locator(&format!("host[{i}].listen"), l)?;
        }
    }
    for (i, s) in d.sites.iter().enumerate() {
        if d.host_of(&s.name).is_none() {
            return Err(ConfigError::new(
                format!("site[{i}]"),
                format!("{:?}", s.name),
                format!(
                    "on one of the hosts {:?} (a file with [[host]] entries places every site)",
                    d.hosts.iter().map(|h| h.name.as_str()).collect::<Vec<_>>()
                ),
            ));
        }
    }
    for (i, l) in d.links.iter().enumerate() {
        let (Some(a), Some(b)) = (d.host_of(&l.from), d.host_of(&l.to)) else {
            continue;
        };
        if a.name != b.name && a.listen.is_none() && b.listen.is_none() {
            return Err(ConfigError::new(
                format!("link[{i}]"),
                format!("{:?} ({} → {})", l.name, a.name, b.name),
                format!(
                    "one of hosts {:?} and {:?} listening (its `listen`): the link crosses hosts",
                    a.name, b.name
                ),
            ));
        }
    }
    Ok(())
}

impl DeploymentConfig {
    /// The host running a site (`None` without `[[host]]` entries).
    pub fn host_of(&self, site: &str) -> Option<&HostConfig> {
        self.hosts
            .iter()
            .find(|h| h.sites.iter().any(|s| s == site))
    }
    /// The host named `name`.
    pub fn host(&self, name: &str) -> Option<&HostConfig> {
        self.hosts.iter().find(|h| h.name == name)
    }
    /// Whether a site runs on host `host` (every site does when `host` is `None`).
    pub fn on_host(&self, site: &str, host: Option<&str>) -> bool {
        host.is_none_or(|h| self.host_of(site).is_some_and(|x| x.name == h))
    }
    /// Whether a link's two sites are on different hosts.
    pub fn crosses_hosts(&self, l: &LinkConfig) -> bool {
        match (self.host_of(&l.from), self.host_of(&l.to)) {
            (Some(a), Some(b)) => a.name != b.name,
            _ => false,
        }
    }
    /// The site named `name`.
    pub fn site(&self, name: &str) -> Option<&SiteConfig> {
        self.sites.iter().find(|s| s.name == name)
    }
    /// Index of a site in the file (its source id instance).
    pub fn site_index(&self, name: &str) -> Option<usize> {
        self.sites.iter().position(|s| s.name == name)
    }
    /// The devices a site serves, in file order.
    pub fn devices_at<'a>(
        &'a self,
        site: &'a str,
    ) -> impl Iterator<Item = &'a crate::config::DeviceConfig> + 'a {
        self.devices.iter().filter(move |d| d.site == site)
    }
    /// The plants a site commands, in file order.
    pub fn plants_at<'a>(&'a self, site: &'a str) -> impl Iterator<Item = &'a PlantConfig> + 'a {
        self.plants.iter().filter(move |p| p.site == site)
    }
    /// The plant named `name`.
    pub fn plant(&self, name: &str) -> Option<&PlantConfig> {
        self.plants.iter().find(|p| p.name == name)
    }
    /// The links arriving at a site, in file order.
    pub fn links_into<'a>(&'a self, site: &'a str) -> impl Iterator<Item = &'a LinkConfig> + 'a {
        self.links.iter().filter(move |l| l.to == site)
    }
    /// The links leaving a site, in file order.
    pub fn links_from<'a>(&'a self, site: &'a str) -> impl Iterator<Item = &'a LinkConfig> + 'a {
        self.links.iter().filter(move |l| l.from == site)
    }
    /// The link named `name`.
    pub fn link(&self, name: &str) -> Option<&LinkConfig> {
        self.links.iter().find(|l| l.name == name)
    }
    /// The scheme a site runs: its own `scheme`, else `[controller] law`.
    pub fn site_scheme<'a>(&'a self, s: &'a SiteConfig) -> Option<&'a str> {
        s.scheme
            .as_deref()
            .or_else(|| self.controller.get("law").and_then(|v| v.as_str()))
    }
    /// A site with no device and no plant has nothing to command: `tandem up` does not start it
    /// (a two-site file without devices, the trajectory-tracking runs, has only its robot site;
    /// the robot site still sends its packets, which the recorder and the report use).
    pub fn serves_nothing(&self, s: &SiteConfig) -> bool {
        self.devices_at(&s.name).next().is_none() && self.plants_at(&s.name).next().is_none()
    }
    /// Process name of a plant: `tandem-plant` when the file has one plant, else
    /// `tandem-plant-<name>`.
    pub fn plant_process_name(&self, plant: &str) -> String {
        if self.plants.len() == 1 {
            "tandem-plant".into()
        } else {
            format!("tandem-plant-{plant}")
        }
    }
    /// The plant a `tandem-plant --plant NAME` runs: `NAME`, or the only plant of the file.
    pub fn plant_for_process(&self, name: Option<&str>) -> Result<(usize, &PlantConfig), String> {
        let names: Vec<_> = self.plants.iter().map(|p| p.name.as_str()).collect();
        match name {
            Some(n) => self
                .plants
                .iter()
                .enumerate()
                .find(|(_, p)| p.name == n)
                .ok_or_else(|| format!("--plant {n:?}: one of the file's plants {names:?}")),
            None if self.plants.len() == 1 => Ok((0, &self.plants[0])),
            None => Err(format!("--plant: name one of the file's plants {names:?}")),
        }
    }
    /// Configured constant delay of a link, ms (0 if not configured).
    pub fn link_delay_ms(&self, link: &str) -> f64 {
        self.link(link)
            .and_then(|l| l.params.get("delay_ms"))
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use crate::DeploymentConfig;

    const LEGACY: &str = r#"
name = "t"
[[device]]
name = "phantom"
model = "phantom"
task = "primary"
[plant]
safe_damping = 2.0
[relay]
seed = 3
[relay.t1]
delay_ms = 50.0
"#;

    #[test]
    fn earlier_two_site_files_migrate() {
        let d = DeploymentConfig::from_toml(LEGACY).unwrap();
        let sites: Vec<_> = d
            .sites
            .iter()
            .map(|s| (s.name.as_str(), s.role.as_str()))
            .collect();
        assert_eq!(sites, [("local", "operator"), ("remote", "robot")]);
        assert_eq!(d.devices[0].site, "local");
        assert_eq!(d.plants.len(), 1);
        assert_eq!(d.plants[0].site, "remote");
        assert!(d.plants[0].params.contains_key("safe_damping"));
        assert_eq!(d.links.len(), 2);
        assert_eq!(
            (d.links[0].from.as_str(), d.links[0].to.as_str()),
            ("local", "remote")
        );
        assert_eq!(d.link_delay_ms("t1"), 50.0);
        assert_eq!(d.link_delay_ms("t2"), 0.0);
        assert!(
            !d.relay.contains_key("t1"),
            "hop tables move to their links"
        );
        assert_eq!(d.relay.get("seed").and_then(|v| v.as_integer()), Some(3));
    }

    #[test]
    fn without_devices_the_operator_site_serves_nothing() {
        let d = DeploymentConfig::from_toml("name = \"t\"\n[relay.t1]\ndelay_ms = 5.0\n").unwrap();
        assert_eq!(d.sites.len(), 2);
        assert_eq!(
            d.devices_at("local").count() + d.plants_at("local").count(),
            0
        );
        assert!(d.serves_nothing(&d.sites[0]));
        assert!(!d.serves_nothing(&d.sites[1]));
        assert_eq!(d.link_delay_ms("t1"), 5.0);
    }

    const V2: &str = r#"
name = "t"
[[site]]
name = "a"
role = "operator"
[[site]]
name = "b"
role = "robot"
[[device]]
name = "phantom"
model = "phantom"
site = "a"
task = "primary"
[[plant]]
name = "wmm"
model = "wmm"
site = "b"
safe_damping = 2.0
[[link]]
name = "ab"
from = "a"
to = "b"
delay_ms = 20.0
"#;

    #[test]
    fn explicit_topology_loads() {
        let d = DeploymentConfig::from_toml(V2).unwrap();
        assert_eq!(d.devices_at("a").count(), 1);
        assert_eq!(d.plants_at("b").next().unwrap().name, "wmm");
        assert_eq!(d.links_into("b").next().unwrap().name, "ab");
        assert_eq!(d.link_delay_ms("ab"), 20.0);
    }

    #[test]
    fn topology_errors_name_the_field() {
        for (from, to, field) in [
            ("site = \"a\"\ntask", "site = \"c\"\ntask", "device[0].site"),
            ("to = \"b\"", "to = \"a\"", "link[0].to"),
            ("to = \"b\"", "to = \"x\"", "link[0].to"),
            ("site = \"b\"\nsafe", "site = \"q\"\nsafe", "plant[0].site"),
            ("name = \"b\"\nrole", "name = \"a\"\nrole", "site[1].name"),
        ] {
            let e = DeploymentConfig::from_toml(&V2.replacen(from, to, 1)).unwrap_err();
            assert_eq!(e.path, field, "{e}");
        }
        // the earlier layout inside a file with sites: a migration error naming the field
        let e = DeploymentConfig::from_toml(&format!("{V2}\n[relay.t1]\ndelay_ms = 1.0\n"))
            .unwrap_err();
        assert_eq!(e.path, "relay.t1", "{e}");
        assert!(e.allowed.contains("[[link]]"), "{e}");
        let e = DeploymentConfig::from_toml(&V2.replace(
            "[[plant]]\nname = \"wmm\"\nmodel = \"wmm\"\nsite = \"b\"\n",
            "[plant]\n",
        ))
        .unwrap_err();
        assert_eq!(e.path, "plant", "{e}");
        let e =
            DeploymentConfig::from_toml(&LEGACY.replace("task", "site = \"x\"\ntask")).unwrap_err();
        assert_eq!(e.path, "device[0].site", "{e}");
    }

    const HOSTS: &str = r#"
[[host]]
name = "ops"
sites = ["a"]
listen = "udp/10.0.0.1:7447"
[[host]]
name = "lab"
sites = ["b"]
"#;

    #[test]
    fn hosts_place_every_site() {
        let d = DeploymentConfig::from_toml(&format!("{V2}{HOSTS}")).unwrap();
        assert_eq!(d.host_of("a").unwrap().name, "ops");
        assert_eq!(d.host_of("b").unwrap().name, "lab");
        assert!(d.crosses_hosts(&d.links[0]));
        assert!(d.on_host("a", Some("ops")) && !d.on_host("a", Some("lab")));
        assert!(d.on_host("a", None));
        // without hosts, nothing crosses
        let one = DeploymentConfig::from_toml(V2).unwrap();
        assert!(!one.crosses_hosts(&one.links[0]) && one.host_of("a").is_none());
    }

    #[test]
    fn host_errors_name_the_field() {
        for (from, to, field, says) in [
            (
                "sites = [\"b\"]",
                "sites = [\"c\"]",
                "host[1].sites[0]",
                "one of the sites",
            ),
            (
                "sites = [\"b\"]",
                "sites = [\"a\"]",
                "host[1].sites[0]",
                "host \"ops\" runs it",
            ),
            (
                "sites = [\"b\"]",
                "sites = []",
                "site[1]",
                "on one of the hosts",
            ),
            (
                "name = \"lab\"",
                "name = \"ops\"",
                "host[1].name",
                "not used",
            ),
            (
                "udp/10.0.0.1:7447",
                "quic/10.0.0.1:7447",
                "host[0].listen",
                "udp, tcp",
            ),
            (
                "udp/10.0.0.1:7447",
                "udp/nowhere:7447",
                "host[0].listen",
                "ip:port",
            ),
            (
                "udp/10.0.0.1:7447",
                "udp/10.0.0.1:0",
                "host[0].listen",
                "port 0",
            ),
            (
                "listen = \"udp/10.0.0.1:7447\"\n",
                "",
                "link[0]",
                "listening",
            ),
        ] {
            let text = format!("{V2}{}", HOSTS.replacen(from, to, 1));
            let e = DeploymentConfig::from_toml(&text).unwrap_err();
            assert_eq!(e.path, field, "{e}");
            assert!(e.to_string().contains(says), "{e}");
        }
    }
}
