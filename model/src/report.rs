//! One-shot model summary for the CLI (`tandem model ROBOT --q ...`). Allocates; not for a
//! real-time path.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use serde::Serialize;

use crate::error::ModelError;
use crate::gen3::gen3_chain;
use crate::manip::{
    gradient_from_partials2, gradient_from_partials3, manipulability, manipulability2,
    manipulability_gradient, min_singular_value, min_singular_value2,
};
use crate::pantograph::Pantograph;
use crate::phantom::Phantom;
use crate::wmm::Wmm;

/// Robot names [`model_report`] accepts.
pub const REPORT_ROBOTS: &[&str] = &["wmm", "gen3", "phantom", "quanser"];

/// Kinematic summary at one configuration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelReport {
    /// Robot name.
    pub robot: String,
    /// Configuration used.
    pub q: Vec<f64>,
    /// Tool / handle position, m (wmm, gen3: tool point; phantom: handle; quanser: handle, 2-D).
    pub position: Vec<f64>,
    /// Position Jacobian, row-major (wmm: `J_1re`, 3×11 over `v_re`; gen3 3×7; phantom 3×3;
    /// quanser 2×2).
    pub position_jacobian: Vec<Vec<f64>>,
    /// `H = det(J Jᵀ)` (wmm: of the arm's `J_ma`).
    pub manipulability: f64,
    /// `∇H` over the joints `H` depends on (wmm: the 7 arm joints).
    pub manipulability_gradient: Vec<f64>,
    /// Smallest singular value of the same Jacobian.
    pub sigma_min: f64,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect())
        .collect()
}

fn check(robot: &'static str, q: &[f64], n: usize) -> Result<(), ModelError> {
    if q.len() != n {
        return Err(ModelError::WrongLength {
            robot,
            expected: n,
            got: q.len(),
        });
    }
    if q.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFinite { what: "q" });
    }
    Ok(())
}

/// FK position, position Jacobian, H, ∇H and σ_min of `robot` ∈ [`REPORT_ROBOTS`] at `q`
/// (wmm: `q_re`, 10 values; gen3: 7; phantom: 3; quanser: 2 motor angles).
pub fn model_report(robot: &str, q: &[f64]) -> Result<ModelReport, ModelError> {
    let (position, jac, h, grad, sigma) = match robot {
        "wmm" => {
            check("wmm", q, 10)?;
            let w = Wmm::default();
            let qv = SVector::<f64, 10>::from_column_slice(q);
            let fr = w.arm.frames(&Wmm::q_ma(&qv));
            let jma = w.arm.position_jacobian(&fr);
            (
                w.ee_position(&qv).as_slice().to_vec(),
                rows(&w.j1(&qv)),
                manipulability(&jma),
                manipulability_gradient(&w.arm, &fr).as_slice().to_vec(),
                min_singular_value(&jma),
            )
        }
        "gen3" => {
            check("gen3", q, 7)?;
            let c = gen3_chain();
            let fr = c.frames(&SVector::<f64, 7>::from_column_slice(q));
            let j = c.position_jacobian(&fr);
            (
                fr.tool_pos.as_slice().to_vec(),
                rows(&j),
                manipulability(&j),
                manipulability_gradient(&c, &fr).as_slice().to_vec(),
                min_singular_value(&j),
            )
        }
        "phantom" => {
            check("phantom", q, 3)?;
            let p = Phantom::default();
            let qv = Vector3::from_column_slice(q);
            let j = p.jacobian(&qv);
            let parts: [SMatrix<f64, 3, 3>; 3] =
                std::array::from_fn(|k| p.jacobian_partial(&qv, k));
            (
                p.position(&qv).as_slice().to_vec(),
                rows(&j),
                manipulability(&j),
                gradient_from_partials3(&j, &parts).as_slice().to_vec(),
                min_singular_value(&j),
            )
        }
        "quanser" => {
            check("quanser", q, 2)?;
            let p = Pantograph::default();
            let qv = Vector2::from_column_slice(q);
            let k = p.kinematics(&qv)?;
            let parts = [p.jacobian_partial(&qv, 0)?, p.jacobian_partial(&qv, 1)?];
            (
                k.p3.as_slice().to_vec(),
                rows(&k.jacobian),
                manipulability2(&k.jacobian),
                gradient_from_partials2(&k.jacobian, &parts)
                    .as_slice()
                    .to_vec(),
                min_singular_value2(&k.jacobian),
            )
        }
        other => {
            return Err(ModelError::UnknownRobot {
                name: other.to_string(),
                allowed: REPORT_ROBOTS,
            })
        }
    };
    Ok(ModelReport {
        robot: robot.to_string(),
        q: q.to_vec(),
        position,
        position_jacobian: jac,
        manipulability: h,
        manipulability_gradient: grad,
        sigma_min: sigma,
    })
}
