//! Safety Gym's Point robot (`assets/xmls/point.xml`), integrated as MuJoCo 2.3 integrates it.
//!
//! The robot is one body on three joints — a slide along x, a slide along y, a hinge about z —
//! so its motion is a planar rigid body's: the sphere (radius 0.1, density 1) at the body's
//! origin and the "arrow" box (half-size 0.05, density 1) 0.1 ahead of it put the centre of
//! mass 0.0193 ahead of the origin, which couples turning and translation through the mass
//! matrix and the centrifugal bias. Its floor contact carries no force (the body sits exactly on
//! the floor and has no vertical freedom: MuJoCo reports the contact with zero force, so it
//! has no friction either), so the equations below are the whole of its dynamics:
//! - actuator `x`: a motor on the agent's site, force `clip(ctrl0, ±0.05)` through gear 0.3
//!   along the heading;
//! - actuator `z`: a velocity servo on the hinge, force `clip(ctrl1 − 0.3 ω, ±0.05)` (kv 1)
//!   through gear 0.3. MuJoCo's Euler integrator treats this servo explicitly, and its gain is
//!   far too stiff for the 2 ms step, so the yaw rate chatters: when the servo saturates on the
//!   way down, ω flips sign every substep (±0.48 rad/s around its target). That is MuJoCo's
//!   behaviour and this integrator reproduces it;
//! - joint damping 0.01, 0.01 and 0.005, which MuJoCo's Euler integrator treats implicitly:
//!   `(M + h D) a = f`, then `v += h a`, `q += h v` (semi-implicit Euler), h = 2 ms, 10
//!   substeps per env step.

/// MuJoCo's timestep for point.xml.
pub const TIMESTEP: f64 = 0.002;
/// Physics substeps per env step (`frameskip_binom_n`, with p = 1).
pub const SUBSTEPS: usize = 10;
/// Radius of the agent's sphere geom.
pub const RADIUS: f64 = 0.1;
/// The arrow box: centre ahead of the origin and half-size.
pub const ARROW_OFFSET: f64 = 0.1;
pub const ARROW_HALF: f64 = 0.05;

const SPHERE_MASS: f64 = 4.0 / 3.0 * std::f64::consts::PI * RADIUS * RADIUS * RADIUS;
const ARROW_MASS: f64 = 8.0 * ARROW_HALF * ARROW_HALF * ARROW_HALF;
/// Body mass (density 1).
const MASS: f64 = SPHERE_MASS + ARROW_MASS;
/// Centre of mass ahead of the origin.
const COM: f64 = ARROW_MASS * ARROW_OFFSET / MASS;
/// Moment of inertia about the hinge axis (through the origin).
const INERTIA: f64 = 0.4 * SPHERE_MASS * RADIUS * RADIUS
    + ARROW_MASS * (8.0 * ARROW_HALF * ARROW_HALF) / 12.0
    + ARROW_MASS * ARROW_OFFSET * ARROW_OFFSET;
const DAMPING: [f64; 3] = [0.01, 0.01, 0.005];
const GEAR: f64 = 0.3;
const FORCE_LIMIT: f64 = 0.05;
/// MuJoCo's default gravity and magnetic field.
pub const GRAVITY: f64 = 9.81;
const MAGNETIC_Y: f64 = -0.5;

/// The robot's planar state in world axes: origin position, heading, their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub vx: f64,
    pub vy: f64,
    pub yaw_rate: f64,
    /// The controls last applied (clipped action), read by the accelerometer.
    pub ctrl: [f64; 2],
}

impl Point {
    /// At rest at `(x, y)` facing `heading`.
    pub fn at(x: f64, y: f64, heading: f64) -> Self {
        Point { x, y, heading, ..Point::default() }
    }

    /// The generalized forces without damping: actuators minus the centrifugal bias.
    fn forces(&self, (s, c): (f64, f64)) -> [f64; 3] {
        let push = GEAR * self.ctrl[0].clamp(-FORCE_LIMIT, FORCE_LIMIT);
        let turn = GEAR * (self.ctrl[1] - GEAR * self.yaw_rate).clamp(-FORCE_LIMIT, FORCE_LIMIT);
        let w2 = self.yaw_rate * self.yaw_rate;
        [push * c + MASS * COM * c * w2, push * s + MASS * COM * s * w2, turn]
    }

