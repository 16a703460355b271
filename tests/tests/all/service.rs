//! Service operation of real processes over real iceoryx2 shared memory: the sd_notify protocol
//! against a real Unix datagram socket peer (`NOTIFY_SOCKET`), SIGHUP reload (valid: applied;
//! invalid: refused, old values kept, still running) and SIGTERM (safe outputs, exit 0 within
//! 10 cycles as the process itself reports). The plant and the robot-site `tandemd` run; no
//! assertion on wall-clock time (deadlines below only keep a broken run from hanging).

use std::io::{BufRead, BufReader};
use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tandem_tests::{bin_dir, typed, unique_name};

/// Keep-alive asked for: WATCHDOG_USEC = 200 ms, so WATCHDOG=1 every 100 ms.
const WATCHDOG_USEC: &str = "200000";
/// Upper bound on waiting for any one message (a failing run must not hang).
const PATIENCE: Duration = Duration::from_secs(60);

fn deployment(name: &str, plant_timeout_ms: &str, command_timeout_ms: &str) -> String {
    format!(
        r#"name = "{name}"
rate_hz = 1000.0
[rt]
mode = "off"
[watchdog]
device_timeout_ms = 3.0
plant_timeout_ms = {plant_timeout_ms}
teleop_margin_ms = 50.0
command_timeout_ms = {command_timeout_ms}
[controller]
profile = "stable"
[relay.t1]
delay_ms = 0.0
[relay.t2]
delay_ms = 0.0
"#
    )
}

/// A process under test with its own notification socket.
struct Service {
    child: Child,
    socket: UnixDatagram,
    messages: Vec<String>,
}

impl Service {
    fn start(bin: &str, args: &[&str], socket_path: &Path) -> Self {
        let _ = std::fs::remove_file(socket_path);
        let socket = UnixDatagram::bind(socket_path).expect("bind notify socket");
        socket
            .set_read_timeout(Some(Duration::from_millis(50)))
            .unwrap();
        let child = Command::new(bin_dir().join(bin))
            .args(args)
            .env("NOTIFY_SOCKET", socket_path)
            .env("WATCHDOG_USEC", WATCHDOG_USEC)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start process");
        Self {
            child,
            socket,
            messages: Vec::new(),
        }
    }

    /// Receives until `done(messages)` holds; panics after [`PATIENCE`] or if the process died.
    fn until(&mut self, what: &str, done: impl Fn(&[String]) -> bool) {
        let t = Instant::now();
        let mut buf = [0u8; 4096];
        while !done(&self.messages) {
            assert!(
                t.elapsed() < PATIENCE,
                "no {what}; got {:#?}",
                self.messages
            );
            if let Ok(n) = self.socket.recv(&mut buf) {
                self.messages
                    .push(String::from_utf8_lossy(&buf[..n]).into_owned());
            } else if let Ok(Some(status)) = self.child.try_wait() {
                panic!(
                    "process exited ({status}) waiting for {what}: {:#?}",
                    self.messages
                );
            }
        }
    }

    fn count(&self, line: &str) -> usize {
        self.messages
            .iter()
            .filter(|m| m.lines().any(|l| l == line))
            .count()
    }

    fn signal(&self, sig: i32) {
        let pid = i32::try_from(self.child.id()).unwrap();
        // SAFETY: signalling our own child.
        assert_eq!(unsafe { libc_kill(pid, sig) }, 0);
    }

    /// READY=1, then three WATCHDOG=1 keep-alives (READY strictly first).
    fn ready_and_alive(&mut self) {
        self.until("READY=1 and 3 WATCHDOG=1", |m| {
            m.iter().filter(|m| m.contains("WATCHDOG=1")).count() >= 3
        });
        let ready = self.messages.iter().position(|m| m.contains("READY=1"));
        let first_wd = self.messages.iter().position(|m| m.contains("WATCHDOG=1"));
        assert!(ready.is_some() && ready < first_wd, "{:#?}", self.messages);
    }

    /// SIGHUP, then the STATUS= line counting `applied` and `refused` reloads; after a refusal
    /// the process must still be healthy (a fresh keep-alive).
    fn reload(&mut self, applied: u32, refused: u32) {
        self.signal(SIGHUP);
        let text = format!("reloads {applied} applied, {refused} refused");
        self.until(&text, |m| status_has(m, &text));
        if refused > 0 {
            let n = self.count("WATCHDOG=1");
            self.until("keep-alive after the refusal", |m| {
                m.iter().filter(|m| m.contains("WATCHDOG=1")).count() > n
            });
        }
    }

