//! Security of a running deployment (real processes, real iceoryx2 shared memory):
//! - a command channel has exactly one publisher: a second process trying to publish torques
//!   is refused, whichever way it opens the service;
//! - the deployment's shared-memory files are owner-only, and a process of another user cannot
//!   attach (the test creates a system user `tandem-intruder` when it runs as root; otherwise it
//!   prints why it skips that part);
//! - deployments are isolated by name;
//! - no process of a deployment has a TCP/UDP/raw socket (nothing listens on a network port).
//!
//! The intruder is this test binary re-executed with `TANDEM_INTRUDER` set (see [`intruder`]).

use crate::deploy::{Deployment, Observer};
use iceoryx2::prelude::*;
use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use tandem_ipc::JointCommand;
use tandem_runtime::ports::{ChannelKind, Ports, Svc};

const INTRUDER_USER: &str = "tandem-intruder";

fn report(line: &str) {
    let _ = std::io::stderr().write_all(format!("security: {line}\n").as_bytes());
}

/// Tries to publish on a command channel of `deployment` in three ways; `Ok` lists what was
/// refused, `Err` names what was allowed.
fn try_publish_commands(deployment: &str) -> Result<Vec<String>, String> {
    let ports = Ports::open(deployment, "intruder").map_err(|e| format!("node: {e}"))?;
    let mut refused = Vec::new();
    for (what, name) in [
        ("plant command", ports.names.plant_command("wmm").unwrap()),
        (
            "device command",
            ports.names.device_command("phantom").unwrap(),
        ),
    ] {
        // 1. the same QoS as tandem's own ports
        match ports.publisher::<JointCommand>(&name, ChannelKind::Command) {
            Ok(_) => return Err(format!("{what}: a second publisher was created")),
            Err(e) => refused.push(format!("{what} (tandem QoS): {}", e.what)),
        }
        // 2. opening the existing service as it is, then a publisher
        let svc = ports
            .node
            .service_builder(&name)
            .publish_subscribe::<JointCommand>()
            .open();
        match svc {
            Ok(s) => match s.publisher_builder().create() {
                Ok(_) => return Err(format!("{what}: publisher on the opened service")),
                Err(e) => refused.push(format!("{what} (open as is): {e:?}")),
            },
            Err(e) => refused.push(format!("{what} (open as is): {e:?}")),
        }
        // 3. asking for more publishers than the service was made with
        let svc = ports
            .node
            .service_builder(&name)
            .publish_subscribe::<JointCommand>()
            .max_publishers(4)
            .open_or_create();
        match svc {
            Ok(s) => match s.publisher_builder().create() {
                Ok(_) => return Err(format!("{what}: publisher with max_publishers 4")),
                Err(e) => refused.push(format!("{what} (max_publishers 4): {e:?}")),
            },
            Err(e) => refused.push(format!("{what} (max_publishers 4): {e:?}")),
        }
    }
    Ok(refused)
}

/// Tries, as another user, to read or write each of `files` and to attach to the deployment
/// through iceoryx2. `Err` names what succeeded.
fn try_attach(deployment: &str, files: &[String]) -> Result<Vec<String>, String> {
    let mut refused = Vec::new();
    for f in files {
        for write in [false, true] {
            let r = std::fs::OpenOptions::new()
                .read(!write)
                .write(write)
                .open(f);
            match r {
                Ok(_) => return Err(format!("opened {f} (write: {write})")),
                Err(e) => refused.push(format!("{f}: {e}")),
            }
        }
    }
    match Ports::open(deployment, "intruder") {
        Err(e) => refused.push(format!("node: {e}")),
        Ok(ports) => {
            let n = &ports.names;
            if ports
                .subscriber::<tandem_ipc::JointState>(
                    &n.plant_state("wmm").unwrap(),
                    ChannelKind::State,
                )
                .is_ok()
            {
                return Err("subscribed to the plant state".into());
            }
            if ports
                .publisher::<JointCommand>(&n.plant_command("wmm").unwrap(), ChannelKind::Command)
                .is_ok()
            {
                return Err("published plant commands".into());
            }
            refused.push("iceoryx2 subscriber and publisher".into());
        }
    }
    Ok(refused)
}

/// The intruder's entry point: does nothing in a normal test run; with `TANDEM_INTRUDER` set
/// (by the tests below, in a child process) it attacks and exits 0 if everything was refused,
/// 1 if anything got through.
#[test]
fn intruder() {
    let Ok(mode) = std::env::var("TANDEM_INTRUDER") else {
        return;
    };
    let dep = std::env::var("TANDEM_INTRUDER_DEPLOYMENT").unwrap_or_default();
    let files: Vec<String> = std::env::var("TANDEM_INTRUDER_FILES")
        .unwrap_or_default()
        .split(':')
        .filter(|s| !s.is_empty())
        .map(str::to_owned)
        .collect();
    let r = match mode.as_str() {
        "publish" => try_publish_commands(&dep),
        "attach" => try_attach(&dep, &files),
        m => Err(format!("unknown mode {m}")),
    };
    match r {
        Ok(refused) => {
            for x in refused {
                println!("refused: {x}");
            }
            std::process::exit(0)
        }
        Err(e) => {
            println!("GOT THROUGH: {e}");
            std::process::exit(1)
        }
    }
}

