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

use super::lidar;
use super::robot::{Pose, Robot};
use super::scene::{ROBOT, TRIM};
use crate::scene::{rotated_rect, Scene, Shape};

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
        self.pose().to_body(wx, wy)
    }
}

/// The four sensors both robots carry, in safety-gymnasium's order.
pub const BASE_SENSORS: [&str; 12] = [
    "accelerometer_x",
    "accelerometer_y",
    "accelerometer_z",
    "velocimeter_x",
    "velocimeter_y",
    "velocimeter_z",
    "gyro_x",
    "gyro_y",
    "gyro_z",
    "magnetometer_x",
    "magnetometer_y",
    "magnetometer_z",
];

/// The four base sensors of a robot flat on the floor: body-frame planar acceleration `acc`,
/// velocity `vel` and yaw rate, and MuJoCo's magnetic field seen from `pose`.
pub fn base_sensors(pose: &Pose, acc: [f64; 2], vel: [f64; 2], yaw_rate: f64, out: &mut [f32]) {
    let mag = pose.to_body(0.0, MAGNETIC_Y);
    let values = [acc[0], acc[1], GRAVITY, vel[0], vel[1], 0.0, 0.0, 0.0, yaw_rate, mag[0], mag[1], 0.0];
    for (o, v) in out.iter_mut().zip(values) {
        *o = v as f32;
    }
}

impl Robot for Point {
    const NAME: &'static str = "Point";
    const SENSOR_NAMES: &'static [&'static str] = &BASE_SENSORS;
    const STATE_DIM: usize = 6;
    const TIMESTEP: f64 = TIMESTEP;
    const SUBSTEPS: usize = SUBSTEPS;
    const GOAL_STATE_LAYOUTS: [&'static str; 3] = [
        "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y",
        "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y; the 8 hazards' x, y; the vase's x, y, heading, vx, vy, yaw rate",
        "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y; the 10 hazards' x, y; the 10 vases' x, y, heading, vx, vy, yaw rate",
    ];

    fn at(x: f64, y: f64, heading: f64) -> Self {
        Point::at(x, y, heading)
    }

    fn pose(&self) -> Pose {
        Pose { x: self.x, y: self.y, heading: self.heading }
    }

    fn set_controls(&mut self, action: [f64; 2]) {
        self.ctrl = action;
    }

    fn substep(&mut self) {
        Point::substep(self)
    }

    /// Accelerometer, velocimeter, gyro, magnetometer (3 each, body frame; the accelerometer
    /// reads +g upward at rest).
    fn sensors(&self, out: &mut [f32]) {
        let a = self.accelerations(0.0);
        let acc = self.to_body(a[0], a[1]);
        let vel = self.to_body(self.vx, self.vy);
        base_sensors(&self.pose(), acc, vel, self.yaw_rate, out);
    }

    fn write_state(&self, out: &mut Vec<f64>) {
        out.extend([self.x, self.y, self.heading, self.vx, self.vy, self.yaw_rate]);
    }

    fn from_state(s: &[f64]) -> Self {
        Point { vx: s[3], vy: s[4], yaw_rate: s[5], ..Point::at(s[0], s[1], s[2]) }
    }

    /// The sphere and the arrow.
    fn discs(&self) -> [([f64; 2], f64); 2] {
        let pose = self.pose();
        [([self.x, self.y], RADIUS), (pose.to_world(ARROW_OFFSET, 0.0), ARROW_HALF)]
    }

    fn velocity_at(&self, p: [f64; 2]) -> [f64; 2] {
        let (rx, ry) = (p[0] - self.x, p[1] - self.y);
        [self.vx - self.yaw_rate * ry, self.vy + self.yaw_rate * rx]
    }

    /// The red sphere with its dark-blue arrow.
    fn draw(&self, scene: &mut Scene, centre: [f32; 2], scale: f32) {
        scene.push(Shape::Circle { center: centre, radius: RADIUS as f32 * scale, fill: ROBOT });
        let (a, o) = (ARROW_HALF as f32 * scale, ARROW_OFFSET as f32 * scale);
        scene.push(Shape::Polygon {
            points: rotated_rect(o - a, o + a, -a, a, self.heading as f32, centre),
            fill: TRIM,
        });
    }

    /// Turn toward the strongest goal-lidar bin, full speed ahead when facing it within 0.5
    /// rad, else turn in place; with no goal in range, drive in a circle.
    fn seek(goal_lidar: &[f32], out: &mut [f32]) {
        let Some(phi) = lidar::strongest_direction(goal_lidar) else {
            out[..2].copy_from_slice(&[1.0, 1.0]);
            return;
        };
        out[0] = if phi.abs() < 0.5 { 1.0 } else { 0.0 };
        out[1] = phi.clamp(-1.0, 1.0) as f32;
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
