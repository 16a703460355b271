//! The environment: the door (hinged panel, handle, latch, heavy resistance), the ground
//! obstacle with MP-footprint collision detection, and the EE force/torque sensor.

use crate::config::{ContactConfig, DoorConfig, FtSensorConfig, ObstacleConfig};
use nalgebra::{Vector2, Vector3};
use tandem_model::wmm::layout::{Q_PHI, Q_X, Q_Y};

/// Smoothed sign for Coulomb friction: `tanh(v / v_s)`.
#[inline]
pub fn smooth_sign(v: f64, v_s: f64) -> f64 {
    (v / v_s).tanh()
}

// ---------------------------------------------------------------------------------------------
// Door

/// A hinged door: `I θ̈ = τ_handle − (τ_pre + k θ) − b θ̇ − τ_c sgn(θ̇)`, θ ∈ [0, θ_max], held at
/// θ = 0 by the latch until the handle force along the opening direction exceeds
/// `latch_release_n` once (the latch then stays released). The frame stops the panel at θ = 0
/// (it cannot be pushed shut past closed) and at θ_max (inelastic stops).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Door {
    pub cfg_hinge: Vector2<f64>,
    pub closed_yaw: f64,
    pub sign: f64,
    pub radius: f64,
    pub offset: f64,
    pub height: f64,
    pub inertia: f64,
    pub preload: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub coulomb: f64,
    pub latch_release_n: f64,
    pub max_angle: f64,
    /// Opening angle θ, rad.
    pub angle: f64,
    /// θ̇, rad/s.
    pub rate: f64,
    /// Latch engaged.
    pub latched: bool,
    /// Largest handle force along the opening direction seen, N.
    pub max_push_n: f64,
}

impl Door {
    pub fn new(c: &DoorConfig) -> Self {
        Self {
            cfg_hinge: Vector2::new(c.hinge_xy_m[0], c.hinge_xy_m[1]),
            closed_yaw: c.closed_yaw_rad,
            sign: c.opening_sign,
            radius: c.handle_radius_m,
            offset: c.handle_offset_m,
            height: c.handle_height_m,
            inertia: c.inertia_kg_m2,
            preload: c.spring_preload_nm,
            stiffness: c.spring_nm_per_rad,
            damping: c.damping_nm_s,
            coulomb: c.coulomb_nm,
            latch_release_n: c.latch_release_n,
            max_angle: c.max_angle_rad,
            angle: 0.0,
            rate: 0.0,
            latched: true,
            max_push_n: 0.0,
        }
    }

    fn yaw(&self) -> f64 {
        self.closed_yaw + self.sign * self.angle
    }

