//! The human operator at a handle, eq. (1), and the scripted task the operator follows.
//!
//! Eq. (1): `M_h ẍ + D_h ẋ + K_h (x − x_ref) = f*_h − f_h`. The hand is a mass-spring-damper
//! rigidly holding the handle (x = handle position, task frame); `f_h` is the force the hand
//! exerts on the handle (what the handle's force sensor measures); `x_ref(t)` is the operator's
//! intended handle position from the script; `f*_h` is the exogenous (voluntary) force the
//! operator generates to track it, `f* = K_p,op (x_ref − x) − D_op ẋ`, clamped per eq. (2) to
//! `‖f*‖∞ ≤ α_h` (each clamp counted).
//!
//! Default impedance (a hand holding a stylus, per axis): M_h = 0.3 kg, D_h = 10 N·s/m,
//! K_h = 100 N/m. Sources: Tsuji et al., "Human hand impedance characteristics during
//! maintained posture", Biol. Cybern. 72 (1995) (hand stiffness ~10²–10³ N/m, damping
//! ~5–20 N·s/m); Hogan, "Impedance control", ASME JDSMC 107 (1985); Hajian & Howe,
//! "Identification of the mechanical impedance at the human finger tip", ASME J. Biomech. Eng.
//! 119 (1997) (fingertip/pinch-grip masses of tens to a few hundred grams). The mass is kept to
//! a few hundred grams on purpose: it closes the one-cycle algebraic loop through the force
//! sensor described in DESIGN.md.

use nalgebra::SVector;
use serde::Deserialize;
use tandem_runtime::config::ConfigError;

/// Operator parameters (`[device.params.operator]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperatorParams {
    /// M_h per axis, kg.
    pub m_h: f64,
    /// D_h per axis, N·s/m.
    pub d_h: f64,
    /// K_h per axis, N/m.
    pub k_h: f64,
    /// Operator's tracking stiffness K_p,op, N/m.
    pub kp_op: f64,
    /// Operator's tracking damping D_op, N·s/m.
    pub dp_op: f64,
    /// Eq. (2) bound α_h on ‖f*‖∞, N.
    pub alpha_h: f64,
}

impl Default for OperatorParams {
    fn default() -> Self {
        Self {
            m_h: 0.3,
            d_h: 10.0,
            k_h: 100.0,
            kp_op: 200.0,
            dp_op: 4.0,
            alpha_h: 15.0,
        }
    }
}

fn check(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            v.to_string(),
            format!("a finite value in [{lo}, {hi}]"),
        ))
    }
}

impl OperatorParams {
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        check(&format!("{path}.m_h"), self.m_h, 0.0, 5.0)?;
        check(&format!("{path}.d_h"), self.d_h, 0.0, 500.0)?;
        check(&format!("{path}.k_h"), self.k_h, 0.0, 5000.0)?;
        check(&format!("{path}.kp_op"), self.kp_op, 0.0, 5000.0)?;
        check(&format!("{path}.dp_op"), self.dp_op, 0.0, 500.0)?;
        check(&format!("{path}.alpha_h"), self.alpha_h, 0.0, 200.0)
    }
}

/// One phase of a script: from the previous waypoint to `to` over `[start_s, start_s +
/// duration_s]` (minimum-jerk), then hold.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseConfig {
    /// Label for logs/reports.
    #[serde(default)]
    pub name: String,
    pub start_s: f64,
    pub duration_s: f64,
    /// Waypoint in the teleoperation frame (robot-space waypoint / k_p), m.
    pub to: Vec<f64>,
}

/// A task's script (`[scenario.primary]` / `[scenario.secondary]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptConfig {
    /// Position scaling of the task (x_robot = k_p · x_teleop); informative, for checks.
    pub k_p: f64,
    /// Rows of R: teleop axes from the device FK frame, `x_teleop = R (p_fk − device_home) + start`.
    pub frame_rotation: Vec<Vec<f64>>,
    /// Device FK position where the operator starts (the shim initialises the device there), m.
    pub device_home: Vec<f64>,
    /// Teleop-frame start (= robot start / k_p), m.
    pub start: Vec<f64>,
    #[serde(rename = "phase", default)]
    pub phases: Vec<PhaseConfig>,
    /// Repeat the script: forward to the last phase's end, back along the same path to the
    /// start, and again (`tandem soak`). Default: play once, then hold.
    #[serde(rename = "loop", default)]
    pub looping: bool,
}

/// A validated script with fixed capacity (no allocation when evaluated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Script<const D: usize> {
    pub rotation: nalgebra::SMatrix<f64, D, D>,
    pub device_home: SVector<f64, D>,
    pub start: SVector<f64, D>,
    n: usize,
    /// Ping-pong period's half (the last phase's end), if the script loops.
    loop_s: Option<f64>,
    t0: [f64; MAX_PHASES],
    dur: [f64; MAX_PHASES],
    to: [SVector<f64, D>; MAX_PHASES],
}