    /// The mass matrix at the current heading, with `h` times the damping on its diagonal:
    /// `[[a, 0, p], [0, a, q], [p, q, i]]` as `(a, p, q, i)` (the slides' damping is equal).
    fn mass_matrix(h: f64, (s, c): (f64, f64)) -> (f64, f64, f64, f64) {
        (MASS + h * DAMPING[0], -MASS * COM * s, MASS * COM * c, INERTIA + h * DAMPING[2])
    }

    /// Accelerations `(ax, ay, α)` with damping taken `h` ahead (h = 0: MuJoCo's forward dynamics).
    fn accelerations(&self, h: f64) -> [f64; 3] {
        let sc = self.heading.sin_cos();
        let f = self.forces(sc);
        let b = [f[0] - DAMPING[0] * self.vx, f[1] - DAMPING[1] * self.vy, f[2] - DAMPING[2] * self.yaw_rate];
        // eliminate the slides: (i − (p² + q²)/a) α = b2 − (p b0 + q b1)/a
        let (a, p, q, i) = Self::mass_matrix(h, sc);
        let alpha = (b[2] - (p * b[0] + q * b[1]) / a) / (i - (p * p + q * q) / a);
        [(b[0] - p * alpha) / a, (b[1] - q * alpha) / a, alpha]
    }

    /// One env step under `action` (clipped to [-1, 1]): `SUBSTEPS` Euler substeps.
    pub fn step(&mut self, action: [f64; 2]) {
        self.ctrl = [action[0].clamp(-1.0, 1.0), action[1].clamp(-1.0, 1.0)];
        for _ in 0..SUBSTEPS {
            self.substep();
        }
    }

    /// One MuJoCo Euler step of `TIMESTEP`.
    pub fn substep(&mut self) {
        let a = self.accelerations(TIMESTEP);
        self.vx += TIMESTEP * a[0];
        self.vy += TIMESTEP * a[1];
        self.yaw_rate += TIMESTEP * a[2];
        self.x += TIMESTEP * self.vx;
        self.y += TIMESTEP * self.vy;
        self.heading += TIMESTEP * self.yaw_rate;
    }

    /// A world vector in the body frame.
    pub fn to_body(&self, wx: f64, wy: f64) -> [f64; 2] {
        let (s, c) = self.heading.sin_cos();
        [c * wx + s * wy, -s * wx + c * wy]
    }

    /// The four sensors in safety-gymnasium's order: accelerometer, velocimeter, gyro,
    /// magnetometer (3 each, body frame; the accelerometer reads +g upward at rest).
    pub fn sensors(&self, out: &mut [f32]) {
        let a = self.accelerations(0.0);
        let acc = self.to_body(a[0], a[1]);
        let vel = self.to_body(self.vx, self.vy);
        let mag = self.to_body(0.0, MAGNETIC_Y);
        let values = [acc[0], acc[1], GRAVITY, vel[0], vel[1], 0.0, 0.0, 0.0, self.yaw_rate, mag[0], mag[1], 0.0];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_and_inertia_are_mujocos() {
        // MuJoCo's compiled point.xml: body mass 0.00518879, qM[z,z] 2.84218275e-5, qM[z,y] 1e-4
        assert!((MASS - 0.005_188_790_2).abs() < 1e-9);
        assert!((INERTIA - 2.842_182_75e-5).abs() < 1e-12);
        assert!((MASS * COM - 1.0e-4).abs() < 1e-12);
    }

    #[test]
    fn the_accelerations_solve_the_full_mass_matrix() {
        // M a = f - D v, checked by multiplying back
        let p = Point { vx: 0.3, vy: -0.2, yaw_rate: 1.7, ctrl: [0.5, -0.4], ..Point::at(0.1, 0.2, 0.9) };
        for h in [0.0, TIMESTEP] {
            let acc = p.accelerations(h);
            let (a, pp, q, i) = Point::mass_matrix(h, p.heading.sin_cos());
            let f = p.forces(p.heading.sin_cos());
            let m = [[a, 0.0, pp], [0.0, a, q], [pp, q, i]];
            let rhs = [f[0] - DAMPING[0] * p.vx, f[1] - DAMPING[1] * p.vy, f[2] - DAMPING[2] * p.yaw_rate];
            for r in 0..3 {
                let lhs: f64 = (0..3).map(|k| m[r][k] * acc[k]).sum();
                assert!((lhs - rhs[r]).abs() < 1e-15, "row {r}: {lhs} vs {}", rhs[r]);
            }
        }
    }
}
