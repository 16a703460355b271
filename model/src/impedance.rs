//! Per-axis (diagonal) impedance models: the human arm, eq. (1), and the environment, eq. (7),
//! plus the terms they add to the combined models (6) and (12).
//!
//! Note on the paper's claim after (12) that property (5) survives in the combined models: with
//! `𝓜 = M + JᵀM_*J` and `𝓒 = C + Jᵀ(M_*J̇ + D_*J)`, `𝓜̇ − 2𝓒 = (Ṁ − 2C) + (J̇ᵀM_*J − JᵀM_*J̇)
//! − 2JᵀD_*J`: skew-symmetric only when the damping is zero. In general
//! `xᵀ(𝓜̇ − 2𝓒)x = −2 (Jx)ᵀ D_* (Jx) ≤ 0`, which is all the Lyapunov argument (22)–(23) needs
//! (tested in `tests/all/misc.rs`).
//!
//! Config accepts each of `m`, `d`, `k` either as one number (isotropic, as Table II lists
//! scalar gains) or as a list of exactly `D` numbers; anything else is refused with a message
//! naming the field.

use nalgebra::{SMatrix, SVector};
use serde::Deserialize;

/// A number or a per-axis list, as written in a config file.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
enum ScalarOrList {
    Scalar(f64),
    List(Vec<f64>),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImpedance {
    m: ScalarOrList,
    d: ScalarOrList,
    k: ScalarOrList,
}

fn to_axes<const D: usize>(name: &str, v: &ScalarOrList) -> Result<[f64; D], String> {
    let out: [f64; D] = match v {
        ScalarOrList::Scalar(x) => [*x; D],
        ScalarOrList::List(l) => {
            if l.len() != D {
                return Err(format!(
                    "impedance field '{name}' has {} values, expected 1 or {D}",
                    l.len()
                ));
            }
            let mut a = [0.0; D];
            a.copy_from_slice(l);
            a
        }
    };
    if let Some(bad) = out.iter().find(|x| !x.is_finite() || **x < 0.0) {
        return Err(format!(
            "impedance field '{name}' has value {bad}; allowed: finite and ≥ 0"
        ));
    }
    Ok(out)
}

macro_rules! impedance_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
        #[serde(try_from = "RawImpedance")]
        pub struct $name<const D: usize> {
            /// Inertia per axis, kg.
            pub m: [f64; D],
            /// Damping per axis, N·s/m.
            pub d: [f64; D],
            /// Stiffness per axis, N/m.
            pub k: [f64; D],
        }

        impl<const D: usize> TryFrom<RawImpedance> for $name<D> {
            type Error = String;
            fn try_from(r: RawImpedance) -> Result<Self, String> {
                Ok(Self {
                    m: to_axes::<D>("m", &r.m)?,
                    d: to_axes::<D>("d", &r.d)?,
                    k: to_axes::<D>("k", &r.k)?,
                })
            }
        }

        impl<const D: usize> $name<D> {
            /// Same value on every axis.
            pub fn isotropic(m: f64, d: f64, k: f64) -> Self {
                Self { m: [m; D], d: [d; D], k: [k; D] }
            }

            /// Diagonal entries as vectors `(m, d, k)` — the parameters of
            /// [`crate::regressor::ImpedanceRegressor`].
            pub fn diagonals(&self) -> (SVector<f64, D>, SVector<f64, D>, SVector<f64, D>) {
                (
                    SVector::from_column_slice(&self.m),
                    SVector::from_column_slice(&self.d),
                    SVector::from_column_slice(&self.k),
                )
            }

            /// `Jᵀ M J`: added to the joint-space inertia.
            pub fn mass_term<const V: usize>(&self, j: &SMatrix<f64, D, V>) -> SMatrix<f64, V, V> {
                let mut mj = *j;
                for r in 0..D {
                    mj.row_mut(r).scale_mut(self.m[r]);
                }
                j.transpose() * mj
            }

            /// `Jᵀ (M J̇ + D J)`: added to the Coriolis matrix.
            pub fn coriolis_term<const V: usize>(
                &self,
                j: &SMatrix<f64, D, V>,
                j_dot: &SMatrix<f64, D, V>,
            ) -> SMatrix<f64, V, V> {
                let mut x = SMatrix::<f64, D, V>::zeros();
                for r in 0..D {
                    x.set_row(r, &(j_dot.row(r) * self.m[r] + j.row(r) * self.d[r]));
                }
                j.transpose() * x
            }

            /// `Jᵀ K dx`: added to the gravity vector (`dx = x` for (6), `x − x⁰` for (12)).
            pub fn stiffness_term<const V: usize>(
                &self,
                j: &SMatrix<f64, D, V>,
                dx: &SVector<f64, D>,
            ) -> SVector<f64, V> {
                let kdx = SVector::<f64, D>::from_fn(|r, _| self.k[r] * dx[r]);
                j.transpose() * kdx
            }

            /// Force the impedance produces, `M ẍ + D ẋ + K dx` (left side of (1) / (7)).
            pub fn force(
                &self,
                xdd: &SVector<f64, D>,
                xd: &SVector<f64, D>,
                dx: &SVector<f64, D>,
            ) -> SVector<f64, D> {
                SVector::<f64, D>::from_fn(|r, _| {
                    self.m[r] * xdd[r] + self.d[r] * xd[r] + self.k[r] * dx[r]
                })
            }
        }
    };
}

impedance_type!(
    /// Eq. (1): the operator's arm, `M_h ẍ + D_h ẋ + K_h x = f*_h − f_h`, per-axis diagonal.
    HumanImpedance
);
impedance_type!(
    /// Eq. (7): the contact, `M_e ẍ_ee + D_e ẋ_ee + K_e (x_ee − x⁰_ee) = f_ee`, per-axis diagonal.
    EnvironmentImpedance
);
