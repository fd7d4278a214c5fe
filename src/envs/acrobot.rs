//! Acrobot-v1, ported from Gymnasium 1.x `acrobot.py` (Sutton's acrobot): two links joined in a
//! chain, hanging from a fixed pivot, swung up by a torque at the joint between them only.
//!
//! - *Actions*: `Discrete(3)`: a torque of -1, 0 or +1 N·m at the actuated joint.
//! - *Observation*: `Box(6)`: cos θ1, sin θ1, cos θ2, sin θ2 (θ1 the first link's angle from
//!   hanging down, θ2 the second's relative to the first), and the angular velocities θ1' in
//!   ±4π and θ2' in ±9π rad/s.
//! - *Dynamics*: the "book" equations (Sutton and Barto; links 1 m, 1 kg, centres of mass
//!   at 0.5 m, moments of inertia 1, g = 9.8), integrated by one RK4 step of 0.2 s, then
//!   both angles wrapped into [-π, π) and the velocities clipped — Gymnasium's order,
//!   bit-exact (tests/gym_parity.rs). No torque noise (Gymnasium's `torque_noise_max` is 0).
//! - *Reward*: -1 for every step that does not end the episode, 0 for the one that does.
//! - *Start*: all four state entries uniform in [-0.1, 0.1].
//! - *End*: terminated when the free end rises above the pivot by more than one link,
//!   -cos θ1 - cos(θ1 + θ2) > 1; truncated after 500 steps. Solved at an average return of -100.
//! - *Arguments*: none (Gymnasium's dynamics are "book" by default; its "nips" variant is not
//!   ported).
//! - *Version*: v1, Gymnasium's current.
//! - *Drawing*: Gymnasium's 500 x 500 screen (the links, the joints, the target line one link
//!   above the pivot), 15 frames a second.

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, py_square, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, rotated_rect, Rgba, Scene, Shape};
use std::f64::consts::PI;

/// Gymnasium's id.
const ID: &str = "Acrobot-v1";

const LINK_COLOR: Rgba = Rgba::rgb(0, 204, 204);
const JOINT_COLOR: Rgba = Rgba::rgb(204, 204, 0);

pub(crate) const DT: f64 = 0.2;
pub(crate) const L1: f64 = 1.0;
/// Length of the second link (Gymnasium's LINK_LENGTH_2; only the rendering uses it).
const L2: f64 = 1.0;
pub(crate) const M1: f64 = 1.0;
pub(crate) const M2: f64 = 1.0;
pub(crate) const LC1: f64 = 0.5;
pub(crate) const LC2: f64 = 0.5;
pub(crate) const I1: f64 = 1.0;
pub(crate) const I2: f64 = 1.0;
pub(crate) const G: f64 = 9.8;
pub(crate) const MAX_VEL_1: f64 = 4.0 * PI;
pub(crate) const MAX_VEL_2: f64 = 9.0 * PI;
pub(crate) const AVAIL_TORQUE: [f64; 3] = [-1.0, 0.0, 1.0];

/// Acrobot state: theta1, theta2, dtheta1, dtheta2.
#[derive(Clone, Debug, Default)]
pub struct Acrobot {
    s: [f64; 4],
}