    /// SIGTERM: STOPPING=1, exit 0, a safe stop within 10 cycles (every one of them safe), one
    /// applied and one refused reload, no allocation in a cycle. Returns the summary.
    fn stop(mut self) -> serde_json::Value {
        self.signal(SIGTERM);
        self.until("STOPPING=1", |m| m.iter().any(|m| m.contains("STOPPING=1")));
        let (code, summary) = self.finish();
        assert_eq!(code, Some(0), "{summary:#}");
        let loop_figures: tandem_runtime::ProcessSummary = typed(&summary);
        let svc = loop_figures.extra.service.expect("service figures");
        assert_eq!(svc.reloads, 1, "{svc:#?}");
        assert_eq!(svc.reload_refusals, 1, "{svc:#?}");
        let stop = svc.stop.cycles;
        assert!(
            (1..=10).contains(&stop),
            "stop took {stop} cycles: {svc:#?}"
        );
        assert_eq!(svc.stop.safe_cycles, svc.stop.cycles, "{svc:#?}");
        assert!(svc.notify.ready_sent);
        assert!(svc.notify.watchdogs >= 3, "{svc:#?}");
        assert_eq!(loop_figures.cycle_allocations, 0, "{summary:#}");
        summary
    }

    /// Waits for the exit; returns the exit code and the `TANDEM_SUMMARY` JSON.
    fn finish(mut self) -> (Option<i32>, serde_json::Value) {
        let out = self.child.stdout.take().unwrap();
        let summary = BufReader::new(out)
            .lines()
            .map_while(Result::ok)
            .find_map(|l| {
                l.strip_prefix("TANDEM_SUMMARY ")
                    .and_then(|j| serde_json::from_str(j).ok())
            })
            .unwrap_or(serde_json::Value::Null);
        let status = self.child.wait().unwrap();
        (status.code(), summary)
    }
}

extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}
const SIGHUP: i32 = 1;
const SIGTERM: i32 = 15;

fn status_has(m: &[String], text: &str) -> bool {
    m.iter().any(|m| m.contains("STATUS=") && m.contains(text))
}

