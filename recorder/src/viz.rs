//! The scene a visualiser draws from a recording: one URDF of the deployment's robots (the WMM,
//! its door, the haptic devices) and, per recorded sample, the transforms of their joints
//! (what `robot_state_publisher` does in ROS), made on the writer thread, never in a cycle.
//!
//! The URDFs are `config/urdf/{wmm,door,phantom,pantograph}.urdf`, compiled in. [`Scene::of`]
//! places every body of a deployment under one `world` link (the WMM and its door where the
//! plant has them, the devices side by side at an operator desk) and composes one robot
//! description; [`Viz`] turns the plant's and the devices' samples into joint values and
//! transforms, at most every [`VIZ_PERIOD_NS`] per body. A model that appears more than once
//! (seed 001's three Phantoms) gets its links and joints prefixed `<instance>/`.

use crate::channels::{ChannelSpec, Entry, Payload};
use crate::viz_msgs::{self, Topic};
use nalgebra::{Matrix3, Rotation3, Unit, Vector2, Vector3};
use std::collections::BTreeMap;
use tandem_ipc::{DeploymentName, ServiceNames};
use tandem_model::{Frame, Pantograph};
use tandem_runtime::DeploymentConfig;

/// Shortest interval between two derived messages of one body, ns (100 Hz: enough to watch,
/// a tenth of the 1 kHz samples' volume).
pub const VIZ_PERIOD_NS: u64 = 10_000_000;

/// The WMM's URDF (platform + Gen3).
pub const WMM_URDF: &str = include_str!("../../config/urdf/wmm.urdf");
/// The door's URDF.
pub const DOOR_URDF: &str = include_str!("../../config/urdf/door.urdf");
/// The Phantom Premium 1.5A's URDF.
pub const PHANTOM_URDF: &str = include_str!("../../config/urdf/phantom.urdf");
/// The Quanser 2-DOF pantograph's URDF.
pub const PANTOGRAPH_URDF: &str = include_str!("../../config/urdf/pantograph.urdf");

/// sim-plant's door defaults (`hinge_xy_m`, `closed_yaw_rad`), used where `[plant.door]` does
/// not set them (a test holds them to sim-plant's).
pub const DOOR_DEFAULTS: ([f64; 2], f64) = ([1.15, 0.33], -core::f64::consts::FRAC_PI_2);

/// The frame every body hangs from.
pub const WORLD: &str = "world";

/// What a body of the scene is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// Mecanum platform + Gen3, from the plant state (`base_pose`, wheels, arm).
    Wmm,
    /// The door, from the plant's ground truth (`door_angle`).
    Door,
    /// Phantom Premium 1.5A, from its device state.
    Phantom,
    /// Quanser 2-DOF pantograph, from its device state.
    Pantograph,
}

/// The base pose (`mp_x`, `mp_y`, `mp_yaw`), then the plant's inputs as its descriptor names
/// them (one list, in the model crate).
const WMM_JOINTS: [&str; 14] = wmm_joints();

const fn wmm_joints() -> [&'static str; 14] {
    let inputs = tandem_model::wmm::layout::V_JOINT_NAMES;
    let mut a = [
        "mp_x", "mp_y", "mp_yaw", "", "", "", "", "", "", "", "", "", "", "",
    ];
    let mut i = 0;
    while i < inputs.len() {
        a[3 + i] = inputs[i];
        i += 1;
    }
    a
}
const PHANTOM_JOINTS: [&str; 3] = ["phantom_base", "phantom_shoulder", "phantom_elbow"];
const PANTOGRAPH_JOINTS: [&str; 4] = [
    "pantograph_left",
    "pantograph_right",
    "pantograph_left_distal",
    "pantograph_right_distal",
];