    /// Panel direction (hinge → free edge) and the handle's opening direction (unit tangent).
    fn dirs(&self) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = self.yaw().sin_cos();
        let along = Vector2::new(c, s);
        let tangent = Vector2::new(-s, c) * self.sign;
        (along, tangent)
    }

    /// Handle position, world frame.
    pub fn handle_position(&self) -> Vector3<f64> {
        let (along, tangent) = self.dirs();
        // the handle stands off the panel on the side the robot pushes from (against the tangent)
        let p = self.cfg_hinge + along * self.radius - tangent * self.offset;
        Vector3::new(p.x, p.y, self.height)
    }

    /// Handle velocity, world frame.
    pub fn handle_velocity(&self) -> Vector3<f64> {
        let (_, tangent) = self.dirs();
        let v = tangent * (self.radius * self.rate);
        Vector3::new(v.x, v.y, 0.0)
    }

    /// Resistance torque (spring + damper + Coulomb), N·m, opposing opening.
    pub fn resistance(&self, coulomb_v: f64) -> f64 {
        let coul = if self.rate.abs() > coulomb_v {
            self.coulomb * self.rate.signum()
        } else {
            0.0
        };
        self.preload + self.stiffness * self.angle + self.damping * self.rate + coul
    }

    /// Advances the door by `h` s under the force `f` the EE applies at the handle (world, N).
    pub fn step(&mut self, f: &Vector3<f64>, h: f64) {
        let (_, tangent) = self.dirs();
        let push = tangent.x * f.x + tangent.y * f.y;
        self.max_push_n = self.max_push_n.max(push);
        if self.latched {
            if push > self.latch_release_n {
                self.latched = false;
            } else {
                self.rate = 0.0;
                return;
            }
        }
        let tau = push * self.radius;
        // Coulomb as a stick/slip: at rest, the panel stays unless the net torque beats it.
        let static_net = tau - self.preload - self.stiffness * self.angle;
        if self.rate.abs() < 1e-6 && static_net.abs() <= self.coulomb {
            self.rate = 0.0;
        } else {
            let coul = if self.rate.abs() >= 1e-6 {
                self.coulomb * self.rate.signum()
            } else {
                self.coulomb * static_net.signum()
            };
            let acc = (static_net - self.damping * self.rate - coul) / self.inertia;
            let new_rate = self.rate + acc * h;
            // friction cannot reverse the motion within a step
            self.rate = if self.rate != 0.0 && new_rate.signum() != self.rate.signum() {
                0.0
            } else {
                new_rate
            };
        }
        self.angle += self.rate * h;
        if self.angle <= 0.0 {
            self.angle = 0.0;
            self.rate = self.rate.max(0.0);
        }
        if self.angle >= self.max_angle {
            self.angle = self.max_angle;
            self.rate = self.rate.min(0.0);
        }
    }
}

/// The EE–handle grasp through the impedance of eq. (7):
/// `f_ee = M_e ẍ_ee + D_e (ẋ_ee − ẋ_h) + K_e (x_ee − x_h)`, the handle position `x_h` playing the
/// environment position `x°_ee`. `f_ee` is the force the EE exerts on the handle (what the F/T
/// sensor measures); the arm receives `−J_1reᵀ f_ee`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    pub m_e: f64,
    pub d_e: f64,
    pub k_e: f64,
    pub capture: f64,
    pub release: f64,
    pub grasped: bool,
    pub grasps: u64,
    pub releases: u64,
}

impl Grasp {
    pub fn new(c: &ContactConfig) -> Self {
        Self {
            m_e: c.m_e,
            d_e: c.d_e,
            k_e: c.k_e,
            capture: c.capture_radius_m,
            release: c.release_distance_m,
            grasped: false,
            grasps: 0,
            releases: 0,
        }
    }

    /// Updates the grasp state and returns the contact force f_ee (zero when not grasped).
    pub fn force(
        &mut self,
        x_ee: &Vector3<f64>,
        xd_ee: &Vector3<f64>,
        xdd_ee: &Vector3<f64>,
        x_h: &Vector3<f64>,
        xd_h: &Vector3<f64>,
    ) -> Vector3<f64> {
        let e = x_ee - x_h;
        let dist = e.norm();
        if !self.grasped && dist <= self.capture {
            self.grasped = true;
            self.grasps += 1;
        } else if self.grasped && dist > self.release {
            self.grasped = false;
            self.releases += 1;
        }
        if !self.grasped {
            return Vector3::zeros();
        }
        xdd_ee * self.m_e + (xd_ee - xd_h) * self.d_e + e * self.k_e
    }
}

// ---------------------------------------------------------------------------------------------
// Obstacle and collision

/// An oriented rectangle in the ground plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub center: Vector2<f64>,
    pub half: Vector2<f64>,
    pub yaw: f64,
}

impl Rect {
    fn axes(&self) -> [Vector2<f64>; 2] {
        let (s, c) = self.yaw.sin_cos();
        [Vector2::new(c, s), Vector2::new(-s, c)]
    }
    /// Half-width of the projection onto unit axis `a`.
    fn radius_on(&self, a: &Vector2<f64>) -> f64 {
        let [u, v] = self.axes();
        self.half.x * u.dot(a).abs() + self.half.y * v.dot(a).abs()
    }
}

