//! Seed 003 (Ren et al. 2017): adaptive hybrid position/force control (AHPF) of two planar arms
//! holding an unknown object, and the conventional scheme (CHPF) it is compared against. One
//! file per equation group, each equation in one function with its number:
//!
//! * [`com`]: the object's COM estimator, Sec. 3.1, (18)–(19);
//! * [`force`]: internal force (12)–(13), constraint Jacobian (7), contact force estimate (15);
//! * [`dls`]: the Gaussian damped least-squares inverse (27);
//! * [`trajectory`]: the desired tip trajectories (72), (73), (75);
//! * [`control`]: reference velocities (25)–(26), the controller (44) and its update laws
//!   (45)–(49); CHPF is the same law with every adaptation and the COM estimator switched off.
//!
//! Planar: poses are `(x, y, θ)`, `m = p = 3`, `n₁ = n₂ = 3`, so `J_D` is square (no
//! redundancy: the null-space term `(I − Ĵ_D†Ĵ_D)ψ` of (26) vanishes and ψ = 0).

pub mod com;
pub mod control;
pub mod dls;
pub mod force;
pub mod trajectory;