impl BodyKind {
    /// The body's URDF text.
    pub fn urdf(self) -> &'static str {
        match self {
            BodyKind::Wmm => WMM_URDF,
            BodyKind::Door => DOOR_URDF,
            BodyKind::Phantom => PHANTOM_URDF,
            BodyKind::Pantograph => PANTOGRAPH_URDF,
        }
    }

    /// Every moving joint of the URDF, in the order of [`Viz`]'s joint values.
    pub fn joints(self) -> &'static [&'static str] {
        match self {
            BodyKind::Wmm => &WMM_JOINTS,
            BodyKind::Door => &["door_hinge"],
            BodyKind::Phantom => &PHANTOM_JOINTS,
            BodyKind::Pantograph => &PANTOGRAPH_JOINTS,
        }
    }

    /// The joints the body's `DeviceDescriptor` announces, in its order (the WMM's base pose
    /// and the pantograph's passive joints are not inputs; the door has no descriptor).
    pub fn descriptor_joints(self) -> &'static [&'static str] {
        match self {
            BodyKind::Wmm => &WMM_JOINTS[3..],
            BodyKind::Door => &[],
            BodyKind::Phantom => &PHANTOM_JOINTS,
            BodyKind::Pantograph => &PANTOGRAPH_JOINTS[..2],
        }
    }

    /// The URDF's root link.
    pub fn root(self) -> &'static str {
        match self {
            BodyKind::Wmm => WORLD,
            BodyKind::Door => "door_frame",
            BodyKind::Phantom => "phantom_base_link",
            BodyKind::Pantograph => "pantograph_base_link",
        }
    }

    fn of_device(model: &str) -> Option<Self> {
        match model {
            "phantom" => Some(BodyKind::Phantom),
            "quanser" | "pantograph" => Some(BodyKind::Pantograph),
            _ => None,
        }
    }
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Fixed,
    Revolute,
    Prismatic,
}

/// One joint of the composed scene: the transform parent link → child link at value `q` is
/// `origin · motion(axis, q)`.
#[derive(Debug, Clone)]
pub struct SceneJoint {
    pub name: String,
    pub parent: String,
    pub child: String,
    origin: Frame,
    axis: Vector3<f64>,
    motion: Motion,
}

impl SceneJoint {
    /// Parent → child at joint value `q` (rad or m; ignored for a fixed joint).
    pub fn transform(&self, q: f64) -> Frame {
        let m = match self.motion {
            Motion::Fixed => Frame::identity(),
            Motion::Revolute => Frame {
                rot: Rotation3::from_axis_angle(&Unit::new_normalize(self.axis), q).into_inner(),
                trans: Vector3::zeros(),
            },
            Motion::Prismatic => Frame {
                rot: Matrix3::identity(),
                trans: self.axis.normalize() * q,
            },
        };
        self.origin.compose(&m)
    }

    /// Whether the joint is fixed (its transform is published once per file).
    pub fn is_fixed(&self) -> bool {
        self.motion == Motion::Fixed
    }
}

/// Where a body's values come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    State,
    Truth,
}

/// One body of the scene.
#[derive(Debug, Clone)]
pub struct Body {
    pub kind: BodyKind,
    /// The `[[device]]` or `[[plant]]` name it stands for.
    pub instance: String,
    /// Its moving joints' indices in [`Scene::joints`], in [`BodyKind::joints`] order.
    joints: Vec<usize>,
    /// The channel (index into the recorder's specs) its values come from.
    channel: u16,
    source: Source,
}

/// A body to compose: where its values come from, where it stands, its name prefix.
struct Part {
    kind: BodyKind,
    instance: String,
    channel: u16,
    source: Source,
    /// Its root link in `world`.
    at: Frame,
    /// −1 flips its moving joints' axes (a door opening clockwise).
    axis_sign: f64,
    prefix: String,
}

/// The deployment's robots as one URDF and its joints.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// The composed URDF (one robot, root `world`), published on `/robot_description`.
    pub urdf: String,
    /// Every joint of [`Self::urdf`].
    pub joints: Vec<SceneJoint>,
    pub bodies: Vec<Body>,
}

/// Why the scene could not be made (a URDF that does not parse or lacks a named joint).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError(pub String);

impl core::fmt::Display for SceneError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SceneError {}

/// Where devices stand: an operator desk 1.2 m behind the world origin, 0.8 m above the floor
/// (world z = 0.4), one every 0.5 m along y.
fn device_placement(i: usize, kind: BodyKind) -> Frame {
    let y = 0.5 - 0.5 * i as f64;
    // the Phantom's model frame is y up: turn it z up, its workspace facing +x
    let rpy = match kind {
        BodyKind::Phantom => [
            core::f64::consts::FRAC_PI_2,
            0.0,
            core::f64::consts::FRAC_PI_2,
        ],
        _ => [0.0, 0.0, 0.0],
    };
    Frame::from_xyz_rpy([-1.2, y, 0.4], rpy)
}