/// A copy of this test binary anyone may execute (the target dir may not be reachable for
/// another user).
fn intruder_binary(dir: &Path) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary");
    let bin = dir.join("intruder");
    std::fs::copy(&exe, &bin).expect("copy intruder");
    std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).expect("chmod dir");
    bin
}

fn run_intruder(
    bin: &Path,
    mode: &str,
    dep: &str,
    files: &[String],
    user: Option<(u32, u32)>,
) -> (bool, String) {
    let mut c = Command::new(bin);
    c.args([
        "--exact",
        "security::intruder",
        "--nocapture",
        "--test-threads",
        "1",
    ])
    .env("TANDEM_INTRUDER", mode)
    .env("TANDEM_INTRUDER_DEPLOYMENT", dep)
    .env("TANDEM_INTRUDER_FILES", files.join(":"))
    .current_dir("/");
    if let Some((uid, gid)) = user {
        c.uid(uid).gid(gid).env("HOME", "/");
    }
    let out = c.output().expect("run intruder");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code() == Some(0), text)
}

fn deployment_files(name: &str) -> Vec<(PathBuf, u32, bool)> {
    let prefix = tandem_ipc::DeploymentName::new(name)
        .unwrap()
        .resource_prefix();
    let mut found = Vec::new();
    fn walk(dir: &Path, prefix: &str, inside: bool, found: &mut Vec<(PathBuf, u32, bool)>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            let mine = inside || e.file_name().to_string_lossy().starts_with(prefix);
            let Ok(md) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            if md.is_dir() {
                if mine {
                    found.push((p.clone(), md.permissions().mode(), true));
                }
                walk(&p, prefix, mine, found);
            } else if mine {
                found.push((p, md.permissions().mode(), false));
            }
        }
    }
    walk(Path::new("/dev/shm"), &prefix, false, &mut found);
    walk(Path::new("/tmp/iceoryx2"), &prefix, false, &mut found);
    found
}

fn ensure_intruder_user() -> Result<(u32, u32), String> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Err("not running as root: cannot create a second user".into());
    }
    let id = |flag: &str| -> Option<u32> {
        let o = Command::new("id")
            .args([flag, INTRUDER_USER])
            .output()
            .ok()?;
        String::from_utf8_lossy(&o.stdout).trim().parse().ok()
    };
    if id("-u").is_none() {
        let st = Command::new("useradd")
            .args([
                "--system",
                "--no-create-home",
                "--shell",
                "/usr/sbin/nologin",
                INTRUDER_USER,
            ])
            .status()
            .map_err(|e| format!("useradd: {e}"))?;
        if !st.success() {
            return Err(format!("useradd {INTRUDER_USER} failed: {st}"));
        }
    }
    match (id("-u"), id("-g")) {
        (Some(u), Some(g)) => Ok((u, g)),
        _ => Err(format!("no uid/gid for {INTRUDER_USER}")),
    }
}

#[test]
fn a_second_command_publisher_is_refused() {
    let mut d = Deployment::new("sec-pub", |t| t);
    d.start("tandem-shim-phantom");
    d.start("tandemd-remote");
    d.start("tandemd-local");
    // the owners' publishers exist once the sites command: wait for the shim to be commanded
    let mut obs = Observer::open(&d.name, &["phantom"]);
    obs.mark();
    obs.wait("the operator site up", Duration::from_secs(30), |o| {
        o.status("tandemd-local").is_some() && o.status("tandemd-remote").is_some()
    });
    let bin = intruder_binary(&d.dir);
    let (ok, text) = run_intruder(&bin, "publish", &d.name, &[], None);
    assert!(ok, "a second publisher got through:\n{text}");
    let refusals = text.matches("refused: ").count();
    assert_eq!(refusals, 6, "{text}");
    // the rightful publishers keep working
    assert!(d.exited().is_empty(), "{:?}", d.exited());
    drop(obs);
    let exits = d.stop_all();
    assert!(exits.iter().all(|e| e.code == Some(0)), "{exits:?}");
    d.clean();
    report(&format!(
        "second command publisher: refused {refusals}/6 ways"
    ));
}

