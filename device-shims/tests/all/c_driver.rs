//! The driver plug-in end to end: build `tests/c-driver/sim_driver.c` with the system C compiler,
//! run `tandem-shim --driver` as a process with a temporary deployment, drive it over iceoryx2:
//! torque commands move the device, and when they stop the shim goes to its safe state.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tandem_ipc::{command_mode, flags, Header, JointCommand, JointState};
use tandem_runtime::clock::monotonic_ns;
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports};

#[test]
fn c_driver_runs_as_a_shim() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let tmp = std::env::temp_dir().join(format!("tandem-cdrv-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let so = tmp.join("libsim_driver.so");
    let cc = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-Wall", "-Werror"])
        .arg("-I")
        .arg(root.join("device-shims/include"))
        .arg("-I")
        .arg(root.join("ipc-types/include"))
        .arg(root.join("tests/c-driver/sim_driver.c"))
        .arg("-o")
        .arg(&so)
        .status()
        .expect("system C compiler `cc`");
    assert!(cc.success(), "cc failed");
    let dep = format!("cdrv-{}", std::process::id());
    let cfg = tmp.join("deployment.toml");
    std::fs::write(
        &cfg,
        format!("name = \"{dep}\"\n[watchdog]\ncommand_timeout_ms = 20.0\n[[device]]\nname = \"cdev\"\nmodel = \"quanser\"\ntask = \"secondary\"\n"),
    )
    .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_tandem-shim"))
        .arg("--config")
        .arg(&cfg)
        .args(["--device", "cdev", "--driver"])
        .arg(&so)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();

    let ports = Ports::open(&dep, "test-client").unwrap();
    let state_sub = ports
        .subscriber::<JointState>(
            &ports.names.device_state("cdev").unwrap(),
            ChannelKind::State,
        )
        .unwrap();
    let cmd_pub = ports
        .publisher::<JointCommand>(
            &ports.names.device_command("cdev").unwrap(),
            ChannelKind::Command,
        )
        .unwrap();
    let mut last = JointState::zeroed();
    let wait_state = |last: &mut JointState, secs: f64| {
        let t0 = Instant::now();
        while t0.elapsed().as_secs_f64() < secs {
            drain(&state_sub, |s| *last = *s);
            std::thread::sleep(Duration::from_millis(1));
        }
    };
    wait_state(&mut last, 0.5);
    assert_eq!(last.count, 2, "state from the C driver");
    assert!(
        last.header.flags & flags::SAFE_STATE != 0,
        "safe until commands arrive"
    );
    let q0 = last.q[0];
    // 0.4 s of +0.5 N·m on joint 0 (joint 1 gets 5 N·m: clamped to the descriptor's 1 N·m)
    let mut cmd = JointCommand::zeroed();
    cmd.count = 2;
    cmd.mode = command_mode::TORQUE;
    cmd.torque[0] = 0.5;
    cmd.torque[1] = 5.0;
    let t0 = Instant::now();
    let mut seq = 0;
    while t0.elapsed() < Duration::from_millis(400) {
        seq += 1;
        cmd.header = Header::valid(seq, monotonic_ns(), 1);
        publish(&cmd_pub, &cmd);
        drain(&state_sub, |s| last = *s);
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(
        last.header.flags & flags::SAFE_STATE == 0,
        "active while commands flow"
    );
    assert!(
        last.q[0] > q0 + 0.5,
        "torque moved the device: q0 {} -> {}",
        q0,
        last.q[0]
    );
    assert!(
        last.qd[1] > 0.0 && last.qd[1] < 25.0,
        "joint 1 moved with the clamped torque: {}",
        last.qd[1]
    );
    // commands stop: safe state within the timeout, velocity decays (zero torque, damping)
    wait_state(&mut last, 0.3);
    assert!(
        last.header.flags & flags::SAFE_STATE != 0,
        "safe state after commands stopped"
    );
    // a non-finite command is rejected
    seq += 1;
    cmd.torque[0] = f64::NAN;
    cmd.header = Header::valid(seq, monotonic_ns(), 1);
    publish(&cmd_pub, &cmd);
    wait_state(&mut last, 0.05);
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("TANDEM_SUMMARY "))
        .expect("summary line");
    let s = tandem_shim::summary::Summary::parse_line(line).expect("a shim summary");
    let shim = &s.extra.kind.shim;
    let c = shim.counters;
    assert_eq!(shim.driver, "plugin");
    assert!(c.commands_applied > 100, "{shim:?}");
    assert!(c.safe_entries >= 1, "{shim:?}");
    assert!(c.torques_clamped > 100, "{shim:?}");
    assert!(c.commands_rejected >= 1, "{shim:?}");
    assert_eq!(c.driver_errors, 0, "{shim:?}");
    let _ = std::fs::remove_dir_all(&tmp);
}
