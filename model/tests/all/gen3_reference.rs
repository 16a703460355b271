//! Cross-check of the Gen3 chain against an independent implementation
//! (`model/tools/gen3_reference.py`: numpy, Euler–Lagrange with numerical derivatives).

use nalgebra::{SMatrix, SVector};
use serde::Deserialize;
use tandem_model::*;

#[derive(Deserialize)]
struct Case {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tool_position: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    gravity: Vec<f64>,
    tau: Vec<f64>,
}

#[derive(Deserialize)]
struct Reference {
    cases: Vec<Case>,
}

fn v7(x: &[f64]) -> SVector<f64, 7> {
    SVector::from_column_slice(x)
}

#[test]
fn gen3_matches_independent_reference() {
    let text = include_str!("../data/gen3_reference.json");
    let r: Reference = serde_json::from_str(text).unwrap();
    assert!(r.cases.len() >= 5);
    let c = gen3_chain();
    for (n, case) in r.cases.iter().enumerate() {
        let (q, qd, qdd) = (v7(&case.q), v7(&case.qd), v7(&case.qdd));
        let fr = c.frames(&q);
        let p = nalgebra::Vector3::from_column_slice(&case.tool_position);
        assert!(
            (fr.tool_pos - p).amax() < 1e-12,
            "case {n}: tool {} vs {p}",
            fr.tool_pos
        );
        let m_ref = SMatrix::<f64, 7, 7>::from_fn(|i, j| case.mass_matrix[i][j]);
        let m = c.mass_matrix(&fr);
        assert!(
            (m - m_ref).amax() < 1e-10,
            "case {n}: M differs by {}",
            (m - m_ref).amax()
        );
        let g = c.gravity_torque(&fr);
        assert!(
            (g - v7(&case.gravity)).amax() < 1e-9,
            "case {n}: G {g} vs {:?}",
            case.gravity
        );
        let tau = c.rnea(&q, &qd, &qdd, &BaseMotion::default());
        assert!(
            (tau - v7(&case.tau)).amax() < 1e-9,
            "case {n}: tau differs by {}",
            (tau - v7(&case.tau)).amax()
        );
    }
}
