//! The derived channels' schemas and JSON messages, in the schemas visualisers know:
//!
//! | topic | schema (`jsonschema`) | what |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | parent → child transform of every joint of the scene |
//! | `/joint_states` | `sensor_msgs/msg/JointState` | ROS 2 field layout: URDF joint names, positions, velocities |
//! | `/robot_description` | `std_msgs/msg/String` | the scene's URDF in `data` (Foxglove's URDF layer reads a `robot_description` topic of this schema) |
//!
//! The schemas are written here after Foxglove's and ROS 2's field names. [`declare`] adds them
//! to any MCAP writer (a recording's file, a flight-recorder dump), so every writer of tandem's
//! files makes the same channels.

use crate::json::num;
use crate::viz::SceneJoint;
use serde_json::{json, Value};
use std::fmt::Write as _;
use tandem_model::Frame;

/// A derived channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    Tf,
    JointStates,
    RobotDescription,
}

impl Topic {
    /// Every derived channel.
    pub const ALL: [Topic; 3] = [Topic::Tf, Topic::JointStates, Topic::RobotDescription];

    /// MCAP topic.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Tf => "/tf",
            Topic::JointStates => "/joint_states",
            Topic::RobotDescription => "/robot_description",
        }
    }

    /// MCAP schema name (the well-known type a visualiser recognises).
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Tf => "foxglove.FrameTransforms",
            Topic::JointStates => "sensor_msgs/msg/JointState",
            Topic::RobotDescription => "std_msgs/msg/String",
        }
    }

    /// JSON Schema of the channel's messages.
    pub fn schema(self) -> Value {
        match self {
            Topic::Tf => tf_schema(),
            Topic::JointStates => joint_state_schema(),
            Topic::RobotDescription => json!({
                "title": "std_msgs/msg/String",
                "type": "object",
                "properties": {"data": {"type": "string"}},
                "required": ["data"],
            }),
        }
    }
}

fn xyz(names: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = names
        .iter()
        .map(|n| ((*n).to_owned(), json!({"type": "number"})))
        .collect();
    json!({"type": "object", "properties": props, "required": names})
}

fn tf_schema() -> Value {
    json!({
        "title": "foxglove.FrameTransforms",
        "description": "Transforms between reference frames (one per joint of the scene)",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "type": "object",
                    "properties": {
                        "timestamp": time_schema("nsec"),
                        "parent_frame_id": {"type": "string"},
                        "child_frame_id": {"type": "string"},
                        "translation": xyz(&["x", "y", "z"]),
                        "rotation": xyz(&["x", "y", "z", "w"]),
                    },
                    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
                },
            },
        },
        "required": ["transforms"],
    })
}

/// A time as seconds and nanoseconds; `nanos` names the second field (foxglove `nsec`, ROS 2
/// `nanosec`).
fn time_schema(nanos: &str) -> Value {
    let mut properties = serde_json::Map::new();
    properties.insert("sec".into(), json!({"type": "integer", "minimum": 0}));
    properties.insert(
        nanos.into(),
        json!({"type": "integer", "minimum": 0, "maximum": 999_999_999}),
    );
    json!({"type": "object", "properties": properties, "required": ["sec", nanos]})
}

fn joint_state_schema() -> Value {
    let numbers = json!({"type": "array", "items": {"type": ["number", "null"]}});
    json!({
        "title": "sensor_msgs/msg/JointState",
        "description": "ROS 2 sensor_msgs/JointState as JSON (null: not measured)",
        "type": "object",
        "properties": {
            "header": {
                "type": "object",
                "properties": {
                    "stamp": time_schema("nanosec"),
                    "frame_id": {"type": "string"},
                },
                "required": ["stamp", "frame_id"],
            },
            "name": {"type": "array", "items": {"type": "string"}},
            "position": {"type": "array", "items": {"type": "number"}},
            "velocity": numbers,
            "effort": numbers,
        },
        "required": ["header", "name", "position", "velocity", "effort"],
    })
}

/// Channel ids of the derived channels in one MCAP file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VizChannels {
    pub tf: u16,
    pub joint_states: u16,
    pub robot_description: u16,
}

impl VizChannels {
    /// The id of `t`.
    pub fn id(&self, t: Topic) -> u16 {
        match t {
            Topic::Tf => self.tf,
            Topic::JointStates => self.joint_states,
            Topic::RobotDescription => self.robot_description,
        }
    }
}