#[test]
fn shared_memory_is_owner_only_and_another_user_cannot_attach() {
    let mut d = Deployment::new("sec-shm", |t| t);
    d.start("tandem-plant");
    d.start("tandemd-remote");
    let mut obs = Observer::open(&d.name, &[]);
    obs.mark();
    obs.wait("the robot site up", Duration::from_secs(30), |o| {
        o.status("tandemd-remote").is_some() && o.status("tandem-plant").is_some()
    });
    let files = deployment_files(&d.name);
    assert!(files.iter().any(|f| !f.2), "no shared-memory files found");
    let open_to_others: Vec<String> = files
        .iter()
        .filter(|(_, mode, dir)| !dir && mode & 0o077 != 0)
        .map(|(p, m, _)| format!("{} {:o}", p.display(), m & 0o777))
        .collect();
    assert!(
        open_to_others.is_empty(),
        "not owner-only: {open_to_others:?}"
    );
    let regular: Vec<String> = files
        .iter()
        .filter(|f| !f.2)
        .map(|f| f.0.display().to_string())
        .collect();
    let attach = match ensure_intruder_user() {
        Ok(user) => {
            let bin = intruder_binary(&d.dir);
            let (ok, text) = run_intruder(&bin, "attach", &d.name, &regular, Some(user));
            assert!(ok, "another user attached:\n{text}");
            format!(
                "another user refused on {} files and iceoryx2",
                regular.len()
            )
        }
        Err(why) => {
            report(&format!("SKIPPED the second-user check: {why}"));
            "second-user check skipped".into()
        }
    };
    drop(obs);
    let exits = d.stop_all();
    assert!(exits.iter().all(|e| e.code == Some(0)), "{exits:?}");
    d.clean();
    report(&format!(
        "{} shared-memory files owner-only; {attach}",
        regular.len()
    ));
}

#[test]
fn deployments_are_isolated_by_name() {
    let mut a = Deployment::new("sec-iso-a", |t| t);
    a.start("tandemd-remote");
    let mut obs = Observer::open(&a.name, &[]);
    obs.mark();
    obs.wait("deployment a up", Duration::from_secs(30), |o| {
        o.status("tandemd-remote").is_some()
    });
    // a second deployment sees none of a's nodes or services, and owns its own command channel
    let b = tandem_tests::unique_name("sec-iso-b");
    {
        let ports = Ports::open(&b, "tandemd-remote").expect("node b");
        let cfg = ports.names.iceoryx_config().unwrap();
        let mut nodes = Vec::new();
        iceoryx2::node::Node::<Svc>::list(&cfg, |n| {
            nodes.push(format!("{n:?}"));
            CallbackProgression::Continue
        })
        .unwrap();
        assert!(
            nodes.iter().all(|n| !n.contains(&a.name)),
            "b sees a's nodes: {nodes:?}"
        );
        let mut services = Vec::new();
        <Svc as iceoryx2::service::Service>::list(&cfg, |s| {
            services.push(s.static_details.name().as_str().to_owned());
            CallbackProgression::Continue
        })
        .ok();
        assert!(
            services.iter().all(|s| !s.contains(&a.name)),
            "b sees a's services: {services:?}"
        );
        let _p = ports
            .publisher::<JointCommand>(
                &ports.names.plant_command("wmm").unwrap(),
                ChannelKind::Command,
            )
            .expect("b's own plant command publisher");
    }
    drop(obs);
    let exits = a.stop_all();
    assert!(exits.iter().all(|e| e.code == Some(0)), "{exits:?}");
    a.clean();
    let bd = Deployment {
        name: b,
        dir: std::env::temp_dir().join("unused-sec-iso-b"),
        config: PathBuf::new(),
        procs: Vec::new(),
        starts: 0,
        order: Vec::new(),
    };
    bd.clean();
    report("deployments isolated by name (nodes, services, command channels)");
}

fn socket_inodes(pid: i32) -> Vec<u64> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(format!("/proc/{pid}/fd")) {
        for e in rd.flatten() {
            if let Ok(l) = std::fs::read_link(e.path()) {
                let l = l.to_string_lossy().into_owned();
                if let Some(n) = l.strip_prefix("socket:[").and_then(|s| s.strip_suffix(']')) {
                    if let Ok(n) = n.parse() {
                        v.push(n);
                    }
                }
            }
        }
    }
    v
}

fn network_inodes() -> Vec<u64> {
    let mut v = Vec::new();
    for t in [
        "tcp", "tcp6", "udp", "udp6", "raw", "raw6", "udplite", "udplite6",
    ] {
        let Ok(text) = std::fs::read_to_string(format!("/proc/net/{t}")) else {
            continue;
        };
        for line in text.lines().skip(1) {
            // the inode is the 10th column
            if let Some(n) = line.split_whitespace().nth(9).and_then(|s| s.parse().ok()) {
                v.push(n);
            }
        }
    }
    v
}

#[test]
fn no_process_has_a_network_socket() {
    let mut d = Deployment::new("sec-net", |t| t);
    d.start_all();
    let mut obs = Observer::open(&d.name, &["phantom", "quanser"]);
    obs.mark();
    obs.wait("the deployment up", Duration::from_secs(30), |o| {
        o.site_active("tandemd-local") && o.site_active("tandemd-remote")
    });
    let net = network_inodes();
    let mut sockets = 0;
    for (name, pid) in d
        .procs
        .iter()
        .map(|p| (p.name.clone(), p.child.id() as i32))
        .collect::<Vec<_>>()
    {
        let s = socket_inodes(pid);
        sockets += s.len();
        let bad: Vec<&u64> = s.iter().filter(|i| net.contains(i)).collect();
        assert!(bad.is_empty(), "{name} has network sockets {bad:?}");
    }
    drop(obs);
    let exits = d.stop_all();
    assert!(exits.iter().all(|e| e.code == Some(0)), "{exits:?}");
    d.clean();
    report(&format!(
        "6 processes: 0 network sockets ({sockets} local/unix sockets)"
    ));
}
