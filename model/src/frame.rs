//! Rigid transforms and the small 3-D helpers the chain algorithms share.

use nalgebra::{Matrix3, Vector3};

/// A rigid transform: `x_parent = rot * x_child + trans` (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation from child to parent coordinates.
    pub rot: Matrix3<f64>,
    /// Origin of the child frame in parent coordinates, m.
    pub trans: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::identity()
    }
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// A transform from URDF-style `xyz` (m) and `rpy` (rad, fixed-axis roll-pitch-yaw:
    /// `R = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self {
            rot: rpy_matrix(rpy),
            trans: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// A pure translation.
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::new(x, y, z),
        }
    }

    /// `self ∘ other`: first `other` (child of `self`'s child), then `self`.
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }

    /// Maps a point given in child coordinates to parent coordinates.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// URDF roll-pitch-yaw to a rotation matrix, `Rz(y) Ry(p) Rx(r)`.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    rot_z(rpy[2]) * rot_y(rpy[1]) * rot_x(rpy[0])
}

/// Elementary rotation about x.
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Elementary rotation about y.
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Elementary rotation about z.
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The cross-product matrix: `skew(a) * b == a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
