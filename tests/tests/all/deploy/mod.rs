//! A deployment started process by process (not through `tandem up`, which stops the whole run
//! when a child exits): the fault and security tests kill, stall and restart single processes.
//! Each process's stderr goes to a log file next to the deployment file; its exit summary is
//! collected from stdout.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tandem_ipc::{flags, lifecycle, read_name, JointState, Status};
use tandem_runtime::ports::{drain, ChannelKind, Ports, Sub};

/// The processes of the default deployment, in start order.
pub const START_ORDER: [&str; 6] = [
    "tandem-plant",
    "tandem-shim-phantom",
    "tandem-shim-quanser",
    "tandem-relay",
    "tandemd-remote",
    "tandemd-local",
];

/// One running (or exited) process incarnation.
pub struct Proc {
    pub name: String,
    pub child: Child,
    summary: Arc<Mutex<Option<serde_json::Value>>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

/// What a stopped process left.
#[derive(Debug)]
pub struct Exit {
    pub name: String,
    pub code: Option<i32>,
    pub summary: Option<serde_json::Value>,
}

/// A deployment of real processes over real iceoryx2 shared memory.
pub struct Deployment {
    pub name: String,
    pub dir: PathBuf,
    pub config: PathBuf,
    pub procs: Vec<Proc>,
    /// Incarnations started so far (restarts included).
    pub starts: u64,
    /// Every process of the deployment, in start order.
    pub order: Vec<String>,
}

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

impl Deployment {
    /// The default deployment (`config/door-opening-delay.toml`) under a unique name, with
    /// `edit` applied to its text.
    pub fn new(tag: &str, edit: impl FnOnce(String) -> String) -> Self {
        let name = tandem_tests::unique_name(tag);
        let dir = std::env::temp_dir().join(&name);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let text = std::fs::read_to_string(repo().join("config/door-opening-delay.toml"))
            .expect("default deployment");
        let scenario = repo().join("config/scenarios/door-opening.toml");
        let text = text
            .replace(
                "name = \"door-opening-delay\"",
                &format!("name = \"{name}\""),
            )
            .replace(
                "file = \"scenarios/door-opening.toml\"",
                &format!("file = \"{}\"", scenario.display()),
            )
            .replace("duration_s = 90.0", "");
        let text = edit(text);
        let config = dir.join("deployment.toml");
        std::fs::write(&config, text).expect("write deployment");
        Self {
            name,
            dir,
            config,
            procs: Vec::new(),
            starts: 0,
            order: START_ORDER.iter().map(|s| s.to_string()).collect(),
        }
    }

    /// The repository's deployment `file` (e.g. `config/telerehab.toml`) under a unique name,
    /// without its `duration_s`, its scenario replaced by `scenario` (the text of a scenario
    /// file, written next to it); processes in `tandem up`'s start order (plant, shims, relay,
    /// the site with the plant, the other sites).
    pub fn of_file(tag: &str, file: &str, scenario: &str) -> Self {
        let name = tandem_tests::unique_name(tag);
        let dir = std::env::temp_dir().join(&name);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let text = std::fs::read_to_string(repo().join(file)).expect("deployment file");
        let mut t: toml::Table = text.parse().expect("deployment TOML");
        t.insert("name".into(), toml::Value::String(name.clone()));
        t.remove("duration_s");
        let sc = dir.join("scenario.toml");
        std::fs::write(&sc, scenario).expect("write scenario");
        let mut table = toml::Table::new();
        table.insert("file".into(), toml::Value::String(sc.display().to_string()));
        t.insert("scenario".into(), toml::Value::Table(table));
        let text = toml::to_string(&t).expect("TOML");
        let config = dir.join("deployment.toml");
        std::fs::write(&config, &text).expect("write deployment");
        let dep = tandem_runtime::DeploymentConfig::from_toml(&text).expect("deployment");
        let mut order = Vec::new();
        for p in &dep.plants {
            order.push(dep.plant_process_name(&p.name));
        }
        for d in &dep.devices {
            order.push(format!("tandem-shim-{}", d.name));
        }
        if !dep.links.is_empty() {
            order.push("tandem-relay".into());
        }
        let mut sites: Vec<_> = dep
            .sites
            .iter()
            .filter(|s| !dep.serves_nothing(s))
            .collect();
        sites.sort_by_key(|s| dep.plants_at(&s.name).next().is_none());
        order.extend(sites.iter().map(|s| format!("tandemd-{}", s.name)));
        Self {
            name,
            dir,
            config,
            procs: Vec::new(),
            starts: 0,
            order,
        }
    }

