//! Time series pulled out of a recording's JSON messages.

use serde_json::Value;

/// Samples of a vector signal: `t[k]` (s since the recording's start) and `v[k]`.
#[derive(Debug, Clone, Default)]
pub struct Series {
    pub t: Vec<f64>,
    pub v: Vec<Vec<f64>>,
}

impl Series {
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// The latest sample at or before `t` (zero-order hold).
    pub fn at(&self, t: f64) -> Option<&[f64]> {
        let k = self.t.partition_point(|&x| x <= t);
        k.checked_sub(1).map(|i| self.v[i].as_slice())
    }
    /// Component `i` of every sample (NaN where missing).
    pub fn component(&self, i: usize) -> Vec<f64> {
        self.v
            .iter()
            .map(|v| v.get(i).copied().unwrap_or(f64::NAN))
            .collect()
    }
    /// Each sample scaled component-wise by `k` (missing gains: 1).
    pub fn scaled(&self, k: &[f64]) -> Series {
        Series {
            t: self.t.clone(),
            v: self
                .v
                .iter()
                .map(|v| {
                    v.iter()
                        .enumerate()
                        .map(|(i, x)| x * k.get(i).copied().unwrap_or(1.0))
                        .collect()
                })
                .collect(),
        }
    }
}

/// The numbers of a JSON array at `pointer` (null → NaN); `None` if absent or empty.
pub fn numbers(v: &Value, pointer: &str) -> Option<Vec<f64>> {
    let a = v.pointer(pointer)?.as_array()?;
    if a.is_empty() {
        return None;
    }
    Some(a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
}

/// One number at `pointer`.
pub fn number(v: &Value, pointer: &str) -> Option<f64> {
    v.pointer(pointer)?.as_f64()
}

/// Euclidean norm (NaN if any component is).
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// max and RMS of `xs` (ignoring NaN); `None` if none is finite.
pub fn max_rms(xs: &[f64]) -> Option<(f64, f64)> {
    let f: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return None;
    }
    let max = f.iter().fold(0.0f64, |a, &b| a.max(b));
    let rms = (f.iter().map(|x| x * x).sum::<f64>() / f.len() as f64).sqrt();
    Some((max, rms))
}

/// Median of `xs` (NaN if empty).
pub fn median(xs: &mut [f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(|a, b| a.total_cmp(b));
    xs[xs.len() / 2]
}