#[test]
fn notify_reload_and_safe_stop_of_plant_and_robot_site() {
    let name = unique_name("service");
    let dir: PathBuf = std::env::temp_dir().join(&name);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("deployment.toml");
    std::fs::write(&cfg, deployment(&name, "3.0", "5.0")).unwrap();
    let cfg_s = cfg.display().to_string();

    let mut plant = Service::start(
        "tandem-plant",
        &["--config", &cfg_s],
        &dir.join("plant.sock"),
    );
    let mut site = Service::start(
        "tandemd",
        &["--config", &cfg_s, "--site", "remote"],
        &dir.join("remote.sock"),
    );

    // READY=1 once running with valid inputs, then WATCHDOG=1 repeatedly with STATUS= lines
    for s in [&mut plant, &mut site] {
        s.ready_and_alive();
        assert!(status_has(&s.messages, "running:"), "{:#?}", s.messages);
    }
    // SIGHUP with a changed valid file: applied (count in the status line); then with an
    // invalid file: refused, old (reloaded) values kept, still running
    std::fs::write(&cfg, deployment(&name, "4.0", "6.0")).unwrap();
    for s in [&mut plant, &mut site] {
        s.reload(1, 0);
    }
    std::fs::write(&cfg, deployment(&name, "-1.0", "-1.0")).unwrap();
    for s in [&mut plant, &mut site] {
        s.reload(1, 1);
    }
    // SIGTERM: STOPPING=1, safe outputs, exit 0 within 10 cycles (the robot site first, as
    // `tandem up` stops them)
    let (site, plant) = (site.stop(), plant.stop());
    let (site, plant) = (&site, &plant);
    // every cycle after SIGTERM: the robot site sent its safe command (law inactive, zero
    // torques flagged SAFE_STATE)
    let site: tandem_daemon::summary::Summary = typed(site);
    let plant: tandem_plant::summary::Summary = typed(plant);
    let stop = site.extra.service.as_ref().map_or(0, |s| s.stop.cycles);
    assert!(site.extra.kind.outputs.sent_safe >= stop, "{site:#?}");
    // the valid reload's values survived the refused one
    let wmm = site.extra.kind.watchdog.endpoints["wmm"];
    assert_eq!(wmm.timeout_ns, 4_000_000, "{site:#?}");
    assert_eq!(
        plant.extra.kind.plant.watchdog.timeout_ns, 6_000_000,
        "{plant:#?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn operator_deployment(name: &str, command_timeout_ms: &str, t1_ms: &str) -> String {
    let scenario = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config/scenarios/door-opening.toml")
        .canonicalize()
        .unwrap();
    format!(
        r#"name = "{name}"
rate_hz = 1000.0
[rt]
mode = "off"
[watchdog]
device_timeout_ms = 3.0
plant_timeout_ms = 3.0
teleop_margin_ms = 50.0
command_timeout_ms = {command_timeout_ms}
[[device]]
name = "phantom"
model = "phantom"
task = "primary"
driver = "sim"
[[device]]
name = "quanser"
model = "quanser"
task = "secondary"
driver = "sim"
[scenario]
file = "{}"
[controller]
law = "seed000"
profile = "stable"
[relay.t1]
delay_ms = {t1_ms}
[relay.t2]
delay_ms = 70.0
"#,
        scenario.display()
    )
}

/// The operator-site processes as services: both device shims, the relay and the local
/// `tandemd` (no robot site: the teleop link stays lost, the law holds). The same protocol as
/// above: READY=1 then keep-alives, SIGHUP applied (shim: `watchdog.command_timeout_ms`;
/// relay: `[relay]`; local site: its timeouts, which depend on T1) and refused (an invalid file
/// keeps the old values), SIGTERM: STOPPING=1 and exit 0 within 10 cycles.
#[test]
fn notify_reload_and_safe_stop_of_shims_relay_and_operator_site() {
    let name = unique_name("service-op");
    let dir: PathBuf = std::env::temp_dir().join(&name);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("deployment.toml");
    std::fs::write(&cfg, operator_deployment(&name, "5.0", "50.0")).unwrap();
    let c = cfg.display().to_string();
    let mut procs = vec![
        Service::start(
            "tandem-shim",
            &["--config", &c, "--device", "phantom"],
            &dir.join("phantom.sock"),
        ),
        Service::start(
            "tandem-shim",
            &["--config", &c, "--device", "quanser"],
            &dir.join("quanser.sock"),
        ),
        Service::start("tandem-relay", &["--config", &c], &dir.join("relay.sock")),
        Service::start(
            "tandemd",
            &["--config", &c, "--site", "local"],
            &dir.join("local.sock"),
        ),
    ];
    for s in procs.iter_mut() {
        s.ready_and_alive();
    }
    std::fs::write(&cfg, operator_deployment(&name, "6.0", "60.0")).unwrap();
    for s in procs.iter_mut() {
        s.reload(1, 0);
    }
    std::fs::write(&cfg, operator_deployment(&name, "-1.0", "-1.0")).unwrap();
    for s in procs.iter_mut() {
        s.reload(1, 1);
    }
    // SIGTERM in `tandem up`'s order: the site first, then the relay, then the shims
    let summaries: Vec<serde_json::Value> = procs.into_iter().rev().map(Service::stop).collect();
    // the valid reload's values survived the refused one
    let (relay, shims) = (&summaries[1], &summaries[2..]);
    let relay: tandem_relay::summary::Summary = typed(relay);
    let t1 = relay.extra.kind.link("t1").map(|h| h.final_delay_ms);
    assert_eq!(t1, Some(60.0), "{relay:#?}");
    for s in shims {
        let s: tandem_shim::summary::Summary = typed(s);
        assert_eq!(s.extra.kind.watchdog.timeout_ns, 6_000_000, "{s:#?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The units of `config/systemd/` pass `systemd-analyze verify` (every key known, every value
/// parsed, `ExecStart` executable: pointed at the binaries just built) with no message at all.
#[test]
fn systemd_units_verify_clean() {
    let Ok(v) = Command::new("systemd-analyze").arg("--version").output() else {
        eprintln!("systemd-analyze is not installed: the units were not verified");
        return;
    };
    assert!(v.status.success());
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/systemd");
    let dir = std::env::temp_dir().join(unique_name("units"));
    std::fs::create_dir_all(&dir).unwrap();
    let bins = format!("{}/", bin_dir().display());
    let mut units = Vec::new();
    for e in std::fs::read_dir(&src).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".service") || name.ends_with(".target") {
            let text = std::fs::read_to_string(e.path()).unwrap();
            assert!(
                text.contains("/usr/local/bin/") || name.ends_with(".target"),
                "{name}"
            );
            std::fs::write(dir.join(&name), text.replace("/usr/local/bin/", &bins)).unwrap();
            units.push(name);
        }
    }
    assert_eq!(units.len(), 6, "{units:?}"); // plant, relay, link, shim@, tandemd@, target
    let out = Command::new("systemd-analyze")
        .args(["verify", "--man=no"])
        .args(&units)
        .current_dir(&dir)
        .output()
        .unwrap();
    let msgs = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success() && msgs.trim().is_empty(), "{msgs}");
    let _ = std::fs::remove_dir_all(&dir);
}