fn det<const D: usize>(r: &nalgebra::SMatrix<f64, D, D>) -> f64 {
    match D {
        1 => r[(0, 0)],
        2 => r[(0, 0)] * r[(1, 1)] - r[(0, 1)] * r[(1, 0)],
        3 => {
            r[(0, 0)] * (r[(1, 1)] * r[(2, 2)] - r[(1, 2)] * r[(2, 1)])
                - r[(0, 1)] * (r[(1, 0)] * r[(2, 2)] - r[(1, 2)] * r[(2, 0)])
                + r[(0, 2)] * (r[(1, 0)] * r[(2, 1)] - r[(1, 1)] * r[(2, 0)])
        }
        _ => f64::NAN,
    }
}

/// Phase capacity of a script.
pub const MAX_PHASES: usize = 32;

fn vec_of<const D: usize>(field: &str, v: &[f64]) -> Result<SVector<f64, D>, ConfigError> {
    if v.len() != D {
        return Err(ConfigError::new(
            field,
            format!("{v:?}"),
            format!("{D} numbers"),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite() || x.abs() > 10.0) {
        return Err(ConfigError::new(
            format!("{field}[{i}]"),
            v[i].to_string(),
            "finite, |x| ≤ 10 m",
        ));
    }
    Ok(SVector::<f64, D>::from_column_slice(v))
}

impl<const D: usize> Script<D> {
    /// Validates a script config; `path` names it in errors (e.g. `scenario.primary`).
    pub fn from_config(c: &ScriptConfig, path: &str) -> Result<Self, ConfigError> {
        check(&format!("{path}.k_p"), c.k_p, 1e-3, 1e3)?;
        if c.frame_rotation.len() != D {
            return Err(ConfigError::new(
                format!("{path}.frame_rotation"),
                format!("{} rows", c.frame_rotation.len()),
                format!("{D} rows of {D} numbers"),
            ));
        }
        let mut r = nalgebra::SMatrix::<f64, D, D>::zeros();
        for (i, row) in c.frame_rotation.iter().enumerate() {
            let v = vec_of::<D>(&format!("{path}.frame_rotation[{i}]"), row)?;
            r.set_row(i, &v.transpose());
        }
        if ((r * r.transpose()) - nalgebra::SMatrix::<f64, D, D>::identity()).norm() > 1e-6
            || det(&r) < 0.0
        {
            return Err(ConfigError::new(
                format!("{path}.frame_rotation"),
                format!("{r}"),
                "a proper rotation (R Rᵀ = I, det R = 1)",
            ));
        }
        let device_home = vec_of::<D>(&format!("{path}.device_home"), &c.device_home)?;
        let start = vec_of::<D>(&format!("{path}.start"), &c.start)?;
        if c.phases.len() > MAX_PHASES {
            return Err(ConfigError::new(
                format!("{path}.phase"),
                c.phases.len().to_string(),
                format!("at most {MAX_PHASES} phases"),
            ));
        }
        let mut s = Self {
            rotation: r,
            device_home,
            start,
            n: c.phases.len(),
            loop_s: None,
            t0: [0.0; MAX_PHASES],
            dur: [0.0; MAX_PHASES],
            to: [SVector::zeros(); MAX_PHASES],
        };
        let mut prev_end = 0.0;
        for (i, p) in c.phases.iter().enumerate() {
            let f = |n: &str| format!("{path}.phase[{i}].{n}");
            check(&f("start_s"), p.start_s, 0.0, 1e6)?;
            check(&f("duration_s"), p.duration_s, 1e-3, 1e6)?;
            if p.start_s < prev_end - 1e-9 {
                return Err(ConfigError::new(
                    f("start_s"),
                    p.start_s.to_string(),
                    format!("≥ {prev_end} (the previous phase's end; phases are sequential)"),
                ));
            }
            prev_end = p.start_s + p.duration_s;
            s.t0[i] = p.start_s;
            s.dur[i] = p.duration_s;
            s.to[i] = vec_of::<D>(&f("to"), &p.to)?;
        }
        if c.looping && prev_end > 0.0 {
            s.loop_s = Some(prev_end);
        }
        Ok(s)
    }

    /// A script that holds the start position.
    pub fn hold(start: SVector<f64, D>, device_home: SVector<f64, D>) -> Self {
        Self {
            rotation: nalgebra::SMatrix::<f64, D, D>::identity(),
            device_home,
            start,
            n: 0,
            loop_s: None,
            t0: [0.0; MAX_PHASES],
            dur: [0.0; MAX_PHASES],
            to: [SVector::zeros(); MAX_PHASES],
        }
    }

    /// Device FK position → teleop frame.
    pub fn to_teleop(&self, p_fk: &SVector<f64, D>) -> SVector<f64, D> {
        self.rotation * (p_fk - self.device_home) + self.start
    }

    /// Teleop frame → device FK position.
    pub fn to_device(&self, x: &SVector<f64, D>) -> SVector<f64, D> {
        self.rotation.transpose() * (x - self.start) + self.device_home
    }

    /// The operator's intended handle position at `t` (teleop frame): minimum-jerk segments.
    pub fn x_ref(&self, t: f64) -> SVector<f64, D> {
        let t = match self.loop_s {
            // forward, then backward along the same path: continuous, and the way back is
            // as collision-free as the way there
            Some(p) => {
                let m = t.rem_euclid(2.0 * p);
                if m <= p {
                    m
                } else {
                    2.0 * p - m
                }
            }
            None => t,
        };
        let mut from = self.start;
        for i in 0..self.n {
            if t < self.t0[i] {
                return from;
            }
            let s = ((t - self.t0[i]) / self.dur[i]).clamp(0.0, 1.0);
            if s < 1.0 {
                let b = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                return from + (self.to[i] - from) * b;
            }
            from = self.to[i];
        }
        from
    }

    /// Number of phases.
    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// The operator: eq. (1) with the scripted f* (device FK frame internally).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operator<const D: usize> {
    pub m_h: f64,
    pub d_h: f64,
    pub k_h: f64,
    pub kp_op: f64,
    pub dp_op: f64,
    pub alpha_h: f64,
    pub script: Script<D>,
    /// Times f* hit the eq. (2) bound.
    pub clamps: u64,
}

impl<const D: usize> Operator<D> {
    pub fn new(p: &OperatorParams, script: Script<D>) -> Self {
        Self {
            m_h: p.m_h,
            d_h: p.d_h,
            k_h: p.k_h,
            kp_op: p.kp_op,
            dp_op: p.dp_op,
            alpha_h: p.alpha_h,
            script,
            clamps: 0,
        }
    }

    /// x_ref(t) in the device FK frame.
    pub fn x_ref_device(&self, t: f64) -> SVector<f64, D> {
        self.script.to_device(&self.script.x_ref(t))
    }

    /// The exogenous force f* = K_p,op (x_ref − x) − D_op ẋ, bounded per eq. (2) (‖·‖∞ ≤ α_h).
    pub fn exogenous_force(
        &mut self,
        x_ref: &SVector<f64, D>,
        x: &SVector<f64, D>,
        xd: &SVector<f64, D>,
    ) -> SVector<f64, D> {
        let mut f = (x_ref - x) * self.kp_op - xd * self.dp_op;
        let mut clamped = false;
        for i in 0..D {
            let c = f[i].clamp(-self.alpha_h, self.alpha_h);
            clamped |= c != f[i];
            f[i] = c;
        }
        self.clamps += clamped as u64;
        f
    }

    /// Everything of eq. (1) except the inertial term: `f* − D_h ẋ − K_h (x − x_ref)`.
    /// With the hand's acceleration ẍ, `f_h = passive − M_h ẍ`.
    pub fn passive_force(
        &self,
        f_star: &SVector<f64, D>,
        x_ref: &SVector<f64, D>,
        x: &SVector<f64, D>,
        xd: &SVector<f64, D>,
    ) -> SVector<f64, D> {
        f_star - xd * self.d_h - (x - x_ref) * self.k_h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(looping: bool) -> ScriptConfig {
        ScriptConfig {
            k_p: 1.0,
            frame_rotation: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            device_home: vec![0.0, 0.0],
            start: vec![0.0, 0.0],
            phases: vec![PhaseConfig {
                name: "out".into(),
                start_s: 1.0,
                duration_s: 2.0,
                to: vec![0.1, 0.0],
            }],
            looping,
        }
    }

    #[test]
    fn a_looping_script_plays_forward_then_back() {
        let once = Script::<2>::from_config(&config(false), "s").unwrap();
        let looped = Script::<2>::from_config(&config(true), "s").unwrap();
        // period 2 × 3 s: t and 6 − t and t + 6 give the same reference
        for t in [0.0, 1.5, 2.0, 2.9] {
            let x = once.x_ref(t);
            assert!((looped.x_ref(t) - x).norm() < 1e-12);
            assert!((looped.x_ref(6.0 - t) - x).norm() < 1e-12);
            assert!((looped.x_ref(t + 6.0) - x).norm() < 1e-12);
        }
        // once holds the end, the loop comes back to the start
        assert!((once.x_ref(6.0)[0] - 0.1).abs() < 1e-12);
        assert!(looped.x_ref(6.0).norm() < 1e-12);
    }
}
