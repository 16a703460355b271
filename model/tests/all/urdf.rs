//! `config/urdf/gen3.urdf` loaded by the URDF loader equals the built-in Gen3 constants.

use nalgebra::SVector;
use tandem_model::urdf::{chain_from_urdf_str, gen3_from_urdf_str};
use tandem_model::*;

const URDF: &str = include_str!("../../../config/urdf/gen3.urdf");

#[test]
fn loaded_gen3_equals_builtin_chain() {
    let loaded = gen3_from_urdf_str(URDF).unwrap();
    let builtin = gen3_chain();
    let c = &loaded.chain;
    for i in 0..7 {
        let (a, b) = (&c.joints[i], &builtin.joints[i]);
        assert_eq!(a.kind, b.kind, "joint {i}");
        assert!(
            (a.origin.rot - b.origin.rot).amax() < 1e-15,
            "joint {i} rotation"
        );
        assert!(
            (a.origin.trans - b.origin.trans).amax() < 1e-15,
            "joint {i} origin"
        );
        assert_eq!(a.limits, b.limits, "joint {i} limits");
        let (la, lb) = (&c.links[i], &builtin.links[i]);
        assert!((la.mass - lb.mass).abs() < 1e-15, "link {i} mass");
        assert!((la.com - lb.com).amax() < 1e-15, "link {i} com");
        assert!(
            (la.inertia_com - lb.inertia_com).amax() < 1e-15,
            "link {i} inertia"
        );
    }
    assert!((c.tool.rot - builtin.tool.rot).amax() < 1e-15);
    assert!((c.tool.trans - builtin.tool.trans).amax() < 1e-15);
    let base = tandem_model::gen3::gen3_base_inertial();
    assert!((loaded.base_inertial.mass - base.mass).abs() < 1e-15);
    assert!((loaded.base_inertial.com - base.com).amax() < 1e-15);
    // Same FK and dynamics.
    let q = SVector::<f64, 7>::from_column_slice(&[0.3, -0.7, 1.1, 0.4, -2.0, 0.9, 0.2]);
    let (fa, fb) = (c.frames(&q), builtin.frames(&q));
    assert!((fa.tool_pos - fb.tool_pos).amax() < 1e-14);
    assert!((c.mass_matrix(&fa) - builtin.mass_matrix(&fb)).amax() < 1e-14);
}

#[test]
fn limits_are_robots_md() {
    let c = gen3_chain();
    let j2 = c.joints[1].limits;
    assert_eq!(
        (j2.lower, j2.upper, j2.effort, j2.velocity),
        (-2.24, 2.24, 39.0, 1.3963)
    );
    let j1 = c.joints[0].limits;
    assert!(j1.lower.is_infinite() && j1.upper.is_infinite());
    let j7 = c.joints[6].limits;
    assert_eq!((j7.effort, j7.velocity), (9.0, 1.2218));
}

#[test]
fn loader_reports_bad_input() {
    let wrong_n = chain_from_urdf_str::<6>(URDF, "base_link", "tool_frame");
    assert!(
        matches!(wrong_n, Err(ModelError::Urdf(m)) if m.contains("7 actuated joints, expected 6"))
    );
    let no_link = chain_from_urdf_str::<7>(URDF, "base_link", "gripper");
    assert!(matches!(no_link, Err(ModelError::Urdf(m)) if m.contains("gripper")));
    let x_axis = URDF.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"1 0 0\"/>", 1);
    let bad = gen3_from_urdf_str(&x_axis);
    assert!(matches!(bad, Err(ModelError::Urdf(m)) if m.contains("joint_1")));
    assert!(matches!(
        gen3_from_urdf_str("<robot"),
        Err(ModelError::Urdf(_))
    ));
    // Sub-chain: the first three joints, tool at half_arm_2_link's origin.
    let sub = chain_from_urdf_str::<3>(URDF, "base_link", "half_arm_2_link").unwrap();
    assert_eq!(sub.chain.tool, Frame::identity());
}