/// Adds the derived schemas and channels (JSON messages) to `w`.
pub fn declare<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
) -> Result<VizChannels, mcap::McapError> {
    let mut ids = [0u16; 3];
    for (id, t) in ids.iter_mut().zip(Topic::ALL) {
        let schema = t.schema().to_string();
        let sid = w.add_schema(t.schema_name(), "jsonschema", schema.as_bytes())?;
        *id = w.add_channel(sid, t.name(), "json", &Default::default())?;
    }
    Ok(VizChannels {
        tf: ids[0],
        joint_states: ids[1],
        robot_description: ids[2],
    })
}

fn stamp(s: &mut String, ns: u64, nsec_key: &str) {
    let _ = write!(
        s,
        "{{\"sec\":{},\"{nsec_key}\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
}

fn quoted(s: &mut String, text: &str) {
    // frame and joint names are `[A-Za-z0-9_/-]`; escape anyway
    s.push_str(&Value::String(text.to_owned()).to_string());
}

/// `{"data": text}` into `out` (cleared first).
pub fn string(text: &str, out: &mut String) {
    out.clear();
    out.push_str("{\"data\":");
    quoted(out, text);
    out.push('}');
}

/// A `foxglove.FrameTransforms` of `frames` (joint index into `joints`, parent → child) stamped
/// `ns`, into `out` (cleared first).
pub fn frame_transforms(
    joints: &[SceneJoint],
    frames: &[(usize, Frame)],
    ns: u64,
    out: &mut String,
) {
    out.clear();
    out.push_str("{\"transforms\":[");
    for (i, (ji, f)) in frames.iter().enumerate() {
        let j = &joints[*ji];
        if i > 0 {
            out.push(',');
        }
        out.push_str("{\"timestamp\":");
        stamp(out, ns, "nsec");
        out.push_str(",\"parent_frame_id\":");
        quoted(out, &j.parent);
        out.push_str(",\"child_frame_id\":");
        quoted(out, &j.child);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(f.rot),
        );
        let t = f.trans;
        out.push_str(",\"translation\":{");
        for (k, (n, v)) in [("x", t.x), ("y", t.y), ("z", t.z)].iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            let _ = write!(out, "\"{n}\":");
            num(out, *v);
        }
        out.push_str("},\"rotation\":{");
        for (k, (n, v)) in [("x", q.i), ("y", q.j), ("z", q.k), ("w", q.w)]
            .iter()
            .enumerate()
        {
            if k > 0 {
                out.push(',');
            }
            let _ = write!(out, "\"{n}\":");
            num(out, *v);
        }
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// A `sensor_msgs/msg/JointState` of the joints `which` (indices into `joints`) at `q`, `qd`
/// (NaN: `null`), stamped `ns`, into `out` (cleared first).
pub fn joint_state(
    joints: &[SceneJoint],
    which: &[usize],
    q: &[f64],
    qd: &[f64],
    ns: u64,
    out: &mut String,
) {
    out.clear();
    out.push_str("{\"header\":{\"stamp\":");
    stamp(out, ns, "nanosec");
    out.push_str(",\"frame_id\":\"\"},\"name\":[");
    for (i, &ji) in which.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        quoted(out, &joints[ji].name);
    }
    for (key, v) in [("position", q), ("velocity", qd)] {
        let _ = write!(out, "],\"{key}\":[");
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            num(out, *x);
        }
    }
    out.push_str("],\"effort\":[]}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viz::{BodyKind, Scene};

    #[test]
    fn messages_are_json_of_their_schema_shape() {
        let scene = Scene::single(BodyKind::Door).unwrap();
        let f = scene.joints[0].transform(0.3);
        let mut s = String::new();
        frame_transforms(&scene.joints, &[(0, f)], 1_500_000_001, &mut s);
        let v: Value = serde_json::from_str(&s).unwrap();
        let t = &v["transforms"][0];
        assert_eq!(t["timestamp"]["sec"], 1);
        assert_eq!(t["timestamp"]["nsec"], 500_000_001);
        assert_eq!(t["parent_frame_id"], scene.joints[0].parent.as_str());
        let r = &t["rotation"];
        let n: f64 = ["x", "y", "z", "w"]
            .iter()
            .map(|k| r[k].as_f64().unwrap().powi(2))
            .sum();
        assert!((n - 1.0).abs() < 1e-12);
        joint_state(&scene.joints, &[0], &[0.3], &[f64::NAN], 7, &mut s);
        let v: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["name"][0], scene.joints[0].name.as_str());
        assert!(v["velocity"][0].is_null());
        string("<robot/>", &mut s);
        let v: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["data"], "<robot/>");
        for t in Topic::ALL {
            assert_eq!(t.schema()["type"], "object");
        }
    }
}