impl Acrobot {
    /// An acrobot hanging still (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

/// Time derivative of (theta1, theta2, dtheta1, dtheta2) under torque `a`, operation
/// order as in Gymnasium's `_dsdt` so that results agree to the last bit (`**` on a
/// numpy scalar is libm `pow`; on Python constants it folds exactly).
#[inline]
fn dsdt(s: [f64; 4], a: f64) -> [f64; 4] {
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let (sin2, cos2) = theta2.sin_cos();
    let d1 = M1 * (LC1 * LC1) + M2 * ((L1 * L1) + (LC2 * LC2) + 2.0 * L1 * LC2 * cos2) + I1 + I2;
    let d2 = M2 * ((LC2 * LC2) + L1 * LC2 * cos2) + I2;
    let phi2 = M2 * LC2 * G * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -M2 * L1 * LC2 * py_square(dtheta2) * sin2 - 2.0 * M2 * L1 * LC2 * dtheta2 * dtheta1 * sin2
        + (M1 * LC1 + M2 * L1) * G * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - M2 * L1 * LC2 * py_square(dtheta1) * sin2 - phi2)
        / (M2 * (LC2 * LC2) + I2 - py_square(d2) / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// `y + h * k`, elementwise.
#[inline]
fn axpy(y: [f64; 4], h: f64, k: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| y[i] + h * k[i])
}

/// Gymnasium's `wrap`: shift by whole periods into [m, M].
fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

impl Dynamics for Acrobot {
    const STATE_LAYOUT: &'static str = "theta1, theta2, dtheta1, dtheta2";
    const STATE_DIM: usize = 4;
    const RENDER_FPS: u32 = 15;

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            id: ID.into(),
            observation_space: BoxSpace::symmetric(&[1.0, 1.0, 1.0, 1.0, MAX_VEL_1 as f32, MAX_VEL_2 as f32]),
            action_space: Space::Discrete(3),
            observation_names: names(&[
                "cos_theta1",
                "sin_theta1",
                "cos_theta2",
                "sin_theta2",
                "theta1_dot",
                "theta2_dot",
            ]),
            max_episode_steps: Some(500),
            reward_threshold: Some(-100.0),
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        // Gymnasium draws in float64 and stores the state as float32.
        for v in &mut self.s {
            *v = uniform(rng, -0.1, 0.1) as f32 as f64;
        }
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let torque = match action {
            Action::Discrete(a) => AVAIL_TORQUE[a as usize],
            Action::Continuous(_) => unreachable!("validated by TimeLimited"),
        };
        // rk4 over t = [0, dt]
        let y0 = self.s;
        let dt2 = DT / 2.0;
        let k1 = dsdt(y0, torque);
        let k2 = dsdt(axpy(y0, dt2, k1), torque);
        let k3 = dsdt(axpy(y0, dt2, k2), torque);
        let k4 = dsdt(axpy(y0, DT, k3), torque);
        let ns: [f64; 4] = std::array::from_fn(|i| y0[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.s = [
            wrap(ns[0], -PI, PI),
            wrap(ns[1], -PI, PI),
            ns[2].clamp(-MAX_VEL_1, MAX_VEL_1),
            ns[3].clamp(-MAX_VEL_2, MAX_VEL_2),
        ];
        let terminated = -self.s[0].cos() - (self.s[1] + self.s[0]).cos() > 1.0;
        (if terminated { 0.0 } else { -1.0 }, terminated)
    }

    #[inline]
    fn observe(&self, obs: &mut [f32]) {
        let (s0, c0) = self.s[0].sin_cos();
        let (s1, c1) = self.s[1].sin_cos();
        obs[..6].copy_from_slice(&[c0 as f32, s0 as f32, c1 as f32, s1 as f32, self.s[2] as f32, self.s[3] as f32]);
    }

    fn state(&self) -> Vec<f64> {
        self.s.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.s.copy_from_slice(state);
    }

    fn scene(&self) -> Scene {
        // Gymnasium's render(): 500 x 500, the pivot in the middle, y up
        let size = 500.0f32;
        let bound = (L1 + L2) as f32 + 0.2;
        let scale = size / (2.0 * bound);
        let c = size / 2.0;
        let (s0, s1) = (self.s[0] as f32, self.s[1] as f32);
        let p1 = [L1 as f32 * s0.sin() * scale, -(L1 as f32) * s0.cos() * scale];
        let mut sc = Scene::new(pygame_view(size, size), Rgba::WHITE);
        let top = 1.0 * scale + c;
        sc.push(Shape::Line {
            points: vec![[-2.2 * scale + c, top], [2.2 * scale + c, top]],
            width: 1.0,
            color: Rgba::BLACK,
        });
        let links = [
            ([0.0, 0.0], s0 - std::f32::consts::FRAC_PI_2, L1 as f32),
            (p1, s0 + s1 - std::f32::consts::FRAC_PI_2, L2 as f32),
        ];
        for (p, th, len) in links {
            let origin = [p[0] + c, p[1] + c];
            sc.push(Shape::Polygon {
                points: rotated_rect(0.0, len * scale, -0.1 * scale, 0.1 * scale, th, origin),
                fill: LINK_COLOR,
            });
            sc.push(Shape::Circle { center: origin, radius: 0.1 * scale, fill: JOINT_COLOR });
        }
        sc
    }

    fn heuristic(&self, obs: &[f32], _out: &mut [f32]) -> Option<i64> {
        // torque along the first joint's velocity
        Some(if obs[4] < 0.0 { 0 } else { 2 })
    }
}

/// The registry's entry of Acrobot-v1.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "acrobot", include_str!("../../assets/acrobot.toml"), || boxed(Acrobot::new()))
        .with_box_dynamics(|| Box::new(super::box_dynamics::acrobot::AcrobotBox));