    fn command(&self, name: &str) -> Command {
        let bins = tandem_tests::bin_dir();
        let cfg = self.config.display().to_string();
        let (bin, extra): (&str, Vec<String>) = match name {
            "tandem-plant" => ("tandem-plant", vec![]),
            "tandem-relay" => ("tandem-relay", vec![]),
            // the flight recorder, dumps in `<dir>/flight`
            "tandem-record" => (
                "tandem-record",
                vec![
                    "--flight-dir".into(),
                    self.dir.join("flight").display().to_string(),
                ],
            ),
            n if n.starts_with("tandemd-") => (
                "tandemd",
                vec!["--site".into(), n.trim_start_matches("tandemd-").into()],
            ),
            n if n.starts_with("tandem-plant-") => (
                "tandem-plant",
                vec![
                    "--plant".into(),
                    n.trim_start_matches("tandem-plant-").into(),
                ],
            ),
            shim => (
                "tandem-shim",
                vec![
                    "--device".into(),
                    shim.strip_prefix("tandem-shim-")
                        .expect("a process name")
                        .into(),
                ],
            ),
        };
        let mut c = Command::new(bins.join(bin));
        c.arg("--config").arg(cfg).args(extra);
        c
    }

    /// Starts process `name` (one of [`START_ORDER`]).
    pub fn start(&mut self, name: &str) {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.dir.join(format!("{name}.log")))
            .expect("log file");
        let mut child = self
            .command(name)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(log))
            .spawn()
            .unwrap_or_else(|e| panic!("start {name}: {e}"));
        let slot = Arc::new(Mutex::new(None));
        let out = child.stdout.take().expect("stdout");
        let s = Arc::clone(&slot);
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if let Some(j) = line.strip_prefix("TANDEM_SUMMARY ") {
                    if let Ok(v) = serde_json::from_str(j) {
                        *s.lock().unwrap() = Some(v);
                    }
                }
            }
        });
        self.procs.retain(|p| p.name != name);
        self.procs.push(Proc {
            name: name.to_owned(),
            child,
            summary: slot,
            reader: Some(reader),
        });
        self.starts += 1;
    }

    pub fn start_all(&mut self) {
        for n in self.order.clone() {
            self.start(&n);
        }
    }

    pub fn pid(&self, name: &str) -> i32 {
        let p = self.procs.iter().find(|p| p.name == name).expect("process");
        p.child.id() as i32
    }

    pub fn pids(&self) -> Vec<i32> {
        self.procs.iter().map(|p| p.child.id() as i32).collect()
    }

    /// Sends `sig` to process `name`.
    pub fn signal(&self, name: &str, sig: i32) {
        // SAFETY: signalling our own child.
        let r = unsafe { libc::kill(self.pid(name), sig) };
        assert_eq!(r, 0, "kill({name}, {sig})");
    }

    /// kill -9 and reap process `name`; returns its exit (no summary: it was killed).
    pub fn kill9(&mut self, name: &str) {
        self.signal(name, libc::SIGKILL);
        let p = self
            .procs
            .iter_mut()
            .find(|p| p.name == name)
            .expect("process");
        let _ = p.child.wait();
    }

    /// Names of processes that exited on their own.
    pub fn exited(&mut self) -> Vec<String> {
        self.procs
            .iter_mut()
            .filter_map(|p| match p.child.try_wait() {
                Ok(Some(_)) => Some(p.name.clone()),
                _ => None,
            })
            .collect()
    }

    /// SIGTERM in reverse start order, wait, collect summaries.
    pub fn stop_all(&mut self) -> Vec<Exit> {
        let mut exits = Vec::new();
        let mut procs = std::mem::take(&mut self.procs);
        let order = &self.order;
        procs.sort_by_key(|p| {
            std::cmp::Reverse(order.iter().position(|n| *n == p.name).unwrap_or(0))
        });
        for mut p in procs {
            // SAFETY: signalling our own child.
            unsafe { libc::kill(p.child.id() as i32, libc::SIGTERM) };
            let t = Instant::now();
            let code = loop {
                if let Ok(Some(st)) = p.child.try_wait() {
                    break st.code();
                }
                if t.elapsed() > Duration::from_secs(10) {
                    let _ = p.child.kill();
                    break p.child.wait().ok().and_then(|s| s.code());
                }
                std::thread::sleep(Duration::from_millis(5));
            };
            if let Some(r) = p.reader.take() {
                let _ = r.join();
            }
            let summary = p.summary.lock().unwrap().take();
            exits.push(Exit {
                name: p.name,
                code,
                summary,
            });
        }
        exits
    }

    /// The deployment's iceoryx2 files still present (except the per-prefix global segment
    /// iceoryx2 keeps, see `tandem up`), after every process stopped.
    pub fn leftovers(&self) -> Vec<String> {
        let mut found = tandem_runtime::cleanup::leftover_resources(&self.name);
        found.retain(|f| !tandem_runtime::cleanup::is_global_segment(f));
        found
    }

    /// Removes the global segment (as `tandem up` does) and the log directory.
    pub fn clean(&self) {
        tandem_runtime::cleanup::remove_global_segment_now(&self.name);
        let _ = std::fs::remove_dir_all(&self.dir);
    }

    pub fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("{name}.log"))).unwrap_or_default()
    }
}