fn table_f64(t: &toml::Table, key: &str) -> Option<f64> {
    t.get(key)
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
}

/// The door's placement and hinge sign from `[plant.door]` (sim-plant's defaults otherwise:
/// [`DOOR_DEFAULTS`], opening sign +1). `None` if the door is disabled.
fn door_placement(params: &toml::Table) -> Option<(Frame, f64)> {
    let empty = toml::Table::new();
    let d = params
        .get("door")
        .and_then(|v| v.as_table())
        .unwrap_or(&empty);
    if d.get("enabled").and_then(|v| v.as_bool()) == Some(false) {
        return None;
    }
    let hinge = d
        .get("hinge_xy_m")
        .and_then(|v| v.as_array())
        .map(|a| {
            let f = |i: usize| {
                a.get(i)
                    .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            };
            [
                f(0).unwrap_or(DOOR_DEFAULTS.0[0]),
                f(1).unwrap_or(DOOR_DEFAULTS.0[1]),
            ]
        })
        .unwrap_or(DOOR_DEFAULTS.0);
    let yaw = table_f64(d, "closed_yaw_rad").unwrap_or(DOOR_DEFAULTS.1);
    let sign = table_f64(d, "opening_sign").unwrap_or(1.0).signum();
    Some((
        Frame::from_xyz_rpy([hinge[0], hinge[1], 0.0], [0.0, 0.0, yaw]),
        sign,
    ))
}

fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(*r).euler_angles();
    [roll, pitch, yaw]
}

fn pose(f: &Frame) -> urdf_rs::Pose {
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([f.trans.x, f.trans.y, f.trans.z]),
        rpy: urdf_rs::Vec3(rpy_of(&f.rot)),
    }
}

const PLACEMENT: &str = r#"<robot name="p"><link name="a"/><link name="b"/>
<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;

/// Adds body `kind`'s URDF to `robot`, names prefixed with `prefix`, its root placed at
/// `placement` in `world` (the WMM's own `world` is the scene's). `axis_sign` flips every
/// moving joint's axis (the door's opening sign).
fn add_body(
    robot: &mut urdf_rs::Robot,
    kind: BodyKind,
    prefix: &str,
    placement: &Frame,
    axis_sign: f64,
) -> Result<(), SceneError> {
    let mut r = urdf_rs::read_from_string(kind.urdf())
        .map_err(|e| SceneError(format!("{kind:?} URDF: {e}")))?;
    let name = |n: &str| {
        if n == WORLD {
            n.to_owned()
        } else {
            format!("{prefix}{n}")
        }
    };
    let colours: BTreeMap<String, Option<urdf_rs::Color>> = r
        .materials
        .iter()
        .map(|m| (m.name.clone(), m.color.clone()))
        .collect();
    for l in &mut r.links {
        l.name = name(&l.name);
        for v in &mut l.visual {
            // inline the robot-level colour: material names of different files may clash
            if let Some(m) = v.material.as_mut() {
                if m.color.is_none() {
                    m.color = colours.get(&m.name).cloned().flatten();
                }
                m.name = format!("{}/{}", r.name, m.name);
            }
        }
    }
    for j in &mut r.joints {
        j.name = name(&j.name);
        j.parent.link = name(&j.parent.link);
        j.child.link = name(&j.child.link);
        if j.joint_type != urdf_rs::JointType::Fixed {
            for a in j.axis.xyz.iter_mut() {
                *a *= axis_sign;
            }
        }
    }
    if kind.root() != WORLD {
        // urdf-rs has no constructor for a joint: read a fixed one and fill it in
        let mut j = urdf_rs::read_from_string(PLACEMENT)
            .map_err(|e| SceneError(format!("placement joint: {e}")))?
            .joints
            .remove(0);
        j.name = format!("{prefix}{}_placement", kind.root());
        j.origin = pose(placement);
        j.parent.link = WORLD.into();
        j.child.link = name(kind.root());
        robot.joints.push(j);
    }
    robot
        .links
        .extend(r.links.into_iter().filter(|l| l.name != WORLD));
    robot.joints.extend(r.joints);
    Ok(())
}

