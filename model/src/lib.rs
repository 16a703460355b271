//! tandem-model: kinematics and dynamics of the WMM (mecanum platform + Kinova Gen3) and of the
//! two haptic devices (Phantom Premium 1.5A, Quanser 2-DOF pantograph), in the notation of the
//! spec paper (Xing et al., seed 000). Every equation carries its number: `grep "(8)"`.
//!
//! All hot-path functions use fixed-size nalgebra types (f64) and never allocate (proved by
//! `tests/no_alloc.rs`). Errors are [`ModelError`] values; nothing panics on input.
//!
//! # For the controller laws
//! * WMM ([`Wmm`], coordinates `q_re ∈ R¹⁰`, `v_re ∈ R¹¹`): [`Wmm::terms`] (all of the
//!   following from one FK pass, [`WmmTerms`]), [`Wmm::j1`] (eq. (8)),
//!   [`Wmm::j2`] (eq. (9)), [`Wmm::j1_dot_v`], [`Wmm::j_ma`], [`Wmm::mass_matrix`],
//!   [`Wmm::coriolis_matrix`], [`Wmm::gravity`], [`Wmm::input_matrix`] (all eq. (11)),
//!   [`Wmm::regressor`] / [`Wmm::parameters`] (eq. (16)).
//! * Pseudoinverses and projectors: [`weighted_pinv`], [`damped_pinv`] (eq. (36)), [`pinv()`],
//!   [`null_projector`], [`singularity_damping`] (eq. (37)).
//! * Manipulability: [`manipulability`] (H), [`manipulability_gradient`] (eq. (35)),
//!   [`min_singular_value`] (σ_ma of (37)).
//! * Devices: [`Phantom`] and [`Pantograph`] — FK, `J`, `J̇`, `M`, `C`, `G`, `regressor`
//!   (eq. (14)); [`ImpedanceRegressor`] for the human/environment terms of (6) and (12);
//!   [`HumanImpedance`] (eq. (1)), [`EnvironmentImpedance`] (eq. (7)).
//!
//! # For the plant simulator
//! [`Wmm::forward_dynamics`] (torques on all 11 inputs), [`Wmm::forward_dynamics_prescribed_wheels`]
//! (velocity-controlled base), [`Phantom::forward_dynamics`], [`Pantograph::forward_dynamics`],
//! [`Chain::forward_dynamics`].
//!
//! # Generic pieces
//! [`Chain`]: a const-generic serial chain (FK, Jacobians, `J̇`, `∂J/∂q`, moving-base RNEA, CRBA,
//! Coriolis matrix with `Ṁ − 2C` skew, gravity, forward dynamics, Slotine–Li regressor);
//! [`gen3_chain`] (built-in constants) and [`urdf::gen3_from_urdf_str`] (from
//! `config/urdf/gen3.urdf`) build the Gen3. [`model_report`] serves `tandem model`.

pub mod chain;
pub mod dual_arm;
pub mod error;
pub mod frame;
pub mod gen3;
pub mod impedance;
pub mod lagrange;
pub mod manip;
pub mod mecanum;
pub mod pantograph;
pub mod phantom;
pub mod pinv;
pub mod planar;
pub mod regressor;
pub mod report;
pub mod telerehab;
pub mod urdf;
pub mod wmm;

pub use chain::{
    coulomb_sign, BaseMotion, Chain, ChainFrames, Friction, Inertial, Joint, JointKind,
    JointLimits, STANDARD_GRAVITY,
};
pub use dual_arm::{DualArm, Surface};
pub use error::ModelError;
pub use frame::Frame;
pub use gen3::{gen3_chain, gen3_dh_flange, GEN3_ARMATURE_KG_M2, GEN3_DOF, GEN3_PARAMS};
pub use impedance::{EnvironmentImpedance, HumanImpedance};
pub use manip::{manipulability, manipulability_gradient, min_singular_value};
pub use mecanum::MecanumParams;
pub use pantograph::{Pantograph, PantographParams, PANTOGRAPH_PARAMS};
pub use phantom::{
    phantom_armature, phantom_drive_friction, Phantom, PhantomParams, PHANTOM_PARAMS,
    PHANTOM_ROTOR_INERTIA_KG_M2,
};
pub use pinv::{
    damped_pinv, inverse_weight, null_projector, pinv, singularity_damping, weighted_pinv,
};
pub use planar::{Planar3, PLANAR3_PARAMS};
pub use regressor::ImpedanceRegressor;
pub use report::{model_report, ModelReport, REPORT_ROBOTS};
pub use wmm::{q_re0, Wmm, WmmTerms, WMM_NQ, WMM_NV, WMM_PARAMS};
