//! Finite-difference helpers shared by the property tests.
#![allow(dead_code)]

use nalgebra::{SMatrix, SVector};

/// Central difference of a matrix-valued function of a scalar.
pub fn central<const R: usize, const C: usize>(
    f: impl Fn(f64) -> SMatrix<f64, R, C>,
    h: f64,
) -> SMatrix<f64, R, C> {
    (f(h) - f(-h)) / (2.0 * h)
}

/// Max |a − b| relative to max(1, |b|∞).
pub fn rel_err<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

pub fn vec_of<const N: usize>(a: [f64; N]) -> SVector<f64, N> {
    SVector::<f64, N>::from_column_slice(&a)
}

pub fn sym_part<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    (a + a.transpose()) * 0.5
}
