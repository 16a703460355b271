//! The iceoryx2 resources a deployment leaves behind, found and removed in one place for
//! `tandem up` and the tests.
//!
//! iceoryx2 removes a node's files when the node exits (and [`crate::ports::Ports::open`]
//! removes those of dead nodes), except the per-prefix global management segment 0.10 creates
//! on first use and never removes (`<prefix><hash>_node.*.global_mgmt` in `/dev/shm`). A
//! deployment's files all start with its prefix (`tandem_<name>_`, see
//! `tandem_ipc::DeploymentName::resource_prefix`).

use std::path::{Path, PathBuf};

/// Where iceoryx2 0.10 keeps its shared-memory segments.
pub const SHM_DIR: &str = "/dev/shm";
/// iceoryx2 0.10's root directory (node and service files).
pub const ICEORYX_ROOT: &str = "/tmp/iceoryx2";

/// The deployment's resource prefix, `None` for a name that is not a valid deployment name.
fn prefix(deployment: &str) -> Option<String> {
    tandem_ipc::DeploymentName::new(deployment)
        .ok()
        .map(|d| d.resource_prefix())
}

/// The global management segments in `/dev/shm` carrying `prefix`.
pub fn global_segments(prefix: &str) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(SHM_DIR) else {
        return Vec::new();
    };
    rd.flatten()
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with(prefix) && n.ends_with(".global_mgmt")
        })
        .map(|e| e.path())
        .collect()
}

/// Whether a path is a global management segment (which iceoryx2 keeps after its nodes exit).
pub fn is_global_segment(path: &str) -> bool {
    path.ends_with(".global_mgmt")
}

/// Removes the deployment's global management segment, whatever runs.
pub fn remove_global_segment_now(deployment: &str) {
    let Some(prefix) = prefix(deployment) else {
        return;
    };
    for p in global_segments(&prefix) {
        let _ = std::fs::remove_file(p);
    }
}

/// Removes the deployment's global management segment once no node of the deployment is alive
/// any more (a live node still uses it). Everything else iceoryx2 cleans up itself when its
/// nodes exit.
pub fn remove_global_segment(deployment: &str) {
    let Ok(dep) = tandem_ipc::DeploymentName::new(deployment) else {
        return;
    };
    let names = tandem_ipc::ServiceNames::new(dep);
    let Ok(config) = names.iceoryx_config() else {
        return;
    };
    let mut alive = 0usize;
    let listed = iceoryx2::node::Node::<crate::ports::Svc>::list(&config, |n| {
        if !matches!(n, iceoryx2::node::NodeState::Dead(_)) {
            alive += 1;
        }
        iceoryx2::prelude::CallbackProgression::Continue
    });
    if listed.is_err() || alive > 0 {
        return;
    }
    remove_global_segment_now(deployment);
}

/// A node of the deployment whose process is alive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveNode {
    /// The node's name without the deployment (tandem names its nodes `<deployment>/<process>`,
    /// this is the process, e.g. `tandemd-local`).
    pub name: String,
    /// The process that owns it.
    pub pid: Option<i32>,
}

/// The deployment's iceoryx2 nodes whose process is alive: another `tandem up`, its systemd
/// services, a test. Empty when none are, or when the nodes cannot be listed.
pub fn live_nodes(deployment: &str) -> Vec<LiveNode> {
    nodes(deployment, true)
}

/// The deployment's iceoryx2 nodes whose process is gone without removing its node (killed,
/// crashed): the flight recorder's "process died". The next process of the deployment to open
/// its ports removes them.
pub fn dead_nodes(deployment: &str) -> Vec<LiveNode> {
    nodes(deployment, false)
}

fn nodes(deployment: &str, alive: bool) -> Vec<LiveNode> {
    use iceoryx2::node::{NodeState, NodeView as _};
    let Ok(dep) = tandem_ipc::DeploymentName::new(deployment) else {
        return Vec::new();
    };
    let Ok(config) = tandem_ipc::ServiceNames::new(dep).iceoryx_config() else {
        return Vec::new();
    };
    let mine = format!("{deployment}/");
    let mut found = Vec::new();
    let _ = iceoryx2::node::Node::<crate::ports::Svc>::list(&config, |n| {
        let (details, id) = match &n {
            NodeState::Alive(v) if alive => (v.details().clone(), *v.id()),
            NodeState::Dead(v) if !alive => (v.details().clone(), *v.id()),
            _ => return iceoryx2::prelude::CallbackProgression::Continue,
        };
        found.push(LiveNode {
            name: details
                .as_ref()
                .map_or("(unnamed)", |d| d.name().as_str())
                .trim_start_matches(mine.as_str())
                .to_owned(),
            pid: id.pid::<crate::ports::Svc>().ok().map(|p| p.value()),
        });
        iceoryx2::prelude::CallbackProgression::Continue
    });
    found.sort_by_key(|n| (n.pid, n.name.clone()));
    found
}

/// iceoryx2 files carrying the deployment's prefix, in `/dev/shm` and (up to four directories
/// deep) iceoryx2's root; sorted.
pub fn leftover_resources(deployment: &str) -> Vec<String> {
    let Some(prefix) = prefix(deployment) else {
        return Vec::new();
    };
    let mut found = Vec::new();
    walk(Path::new(SHM_DIR), 0, &prefix, &mut found);
    walk(Path::new(ICEORYX_ROOT), 4, &prefix, &mut found);
    found.sort();
    found
}

/// Collects the entries of `dir` whose name starts with `prefix`, descending `depth` levels into
/// the directories that do not.
fn walk(dir: &Path, depth: u32, prefix: &str, found: &mut Vec<String>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(prefix) {
            found.push(p.display().to_string());
        } else if depth > 0 && p.is_dir() {
            walk(&p, depth - 1, prefix, found);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_and_removes_only_the_deployments_segment() {
        let dep = format!("cleanup-unit-{}", std::process::id());
        let prefix = prefix(&dep).unwrap();
        let other = prefix.replace("cleanup_unit", "cleanup_other");
        let mine = Path::new(SHM_DIR).join(format!("{prefix}abc_node.x.global_mgmt"));
        let data = Path::new(SHM_DIR).join(format!("{prefix}abc.data"));
        let theirs = Path::new(SHM_DIR).join(format!("{other}abc_node.x.global_mgmt"));
        for p in [&mine, &data, &theirs] {
            std::fs::write(p, b"").unwrap();
        }
        assert_eq!(global_segments(&prefix), vec![mine.clone()]);
        let left = leftover_resources(&dep);
        assert_eq!(
            left,
            vec![data.display().to_string(), mine.display().to_string()]
        );
        assert!(is_global_segment(&left[1]) && !is_global_segment(&left[0]));
        // no node of the deployment is alive: the segment goes, the rest stays
        remove_global_segment(&dep);
        assert!(!mine.exists() && data.exists() && theirs.exists());
        std::fs::write(&mine, b"").unwrap();
        remove_global_segment_now(&dep);
        assert!(!mine.exists());
        for p in [&data, &theirs] {
            std::fs::remove_file(p).unwrap();
        }
        assert!(leftover_resources(&dep).is_empty());
        assert!(leftover_resources("not a name!").is_empty());
    }
}