/// Separating-axis test of two rectangles. `None` if separated; otherwise the minimum
/// translation: `(normal, depth)`, `normal` pointing from `b` towards `a` (move `a` by
/// `normal·depth` to separate).
pub fn sat(a: &Rect, b: &Rect) -> Option<(Vector2<f64>, f64)> {
    let d = a.center - b.center;
    let [a0, a1] = a.axes();
    let [b0, b1] = b.axes();
    let mut best = (Vector2::zeros(), f64::INFINITY);
    for axis in [a0, a1, b0, b1] {
        let overlap = a.radius_on(&axis) + b.radius_on(&axis) - d.dot(&axis).abs();
        if overlap <= 0.0 {
            return None;
        }
        if overlap < best.1 {
            let n = if d.dot(&axis) >= 0.0 { axis } else { -axis };
            best = (n, overlap);
        }
    }
    Some(best)
}

/// The ground obstacle and the collision bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    pub enabled: bool,
    pub rect: Rect,
    /// Footprint half extents (platform frame), m.
    pub footprint_half: Vector2<f64>,
    pub in_collision: bool,
    pub collisions: u64,
    pub cycles_in_collision: u64,
    pub max_depth_m: f64,
}

impl Obstacle {
    /// `footprint_half` from the platform: wheel centres ± (l_x + r, l_y + 0.05 m wheel width),
    /// plus the configured margin.
    pub fn new(c: &ObstacleConfig, platform: &tandem_model::MecanumParams) -> Self {
        let fx = platform.half_length_m + platform.wheel_radius_m + c.footprint_margin_m;
        let fy = platform.half_width_m + 0.05 + c.footprint_margin_m;
        Self {
            enabled: c.enabled,
            rect: Rect {
                center: Vector2::new(c.center_xy_m[0], c.center_xy_m[1]),
                half: Vector2::new(c.half_extents_m[0], c.half_extents_m[1]),
                yaw: c.yaw_rad,
            },
            footprint_half: Vector2::new(fx, fy),
            in_collision: false,
            collisions: 0,
            cycles_in_collision: 0,
            max_depth_m: 0.0,
        }
    }

    /// The platform's footprint at `pose` = `q_mp` (x, y, φ; indexed like `q_re`).
    pub fn footprint(&self, pose: &[f64; 3]) -> Rect {
        Rect {
            center: Vector2::new(pose[Q_X], pose[Q_Y]),
            half: self.footprint_half,
            yaw: pose[Q_PHI],
        }
    }

    /// Contact check for the platform at `pose`: returns the minimum translation (normal from
    /// the obstacle towards the platform, depth) if they intersect.
    pub fn check(&self, pose: &[f64; 3]) -> Option<(Vector2<f64>, f64)> {
        if !self.enabled {
            return None;
        }
        sat(&self.footprint(pose), &self.rect)
    }

    /// Updates the event counter and flag (counts one collision per entry).
    pub fn record(&mut self, hit: Option<(Vector2<f64>, f64)>) {
        match hit {
            Some((_, depth)) => {
                if !self.in_collision {
                    self.collisions += 1;
                }
                self.in_collision = true;
                self.max_depth_m = self.max_depth_m.max(depth);
            }
            None => self.in_collision = false,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// F/T sensor

/// SplitMix64 + Box–Muller: a seeded Gaussian source that never allocates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed ^ 0x9E37_79B9_7F4A_7C15,
            spare: None,
        }
    }
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * core::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The EE F/T sensor: `f_meas = f_ee + bias + N(0, σ²)` per axis (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtSensor {
    pub sigma: f64,
    pub bias: Vector3<f64>,
    rng: Gaussian,
}

impl FtSensor {
    pub fn new(c: &FtSensorConfig) -> Self {
        Self {
            sigma: c.noise_std_n,
            bias: Vector3::from(c.bias_n),
            rng: Gaussian::new(c.seed),
        }
    }
    pub fn measure(&mut self, f: &Vector3<f64>) -> Vector3<f64> {
        let mut m = f + self.bias;
        if self.sigma > 0.0 {
            for i in 0..3 {
                m[i] += self.sigma * self.rng.sample();
            }
        }
        m
    }
}
