//! Slotine–Li regressors: `Y(q, q̇, v, a) θ = M(q) a + C(q, q̇) v + G(q) + F_f`, eqs. (14), (16).
//!
//! Parameters of each link (10, see [`Inertial::parameters`]):
//! `[m, m·cx, m·cy, m·cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]` with the inertia about the link-frame
//! origin, link-frame axes. Friction parameters per joint: viscous `F_v` multiplying the
//! reference velocity `v`, then Coulomb `F_c` multiplying `sgn(q̇)` of the *actual* velocity
//! (the plant's friction depends on the actual velocity; a viscous mismatch `F_v (q̇ − v)` only adds
//! damping to the closed loop (20)/(21)).
//!
//! `C` is the factorization of [`Chain::coriolis_matrix`], so the regressor reproduces exactly
//! the `M`, `C`, `G` that the controller and the Lyapunov argument (22)–(23) use.
//! Also here: the impedance regressor block of the combined models (6) and (12).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::chain::{coulomb_sign, BaseMotion, Chain, ChainFrames, Inertial, JointKind};
use crate::error::ModelError;
use crate::frame::skew;

/// Number of inertial parameters per link.
pub const LINK_PARAMS: usize = 10;

/// `L(w)` with `I w = L(w) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]ᵀ` for symmetric `I`.
fn inertia_map(w: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::new(
        w.x, w.y, w.z, 0.0, 0.0, 0.0, //
        0.0, w.x, 0.0, w.y, w.z, 0.0, //
        0.0, 0.0, w.x, 0.0, w.y, w.z,
    )
}

impl<const N: usize> Chain<N> {
    /// Number of regressor columns of [`Chain::regressor_into`] with friction: `12 N`.
    pub const REGRESSOR_COLS: usize = 12 * N;

    /// True parameter vector in the layout of [`Chain::regressor_into`]:
    /// links `0..N` (10 each), then `N` viscous, then `N` Coulomb coefficients.
    pub fn parameters_into<const P: usize>(
        &self,
        out: &mut SVector<f64, P>,
        col0: usize,
    ) -> Result<(), ModelError> {
        let needed = col0 + 12 * N;
        if needed > P {
            return Err(ModelError::RegressorSize { needed, got: P });
        }
        for (i, link) in self.links.iter().enumerate() {
            out.fixed_rows_mut::<10>(col0 + 10 * i)
                .copy_from(&link.parameters());
        }
        for i in 0..N {
            out[col0 + 10 * N + i] = self.friction[i].viscous;
            out[col0 + 11 * N + i] = self.friction[i].coulomb;
        }
        Ok(())
    }

    /// Slotine–Li regressor of the rigid bodies `first_link..N`, written into
    /// `out[:, col0 + 10 (i − first_link) ..]`. `qd` is the actual, `v`/`a` the reference
    /// velocity/acceleration; the base motion is taken as given (its reference equals its actual
    /// motion). Gravity is included when `with_gravity`. Columns of links before `first_link`
    /// are not written (used when those links are massless, e.g. the WMM's virtual x/y joints).
    #[allow(clippy::too_many_arguments)]
    pub fn link_regressor_into<const R: usize, const P: usize>(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        base: &BaseMotion,
        with_gravity: bool,
        first_link: usize,
        out: &mut SMatrix<f64, R, P>,
        col0: usize,
    ) -> Result<(), ModelError> {
        let nlinks = N.saturating_sub(first_link);
        let needed = col0 + 10 * nlinks;
        if needed > P {
            return Err(ModelError::RegressorSize { needed, got: P });
        }
        if R < N {
            return Err(ModelError::RegressorSize { needed: N, got: R });
        }
        let lk = self.forward_pass(fr, qd, v, a, base, with_gravity);
        for i in first_link..N {
            let (ap, aw, uw, w) = (
                lk.acc_lin[i],
                lk.acc_ang[i],
                lk.vel_ang_ref[i],
                lk.vel_ang[i],
            );
            // Local wrench per unit parameter: rows 0..3 force, 3..6 moment.
            let mut wm = SMatrix::<f64, 6, 10>::zeros();
            wm.fixed_view_mut::<3, 1>(0, 0).copy_from(&ap);
            let f_h: Matrix3<f64> = skew(&aw) - skew(&w.cross(&uw)) + skew(&w) * skew(&uw);
            wm.fixed_view_mut::<3, 3>(0, 1).copy_from(&f_h);
            wm.fixed_view_mut::<3, 3>(3, 1).copy_from(&(-skew(&ap)));
            let n_i = inertia_map(&aw) + skew(&w) * inertia_map(&uw);
            wm.fixed_view_mut::<3, 6>(3, 4).copy_from(&n_i);
            let rt = fr.rot[i].transpose();
            let col = col0 + 10 * (i - first_link);
            for j in 0..=i {
                let zl = rt * fr.axis[j];
                let mut s = SVector::<f64, 6>::zeros();
                match self.joints[j].kind {
                    JointKind::Revolute => {
                        let rl = rt * (fr.origin[i] - fr.origin[j]);
                        s.fixed_rows_mut::<3>(0).copy_from(&zl.cross(&rl));
                        s.fixed_rows_mut::<3>(3).copy_from(&zl);
                    }
                    JointKind::Prismatic => {
                        s.fixed_rows_mut::<3>(0).copy_from(&zl);
                    }
                }
                let row = s.transpose() * wm;
                out.fixed_view_mut::<1, 10>(j, col).copy_from(&row);
            }
        }
        Ok(())
    }

