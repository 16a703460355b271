//! Builds a [`Chain`] from a URDF (via `urdf-rs`): the actuated joints between a base link and a
//! tip link, fixed joints folded into the neighbouring transforms and inertials.
//!
//! Supported: revolute, continuous and prismatic joints whose axis is the local `+z` (as in
//! Kinova's description); anything else is refused with a message naming the joint.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::chain::{Chain, Friction, Inertial, Joint, JointKind, JointLimits, STANDARD_GRAVITY};
use crate::error::ModelError;
use crate::frame::Frame;

fn pose_frame(p: &urdf_rs::Pose) -> Frame {
    Frame::from_xyz_rpy(*p.xyz, *p.rpy)
}

fn link_inertial(l: &urdf_rs::Link) -> Inertial {
    let i = &l.inertial;
    let f = pose_frame(&i.origin);
    let t = &i.inertia;
    let local = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    Inertial {
        mass: i.mass.value,
        com: f.trans,
        inertia_com: f.rot * local * f.rot.transpose(),
    }
}

/// A chain read from a URDF plus the inertial of everything rigidly attached to its base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrdfChain<const N: usize> {
    /// The chain (gravity `(0, 0, −9.81)`, no friction).
    pub chain: Chain<N>,
    /// Base link (and fixed children before the first actuated joint), base frame.
    pub base_inertial: Inertial,
}

/// Chain from `base_link` to `tip_link`; the tip's pose (through trailing fixed joints) becomes
/// the tool frame. `N` must equal the number of actuated joints on the path.
pub fn chain_from_urdf<const N: usize>(
    robot: &urdf_rs::Robot,
    base_link: &str,
    tip_link: &str,
) -> Result<UrdfChain<N>, ModelError> {
    // Walk from the tip up to the base.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut current = tip_link.to_string();
    while current != base_link {
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == current)
            .ok_or_else(|| {
                ModelError::Urdf(format!(
                    "link '{current}' has no parent joint; '{base_link}' is not an ancestor of '{tip_link}'"
                ))
            })?;
        path.push(j);
        current = j.parent.link.clone();
        if path.len() > robot.joints.len() {
            return Err(ModelError::Urdf("joint graph has a cycle".into()));
        }
    }
    path.reverse();
    let find_link = |name: &str| {
        robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| ModelError::Urdf(format!("link '{name}' is not defined")))
    };
    let actuated = path
        .iter()
        .filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
        .count();
    if actuated != N {
        return Err(ModelError::Urdf(format!(
            "path {base_link} → {tip_link} has {actuated} actuated joints, expected {N}"
        )));
    }
    let mut joints = [Joint::prismatic(Frame::identity()); N];
    let mut links = [Inertial::zero(); N];
    let mut base_inertial = link_inertial(find_link(base_link)?);
    let mut pending = Frame::identity();
    let mut k = 0usize;
    for j in &path {
        let origin = pose_frame(&j.origin);
        let child = link_inertial(find_link(&j.child.link)?);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Some(JointKind::Revolute)
            }
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            _ => {
                return Err(ModelError::Urdf(format!(
                    "joint '{}' has an unsupported type; allowed: revolute, continuous, prismatic, fixed",
                    j.name
                )))
            }
        };
        match kind {
            None => {
                pending = pending.compose(&origin);
                let moved = child.transformed(&pending);
                if k == 0 {
                    base_inertial = base_inertial.combined(&moved);
                } else {
                    links[k - 1] = links[k - 1].combined(&moved);
                }
            }
            Some(kind) => {
                let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                if (axis - Vector3::z()).norm() > 1e-9 {
                    return Err(ModelError::Urdf(format!(
                        "joint '{}' has axis {:?}; only the local +z axis is supported",
                        j.name, *j.axis.xyz
                    )));
                }
                let limits = match j.joint_type {
                    urdf_rs::JointType::Continuous => JointLimits {
                        lower: f64::NEG_INFINITY,
                        upper: f64::INFINITY,
                        velocity: j.limit.velocity,
                        effort: j.limit.effort,
                    },
                    _ => JointLimits {
                        lower: j.limit.lower,
                        upper: j.limit.upper,
                        velocity: j.limit.velocity,
                        effort: j.limit.effort,
                    },
                };
                joints[k] = Joint {
                    kind,
                    origin: pending.compose(&origin),
                    limits,
                };
                links[k] = child;
                pending = Frame::identity();
                k += 1;
            }
        }
    }
    Ok(UrdfChain {
        chain: Chain {
            joints,
            links,
            friction: [Friction::default(); N],
            tool: pending,
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        },
        base_inertial,
    })
}

/// Parses URDF text and builds the chain (see [`chain_from_urdf`]).
pub fn chain_from_urdf_str<const N: usize>(
    text: &str,
    base_link: &str,
    tip_link: &str,
) -> Result<UrdfChain<N>, ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf(e.to_string()))?;
    chain_from_urdf(&robot, base_link, tip_link)
}

/// Reads a URDF file and builds the chain (not for a real-time path: it allocates and does I/O).
pub fn chain_from_urdf_file<const N: usize>(
    path: &Path,
    base_link: &str,
    tip_link: &str,
) -> Result<UrdfChain<N>, ModelError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ModelError::Urdf(format!("{}: {e}", path.display())))?;
    chain_from_urdf_str(&text, base_link, tip_link)
}

/// The Gen3 from `config/urdf/gen3.urdf`-style text: `base_link` → `tool_frame`.
pub fn gen3_from_urdf_str(text: &str) -> Result<UrdfChain<7>, ModelError> {
    chain_from_urdf_str(text, "base_link", "tool_frame")
}