impl Scene {
    /// The scene of `dep`: its `wmm` plants (with their door) and its `phantom` / `quanser`
    /// devices; `specs` are the recorder's channels (index = channel id). Other plants and
    /// devices are left out.
    pub fn of(dep: &DeploymentConfig, specs: &[ChannelSpec]) -> Result<Self, SceneError> {
        let names = DeploymentName::new(&dep.name)
            .map(ServiceNames::new)
            .map_err(|e| SceneError(format!("{e:?}")))?;
        let channel = |topic: Option<String>| -> Option<u16> {
            let t = topic?;
            specs
                .iter()
                .position(|s| s.topic == t)
                .and_then(|i| u16::try_from(i).ok())
        };
        let svc = |r: Result<iceoryx2::prelude::ServiceName, tandem_ipc::NameError>| {
            r.ok().map(|s| s.as_str().to_owned())
        };
        let part = |kind, instance: &str, channel, source, at, axis_sign| Part {
            kind,
            instance: instance.to_owned(),
            channel,
            source,
            at,
            axis_sign,
            prefix: String::new(),
        };
        let mut parts = Vec::new();
        for p in dep.plants.iter().filter(|p| p.model == "wmm") {
            if let Some(ch) = channel(svc(names.plant_state(&p.name))) {
                let at = Frame::identity();
                parts.push(part(BodyKind::Wmm, &p.name, ch, Source::State, at, 1.0));
            }
            if let (Some(ch), Some((at, sign))) = (
                channel(svc(names.plant_truth(&p.name))),
                door_placement(&p.params),
            ) {
                parts.push(part(BodyKind::Door, &p.name, ch, Source::Truth, at, sign));
            }
        }
        let mut desk = 0;
        for d in &dep.devices {
            let Some(kind) = BodyKind::of_device(&d.model) else {
                continue;
            };
            if let Some(ch) = channel(svc(names.device_state(&d.name))) {
                let at = device_placement(desk, kind);
                parts.push(part(kind, &d.name, ch, Source::State, at, 1.0));
                desk += 1;
            }
        }
        let kinds: Vec<BodyKind> = parts.iter().map(|p| p.kind).collect();
        for p in &mut parts {
            if kinds.iter().filter(|k| **k == p.kind).count() > 1 {
                p.prefix = format!("{}/", p.instance);
            }
        }
        Self::compose(&parts)
    }

