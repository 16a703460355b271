//! Recordings that open as a moving robot: a stepped recording of the default deployment read
//! by an independent MCAP reader (the Python `mcap` package from PyPI, installed here into a
//! venv under the target directory) that validates every message against its channel's JSON
//! Schema and checks the Foxglove channels (`tests/scripts/validate_mcap.py`); and the URDFs
//! in `config/urdf/` against the descriptors and the model crate.

use std::path::{Path, PathBuf};
use std::process::Command;
use tandem_recorder::viz::{BodyKind, Scene};
use tandem_tests::{json, tandem, unique_name};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn urdf_path(name: &str) -> PathBuf {
    root().join("config/urdf").join(name)
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{cmd:?} failed ({}):\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// A Python with `mcap` and `jsonschema`: a venv under the target directory, made (and
/// installed from PyPI) the first time. Panics with the reason if that is not possible.
fn python() -> PathBuf {
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mcap-venv");
    let py = venv.join("bin/python");
    let ready = || {
        Command::new(&py)
            .args(["-c", "import mcap, jsonschema, zstandard"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if ready() {
        return py;
    }
    let made = run(Command::new("python3").arg("-m").arg("venv").arg(&venv)).and_then(|()| {
        run(Command::new(&py).args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "mcap",
            "jsonschema",
        ]))
    });
    if let Err(e) = made {
        panic!(
            "cannot install the independent MCAP reader (python3 -m venv {}; pip install mcap \
             jsonschema; PyPI must be reachable): {e}",
            venv.display()
        );
    }
    assert!(
        ready(),
        "the venv at {} lacks mcap/jsonschema",
        venv.display()
    );
    py
}

#[test]
fn a_recording_opens_in_an_independent_reader_as_a_moving_robot() {
    let _busy = crate::busy();
    let py = python();
    let dir = std::env::temp_dir().join(format!("tandem-viz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let f = file.display().to_string();
    let name = unique_name("viz");
    let out = tandem(&[
        "up",
        "--clock",
        "stepped",
        "--duration",
        "12",
        "--json",
        "--name",
        &name,
        "--record",
        &f,
    ]);
    let r = json(&out);
    assert!(out.status.success(), "tandem up --record failed: {r:#}");

    let script = root().join("tests/scripts/validate_mcap.py");
    let mut cmd = Command::new(&py);
    cmd.arg(&script).arg(&file);
    for frame in [
        "platform_link",
        "wheel_fl_link",
        "gen3_tool_frame",
        "door_link",
        "phantom_tip",
        "pantograph_handle",
    ] {
        cmd.args(["--frame", frame]);
    }
    let out = cmd.output().expect("run validate_mcap.py");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "validate_mcap.py: {}\n{text}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep: serde_json::Value = serde_json::from_str(&text).unwrap();
    let topics = rep["topics"].as_object().unwrap();
    // every tandem channel is there too, and every message was checked
    // (the control channel has no message in a run without requests)
    assert!(topics.len() >= 15 + 3, "{topics:?}");
    assert!(rep["messages"].as_u64().unwrap() > 40_000, "{rep}");
    for (t, v) in topics {
        assert_eq!(v["invalid"], 0, "{t}");
    }
    // 100 Hz per body over 12 s of stamps (and one more of the fixed joints); 12 s because
    // operator 2's first move (the platform's sidestep) starts at 10.8 s
    let tf = topics["/tf"]["messages"].as_u64().unwrap();
    assert!((12 * 395..=12 * 4 * 101).contains(&tf), "/tf: {tf}");
    assert_eq!(topics["/robot_description"]["messages"], 1);
    let frames = rep["frames"].as_object().unwrap();
    assert_eq!(
        frames["gen3_tool_frame"]["parent"],
        "gen3_end_effector_link"
    );
    assert_eq!(frames["platform_link"]["parent"], "mp_y_link");
    // the robot and the devices move: the operators' scripts drive the handles, the arm follows
    let moving = |f: &str| frames[f]["distinct"].as_u64().unwrap() > 10;
    assert!(
        moving("phantom_upper_arm_link"),
        "{}",
        frames["phantom_upper_arm_link"]
    );
    assert!(
        moving("pantograph_left_proximal_link"),
        "{}",
        frames["pantograph_left_proximal_link"]
    );
    assert!(
        [
            "gen3_shoulder_link",
            "gen3_half_arm_1_link",
            "gen3_forearm_link"
        ]
        .iter()
        .any(|f| moving(f)),
        "{frames:?}"
    );

    // /joint_states names every joint the descriptors announce
    let names: Vec<&str> = rep["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let bytes = std::fs::read(&file).unwrap();
    let mut announced = std::collections::BTreeSet::new();
    tandem_recorder::read::scan(
        &bytes,
        |t| tandem_recorder::read::is_topic(t, "descriptor"),
        |_, m| {
            for n in m.value["joint_names"].as_array().unwrap() {
                announced.insert(n.as_str().unwrap().to_owned());
            }
        },
    )
    .unwrap();
    assert_eq!(announced.len(), 11 + 3 + 2, "{announced:?}");
    for n in &announced {
        assert!(
            names.contains(&n.as_str()),
            "{n} not on /joint_states: {names:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn urdfs_load_with_urdf_rs_and_match_the_descriptors_and_the_models() {
    let _busy = crate::busy();
    let joints = |file: &str| -> Vec<urdf_rs::Joint> {
        urdf_rs::read_file(urdf_path(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"))
            .joints
    };
    let origin = |js: &[urdf_rs::Joint], name: &str| -> [f64; 3] {
        *js.iter()
            .find(|j| j.name == name)
            .unwrap_or_else(|| panic!("no joint {name}"))
            .origin
            .xyz
    };
    let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    for (kind, file) in [
        (BodyKind::Wmm, "wmm.urdf"),
        (BodyKind::Door, "door.urdf"),
        (BodyKind::Phantom, "phantom.urdf"),
        (BodyKind::Pantograph, "pantograph.urdf"),
    ] {
        let js = joints(file);
        for n in kind.joints() {
            assert!(js.iter().any(|j| j.name == *n), "{file}: no joint {n}");
        }
        // the compiled-in copy is the file
        assert_eq!(
            kind.urdf(),
            std::fs::read_to_string(urdf_path(file)).unwrap(),
            "{file}"
        );
    }
    urdf_rs::read_file(urdf_path("gen3.urdf")).unwrap();

    // the descriptors' joint names, in their order
    assert_eq!(
        BodyKind::Wmm.descriptor_joints(),
        &tandem_plant::process::JOINT_NAMES[..]
    );
    assert_eq!(
        BodyKind::Phantom.descriptor_joints(),
        &tandem_shim::sim::haptic::phantom_info("p", 1000.0).joint_names[..]
    );
    assert_eq!(
        BodyKind::Pantograph.descriptor_joints(),
        &tandem_shim::sim::haptic::pantograph_info("q", 1000.0).joint_names[..]
    );

    // the model crate's geometry
    let wmm = joints("wmm.urdf");
    let mp = tandem_model::MecanumParams::default();
    for (name, c) in ["wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr"]
        .iter()
        .zip(mp.wheel_centres())
    {
        assert!(close(origin(&wmm, name), [c.x, c.y, c.z]), "{name}");
    }
    assert!(close(
        origin(&wmm, "gen3_mount"),
        [tandem_model::wmm::WMM_ARM_MOUNT_X_M, 0.0, 0.0]
    ));
    let arm = tandem_model::urdf::chain_from_urdf_file::<7>(
        &urdf_path("wmm.urdf"),
        "gen3_base_link",
        "gen3_tool_frame",
    )
    .unwrap();
    let gen3 = tandem_model::gen3_chain();
    for (a, b) in arm.chain.joints.iter().zip(&gen3.joints) {
        assert!((a.origin.rot - b.origin.rot).norm() < 1e-12);
        assert!((a.origin.trans - b.origin.trans).norm() < 1e-12);
    }
    assert!((arm.chain.tool.trans - gen3.tool.trans).norm() < 1e-12);
    for (a, b) in arm.chain.links.iter().zip(&gen3.links) {
        assert!((a.mass - b.mass).abs() < 1e-12 && (a.com - b.com).norm() < 1e-12);
    }
    let ph = tandem_model::PhantomParams::default();
    let p = joints("phantom.urdf");
    assert!(close(origin(&p, "phantom_base"), [0.0, ph.l2, -ph.l1]));
    assert!(close(origin(&p, "phantom_elbow"), [0.0, 0.0, ph.l1]));
    assert!(close(origin(&p, "phantom_tip_joint"), [0.0, 0.0, ph.l2]));
    let pg = tandem_model::PantographParams::default();
    let q = joints("pantograph.urdf");
    assert!(close(origin(&q, "pantograph_right"), [-pg.a5, 0.0, 0.0]));
    assert!(close(
        origin(&q, "pantograph_left_distal"),
        [pg.a1, 0.0, 0.0]
    ));
    assert!(close(
        origin(&q, "pantograph_right_distal"),
        [pg.a4, 0.0, 0.0]
    ));
    assert!(close(
        origin(&q, "pantograph_handle_joint"),
        [pg.a2, 0.0, 0.0]
    ));
    assert!(
        (pg.a2 - pg.a3).abs() < 1e-12,
        "the URDF's distal links are equal"
    );
    // the door as the plant has it
    let door = tandem_plant::config::DoorConfig::default();
    let d = joints("door.urdf");
    assert!(close(
        origin(&d, "door_handle_joint"),
        [door.handle_radius_m, 0.0, door.handle_height_m]
    ));
    assert_eq!(door.width_m, 0.80);
    let (hinge, yaw) = tandem_recorder::viz::DOOR_DEFAULTS;
    assert_eq!(hinge, door.hinge_xy_m);
    assert_eq!(yaw, door.closed_yaw_rad);

    // the composed scene of the default deployment: one robot, every body
    let dep =
        tandem_runtime::DeploymentConfig::load(&root().join("config/door-opening-delay.toml"))
            .unwrap();
    let specs = tandem_recorder::deployment_channels(&dep).unwrap();
    let scene = Scene::of(&dep, &specs).unwrap();
    let kinds: Vec<BodyKind> = scene.bodies.iter().map(|b| b.kind).collect();
    assert_eq!(
        kinds,
        [
            BodyKind::Wmm,
            BodyKind::Door,
            BodyKind::Phantom,
            BodyKind::Pantograph
        ]
    );
    let robot = urdf_rs::read_from_string(&scene.urdf).unwrap();
    let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for l in [
        "world",
        "gen3_tool_frame",
        "door_link",
        "phantom_tip",
        "pantograph_handle",
    ] {
        assert!(links.contains(&l), "{l}: {links:?}");
    }
}
