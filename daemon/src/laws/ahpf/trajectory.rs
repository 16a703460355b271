//! Desired tip trajectories of Sec. 5: (72) free space, (73) flat surface, (75) cylinder.
//! Each gives `x_td`, `ẋ_td`, `ẍ_td` (x, y, θ) at time t, with `l_o = 0.81√3 − 0.505 m`.

use nalgebra::Vector3;
use std::f64::consts::PI;
use tandem_model::dual_arm::paper_lo;

/// Which trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trajectory {
    Free,
    Flat,
    Curved,
}

/// Position, velocity and acceleration of the desired tip pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipRef {
    pub x: Vector3<f64>,
    pub xd: Vector3<f64>,
    pub xdd: Vector3<f64>,
}

impl Trajectory {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "free" => Some(Self::Free),
            "flat" => Some(Self::Flat),
            "curved" => Some(Self::Curved),
            _ => None,
        }
    }

    /// [`Trajectory::at`] with the orientation optionally reflected every `reflect_s` seconds
    /// (not the paper's; `[scenario] theta_reflect_s`): `θ_td = −c·tri(t)` with `tri` the
    /// triangle wave of half-period `reflect_s`, so the first `reflect_s` seconds are (72)/(73)/
    /// (75) exactly and the object then turns back instead of on. The paper's θ_td = −t/60
    /// (−t/50) is monotone: past ≈ 20 s it turns the object so far that arm 2 reaches its elbow
    /// singularity (`tandem_model::dual_arm`), which a longer run (e.g. the 60 s wall-clock
    /// run) cannot follow.
    pub fn at_with(&self, t: f64, offset: &Vector3<f64>, reflect_s: Option<f64>) -> TipRef {
        let mut r = self.at(t, offset);
        if let Some(h) = reflect_s.filter(|h| *h > 0.0 && h.is_finite()) {
            let rate = -r.xd[2]; // c of θ_td = −c t
            let ph = t.rem_euclid(2.0 * h);
            let (tri, dir) = if ph <= h {
                (ph, 1.0)
            } else {
                (2.0 * h - ph, -1.0)
            };
            r.x[2] = offset[2] - rate * tri;
            r.xd[2] = -rate * dir;
        }
        r
    }

    /// The reference at `t` plus a constant offset of the position.
    pub fn at(&self, t: f64, offset: &Vector3<f64>) -> TipRef {
        let lo = paper_lo();
        let mut r = match self {
            // (72)
            Trajectory::Free => {
                let w = 0.8 * PI;
                let (s, c) = (w * t).sin_cos();
                TipRef {
                    x: Vector3::new(0.05 + 0.1 * s, lo - 0.1 * (1.0 - c) + 0.06, -t / 60.0),
                    xd: Vector3::new(0.1 * w * c, -0.1 * w * s, -1.0 / 60.0),
                    xdd: Vector3::new(-0.1 * w * w * s, -0.1 * w * w * c, 0.0),
                }
            }
            // (73)
            Trajectory::Flat => {
                let w = 0.2 * PI;
                let (s, c) = (w * t).sin_cos();
                TipRef {
                    x: Vector3::new(0.08 * c - 0.08, lo + 0.04 * (1.0 - c) + 0.03, -t / 60.0),
                    xd: Vector3::new(-0.08 * w * s, 0.04 * w * s, -1.0 / 60.0),
                    xdd: Vector3::new(-0.08 * w * w * c, 0.04 * w * w * c, 0.0),
                }
            }
            // (75): x = −0.4 sin u, y = l_o + 0.4 (1 − cos u) + 0.03, u = 0.12π sin(0.2πt)
            Trajectory::Curved => {
                let w = 0.2 * PI;
                let a = 0.12 * PI;
                let u = a * (w * t).sin();
                let ud = a * w * (w * t).cos();
                let udd = -a * w * w * (w * t).sin();
                let (su, cu) = u.sin_cos();
                TipRef {
                    x: Vector3::new(-0.4 * su, lo + 0.4 * (1.0 - cu) + 0.03, -t / 50.0),
                    xd: Vector3::new(-0.4 * cu * ud, 0.4 * su * ud, -1.0 / 50.0),
                    xdd: Vector3::new(
                        0.4 * su * ud * ud - 0.4 * cu * udd,
                        0.4 * cu * ud * ud + 0.4 * su * udd,
                        0.0,
                    ),
                }
            }
        };
        r.x += offset;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflected_orientation_is_the_paper_s_then_turns_back() {
        let z = Vector3::zeros();
        let tr = Trajectory::Curved;
        for t in [0.0, 5.0, 19.9] {
            assert_eq!(tr.at_with(t, &z, Some(20.0)), tr.at(t, &z));
        }
        let r = tr.at_with(30.0, &z, Some(20.0));
        assert!((r.x[2] + 10.0 / 50.0).abs() < 1e-12 && r.xd[2] > 0.0);
        assert_eq!(r.x.fixed_rows::<2>(0), tr.at(30.0, &z).x.fixed_rows::<2>(0));
        let r = tr.at_with(45.0, &z, Some(20.0));
        assert!((r.x[2] + 5.0 / 50.0).abs() < 1e-12 && r.xd[2] < 0.0);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-6;
        for tr in [Trajectory::Free, Trajectory::Flat, Trajectory::Curved] {
            for t in [0.0, 0.7, 3.1, 9.4] {
                let z = Vector3::zeros();
                let r = tr.at(t, &z);
                let fd = (tr.at(t + h, &z).x - tr.at(t - h, &z).x) / (2.0 * h);
                let fdd = (tr.at(t + h, &z).xd - tr.at(t - h, &z).xd) / (2.0 * h);
                assert!((r.xd - fd).amax() < 1e-6, "{tr:?} {t}");
                assert!((r.xdd - fdd).amax() < 1e-5, "{tr:?} {t}");
            }
        }
    }
}