    /// Full fixed-base regressor with gravity and friction, layout of
    /// [`Chain::parameters_into`]: `Y θ = M a + C v + G + F_v v + F_c sgn(q̇)`.
    pub fn regressor_into<const P: usize>(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        out: &mut SMatrix<f64, N, P>,
        col0: usize,
    ) -> Result<(), ModelError> {
        self.regressor_moving_base_into(fr, qd, v, a, &BaseMotion::default(), out, col0)
    }

    /// [`Chain::regressor_into`] on a moving base (e.g. the Gen3 on the platform).
    #[allow(clippy::too_many_arguments)]
    pub fn regressor_moving_base_into<const P: usize>(
        &self,
        fr: &ChainFrames<N>,
        qd: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
        base: &BaseMotion,
        out: &mut SMatrix<f64, N, P>,
        col0: usize,
    ) -> Result<(), ModelError> {
        let needed = col0 + 12 * N;
        if needed > P {
            return Err(ModelError::RegressorSize { needed, got: P });
        }
        out.fill(0.0);
        self.link_regressor_into(fr, qd, v, a, base, true, 0, out, col0)?;
        for j in 0..N {
            out[(j, col0 + 10 * N + j)] = v[j];
            out[(j, col0 + 11 * N + j)] = coulomb_sign(qd[j]);
        }
        Ok(())
    }
}

/// Inertial from a 10-parameter vector (inverse of [`Inertial::parameters`]); `None` for
/// zero mass.
pub fn inertial_from_parameters(p: &SVector<f64, 10>) -> Option<Inertial> {
    let m = p[0];
    if m <= 0.0 {
        return None;
    }
    let c = Vector3::new(p[1], p[2], p[3]) / m;
    let io = Matrix3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]);
    let ic = io - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
    Some(Inertial {
        mass: m,
        com: c,
        inertia_com: ic,
    })
}

/// Regressor of the impedance terms the combined models (6) and (12) add:
/// `Jᵀ M J a + Jᵀ (M J̇ + D J) v + Jᵀ K (x − x⁰)` with diagonal `M`, `D`, `K` (D task axes).
/// Each block's column `k` multiplies the `k`-th diagonal entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceRegressor<const V: usize, const D: usize> {
    /// Columns for `diag(M)`: `J_kᵀ (J a + J̇ v)_k`.
    pub mass: SMatrix<f64, V, D>,
    /// Columns for `diag(D)`: `J_kᵀ (J v)_k`.
    pub damping: SMatrix<f64, V, D>,
    /// Columns for `diag(K)`: `J_kᵀ (x − x⁰)_k`.
    pub stiffness: SMatrix<f64, V, D>,
}

impl<const V: usize, const D: usize> ImpedanceRegressor<V, D> {
    /// Builds the block. `jdot_v` is `J̇(q, q̇) v` (J̇ along the actual motion), `dx = x − x⁰`.
    pub fn new(
        j: &SMatrix<f64, D, V>,
        jdot_v: &SVector<f64, D>,
        v: &SVector<f64, V>,
        a: &SVector<f64, V>,
        dx: &SVector<f64, D>,
    ) -> Self {
        let acc = j * a + jdot_v;
        let vel = j * v;
        let mut out = Self {
            mass: SMatrix::zeros(),
            damping: SMatrix::zeros(),
            stiffness: SMatrix::zeros(),
        };
        for k in 0..D {
            let row_t = j.row(k).transpose();
            out.mass.set_column(k, &(row_t * acc[k]));
            out.damping.set_column(k, &(row_t * vel[k]));
            out.stiffness.set_column(k, &(row_t * dx[k]));
        }
        out
    }

    /// `Y_imp [m; d; k]`.
    pub fn apply(
        &self,
        m: &SVector<f64, D>,
        d: &SVector<f64, D>,
        k: &SVector<f64, D>,
    ) -> SVector<f64, V> {
        self.mass * m + self.damping * d + self.stiffness * k
    }
}