    /// A scene of the given bodies.
    fn compose(parts: &[Part]) -> Result<Self, SceneError> {
        let mut robot = urdf_rs::Robot {
            name: "tandem".into(),
            version: None,
            links: vec![urdf_rs::Link {
                name: WORLD.into(),
                inertial: Default::default(),
                visual: Vec::new(),
                collision: Vec::new(),
            }],
            joints: Vec::new(),
            materials: Vec::new(),
        };
        for p in parts {
            add_body(&mut robot, p.kind, &p.prefix, &p.at, p.axis_sign)?;
        }
        let urdf = urdf_rs::write_to_string(&robot)
            .map_err(|e| SceneError(format!("writing the scene URDF: {e}")))?;
        let joints: Vec<SceneJoint> = robot
            .joints
            .iter()
            .map(|j| SceneJoint {
                name: j.name.clone(),
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: Frame::from_xyz_rpy(*j.origin.xyz, *j.origin.rpy),
                axis: Vector3::from(*j.axis.xyz),
                motion: match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        Motion::Revolute
                    }
                    urdf_rs::JointType::Prismatic => Motion::Prismatic,
                    _ => Motion::Fixed,
                },
            })
            .collect();
        let mut bodies = Vec::new();
        for p in parts {
            let idx = p
                .kind
                .joints()
                .iter()
                .map(|n| {
                    let full = format!("{}{n}", p.prefix);
                    joints.iter().position(|j| j.name == full).ok_or_else(|| {
                        SceneError(format!("{:?} URDF has no joint {full:?}", p.kind))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            bodies.push(Body {
                kind: p.kind,
                instance: p.instance.clone(),
                joints: idx,
                channel: p.channel,
                source: p.source,
            });
        }
        Ok(Self {
            urdf,
            joints,
            bodies,
        })
    }

    /// A scene of one body of `kind` at the origin, fed from channel 0 (tests, tools).
    pub fn single(kind: BodyKind) -> Result<Self, SceneError> {
        let src = if kind == BodyKind::Door {
            Source::Truth
        } else {
            Source::State
        };
        Self::compose(&[Part {
            kind,
            instance: "x".into(),
            channel: 0,
            source: src,
            at: Frame::identity(),
            axis_sign: 1.0,
            prefix: String::new(),
        }])
    }

    /// The pose of link `link` in `world` for the body joint values `values` (one slice per
    /// body, [`BodyKind::joints`] order); `None` if the link is not in the scene.
    pub fn link_pose(&self, link: &str, values: &[&[f64]]) -> Option<Frame> {
        let mut f = Frame::identity();
        let mut cur = link.to_owned();
        while cur != WORLD {
            let (ji, j) = self
                .joints
                .iter()
                .enumerate()
                .find(|(_, j)| j.child == cur)?;
            let q = self
                .bodies
                .iter()
                .zip(values)
                .find_map(|(b, v)| b.joints.iter().position(|&k| k == ji).map(|i| v[i]))
                .unwrap_or(0.0);
            f = j.transform(q).compose(&f);
            cur = j.parent.clone();
        }
        Some(f)
    }
}

/// Joint values of `kind` from a sample, in [`BodyKind::joints`] order (URDF angles: the
/// Phantom's elbow is `q3 − q2`, the pantograph's passive joints are solved from its closure).
/// Velocities where the sample has them (NaN elsewhere). False if the sample does not fit.
pub fn joint_values(kind: BodyKind, p: &Payload, q: &mut [f64], qd: &mut [f64]) -> bool {
    qd.iter_mut().for_each(|v| *v = f64::NAN);
    match (kind, p) {
        (BodyKind::Wmm, Payload::State(s)) if s.count as usize >= 11 => {
            q[..3].copy_from_slice(&s.base_pose);
            q[3..14].copy_from_slice(&s.q[..11]);
            qd[3..14].copy_from_slice(&s.qd[..11]);
            true
        }
        (BodyKind::Door, Payload::Truth(t)) => {
            q[0] = t.door_angle;
            true
        }
        (BodyKind::Phantom, Payload::State(s)) if s.count >= 3 => {
            q[..3].copy_from_slice(&s.q[..3]);
            q[2] = s.q[2] - s.q[1];
            qd[..3].copy_from_slice(&s.qd[..3]);
            qd[2] = s.qd[2] - s.qd[1];
            true
        }
        (BodyKind::Pantograph, Payload::State(s)) if s.count >= 2 => {
            let th = Vector2::new(s.q[0], s.q[1]);
            let Ok(k) = Pantograph::default().kinematics(&th) else {
                return false;
            };
            let angle = |v: Vector2<f64>| v.y.atan2(v.x);
            q[0] = th[0];
            q[1] = th[1];
            q[2] = angle(k.p3 - k.p2) - th[0];
            q[3] = angle(k.p3 - k.p4) - th[1];
            qd[..2].copy_from_slice(&s.qd[..2]);
            true
        }
        _ => false,
    }
}

struct BodyState {
    last_ns: Option<u64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

/// The writer thread's part: turns entries into derived messages (`/tf`, `/joint_states`) and
/// opens every file with `/robot_description` and the fixed joints' transforms.
pub struct Viz {
    scene: Scene,
    /// Body index per channel.
    routes: Vec<Option<usize>>,
    state: Vec<BodyState>,
    buf: String,
    frames: Vec<(usize, Frame)>,
}

impl Viz {
    /// The derived channels of `scene` for a recorder with `channels` channels.
    pub fn new(scene: Scene, channels: usize) -> Self {
        let mut routes = vec![None; channels];
        for (i, b) in scene.bodies.iter().enumerate() {
            if let Some(r) = routes.get_mut(b.channel as usize) {
                *r = Some(i);
            }
        }
        let state = scene
            .bodies
            .iter()
            .map(|b| BodyState {
                last_ns: None,
                q: vec![0.0; b.joints.len()],
                qd: vec![0.0; b.joints.len()],
            })
            .collect();
        Self {
            scene,
            routes,
            state,
            buf: String::with_capacity(8192),
            frames: Vec::with_capacity(32),
        }
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Whether there is anything to draw.
    pub fn is_empty(&self) -> bool {
        self.scene.bodies.is_empty()
    }

    /// The first messages of a file, stamped `stamp_ns`: the robot description and the fixed
    /// joints' transforms. Each goes to `emit(topic, log_time, json)`.
    pub fn start(&mut self, stamp_ns: u64, mut emit: impl FnMut(Topic, u64, &str)) {
        if self.is_empty() {
            return;
        }
        viz_msgs::string(&self.scene.urdf, &mut self.buf);
        emit(Topic::RobotDescription, stamp_ns, &self.buf);
        self.frames.clear();
        for (i, j) in self.scene.joints.iter().enumerate() {
            if j.is_fixed() {
                self.frames.push((i, j.transform(0.0)));
            }
        }
        viz_msgs::frame_transforms(&self.scene.joints, &self.frames, stamp_ns, &mut self.buf);
        emit(Topic::Tf, stamp_ns, &self.buf);
        for s in &mut self.state {
            s.last_ns = None;
        }
    }

    /// The derived messages of entry `e`, if it feeds a body and that body's last ones are
    /// [`VIZ_PERIOD_NS`] old: its joints' transforms and its joint state.
    pub fn derive(&mut self, e: &Entry, mut emit: impl FnMut(Topic, u64, &str)) {
        let Some(Some(bi)) = self.routes.get(e.channel as usize).copied() else {
            return;
        };
        let body = &self.scene.bodies[bi];
        let ok_source = matches!(
            (body.source, &e.payload),
            (Source::State, Payload::State(_)) | (Source::Truth, Payload::Truth(_))
        );
        let stamp = e.payload.header().stamp_ns;
        let st = &mut self.state[bi];
        if !ok_source
            || st
                .last_ns
                .is_some_and(|l| stamp >= l && stamp < l.saturating_add(VIZ_PERIOD_NS))
        {
            return;
        }
        if !joint_values(body.kind, &e.payload, &mut st.q, &mut st.qd)
            || !st.q.iter().all(|v| v.is_finite())
        {
            return;
        }
        st.last_ns = Some(stamp);
        self.frames.clear();
        for (k, &ji) in body.joints.iter().enumerate() {
            self.frames
                .push((ji, self.scene.joints[ji].transform(st.q[k])));
        }
        viz_msgs::frame_transforms(&self.scene.joints, &self.frames, stamp, &mut self.buf);
        emit(Topic::Tf, stamp, &self.buf);
        viz_msgs::joint_state(
            &self.scene.joints,
            &body.joints,
            &st.q,
            &st.qd,
            stamp,
            &mut self.buf,
        );
        emit(Topic::JointStates, stamp, &self.buf);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SVector, Vector3};
    use tandem_model::{q_re0, Phantom, Wmm};

    fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
        (a - b).norm() < tol
    }

    #[test]
    fn every_urdf_loads_and_names_the_descriptors_joints() {
        for kind in [
            BodyKind::Wmm,
            BodyKind::Door,
            BodyKind::Phantom,
            BodyKind::Pantograph,
        ] {
            let r = urdf_rs::read_from_string(kind.urdf()).unwrap();
            let moving: Vec<&str> = r
                .joints
                .iter()
                .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
                .map(|j| j.name.as_str())
                .collect();
            let mut want = kind.joints().to_vec();
            let mut got = moving.clone();
            want.sort();
            got.sort();
            assert_eq!(got, want, "{kind:?}");
            assert!(kind.descriptor_joints().iter().all(|n| moving.contains(n)));
            let scene = Scene::single(kind).unwrap();
            // the composed URDF reads back with every joint
            let back = urdf_rs::read_from_string(&scene.urdf).unwrap();
            assert_eq!(
                back.joints.len(),
                r.joints.len() + usize::from(kind.root() != WORLD)
            );
        }
    }

    /// The transforms published for q_re0 (and a moved base) put the Gen3 tool frame where the
    /// model crate's forward kinematics puts the tool point.
    #[test]
    fn wmm_transforms_match_the_models_forward_kinematics() {
        let scene = Scene::single(BodyKind::Wmm).unwrap();
        let wmm = Wmm::default();
        for (base, arm) in [
            ([0.0, 0.0, 0.0], q_re0()),
            ([0.4, -0.3, 0.7], {
                let mut q = q_re0();
                q[3] = 0.3;
                q[5] = -0.8;
                q[8] = 1.1;
                q
            }),
        ] {
            let mut q = q_re0();
            q.copy_from(&arm);
            q[0] = base[0];
            q[1] = base[1];
            q[2] = base[2];
            let mut v = [0.0; 14];
            v[..3].copy_from_slice(&base);
            v[3..7].copy_from_slice(&[0.1, 0.2, 0.3, 0.4]);
            v[7..].copy_from_slice(&q.as_slice()[3..]);
            let tool = scene.link_pose("gen3_tool_frame", &[&v[..]]).unwrap();
            let want = wmm.ee_position(&q);
            assert!(close(&tool.trans, &want, 1e-9), "{} vs {want}", tool.trans);
        }
        // the arm alone against the model's Gen3 chain, orientation too
        let arm = tandem_model::gen3_chain();
        let qa = SVector::<f64, 7>::from_column_slice(&[0.2, 0.5, -0.3, 1.4, 0.1, -0.6, 0.9]);
        let mut v = [0.0; 14];
        v[7..].copy_from_slice(qa.as_slice());
        let fr = arm.frames(&qa);
        let base = scene.link_pose("gen3_base_link", &[&v[..]]).unwrap();
        let tool = scene.link_pose("gen3_tool_frame", &[&v[..]]).unwrap();
        let rel_pos = base.rot.transpose() * (tool.trans - base.trans);
        let rel_rot = base.rot.transpose() * tool.rot;
        assert!(close(&rel_pos, &fr.tool_pos, 1e-9));
        assert!((rel_rot - fr.tool_rot).norm() < 1e-9);
    }

    #[test]
    fn device_transforms_match_the_models_forward_kinematics() {
        let scene = Scene::single(BodyKind::Phantom).unwrap();
        let ph = Phantom::default();
        for q in [[0.0, 0.0, 0.0], [0.4, 0.7, -0.3], [-0.8, 1.2, 0.6]] {
            let mut s = tandem_ipc::JointState::zeroed();
            s.count = 3;
            s.q[..3].copy_from_slice(&q);
            let (mut v, mut vd) = ([0.0; 3], [0.0; 3]);
            assert!(joint_values(
                BodyKind::Phantom,
                &Payload::State(s),
                &mut v,
                &mut vd
            ));
            let tip = scene.link_pose("phantom_tip", &[&v[..]]).unwrap();
            let want = ph.position(&Vector3::from(q));
            assert!(
                close(&tip.trans, &want, 1e-9),
                "{q:?}: {} vs {want}",
                tip.trans
            );
        }
        let scene = Scene::single(BodyKind::Pantograph).unwrap();
        let pg = Pantograph::default();
        for th in [[0.6, 2.54], [0.9, 2.2], [0.3, 2.9]] {
            let mut s = tandem_ipc::JointState::zeroed();
            s.count = 2;
            s.q[..2].copy_from_slice(&th);
            let (mut v, mut vd) = ([0.0; 4], [0.0; 4]);
            assert!(joint_values(
                BodyKind::Pantograph,
                &Payload::State(s),
                &mut v,
                &mut vd
            ));
            let want = pg.position(&Vector2::from(th)).unwrap();
            let left = scene.link_pose("pantograph_handle", &[&v[..]]).unwrap();
            assert!((left.trans.xy() - want).norm() < 1e-9, "{th:?}");
            // the right distal link's end closes the loop at the same point
            let right = scene
                .link_pose("pantograph_right_distal_link", &[&v[..]])
                .unwrap()
                .apply(&Vector3::new(pg.params.a3, 0.0, 0.0));
            assert!((right.xy() - want).norm() < 1e-9, "{th:?}");
        }
    }

    #[test]
    fn the_door_turns_about_its_hinge() {
        let scene = Scene::single(BodyKind::Door).unwrap();
        let h0 = scene.link_pose("door_handle", &[&[0.0][..]]).unwrap().trans;
        let h1 = scene
            .link_pose("door_handle", &[&[core::f64::consts::FRAC_PI_2][..]])
            .unwrap()
            .trans;
        assert!(close(&h0, &Vector3::new(0.70, 0.0, 0.55), 1e-12));
        assert!(close(&h1, &Vector3::new(0.0, 0.70, 0.55), 1e-12));
    }
}
