//! The seed-001 scheme (Sharifi et al.) as the two site controllers `tandemd` runs.
//!
//! * [`RehabOperator`] (one per operator site): the Phantom's handle displacement since
//!   activation, in the VE frame, goes to the VE site; the force the VE sends back is rendered
//!   on the handle, on top of the device's gravity compensation (model crate).
//! * [`VeController`] (the VE site): the operators' desired object position, the sliding-mode
//!   law (22)–(27), the weighted split (34)–(35), the internal-force law (36)–(41), and the
//!   mirrors' joint torques; back to each operator the force its mirror spends on the motion.
//!
//! # Decisions where the paper is unclear
//! - **Desired object motion.** The paper's `X_e1^d` is what the operators command; here it is
//!   the σ-weighted mean of the operators' handle displacements (σ of (36)): the operator who
//!   carries more of the load also steers more. `Ẍ_d = 0` (not differentiated from packets).
//! - **The object's position** is the VE's ball position (known exactly in a virtual
//!   environment; under (A1) it equals `X_e1 − r n_1`), so the grasp coupling's compression does
//!   not enter the tracking error.
//! - **Force feedback** to operator i is `−(u_mi − σ_i G)`: the reaction of the motion effort its
//!   mirror spends, without the static gravity terms G of (23) (a patient should not hold the
//!   virtual ball's weight). That is what makes the VF felt: resistive, every mirror pushes
//!   against it and every operator with it; assistive, the VF carries the ball.
//! - **A missing operator** (its link stale: its `tandemd` or its shim killed, its network
//!   gone): **all stop safely**, the rest do not continue. The VE holds: the desired position
//!   freezes where the ball is, Ẋ_d = 0, and every mirror — the missing operator's included —
//!   keeps the grasp and its internal forces, so the ball and that mirror stay put (its safe
//!   hold; the missing operator's own device is in its shim's safe state, zero torque). The
//!   other operators' sites stay ACTIVE: their devices keep gravity compensation and render the
//!   hold's force, ≈ 0, so they feel the exercise pause instead of being dropped. Once every
//!   link is fresh again the VE re-couples from the ball's position (the operators'
//!   displacements are re-indexed), so nothing jumps. Why not let the others continue: the
//!   ball is one object coupled to every operator's limb through its mirror; if the therapist
//!   and the trainee went on moving it while the patient's site was gone, the patient's mirror
//!   would be carried through the exercise without the patient, whose share of the load (ζ)
//!   the others would then take up unannounced; if the therapist's site is the one lost, the
//!   patient would go on exercising, against the fixture, with nobody supervising. A paused exercise is safe for every role,
//!   and a therapist restarts it by reconnecting. Tested through the whole system in
//!   `tests/tests/all/seed001_faults.rs`.
//! - **No run starts half-configured:** until every operator's link has been fresh once, the VE
//!   holds the ball at the origin and the operators feel nothing.

pub mod handover;
pub mod operator;
pub mod ve;

pub use operator::RehabOperator;
pub use ve::{VeController, VeGains};

use nalgebra::Matrix3;

/// Device FK frame → VE frame: device x (right) → VE x, device −z (away from the user) → VE y,
/// device y (up) → VE z. The scenario's scripts use the same rotation as `frame_rotation`.
pub fn device_to_ve() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}