impl Drop for Deployment {
    fn drop(&mut self) {
        for p in &mut self.procs {
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
    }
}

/// Latest view of one state stream (a shim's or the plant's joint state).
#[derive(Debug, Default, Clone, Copy)]
pub struct StreamView {
    pub samples: u64,
    pub last_stamp_ns: u64,
    pub safe: bool,
    /// The newest sample's joint positions and velocities.
    pub q: [f64; tandem_ipc::MAX_JOINTS],
    pub qd: [f64; tandem_ipc::MAX_JOINTS],
    /// Stamp of the first SAFE_STATE sample at or after `mark_ns`.
    pub first_safe_ns: Option<u64>,
    /// Stamp of the first not-SAFE_STATE sample at or after `mark_ns`.
    pub first_active_ns: Option<u64>,
}

/// A test-side iceoryx2 node watching the deployment: every process's status records and the
/// devices' and plant's state streams (SAFE_STATE flag, every cycle).
pub struct Observer {
    pub ports: Ports,
    status_sub: Sub<Status>,
    streams: Vec<(String, Sub<JointState>, StreamView)>,
    statuses: Vec<(String, Status, u64)>,
    mark_ns: u64,
}

impl Observer {
    pub fn open(deployment: &str, devices: &[&str]) -> Self {
        Self::open_with_plant(deployment, devices, "wmm")
    }

    /// As [`Observer::open`], watching plant `plant` (its stream is named `plant`).
    pub fn open_with_plant(deployment: &str, devices: &[&str], plant: &str) -> Self {
        let ports = Ports::open(deployment, "fault-observer").expect("observer node");
        let n = &ports.names;
        let status_sub = ports
            .subscriber(&n.status().unwrap(), ChannelKind::Shared)
            .expect("status subscriber");
        let mut streams = Vec::new();
        for d in devices {
            let s = ports
                .subscriber(&n.device_state(d).unwrap(), ChannelKind::State)
                .expect("device state subscriber");
            streams.push((d.to_string(), s, StreamView::default()));
        }
        let s = ports
            .subscriber(&n.plant_state(plant).unwrap(), ChannelKind::State)
            .expect("plant state subscriber");
        streams.push(("plant".into(), s, StreamView::default()));
        Self {
            ports,
            status_sub,
            streams,
            statuses: Vec::new(),
            mark_ns: 0,
        }
    }

    /// Forgets what was seen: status records and first-safe/active stamps count from now.
    pub fn mark(&mut self) -> u64 {
        self.poll();
        self.mark_ns = tandem_runtime::clock::monotonic_ns();
        self.statuses.clear();
        for (_, _, v) in &mut self.streams {
            v.first_safe_ns = None;
            v.first_active_ns = None;
        }
        self.mark_ns
    }

    pub fn poll(&mut self) {
        let mark = self.mark_ns;
        for (_, sub, v) in &mut self.streams {
            drain(sub, |s| {
                v.samples += 1;
                v.last_stamp_ns = s.header.stamp_ns;
                v.safe = s.header.flags & flags::SAFE_STATE != 0;
                v.q = s.q;
                v.qd = s.qd;
                if s.header.stamp_ns >= mark {
                    if v.safe {
                        v.first_safe_ns.get_or_insert(s.header.stamp_ns);
                    } else {
                        v.first_active_ns.get_or_insert(s.header.stamp_ns);
                    }
                }
            });
        }
        let statuses = &mut self.statuses;
        let now = tandem_runtime::clock::monotonic_ns();
        drain(&self.status_sub, |s| {
            if s.header.stamp_ns < mark {
                return;
            }
            let name = read_name(&s.process);
            match statuses.iter_mut().find(|(n, _, _)| *n == name) {
                Some(e) => {
                    e.1 = *s;
                    e.2 = now;
                }
                None => statuses.push((name, *s, now)),
            }
        });
    }

    pub fn stream(&self, name: &str) -> StreamView {
        self.streams
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|e| e.2)
            .expect("stream")
    }

    /// The newest status record of `process` received since the last mark.
    pub fn status(&self, process: &str) -> Option<Status> {
        self.statuses
            .iter()
            .find(|(n, _, _)| n == process)
            .map(|e| e.1)
    }

    /// Site law active (lifecycle ACTIVE, not SAFE) per its newest status since the mark.
    pub fn site_active(&self, process: &str) -> bool {
        self.status(process).is_some_and(|s| {
            s.lifecycle == lifecycle::ACTIVE && s.state_flags & flags::SAFE_STATE == 0
        })
    }

    pub fn site_safe(&self, process: &str) -> bool {
        self.status(process)
            .is_some_and(|s| s.state_flags & flags::SAFE_STATE != 0)
    }

    /// The site's teleop link is up (status `extra[0]`).
    pub fn teleop_up(&self, process: &str) -> Option<bool> {
        self.status(process).map(|s| s.extra[0] == 1.0)
    }

    /// Polls until `cond` holds; panics after `limit` (a guard against hanging, never a
    /// timing assertion).
    pub fn wait(&mut self, what: &str, limit: Duration, mut cond: impl FnMut(&Self) -> bool) {
        let t = Instant::now();
        loop {
            self.poll();
            if cond(self) {
                return;
            }
            assert!(t.elapsed() < limit, "timed out waiting for: {what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
