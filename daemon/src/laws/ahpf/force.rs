//! Forces on the object: the internal force (12)–(13), the constraint Jacobian (7) and the
//! contact force estimate (15).

use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use tandem_model::Surface;

/// (13) with (12): `λ_I = 𝓕 F_e`, the internal force along the unit direction `𝓕ᵀ`
/// (`J_oᵀ 𝓕ᵀ = 0`, `𝓕𝓕ᵀ = 1`, so `𝓕 F_e = 𝓕 𝓝 F_e = 𝓕 F_I`).
pub fn internal_force(f_dir: &SMatrix<f64, 6, 1>, f_e: &SVector<f64, 6>) -> f64 {
    f_dir.dot(f_e)
}

/// (7): the constraint Jacobian of the (known, Assumption 3) surface at the tip `x_t`, as a
/// row of the planar pose space `(x, y, θ)`: the unit normal of φ pointing out of the surface
/// (the direction of the surface's force on the tip). Zero in free space.
pub fn constraint_jacobian(surface: &Surface, x_t: &Vector3<f64>) -> Vector3<f64> {
    let n = match *surface {
        Surface::Free => Vector2::zeros(),
        Surface::Flat { n, .. } => -Vector2::new(n[0], n[1]),
        Surface::Cylinder { center, .. } => {
            let v = Vector2::new(x_t.x - center[0], x_t.y - center[1]);
            v / v.norm().max(1e-12)
        }
    };
    Vector3::new(n.x, n.y, 0.0)
}

/// (15): `F_t = ‖J_tᵀ(J_t J_tᵀ)⁻¹ J_t (F_e1 + F_e2 + g_o)‖ J_tᵀ`; returns `λ_t` (the norm; F_t
/// is `λ_t J_tᵀ`, (14)). `g_o = 0` in the horizontal plane. Only the force rows of the flange
/// wrenches enter (J_t has no angle component).
pub fn contact_force_estimate(
    j_t: &Vector3<f64>,
    f_e: &SVector<f64, 6>,
    g_o: &Vector3<f64>,
) -> f64 {
    let jj = j_t.dot(j_t);
    if jj <= 0.0 {
        return 0.0;
    }
    let sum = Vector3::new(f_e[0] + f_e[3], f_e[1] + f_e[4], 0.0) + g_o;
    let proj = j_t * (j_t.dot(&sum) / jj);
    proj.norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_estimate_is_the_normal_part_of_the_flange_forces() {
        let jt = Vector3::new(0.0, -1.0, 0.0);
        let fe = SVector::<f64, 6>::from_column_slice(&[3.0, 7.0, 0.5, -1.0, 8.0, -0.2]);
        assert!((contact_force_estimate(&jt, &fe, &Vector3::zeros()) - 15.0).abs() < 1e-12);
        assert_eq!(
            contact_force_estimate(&Vector3::zeros(), &fe, &Vector3::zeros()),
            0.0
        );
    }

    #[test]
    fn constraint_jacobian_is_unit_and_points_out_of_the_surface() {
        let flat = Surface::paper_flat();
        let j = constraint_jacobian(&flat, &Vector3::zeros());
        assert!((j.norm() - 1.0).abs() < 1e-12 && j.y < 0.0);
        let cyl = Surface::paper_cylinder();
        let j = constraint_jacobian(&cyl, &Vector3::new(0.1, 0.9, 0.0));
        assert!((j.norm() - 1.0).abs() < 1e-12 && j.y < 0.0);
    }
}
